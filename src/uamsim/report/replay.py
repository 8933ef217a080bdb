"""The traffic replay (RUN_DIR/report/replay.html): the airspace from above, every aircraft moving.

The trajectories are embedded as base64 typed arrays: time as float32 seconds since the first
sample, positions quantized to uint16 over the map's bounding box (0.8 m steps on a 50 km map).
Samples are first thinned without loss: by the trajectory invariant a sample whose velocity
equals the previous one lies on the straight line between its neighbours, so dropping it
changes no interpolated position. Only if more than ``max_samples`` remain are flights
decimated evenly (a lossy cap that keeps a run's page a few MB).

With vertiports with pads (the terminal model) the page also gets each terminal's pads (busy
from an arrival's clearance or a departure's take-off to the end of its pad time:
pad_operations), its queue lengths at every step (vertiport_queues) and each flight's hold
interval (flights.hold_start .. hold_end): holding aircraft are drawn in their own colour.
"""

from __future__ import annotations

import base64
import tomllib
from typing import Any

import numpy as np
import pandas as pd

from uamsim.report.display import DisplayUnits, reason_label, segment_label
from uamsim.report.page import asset, esc, fill, json_script
from uamsim.report.stats import downsample_mask, thin_mask
from uamsim.report.tables import RunTables

#: cap on embedded trajectory samples (8 bytes each before base64)
MAX_SAMPLES = 1_500_000


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<"),
                                                         copy=False).tobytes()).decode("ascii")


def _scenario(run: RunTables) -> dict[str, Any]:
    try:
        return tomllib.loads(run.scenario_text) if run.scenario_text else {}
    except tomllib.TOMLDecodeError:
        return {}


def replay_data(run: RunTables, u: DisplayUnits, max_samples: int = MAX_SAMPLES) -> dict[str, Any]:
    """Everything replay.html needs, as JSON-ready values (arrays base64-encoded)."""
    tr = run.table("trajectories").sort_values(["flight_id", "t"], kind="stable")
    fid = tr["flight_id"].to_numpy(np.int64)
    keep = thin_mask(fid, tr["vx"].to_numpy(float), tr["vy"].to_numpy(float))
    tr = tr[keep]
    ids, counts = np.unique(tr["flight_id"].to_numpy(np.int64), return_counts=True)
    if len(tr) > max_samples and len(ids):
        per = max(2, max_samples // len(ids))
        tr = tr[downsample_mask(tr["flight_id"].to_numpy(np.int64), None, per)]
        ids, counts = np.unique(tr["flight_id"].to_numpy(np.int64), return_counts=True)
    x, y, t = (tr[c].to_numpy(float) for c in ("x", "y", "t"))
    sc = _scenario(run)
    air = sc.get("airspace", {})
    airspace = [float(air["width"]), float(air.get("height", air["width"]))] if "width" in air \
        else None
    ports = [{"name": str(p["name"]), "x": float(p["x"]), "y": float(p["y"])}
             for p in sc.get("demand", {}).get("vertiports", [])]
    xs = [x] + ([np.array([0.0, airspace[0]])] if airspace else []) + \
        [np.array([p["x"] for p in ports])]
    ys = [y] + ([np.array([0.0, airspace[1]])] if airspace else []) + \
        [np.array([p["y"] for p in ports])]
    allx, ally = np.concatenate(xs), np.concatenate(ys)
    x0, x1 = (float(allx.min()), float(allx.max())) if len(allx) else (0.0, 1.0)
    y0, y1 = (float(ally.min()), float(ally.max())) if len(ally) else (0.0, 1.0)
    x1, y1 = max(x1, x0 + 1.0), max(y1, y0 + 1.0)
    t_min = float(t.min()) if len(t) else 0.0
    qx = np.round((x - x0) / (x1 - x0) * 65535).astype(np.uint16)
    qy = np.round((y - y0) / (y1 - y0) * 65535).astype(np.uint16)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.uint32)
    status = np.zeros(len(ids), dtype=np.int8)
    missions: dict[str, str] = {}
    mr = run.mission_results
    if mr is not None and len(mr):
        m = mr.set_index("mission_id")
        known = np.isin(ids, m.index.to_numpy())
        ok = m["feasible"].astype(bool).reindex(ids[known]).to_numpy()
        status[known] = np.where(ok, 1, 2)
        bad = m[~m["feasible"].astype(bool)]
        missions = {str(int(i)): f"{segment_label(s).lower()} ({reason_label(r)})" for i, s, r in
                    zip(bad.index, bad["first_failed_segment"].fillna(""),
                        bad["reason"].fillna(""), strict=True)}
    los = run.los_events if run.los_events is not None else pd.DataFrame(
        columns=["flight_a", "flight_b", "t_start", "t_end"])
    los = los[los["flight_a"].isin(ids) & los["flight_b"].isin(ids)].sort_values("t_start")
    ls, le = los["t_start"].to_numpy(float) - t_min, los["t_end"].to_numpy(float) - t_min
    sep = float(sc.get("traffic", {}).get("min_separation", 0.0) or 0.0)
    return {**terminal_data(run, ids, t_min),
        "n_flights": int(len(ids)), "samples": int(len(t)),
        "offsets": _b64(offsets), "t": _b64((t - t_min).astype(np.float32)),
        "x": _b64(qx), "y": _b64(qy), "ids": _b64(ids.astype(np.int32)),
        "status": _b64(status), "missions": missions,
        "los_a": _b64(np.searchsorted(ids, los["flight_a"].to_numpy(np.int64)).astype(np.int32)),
        "los_b": _b64(np.searchsorted(ids, los["flight_b"].to_numpy(np.int64)).astype(np.int32)),
        "los_start": _b64(ls.astype(np.float32)), "los_end": _b64(le.astype(np.float32)),
        "los_max_duration": float((le - ls).max()) + 1.0 if len(ls) else 1.0,
        "bbox": [x0, y0, x1, y1], "airspace": airspace, "vertiports": ports,
        "separation": sep, "t0": t_min,
        "duration": float(t.max() - t_min) if len(t) else 0.0,
        "distance_unit": u.distance, "distance_factor": float(u.dist(1.0)),
        "speed_unit": u.speed, "speed_factor": float(u.spd(1.0)),
    }


def render_replay(run: RunTables, u: DisplayUnits, title: str,
                  max_samples: int = MAX_SAMPLES) -> str:
    """The whole replay.html as a string."""
    data = replay_data(run, u, max_samples)
    return fill(asset("replay.html"), {"TITLE": esc(title), "DATA": json_script(data),
                                       "JS": asset("replay.js")})


def terminal_data(run: RunTables, ids: np.ndarray, t_min: float) -> dict[str, Any]:
    """The replay's vertiport part: terminals with their pads, pad busy intervals, queue
    lengths per step, flight hold intervals (aligned with ``ids``); {} without pads."""
    vp, ops, q, fl = run.vertiports, run.pad_operations, run.vertiport_queues, run.flights
    if vp is None or ops is None or q is None or fl is None or "hold_start" not in fl:
        return {}
    vp = vp[vp["pads"] > 0].reset_index(drop=True)
    index = {name: k for k, name in enumerate(vp["vertiport"])}
    ports = [{"name": str(r.vertiport), "x": float(r.x), "y": float(r.y), "pads": int(r.pads)}
             for r in vp.itertuples()]
    ops = ops[ops["vertiport"].isin(index)]
    steps = np.unique(q["t"].to_numpy(float))
    q = q[q["vertiport"].isin(index)]
    row = np.searchsorted(steps, q["t"].to_numpy(float))
    col = q["vertiport"].map(index).to_numpy(np.int64)
    grid = {k: np.zeros((steps.size, len(ports)), dtype=np.uint16) for k in ("holding",
                                                                            "waiting")}
    for k, g in grid.items():
        g[row, col] = np.minimum(q[k].to_numpy(), 65535)
    hold = fl.set_index("flight_id")[["hold_start", "hold_end"]].reindex(ids)
    h0 = hold["hold_start"].to_numpy(float) - t_min
    h1 = np.where(np.isfinite(hold["hold_end"].to_numpy(float)),
                  hold["hold_end"].to_numpy(float) - t_min, np.inf)
    return {
        "terminals": ports,
        "pad_port": _b64(ops["vertiport"].map(index).to_numpy(np.int16)),
        "pad_index": _b64(ops["pad"].to_numpy(np.int16)),
        "pad_from": _b64((ops["t_reserved"].to_numpy(float) - t_min).astype(np.float32)),
        "pad_to": _b64((ops["t_end"].to_numpy(float) - t_min).astype(np.float32)),
        "queue_t": _b64((steps - t_min).astype(np.float32)),
        "queue_holding": _b64(grid["holding"].ravel()),
        "queue_waiting": _b64(grid["waiting"].ravel()),
        "hold_from": _b64(np.where(np.isfinite(h0), h0, np.inf).astype(np.float32)),
        "hold_to": _b64(h1.astype(np.float32)),
    }
