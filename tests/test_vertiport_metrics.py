"""The per-vertiport metrics (uamsim.traffic.terminal.tables) and the departure options
(``max_departures_per_hour``, ``departure_sector``) on small scenarios worked by hand: rates,
pad utilisation, hold and ground-delay statistics, queue means, missed slots."""

from __future__ import annotations

import math

import numpy as np
import pytest
from vertiport_helpers import O, P, departures, hand_scenario

from uamsim.scenario import scenario_from_dict
from uamsim.traffic import simulate


def metrics_scenario() -> dict:
    """The hand run of test_terminal (O -> P at 0, 20, 40 s: arrivals 200, 291, 382 s, holds
    0, 71, 142 s, P's one pad busy 90.5 s per landing) with free access and three more
    flights:

    - B overflies P westwards from (55 025, 50 000) at t = 0 to O: x_B = 55 025 - 50 t, within
      the 500 m separation of P for 90.5 <= t <= 110.5, i.e. at steps 91 .. 110;
    - C, P -> O, wants to leave at 95 s: the pad is free and there is no departure interval,
      but B is within 500 m of P at steps 95 .. 110: 16 missed departure slots; it leaves at
      111 (ground delay 16 s), pad 111 .. 153 (take-off 42 s), before the first arrival's
      clearance at 180;
    - D, P -> O, wants to leave at 250 s: the pad is busy (landing 200 .. 290.5), then held
      for the cleared arrivals (from 271, from 362) until the last one leaves it at 472.5:
      D leaves at the next step, 473 (ground delay 223 s), pad 473 .. 515.
    """
    d = hand_scenario([0, 20, 40])
    d["traffic"]["access"] = "free"
    d["demand"]["flights"] += [
        {"origin_x": 55_025, "origin_y": 50_000, "destination": "O", "departure": 0},
        {"origin": "P", "destination": "O", "departure": 95},
        {"origin": "P", "destination": "O", "departure": 250}]
    return d


def test_vertiport_metrics_by_hand():
    r = simulate(scenario_from_dict(metrics_scenario()))
    fl = r.flights
    assert fl["actual_departure"].tolist() == [0.0, 0.0, 20.0, 40.0, 111.0, 473.0]
    assert fl["missed_departure_slots"].tolist() == [0, 0, 0, 0, 16, 0]
    # D, the last flight, is removed 100 m short of O at 473 + 198 = 671 s (t_end); its 2D
    # arrival is extrapolated to 473 + 10 000 / 50 = 673 s: the window is [0, 673]
    assert r.t_end == 671.0
    assert fl["arrival"].iloc[-1] == pytest.approx(673.0)
    vp = r.vertiports.set_index("vertiport")
    p, o = vp.loc["P"], vp.loc["O"]
    assert (p["window_start"], p["window_end"]) == (0.0, pytest.approx(673.0))
    hours = 673.0 / 3600.0
    # P: 3 landings, 2 take-offs (C, D); O: the 3 departures to P, 3 arrivals (B at
    # 15 025 / 50 = 300.5 s, C at 111 + 200 = 311 s, D at 673 s)
    assert (p["arrivals"], p["departures"], o["arrivals"], o["departures"]) == (3, 2, 3, 3)
    assert p["arrivals_per_hour"] == pytest.approx(3 / hours)     # 16.05 / h
    assert p["departures_per_hour"] == pytest.approx(2 / hours)   # 10.70 / h
    assert o["departures_per_hour"] == pytest.approx(3 / hours)
    # pad time: 42 (C) + 3 x (30 + 60.5) (landings) + 42 (D) = 355.5 s of 1 pad x 673 s
    assert p["pad_utilisation"] == pytest.approx(355.5 / 673.0, rel=1e-4)   # 0.528
    assert np.isnan(o["pad_utilisation"])  # no pads
    # holds 0, 71, 142 s: mean 71, median 71, 95th percentile (linear between the 2nd and
    # 3rd of three values at rank 0.95 x 2 = 1.9) 71 + 0.9 x 71 = 134.9, max 142
    assert (p["sequenced"], p["held"]) == (3, 2)
    assert (p["hold_mean"], p["hold_p50"], p["hold_max"]) == (71.0, 71.0, 142.0)
    assert p["hold_p95"] == pytest.approx(134.9)
    # ground delays 16 and 223 s: mean 119.5, p95 16 + 0.95 x 207 = 212.65, max 223; O's
    # departures all left when they wished (the one before was 1000 m away, > 500 m)
    assert p["ground_delay_mean"] == pytest.approx(119.5)
    assert p["ground_delay_p95"] == pytest.approx(212.65)
    assert p["ground_delay_max"] == 223.0
    assert (o["ground_delay_mean"], o["ground_delay_max"]) == (0.0, 0.0)
    # queues, recorded at the start of the steps t = 0 .. 670 (671 records): one aircraft
    # holding at each step of a hold: 71 + 142 = 213 aircraft-steps; on the ground C at
    # 95 .. 111 (17 records: released in the step) and D at 250 .. 473 (224): 241
    assert p["holding_mean"] == pytest.approx(213 / 671)
    assert p["holding_max"] == 2
    assert p["waiting_mean"] == pytest.approx(241 / 671)
    assert p["waiting_max"] == 1
    assert (p["missed_arrival_slots"], p["missed_departure_slots"]) == (0, 16)
    m = r.metrics
    assert m["vertiport_arrivals_per_hour"] == pytest.approx(3 / hours)  # P: the one with pads
    assert m["vertiport_held_share"] == pytest.approx(2 / 3)
    assert m["vertiport_hold_p95"] == pytest.approx(134.9)
    assert m["vertiport_missed_slots"] == 16
    assert m["vertiport_pad_utilisation_max"] == pytest.approx(355.5 / 673.0, rel=1e-4)


def test_the_last_arrival_of_a_schedule_run_is_counted():
    # two flights O -> P, 400 s apart, both cleared at once: arrivals at 200 and 600 s; the
    # run ends at 598 s (the second removed 100 m out), but both landed at P
    r = simulate(scenario_from_dict(hand_scenario([0, 400])))
    assert r.t_end == 598.0
    assert r.flights["arrival"].tolist() == pytest.approx([200.0, 600.0])
    p = r.vertiports.set_index("vertiport").loc["P"]
    # (before the window was closed at the last arrival, P counted 1 of its 2 landings)
    assert p["arrivals"] == 2 == len(r.pad_operations)
    assert p["window_end"] == pytest.approx(600.0)
    # the window is [0, 600]: the first landing's 90.5 s of pad time; the second's starts at
    # the window's end
    assert p["pad_utilisation"] == pytest.approx(90.5 / 600.0)


def crossing_scenario(tolerance: str) -> dict:
    """A, O -> P at 0 s, and X crossing its final approach: X flies north along x = 49 800 m
    from y = 46 000 m at 116 s, so both would be at (49 800, 50 000) at 196 s (A: 40 000 +
    50 x 196). MVP looks 5 s ahead: A is undisturbed when it is sequenced at 180 s, 1000 m out,
    and cleared at once (slot 180 + 1000 / 50 = 200 s); the avoidance then bends its path,
    so it lands later than 200 s. Z, O -> P at 400 s, flies straight in: slot = arrival =
    600 s."""
    d = hand_scenario([0, 400], slot_tolerance=tolerance)
    d["traffic"]["avoidance"] = "mvp"
    d["traffic"]["mvp"] = {"lookahead": "5 s"}
    d["demand"]["flights"].append({"origin_x": 49_800, "origin_y": 46_000,
                                   "destination_x": 49_800, "destination_y": 54_000,
                                   "departure": 116})
    return d


def test_missed_arrival_slots_are_the_arrivals_later_than_slot_plus_tolerance():
    r = simulate(scenario_from_dict(crossing_scenario("1 s")))
    fl = r.flights.set_index("flight_id")
    a, z = fl.loc[0], fl.loc[2]
    assert (a["terminal_entry"], a["cleared"], a["slot"]) == (180.0, 180.0, 200.0)
    assert (z["cleared"], z["slot"]) == (580.0, pytest.approx(600.0))
    late = a["arrival"] - a["slot"]
    assert 1.0 < late < 30.0  # the detour (a precondition of the counts below)
    assert z["arrival"] == pytest.approx(600.0)
    # later than slot + 1 s: missed; Z on its slot: not
    assert fl["missed_arrival_slot"].tolist() == [True, False, False]
    p = r.vertiports.set_index("vertiport").loc["P"]
    assert (p["missed_arrival_slots"], p["missed_departure_slots"]) == (1, 0)
    assert r.metrics["vertiport_missed_slots"] == 1
    # the default 30 s tolerance covers the detour: nothing missed
    r30 = simulate(scenario_from_dict(crossing_scenario("30 s")))
    assert not r30.flights["missed_arrival_slot"].any()
    assert r30.vertiports["missed_arrival_slots"].sum() == 0


@pytest.mark.parametrize(("pads", "rate", "expect"), [
    # no limit: two pads at once, the third when the first take-off (42 s) ends
    (2, None, [0.0, 0.0, 42.0]),
    # 60 an hour: one every 3600 / 60 = 60 s, although a second pad is free at once
    (2, 60, [0.0, 60.0, 120.0]),
    # 100 an hour: 36 s apart with two pads; with one, the pad's 42 s take-off is the longer
    (2, 100, [0.0, 36.0, 72.0]),
    (1, 100, [0.0, 42.0, 84.0]),
])
def test_max_departures_per_hour_spaces_the_departures(pads, rate, expect):
    port = {"pads": pads} | ({} if rate is None else {"max_departures_per_hour": rate})
    r = simulate(scenario_from_dict(departures(port)))
    assert r.flights["actual_departure"].tolist() == expect
    ops = r.pad_operations
    assert ops["t_start"].tolist() == expect and (ops["operation"] == "departure").all()


def test_departure_sector_sends_the_departures_out_through_it():
    # P's departure sector is 315 .. 45 deg (through north); O is due west (bearing 270):
    # the sector's bearing nearest to it is 315 deg (45 deg away; 45 deg is 135 away). The
    # departure flies first to the fix 1020 m out on it: (50 000 - 1020 sin 45, 50 000 +
    # 1020 cos 45) = (49 278.8, 50 721.2), 50 m a step; it turns for O when within a step
    # of the fix (at 20 s, 1000 m out: 20 m short).
    sector = {"pads": 1, "departure_sector": ["315 deg", "45 deg"]}
    r = simulate(scenario_from_dict(departures(sector, n=1, radius="1020 m")))
    tr = r.trajectories.set_index("t")
    d = 50.0 * np.arange(0, 21)
    u = np.array([-math.sin(math.radians(45)), math.cos(math.radians(45))])
    np.testing.assert_allclose(tr.loc[0:20, ["x", "y"]].to_numpy(),
                               np.array(P) + d[:, None] * u, atol=1e-6)
    # then on to O: the next step heads from there straight at it
    turn = tr.loc[21, ["x", "y"]].to_numpy() - tr.loc[20, ["x", "y"]].to_numpy()
    to_o = np.array(O) - tr.loc[20, ["x", "y"]].to_numpy()
    angle = math.atan2(turn[0] * to_o[1] - turn[1] * to_o[0], turn @ to_o)
    assert abs(angle) < 1e-9
    # without the sector it leaves due west: 500 m west of P after 10 s
    r = simulate(scenario_from_dict(departures({"pads": 1}, n=1, radius="1020 m")))
    assert r.trajectories.set_index("t").loc[10, ["x", "y"]].tolist() == pytest.approx(
        [P[0] - 500.0, P[1]])
    # a destination inside the sector: out on its own bearing, 0 deg (north), as without one
    north = (P[0], P[1] + 10_000.0)
    r = simulate(scenario_from_dict(departures(sector, n=1, destination=north,
                                               radius="1020 m")))
    assert r.trajectories.set_index("t").loc[10, ["x", "y"]].tolist() == pytest.approx(
        [P[0], P[1] + 500.0])
