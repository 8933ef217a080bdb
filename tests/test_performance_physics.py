"""Performance physics against hand calculations written out here (tests/hand_calc.py holds the
formulas; no call into the model for the expected values)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hand_calc import (
    G,
    cora_level_cruise,
    isa,
    lift_design,
    lift_design_current,
    lift_motor_by_hand,
    motor_constants,
    motor_point,
    rotor_hover_power,
    sizing_voltage_by_hand,
)
from synthetic_missions import FT, MPH, paper_mission

from uamsim.performance import evaluate, rotor
from uamsim.performance.motor import size_motor
from uamsim.performance.propeller import propeller_power
from uamsim.performance.solver.powertrain import powertrain
from uamsim.resources import resolve
from uamsim.vehicles import load_vehicle


def seg_row(kind: str, dur: float, h0: float, h1: float, u0: float, u1: float, w0: float,
            w1: float, mid: int = 0, seq: int = 0, t0: float = 0.0, flag: str = "") -> dict:
    d = 0.5 * (u0 + u1) * dur
    return {"mission_id": mid, "seq": seq, "segment": kind, "t_start": t0, "t_end": t0 + dur,
            "alt_start": h0, "alt_end": h1, "speed_start": u0, "speed_end": u1,
            "vs_start": w0, "vs_end": w1, "heading": 0.0, "distance": d, "x_start": 0.0,
            "y_start": 0.0, "x_end": d, "y_end": 0.0, "flag": flag, "note": ""}


@pytest.fixture(scope="module")
def cora():
    return load_vehicle("lift_cruise_cora")


@pytest.fixture(scope="module")
def multicopter():
    return load_vehicle("multicopter_suave")


def test_cora_pack_from_cells_by_hand(cora):
    """119s36p of the Tenpower INR21700-40TG (4.0 Ah, 3.6 / 4.2 / 2.5 V, 70 g, 20 mohm DC,
    35 A): 4284 cells, 61.69 kWh, 499.8 V max, 428.4 V nominal, 297.5 V cut-off, 299.9 kg,
    R = 119 x 0.020 / 36 = 0.06611 ohm, 36 x 35 A = 1260 A = 8.75 C of 144 Ah."""
    b = cora.battery
    assert b.max_energy / 3.6e6 == pytest.approx(4284 * 4.0 * 3.6 / 1000, rel=1e-9)
    assert (b.max_voltage, b.nominal_voltage, b.cutoff_voltage) == pytest.approx(
        (499.8, 428.4, 297.5))
    assert b.mass == pytest.approx(299.88)
    assert b.resistance == pytest.approx(0.0661111, rel=1e-5)
    assert b.capacity_ah == pytest.approx(144.0)
    assert b.max_c_rate == pytest.approx(8.75) and b.max_current == pytest.approx(1260.0)


def test_motor_sizing_voltage_by_hand(cora):
    """Lift motors: design point W/11 = 990.7 N at 500 ft/min, 20 ft, tip 221.2 m/s: shaft
    18.6 kW per rotor; the bus then draws 12 x 18.6 / (0.85 x 0.95) + 0.2 = 277 kW; at 10 %
    SOC the pack's V_oc is 119 x 4.2/4.1 x 3.545 = 432.3 V and R = 0.0661 x 1.182 = 0.0781 ohm,
    so the loaded bus is about 393 V."""
    pt = powertrain(cora)
    d = lift_design(cora)
    assert pt.lift.power_design == pytest.approx(d["p_d"], rel=1e-4)
    v_hand = sizing_voltage_by_hand(cora, d["p_d"], cora.lift_group)
    assert pt.lift.sizing_voltage == pytest.approx(v_hand, rel=1e-4)
    assert 385 < v_hand < 400
    # the sized motor reaches the design point at that voltage with efficiency 0.85
    kv, res = motor_constants(0.85, v_hand, 4.0, d["omega_d"], d["p_d"])
    assert (pt.lift.motor.kv, pt.lift.motor.resistance) == pytest.approx((kv, res), rel=1e-4)
    # continuous current: the design-point current P / (eta V); peak 1.5x
    assert pt.lift.continuous_current == pytest.approx(d["p_d"] / (0.85 * v_hand), rel=1e-4)
    assert pt.lift.peak_current == pytest.approx(1.5 * pt.lift.continuous_current)


@pytest.mark.parametrize("name", ["lift_cruise_cora", "multicopter_suave"])
def test_hover_power_by_hand(name):
    """Hover at sea level, weight shared by the rotors: P = kappa T v_h + profile power at the
    fixed-pitch tip speed (design thrust coefficient kept: Omega R = tip_d sqrt(T rho_d /
    (T_d rho))); each motor as sized by hand; bus power n V i / eta_ESC plus avionics."""
    v = load_vehicle(name)
    g = v.lift_group
    seg = pd.DataFrame([seg_row("hover_climb", 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)])
    res = evaluate(seg, v)
    d = lift_design(v)
    rho, _ = isa(0.0)
    t = v.mass.takeoff * G / g.count
    tip = d["tip_d"] * math.sqrt(t / d["t_d"] * d["rho_d"] / rho)
    p_shaft = rotor_hover_power(t, rho, d["area"], tip, g.solidity, g.blade_cd0,
                                g.induced_power_factor)
    volts = sizing_voltage_by_hand(v, d["p_d"], g)
    kv, r = motor_constants(g.motor.efficiency, volts, g.motor.no_load_current, d["omega_d"],
                            d["p_d"])
    i, vm = motor_point(kv, r, g.motor.no_load_current, tip / g.radius, p_shaft)
    p_hand = g.count * vm * i / g.motor.esc_efficiency + v.loads.total
    assert np.allclose(res.timeseries["power"], p_hand, rtol=0.002)
    if name == "lift_cruise_cora":
        assert 200e3 <= p_hand <= 260e3
    assert res.segment_results["feasible"].all()
    assert (res.timeseries["forward_throttle"] == 0).all()


def test_cruise_110mph_1500ft(cora):
    """Level at 110 mph, 1500 ft, by hand (hand_calc.cora_level_cruise): SUAVE's polar,
    propeller power D (V + v_i) / FM, the blade-element propeller speed, the motor."""
    h, v = 1500 * FT, 110 * MPH
    seg = pd.DataFrame([seg_row("cruise", 60.0, h, h, v, v, 0.0, 0.0)])
    res = evaluate(seg, cora)
    c = cora_level_cruise(cora, h, v)
    assert c["k"] == pytest.approx(0.0576, rel=1e-3)
    p_model_prop = float(propeller_power(np.array(c["drag"]), np.array(v), np.array(c["rho"]),
                                         c["area"], 0.88))
    assert p_model_prop == pytest.approx(c["p_prop"], rel=1e-9)
    # fixed-pitch propeller speed from blade-element theory (tests/test_performance_propeller)
    assert 125 < c["omega"] < 140
    p_out = res.timeseries["power"].to_numpy()
    assert np.allclose(p_out, c["p_elec"], rtol=0.002)
    assert 70e3 <= p_out.mean() <= 95e3
    assert (res.timeseries["lift_throttle"] == 0).all()
    assert res.segment_results["feasible"].all()


def test_stall_below_and_above(cora):
    h = 1500 * FT
    rho, _ = isa(h)
    v_stall = math.sqrt(2 * cora.mass.takeoff * G / (rho * cora.wing.area * cora.wing.cl_max))
    rows = [seg_row("cruise", 30.0, h, h, 0.98 * v_stall, 0.98 * v_stall, 0, 0, mid=0),
            seg_row("cruise", 30.0, h, h, 1.02 * v_stall, 1.02 * v_stall, 0, 0, mid=1)]
    res = evaluate(pd.DataFrame(rows), cora).segment_results.set_index("mission_id")
    assert not res.loc[0, "feasible"] and res.loc[0, "reason"] == "stall"
    assert res.loc[0, "t_fail"] == 0.0
    assert res.loc[1, "feasible"], res.loc[1, "reason"]
    # stall margin (C_L,max - C_L) / C_L,max = 1 - (v_stall / v)^2
    assert res.loc[0, "margin_stall"] == pytest.approx(1 - 1 / 0.98**2, rel=1e-3)
    assert res.loc[1, "margin_stall"] == pytest.approx(1 - 1 / 1.02**2, rel=1e-3)


def test_stall_speed_paper_value(cora):
    v = cora.stall_speed(1000 * FT)
    assert v / MPH == pytest.approx(84.28, abs=0.02)
    rho, _ = isa(1000 * FT)
    assert v == pytest.approx(math.sqrt(2 * 1111.3 * G / (rho * 10.76 * 1.2)), rel=1e-4)


def test_throttles_zero_where_group_is_off(cora):
    seg = paper_mission(0, [(110 * MPH, 200.0)])
    res = evaluate(seg, cora)
    ts = res.timeseries
    wing_borne = ts["segment"].isin(["departure_terminal", "accel_climb", "cruise",
                                     "decel_descent", "arrival_terminal"])
    hover = ts["segment"].isin(["hover_climb", "hover_descent"])
    assert (ts.loc[wing_borne, "lift_throttle"] == 0).all()
    assert (ts.loc[wing_borne, "lift_motor_current"] == 0).all()
    assert (ts.loc[hover, "forward_throttle"] == 0).all()
    assert (ts.loc[hover, "lift_throttle"] > 0.3).all()
    assert (ts.loc[wing_borne & (ts["airspeed"] > 30), "forward_throttle"] > 0.1).all()
    sr = res.segment_results.set_index("segment")
    # a limit that does not apply has no margin
    assert np.isnan(sr.loc["cruise", "margin_lift_throttle"])
    assert np.isnan(sr.loc["hover_climb", "margin_stall"])
    assert np.isnan(sr.loc["hover_climb", "margin_forward_throttle"])


def test_overweight_fails_hover(cora):
    """At 2.2x the mass the lift motors run past throttle 1 (the first limit in priority) and
    past their continuous and peak currents; the binding (smallest) margin is the continuous
    current's."""
    heavy = cora.with_mass(2.2 * cora.mass.takeoff)
    seg = pd.DataFrame([seg_row("hover_climb", 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)])
    sr = evaluate(seg, heavy).segment_results.iloc[0]
    assert not sr["feasible"] and sr["reason"] == "lift_throttle"
    assert sr["margin_lift_throttle"] < 0 and sr["margin_lift_motor_current"] < 0
    assert sr["binding_limit"] == "lift_motor_continuous" and sr["binding_margin"] < -0.5
    assert evaluate(seg, cora).segment_results["feasible"].iloc[0]


def test_profile_flag_and_not_flown(cora):
    from uamsim.scenario import EvaluationConfig

    seg = paper_mission(0, [(110 * MPH, 100.0)])
    seg.loc[1, "flag"] = "speed_jump"
    res = evaluate(seg, cora, EvaluationConfig(continue_after_failure=False))
    sr = res.segment_results
    assert sr.loc[0, "feasible"]
    assert sr.loc[1, "reason"] == "profile:speed_jump"
    assert sr.loc[1, "t_fail"] == seg.loc[1, "t_start"]
    later = sr.loc[2:]
    assert (~later["feasible"]).all() and (later["reason"] == "not_flown").all()
    assert later["binding_margin"].isna().all() and (later["binding_limit"] == "").all()
    assert set(res.timeseries["seq"]) == {0, 1}
    mr = res.mission_results.iloc[0]
    assert mr["first_failed_segment"] == "transition_climb"
    assert mr["reason"] == "profile:speed_jump"
    assert np.isnan(mr["margin_reserve"])   # the mission did not reach its end
    # continue: later segments still flown and judged on their own
    res2 = evaluate(seg, cora)
    assert res2.segment_results.loc[2:, "feasible"].all()
    assert set(res2.timeseries["seq"]) == set(range(len(seg)))


def test_wingless_forward_flight_power(multicopter):
    """Level flight at 30 m/s: disc tilted along W + D, Glauert inflow, power kappa T v_i +
    T v_perp + profile power with the advance ratio, by hand."""
    h, v = 1500 * FT, 30.0
    seg = pd.DataFrame([seg_row("cruise", 30.0, h, h, v, v, 0.0, 0.0)])
    res = evaluate(seg, multicopter)
    rho, _ = isa(h)
    g = multicopter.lift_group
    weight = multicopter.mass.takeoff * G
    drag = 0.5 * rho * v**2 * multicopter.airframe.drag_area
    thrust = math.hypot(weight, drag) / g.count
    tilt = math.atan2(drag, weight)
    v_perp, v_par = v * math.sin(tilt), v * math.cos(tilt)
    area = math.pi * g.radius**2
    vh2 = thrust / (2 * rho * area)
    vi = math.sqrt(vh2)
    for _ in range(200):  # fixed-point on Glauert's equation
        vi = 0.5 * vi + 0.5 * vh2 / math.sqrt(v_par**2 + (v_perp + vi) ** 2)
    d = lift_design(multicopter)
    tip = d["tip_d"] * math.sqrt(thrust / d["t_d"] * d["rho_d"] / rho)
    p0 = g.solidity * 0.01 / 8 * rho * area * tip**3 * (1 + 4.65 * (v_par / tip) ** 2)
    p_shaft = thrust * (v_perp + 1.15 * vi) + p0
    volts = sizing_voltage_by_hand(multicopter, d["p_d"], g)
    kv, r = motor_constants(0.95, volts, 2.0, d["omega_d"], d["p_d"])
    i, vm = motor_point(kv, r, 2.0, tip / g.radius, p_shaft)
    p_hand = g.count * vm * i / 0.95 + 200.0
    assert np.allclose(res.timeseries["power"], p_hand, rtol=0.002)
    assert res.timeseries["pitch"].iloc[0] == pytest.approx(-tilt, rel=1e-4)
    assert multicopter.stall_speed(300.0) is None


def test_rotor_branches():
    thrust, rho, area = np.array(1000.0), np.array(1.225), 2.0
    vh = math.sqrt(1000.0 / (2 * 1.225 * 2.0))
    # climb: classical momentum result
    vc = 5.0
    vi = float(rotor.induced_velocity(thrust, rho, area, np.array(vc)))
    assert vi == pytest.approx(-vc / 2 + math.sqrt(vc**2 / 4 + vh**2), rel=1e-9)
    # windmill brake state, V_c = -3 v_h
    vi = float(rotor.induced_velocity(thrust, rho, area, np.array(-3 * vh)))
    assert vi == pytest.approx(vh * (1.5 - math.sqrt(2.25 - 1)), rel=1e-9)
    # vortex ring region: above the hover value, and the branches join within 3 %
    eps = 1e-7
    xs = np.array([-2 - eps, -2 + eps, -eps, eps, -1.0])
    lam = rotor.induced_velocity(np.full_like(xs, 1000.0), np.full_like(xs, 1.225), area,
                                 xs * vh) / vh
    assert abs(lam[0] - lam[1]) < 0.03
    assert abs(lam[2] - lam[3]) < 1e-4
    assert lam[4] > 1.2


def test_motor_sizing_reproduces_design_point():
    mc = size_motor(0.85, 375.0, 4.0, 260.0, 75.0)
    i = 75.0 * mc.kv + 4.0
    v = 260.0 / mc.kv + i * mc.resistance
    assert v == pytest.approx(375.0, rel=1e-9)
    assert 75.0 * 260.0 / (v * i) == pytest.approx(0.85, rel=1e-9)
    with pytest.raises(ValueError):
        size_motor(0.99, 375.0, 50.0, 260.0, 75.0)


def test_hover_descent_power_vortex_ring_fit_by_hand(cora):
    """Steady vertical descent at 300 ft/min near sea level: Leishman's empirical vortex-ring
    fit (sec. 2.14) divided by its kappa 1.15, then P = T (w + kappa v_i) + profile power;
    less power than hover."""
    w = -300 * FT / 60
    seg = pd.DataFrame([seg_row("hover_descent", 10.0, 15.0, 15.0, 0.0, 0.0, w, w)])
    res = evaluate(seg, cora)
    g = cora.lift_group
    rho, _ = isa(15.0)
    t = cora.mass.takeoff * G / g.count
    d = lift_design(cora)
    vh = math.sqrt(t / (2 * rho * d["area"]))
    x = w / vh
    lam = (1.15 - 1.125 * x - 1.372 * x**2 - 1.718 * x**3 - 0.655 * x**4) / 1.15
    tip = d["tip_d"] * math.sqrt(t / d["t_d"] * d["rho_d"] / rho)
    p0 = g.solidity * 0.01 / 8 * rho * d["area"] * tip**3
    p_shaft = t * (w + 1.15 * lam * vh) + p0
    volts = sizing_voltage_by_hand(cora, d["p_d"], g)
    kv, r = motor_constants(0.85, volts, 4.0, d["omega_d"], d["p_d"])
    i, vm = motor_point(kv, r, 4.0, tip / g.radius, p_shaft)
    p_hand = 12 * vm * i / 0.95 + 200.0
    assert np.allclose(res.timeseries["power"], p_hand, rtol=0.002)
    i_h, vm_h = motor_point(kv, r, 4.0, tip / g.radius,
                            rotor_hover_power(t, rho, d["area"], tip, g.solidity, 0.01, 1.15))
    assert (res.timeseries["power"] < 12 * vm_h * i_h / 0.95).all()
    assert 0.9 < lam < 1.2


# ---------------------------------------------------------------- motor and ESC limits
def cora_file(tmp_path, lift: dict[str, str] | None = None,
              forward: dict[str, str] | None = None):
    """The packaged Cora written as a vehicle file with ``key = value`` lines added to its
    lift and forward [rotors.motor] tables (keys the packaged file does not set)."""
    text = resolve("vehicles", "lift_cruise_cora").read_text(encoding="utf-8")
    head, lift_part, fwd_part = text.split("[rotors.motor]\n")
    for extra in (lift or {}), (forward or {}):
        assert not any(f"\n{k} =" in text for k in extra)
    lines = ["".join(f"{k} = {v}\n" for k, v in (d or {}).items()) for d in (lift, forward)]
    path = tmp_path / "cora_limits.toml"
    path.write_text(head + "[rotors.motor]\n" + lines[0] + lift_part + "[rotors.motor]\n"
                    + lines[1] + fwd_part, encoding="utf-8")
    return load_vehicle(path)


def _hover(dur: float = 10.0) -> pd.DataFrame:
    return pd.DataFrame([seg_row("hover_climb", dur, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)])


def test_hover_motor_current_and_margins_by_hand(cora):
    """Hover at sea level: each lift rotor carries W/12 = 1111.3 x 9.807 / 12 = 908 N (design
    point W/11 = 991 N at 500 ft/min, 20 ft). Current i = Q Kv + i0 of the motor sized by hand
    (hand_calc.lift_motor_by_hand: about 48.6 A); the continuous rating is the design-point
    current P_d / (eta V_n) = 18.6 kW / (0.85 x 393 V) = 55.8 A, the peak 1.5 x 55.8 =
    83.7 A. Constant current, so the RMS is i: continuous margin 1 - 48.6 / 55.8 = 0.13,
    peak margin 1 - 48.6 / 83.7 = 0.42; no ESC rating in the file: no ESC margin."""
    i, _ = lift_motor_by_hand(cora, cora.mass.takeoff * G / 12, isa(0.0)[0])
    i_cont = lift_design_current(cora)
    assert 45 < i < 52 and 54 < i_cont < 58   # the magnitudes stated above
    res = evaluate(_hover(), cora)
    sr = res.segment_results.iloc[0]
    assert np.allclose(res.timeseries["lift_motor_current"], i, rtol=1e-3)
    assert sr["margin_lift_motor_continuous"] == pytest.approx(1 - i / i_cont, rel=1e-3)
    assert sr["margin_lift_motor_current"] == pytest.approx(1 - i / (1.5 * i_cont), rel=1e-3)
    assert np.isnan(sr["margin_lift_esc_current"])
    assert sr["feasible"] and sr["binding_limit"] == "lift_motor_continuous"


def test_continuous_margin_is_the_rms_and_peak_the_largest_current(cora):
    """Hover climb accelerating from 0 to 500 ft/min (2.54 m/s) in 4 s: thrust per rotor
    m (g + a_z) / 12 with a_z = 0.635 m/s^2 is constant, the climb speed w = a_z t grows, so
    the power T (w + kappa v_i) + P0 and the current grow along the segment. At the 9 points
    t_k = k/2 s (h_k = a_z t_k^2 / 2): continuous margin 1 - I_rms / I_cont with
    I_rms^2 = trapezoid of i^2 over 4 s; peak margin 1 - max i / (1.5 I_cont)."""
    dur, w1 = 4.0, 500 * FT / 60
    az = w1 / dur
    seg = pd.DataFrame([seg_row("hover_climb", dur, 0.0, 0.5 * az * dur**2, 0.0, 0.0, 0.0,
                                w1)])
    res = evaluate(seg, cora)
    t = np.linspace(0.0, dur, 9)
    thrust = cora.mass.takeoff * (G + az) / 12
    i = np.array([lift_motor_by_hand(cora, thrust, isa(0.5 * az * tk**2)[0], az * tk)[0]
                  for tk in t])
    assert np.allclose(res.timeseries["lift_motor_current"], i, rtol=1e-3)
    rms = math.sqrt(np.sum(0.5 * (i[1:] ** 2 + i[:-1] ** 2) * np.diff(t)) / dur)
    i_cont = lift_design_current(cora)
    sr = res.segment_results.iloc[0]
    assert sr["margin_lift_motor_continuous"] == pytest.approx(1 - rms / i_cont, rel=1e-3)
    assert sr["margin_lift_motor_current"] == pytest.approx(1 - i.max() / (1.5 * i_cont),
                                                            rel=1e-3)
    # the test tells the RMS from the largest and the first current
    assert abs(rms - i.max()) > 0.01 * rms and abs(rms - i[0]) > 0.01 * rms


@pytest.mark.parametrize("ratio, feasible", [(0.95, False), (1.05, True)])
def test_lift_esc_rating_from_the_vehicle_file(cora, tmp_path, ratio, feasible):
    """An ESC rated below the hover current (48.6 A by hand, above) fails the hover at its
    first point with reason lift_esc_current, margin 1 - i / I_esc = 1 - 1 / 0.95 = -0.053;
    rated 5 % above it the hover is feasible with margin 1 - 1 / 1.05 = 0.048. Motor limits
    (throttle 0.80, 83.7 A peak) are not reached, so the ESC is the first limit broken."""
    i, _ = lift_motor_by_hand(cora, cora.mass.takeoff * G / 12, isa(0.0)[0])
    esc = round(ratio * i, 2)
    v = cora_file(tmp_path, lift={"esc_max_current": f'"{esc} A"'})
    assert v.lift_group.motor.esc_max_current == esc
    sr = evaluate(_hover(), v).segment_results.iloc[0]
    assert sr["margin_lift_esc_current"] == pytest.approx(1 - i / esc, rel=1e-2)
    assert sr["feasible"] == feasible
    if not feasible:
        assert sr["reason"] == "lift_esc_current" and sr["t_fail"] == 0.0
        assert sr["binding_limit"] == "lift_esc_current"
    else:
        assert sr["reason"] == ""


def test_lift_peak_and_continuous_ratings_from_the_vehicle_file(cora, tmp_path):
    """Hover current i = 48.6 A (by hand). With continuous_current = i / 1.6 = 30.4 A the
    peak is 1.5 x 30.4 = 45.6 A < i: reason lift_motor_current (a point limit, before the
    per-segment continuous one), margin 1 - 1.6 / 1.5 = -0.067. With continuous_current =
    i / 1.2 = 40.5 A the peak 60.7 A holds (margin 1 - 1.2 / 1.5 = 0.2) but the RMS does not:
    reason lift_motor_continuous, margin 1 - 1.2 = -0.2, t_fail the segment's end."""
    i, _ = lift_motor_by_hand(cora, cora.mass.takeoff * G / 12, isa(0.0)[0])
    peak = cora_file(tmp_path, lift={"continuous_current": f'"{i / 1.6:.4f} A"'})
    sr = evaluate(_hover(), peak).segment_results.iloc[0]
    assert not sr["feasible"] and sr["reason"] == "lift_motor_current"
    assert sr["t_fail"] == 0.0
    assert sr["margin_lift_motor_current"] == pytest.approx(1 - 1.6 / 1.5, abs=1e-3)
    cont = cora_file(tmp_path, lift={"continuous_current": f'"{i / 1.2:.4f} A"'})
    sr = evaluate(_hover(), cont).segment_results.iloc[0]
    assert not sr["feasible"] and sr["reason"] == "lift_motor_continuous"
    assert sr["t_fail"] == 10.0
    assert sr["margin_lift_motor_current"] == pytest.approx(1 - 1.2 / 1.5, abs=1e-3)
    assert sr["margin_lift_motor_continuous"] == pytest.approx(1 - 1.2, abs=1e-3)


@pytest.mark.parametrize("field, reason, ratio", [
    ("continuous_current", "forward_motor_current", 1.6),   # peak 1.5 / 1.6 of the current
    ("esc_max_current", "forward_esc_current", 1 / 0.95),   # ESC 0.95 of the current
])
def test_forward_motor_ratings_from_the_vehicle_file(cora, tmp_path, field, reason, ratio):
    """Cruise at 110 mph, 1500 ft: the propeller motor's current by hand
    (hand_calc.cora_level_cruise: D = 1.26 kN, shaft power D (V + v_i) / 0.88 = 74 kW,
    i = Q Kv + i0 = 226 A). The default continuous rating is its design-point current
    P_d / (0.95 V_n) = 500 A (3054 N at 110 mph, 1000 ft), and the margins follow it:
    1 - 226 / 500 = 0.55 continuous, 1 - 226 / 750 = 0.70 peak; a peak (1.5 x continuous)
    or an ESC rating in the file below the cruise current fails the cruise with that limit's
    reason, margin 1 - 1.6 / 1.5 = -0.067 or 1 - 1 / 0.95 = -0.053."""
    h, v = 1500 * FT, 110 * MPH
    seg = pd.DataFrame([seg_row("cruise", 60.0, h, h, v, v, 0.0, 0.0)])
    c = cora_level_cruise(cora, h, v)
    assert 220 < c["i"] < 232 and 490 < c["design_current"] < 510   # as stated above
    sr = evaluate(seg, cora).segment_results.iloc[0]
    assert sr["margin_forward_motor_continuous"] == pytest.approx(
        1 - c["i"] / c["design_current"], rel=1e-2)
    assert sr["margin_forward_motor_current"] == pytest.approx(
        1 - c["i"] / (1.5 * c["design_current"]), rel=1e-2)
    limited = cora_file(tmp_path, forward={field: f'"{c["i"] / ratio:.4f} A"'})
    sr = evaluate(seg, limited).segment_results.iloc[0]
    assert not sr["feasible"] and sr["reason"] == reason and sr["t_fail"] == 0.0
    expect = 1 - 1.6 / 1.5 if reason == "forward_motor_current" else 1 - 1 / 0.95
    assert sr[f"margin_{reason}"] == pytest.approx(expect, abs=2e-3)
    assert np.isnan(sr["margin_lift_motor_current"])   # lift rotors stopped in cruise
