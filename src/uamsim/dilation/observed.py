"""Observed-profile dilation: fly an observed flight's own altitude and speed history.

The paper's dilation (uamsim.dilation.dilate) keeps only the ground track and wraps it in the
profile's terminal procedures at a fixed cruise altitude. This mode keeps what was measured:
every interval between two consecutive trajectory samples (a tracks import, resampled to
traffic.dt) becomes one segment.

- Altitude: the observed altitude (trajectories.altitude) minus a reference elevation taken
  as 0 AGL: the departure vertiport's (the first sample's altitude, flights.origin_elevation)
  when the take-off was observed, else the arrival vertiport's (the last sample's) when the
  landing was, else the mission's lowest sample (no ground is known: the aircraft was at
  least that high). The mission runs from its first to its last sample. The reference is the
  segments' ``elevation`` (m MSL, schemas.SEGMENT_EXTRAS), so the evaluation takes the
  atmosphere at the observed altitude itself (ADS-B's barometric altitude is a pressure
  altitude: on the standard day, the altitude above sea level).
- Vertical speed: from the altitude, constant over the segment: (alt_end - alt_start) / T.
- Horizontal speed (no wind: ground speed = airspeed): at each sample the central difference
  of the neighbouring positions (one-sided at the ends), varying linearly in time within a
  segment, so ``distance`` = (speed_start + speed_end) / 2 * T (schemas.SEGMENTS); the speeds
  smooth the samples' jitter, so distance differs from the chord between the samples a little.
- Kind, from the speeds (the evaluator picks the flight mode by kind): hover below
  :data:`HOVER_SPEED` (the evaluator's hover model neglects aerodynamic forces, q < 5 Pa);
  wing-borne from the profile's wing-borne entry speed (the speed at which its transition
  climb ends, e.g. 1.2 v_stall; ``wingborne_speed``) on - accel_climb, cruise or
  decel_descent by the sign of the vertical speed; transition in between.

What the vehicle's mission profile cannot represent is noted, not flagged (a flag makes the
evaluator fail the segment; these are facts about the observed flight, which the evaluator
then flies as they are). Notes start with ``observed:`` and name one of :data:`NOTES`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from uamsim.dilation.profile import ResolvedProfile
from uamsim.errors import InputError
from uamsim.schemas import SEGMENTS, WAYPOINTS3D

HOVER_SPEED = 2.5   # m/s: q = 0.5 rho v^2 < 5 Pa at sea level below 2.86 m/s
LEVEL_VS = 0.25     # m/s (about 50 ft/min): slower climbs or descents count as level

#: note -> what it says about the observed flight
NOTES = {
    "takeoff_not_observed": "the track starts in the air: the mission starts at its first "
                            "sample",
    "landing_not_observed": "the track ends in the air: the mission ends at its last sample",
    "rotor_borne_en_route": "hover or transition between wing-borne segments (the profile "
                            "flies rotor-borne only at the ends)",
    "vertical_speed_beyond_profile": "vertical speed beyond the profile's largest",
    "below_reference_elevation": "lower than the elevation taken as 0 AGL (an arrival below "
                                 "the departure vertiport)",
}
REQUIRED = ("altitude",)
FLIGHT_COLUMNS = ("origin_elevation",)


def wingborne_speed(rp: ResolvedProfile) -> float:
    """The profile's wing-borne entry speed: the transition climb's mean final speed (or, if
    it has none, the departure terminal's); 1.2 v_stall for the paper's Table 4."""
    for kind in ("transition_climb", "departure_terminal"):
        if kind in rp.kinds:
            i = rp.kinds.index(kind)
            v = rp.mu["speed_end"][i]
            if np.isfinite(v) and v > 0:
                return float(v)
    return 1.2 * float(rp.stall_speed)  # type: ignore[arg-type]


def max_profile_vs(rp: ResolvedProfile) -> float:
    """The largest vertical speed the profile can draw (mu + delta over its segments)."""
    vals = [rp.mu[f] + rp.delta[f] for f in ("vs_start", "vs_end")]
    return float(np.nanmax(np.concatenate(vals)))


def _check(trajectories: pd.DataFrame, flights: pd.DataFrame) -> None:
    missing = [c for c in REQUIRED if c not in trajectories.columns] + \
        [c for c in FLIGHT_COLUMNS if c not in flights.columns]
    if missing:
        raise InputError("trajectories", missing[0], "the observed dilation mode flies observed "
                         "altitudes: run it on a tracks import (demand.model = \"tracks\" or "
                         "`uamsim tracks`), or use dilation.mode = \"profile\"")


def node_speeds(mis: np.ndarray, t: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Horizontal speed at each sample: central differences, one-sided at mission ends."""
    n = t.size
    i = np.arange(n)
    a = np.where(np.r_[False, mis[1:] == mis[:-1]], i - 1, i)
    b = np.where(np.r_[mis[1:] == mis[:-1], False], np.minimum(i + 1, n - 1), i)
    dt = t[b] - t[a]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.hypot(x[b] - x[a], y[b] - y[a]) / dt
    return np.where(dt > 0, v, 0.0)


def dilate_observed(trajectories: pd.DataFrame, flights: pd.DataFrame,
                    rp: ResolvedProfile) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """(segments, waypoints3d, summary) of every finished observed flight; vectorized."""
    _check(trajectories, flights)
    fl = flights.loc[flights["status"].astype(str) == "finished"]
    ids = np.sort(fl["flight_id"].to_numpy(np.int64))
    fl = fl.set_index("flight_id").loc[ids]
    tr = trajectories[trajectories["flight_id"].isin(ids)].sort_values(
        ["flight_id", "t"], kind="stable")
    fid = tr["flight_id"].to_numpy(np.int64)
    mis = np.searchsorted(ids, fid)
    if (np.bincount(mis, minlength=ids.size) < 2).any():
        raise InputError("trajectories", "flight_id", "an observed flight has fewer than two "
                         "trajectory samples")
    t, x, y = (tr[c].to_numpy(float) for c in ("t", "x", "y"))
    alt = tr["altitude"].to_numpy(float)
    lowest = np.full(ids.size, np.inf)
    np.minimum.at(lowest, mis, alt)
    dest = fl["destination_elevation"].to_numpy(float) if "destination_elevation" in fl else \
        np.full(ids.size, np.nan)
    elev = fl["origin_elevation"].to_numpy(float)
    elev = np.where(np.isfinite(elev), elev, np.where(np.isfinite(dest), dest, lowest))
    h = alt - elev[mis]
    v = node_speeds(mis, t, x, y)

    k = np.flatnonzero(mis[1:] == mis[:-1])  # segment k: sample k -> k + 1
    m = mis[k]
    dur = t[k + 1] - t[k]
    vs = np.where(dur > 0, (h[k + 1] - h[k]) / np.where(dur > 0, dur, 1.0), 0.0)
    s0, s1 = v[k], v[k + 1]
    v_wing = wingborne_speed(rp)
    lo, hi = np.minimum(s0, s1), np.maximum(s0, s1)
    climb, descend = vs > LEVEL_VS, vs < -LEVEL_VS
    kind = np.where(
        hi < HOVER_SPEED, np.where(descend, "hover_descent", "hover_climb"),
        np.where(lo < v_wing, np.where(descend, "transition_descent", "transition_climb"),
                 np.where(climb, "accel_climb", np.where(descend, "decel_descent", "cruise"))))
    kind = kind.astype(object)

    # ---- notes: what the vehicle's profile cannot represent
    notes = np.full(k.size, "", dtype=object)

    def note(mask: np.ndarray, tag: str, detail: np.ndarray | None = None) -> None:
        text = np.full(int(mask.sum()), f"observed:{tag}", dtype=object)
        if detail is not None:
            text = text + detail[mask]
        cur = notes[mask]
        notes[mask] = np.where(cur == "", text, cur + "; " + text)

    first_seg = np.r_[True, m[1:] != m[:-1]]
    last_seg = np.r_[m[1:] != m[:-1], True]
    took = fl["takeoff_observed"].to_numpy(bool) if "takeoff_observed" in fl else \
        np.ones(ids.size, bool)
    landed = fl["landing_observed"].to_numpy(bool) if "landing_observed" in fl else \
        np.ones(ids.size, bool)
    note(first_seg & ~took[m], "takeoff_not_observed")
    note(last_seg & ~landed[m], "landing_not_observed")
    wing = np.isin(kind, ("accel_climb", "cruise", "decel_descent"))
    seg_i = np.arange(k.size)
    last_wing = np.maximum.accumulate(np.where(wing, seg_i, -1))
    next_wing = np.minimum.accumulate(np.where(wing, seg_i, k.size)[::-1])[::-1]
    between = ~wing & (last_wing >= 0) & (next_wing < k.size)
    between &= (m[np.maximum(last_wing, 0)] == m) & (m[np.minimum(next_wing, k.size - 1)] == m)
    note(between, "rotor_borne_en_route")
    vs_max = max_profile_vs(rp)
    steep = np.abs(vs) > vs_max + 1e-9
    note(steep, "vertical_speed_beyond_profile",
         np.char.mod(" (%.0f ft/min)", np.abs(vs) / 0.00508).astype(object))
    low = np.minimum(h[k], h[k + 1]) < -1e-6
    note(low, "below_reference_elevation")

    heading = np.arctan2(y[k + 1] - y[k], x[k + 1] - x[k])
    rank = seg_i - np.searchsorted(m, m)
    segments = pd.DataFrame({
        "mission_id": ids[m], "seq": rank.astype(np.int32), "segment": kind,
        "t_start": t[k], "t_end": t[k + 1], "alt_start": h[k], "alt_end": h[k + 1],
        "speed_start": s0, "speed_end": s1, "vs_start": vs, "vs_end": vs,
        "heading": heading, "distance": 0.5 * (s0 + s1) * dur,
        "x_start": x[k], "y_start": y[k], "x_end": x[k + 1], "y_end": y[k + 1],
        "flag": np.full(k.size, "", dtype=object), "note": notes,
    })[list(SEGMENTS.names)]
    segments["elevation"] = elev[m]  # the datum (m MSL): altitude_msl is the observed altitude
    # waypoints: every sample, with the velocity and kind of the segment it starts; a
    # mission's last sample (the arrival) has v = 0 and its last segment's kind
    seg_of = np.full(t.size, -1)
    seg_of[k] = seg_i
    has = seg_of >= 0
    j = np.where(has, seg_of, np.r_[-1, seg_of[:-1]])  # the last sample: the segment before
    j = np.maximum(j, 0)
    sp = np.where(has, s0[j], 0.0)
    waypoints = pd.DataFrame({
        "mission_id": ids[mis], "t": t, "x": x, "y": y, "z": h,
        "vx": sp * np.cos(heading[j]), "vy": sp * np.sin(heading[j]),
        "vz": np.where(has, vs[j], 0.0), "segment": kind[j],
    })[list(WAYPOINTS3D.names)]
    waypoints["elevation"] = elev[mis]
    noted = pd.Series(notes.astype(str))
    counts = {tag: int(noted.str.contains(f"observed:{tag}", regex=False).sum()) for tag in NOTES}
    summary = {
        "mode": "observed",
        "missions": int(ids.size),
        "segments": int(k.size),
        "wingborne_speed": v_wing,
        "hover_speed": HOVER_SPEED,
        "segments_by_kind": {str(a): int(b) for a, b in zip(
            *np.unique(kind.astype(str), return_counts=True), strict=True)},
        "notes": {tag: n for tag, n in counts.items() if n},
        "noted_missions": int(np.unique(m[notes != ""]).size),
    }
    return segments, waypoints, summary
