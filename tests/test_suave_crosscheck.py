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


def test_departure_terminal_polar_power_throttle(suave):
    v, _ = suave
    h = 300 * FT
    speed = 1.2 * v.stall_speed(1000 * FT)
    res = evaluate(pd.DataFrame([row("departure_terminal", 10.0, h, h, speed, 0.0)]), v)
    ts = res.timeseries.iloc[0]
    q = 0.5 * float(density(h)) * speed**2
    cl = v.mass.takeoff * G0 / (q * v.wing.area)
    # SUAVE's C_L is 1.5 % lower: its propeller, along the body at alpha ~ 9 deg, carries
    # T sin(alpha) ~ 190 N of the weight; uamsim neglects the thrust line's angle
    assert cl == pytest.approx(SUAVE_DEPARTURE_CL, rel=0.03)
    cd = v.wing.cd0 + v.wing.cd_extra + v.wing.k_induced * cl**2
    assert cd == pytest.approx(SUAVE_DEPARTURE_CD, rel=0.03)
    assert ts["power"] == pytest.approx(SUAVE_DEPARTURE_BATTERY_W, rel=0.03)
    # Documented difference (4 %, docs/performance.md): the forward throttle; uamsim's
    # propeller speed at this off-design point is from a linear blade-element model
    assert ts["forward_throttle"] == pytest.approx(SUAVE_DEPARTURE_FORWARD_THROTTLE, rel=0.05)


def test_climb_forward_throttle(suave):
    v, pt = suave
    e = pt.forward.operate(np.array(1890.0), np.array(float(density(150.0))), np.array(41.0))
    # bus: SUAVE's 0.005 ohm pack near full charge (500 V open circuit, ~110 kW drawn: 1 V drop)
    assert float(e["volts"]) / 499.0 == pytest.approx(SUAVE_CLIMB_FORWARD_THROTTLE, rel=0.03)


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
