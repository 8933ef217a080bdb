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
    """Level at 110 mph, 1500 ft: C_L = W / (q S), C_D = 0.0286 + 0.0243 + k C_L^2 with
    k = 1 / (pi 10.76 0.636) + 0.388 x 0.0286 = 0.0576 (SUAVE's polar); propeller power
    D (V + v_i) / FM; the blade-element propeller speed; the motor by hand."""
    h, v = 1500 * FT, 110 * MPH
    seg = pd.DataFrame([seg_row("cruise", 60.0, h, h, v, v, 0.0, 0.0)])
    res = evaluate(seg, cora)
    hand = cora_level_cruise(cora, h, v)
    assert hand["k"] == pytest.approx(0.0576, rel=1e-3)
    p_model_prop = float(propeller_power(np.array(hand["drag"]), np.array(v),
                                         np.array(hand["rho"]), hand["area"], 0.88))
    assert p_model_prop == pytest.approx(hand["p_prop"], rel=1e-9)
    # fixed-pitch propeller speed from blade-element theory (tests/test_performance_propeller)
    assert 125 < hand["omega"] < 140
    p_elec = hand["p_elec"]
    p_out = res.timeseries["power"].to_numpy()
    assert np.allclose(p_out, p_elec, rtol=0.002)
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
