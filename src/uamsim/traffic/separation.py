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
    """For pairs with relative position ``dp`` and velocity ``dv`` at the step start:
    (in_los mask, tau_enter, tau_exit, d_min) within [0, dt]."""
    a = np.einsum("ij,ij->i", dv, dv)
    b = np.einsum("ij,ij->i", dp, dv)
    c = np.einsum("ij,ij->i", dp, dp) - R * R
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(a > 0, np.clip(-b / a, 0.0, dt), 0.0)
    dmin = np.sqrt(np.maximum(c + R * R + 2 * b * tau + a * tau * tau, 0.0))
    los = dmin < R
    disc = np.sqrt(np.maximum(b * b - a * c, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(a > 0, (-b - disc) / a, -np.inf)
        t2 = np.where(a > 0, (-b + disc) / a, np.inf)
    t1 = np.where(los, np.clip(t1, 0.0, dt), np.nan)
    t2 = np.where(los, np.clip(t2, 0.0, dt), np.nan)
    return los, t1, t2, dmin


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
