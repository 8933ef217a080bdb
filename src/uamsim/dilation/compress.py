"""Cruise compression: merge a trajectory's samples into legs of constant velocity.

Following the paper (one SUAVE segment per leg of constant velocity). Interval k of a flight
runs from sample k to sample k+1; its velocity is its displacement over its duration (equal to
the UTM's sample velocity by the trajectory invariant). A leg is a maximal run of intervals
whose velocities all lie within ``tolerance`` (m/s, vector norm) of the run's first interval.
A leg's velocity is its end-to-end displacement over its duration, so the legs reproduce the
samples at their ends exactly (to rounding) and samples inside a leg within
2 * tolerance * leg duration. Zero-duration intervals are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_TOLERANCE = 1e-3  # m/s


@dataclass(frozen=True)
class Legs:
    """Cruise legs of many missions, sorted by (mission, time); all arrays of shape (n_legs,)."""

    mission: np.ndarray   # index into the mission list (not the id)
    t0: np.ndarray
    t1: np.ndarray
    x0: np.ndarray
    y0: np.ndarray
    x1: np.ndarray
    y1: np.ndarray
    vx: np.ndarray
    vy: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.vx, self.vy)

    def __len__(self) -> int:
        return int(self.mission.size)


def compress(mission: np.ndarray, t: np.ndarray, x: np.ndarray, y: np.ndarray,
             tolerance: float = DEFAULT_TOLERANCE) -> Legs:
    """Legs of constant velocity from samples sorted by (mission, t); vectorized.

    ``mission`` is a non-decreasing integer index per sample.
    """
    n = t.size
    same = np.zeros(max(n - 1, 0), dtype=bool) if n < 2 else mission[1:] == mission[:-1]
    dt = np.diff(t) if n > 1 else np.zeros(0)
    keep = same & (dt > 1e-9)
    k = np.flatnonzero(keep)                       # interval k: sample k -> k + 1
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = (x[k + 1] - x[k]) / dt[k]
        vy = (y[k + 1] - y[k]) / dt[k]
    m = mission[k]
    start = np.ones(k.size, dtype=bool)
    if k.size:
        start[1:] = m[1:] != m[:-1]
        # candidate breaks: a velocity change between consecutive intervals
        start[1:] |= np.hypot(vx[1:] - vx[:-1], vy[1:] - vy[:-1]) > tolerance
        # refine: every interval must stay within tolerance of its leg's first interval
        idx = np.arange(k.size)
        while True:
            first = np.maximum.accumulate(np.where(start, idx, 0))
            far = np.hypot(vx - vx[first], vy - vy[first]) > tolerance
            if not far.any():
                break
            # split each run at its first too-far interval only (later ones get a new anchor)
            run = np.cumsum(start)
            far_run = run[far]
            first_far = np.ones(far_run.size, dtype=bool)
            first_far[1:] = far_run[1:] != far_run[:-1]
            start[idx[far][first_far]] = True
    leg_first = np.flatnonzero(start)
    leg_last = np.append(leg_first[1:], k.size)[: leg_first.size] - 1
    s0, s1 = k[leg_first], k[leg_last] + 1          # sample indices at the leg's ends
    t0, t1 = t[s0], t[s1]
    x0, y0, x1, y1 = x[s0], y[s0], x[s1], y[s1]
    dur = t1 - t0
    return Legs(mission=mission[s0], t0=t0, t1=t1, x0=x0, y0=y0, x1=x1, y1=y1,
                vx=(x1 - x0) / dur, vy=(y1 - y0) / dur)
