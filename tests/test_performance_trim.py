"""Trim: transitions with body pitch, decelerations produced by drag, pitch and the windmilling
propeller (or infeasible), the wingless vehicle's tilt limit - against hand calculations and
the force balance."""

from __future__ import annotations

import copy
import math

import numpy as np
import pandas as pd
import pytest
from hand_calc import G, isa
from synthetic_missions import MPH, paper_mission

from uamsim.performance import evaluate, trim
from uamsim.vehicles import load_vehicle, load_vehicle_dict, vehicle_from_dict


def seg_row(kind: str, dur: float, h: float, u0: float, u1: float, w: float = 0.0) -> dict:
    d = 0.5 * (u0 + u1) * dur
    return {"mission_id": 0, "seq": 0, "segment": kind, "t_start": 0.0, "t_end": dur,
            "alt_start": h, "alt_end": h + w * dur, "speed_start": u0, "speed_end": u1,
            "vs_start": w, "vs_end": w, "heading": 0.0, "distance": d, "x_start": 0.0,
            "y_start": 0.0, "x_end": d, "y_end": 0.0, "flag": "", "note": ""}


def cora_with(windmill: float):
    data, path = load_vehicle_dict("lift_cruise_cora")
    data = copy.deepcopy(data)
    data["rotors"][1]["windmill_drag_coefficient"] = windmill
    return vehicle_from_dict(data, path)


@pytest.fixture(scope="module")
def cora():
    return load_vehicle("lift_cruise_cora")


def test_wingborne_deceleration_needs_drag_or_windmill():
    """Level at 45 m/s, 300 ft, decelerating at 1.5 m/s^2 (a 3 s segment): C_L = W / (q S),
    D = q S (0.0529 + 0.0576 C_L^2); the thrust needed is m a + D < 0. With no propeller
    braking that is infeasible (trim margin (T - 0) / D < 0); the windmilling propeller adds
    up to 0.3 q A of drag: margin (T + D_wm) / (D + D_wm)."""
    h, u0 = 91.44, 45.0
    rho, _ = isa(h)
    m = 2450 * 0.45359237
    a = -1.5
    seg = pd.DataFrame([seg_row("departure_terminal", 3.0, h, u0, u0 + a * 3.0)])
    q = 0.5 * rho * u0**2
    cl = m * G / (q * 10.76)
    drag = q * 10.76 * (0.0286 + 0.0243 + 0.05761 * cl**2)
    need = m * a + drag
    assert need < 0
    sr0 = evaluate(seg, cora_with(0.0)).segment_results.iloc[0]
    assert not sr0["feasible"] and sr0["reason"] == "trim" and sr0["t_fail"] == 0.0
    # the first point is the most demanding one (drag falls with speed later on)
    assert sr0["margin_trim"] <= need / drag + 1e-3
    d_wm = 0.3 * q * math.pi * 1.0668**2
    ts = evaluate(seg, cora_with(0.3))
    sr = ts.segment_results.iloc[0]
    assert sr["feasible"], sr["reason"]
    margin0 = (need + d_wm) / (drag + d_wm)
    assert 0 < sr["margin_trim"] <= margin0 + 1e-3
    # braking costs no propeller power: the propeller is off (windmilling)
    assert (ts.timeseries["forward_throttle"] == 0).all()


def test_transition_deceleration_by_nose_up_pitch():
    """Transition at 5 m/s, level, decelerating at 1 m/s^2: dynamic pressure is 15 Pa, so the
    wing and drag give little; the lift rotors tilted back by theta give the braking force:
    tan(theta) = (m |a| - D) / (W - L) = (1111 - ~10) / (10898 - ~60) -> about 5.8 deg, with
    the propeller idle."""
    cora = cora_with(0.0)
    rho, _ = isa(100.0)
    u = np.array([5.0])
    tr = trim.transition(cora, np.array([rho]), u, np.zeros(1), np.array([-1.0]), np.zeros(1),
                         np.array([480.0]), _price(cora))
    theta = float(tr.pitch[0])
    assert math.degrees(theta) == pytest.approx(math.degrees(math.atan(1101 / 10838)), abs=0.8)
    assert float(tr.fwd_thrust[0]) < 300.0
    _check_balance(cora, rho, u, np.zeros(1), np.array([-1.0]), np.zeros(1), tr)


def _price(vehicle):
    from uamsim.performance.solver.evaluate import _Model

    return _Model(vehicle).price


def _check_balance(v, rho, u, w, ax, az, tr):
    """Both force equations hold at the chosen attitude where the propeller pushes (where it
    windmills, its thrust between -D_wm and 0 is not reported)."""
    m = v.mass.takeoff
    wing = v.wing
    speed = np.hypot(u, w)
    gam = np.arctan2(w, u)
    q = 0.5 * rho * speed**2
    lift = q * wing.area * tr.cl
    drag = q * wing.area * (wing.cd0 + wing.cd_extra + wing.k_induced * tr.cl**2)
    th = tr.pitch
    fx = (tr.fwd_thrust * np.cos(th) - tr.lift_thrust * np.sin(th) - lift * np.sin(gam)
          - drag * np.cos(gam))
    fz = (tr.fwd_thrust * np.sin(th) + tr.lift_thrust * np.cos(th) + lift * np.cos(gam)
          - drag * np.sin(gam))
    pushing = tr.fwd_thrust > 0
    assert np.allclose(fx[pushing], m * ax[pushing], atol=1e-6 * m * G)
    assert np.allclose(fz[pushing], m * (az[pushing] + G), atol=1e-6 * m * G)
    assert pushing.any()


def test_transition_balance_along_a_paper_mission(cora):
    """At every transition point of a paper-profile mission the chosen attitude balances
    both forces, stays within the pitch limits, and the wing within its transition C_L."""
    seg = paper_mission(0, [(44.0, 60.0)])
    res = evaluate(seg, cora)
    assert res.mission_results["feasible"].iloc[0]
    ts = res.timeseries
    for kind in ("transition_climb", "transition_descent"):
        s = seg[seg["segment"] == kind].iloc[0]
        n = 9
        tau = np.linspace(0, 1, n)
        u = s["speed_start"] + (s["speed_end"] - s["speed_start"]) * tau
        w = s["vs_start"] + (s["vs_end"] - s["vs_start"]) * tau
        dur = s["t_end"] - s["t_start"]
        ax = np.full(n, (s["speed_end"] - s["speed_start"]) / dur)
        az = np.full(n, (s["vs_end"] - s["vs_start"]) / dur)
        h = ts.loc[ts["segment"] == kind, "altitude"].to_numpy()
        rho = np.array([isa(x)[0] for x in h])
        v_bus = ts.loc[ts["segment"] == kind, "voltage"].to_numpy()
        tr = trim.transition(cora, rho, u, w, ax, az, v_bus, _price(cora))
        _check_balance(cora, rho, u, w, ax, az, tr)
        lim = cora.limits
        assert ((tr.pitch >= lim.min_pitch - 1e-12) & (tr.pitch <= lim.max_pitch + 1e-12)).all()
        assert (np.abs(tr.cl) <= cora.wing.transition_cl_max + 1e-12).all()


def test_table4_transition_descent_needs_propeller_braking(cora):
    """From 1.2 v_stall to 0 in 37.5 s while descending at 500 ft/min: at the start the wing
    at a nose-up attitude would lift more than the weight, so pitch cannot brake; drag alone
    (about 1.3 kN, with gravity pushing 0.6 kN along the path) is short of the 1.34 kN the
    deceleration asks. The windmilling propeller (0.3 q A, about 1.3 kN) makes up the rest."""
    seg = paper_mission(0, [(44.0, 60.0)])
    kind = seg["segment"] == "transition_descent"
    ok = evaluate(seg, cora).segment_results[kind.to_numpy()].iloc[0]
    assert ok["feasible"]
    bad = evaluate(seg, cora_with(0.0)).segment_results[kind.to_numpy()].iloc[0]
    assert not bad["feasible"] and bad["reason"] == "trim" and bad["margin_trim"] < 0


def test_wingless_tilt_limit():
    """Multicopter accelerating at 1 m/s^2 from 10 m/s: tilt atan((m a + D) / W) = 5.9 deg
    (nose down); at 4 m/s^2 it would need 22 deg, past the 15 deg limit: trim. Margin:
    1 - theta / theta_min."""
    v = load_vehicle("multicopter_suave")
    m = v.mass.takeoff
    rho, _ = isa(300.0)
    for a, feasible in ((1.0, True), (4.0, False)):
        seg = pd.DataFrame([seg_row("cruise", 5.0, 300.0, 10.0, 10.0 + 5 * a)])
        res = evaluate(seg, v)
        sr, ts = res.segment_results.iloc[0], res.timeseries
        assert bool(sr["feasible"]) is feasible
        d0 = 0.5 * rho * 10.0**2 * 0.25
        theta0 = -math.atan((m * a + d0) / (m * G))
        assert ts["pitch"].iloc[0] == pytest.approx(theta0, rel=1e-3)
        u_end = 10.0 + 5 * a
        theta_end = -math.atan((m * a + 0.5 * rho * u_end**2 * 0.25) / (m * G))
        assert sr["margin_trim"] == pytest.approx(1 - theta_end / math.radians(-15.0), rel=1e-3)
        if not feasible:
            assert sr["reason"] == "trim"


def test_cruise_speed_steps_are_level_flight(cora):
    """A paper mission's margins: positive everywhere; the trim margin of level cruise is 1
    (none of the drag is used for braking) plus the windmill share."""
    seg = paper_mission(0, [(110 * MPH, 60.0)])
    sr = evaluate(seg, cora).segment_results.set_index("segment")
    assert sr.loc["cruise", "margin_trim"] == pytest.approx(1.0, rel=1e-9)


def _brute_force(v, rho, u, w, ax, az, v_bus, price, step_deg=0.05):
    """Every attitude on a fine grid (``step_deg``) within the pitch limits, priced with the
    model's power, the force balance written here: C_L = a (theta - gamma - alpha_0) within
    +-C_L,tr; D = q S (C_D0 + dC_D + k C_L^2); F_x = m a_x + L sin g + D cos g,
    F_z = m (a_z + g) - L cos g + D sin g; T_p = F_x cos th + F_z sin th,
    T_l = -F_x sin th + F_z cos th; admissible T_l >= 0 and T_p >= -0.3 q A_prop. Returns
    (attitudes, power: inf where not admissible or beyond a motor's limit)."""
    wing, m = v.wing, v.mass.takeoff
    lim = v.limits
    theta = np.radians(np.arange(math.degrees(lim.min_pitch), math.degrees(lim.max_pitch)
                                 + 1e-9, step_deg))
    speed = math.hypot(u, w)
    gam = math.atan2(w, u)
    q = 0.5 * rho * speed**2
    cl = np.clip(wing.lift_slope * (theta - gam - wing.zero_lift_angle),
                 -wing.transition_cl_max, wing.transition_cl_max)
    lift = q * wing.area * cl
    drag = q * wing.area * (wing.cd0 + wing.cd_extra + wing.k_induced * cl**2)
    fx = m * ax + lift * math.sin(gam) + drag * math.cos(gam)
    fz = m * (az + G) - lift * math.cos(gam) + drag * math.sin(gam)
    t_p = fx * np.cos(theta) + fz * np.sin(theta)
    t_l = -fx * np.sin(theta) + fz * np.cos(theta)
    d_wm = v.forward_group.windmill_drag_coefficient * q * v.forward_group.disc_area
    ok = (t_l >= 0) & (t_p >= -d_wm)
    n = theta.size
    p = price(np.maximum(t_l, 0.0), -u * np.sin(theta) + w * np.cos(theta),
              np.abs(u * np.cos(theta) + w * np.sin(theta)), np.maximum(t_p, 0.0),
              u * np.cos(theta) + w * np.sin(theta), np.full(n, rho), np.full(n, v_bus))
    within = ok & (np.maximum(p["lift_load"], p["fwd_load"]) <= 1.0)
    return theta, np.where(within, p["power"], np.inf)


def _resolution_bound(p: np.ndarray, k: int, width: int) -> float:
    """max over s in 0..width of min(p[k - s], p[k - s + width]) (an index out of range or an
    attitude beyond a limit does not count: inf), the most a grid of spacing ``width`` steps
    can miss the optimum p[k] by, whatever its offset."""
    def at(j: int) -> float:
        return float(p[j]) if 0 <= j < p.size else math.inf

    return max(min(at(k - s), at(k - s + width)) for s in range(width + 1))


def _transition_points(cora):
    """(rho, u, w, a_x, a_z, bus voltage) of a paper mission's transition points (9 per
    segment, at the evaluation's bus voltage) and of a few set by hand: a slow and a fast
    acceleration in a climb, a deceleration in a descent, level flight near the stall."""
    seg = paper_mission(0, [(44.0, 60.0)])
    ts = evaluate(seg, cora).timeseries
    pts = []
    for kind in ("transition_climb", "transition_descent"):
        s = seg[seg["segment"] == kind].iloc[0]
        dur = s["t_end"] - s["t_start"]
        tau = np.linspace(0, 1, 9)
        at = ts[ts["segment"] == kind]
        for k in range(9):
            pts.append((isa(at["altitude"].iloc[k])[0],
                        s["speed_start"] + (s["speed_end"] - s["speed_start"]) * tau[k],
                        s["vs_start"] + (s["vs_end"] - s["vs_start"]) * tau[k],
                        (s["speed_end"] - s["speed_start"]) / dur,
                        (s["vs_end"] - s["vs_start"]) / dur, at["voltage"].iloc[k]))
    rho = isa(30.0)[0]
    pts += [(rho, 8.0, 2.54, 0.5, 0.0, 470.0), (rho, 20.0, 2.54, 1.5, 0.0, 470.0),
            (rho, 15.0, -2.54, -0.8, 0.0, 470.0), (rho, 35.0, 0.0, 0.0, 0.0, 470.0)]
    return pts


def test_transition_trim_is_the_least_power_attitude_within_its_resolution(cora):
    """At each transition point the trim's attitude (a 2 deg grid refined to 0.5 deg around
    its best) costs no more power than the best of a 0.05 deg brute-force sweep, beyond what
    the refinement's resolution allows: a 0.5 deg grid has two attitudes bracketing the
    sweep's optimum theta*, theta* - s and theta* - s + 0.5 deg for some s in [0, 0.5 deg],
    so the trim's power is at most max over s of min(P(theta* - s), P(theta* - s + 0.5)),
    plus round-off; and at least the sweep's best (the sweep is the finer search)."""
    price = _price(cora)
    n_interior = 0
    for rho, u, w, ax, az, v_bus in _transition_points(cora):
        tr = trim.transition(cora, *(np.array([x]) for x in (rho, u, w, ax, az, v_bus)),
                             price)
        chosen = float(price(tr.lift_thrust, tr.lift_v_perp, tr.lift_v_par, tr.fwd_thrust,
                             tr.fwd_speed, np.array([rho]), np.array([v_bus]))["power"][0])
        theta, p = _brute_force(cora, rho, u, w, ax, az, v_bus, price)
        assert np.isfinite(p).any(), (u, w, ax)   # an attitude within the limits exists
        k = int(np.argmin(p))
        allowed = _resolution_bound(p, k, 10)   # 0.5 deg = 10 sweep steps
        assert chosen <= allowed * (1 + 1e-9) + 1e-6, (
            u, w, ax, math.degrees(float(tr.pitch[0])), math.degrees(theta[k]), chosen, p[k])
        assert chosen >= p[k] * (1 - 1e-9) - 1e-6   # the sweep is the finer search
        lim = cora.limits
        n_interior += lim.min_pitch + 0.01 < theta[k] < lim.max_pitch - 0.01
    assert n_interior >= 5   # the optimum is not only ever at a pitch limit
