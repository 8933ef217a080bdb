"""Wind and temperature: the wind field (hand calculations), its file validated, the missions'
airspeed and ground speed in a headwind, the load factor of a turn, ISA + dT."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hand_calc import G, cora_level_cruise, isa

from uamsim import atmosphere
from uamsim.dilation import air, dilate
from uamsim.dilation.dilate import draw_values
from uamsim.dilation.profile import load_profile, resolve_profile
from uamsim.errors import InputError
from uamsim.performance import evaluate, trim
from uamsim.scenario import Wind, scenario_from_dict
from uamsim.vehicles import load_vehicle
from uamsim.weather import field_of

CORA = load_vehicle("lift_cruise_cora")
H1500 = 457.2


# ---------------------------------------------------------------- the field
def test_steady_wind_blows_from_its_direction():
    w = field_of(Wind(speed=10.0, direction=math.radians(270)))  # a westerly
    assert w.at(0.0, 0.0, 300.0) == pytest.approx([10.0, 0.0])  # towards the east
    w = field_of(Wind(speed=10.0, direction=math.radians(45)))  # from the north-east
    assert w.at(0.0, 0.0, 0.0) == pytest.approx([-10 / math.sqrt(2), -10 / math.sqrt(2)])


def test_power_law_by_hand():
    w = field_of(Wind(speed=5.0, direction=math.radians(270), shear_exponent=1 / 7,
                      reference_altitude=10.0))
    # W(h) = 5 m/s (457.2 / 10)^(1/7) = 5 x 1.7263 = 8.632 m/s; zero at the ground
    assert w.at(0.0, 0.0, H1500)[0] == pytest.approx(5 * 45.72 ** (1 / 7), rel=1e-12)
    assert w.at(0.0, 0.0, 0.0) == pytest.approx([0.0, 0.0])


def test_levels_are_interpolated_as_vectors():
    w = field_of(Wind(levels=[{"altitude": 0, "speed": 0, "direction": 0},
                              {"altitude": 1000, "speed": 10, "direction": "0 deg"}]))
    # from the north at 10 m/s at 1000 m: (0, -10); a quarter of it at 250 m; held above
    assert w.at(0.0, 0.0, 250.0) == pytest.approx([0.0, -2.5])
    assert w.at(0.0, 0.0, 3000.0) == pytest.approx([0.0, -10.0])


def grid_file(tmp_path, rows, name="wind.csv"):
    path = tmp_path / name
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def test_grid_is_bilinear_and_held_outside(tmp_path):
    corners = [{"x": x, "y": y, "u": x * y / 1e5, "v": 1.0} for x in (0, 1000) for y in (0, 1000)]
    w = field_of(Wind(file=str(grid_file(tmp_path, corners))))
    # u is 10 m/s at (1000, 1000) and 0 at the other corners: bilinear 10 x 0.25 x 0.5 = 1.25
    assert w.at(250.0, 500.0, 300.0) == pytest.approx([1.25, 1.0])
    assert w.at(5000.0, 5000.0, 300.0) == pytest.approx([10.0, 1.0])  # the edge value
    assert not w.uniform and w.max_speed == pytest.approx(math.hypot(10.0, 1.0))


def test_grid_by_altitude_only_is_a_table(tmp_path):
    rows = [{"x": 0, "y": 0, "altitude": h, "u": h / 100, "v": 0.0} for h in (0, 500)]
    w = field_of(Wind(file=str(grid_file(tmp_path, rows))))
    assert w.uniform and w.at(123.0, 456.0, 250.0) == pytest.approx([2.5, 0.0])


@pytest.mark.parametrize("rows, words", [
    ([{"x": 0, "y": 0, "u": 1}], "missing column(s) v"),
    ([{"x": 0, "y": 0, "u": 1, "v": 1}, {"x": 1, "y": 1, "u": 1, "v": 1}],
     "not a regular grid"),
    ([{"x": 0, "y": 0, "u": 1, "v": 1}, {"x": 0, "y": 0, "u": 2, "v": 1},
      {"x": 1, "y": 0, "u": 1, "v": 1}], "not a regular grid"),
    ([{"x": 0, "y": 0, "u": float("nan"), "v": 1}], "row 1: not a finite number"),
    ([{"x": 0, "y": 0, "u": 1, "v": 1, "w": 0}], "unknown column(s) w"),
    ([{"x": 0, "y": 0, "u": "calm", "v": 1}], "every value must be a number"),
])
def test_bad_grid_files(tmp_path, rows, words):
    path = grid_file(tmp_path, rows)
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")) as err:
        field_of(Wind(file=str(path)))
    assert str(path) in str(err.value)


def test_wind_sources_are_one():
    with pytest.raises(InputError, match="weather.wind: give one of speed, levels or file"):
        scenario_from_dict({"weather": {"wind": {"speed": 5, "file": "w.csv"}}})
    with pytest.raises(InputError, match="shear_exponent scales a wind speed"):
        scenario_from_dict({"weather": {"wind": {"shear_exponent": 0.14}}})


# ---------------------------------------------------------------- ISA + dT
def test_hot_day_density_by_hand():
    rho_isa, _ = isa(H1500)
    t_isa = 288.15 - 0.0065 * H1500                     # 285.18 K
    p = rho_isa * 287.05287 * t_isa                     # the standard pressure there
    # a day 20 K warmer: same pressure, rho = p / (R (T + 20)) = 1.0908 kg/m^3
    assert float(atmosphere.density(H1500, 20.0)) == pytest.approx(
        p / (287.05287 * (t_isa + 20.0)), rel=2e-5)
    assert float(atmosphere.speed_of_sound(H1500, 20.0)) == pytest.approx(
        math.sqrt(1.4 * 287.05287 * (t_isa + 20.0)), rel=1e-6)
    assert float(atmosphere.density(H1500)) == float(atmosphere.density(H1500, 0.0))


# ---------------------------------------------------------------- missions in a headwind
def eastbound(ground_speed: float, legs: int = 60, dt: float = 10.0):
    """One finished flight flying east at ``ground_speed`` (trajectory and flights tables)."""
    t = np.arange(legs + 1) * dt
    x = ground_speed * t
    traj = pd.DataFrame({"flight_id": 0, "t": t, "x": x, "y": 0.0,
                         "vx": np.r_[np.full(legs, ground_speed), 0.0], "vy": 0.0})
    flights = pd.DataFrame({"flight_id": [0], "origin_x": [0.0], "origin_y": [0.0],
                            "destination_x": [x[-1]], "destination_y": [0.0],
                            "status": ["finished"], "cruise_altitude": [np.nan]})
    return traj, flights


def test_headwind_cruise_airspeed_power_and_ground_speed():
    wind = field_of(Wind(speed=10.0, direction=math.radians(90)))  # from the east: a headwind
    traj, flights = eastbound(35.0)
    res = dilate(traj, flights, "uber_elevate", CORA, 1, randomize=False, wind=wind)
    seg = res.segments
    cruise = seg[seg.segment == "cruise"]
    # the ground speed is the trajectory's: 35 m/s for the 600 s it flew
    assert cruise.speed_start.tolist() == pytest.approx([35.0])
    assert float((cruise.t_end - cruise.t_start).iloc[0]) == pytest.approx(600.0)
    assert cruise.wind_x_start.tolist() == pytest.approx([-10.0])
    # the procedures fly their airspeed: 1.2 v_stall at 300 ft, 10 m/s less over the ground
    rho300, _ = isa(300 * 0.3048)
    v_term = 1.2 * math.sqrt(2 * CORA.weight / (rho300 * 10.76 * 1.2))   # 44.74 m/s
    term = seg[seg.segment == "departure_terminal"]
    assert float(term.speed_start.iloc[0]) == pytest.approx(v_term - 10.0, rel=1e-4)

    ev = evaluate(seg, CORA)
    ts = ev.timeseries
    # airspeed = |ground velocity - wind| = |35 - (-10)| = 45 m/s in the cruise
    cr = ts[ts.segment == "cruise"]
    assert cr.airspeed.to_numpy() == pytest.approx(45.0)
    dt_ = ts[ts.segment == "departure_terminal"]
    assert dt_.airspeed.to_numpy() == pytest.approx(v_term, rel=1e-4)
    # the power is that of flying 45 m/s through calm air at the same altitude ...
    calm = cruise.drop(columns=[c for c in cruise.columns if c.startswith("wind_")]).copy()
    calm[["speed_start", "speed_end"]] = 45.0
    calm["t_end"] = calm.t_start + 600.0 * 35.0 / 45.0
    p_calm = evaluate(calm, CORA).timeseries.power.to_numpy()
    assert cr.power.to_numpy() == pytest.approx(p_calm, rel=1e-12)
    # ... with the drag of the hand calculation: q = 1/2 rho V^2, C_L = W / (q S),
    # C_D = 0.0286 + 0.0243 + k C_L^2 (k = 0.05761); the propeller gives T = D
    rho, _ = isa(H1500)
    q = 0.5 * rho * 45.0**2                      # 1186.8 Pa
    cl = CORA.weight / (q * 10.76)                # 0.8535
    k = 1 / (math.pi * 10.76 * 0.636) + 0.388 * 0.0286
    drag = q * 10.76 * (0.0529 + k * cl**2)       # 12 769 x 0.09487 = 1211 N
    t = trim.wingborne(CORA, np.array([rho]), np.array([45.0]), np.zeros(1), np.zeros(1),
                       np.zeros(1))
    assert float(t.fwd_thrust[0]) == pytest.approx(drag, rel=1e-4)
    # ... and the electrical power of the whole chain by hand at the 45 m/s airspeed
    # (tests/hand_calc.cora_level_cruise): propeller D (V + v_i) / 0.88, its fixed-pitch
    # speed, the motor sized at the minimum-SOC bus, V i / 0.95 + 200 W of avionics
    hand = cora_level_cruise(CORA, H1500, 45.0)
    assert hand["drag"] == pytest.approx(drag, rel=1e-12)
    assert cr.power.to_numpy() == pytest.approx(hand["p_elec"], rel=1e-4)   # 72.26 kW
    # the ground speed would give another power: 35 m/s through calm air needs 62.96 kW
    # by the same hand chain (a different point of the polar: more induced drag, less
    # parasite, a slower propeller), 13 % less
    assert cora_level_cruise(CORA, H1500, 35.0)["p_elec"] < 0.9 * hand["p_elec"]


def test_turn_power_is_the_load_factors():
    # a level turn at 45 m/s and 0.1 rad/s: tan(phi) = V omega / g = 4.5 / 9.80665 = 0.4589,
    # n = sqrt(1 + 0.4589^2) = 1.1003 (phi = 24.6 deg)
    v, omega = 45.0, 0.1
    n = math.sqrt(1 + (v * omega / G) ** 2)
    rho, _ = isa(H1500)
    q = 0.5 * rho * v**2
    k = 1 / (math.pi * 10.76 * 0.636) + 0.388 * 0.0286
    cl = n * CORA.weight / (q * 10.76)                    # 0.9390, up from 0.8534
    drag = q * 10.76 * (0.0529 + k * cl**2)               # 1324 N, up from 1211 N
    t = trim.wingborne(CORA, np.array([rho]), np.array([v]), np.zeros(1), np.zeros(1),
                       np.zeros(1), np.array([v * omega]))
    assert float(t.cl[0]) == pytest.approx(cl, rel=1e-9)
    assert float(t.fwd_thrust[0]) == pytest.approx(drag, rel=1e-9)
    # through the evaluation: a turning cruise row costs what straight flight at n times the
    # weight costs (same q, C_L, drag, thrust; the powertrain as designed)
    row = {"mission_id": 0, "seq": 0, "segment": "cruise", "t_start": 0.0, "t_end": 30.0,
           "alt_start": H1500, "alt_end": H1500, "speed_start": v, "speed_end": v,
           "vs_start": 0.0, "vs_end": 0.0, "heading": 0.0, "distance": 30 * v,
           "x_start": 0.0, "y_start": 0.0, "x_end": 30 * v, "y_end": 0.0, "flag": "",
           "note": ""}
    turning = pd.DataFrame([{**row, "turn_rate": omega}])
    straight = pd.DataFrame([row])
    p_turn = evaluate(turning, CORA).timeseries.power.to_numpy()
    heavy = CORA.with_mass(n * CORA.mass.takeoff)
    p_heavy = evaluate(straight, heavy).timeseries.power.to_numpy()
    p_level = evaluate(straight, CORA).timeseries.power.to_numpy()
    assert p_turn == pytest.approx(p_heavy, rel=1e-12)
    assert np.all(p_turn > p_level)


def test_the_evaluation_flies_the_days_air():
    traj, flights = eastbound(45.0)
    seg = dilate(traj, flights, "uber_elevate", CORA, 1, randomize=False).segments
    cruise = seg[seg.segment == "cruise"]
    res = evaluate(cruise, CORA, temperature_offset=25.0).segment_results
    # on a day 25 K warmer: rho = p_ISA / (R (T_ISA + 25)) = 1.0702 kg/m^3 at 1500 ft,
    # C_L = W / (q S) = 0.9349 at 45 m/s, stall margin (1.2 - C_L) / 1.2 = 0.2209
    rho_isa, _ = isa(H1500)
    t_isa = 288.15 - 0.0065 * H1500
    rho = rho_isa * t_isa / (t_isa + 25.0)
    cl = CORA.weight / (0.5 * rho * 45.0**2 * 10.76)
    assert float(res.margin_stall.iloc[0]) == pytest.approx((1.2 - cl) / 1.2, rel=1e-4)


def test_the_profiles_v_stall_is_the_days():
    from uamsim.dilation import stage

    sc = scenario_from_dict({"weather": {"temperature_offset": "20 K"}})
    v = stage.vehicle_of(sc, stage.profile_of(sc))
    # at the profile's 300 ft: rho = p_ISA / (R (T_ISA + 20)), v_stall = sqrt(2 W / (rho S 1.2))
    h = 300 * 0.3048
    rho_isa, _ = isa(h)
    t_isa = 288.15 - 0.0065 * h
    rho = rho_isa * t_isa / (t_isa + 20.0)
    assert v.stall_speed(h) == pytest.approx(math.sqrt(2 * CORA.weight / (rho * 10.76 * 1.2)),
                                             rel=1e-4)
    assert v.stall_speed(h) > CORA.stall_speed(h)


def test_arrival_airspeeds_take_the_wind_above_the_destination():
    # vertiports 300 m apart in elevation: the cruise, 457.2 m above the origin, is 757.2 m
    # above the destination, where the arrival segments start (uamsim.dilation.terminal). A
    # wind growing linearly from calm at 0 m to a 20 m/s westerly at 1000 m is 15.144 m/s
    # there (not the 9.144 m/s at 457.2 m); a first arrival segment restarting at 40 m/s
    # airspeed, flown east (a tailwind), is 40 + 15.144 = 55.144 m/s over the ground
    rp = resolve_profile(load_profile("uber_elevate"), 37.0)
    ci = rp.cruise_index
    vals = draw_values(rp, np.array([1]), 0, randomize=False)
    vals["speed_start"][:, ci + 1] = 40.0
    wind = field_of(Wind(levels=[{"altitude": 0.0, "speed": 0.0, "direction": 0.0},
                                 {"altitude": 1000.0, "speed": 20.0,
                                  "direction": math.radians(270)}]))
    cruise, zero, xy = np.array([H1500]), np.zeros(1), np.zeros((1, 2))
    got = air.profile_ground_speeds(vals, rp, cruise, zero, zero, xy, xy, wind,
                                    after=cruise + 300.0)
    assert got["speed_start"][0, ci + 1] == pytest.approx(55.144, abs=1e-9)
    same_datum = air.profile_ground_speeds(vals, rp, cruise, zero, zero, xy, xy, wind)
    assert same_datum["speed_start"][0, ci + 1] == pytest.approx(49.144, abs=1e-9)
