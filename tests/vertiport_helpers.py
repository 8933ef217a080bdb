"""Scenarios shared by the vertiport tests (import them with ``from vertiport_helpers import
...``)."""

from __future__ import annotations

# Hand-worked geometry: P, the vertiport with one pad, in the middle of a 100 km square; O, a
# vertiport without pads, 10 km west of it. Flights fly straight east at v_max = 50 m/s,
# dt = 1 s: a flight leaving O at t0 is at 50 (t - t0) m from O. Terminal radius 1000 m: it
# is sequenced at t0 + 9000 / 50 = t0 + 180 s. Holding fixes on the ring at 1000 m about P;
# an orbit radius of 0.5 m keeps a holder 1000 +- 0.5 m from P, so its earliest arrival is
# t + 20.00 +- 0.01 s. Goal tolerance 125 m: a cleared flight 1000 m out arrives when 100 m
# out, 18 steps later, extrapolated to P: clearance + 18 + 100 / 50 = clearance + 20 s.
P, O = (50_000.0, 50_000.0), (40_000.0, 50_000.0)


def hand_scenario(departures: list[float], pad: dict | None = None, **terminal) -> dict:
    port = {"name": "P", "x": P[0], "y": P[1], "pads": 1, "landing_time": "30 s",
            "turnaround": "60.5 s", **(pad or {})}
    return {
        "name": "hand", "airspace": {"width": "100 km"},
        "demand": {"model": "schedule", "min_distance": 0,
                   "vertiports": [port, {"name": "O", "x": O[0], "y": O[1]}],
                   "flights": [{"origin": "O", "destination": "P", "departure": t}
                               for t in departures]},
        "traffic": {"dt": 1, "v_max": 50, "access": "none", "avoidance": "straight",
                    "goal_tolerance": 125,
                    "terminal": {"radius": "1000 m", "hold_turn_radius": "0.5 m", **terminal}}}


def departures(port: dict, n: int = 3, destination: tuple[float, float] = O,
               radius: str = "1000 m") -> dict:
    """``n`` flights leaving vertiport P (``port``'s fields) at t = 0 for ``destination``."""
    return {
        "airspace": {"width": "100 km"},
        "demand": {"model": "schedule", "min_distance": 0, "vertiports": [
            {"name": "P", "x": P[0], "y": P[1], **port},
            {"name": "O", "x": O[0], "y": O[1]}],
            "flights": [{"origin": "P", "destination_x": destination[0],
                         "destination_y": destination[1]}] * n},
        "traffic": {"dt": 1, "v_max": 50, "access": "none", "avoidance": "straight",
                    "goal_tolerance": 125, "terminal": {"radius": radius}}}
