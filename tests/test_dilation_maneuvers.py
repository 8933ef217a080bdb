"""The cruise maneuvers of the dilation (uamsim.dilation.maneuvers.add_maneuvers), on small
hand-built trajectories: a turn at a stated rate, speed steps at a stated acceleration and
deceleration, a turn in wind, legs too short for the envelope. Every number is worked by hand
in the comments (the envelope's limits are given, not derived, so the arithmetic is short)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from uamsim.dilation.maneuvers import SHARE, add_maneuvers, summary
from uamsim.scenario import EnvelopeConfig, Wind
from uamsim.vehicles import load_vehicle
from uamsim.vehicles.envelope import derive
from uamsim.weather import field_of

RATE = math.radians(3.0)  # rad/s: 3 deg/s, the envelope's turn rate
ACC, DEC = 1.0, 2.0       # m/s^2
ENV = derive(load_vehicle("lift_cruise_cora"),
             EnvelopeConfig(min_airspeed=20.0, max_airspeed=80.0, max_acceleration=ACC,
                            max_deceleration=DEC, max_turn_rate=RATE))
ALT = 457.2


def leg(mission: int, t0: float, t1: float, x0: float, y0: float, speed: float,
        heading_deg: float, kind: str = "cruise") -> dict[str, object]:
    """One straight, constant-speed leg from (x0, y0) at t0 for t1 - t0 seconds."""
    h = math.radians(heading_deg)
    d = speed * (t1 - t0)
    return {"mission_id": mission, "seq": 0, "segment": kind, "t_start": t0, "t_end": t1,
            "alt_start": ALT, "alt_end": ALT, "speed_start": speed, "speed_end": speed,
            "vs_start": 0.0, "vs_end": 0.0, "heading": h, "distance": d,
            "x_start": x0, "y_start": y0, "x_end": x0 + d * math.cos(h),
            "y_end": y0 + d * math.sin(h), "flag": "", "note": ""}


def table(*legs: dict[str, object]) -> pd.DataFrame:
    df = pd.DataFrame(list(legs))
    floats = [c for c in df.columns if c not in ("mission_id", "seq", "segment", "flag", "note")]
    df[floats] = df[floats].astype(float)  # as the dilation's segments are
    df["seq"] = df.groupby("mission_id").cumcount().astype(np.int32)
    return df


def test_ninety_degree_turn_takes_the_turn_rate_and_keeps_the_trajectory():
    # east at 50 m/s for 100 s from (0, 0) to (5000, 0), then north at 50 m/s for 100 s
    seg = table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 50, 90))
    out = add_maneuvers(seg, ENV, None)
    assert list(out["seq"]) == [0, 1, 2]
    first, man, last = (out.iloc[i] for i in range(3))
    # tau = (pi / 2) / (3 deg/s) = 90 / 3 = 30 s, centred on the corner at t = 100 s
    assert man["t_start"] == pytest.approx(85.0) and man["t_end"] == pytest.approx(115.0)
    assert man["turn_rate"] == pytest.approx(RATE)  # (pi / 2) / 30 s, counter-clockwise
    # each leg gives up 15 s: 15 s x 50 m/s = 750 m
    assert first["t_end"] == pytest.approx(85.0) and first["x_end"] == pytest.approx(4250.0)
    assert first["distance"] == pytest.approx(4250.0) and first["turn_rate"] == 0.0
    assert (man["x_start"], man["y_start"]) == pytest.approx((4250.0, 0.0))
    assert (man["x_end"], man["y_end"]) == pytest.approx((5000.0, 750.0))
    assert man["distance"] == pytest.approx(1500.0)  # (50 + 50) / 2 x 30 s
    assert (last["t_start"], last["x_start"], last["y_start"]) == pytest.approx(
        (115.0, 5000.0, 750.0))
    assert last["distance"] == pytest.approx(4250.0) and last["t_end"] == 200.0
    # times and ground distance of the trajectory are kept: 0 .. 200 s, 2 x 5000 m
    assert out["distance"].sum() == pytest.approx(10_000.0)
    assert out["t_start"].iloc[0] == 0.0 and out["t_end"].iloc[-1] == 200.0
    assert np.allclose(out["t_end"].iloc[:-1].to_numpy(), out["t_start"].iloc[1:].to_numpy())
    assert man["note"] == "" and (man["speed_start"], man["speed_end"]) == (50.0, 50.0)
    assert summary(out) == {"maneuvers": 1, "maneuvers_too_fast": 0}


def test_clockwise_turn_has_a_negative_rate():
    # east, then south (heading -90 deg): the same 30 s, turning clockwise; the corner of a
    # 45 deg turn takes 15 s
    out = add_maneuvers(table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 50, -90)),
                        ENV, None)
    assert out.iloc[1]["turn_rate"] == pytest.approx(-RATE)
    assert out.iloc[1]["t_end"] - out.iloc[1]["t_start"] == pytest.approx(30.0)
    out = add_maneuvers(table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 50, 45)),
                        ENV, None)
    assert out.iloc[1]["t_end"] - out.iloc[1]["t_start"] == pytest.approx(15.0)  # 45 / 3


def test_slowing_down_takes_the_deceleration():
    # 50 m/s then 40 m/s, both east: dV = -10 m/s at SHARE x 2 m/s^2 = 1.998 m/s^2:
    # tau = 10 / 1.998 = 5.005005 s, half 2.502503 s
    out = add_maneuvers(table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 40, 0)),
                        ENV, None)
    tau = 10.0 / (SHARE * DEC)
    half = tau / 2
    first, man, last = (out.iloc[i] for i in range(3))
    assert tau == pytest.approx(5.005005, rel=1e-6)
    assert (man["t_start"], man["t_end"]) == pytest.approx((100 - half, 100 + half))
    assert (man["speed_start"], man["speed_end"]) == (50.0, 40.0) and man["turn_rate"] == 0.0
    assert man["distance"] == pytest.approx(45.0 * tau)          # 225.23 m at the mean 45 m/s
    assert first["distance"] == pytest.approx(5000 - 50 * half)  # 4874.87 m
    assert last["distance"] == pytest.approx(4000 - 40 * half)   # 3899.90 m
    assert man["x_start"] == pytest.approx(5000 - 50 * half)
    assert man["x_end"] == pytest.approx(5000 + 40 * half) == last["x_start"]
    # 4874.87 + 225.23 + 3899.90 = 9000 m, the trajectory's 5000 + 4000
    assert out["distance"].sum() == pytest.approx(9000.0)
    assert summary(out) == {"maneuvers": 1, "maneuvers_too_fast": 0}


def test_speeding_up_takes_the_acceleration():
    # 40 then 50 m/s: dV = 10 m/s at SHARE x 1 m/s^2: tau = 10 / 0.999 = 10.01001 s
    out = add_maneuvers(table(leg(1, 0, 100, 0, 0, 40, 0), leg(1, 100, 200, 4000, 0, 50, 0)),
                        ENV, None)
    man = out.iloc[1]
    assert man["t_end"] - man["t_start"] == pytest.approx(10.0 / SHARE, rel=1e-8)
    assert out["distance"].sum() == pytest.approx(9000.0)


def test_turn_and_speed_change_take_the_longer():
    # east 50 m/s, then north 40 m/s: the turn needs 30 s, the deceleration 5.0 s: 30 s
    out = add_maneuvers(table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 40, 90)),
                        ENV, None)
    man = out.iloc[1]
    assert man["t_end"] - man["t_start"] == pytest.approx(30.0)
    assert man["distance"] == pytest.approx(45.0 * 30.0)  # mean ground speed 45 m/s
    # the legs give 15 s each: 5000 - 750 and 4000 - 600; total 9000 m kept
    assert out.iloc[0]["distance"] == pytest.approx(4250.0)
    assert out.iloc[2]["distance"] == pytest.approx(3400.0)
    assert out["distance"].sum() == pytest.approx(9000.0)


def test_the_turn_is_timed_in_the_air_frame():
    # a westerly of 10 m/s blows towards +x: wind (10, 0). Ground: east at 50 m/s, then north
    # at 50 m/s. Air: (50 - 10, 0) = (40, 0), then (0 - 10, 50) = (-10, 50), |.| = 50.99 m/s.
    # The air heading turns by atan2(50, -10) = 101.31 deg: 101.31 / 3 = 33.77 s (the speed-up
    # 40 -> 50.99 m/s at 0.999 m/s^2 would take 11.0 s, less). In calm air it is 30 s.
    wind = field_of(Wind(speed=10.0, direction=math.radians(270)))
    out = add_maneuvers(table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 50, 90)),
                        ENV, wind)
    man = out.iloc[1]
    air_turn = math.atan2(50, -10)
    tau = air_turn / RATE
    assert math.degrees(air_turn) == pytest.approx(101.31, abs=0.01)
    assert man["t_end"] - man["t_start"] == pytest.approx(tau)       # 33.77 s
    # the row's heading (the ground track's) turns by 90 deg over those 33.77 s
    assert man["turn_rate"] == pytest.approx((math.pi / 2) / tau)
    assert out["distance"].sum() == pytest.approx(10_000.0)


def test_a_leg_too_short_for_the_turn_is_flown_faster_and_noted():
    # east 100 s, north 10 s (500 m), west 100 s: each corner needs 90 / 3 = 30 s but has
    # room for min(100, 10) = 10 s. Both maneuvers take 10 s, turning at (pi/2) / 10 s =
    # 9 deg/s, three times the envelope's; the 10 s leg gives 5 s to each and is gone.
    seg = table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 110, 5000, 0, 50, 90),
                leg(1, 110, 210, 5000, 500, 50, 180))
    out = add_maneuvers(seg, ENV, None)
    assert len(out) == 4 and list(out["seq"]) == [0, 1, 2, 3]
    m1, m2 = out.iloc[1], out.iloc[2]
    assert (m1["t_start"], m1["t_end"], m2["t_start"], m2["t_end"]) == pytest.approx(
        (95.0, 105.0, 105.0, 115.0))
    assert m1["turn_rate"] == pytest.approx(math.radians(9.0))
    assert m2["turn_rate"] == pytest.approx(math.radians(9.0))
    # continuous: the first ends, and the second starts, half-way up the 500 m leg
    assert (m1["x_end"], m1["y_end"]) == pytest.approx((5000.0, 250.0))
    assert (m2["x_start"], m2["y_start"]) == pytest.approx((5000.0, 250.0))
    for m in (m1, m2):
        assert m["note"] == "maneuver faster than the envelope allows: it needs 30.0 s"
    # 4750 + 500 + 500 + 4750 = 10500 m: 5000 + 500 + 5000
    assert out["distance"].sum() == pytest.approx(10_500.0)
    assert summary(out) == {"maneuvers": 2, "maneuvers_too_fast": 2}


def test_only_between_cruise_legs_of_one_mission():
    # mission 1: two straight legs at the same speed (no velocity change: no maneuver);
    # mission 2's cruise, turned 90 deg, follows mission 1's rows (another aircraft: none);
    # its cruise ends in its descent, turning again (not a cruise leg: none)
    seg = table(leg(1, 0, 100, 0, 0, 50, 0), leg(1, 100, 200, 5000, 0, 50, 0),
                leg(2, 0, 100, 0, 0, 50, 90),
                leg(2, 100, 160, 0, 5000, 30, 180, kind="decel_descent"))
    out = add_maneuvers(seg, ENV, None)
    pd.testing.assert_frame_equal(out.drop(columns="turn_rate"), seg, check_dtype=False)
    assert (out["turn_rate"] == 0.0).all()
    assert summary(out) == {"maneuvers": 0, "maneuvers_too_fast": 0}
