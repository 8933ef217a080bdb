"""uamsim against SUAVE on the paper's aircraft.

Reference values: SUAVE develop at its September 2021 state (the paper's era), run on its
Stopped_Rotor regression vehicle (suavecode/SUAVE regression/scripts/Vehicles/
Stopped_Rotor.py; 300 kg / 300 Wh/kg / 0.005 ohm battery, lift rotors designed for W/11, lift
motors eta 0.85 at 375 V), reproducing SUAVE's own regression checks (tests/suave_reference.py
builds that configuration from the packaged lift_cruise_cora file). Each quantity matches
within 3 %, or the test pins the difference docs/performance.md argues (section "SUAVE
cross-check") with a source better than SUAVE.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from suave_reference import suave_cora
from synthetic_missions import FT

from uamsim.atmosphere import G0, density
from uamsim.performance import evaluate
from uamsim.performance.motor import size_motor
from uamsim.performance.solver.powertrain import powertrain

# ---- SUAVE's values (Sep 2021, Stopped_Rotor) -------------------------------------------
SUAVE_HOVER_CLIMB_SHAFT_W = 173.1e3    # all twelve lift rotors, hover climb at 500 ft/min
SUAVE_HOVER_CLIMB_IDEAL_OVER_SHAFT = 0.885
SUAVE_HOVER_RPM = 2384.0
SUAVE_HOVER_LIFT_THROTTLE = 0.72
SUAVE_DEPARTURE_CL = 0.8044            # level, 1.2 v_stall (v_stall at 1000 ft), 300 ft
SUAVE_DEPARTURE_CD = 0.0914
SUAVE_DEPARTURE_BATTERY_W = 71.1e3
SUAVE_DEPARTURE_FORWARD_THROTTLE = 0.75
SUAVE_PROPELLER_DESIGN_TORQUE = 1204.24   # N m
SUAVE_FORWARD_MOTOR_KV = 0.3338           # rad/s/V, size_optimal_motor
SUAVE_FORWARD_MOTOR_R = 0.0560            # ohm
SUAVE_CLIMB_FORWARD_THROTTLE = 0.80       # at 41 m/s and 1.89 kN of propeller thrust

#: design blade C_l of uamsim's propeller model that reproduce SUAVE's departure-terminal
#: propeller speed (docs/performance.md states them)
CLOSING_BLADE_CL = (1.25, 1.35)


def row(kind: str, dur: float, h0: float, h1: float, u: float, w: float) -> dict:
    d = u * dur
    return {"mission_id": 0, "seq": 0, "segment": kind, "t_start": 0.0, "t_end": dur,
            "alt_start": h0, "alt_end": h1, "speed_start": u, "speed_end": u, "vs_start": w,
            "vs_end": w, "heading": 0.0, "distance": d, "x_start": 0.0, "y_start": 0.0,
            "x_end": d, "y_end": 0.0, "flag": "", "note": ""}


@pytest.fixture(scope="module")
def suave():
    v = suave_cora()
    return v, powertrain(v)


def test_propeller_design_torque_and_forward_motor(suave):
    v, pt = suave
    torque = pt.forward.power_design / pt.forward.omega_design
    assert torque == pytest.approx(SUAVE_PROPELLER_DESIGN_TORQUE, rel=0.03)
    assert pt.forward.motor.kv == pytest.approx(SUAVE_FORWARD_MOTOR_KV, rel=0.03)
    assert pt.forward.motor.resistance == pytest.approx(SUAVE_FORWARD_MOTOR_R, rel=0.03)
    # the closed-form sizing on SUAVE's own design point (its speed of sound 340 m/s, tip Mach
    # 0.5, radius 1.0668 m) gives SUAVE's motor to 0.3 %
    mc = size_motor(0.95, 500.0, 2.0, 0.5 * 340.0 / 1.0668, SUAVE_PROPELLER_DESIGN_TORQUE)
    assert mc.kv == pytest.approx(SUAVE_FORWARD_MOTOR_KV, rel=0.003)
    assert mc.resistance == pytest.approx(SUAVE_FORWARD_MOTOR_R, rel=0.003)


def test_hover_climb_rpm_throttle_and_power(suave):
    v, pt = suave
    vc = 500 * FT / 60
    g = pt.lift
    thrust = v.mass.takeoff * G0 / 12
    omega = float(g.speed(np.array(thrust), np.array(1.225), np.array(vc)))
    assert omega * 60 / (2 * math.pi) == pytest.approx(SUAVE_HOVER_RPM, rel=0.03)
    res = evaluate(pd.DataFrame([row("hover_climb", 10.0, 0.0, 10 * vc, 0.0, vc)]), v)
    assert res.timeseries["lift_throttle"].iloc[0] == pytest.approx(SUAVE_HOVER_LIFT_THROTTLE,
                                                                    rel=0.03)
    # Documented difference: shaft power. Ideal climb power T (V_c + v_i), by hand:
    area = math.pi * (2.8 * 0.3048) ** 2
    vh = math.sqrt(thrust / (2 * 1.225 * area))
    vi = -vc / 2 + math.sqrt(vc**2 / 4 + vh**2)
    ideal = 12 * thrust * (vc + vi)
    # SUAVE's BEMT rotor is 88.5 % efficient in the climb (ideal / shaft), i.e. a hover figure
    # of merit near 0.85 - above the 0.7-0.8 of measured well-designed rotors (Leishman,
    # Principles of Helicopter Aerodynamics, sec. 2.8). uamsim: kappa 1.15, C_d0 0.01 (FM 0.75)
    assert ideal / SUAVE_HOVER_CLIMB_SHAFT_W == pytest.approx(
        SUAVE_HOVER_CLIMB_IDEAL_OVER_SHAFT, rel=0.01)  # the reference values agree
    shaft = 12 * float(g.shaft_power(np.array(thrust), np.array(1.225), np.array(vc),
                                     np.array(0.0), np.array(omega)))
    assert 0.76 <= ideal / shaft <= 0.80
    assert 1.11 <= shaft / SUAVE_HOVER_CLIMB_SHAFT_W <= 1.16


def _propeller_from_motor(v, pt, ts):
    """What the evaluation's forward motor did at a timeseries row, inverted by hand: motor
    voltage V_m = throttle x V_bus; speed omega = (V_m - i R) Kv and torque Q = (i - i0) / Kv
    (SUAVE's DC motor, uamsim.performance.motor); shaft power P = Q omega; the thrust T that
    momentum theory with the file's efficiency factor needs for that power,
    P FM = T (V + v_i), v_i = -V/2 + sqrt(V^2/4 + T / (2 rho A)) (solved for T)."""
    from scipy.optimize import brentq

    m = pt.forward.motor
    vm = ts["forward_throttle"] * ts["voltage"]
    i = ts["forward_motor_current"]
    omega = (vm - i * m.resistance) * m.kv
    torque = (i - m.no_load_current) / m.kv
    p = torque * omega
    g = v.forward_group
    rho = float(density(ts["altitude"]))
    speed = ts["airspeed"]

    def excess(t: float) -> float:
        vi = -speed / 2 + math.sqrt(speed**2 / 4 + t / (2 * rho * g.disc_area))
        return t * (speed + vi) - p * g.figure_of_merit

    return dict(vm=vm, i=i, omega=omega, torque=torque, shaft=p, rho=rho,
                thrust=brentq(excess, 0.0, 2e4, xtol=1e-6))


def _suave_departure_motor(soc: float) -> dict[str, float]:
    """SUAVE's forward motor at the departure terminal from its reported battery power and
    throttle, the battery at state of charge ``soc`` (see the test below): bus V_oc - I R,
    V_m i = (P - 0.2 kW avionics) x 0.95, V_m = throttle x bus, its motor's Kv, R, i0 2 A."""
    from hand_calc import voc

    v_oc = voc(soc, 500.0)
    v_bus = v_oc - SUAVE_DEPARTURE_BATTERY_W / v_oc * 0.005
    vm = SUAVE_DEPARTURE_FORWARD_THROTTLE * v_bus
    i = (SUAVE_DEPARTURE_BATTERY_W - 200.0) * 0.95 / vm
    omega = (vm - i * SUAVE_FORWARD_MOTOR_R) * SUAVE_FORWARD_MOTOR_KV
    torque = (i - 2.0) / SUAVE_FORWARD_MOTOR_KV
    return dict(v_bus=v_bus, i=i, torque=torque, omega=omega, shaft=torque * omega)


def _departure(v):
    h = 300 * FT
    speed = 1.2 * v.stall_speed(1000 * FT)
    return evaluate(pd.DataFrame([row("departure_terminal", 10.0, h, h, speed, 0.0)]), v)


def test_departure_terminal_lift_drag_and_power_from_the_evaluation(suave):
    """Level at 1.2 v_stall (v_stall at 1000 ft), 300 ft: the solver's C_L, C_D and battery
    power against SUAVE's, each within 3 %.

    C_L from the trimmed attitude (wing-borne: pitch = gamma + C_L / a + alpha_0, gamma = 0,
    alpha_0 = -2 deg, Helmbold's a = 2 pi AR / (2 + sqrt(AR^2 + 4)) = 2 pi 10.76 /
    (2 + sqrt(119.8)) = 5.223 /rad): C_L = a (pitch - alpha_0). C_D from the power the solver
    drew: the forward motor's throttle and current give its shaft power, the propeller's
    momentum model with FM 0.88 the thrust, and level flight T = D: C_D = T / (q S).
    SUAVE's C_L is 1.5 % lower: its propeller, along the body at alpha ~ 9 deg, carries
    T sin(alpha) ~ 190 N of the weight; uamsim neglects the thrust line's angle."""
    v, pt = suave
    ts = _departure(v).timeseries.iloc[2]   # SUAVE reports its segment's third point
    a = 2 * math.pi * 10.76 / (2 + math.sqrt(10.76**2 + 4))
    assert v.wing.lift_slope == pytest.approx(a, rel=1e-9)
    cl = a * (ts["pitch"] - math.radians(-2.0))
    assert cl == pytest.approx(SUAVE_DEPARTURE_CL, rel=0.03)
    # C_L = W / (q S) by hand: level flight, the wing carries the weight
    q = 0.5 * float(density(ts["altitude"])) * ts["airspeed"] ** 2
    assert cl == pytest.approx(v.mass.takeoff * G0 / (q * 10.76), rel=1e-6)
    prop = _propeller_from_motor(v, pt, ts)
    cd = prop["thrust"] / (q * 10.76)
    assert cd == pytest.approx(SUAVE_DEPARTURE_CD, rel=0.03)
    # and the polar by hand at that C_L: 0.0286 + 0.0243 + 0.0576 C_L^2
    assert cd == pytest.approx(0.0286 + 0.0243 + 0.05761 * cl**2, rel=2e-3)
    assert ts["power"] == pytest.approx(SUAVE_DEPARTURE_BATTERY_W, rel=0.03)


def test_departure_terminal_forward_throttle_difference_is_the_propeller_speed(suave):
    """Documented difference (docs/performance.md): forward throttle 0.78 against SUAVE's 0.75.

    SUAVE's propeller speed there is not among its reported values, but its motor equations
    give it from what is reported: battery power 71.1 kW (less 0.2 kW avionics) through the
    ESC (eta 0.95) is V_m i = 70.9 x 0.95 = 67.4 kW into the motor; V_m = 0.75 V_bus; the bus
    at the segment's state of charge, 0.95-1.0 (only hover and transition climbs to 300 ft
    come before it: < 5 % of 90 kWh), V_oc = 494.9-500.4 V (Chen & Rincon-Mora curve) less
    I R = 144 A x 0.005 ohm = 0.7 V. So V_m = 370.6-374.7 V, i = 180-182 A,
    omega = (V_m - i 0.0560) 0.3338 = 120.3-121.7 rad/s (1149-1162 rpm), torque
    (i - 2) / 0.3338 = 532-538 N m. uamsim's motor (Kv, R within 0.5 % of SUAVE's) and bus
    (within 1.1 %) are not the cause; its torque is within 2 % of SUAVE's; its propeller turns
    4-5 % faster for the same thrust (a fixed-pitch blade whose thrust coefficient falls
    linearly with advance ratio, zero at J0 = 1.26, against SUAVE's blade-element blade),
    and the back EMF omega / Kv is 97 % of the motor voltage: that is the throttle's +4 %."""
    v, pt = suave
    ts = _departure(v).timeseries.iloc[2]
    prop = _propeller_from_motor(v, pt, ts)
    lo, hi = _suave_departure_motor(0.95), _suave_departure_motor(1.0)
    assert 120.0 < lo["omega"] < hi["omega"] < 122.0          # 1149-1162 rpm, as stated
    # not the cause: the bus voltage, the motor constants
    assert lo["v_bus"] * 0.999 <= ts["voltage"] <= hi["v_bus"] * 1.011
    assert pt.forward.motor.kv == pytest.approx(SUAVE_FORWARD_MOTOR_KV, rel=0.005)
    assert pt.forward.motor.resistance == pytest.approx(SUAVE_FORWARD_MOTOR_R, rel=0.006)
    assert prop["torque"] == pytest.approx(0.5 * (lo["torque"] + hi["torque"]), rel=0.02)
    # the cause: the propeller's speed, and the back EMF is nearly all of the motor voltage
    assert prop["omega"] / hi["omega"] >= 1.035 and prop["omega"] / lo["omega"] <= 1.055
    back_emf = prop["omega"] / pt.forward.motor.kv
    assert back_emf / prop["vm"] > 0.96
    assert ts["forward_throttle"] / SUAVE_DEPARTURE_FORWARD_THROTTLE == pytest.approx(1.04,
                                                                                      abs=0.01)


@pytest.mark.parametrize("blade_cl", CLOSING_BLADE_CL)
def test_a_flatter_blade_thrust_curve_closes_the_throttle_difference(blade_cl):
    """What remains, stated as a sensitivity (the file keeps SUAVE's design_Cl 0.7: one SUAVE
    point is no better source for a blade than its design value): uamsim's linear blade
    model gives SUAVE's derived propeller speed (1149-1162 rpm) and throttle 0.75 (within
    1 %) when its thrust coefficient falls with inflow at 0.7 / 1.25-1.35 = 52-56 % of the
    rate a design C_l of 0.7 at lift slope 2 pi gives, i.e. with design_blade_cl 1.25-1.35."""
    from suave_reference import suave_cora_dict

    from uamsim.vehicles import vehicle_from_dict

    data = suave_cora_dict()
    data["rotors"][1].update(design_blade_cl=blade_cl, blade_cl_max=2.0)
    v = vehicle_from_dict(data, "suave_cora_flatter_blade")
    pt = powertrain(v)
    ts = _departure(v).timeseries.iloc[2]
    omega = _propeller_from_motor(v, pt, ts)["omega"]
    assert _suave_departure_motor(0.95)["omega"] <= omega <= _suave_departure_motor(1.0)["omega"]
    assert ts["forward_throttle"] == pytest.approx(SUAVE_DEPARTURE_FORWARD_THROTTLE, rel=0.01)


def _climb(v, h: float = 150.0, speed: float = 41.0, thrust: float = 1890.0):
    """A steady climb at ``speed`` whose climb angle makes the propeller thrust ``thrust``, by
    hand: T = D + W sin(gamma), L = W cos(gamma), D = q S (0.0529 + 0.0576 C_L^2)."""
    q = 0.5 * float(density(h)) * speed**2
    w = v.mass.takeoff * G0
    sin_g = 0.0
    for _ in range(20):   # fixed point: the drag depends on the lift, which on the angle
        cl = w * math.sqrt(1 - sin_g**2) / (q * 10.76)
        sin_g = (thrust - q * 10.76 * (0.0286 + 0.0243 + 0.05761 * cl**2)) / w
    assert 0.02 < sin_g < 0.1
    vs = speed * sin_g
    seg = pd.DataFrame([row("accel_climb", 10.0, h, h + 10 * vs, speed * math.sqrt(1 - sin_g**2),
                            vs)])
    return evaluate(seg, v).timeseries.iloc[0]


def test_climb_forward_throttle(suave):
    """SUAVE's climb point: 41 m/s with 1.89 kN of propeller thrust, throttle 0.80. Flown here
    as a steady climb at 150 m with that thrust (_climb); the throttle is the evaluation's, on
    its own loaded bus (full charge: the segment is flown alone)."""
    v, pt = suave
    ts = _climb(v)
    # the solver flew that thrust (motor and propeller inverted as above)
    assert _propeller_from_motor(v, pt, ts)["thrust"] == pytest.approx(1890.0, rel=0.005)
    assert ts["forward_throttle"] == pytest.approx(SUAVE_CLIMB_FORWARD_THROTTLE, rel=0.03)


def test_docs_state_the_departure_terminal_figures(suave):
    """docs/performance.md's cross-check rows state the figures these tests derive (uamsim's
    from the evaluation, SUAVE's from its reported values): hand-typed numbers kept honest."""
    import re
    from pathlib import Path

    v, pt = suave
    page = (Path(__file__).parents[1] / "docs" / "performance.md").read_text(encoding="utf-8")
    row_ = page[page.index("| departure terminal forward throttle |"):]
    row_ = row_[:row_.index("\n")]
    lo, hi = _suave_departure_motor(0.95), _suave_departure_motor(1.0)
    ts = _departure(v).timeseries.iloc[2]
    prop = _propeller_from_motor(v, pt, ts)

    def nums(pattern: str, text: str = row_) -> list[float]:
        return [float(x) for x in re.search(pattern, text).groups()]

    assert nums(r"V_oc − I R = ([\d.]+)–([\d.]+) V") == pytest.approx(
        [lo["v_bus"], hi["v_bus"]], abs=0.05)
    assert nums(r"i = ([\d.]+)–([\d.]+) A") == pytest.approx([hi["i"], lo["i"]], abs=0.05)
    assert nums(r"= (\d+)–(\d+) rpm and a torque of (\d+)–(\d+) N·m") == pytest.approx(
        [x * 60 / (2 * math.pi) for x in (lo["omega"], hi["omega"])] + [hi["torque"],
                                                                         lo["torque"]], abs=0.5)
    assert nums(r"uamsim: (\d+) rpm, (\d+) N·m, on a ([\d.]+) V bus") == pytest.approx(
        [prop["omega"] * 60 / (2 * math.pi), prop["torque"], ts["voltage"]], abs=0.5)
    assert tuple(nums(r"`design_blade_cl` ([\d.]+)–([\d.]+) instead")) == CLOSING_BLADE_CL
    # the uamsim column of the rows above it
    a = v.wing.lift_slope
    q = 0.5 * prop["rho"] * ts["airspeed"] ** 2
    for label, value, digits in (
            ("departure terminal C_L", a * (ts["pitch"] - v.wing.zero_lift_angle), 4),
            ("departure terminal C_D", prop["thrust"] / (q * v.wing.area), 4),
            ("departure terminal battery power", ts["power"] / 1e3, 1),
            ("forward throttle at 41 m/s", _climb(v)["forward_throttle"], 3)):
        line = page[page.index(f"| {label}"):]
        cells = line[:line.index("\n")].split(" | ")
        assert float(cells[2].split()[0]) == pytest.approx(value, abs=0.6 * 10**-digits), label
    power_row = page[page.index("| departure terminal battery power |"):]
    eff = nums(r"D V / P_shaft = ([\d.]+) \(FM 0.88\) against SUAVE's ([\d.]+)", power_row)
    speed = ts["airspeed"]
    assert eff == pytest.approx([prop["thrust"] * speed / prop["shaft"],
                                 prop["thrust"] * speed / (0.5 * (lo["shaft"] + hi["shaft"]))],
                                abs=0.0005)


def test_the_cora_file_states_its_design_torque():
    """The comment of the packaged Cora's propeller states the design torque this model
    derives from the file (and SUAVE's): a hand-typed number kept honest."""
    import re

    from uamsim.resources import resolve
    from uamsim.vehicles import load_vehicle

    text = resolve("vehicles", "lift_cruise_cora").read_text(encoding="utf-8")
    stated, theirs = map(float, re.search(r"Design torque ([\d.]+) N m\s*\n#\s*against "
                                          r"SUAVE's ([\d.]+) N m", text).groups())
    fwd = powertrain(load_vehicle("lift_cruise_cora")).forward
    assert stated == pytest.approx(fwd.power_design / fwd.omega_design, abs=0.05)
    assert theirs == SUAVE_PROPELLER_DESIGN_TORQUE
