"""Turns and speed changes of the cruise, flown within the vehicle's envelope (used when the
traffic flew the envelope, ``traffic.envelope = "vehicle"``).

The UTM trajectory changes velocity at its samples, at once. Under the envelope each change is
one the vehicle can make within a step; here it is given the time the vehicle needs: at every
boundary between two cruise legs a *maneuver* row of duration
tau = max(|d psi| / omega(V), |dV| / a(V)) (the air-heading change at the envelope's turn rate
omega, the airspeed change at its acceleration or deceleration a, V the mean airspeed) is put
in, centred on the boundary: it takes tau / 2 from the end of the leg before and tau / 2 from
the start of the leg after, so times, ground distance and the trajectory's time at every
sample are kept. A maneuver row's ground speed goes linearly from the one leg's to the other's
and its heading turns at the constant rate ``turn_rate`` (rad/s, counter-clockwise positive;
column of schemas.SEGMENT_AIR); the evaluation flies it with the load factor of a coordinated
turn, n = sqrt(1 + (V omega / g)^2) = 1 / cos(phi) (uamsim.performance.trim). tau is at most
either leg's duration; when that clips it (a velocity change faster than the envelope allows,
e.g. the extrapolated last leg to the destination), the maneuver is flown faster than the
envelope's rate and its ``note`` says so.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from uamsim.atmosphere import G0
from uamsim.vehicles.envelope import FlightEnvelope
from uamsim.weather import WindField

MIN_MANEUVER = 1e-6  # s; shorter changes are left as they are


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def add_maneuvers(segments: pd.DataFrame, envelope: FlightEnvelope,
                  wind: WindField | None) -> pd.DataFrame:
    """``segments`` (sorted by mission and seq) with a maneuver row at every change of
    velocity between consecutive cruise legs, ``turn_rate`` on every row (0 but on them)."""
    seg = segments.reset_index(drop=True)
    n = len(seg)
    kind = seg["segment"].to_numpy()
    mid = seg["mission_id"].to_numpy()
    a = np.flatnonzero((kind[:-1] == "cruise") & (kind[1:] == "cruise") & (mid[:-1] == mid[1:]))
    b = a + 1
    f = {c: seg[c].to_numpy(float) for c in ("t_start", "t_end", "speed_start", "heading",
                                              "x_start", "y_start", "x_end", "y_end",
                                              "alt_end", "distance")}
    ga = f["speed_start"][a][:, None] * np.stack([np.cos(f["heading"][a]),
                                                   np.sin(f["heading"][a])], axis=1)
    gb = f["speed_start"][b][:, None] * np.stack([np.cos(f["heading"][b]),
                                                   np.sin(f["heading"][b])], axis=1)
    w = (wind.at(f["x_end"][a], f["y_end"][a], f["alt_end"][a]) if wind is not None
         else np.zeros_like(ga))
    air_a, air_b = ga - w, gb - w
    va, vb = np.hypot(*air_a.T), np.hypot(*air_b.T)
    turn = _wrap(np.arctan2(air_b[:, 1], air_b[:, 0]) - np.arctan2(air_a[:, 1], air_a[:, 0]))
    turn = np.where((va > 0) & (vb > 0), turn, 0.0)
    layer = _layer(envelope, f["alt_end"][a])
    room = np.minimum(f["t_end"][a] - f["t_start"][a], f["t_end"][b] - f["t_start"][b])
    tau_need = _duration(envelope, layer, va, vb, turn, room)
    tau = np.minimum(tau_need, room)
    keep = tau > MIN_MANEUVER
    a, b, ga, gb, tau, tau_need = a[keep], b[keep], ga[keep], gb[keep], tau[keep], tau_need[keep]
    out = {c: seg[c].to_numpy().copy() for c in seg.columns}
    out["turn_rate"] = np.zeros(n)
    half = 0.5 * tau
    corner_t = f["t_end"][a]
    cx, cy = f["x_end"][a], f["y_end"][a]
    # the legs give up half the maneuver each
    out["t_end"][a] -= half
    out["x_end"][a] -= ga[:, 0] * half
    out["y_end"][a] -= ga[:, 1] * half
    out["distance"][a] -= f["speed_start"][a] * half
    out["t_start"][b] += half
    out["x_start"][b] += gb[:, 0] * half
    out["y_start"][b] += gb[:, 1] * half
    out["distance"][b] -= f["speed_start"][b] * half
    rows = pd.DataFrame({c: seg[c].to_numpy()[a] for c in seg.columns})
    sa, sb = f["speed_start"][a], f["speed_start"][b]
    ground_turn = _wrap(f["heading"][b] - f["heading"][a])
    rows["t_start"], rows["t_end"] = corner_t - half, corner_t + half
    rows["speed_start"], rows["speed_end"] = sa, sb
    rows["x_start"], rows["y_start"] = cx - ga[:, 0] * half, cy - ga[:, 1] * half
    rows["x_end"], rows["y_end"] = cx + gb[:, 0] * half, cy + gb[:, 1] * half
    rows["distance"] = 0.5 * (sa + sb) * tau
    rows["turn_rate"] = ground_turn / tau
    rows["flag"] = ""
    fast = tau_need > tau * (1 + 1e-9)
    rows["note"] = np.where(fast, np.char.mod(
        "maneuver faster than the envelope allows: it needs %.1f s", tau_need), "")
    rows["_order"] = a + 0.5  # between the two legs
    table = pd.DataFrame(out)
    table["_order"] = np.arange(n, dtype=float)
    table = pd.concat([table, rows], ignore_index=True)
    table = table.sort_values("_order", kind="stable")
    # a leg entirely taken by the maneuvers on both of its ends is gone
    dur = table["t_end"].to_numpy(float) - table["t_start"].to_numpy(float)
    gone = (table["segment"].to_numpy() == "cruise") & (table["turn_rate"].to_numpy() == 0.0) \
        & (dur <= MIN_MANEUVER) & np.isin(table["_order"].to_numpy(), np.r_[a, b])
    table = table.loc[~gone].drop(columns="_order").reset_index(drop=True)
    table["seq"] = table.groupby("mission_id").cumcount().astype(np.int32)
    return table


#: a maneuver's acceleration is at most this share of the envelope's (the last digits of the
#: evaluation's arithmetic must not put a maneuver flown at the limit over it)
SHARE = 0.999
_SPEEDS = np.linspace(0.0, 1.0, 5)  # where between the two airspeeds a capability is taken


def _least(rate: Callable[[np.ndarray], np.ndarray], va: np.ndarray, vb: np.ndarray) -> np.ndarray:
    """The smallest of ``rate(v)`` over airspeeds from ``va`` to ``vb`` (5 points: the drag
    polar is smooth over a maneuver's few m/s)."""
    vs = va[None, :] + (vb - va)[None, :] * _SPEEDS[:, None]
    return np.min([rate(v) for v in vs], axis=0)


def _duration(envelope: FlightEnvelope, layer: np.ndarray, va: np.ndarray, vb: np.ndarray,
              turn: np.ndarray, room: np.ndarray) -> np.ndarray:
    """The shortest maneuver from airspeed ``va`` to ``vb`` turning by ``turn`` (rad): at least
    the turn at the envelope's rate, and long enough for the speed change at the deceleration,
    or at the acceleration left in that turn (its load factor n = sqrt(1 + (V |turn| /
    (g tau))^2) raises the induced drag), both the least over the speeds flown and at SHARE of
    the limit; inf where even ``room`` is too short for it."""
    v = 0.5 * (va + vb)
    dv, ang = vb - va, np.abs(turn)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_turn = np.where(ang > 0.0, ang / envelope.turn_rate(v, layer), 0.0)
        brake = SHARE * _least(lambda x: envelope.deceleration(x, layer), va, vb)
        t_slow = np.where(dv < 0.0, -dv / brake, 0.0)
    t_turn, t_slow = np.nan_to_num(t_turn, nan=np.inf), np.nan_to_num(t_slow, nan=np.inf)

    def gained(tau: np.ndarray, sel: np.ndarray) -> np.ndarray:
        """Speed the acceleration left in the turn gives in ``tau`` (flights ``sel``)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            n = np.sqrt(1.0 + (v[sel] * ang[sel] / (G0 * tau)) ** 2)
            n = np.where(tau > 0, n, np.inf)
            acc = SHARE * _least(lambda x: envelope.acceleration(x, layer[sel], n),
                                 va[sel], vb[sel])
        return acc * tau

    lo = np.maximum(t_turn, t_slow)
    hi = np.maximum(lo, room)
    out = lo.copy()
    up = np.flatnonzero(dv > 0.0)
    if up.size:
        need = ~(gained(lo[up], up) >= dv[up])
        fits = gained(hi[up], up) >= dv[up]
        out[up[need & ~fits]] = np.inf
        todo = up[need & fits]
        a, b = lo[todo], hi[todo]
        for _ in range(40):  # bisection on the shortest tau in [lo, hi] that gains dv
            mid = 0.5 * (a + b)
            ok = gained(mid, todo) >= dv[todo]
            a, b = np.where(ok, a, mid), np.where(ok, mid, b)
        out[todo] = b
    return out


def summary(segments: pd.DataFrame) -> dict[str, int]:
    """How many maneuver rows, and how many flown faster than the envelope allows."""
    cruise = segments["segment"].to_numpy() == "cruise"
    moving = (segments["turn_rate"].to_numpy() != 0.0) | (
        segments["speed_start"].to_numpy() != segments["speed_end"].to_numpy())
    fast = segments["note"].astype(str).str.startswith("maneuver faster").to_numpy()
    return {"maneuvers": int((cruise & moving).sum()), "maneuvers_too_fast": int(fast.sum())}


def _layer(envelope: FlightEnvelope, altitude: np.ndarray) -> np.ndarray:
    """Index of the envelope altitude nearest to each altitude."""
    alts = envelope.altitude
    return np.argmin(np.abs(altitude[:, None] - alts[None, :]), axis=1)
