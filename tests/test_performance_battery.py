"""Battery: pack from cells, resistance against state of charge, energy balance, the sequential
integration, limits (C-rate, cut-off, state-of-charge floor), the time-based reserve, mission
independence and determinism."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hand_calc import battery_current, chen_factor, voc
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic_missions import FT, MPH, paper_mission, synthetic_missions

from uamsim.performance import battery, evaluate
from uamsim.scenario import EvaluationConfig
from uamsim.vehicles import load_vehicle


@pytest.fixture(scope="module")
def cora():
    return load_vehicle("lift_cruise_cora")


@pytest.fixture(scope="module")
def flown(cora):
    seg = synthetic_missions(6, seed=3)
    return seg, evaluate(seg, cora)


def test_resistance_rises_toward_empty_as_measured():
    """Chen & Rincon-Mora (2006), total of series and transient resistances, normalised at full
    charge: r(0.2) = 1 + (0.1562 e^-4.874 + 0.3208 e^-5.828) / 0.17099 = 1.0125; r(0.1) =
    1.182; r(0.05) = 1.725 (the 6.603 e^-155 x term adds 1.6 % there)."""
    x = np.array([1.0, 0.5, 0.2, 0.1, 0.05])
    r = battery.resistance_factor(x)
    assert r == pytest.approx([1.0, 1.0, 1.0125, 1.182, 1.725], abs=2e-3)
    assert r == pytest.approx([chen_factor(s) for s in x], rel=1e-12)
    assert (np.diff(r) >= 0).all()   # falling state of charge, rising resistance


def test_energy_integral_equals_energy_drop(flown, cora):
    """Energy drop of each mission against the integral of V_oc I, with the current worked out
    here from the terminal power (R = R0 r(x), closed form; not the model's current column)."""
    _, res = flown
    bat = cora.battery
    for _, ts in res.timeseries.groupby("mission_id"):
        t = ts["t"].to_numpy()
        p = ts["power"].to_numpy()
        x = ts["soc"].to_numpy()
        drop = ts["energy"].iloc[0] - ts["energy"].iloc[-1]
        v_oc = np.array([voc(s, bat.max_voltage) for s in x])
        r = bat.resistance * np.array([chen_factor(s) for s in x])
        i = np.array([battery_current(pp, vv, rr) for pp, vv, rr in zip(p, v_oc, r,
                                                                          strict=True)])
        # stored energy falls at V_oc I = terminal power + I^2 R
        assert np.trapezoid(v_oc * i, t) == pytest.approx(drop, rel=0.005)
        p_term = np.trapezoid(p, t)
        assert p_term < drop
        assert p_term == pytest.approx(drop, rel=0.08)   # losses of a 0.066 ohm pack


def test_soc_bounds_monotone_and_loaded_voltage(flown, cora):
    _, res = flown
    ts = res.timeseries
    assert ((ts["soc"] >= 0) & (ts["soc"] <= 1)).all()
    for _, m in ts.groupby("mission_id"):
        assert (np.diff(m["soc"].to_numpy()) <= 1e-12).all()
        assert (np.diff(m["t"].to_numpy()) >= 0).all()
    v_oc = np.array([voc(s, cora.battery.max_voltage) for s in ts["soc"]])
    on = ts["current"] > 0
    assert (ts.loc[on, "voltage"] < v_oc[on]).all()
    # C-rate is current over the nominal capacity in Ah (144 Ah: 36 x 4.0 Ah)
    assert np.allclose(ts["c_rate"], ts["current"] / 144.0)
    # P = V I at the terminals
    assert np.allclose(ts["power"], ts["voltage"] * ts["current"], rtol=1e-9)


def test_battery_carries_across_segments(flown):
    _, res = flown
    ts = res.timeseries
    for _, m in ts.groupby("mission_id"):
        e = m["energy"].to_numpy()
        same_t = np.diff(m["t"].to_numpy()) == 0
        assert np.allclose(np.diff(e)[same_t], 0.0)
    sr = res.segment_results
    mr = res.mission_results.set_index("mission_id")
    used = sr.groupby("mission_id")["energy_used"].sum()
    assert np.allclose(used, mr.loc[used.index, "energy_used"], rtol=1e-9)


def test_paper_style_30km_mission_energy(cora):
    # the paper's Table 4 profile, cruise 100 mph: about 30 km in total (the climb, descent
    # and terminal segments alone cover about 19 km)
    seg = paper_mission(0, [(100 * MPH, 250.0)], v_term=1.2 * 84.28 * MPH)
    res = evaluate(seg, cora)
    mr = res.mission_results.iloc[0]
    assert 27e3 <= mr["range"] <= 33e3
    kwh = mr["energy_used"] / 3.6e6
    assert 15 <= kwh <= 25
    assert mr["final_voltage"] < cora.battery.max_voltage
    assert math.isfinite(mr["final_soc"])


def test_results_independent_of_other_missions(cora):
    seg = synthetic_missions(40, seed=11)
    alone = evaluate(seg[seg["mission_id"] == 7], cora)
    together = evaluate(seg, cora)
    chunked = evaluate(seg, cora, EvaluationConfig(chunk_missions=3))
    for res in (together, chunked):
        ts = res.timeseries[res.timeseries["mission_id"] == 7].reset_index(drop=True)
        num = ts.select_dtypes("number").columns
        assert np.allclose(ts[num], alone.timeseries[num], rtol=1e-9, atol=1e-6)
        a = res.segment_results[res.segment_results["mission_id"] == 7]
        assert list(a["reason"]) == list(alone.segment_results["reason"])
        m = res.mission_results.set_index("mission_id").loc[7]
        assert m["energy_used"] == pytest.approx(alone.mission_results["energy_used"].iloc[0],
                                                 rel=1e-9)


def test_order_of_rows_does_not_matter(cora):
    seg = synthetic_missions(5, seed=2)
    a = evaluate(seg, cora).mission_results
    b = evaluate(seg.sample(frac=1.0, random_state=0), cora).mission_results
    pd.testing.assert_frame_equal(a, b)


def test_deterministic_and_empty(cora):
    seg = synthetic_missions(3, seed=5)
    a, b = evaluate(seg, cora), evaluate(seg, cora)
    pd.testing.assert_frame_equal(a.timeseries, b.timeseries)
    pd.testing.assert_frame_equal(a.segment_results, b.segment_results)
    pd.testing.assert_frame_equal(a.mission_results, b.mission_results)
    empty = evaluate(seg.iloc[:0], cora)
    assert len(empty.timeseries) == 0 and len(empty.mission_results) == 0
    assert "margin_reserve" in empty.mission_results.columns


@settings(max_examples=200, deadline=None)
@given(p=st.floats(0.0, 5e5), soc=st.floats(0.0, 1.0), r0=st.floats(1e-4, 0.1))
def test_closed_form_current(p, soc, r0):
    e_max = 90 * 3.6e6
    v_oc = battery.open_circuit_voltage(np.array(soc), 500.0)
    r = battery.datta_resistance(np.array(soc), np.array(p), r0, e_max)
    i, ok = battery.current(np.array(p), v_oc, r)
    if ok:
        v = battery.loaded_voltage(v_oc, i, r)
        assert float(v * i) == pytest.approx(p, rel=1e-9, abs=1e-6)
        assert 0 <= float(v) <= float(v_oc)
    else:
        assert p > float(v_oc) ** 2 / (4 * float(r))


def test_vectorized_battery_matches_sequential_integration(cora):
    """The fixed-point cumulative scheme against a plain time-stepping loop (Heun) written
    here with the formulas by hand, on the same power history."""
    seg = paper_mission(0, [(44.0, 300.0), (40.0, 200.0)])
    ts = evaluate(seg, cora).timeseries
    bat = cora.battery
    e_max = bat.max_energy

    def p_internal(e: float, p: float) -> float:
        x = e / e_max
        v = voc(x, bat.max_voltage)
        return v * battery_current(p, v, bat.resistance * chen_factor(x))

    t, p = ts["t"].to_numpy(), ts["power"].to_numpy()
    e = [bat.initial_soc * e_max]
    for k in range(len(t) - 1):
        dt = t[k + 1] - t[k]
        k1 = p_internal(e[-1], p[k])
        k2 = p_internal(e[-1] - k1 * dt, p[k + 1])
        e.append(e[-1] - 0.5 * (k1 + k2) * dt)
    drop_seq = e[0] - e[-1]
    drop_vec = ts["energy"].iloc[0] - ts["energy"].iloc[-1]
    assert drop_vec == pytest.approx(drop_seq, rel=1e-4)
    assert np.allclose(ts["energy"], e, rtol=1e-5)


def _with_battery(vehicle, **changes):
    return vehicle.model_copy(update={"battery": vehicle.battery.model_copy(update=changes)})


def _one_segment(kind: str, dur: float, h: float, v: float) -> pd.DataFrame:
    return pd.DataFrame([{
        "mission_id": 0, "seq": 0, "segment": kind, "t_start": 0.0, "t_end": dur,
        "alt_start": h, "alt_end": h, "speed_start": v, "speed_end": v, "vs_start": 0.0,
        "vs_end": 0.0, "heading": 0.0, "distance": v * dur, "x_start": 0.0, "y_start": 0.0,
        "x_end": v * dur, "y_end": 0.0, "flag": "", "note": ""}])


def test_soc_floor_reached_in_long_cruise_at_the_hand_time(cora):
    """110 mph level at 1500 ft draws a constant terminal power P (about 84 kW); 61.69 kWh
    down to the 10 % floor is 55.52 kWh, drained at P + I^2 R: t = 55.52 kWh / (P (1 + loss))
    with the loss I R / V at mid charge (about 3 %)."""
    seg = _one_segment("cruise", 5000.0, 1500 * FT, 110 * MPH)
    res = evaluate(seg, cora, EvaluationConfig(points_per_segment=400))
    sr = res.segment_results.iloc[0]
    p = float(res.timeseries["power"].iloc[0])
    v_mid = voc(0.55, cora.battery.max_voltage)
    r_mid = cora.battery.resistance
    i_mid = battery_current(p, v_mid, r_mid)
    t_hand = 0.9 * 61.6896 * 3.6e6 / (v_mid * i_mid)
    assert sr["reason"] == "soc"
    assert sr["t_fail"] == pytest.approx(t_hand, rel=0.01)


def test_c_rate_and_cutoff_limits_in_hover(cora):
    """Hover at sea level, full battery: about 235 kW at about 468 V, i.e. about 500 A = 3.5 C
    of 144 Ah."""
    seg = _one_segment("hover_climb", 10.0, 0.0, 0.0)
    ts = evaluate(seg, cora).timeseries.iloc[0]
    c = ts["current"] / 144.0
    assert 3.2 < c < 3.8
    low_c = evaluate(seg, _with_battery(cora, max_c_rate=0.99 * c)).segment_results.iloc[0]
    assert low_c["reason"] == "c_rate" and low_c["t_fail"] == 0.0
    # margin: (limit - largest C-rate of the segment) / limit
    assert low_c["margin_c_rate"] == pytest.approx(1 - low_c["max_c_rate"] / (0.99 * c),
                                                   rel=1e-9)
    assert evaluate(seg, _with_battery(cora, max_c_rate=1.01 * c)).segment_results[
        "feasible"][0]
    v = ts["voltage"]
    cut = evaluate(seg, _with_battery(cora, cutoff_voltage=v + 1.0)).segment_results.iloc[0]
    assert cut["reason"] == "voltage"
    ok = evaluate(seg, _with_battery(cora, cutoff_voltage=v - 10.0)).segment_results.iloc[0]
    assert ok["feasible"]
    assert ok["margin_voltage"] == pytest.approx((ok["min_voltage"] - (v - 10.0)) / (v - 10.0),
                                                 rel=1e-9)


def test_time_reserve_margin_by_hand(cora):
    """A 20 km paper mission: the energy left above the 10 % floor, drained at the reserve's
    battery power P_r (level 1.2 v_stall at 1500 ft) plus I^2 R at the floor, gives the
    endurance left; margin = t_left / 1200 s - 1. A long mission runs short: reason reserve."""
    seg = paper_mission(0, [(42.0, 100.0)])
    res = evaluate(seg, cora)
    mr = res.mission_results.iloc[0]
    info = res.info
    bat = cora.battery
    p_r = info["reserve_power_kw"] * 1e3
    v_floor = voc(0.1, bat.max_voltage)
    r_floor = bat.resistance * chen_factor(0.1)
    drain = v_floor * battery_current(p_r, v_floor, r_floor)
    e_end = bat.max_energy - mr["energy_used"]
    t_left = (e_end - 0.1 * bat.max_energy) / drain
    assert mr["reserve_time_left"] == pytest.approx(t_left, rel=1e-6)
    assert mr["margin_reserve"] == pytest.approx(t_left / 1200.0 - 1, rel=1e-6)
    assert mr["feasible"] and mr["margin_reserve"] > 0
    # the reserve speed: 1.2 v_stall at 1500 ft (the Cora's least-power speed is below it)
    assert info["reserve_speed_ms"] == pytest.approx(1.2 * cora.stall_speed(1500 * FT))
    long = evaluate(paper_mission(0, [(42.0, 1500.0)]), cora).mission_results.iloc[0]
    assert not long["feasible"] and long["reason"] == "reserve"
    assert long["first_failed_segment"] == "hover_descent"
    assert long["binding_limit"] == "reserve" and long["margin_reserve"] < 0
    no_reserve = cora.model_copy(update={"reserve": cora.reserve.model_copy(
        update={"time": 0.0})})
    free = evaluate(paper_mission(0, [(42.0, 1500.0)]), no_reserve).mission_results.iloc[0]
    assert free["feasible"] and np.isnan(free["margin_reserve"])


def test_the_docstring_states_the_curve_ends():
    """The module docstring's V_oc(1) and V_oc(0) are the curve's: at x = 1 the fit gives
    (-1.031 e^-35 + 3.685 + 0.2156 - 0.1178 + 0.3201) / 4.1 = 4.1029 / 4.1 = 1.0007 (not 1),
    at x = 0 (-1.031 + 3.685) / 4.1 = 2.654 / 4.1 = 0.6473."""
    import re

    stated = re.search(r"V_oc\(1\) = ([\d.]+) V_max, V_oc\(0\) = ([\d.]+) V_max",
                       " ".join(battery.__doc__.split()))
    assert stated is not None
    v1, v0 = battery.open_circuit_voltage(np.array([1.0, 0.0]), 1.0)
    assert float(stated.group(1)) == pytest.approx(v1, abs=5e-5)
    assert float(stated.group(2)) == pytest.approx(v0, abs=5e-5)
    assert (v1, v0) == pytest.approx((1.0007, 0.6473), abs=1e-4)  # the hand values above


def test_the_reserve_flies_the_days_stall_speed(cora):
    """ISA + 40 K: the stall speed at 1500 ft (457.2 m) rises by sqrt(T_hot / T_std) at the same
    pressure, T_std = 288.15 - 0.0065 x 457.2 = 285.18 K, T_hot = 325.18 K: x 1.06781; the
    reserve flies 1.2 x that day's v_stall (the missions' profile speeds too), not the standard
    day's, and the evaluation says so."""
    h = 1500 * FT
    t_std = 288.15 - 0.0065 * h
    hot_vs = cora.stall_speed(h) * math.sqrt((t_std + 40.0) / t_std)
    assert cora.stall_speed(h, 40.0) == pytest.approx(hot_vs, rel=1e-6)
    seg = paper_mission(0, [(45.0, 100.0)])
    info = evaluate(seg, cora, temperature_offset=40.0).info
    assert info["reserve_speed_ms"] == pytest.approx(1.2 * hot_vs, rel=1e-6)
    assert evaluate(seg, cora).info["reserve_speed_ms"] == pytest.approx(
        1.2 * cora.stall_speed(h), rel=1e-6)
