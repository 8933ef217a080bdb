"""The vertiport tables of a traffic run: the flights' vertiport columns, the per-vertiport
metrics (``vertiports.parquet``) and the run summary's vertiport metrics.

Window: the steady-state window of the traffic metrics, [t0, t_end] (t0 = 0 when it was never
reached), closed at the last 2D arrival of a finished flight when that is later than t_end
(arrivals are extrapolated past the step that removed the flight). Rates count the operations
in the window (2D arrivals, 2D departures) per hour; pad utilisation is the occupied pad time
in the window (landing + turnaround, take-off: pad_operations) over pads x window; the hold
statistics are over the arrivals sequenced in the window (hold 0 for those cleared at once; a
flight still holding at the end counts its hold so far); ground delays over the departures in
it; queue lengths are time averages and maxima of the per-step counts (vertiport_queues).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from uamsim.scenario import Scenario
from uamsim.schemas import VERTIPORT_FLIGHT_EXTRAS, VERTIPORTS


def has_vertiport_model(sc: Scenario) -> bool:
    """Does the scenario model vertiports beyond positions (pads or an elevation)?"""
    return any(p.pads is not None or p.elevation is not None for p in sc.demand.vertiports)


def _port_index(xy: np.ndarray, pts: np.ndarray) -> np.ndarray:
    if len(pts) == 0:
        return np.zeros(0, dtype=np.int64)
    d, j = cKDTree(xy).query(pts)
    return np.where(d <= 1e-6, j, -1)


def vertiport_columns(sc: Scenario, flights: pd.DataFrame,
                      terminal_columns: dict[str, np.ndarray] | None) -> pd.DataFrame:
    """``flights`` with the columns of schemas.VERTIPORT_FLIGHT_EXTRAS (names, elevations;
    the terminal columns from ``terminal_columns``, NaN without a terminal model)."""
    ports = sc.demand.vertiports
    xy = np.array([[p.x, p.y] for p in ports], dtype=float)
    names = np.array([p.name for p in ports] + [""], dtype=object)
    elev = np.array([np.nan if p.elevation is None else p.elevation for p in ports] + [np.nan])
    out = flights.copy()
    for end in ("origin", "destination"):
        j = _port_index(xy, flights[[f"{end}_x", f"{end}_y"]].to_numpy(float))
        out[f"{end}_vertiport"] = names[j]
        out[f"{end}_elevation"] = elev[j]
    n = len(flights)
    for field in VERTIPORT_FLIGHT_EXTRAS:
        if field.name in out:
            continue
        if terminal_columns is not None:
            out[field.name] = terminal_columns[field.name]
        elif str(field.type) == "bool":
            out[field.name] = np.zeros(n, dtype=bool)
        elif str(field.type) == "int32":
            out[field.name] = np.zeros(n, dtype=np.int32)
        else:
            out[field.name] = np.full(n, np.nan)
    return out


def _overlap(a: np.ndarray, b: np.ndarray, w0: float, w1: float) -> np.ndarray:
    return np.maximum(np.minimum(b, w1) - np.maximum(a, w0), 0.0)


def _stats(x: np.ndarray) -> tuple[float, float, float, float]:
    if x.size == 0:
        return (np.nan,) * 4
    return (float(x.mean()), float(np.percentile(x, 50)), float(np.percentile(x, 95)),
            float(x.max()))


def _by(frame: pd.DataFrame, key: str, column: str, names: list[str],
        how: str | float) -> np.ndarray:
    """``column`` of ``frame`` aggregated per vertiport (``key``) in the order of ``names``:
    an aggregation name or a quantile (NaN for a vertiport without rows)."""
    g = frame.groupby(key, sort=False)[column]
    out = g.quantile(how) if isinstance(how, float) else g.agg(how)
    return out.reindex(names).to_numpy(dtype=float)


def vertiport_metrics(sc: Scenario, flights: pd.DataFrame, ops: pd.DataFrame,
                      queues: pd.DataFrame, t0: float, t_end: float) -> pd.DataFrame:
    """One row per vertiport (schemas.VERTIPORTS); see the module docstring.
    Grouped by vertiport (no loop over vertiports)."""
    ports = sc.demand.vertiports
    names = [p.name for p in ports]
    w0 = float(t0) if np.isfinite(t0) else 0.0
    w1 = float(t_end)
    # a finished flight's 2D arrival is extrapolated past the step that removed it (by up to
    # goal_tolerance / v_max): the window closes at the last of them, so no flight the run
    # finished is left out of its vertiport's arrivals and pad time (the last one of a
    # schedule run always was)
    done = flights.loc[flights["status"] == "finished", "arrival"]
    if len(done):
        w1 = max(w1, float(done.max()))
    span = max(w1 - w0, 0.0)
    hours = span / 3600.0
    arr = flights[flights["arrival"].between(w0, w1)]
    dep = flights[flights["actual_departure"].between(w0, w1)]
    dep = dep.assign(delay=dep["actual_departure"] - dep["desired_departure"])
    seq = flights[flights["terminal_entry"].between(w0, w1)]
    seq = seq.assign(held=(seq["hold_time"] > 0).astype(float))
    q = queues[queues["t"].between(w0, w1)]
    busy = ops.assign(busy=_overlap(ops["t_start"].to_numpy(float),
                                    ops["t_end"].to_numpy(float), w0, w1))
    pads = np.array([p.pads or 0 for p in ports], dtype=np.int64)

    def count(frame: pd.DataFrame, key: str) -> np.ndarray:
        return frame.groupby(key, sort=False).size().reindex(names).fillna(0).to_numpy(np.int64)

    n_arr, n_dep = count(arr, "destination_vertiport"), count(dep, "origin_vertiport")
    occupied = np.nan_to_num(_by(busy, "vertiport", "busy", names, "sum"))
    with np.errstate(divide="ignore", invalid="ignore"):
        table = pd.DataFrame({
            "vertiport": names, "x": [p.x for p in ports], "y": [p.y for p in ports],
            "elevation": [np.nan if p.elevation is None else p.elevation for p in ports],
            "pads": pads,
            "stands": [np.inf if p.stands is None else float(p.stands) for p in ports],
            "window_start": w0, "window_end": w1,
            "arrivals": n_arr, "departures": n_dep,
            "arrivals_per_hour": n_arr / hours if hours > 0 else np.nan,
            "departures_per_hour": n_dep / hours if hours > 0 else np.nan,
            "pad_utilisation": np.where((pads > 0) & (span > 0), occupied / (pads * span),
                                        np.nan),
            "sequenced": count(seq, "destination_vertiport"),
            "held": np.nan_to_num(_by(seq, "destination_vertiport", "held", names, "sum"))
            .astype(np.int64),
            "hold_mean": _by(seq, "destination_vertiport", "hold_time", names, "mean"),
            "hold_p50": _by(seq, "destination_vertiport", "hold_time", names, 0.5),
            "hold_p95": _by(seq, "destination_vertiport", "hold_time", names, 0.95),
            "hold_max": _by(seq, "destination_vertiport", "hold_time", names, "max"),
            "ground_delay_mean": _by(dep, "origin_vertiport", "delay", names, "mean"),
            "ground_delay_p95": _by(dep, "origin_vertiport", "delay", names, 0.95),
            "ground_delay_max": _by(dep, "origin_vertiport", "delay", names, "max"),
            "holding_mean": _by(q, "vertiport", "holding", names, "mean"),
            "holding_max": np.nan_to_num(_by(q, "vertiport", "holding", names, "max"))
            .astype(np.int64),
            "waiting_mean": _by(q, "vertiport", "waiting", names, "mean"),
            "waiting_max": np.nan_to_num(_by(q, "vertiport", "waiting", names, "max"))
            .astype(np.int64),
            "missed_arrival_slots": np.nan_to_num(_by(
                arr.assign(m=arr["missed_arrival_slot"].astype(float)),
                "destination_vertiport", "m", names, "sum")).astype(np.int64),
            "missed_departure_slots": np.nan_to_num(_by(
                dep, "origin_vertiport", "missed_departure_slots", names, "sum"))
            .astype(np.int64),
        })
    return table[list(VERTIPORTS.names)]


def summary_metrics(table: pd.DataFrame, flights: pd.DataFrame) -> dict[str, float | int]:
    """The run summary's vertiport metrics, over the vertiports with pads."""
    term = table[table["pads"] > 0]
    w0 = float(table["window_start"].iloc[0]) if len(table) else 0.0
    w1 = float(table["window_end"].iloc[0]) if len(table) else 0.0
    names = set(term["vertiport"])
    seq = flights[flights["destination_vertiport"].isin(names)
                  & flights["terminal_entry"].between(w0, w1)]
    hold = seq["hold_time"].to_numpy(float)
    mean, _, p95, mx = _stats(hold)
    hours = (w1 - w0) / 3600.0
    return {
        "vertiport_arrivals_per_hour": float(term["arrivals"].sum()) / hours
        if hours > 0 else float("nan"),
        "vertiport_hold_mean": mean, "vertiport_hold_p95": p95, "vertiport_hold_max": mx,
        "vertiport_held_share": float((hold > 0).mean()) if hold.size else float("nan"),
        "vertiport_pad_utilisation_max": float(term["pad_utilisation"].max())
        if len(term) else float("nan"),
        "vertiport_holding_max": int(term["holding_max"].max()) if len(term) else 0,
        "vertiport_missed_slots": int(term["missed_arrival_slots"].sum()
                                      + term["missed_departure_slots"].sum()),
    }
