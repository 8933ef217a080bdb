"""Loss-of-separation detection within each step, and merging into episodes per pair.

Agents move in straight lines during a step, so the distance of a pair is known at every
instant of it: d(tau) = |dp + dv tau|, tau in [0, dt]. A pair is in loss of separation (LoS)
when d < R at some instant (closed form, not only at the sampled times, so fast crossings
between samples are caught). Consecutive steps in LoS for the same pair form one episode,
recorded with its start, end and minimum distance.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def step_los(dp: np.ndarray, dv: np.ndarray, dt: float,
             R: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For pairs with relative position ``dp`` and velocity ``dv`` ((m, 2) arrays) at the step
    start: (in_los mask, tau_enter, tau_exit, d_min) within [0, dt]."""
    return _los_components(dp[:, 0], dp[:, 1], dv[:, 0], dv[:, 1], dt, R)


def _los_components(dpx: np.ndarray, dpy: np.ndarray, dvx: np.ndarray, dvy: np.ndarray,
                    dt: float,
                    R: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """step_los on component arrays; IEEE-exact operations in the order the compiled kernel
    (``uamsim.traffic.kernels_numba``) uses, so both give the same bits."""
    a = dvx * dvx + dvy * dvy
    b = dpx * dvx + dpy * dvy
    c = (dpx * dpx + dpy * dpy) - R * R
    moving = a > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(moving, np.minimum(np.maximum(-b / a, 0.0), dt), 0.0)
    dmin = np.sqrt(np.maximum(c + R * R + 2.0 * b * tau + a * tau * tau, 0.0))
    los = dmin < R
    disc = np.sqrt(np.maximum(b * b - a * c, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(moving, np.minimum(np.maximum((-b - disc) / a, 0.0), dt), 0.0)
        t2 = np.where(moving, np.minimum(np.maximum((-b + disc) / a, 0.0), dt), dt)
    return los, np.where(los, t1, np.nan), np.where(los, t2, np.nan), dmin


def pair_los(px: np.ndarray, py: np.ndarray, vx: np.ndarray, vy: np.ndarray, i: np.ndarray,
             j: np.ndarray, dt: float, R: float,
             near: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Losses of separation during one step among candidate pairs (i, j): positions at the
    step start, velocities flown during it. Pairs farther apart than ``near`` (R + 2 v_max dt:
    they cannot close to R within the step) are skipped. Returns (i, j, tau_enter, tau_exit,
    d_min) of the pairs in LoS."""
    gx, gy = px[i] - px[j], py[i] - py[j]
    cand = np.flatnonzero(gx * gx + gy * gy < near * near)
    i, j, gx, gy = i[cand], j[cand], gx[cand], gy[cand]
    los, t1, t2, dmin = _los_components(gx, gy, vx[i] - vx[j], vy[i] - vy[j], dt, R)
    return i[los], j[los], t1[los], t2[los], dmin[los]


class EpisodeTracker:
    """Merges per-step LoS intervals of flight pairs into episodes (vectorized over pairs)."""

    def __init__(self) -> None:
        self._keys = np.zeros(0, dtype=np.int64)
        self._start = np.zeros(0)
        self._end = np.zeros(0)
        self._dmin = np.zeros(0)
        self._closed: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def update(self, fa: np.ndarray, fb: np.ndarray, t_start: np.ndarray, t_end: np.ndarray,
               dmin: np.ndarray, step_start: float) -> None:
        """Add this step's LoS pairs (flight ids, absolute interval, minimum distance)."""
        if fa.size == 0 and len(self._keys) == 0:
            return  # the common step: nothing open, nothing new
        lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
        keys = (lo.astype(np.int64) << 32) | hi.astype(np.int64)
        order = np.argsort(keys, kind="stable")
        keys, t_start, t_end, dmin = keys[order], t_start[order], t_end[order], dmin[order]
        start = t_start
        if len(self._keys):
            pos = np.minimum(np.searchsorted(self._keys, keys), len(self._keys) - 1)
            # an episode continues when it was in LoS up to the end of the previous step
            cont = ((self._keys[pos] == keys) & (self._end[pos] >= step_start - 1e-6)
                    & (t_start <= step_start + 1e-6))
            start = np.where(cont, self._start[pos], t_start)
            dmin = np.where(cont, np.minimum(self._dmin[pos], dmin), dmin)
            kept = np.zeros(len(self._keys), dtype=bool)
            kept[pos[cont]] = True
            self._close(~kept)
        self._keys, self._start, self._end, self._dmin = keys, start, t_end, dmin

    def _close(self, mask: np.ndarray) -> None:
        if mask.any():
            self._closed.append((self._keys[mask], self._start[mask], self._end[mask],
                                 self._dmin[mask]))

    def finish(self) -> pd.DataFrame:
        """Close every open episode; the episodes as a los_events table."""
        self._close(np.ones(len(self._keys), dtype=bool))
        self._keys = np.zeros(0, dtype=np.int64)
        self._start, self._end, self._dmin = np.zeros(0), np.zeros(0), np.zeros(0)
        if self._closed:
            k, s, e, d = (np.concatenate(x) for x in zip(*self._closed, strict=True))
        else:
            k, s, e, d = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0), np.zeros(0))
        df = pd.DataFrame({"flight_a": k >> 32, "flight_b": k & 0xFFFFFFFF, "t_start": s,
                           "t_end": e, "min_separation": d})
        return df.sort_values(["t_start", "flight_a", "flight_b"], kind="stable",
                              ignore_index=True)
