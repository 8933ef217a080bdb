"""Observed-profile dilation: segments from an observed altitude and speed history, by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from uamsim.dilation import dilate
from uamsim.errors import InputError
from uamsim.performance.solver.evaluate import evaluate
from uamsim.vehicles import load_vehicle

# seven samples 10 s apart along +x; altitude from a pad at 400 m
X = [0.0, 0.0, 0.0, 200.0, 600.0, 1100.0, 1600.0]
H = [400.0, 420.0, 440.0, 450.0, 450.0, 450.0, 390.0]
V_STALL = 30.0  # m/s: the profile (uber_elevate) flies wing-borne from 1.2 v_stall = 36 m/s


def tables(takeoff: bool = True, landing: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    t = np.arange(7) * 10.0
    vx = np.r_[np.diff(X) / 10.0, 0.0]
    tr = pd.DataFrame({"flight_id": 3, "t": t, "x": X, "y": 0.0, "vx": vx, "vy": 0.0,
                       "altitude": H})
    fl = pd.DataFrame({"flight_id": [3], "origin_x": [0.0], "origin_y": [0.0],
                       "destination_x": [1600.0], "destination_y": [0.0],
                       "desired_departure": [0.0], "actual_departure": [0.0],
                       "arrival": [60.0], "status": ["finished"], "ideal_length": [1600.0],
                       "actual_length": [1600.0], "valid": [True], "layer": [0],
                       "cruise_altitude": [np.nan], "takeoff_observed": [takeoff],
                       "landing_observed": [landing], "origin_elevation": [400.0],
                       "destination_elevation": [390.0]})
    return tr, fl


def test_segments_follow_the_observed_history():
    tr, fl = tables()
    seg = dilate(tr, fl, "uber_elevate", V_STALL, seed=1, mode="observed").segments
    assert seg["mission_id"].tolist() == [3] * 6 and seg["seq"].tolist() == list(range(6))
    # altitude above the pad: 0, 20, 40, 50, 50, 50, -10 m
    np.testing.assert_allclose(seg["alt_start"], [0, 20, 40, 50, 50, 50])
    np.testing.assert_allclose(seg["alt_end"], [20, 40, 50, 50, 50, -10])
    # vertical speed from the altitude, constant per segment: dh / 10 s
    np.testing.assert_allclose(seg["vs_start"], [2, 2, 1, 0, 0, -6])
    np.testing.assert_allclose(seg["vs_end"], seg["vs_start"])
    # speeds at the samples: central differences |x[k+1] - x[k-1]| / 20 s, one-sided at the
    # ends: 0, 0, 10, 30, 45, 50, 50 m/s
    np.testing.assert_allclose(seg["speed_start"], [0, 0, 10, 30, 45, 50])
    np.testing.assert_allclose(seg["speed_end"], [0, 10, 30, 45, 50, 50])
    # distance = mean speed x 10 s
    np.testing.assert_allclose(seg["distance"], [0, 50, 200, 375, 475, 500])
    # kinds: hover below 2.5 m/s, wing-borne from 36 m/s, transition between
    assert seg["segment"].tolist() == ["hover_climb", "transition_climb", "transition_climb",
                                       "transition_climb", "cruise", "decel_descent"]
    assert (seg["flag"] == "").all()
    np.testing.assert_allclose(seg["heading"], 0.0)


def test_what_the_profile_cannot_represent_is_noted():
    tr, fl = tables(takeoff=False, landing=False)
    fl["origin_elevation"] = np.nan  # neither end observed: the lowest sample is 0 AGL
    fl["destination_elevation"] = np.nan
    result = dilate(tr, fl, "uber_elevate", V_STALL, seed=1, mode="observed")
    notes = result.segments["note"].tolist()
    assert "observed:takeoff_not_observed" in notes[0]
    assert "observed:landing_not_observed" in notes[-1]
    # -6 m/s = 1181 ft/min, beyond the profile's largest 500 + 75 ft/min
    assert "observed:vertical_speed_beyond_profile (1181 ft/min)" in notes[-1]
    assert all(n == "" for n in notes[1:-1])
    assert result.summary["notes"] == {"takeoff_not_observed": 1, "landing_not_observed": 1,
                                       "vertical_speed_beyond_profile": 1}
    # 0 AGL is the lowest sample, 390 m: the mission starts 10 m up and ends on it
    seg = result.segments
    assert seg["alt_start"].iloc[0] == pytest.approx(10.0)
    assert seg["alt_end"].iloc[-1] == pytest.approx(0.0)


def test_an_arrival_below_the_departure_pad_is_noted():
    tr, fl = tables(takeoff=True, landing=True)  # lands 10 m below the pad it left
    notes = dilate(tr, fl, "uber_elevate", V_STALL, seed=1, mode="observed").segments["note"]
    assert "observed:below_reference_elevation" in notes.iloc[-1]
    assert not notes.iloc[:-1].str.contains("below_reference").any()


def test_a_slow_down_between_wing_borne_segments_is_noted():
    tr, fl = tables()
    # x: the aircraft slows to 10 m/s in the middle: 0 400 900 1000 1100 1600 2100
    tr["x"] = [0.0, 400.0, 900.0, 1000.0, 1100.0, 1600.0, 2100.0]
    tr["altitude"] = 450.0
    seg = dilate(tr, fl, "uber_elevate", V_STALL, seed=1, mode="observed").segments
    rotor = seg["note"].str.contains("rotor_borne_en_route")
    assert seg["segment"].tolist()[0] == "cruise" and seg["segment"].tolist()[-1] == "cruise"
    assert rotor.any() and (seg.loc[rotor, "segment"].str.startswith("transition")).all()


def test_the_evaluator_flies_observed_segments():
    tr, fl = tables()
    seg = dilate(tr, fl, "uber_elevate", V_STALL, seed=1, mode="observed").segments
    res = evaluate(seg, load_vehicle("lift_cruise_cora"))
    assert len(res.mission_results) == 1
    assert res.mission_results["energy_used"].iloc[0] > 0
    assert res.mission_results["range"].iloc[0] == pytest.approx(1600.0)


def test_observed_mode_needs_observed_altitudes():
    tr, fl = tables()
    with pytest.raises(InputError, match="tracks import"):
        dilate(tr.drop(columns="altitude"), fl, "uber_elevate", V_STALL, seed=1,
               mode="observed")


def test_the_evaluation_takes_the_air_at_the_observed_altitude():
    # the pad is at 400 m MSL (the first sample): every segment's datum is 400 m, so the
    # altitude above sea level in the evaluation is the observed altitude itself (400 ... 390 m)
    tr, fl = tables()
    result = dilate(tr, fl, "uber_elevate", V_STALL, seed=1, mode="observed")
    np.testing.assert_allclose(result.segments["elevation"], 400.0)
    np.testing.assert_allclose(result.waypoints3d["z"] + result.waypoints3d["elevation"], H)
    ts = evaluate(result.segments, load_vehicle("lift_cruise_cora")).timeseries
    np.testing.assert_allclose(ts["altitude_msl"], ts["altitude"] + 400.0)
    # the hover climb's first point: 400 m MSL, ISA density 1.225 (1 - 2.2558e-5 x 400)^4.2559
    # = 1.1798 kg/m^3, 3.7 % below sea level's: the hover power rises by about half of that
    first = ts[ts["seq"] == 0].iloc[0]
    assert first["altitude_msl"] == pytest.approx(400.0)
    sea = result.segments.drop(columns="elevation")
    p_sea = evaluate(sea, load_vehicle("lift_cruise_cora")).timeseries.iloc[0]["power"]
    assert 1.01 < first["power"] / p_sea < 1.03
