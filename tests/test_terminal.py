"""Terminal operations at vertiports with pads: hand-worked queues and holds, pads never
double-booked, holding aircraft separated, metering, stands, sectors."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from vertiport_helpers import O, P, hand_scenario

from uamsim.scenario import scenario_from_dict
from uamsim.traffic import simulate


def test_single_pad_arrivals_closer_than_the_turnaround():
    # Flights leave O at 0, 20, 40 s: they reach the terminal radius at 180, 200, 220 s.
    # The pad is busy 30 + 60.5 = 90.5 s per landing (landing + turnaround).
    #  - flight 0: sequenced at 180, pad free: cleared at once (hold 0); earliest arrival
    #    180 + 1000 / 50 = 200; arrives 200 (100 m out at t = 199, + 50 m / 50 m/s).
    #    Pad held from 180, occupied 200 .. 290.5.
    #  - flight 1: sequenced at 200, the pad frees at 290.5 > 200 + 20: holds from 200. It is
    #    cleared at the first step t with t + 20 >= 290.5: t = 271 (270 + 20 = 290 < 290.5).
    #    Hold 271 - 200 = 71 s; arrives 271 + 20 = 291; pad 291 .. 381.5.
    #  - flight 2: sequenced at 220, behind flight 1 (first come, first served): holds from
    #    220; the pad is held for flight 1 until it lands (at the step ending at 289), then
    #    free from 381.5: cleared at t = 362 (362 + 20 = 382 >= 381.5). Hold 142 s; arrives
    #    382; pad 382 .. 472.5.
    r = simulate(scenario_from_dict(hand_scenario([0, 20, 40])))
    fl = r.flights.set_index("flight_id")
    assert fl["status"].tolist() == ["finished"] * 3
    assert fl["terminal_entry"].tolist() == [180.0, 200.0, 220.0]
    assert fl["hold_start"].iloc[1:].tolist() == [200.0, 220.0]
    assert fl["cleared"].tolist() == [180.0, 271.0, 362.0]
    assert fl["hold_time"].tolist() == [0.0, 71.0, 142.0]
    assert fl["arrival"].to_numpy() == pytest.approx([200.0, 291.0, 382.0], abs=0.02)
    ops = r.pad_operations
    assert ops["operation"].tolist() == ["arrival"] * 3 and (ops["pad"] == 0).all()
    assert ops["t_reserved"].tolist() == [180.0, 271.0, 362.0]
    assert ops["t_end"].to_numpy() == pytest.approx([290.5, 381.5, 472.5], abs=0.02)
    # the airborne queue at P (recorded at the start of each step): 1 from 200, 2 from 220,
    # 1 from 271 (flight 1 cleared), 0 from 362
    q = r.vertiport_queues
    q = q[q["vertiport"] == "P"].set_index("t")["holding"]
    expect = {199.0: 0, 200.0: 1, 219.0: 1, 220.0: 2, 270.0: 2, 271.0: 1, 361.0: 1, 362.0: 0}
    assert {t: int(q[t]) for t in expect} == expect
    vp = r.vertiports.set_index("vertiport").loc["P"]
    assert (vp["sequenced"], vp["held"], vp["holding_max"]) == (3, 2, 2)
    assert vp["hold_mean"] == pytest.approx((0 + 71 + 142) / 3)


def test_interval_metering_spaces_the_clearances():
    # Two pads, at most 60 arrivals an hour: clearances at least 3600 / 60 = 60 s apart.
    # Flights sequenced at 180 and 200 s: the first cleared at 180, the second must wait for
    # 180 + 60 = 240 although a pad is free: hold 40 s.
    sc = scenario_from_dict(hand_scenario([0, 20], pad={"pads": 2, "max_arrivals_per_hour": 60}))
    fl = simulate(sc).flights
    assert fl["cleared"].tolist() == [180.0, 240.0]
    assert fl["hold_time"].tolist() == [0.0, 40.0]


def test_a_full_stand_area_blocks_landing():
    # Two pads, one stand, 300 s on it. Flight 0 (cleared at 180) arrives at 200 and holds
    # its stand until 200 + 90.5 + 300 = 590.5; flight 1 (sequenced at 200) has a free pad
    # but no stand: it is cleared at the first step after 590.5, t = 591. Hold 391 s.
    sc = scenario_from_dict(hand_scenario([0, 20], pad={"pads": 2, "stands": 1,
                                                        "stand_time": "300 s"}))
    r = simulate(sc)
    assert r.flights["cleared"].tolist() == [180.0, 591.0]
    q = r.vertiport_queues.set_index("t")
    assert q.loc[400.0, "stands_used"] == 1 and q.loc[400.0, "pads_busy"] == 0


def test_departures_wait_for_the_pad():
    # Departures from P (one pad, take-off 42 s): three at t = 0 leave at 0, 42 and 84 s.
    sc = scenario_from_dict({
        "airspace": {"width": "100 km"},
        "demand": {"model": "schedule", "min_distance": 0, "vertiports": [
            {"name": "P", "x": P[0], "y": P[1], "pads": 1},
            {"name": "O", "x": O[0], "y": O[1]}],
            "flights": [{"origin": "P", "destination": "O"}] * 3},
        "traffic": {"dt": 1, "v_max": 50, "access": "none", "avoidance": "straight"}})
    r = simulate(sc)
    assert r.flights["actual_departure"].tolist() == [0.0, 42.0, 84.0]
    assert r.flights["departure_procedure"].tolist() == [51.0] * 3  # the default


def busy_network(seed: int, pads: int, rate: float) -> dict:
    ports = [{"name": n, "x": x, "y": y, "pads": pads} for n, x, y in
             (("A", 4000, 4000), ("B", 16000, 4000), ("C", 10000, 15000))]
    return {"name": "net", "seed": seed, "airspace": {"width": "20 km"},
            "demand": {"model": "vertiports", "vertiports": ports},
            "traffic": {"dt": 5, "level": {"mode": "poisson", "departures_per_hour": rate},
                        "stop": {"duration": "40 min", "valid_flights": None}}}


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), pads=st.integers(1, 2), rate=st.sampled_from([60, 150]))
def test_a_departure_never_uses_an_occupied_pad(seed, pads, rate):
    ops = simulate(scenario_from_dict(busy_network(seed, pads, rate))).pad_operations
    assert len(ops)
    for _, g in ops.groupby(["vertiport", "pad"]):
        a = g.sort_values("t_start")
        start, end = a["t_start"].to_numpy(), a["t_end"].to_numpy()
        assert (start[1:] >= end[:-1] - 1e-9).all()  # no two operations on the pad at once
        dep = a[a["operation"] == "departure"]
        arr = a[a["operation"] == "arrival"]
        # nor does a departure start while the pad is held for a cleared arrival
        held = (dep["t_start"].to_numpy()[:, None] >= arr["t_reserved"].to_numpy()[None, :]) \
            & (dep["t_start"].to_numpy()[:, None] < arr["t_start"].to_numpy()[None, :])
        assert not held.any()


@pytest.fixture(scope="module")
def holding_run():
    """A busy network (one pad per vertiport, 150 departures an hour) that makes aircraft
    hold: its scenario and traffic result."""
    sc = scenario_from_dict(busy_network(3, 1, 150))
    return sc, simulate(sc)


def orbiting(r, t: np.ndarray, flight: np.ndarray) -> np.ndarray:
    """Mask: ``flight`` is on its holding orbit at time ``t`` (hold_join <= t <= hold_end)."""
    fl = r.flights.set_index("flight_id")
    join = fl["hold_join"].reindex(flight).to_numpy()
    end = fl["hold_end"].reindex(flight).to_numpy()
    return (t >= join) & (t <= np.where(np.isnan(end), np.inf, end))


def test_holding_aircraft_keep_separation(holding_run):
    # An independent pass over the trajectories: the positions of every pair of flights that
    # are orbiting (hold_join .. hold_end) at the same sample time, at least R apart.
    sc, r = holding_run
    fl = r.flights.set_index("flight_id")
    tr = r.trajectories
    join = fl["hold_join"].reindex(tr["flight_id"]).to_numpy()
    end = fl["hold_end"].reindex(tr["flight_id"]).to_numpy()
    end = np.where(np.isnan(end), np.inf, end)
    t = tr["t"].to_numpy()
    h = tr[(t >= join) & (t < end)]
    assert h["flight_id"].nunique() >= 5  # the run does make aircraft hold
    pairs = 0
    for _, g in h.groupby("t"):
        if len(g) > 1:
            xy = g[["x", "y"]].to_numpy()
            d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
            iu = np.triu_indices(len(g), 1)
            assert d[iu].min() >= sc.traffic.min_separation
            pairs += iu[0].size
    assert pairs > 100


def test_holding_aircraft_keep_separation_between_the_samples(holding_run):
    # Between two samples an aircraft flies the straight chord from one to the next (the 2D
    # simulation moves in straight lines within a step). For two aircraft orbiting over the
    # whole step [t_k, t_k + dt], their offset is g(s) = g0 + (g1 - g0) s, s in [0, 1], with
    # g0, g1 the offsets at the two samples; its smallest length is at
    # s* = clip(-g0 . (g1 - g0) / |g1 - g0|^2, 0, 1). Each chord lies inside its orbit (radius
    # r about its fix) and the fixes are 1.05 (R + 2 r) apart, so |g(s*)| >= 1.05 R + 0.1 r.
    sc, r = holding_run
    dt, big_r = sc.traffic.dt, sc.traffic.min_separation
    tr = r.trajectories.sort_values(["flight_id", "t"])
    nxt = tr.groupby("flight_id")[["t", "x", "y"]].shift(-1)
    seg = pd.DataFrame({"f": tr["flight_id"], "t0": tr["t"], "x0": tr["x"], "y0": tr["y"],
                        "t1": nxt["t"], "x1": nxt["x"], "y1": nxt["y"]}).dropna()
    seg = seg[np.isclose(seg["t1"] - seg["t0"], dt)]
    f, t0, t1 = seg["f"].to_numpy(), seg["t0"].to_numpy(), seg["t1"].to_numpy()
    seg = seg[orbiting(r, t0, f) & orbiting(r, t1, f)]
    both = seg.merge(seg, on="t0", suffixes=("_a", "_b"))
    both = both[both["f_a"] < both["f_b"]]
    assert len(both) > 100  # the holds overlap: many pairs of orbiting steps
    g0 = both[["x0_a", "y0_a"]].to_numpy() - both[["x0_b", "y0_b"]].to_numpy()
    g1 = both[["x1_a", "y1_a"]].to_numpy() - both[["x1_b", "y1_b"]].to_numpy()
    dg = g1 - g0
    s = np.clip(-np.einsum("ij,ij->i", g0, dg) / np.maximum(np.einsum("ij,ij->i", dg, dg),
                                                             1e-12), 0.0, 1.0)
    d_min = np.hypot(*(g0 + dg * s[:, None]).T)
    # r = 45 m/s / (3 deg/s) = 859.4 m (the rate-one default): 1.05 x 500 + 0.1 x 859.4 =
    # 610.9 m, above R = 500 m
    orbit = sc.traffic.v_max / np.radians(3.0)
    assert d_min.min() >= 1.05 * big_r + 0.1 * orbit - 1e-6
    # the run's own LoS record agrees: no episode between two orbiting aircraft
    los = r.los_events
    mid = 0.5 * (los["t_start"] + los["t_end"]).to_numpy()
    assert not (orbiting(r, mid, los["flight_a"].to_numpy())
                & orbiting(r, mid, los["flight_b"].to_numpy())).any()


def test_holding_aircraft_are_apart_from_the_cruise_traffic(holding_run):
    # docs/vertiports.md: from the start of its hold to its arrival a flight flies in the
    # terminal layer (1,200 ft below the cruise in the dilation), so it meets only the other
    # aircraft in that layer; no LoS episode pairs it with one flying at the cruise altitude
    _, r = holding_run
    fl = r.flights.set_index("flight_id")
    start = fl["hold_start"]
    end = fl["arrival"].fillna(np.inf)
    los = r.los_events
    assert len(los)  # the run has episodes to look at

    def terminal(flight: np.ndarray, t: np.ndarray) -> np.ndarray:
        return (t >= start.reindex(flight).to_numpy()) & (t <= end.reindex(flight).to_numpy())

    a, b = los["flight_a"].to_numpy(), los["flight_b"].to_numpy()
    for t in (los["t_start"].to_numpy(), los["t_end"].to_numpy()):
        assert (terminal(a, t) == terminal(b, t)).all()


def test_arrivals_enter_through_the_approach_sector():
    # P's approach sector is [0, 90] deg (north to east); the flights come from the west
    # (bearing 270 deg): they fly to the approach fix on the sector's nearest edge, north of
    # P, and are sequenced there.
    sc = scenario_from_dict(hand_scenario([0, 20], pad={"approach_sector": ["0 deg", "90 deg"]}))
    r = simulate(sc)
    fl = r.flights.set_index("flight_id")
    tr = r.trajectories.set_index(["flight_id", "t"])
    for fid, row in fl.iterrows():
        x, y = tr.loc[(fid, row["terminal_entry"]), ["x", "y"]]
        bearing = np.degrees(np.arctan2(x - P[0], y - P[1])) % 360
        assert bearing <= 90 + 3 or bearing >= 357  # inside the sector (one step's slack)
        assert np.hypot(x - P[0], y - P[1]) <= 1000 + 1e-6


def test_the_same_scenario_gives_the_same_tables():
    sc = scenario_from_dict(busy_network(11, 1, 150))
    a, b = simulate(sc), simulate(sc)
    for name in ("flights", "trajectories", "pad_operations", "vertiport_queues",
                 "vertiports"):
        assert getattr(a, name).equals(getattr(b, name)), name
