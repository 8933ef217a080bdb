"""Fly every mission's segments on the vehicle model, vectorized over all missions at once.

Time grid: each segment is sampled at ``points_per_segment`` (N) instants evenly spaced in
time, both ends included, so every array is shaped (segments, N) and flattened in flight
order (mission, seq, time). Within a segment horizontal speed u and vertical speed w vary
linearly in time (schemas.SEGMENTS), so the accelerations are constant; altitude follows the
kinematics and is corrected linearly to end exactly at ``alt_end``.

Sections (one function each): the grid; the trim of every point by its flight mode
(performance/trim.py: hover, transition with body pitch trimmed, wing-borne, rotor-borne);
the electric power of both rotor groups (solver/powertrain.py); the battery state along each
mission; the margins to every limit (performance/feasibility.py); the verdicts; the tables.

Transitions are trimmed twice: first against the open-circuit voltage at the initial state of
charge, then against the loaded bus voltage the first battery solution gives at each point
(the trim keeps the motors within their throttle limit if any attitude can).

Battery (sequential in time, done without a time loop): the power each point asks of the
battery (terminal power P, including avionics and payload) does not depend on the battery
state, since motor power depends only on torque and speed. The stored energy
E(t) = E0 - integral of V_oc(E) I(P, E) dt is then found by fixed-point iteration: pass 0
integrates P alone; each pass evaluates V_oc, R and the closed-form current at the previous
pass's energy and re-integrates V_oc I with the trapezoidal rule as a cumulative sum over
each mission's points (np.cumsum minus the sum at the mission's first point). The update is
a contraction with factor about the resistive-loss fraction I R / V_oc (a few %), so after
``PASSES`` = 3 passes the fixed-point error is below 1e-5 of the losses; it is reported as
``info["battery_residual"]`` (largest energy change of the last pass / E_max). The
trapezoidal rule on N points per segment adds a quadrature error of order (T/N)^2 P''; tests
check the energy balance to 0.5 %. Missions are evaluated in batches of ``chunk_missions``;
results do not depend on the batch beyond floating-point round-off.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from uamsim import atmosphere
from uamsim.dilation.profile import MAX_ALTITUDE, MAX_SPEED
from uamsim.errors import InputError
from uamsim.performance import airflow, battery, trim
from uamsim.performance.feasibility import (
    LIMITS,
    PASSED,
    POINT_LIMITS,
    RESERVE,
    binding,
    first_failure,
    lower_margin,
    point_codes,
    reason_names,
    segment_margins,
    upper_margin,
)
from uamsim.performance.reserve import ReservePlan, reserve_margin, reserve_plan
from uamsim.performance.solver.powertrain import GroupModel, Powertrain, powertrain
from uamsim.performance.trim import FlightMode, Trim
from uamsim.scenario import EvaluationConfig
from uamsim.schemas import (
    MISSION_RESULTS,
    SEGMENT_KINDS,
    SEGMENT_RESULTS,
    SEGMENTS,
    TIMESERIES,
)
from uamsim.vehicles.model import Vehicle, filled

PASSES = 3
NOT_FLOWN = "not_flown"
_FLOAT_COLS = ("t_start", "t_end", "alt_start", "alt_end", "speed_start", "speed_end",
               "vs_start", "vs_end")


@dataclass
class EvaluationResult:
    """The evaluation's tables (as in schemas.TIMESERIES, SEGMENT_RESULTS, MISSION_RESULTS)."""

    timeseries: pd.DataFrame
    segment_results: pd.DataFrame
    mission_results: pd.DataFrame
    info: dict[str, Any] = field(default_factory=dict)


def _check_segments(segments: pd.DataFrame, source: object) -> pd.DataFrame:
    missing = [c for c in SEGMENTS.names if c not in segments.columns]
    if missing:
        raise InputError(source, None, f"missing column(s) {', '.join(missing)}")
    seg = segments.sort_values(["mission_id", "seq"], kind="stable").reset_index(drop=True)
    kinds = seg["segment"].astype(str)
    bad = ~kinds.isin(SEGMENT_KINDS)
    if bad.any():
        raise InputError(source, "segment", f"unknown segment kind {kinds[bad].iloc[0]!r} "
                         f"(known: {', '.join(SEGMENT_KINDS)})")
    num = [*_FLOAT_COLS, "distance"]
    vals = seg[num].to_numpy(dtype=float)
    if not np.isfinite(vals).all():
        raise InputError(source, None, "non-finite numbers in segment columns")
    if (seg["t_end"] < seg["t_start"]).any():
        raise InputError(source, "t_end", "a segment ends before it starts")
    if (seg[["speed_start", "speed_end"]] < 0).any().any():
        raise InputError(source, "speed_start", "negative horizontal speed")
    if "elevation" in seg and not np.isfinite(seg["elevation"].to_numpy(dtype=float)).all():
        raise InputError(source, "elevation", "non-finite elevation")
    _check_bounds(seg, source)
    return seg


#: ground elevations a segments table may give (m MSL): the lowest and highest land on
#: Earth are -430 m (Dead Sea shore) and 8849 m
ELEVATION_RANGE = (-1000.0, 9000.0)


def _check_bounds(seg: pd.DataFrame, source: object) -> None:
    """The table's altitudes and speeds within the mission profile's bounds (20 km, 343 m/s;
    uamsim.dilation.profile), so a table from elsewhere gets the same checks. Altitudes may
    be below 0 (observed flights: relative to the departure site), not below the lowest land
    above sea level (adding the ``elevation`` column where the table has one)."""
    msl = seg["elevation"].to_numpy(dtype=float) if "elevation" in seg else np.zeros(len(seg))
    checks = [(c, seg[c].to_numpy(dtype=float), -np.inf, MAX_ALTITUDE, "m")
              for c in ("alt_start", "alt_end")]
    checks += [(f"{c} + elevation" if "elevation" in seg else c,
                seg[c].to_numpy(dtype=float) + msl, ELEVATION_RANGE[0], np.inf, "m MSL")
               for c in ("alt_start", "alt_end")]
    checks += [(c, seg[c].to_numpy(dtype=float), 0.0, MAX_SPEED, "m/s")
               for c in ("speed_start", "speed_end")]
    checks += [(c, seg[c].to_numpy(dtype=float), -MAX_SPEED, MAX_SPEED, "m/s")
               for c in ("vs_start", "vs_end")]
    if "elevation" in seg:
        checks.append(("elevation", msl, *ELEVATION_RANGE, "m MSL"))
    for col, v, lo, hi, unit in checks:
        bad = (v < lo) | (v > hi)
        if bad.any():
            k = int(np.argmax(bad))
            side = f"below {lo:g}" if v[k] < lo else f"above {hi:g}"
            raise InputError(source, col, f"{v[k]:g} {unit} (mission {seg['mission_id'].iloc[k]}"
                             f", segment {seg['seq'].iloc[k]}) is {side} {unit}")


class _Model:
    """A vehicle made ready to fly: powertrain, reserve plan, and the pricing of a trim."""

    def __init__(self, vehicle: Vehicle, temperature_offset: float = 0.0,
                 file: object | None = None) -> None:
        self.vehicle = vehicle
        self.temperature_offset = temperature_offset  # ISA + dT of the day flown (K)
        self.pt: Powertrain = powertrain(vehicle)
        self.reserve: ReservePlan = reserve_plan(vehicle, self.level_power, file,
                                                 temperature_offset)

    def electric(self, lift_thrust: np.ndarray, lift_v_perp: np.ndarray,
                 lift_v_par: np.ndarray, fwd_thrust: np.ndarray, fwd_speed: np.ndarray,
                 rho: np.ndarray) -> dict[str, np.ndarray]:
        """Battery terminal power and each group's motor voltage and current."""
        lift = self.pt.lift.operate(lift_thrust, rho, lift_v_perp, lift_v_par)
        zero = np.zeros_like(lift["power"])
        fwd = (self.pt.forward.operate(fwd_thrust, rho, fwd_speed) if self.pt.forward
               is not None else {"power": zero, "volts": zero, "current": zero})
        return {"power": lift["power"] + fwd["power"] + self.vehicle.loads.total,
                "lift_volts": lift["volts"], "lift_current": lift["current"],
                "fwd_volts": fwd["volts"], "fwd_current": fwd["current"]}

    def price(self, lift_thrust: np.ndarray, lift_v_perp: np.ndarray, lift_v_par: np.ndarray,
              fwd_thrust: np.ndarray, fwd_speed: np.ndarray, rho: np.ndarray,
              v_bus: np.ndarray) -> dict[str, np.ndarray]:
        """A trim candidate's power and its motors' load (1 = at a throttle or current limit)."""
        e = self.electric(lift_thrust, lift_v_perp, lift_v_par, fwd_thrust, fwd_speed, rho)
        return {"power": e["power"], **self.price_loads(e, v_bus)}

    def price_loads(self, e: dict[str, np.ndarray], v_bus: np.ndarray
                    ) -> dict[str, np.ndarray]:
        """Each group's motor load: the larger of throttle / limit and current / peak."""
        lim = self.vehicle.limits.max_throttle * v_bus

        def load(gm: GroupModel | None, volts: np.ndarray, amps: np.ndarray) -> np.ndarray:
            if gm is None:
                return np.zeros_like(volts)
            return np.maximum(volts / lim, amps / gm.current_limit)

        return {"lift_load": load(self.pt.lift, e["lift_volts"], e["lift_current"]),
                "fwd_load": load(self.pt.forward, e["fwd_volts"], e["fwd_current"])}

    def level_power(self, speeds: np.ndarray, altitude: float) -> np.ndarray:
        """Battery terminal power (W) of steady level flight at ``speeds``."""
        rho = np.full(speeds.shape, float(atmosphere.density(altitude, self.temperature_offset)))
        zero = np.zeros_like(speeds)
        mode = (FlightMode.WINGBORNE if self.vehicle.wing is not None
                else FlightMode.ROTORBORNE)
        tr = _trim_mode(self, mode, rho, speeds, zero, zero, zero, np.zeros_like(speeds))
        return self.electric(tr.lift_thrust, tr.lift_v_perp, tr.lift_v_par, tr.fwd_thrust,
                             tr.fwd_speed, rho)["power"]


def check_vehicle(vehicle: Vehicle, file: object, temperature_offset: float = 0.0) -> None:
    """What flying needs of a vehicle beyond its file's validation (the reserve plan can be
    flown on the day, ISA + ``temperature_offset``): InputError naming ``file``, before any
    mission is flown."""
    _Model(vehicle, temperature_offset, file=file)


def evaluate(segments: pd.DataFrame, vehicle: Vehicle, config: EvaluationConfig | None = None,
             *, source: object = "segments", temperature_offset: float = 0.0
             ) -> EvaluationResult:
    """Evaluate every mission of a segments table (schemas.SEGMENTS) on ``vehicle``.

    ``source`` names the table in errors (InputError for missing columns, unknown segment
    kinds, non-finite numbers, negative durations or speeds). ``temperature_offset``: the
    day's ISA + dT (K). A table with wind or turn columns (schemas.SEGMENT_AIR) is flown at
    its airspeeds and load factors (uamsim.performance.airflow)."""
    cfg = config or EvaluationConfig()
    seg = _check_segments(segments, source)
    model = _Model(vehicle, temperature_offset)
    mids = seg["mission_id"].to_numpy()
    starts = np.flatnonzero(np.r_[True, mids[1:] != mids[:-1]]) if len(seg) else np.array([0])
    bounds = list(starts[:: cfg.chunk_missions]) + [len(seg)]
    parts = [_evaluate_chunk(seg.iloc[a:b].reset_index(drop=True), model, cfg)
             for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]
    if not parts:
        parts = [_empty()]
    info = {"points_per_segment": cfg.points_per_segment, "battery_passes": PASSES,
            "battery_residual": max(p.info["battery_residual"] for p in parts),
            "missions": int(len(starts)) if len(seg) else 0, "segments": int(len(seg)),
            **vehicle_info(model)}
    return EvaluationResult(
        timeseries=pd.concat([p.timeseries for p in parts], ignore_index=True),
        segment_results=pd.concat([p.segment_results for p in parts], ignore_index=True),
        mission_results=pd.concat([p.mission_results for p in parts], ignore_index=True),
        info=info)


def _empty() -> EvaluationResult:
    """The three tables with their columns and no rows (no missions to fly)."""
    ts, segs, missions = (schema.empty_table().to_pandas() for schema in
                          (TIMESERIES, SEGMENT_RESULTS, MISSION_RESULTS))
    return EvaluationResult(ts, segs, missions, info={"battery_residual": 0.0})


def vehicle_info(model: _Model) -> dict[str, Any]:
    """What the vehicle's model derived: figure of merit, sizing voltages, limits, reserve."""
    pt, bat, res = model.pt, model.vehicle.battery, model.reserve
    out: dict[str, Any] = {
        "battery_energy_kwh": bat.max_energy / 3.6e6, "battery_resistance_ohm": bat.resistance,
        "battery_max_current_a": bat.max_current,
        "lift_hover_figure_of_merit": pt.lift.hover_figure_of_merit,
        "reserve_time_s": res.time, "reserve_speed_ms": res.speed,
        "reserve_power_kw": res.power / 1e3,
    }
    for name, gm in (("lift", pt.lift), ("forward", pt.forward)):
        if gm is not None:
            out[f"{name}_motor_sizing_voltage"] = gm.sizing_voltage
            out[f"{name}_motor_kv"] = gm.motor.kv
            out[f"{name}_motor_resistance"] = gm.motor.resistance
            out[f"{name}_motor_continuous_current"] = gm.continuous_current
            out[f"{name}_motor_peak_current"] = gm.peak_current
    return out


# ---------------------------------------------------------------- the grid
@dataclass
class _Grid:
    t: np.ndarray
    h: np.ndarray     # above the segment's datum (AGL)
    h_msl: np.ndarray  # above mean sea level: h + segments.elevation (0 without it)
    u: np.ndarray
    w: np.ndarray
    ax: np.ndarray
    az: np.ndarray
    rho: np.ndarray
    dur: np.ndarray   # (ns, 1)
    alat: np.ndarray  # lateral (turn) acceleration, m/s^2


class _Density:
    """ISA (+ dT) density by linear interpolation in a table from ambiance (spacing <= 5 m,
    relative error < 1e-7)."""

    def __init__(self, h: np.ndarray, temperature_offset: float = 0.0) -> None:
        lo, hi = float(np.min(h, initial=0.0)) - 1.0, float(np.max(h, initial=0.0)) + 1.0
        n = int(np.ceil((hi - lo) / 5.0)) + 2
        self.grid = np.linspace(lo, hi, n)
        self.rho = atmosphere.density(self.grid, temperature_offset)

    def __call__(self, h: np.ndarray) -> np.ndarray:
        return np.interp(h, self.grid, self.rho)


def _grid(seg: pd.DataFrame, n: int, temperature_offset: float = 0.0) -> _Grid:
    col = {c: seg[c].to_numpy(dtype=float)[:, None] for c in _FLOAT_COLS}
    tau = np.linspace(0.0, 1.0, n)[None, :]
    dur = col["t_end"] - col["t_start"]
    with np.errstate(divide="ignore", invalid="ignore"):
        safe = np.where(dur > 0, dur, 1.0)
        ax = np.where(dur > 0, (col["speed_end"] - col["speed_start"]) / safe, 0.0)
        az = np.where(dur > 0, (col["vs_end"] - col["vs_start"]) / safe, 0.0)
    ax, az = ax * np.ones_like(tau), az * np.ones_like(tau)
    s_t = tau * dur
    h_kin = col["alt_start"] + col["vs_start"] * s_t + 0.5 * az * s_t**2
    h = h_kin + (col["alt_end"] - h_kin[:, -1:]) * tau
    u = col["speed_start"] + (col["speed_end"] - col["speed_start"]) * tau
    alat = np.zeros_like(u)
    if airflow.present(seg):  # airspeed in the wind, turns (ground speed: times, distances)
        u, ax, alat = airflow.airspeed(seg, tau, s_t, u, ax)
    # the atmosphere at the altitude above sea level: the vertiport's elevation counts
    h_msl = h + seg["elevation"].to_numpy(dtype=float)[:, None] if "elevation" in seg else h
    return _Grid(t=col["t_start"] + s_t, h=h, h_msl=h_msl, u=u,
                 w=col["vs_start"] + (col["vs_end"] - col["vs_start"]) * tau,
                 ax=ax, az=az, rho=_Density(h_msl, temperature_offset)(h_msl), dur=dur,
                 alat=alat)


# ---------------------------------------------------------------- trim
def _trim_mode(model: _Model, mode: int, rho: np.ndarray, u: np.ndarray, w: np.ndarray,
               ax: np.ndarray, az: np.ndarray, v_bus: np.ndarray,
               alat: np.ndarray | None = None) -> Trim:
    v = model.vehicle
    if mode == FlightMode.HOVER:
        return trim.hover(v, w, az, u)
    if mode == FlightMode.WINGBORNE:
        return trim.wingborne(v, rho, u, w, ax, az, alat)
    if mode == FlightMode.ROTORBORNE:
        return trim.rotorborne(v, rho, u, w, ax, az, alat)
    return trim.transition(v, rho, u, w, ax, az, v_bus, model.price)


def _trim(model: _Model, g: _Grid, modes: np.ndarray, v_bus: np.ndarray,
          only: tuple[int, ...] = tuple(FlightMode), into: Trim | None = None,
          where: np.ndarray | None = None) -> Trim:
    """Trim every point (flattened) by its segment's mode; ``only`` some modes and the points
    ``where`` is True, into ``into``."""
    n = g.t.shape[1]
    mode_pt = np.repeat(modes, n)
    out = into if into is not None else Trim.empty(mode_pt.size)
    flat = {k: getattr(g, k).ravel() for k in ("rho", "u", "w", "ax", "az", "alat")}
    for mode in only:
        idx = np.flatnonzero((mode_pt == mode) & (True if where is None else where))
        if idx.size:
            out.put(idx, _trim_mode(model, mode, flat["rho"][idx], flat["u"][idx],
                                    flat["w"][idx], flat["ax"][idx], flat["az"][idx],
                                    v_bus[idx], flat["alat"][idx]))
    return out


def _over_limit(model: _Model, e: dict[str, np.ndarray], v_bus: np.ndarray) -> np.ndarray:
    """Points where a motor is beyond its throttle or peak-current limit."""
    load = model.price_loads(e, v_bus)
    return np.maximum(load["lift_load"], load["fwd_load"]) > 1.0


# ---------------------------------------------------------------- battery
@dataclass
class _Missions:
    """Where each mission starts, per segment and per point (flattened)."""

    start_seg: np.ndarray   # first segment of each mission
    of_seg: np.ndarray      # mission index of each segment
    of_pt: np.ndarray
    first_pt: np.ndarray    # first point of each point's mission


def _missions(mids: np.ndarray, n: int) -> _Missions:
    ns = mids.size
    new = np.r_[True, mids[1:] != mids[:-1]] if ns else np.zeros(0, bool)
    start = np.flatnonzero(new)
    of_seg = np.cumsum(new) - 1
    of_pt = np.repeat(of_seg, n)
    return _Missions(start, of_seg, of_pt, (start * n)[of_pt])


def _battery(model: _Model, t: np.ndarray, power: np.ndarray, ms: _Missions
             ) -> dict[str, Any]:
    bat = model.vehicle.battery
    e_max = bat.max_energy
    e0 = bat.initial_soc * e_max
    same = ms.of_pt[1:] == ms.of_pt[:-1]
    dt = np.where(same, t[1:] - t[:-1], 0.0)

    def drained(p: np.ndarray) -> np.ndarray:
        cs = np.concatenate(([0.0], np.cumsum(0.5 * (p[:-1] + p[1:]) * dt)))
        return cs - cs[ms.first_pt]

    def state(energy: np.ndarray) -> tuple[np.ndarray, ...]:
        soc = energy / e_max
        voc = battery.open_circuit_voltage(soc, filled(bat.max_voltage))
        r = battery.resistance(bat, soc, power)
        i, ok = battery.current(power, voc, r)
        return soc, voc, r, i, ok

    energy = np.maximum(e0 - drained(power), 0.0)  # an empty battery stays empty
    residual = 0.0
    for _ in range(PASSES):
        _, voc, _, i, _ = state(energy)
        new = np.maximum(e0 - drained(voc * i), 0.0)
        residual = float(np.max(np.abs(new - energy), initial=0.0)) / e_max
        energy = new
    soc, voc, r, i, ok = state(energy)
    return {"energy": energy, "soc": soc, "voc": voc, "r": r, "current": i, "ok": ok,
            "v_ul": battery.loaded_voltage(voc, i, r), "c_rate": i / bat.capacity_ah,
            "residual": residual}


# ---------------------------------------------------------------- margins
def _point_margins(model: _Model, tr: Trim, e: dict[str, np.ndarray],
                   b: dict[str, Any]) -> dict[str, np.ndarray]:
    """Margin of every point to every limit of POINT_LIMITS (flattened)."""
    v, pt, bat = model.vehicle, model.pt, model.vehicle.battery
    lim = v.limits.max_throttle
    nan = np.full(e["power"].shape, np.nan)
    v_ul = b["v_ul"]

    def group(gm: GroupModel | None, key: str) -> tuple[np.ndarray, ...]:
        if gm is None:
            return nan, nan, nan
        volts, amps = e[f"{key}_volts"], e[f"{key}_current"]
        on = volts > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            thr = np.where(on, upper_margin(volts / v_ul, lim), np.nan)
        cur = np.where(on, upper_margin(amps, gm.peak_current), np.nan)
        esc = (np.where(on, upper_margin(amps, gm.esc_max_current), np.nan)
               if gm.esc_max_current is not None else nan)
        return thr, cur, esc

    l_thr, l_cur, l_esc = group(pt.lift, "lift")
    f_thr, f_cur, f_esc = group(pt.forward, "fwd")
    p = e["power"]
    p_max = b["voc"] ** 2 / (4.0 * b["r"])
    volt = np.where(b["ok"], lower_margin(v_ul, filled(bat.cutoff_voltage)),
                    -(p - p_max) / p_max)
    margins = {
        "stall": tr.margin_stall, "trim": tr.margin_trim,
        "lift_throttle": l_thr, "forward_throttle": f_thr,
        "lift_motor_current": l_cur, "forward_motor_current": f_cur,
        "lift_esc_current": l_esc, "forward_esc_current": f_esc,
        "voltage": volt, "c_rate": upper_margin(b["c_rate"], filled(bat.max_c_rate)),
        "soc": lower_margin(b["soc"], bat.min_soc),
    }
    assert tuple(margins) == POINT_LIMITS
    return margins


def _continuous(gm: GroupModel | None, amps: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per segment: (I_cont - I_rms) / I_cont, I_rms over the segment (trapezoid in time);
    NaN where the group is off the whole segment. ``amps``, ``t`` shaped (segments, N)."""
    if gm is None:
        return np.full(amps.shape[0], np.nan)
    sq = amps**2
    dur = t[:, -1] - t[:, 0]
    integral = np.sum(0.5 * (sq[:, 1:] + sq[:, :-1]) * np.diff(t, axis=1), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean_sq = np.where(dur > 0, integral / np.where(dur > 0, dur, 1.0), sq.mean(axis=1))
    rms = np.sqrt(mean_sq)
    return np.where((amps > 0).any(axis=1), upper_margin(rms, gm.continuous_current), np.nan)


# ---------------------------------------------------------------- one batch
def _evaluate_chunk(seg: pd.DataFrame, model: _Model, cfg: EvaluationConfig
                    ) -> EvaluationResult:
    n, ns = cfg.points_per_segment, len(seg)
    vehicle = model.vehicle
    g = _grid(seg, n, model.temperature_offset)
    kinds = seg["segment"].astype(str).to_numpy()
    modes = trim.flight_modes(kinds, vehicle.wing is not None)
    ms = _missions(seg["mission_id"].to_numpy(), n)
    bat = vehicle.battery
    rho = g.rho.ravel()

    # trim against the open-circuit voltage at the start; transitions again against the
    # loaded bus voltage of that first solution
    v_start = float(battery.open_circuit_voltage(np.array(bat.initial_soc),
                                                 filled(bat.max_voltage)))
    tr = _trim(model, g, modes, np.full(rho.size, v_start))
    e = model.electric(tr.lift_thrust, tr.lift_v_perp, tr.lift_v_par, tr.fwd_thrust,
                       tr.fwd_speed, rho)
    b = _battery(model, g.t.ravel(), e["power"], ms)
    retrim = _over_limit(model, e, b["v_ul"]) & (np.repeat(modes, n) == FlightMode.TRANSITION)
    if retrim.any():
        tr = _trim(model, g, modes, b["v_ul"], only=(FlightMode.TRANSITION,), into=tr,
                   where=retrim)
        e = model.electric(tr.lift_thrust, tr.lift_v_perp, tr.lift_v_par, tr.fwd_thrust,
                           tr.fwd_speed, rho)
        b = _battery(model, g.t.ravel(), e["power"], ms)

    pm = _point_margins(model, tr, e, b)
    shape = (ns, n)
    sm = segment_margins({k: a.reshape(shape) for k, a in pm.items()})
    sm["lift_motor_continuous"] = _continuous(model.pt.lift, e["lift_current"].reshape(shape),
                                              g.t)
    sm["forward_motor_continuous"] = _continuous(model.pt.forward,
                                                 e["fwd_current"].reshape(shape), g.t)
    verdict = _verdicts(seg, g, pm, sm, ms, cfg, shape)
    seg_res = _segment_table(seg, kinds, b, e, sm, verdict, shape)
    mis = _mission_table(seg, kinds, model, b, seg_res, verdict, ms, cfg, shape)
    ts = _timeseries(seg, kinds, g, tr, e, b, verdict["flown"], n)
    return EvaluationResult(ts, seg_res, mis, {"battery_residual": b["residual"]})


def _verdicts(seg: pd.DataFrame, g: _Grid, pm: dict[str, np.ndarray],
              sm: dict[str, np.ndarray], ms: _Missions, cfg: EvaluationConfig,
              shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """Per segment: feasible, reason, t_fail; which segments come after a mission's first
    failure and whether they are flown."""
    ns = shape[0]
    code = point_codes({k: a.reshape(shape) for k, a in pm.items()})
    first, seg_code = first_failure(code)
    reason = reason_names(seg_code)
    rows = np.arange(ns)
    t_fail = np.where(first >= 0, g.t[rows, np.maximum(first, 0)], np.nan)
    for name in ("lift_motor_continuous", "forward_motor_continuous"):
        hot = (seg_code == PASSED) & (sm[name] < 0) & (reason == "")
        reason = np.where(hot, name, reason)
        t_fail = np.where(hot, g.t[:, -1], t_fail)
    flags = seg["flag"].fillna("").astype(str).to_numpy()
    flagged = flags != ""
    reason = np.where(flagged, np.char.add("profile:", flags.astype(str)), reason).astype(object)
    t_fail = np.where(flagged, g.t[:, 0], t_fail)
    failed = reason != ""
    cum = np.cumsum(failed)
    before = cum - failed - (cum - failed)[ms.start_seg][ms.of_seg] if ns else cum
    after_fail = before > 0
    flown = np.ones(ns, dtype=bool) if cfg.continue_after_failure else ~after_fail
    return {"failed": failed, "reason": reason, "t_fail": t_fail, "after_fail": after_fail,
            "flown": flown}


# ---------------------------------------------------------------- tables
def _segment_table(seg: pd.DataFrame, kinds: np.ndarray, b: dict[str, Any],
                   e: dict[str, np.ndarray], sm: dict[str, np.ndarray],
                   verdict: dict[str, np.ndarray], shape: tuple[int, int]) -> pd.DataFrame:
    energy = b["energy"].reshape(shape)
    label, value = binding(sm, LIMITS)
    res = pd.DataFrame({
        "mission_id": seg["mission_id"].to_numpy(), "seq": seg["seq"].to_numpy(),
        "segment": kinds, "feasible": ~verdict["failed"], "reason": verdict["reason"],
        "t_fail": verdict["t_fail"], "energy_used": energy[:, 0] - energy[:, -1],
        "max_c_rate": b["c_rate"].reshape(shape).max(axis=1, initial=-np.inf),
        "max_lift_throttle": _max_throttle(e["lift_volts"], b["v_ul"], shape),
        "max_forward_throttle": _max_throttle(e["fwd_volts"], b["v_ul"], shape),
        "min_voltage": b["v_ul"].reshape(shape).min(axis=1, initial=np.inf),
        **{f"margin_{k}": sm[k] for k in LIMITS},
        "binding_limit": label, "binding_margin": value,
    })
    after = verdict["after_fail"] & ~verdict["flown"]
    if after.any():
        res.loc[after, "feasible"] = False
        res.loc[after, "reason"] = NOT_FLOWN
        nan_cols = ["t_fail", "energy_used", "max_c_rate", "max_lift_throttle",
                    "max_forward_throttle", "min_voltage", "binding_margin",
                    *(f"margin_{k}" for k in LIMITS)]
        res.loc[after, nan_cols] = np.nan
        res.loc[after, "binding_limit"] = ""
    return res


def _max_throttle(volts: np.ndarray, v_ul: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        thr = np.where(volts > 0, volts / v_ul, 0.0)
    return thr.reshape(shape).max(axis=1, initial=-np.inf)


def _per_mission_argmin(values: np.ndarray, of_seg: np.ndarray, n_m: int) -> np.ndarray:
    """Index of each mission's smallest finite value (-1 if none); ``of_seg`` sorted."""
    order = np.lexsort((np.where(np.isfinite(values), values, np.inf), of_seg))
    first = np.searchsorted(of_seg[order], np.arange(n_m))
    idx = order[np.minimum(first, max(len(order) - 1, 0))] if len(order) else first
    return np.where(np.isfinite(values[idx]) if len(order) else False, idx, -1)


def _mission_table(seg: pd.DataFrame, kinds: np.ndarray, model: _Model, b: dict[str, Any],
                   seg_res: pd.DataFrame, verdict: dict[str, np.ndarray], ms: _Missions,
                   cfg: EvaluationConfig, shape: tuple[int, int]) -> pd.DataFrame:
    ns = shape[0]
    bat = model.vehicle.battery
    e0 = bat.initial_soc * bat.max_energy
    n_m = len(ms.start_seg)
    rows = np.arange(ns)
    big = np.iinfo(np.int64).max
    failed = verdict["failed"]
    first_bad = np.minimum.reduceat(np.where(failed, rows, big), ms.start_seg) if ns else rows
    m_fail = first_bad != big
    idx = np.where(m_fail, first_bad, 0)
    end_seg = np.r_[ms.start_seg[1:], ns] - 1
    stopped = m_fail & ~cfg.continue_after_failure
    last_flown = np.where(stopped, idx, end_seg)
    energy = b["energy"].reshape(shape)
    e_end = energy[last_flown, -1]
    t_left, m_res = reserve_margin(model.reserve, e_end, bat.min_soc * bat.max_energy)
    m_res = np.where(stopped, np.nan, m_res)
    short = ~m_fail & (m_res < 0)
    reason = np.where(m_fail, verdict["reason"][idx], np.where(short, RESERVE, "")).astype(object)
    where = np.where(m_fail, kinds[idx], np.where(short, kinds[end_seg], "")).astype(object)

    seg_bind = seg_res["binding_margin"].to_numpy(dtype=float)
    k = _per_mission_argmin(seg_bind, ms.of_seg, n_m)
    s_val = np.where(k >= 0, seg_bind[np.maximum(k, 0)], np.nan)
    s_lab = np.where(k >= 0, seg_res["binding_limit"].to_numpy()[np.maximum(k, 0)], "")
    s_kind = np.where(k >= 0, kinds[np.maximum(k, 0)], "")
    res_binds = np.isfinite(m_res) & ~(s_val <= m_res)
    dist = seg["distance"].to_numpy(dtype=float)
    mids = seg["mission_id"].to_numpy()
    mis = pd.DataFrame({
        "mission_id": mids[ms.start_seg] if ns else mids[:0],
        "feasible": ~m_fail & ~short,
        "first_failed_segment": where,
        "reason": reason,
        "range": np.add.reduceat(dist, ms.start_seg) if ns else dist[:0],
        "energy_used": e0 - e_end,
        "final_voltage": b["v_ul"].reshape(shape)[last_flown, -1],
        "final_soc": b["soc"].reshape(shape)[last_flown, -1],
        "binding_limit": np.where(res_binds, RESERVE, s_lab).astype(object),
        "binding_margin": np.where(res_binds, m_res, s_val),
        "binding_segment": np.where(res_binds, kinds[end_seg], s_kind).astype(object),
        "margin_reserve": m_res,
        "reserve_time_left": np.where(stopped, np.nan, t_left),
    })
    assert len(mis) == n_m
    return mis


def _timeseries(seg: pd.DataFrame, kinds: np.ndarray, g: _Grid, tr: Trim,
                e: dict[str, np.ndarray], b: dict[str, Any], flown: np.ndarray,
                n: int) -> pd.DataFrame:
    keep = np.repeat(flown, n)
    cats = pd.Categorical(kinds, categories=list(SEGMENT_KINDS))
    v_ul = b["v_ul"]
    with np.errstate(divide="ignore", invalid="ignore"):
        thr_l = np.where(e["lift_volts"] > 0, e["lift_volts"] / v_ul, 0.0)
        thr_f = np.where(e["fwd_volts"] > 0, e["fwd_volts"] / v_ul, 0.0)
    extra = {"altitude_msl": g.h_msl.ravel()[keep]} if "elevation" in seg else {}
    return pd.DataFrame({
        "mission_id": np.repeat(seg["mission_id"].to_numpy(), n)[keep],
        "seq": np.repeat(seg["seq"].to_numpy(), n)[keep],
        "segment": pd.Categorical.from_codes(np.repeat(cats.codes, n)[keep],
                                             categories=list(SEGMENT_KINDS)),
        "t": g.t.ravel()[keep], "altitude": g.h.ravel()[keep],
        "airspeed": np.hypot(g.u, g.w).ravel()[keep],
        "lift_throttle": thr_l[keep], "forward_throttle": thr_f[keep],
        "power": e["power"][keep], "current": b["current"][keep], "voltage": v_ul[keep],
        "energy": b["energy"][keep], "soc": b["soc"][keep],
        "c_rate": b["c_rate"][keep],
        "pitch": tr.pitch[keep],
        "lift_motor_current": e["lift_current"][keep],
        "forward_motor_current": e["fwd_current"][keep],
        **extra,  # schemas.TIMESERIES_EXTRAS
    })
