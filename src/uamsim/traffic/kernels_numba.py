"""Compiled (numba) kernels of the traffic step: uniform-grid neighbour search, MVP and
loss-of-separation detection fused per agent.

Imported only through :mod:`uamsim.traffic.kernels`, which falls back to the NumPy reference
(:func:`uamsim.traffic.avoidance.mvp`, :func:`uamsim.traffic.separation.pair_los`) when numba
is missing. The arithmetic of every pair is the reference's, operation by operation (IEEE
add, multiply, divide and square root only; no fastmath, so no fused multiply-add), and each
ownship's corrections are summed in ascending intruder index as the reference does: both
paths give the same bits (tested).

The grid: square cells, agents sorted by cell with a stable counting sort; the neighbours
within the search radius of an agent are in the block of cells ``reach`` cells around its own
(reach = ceil(radius / cell)). The kernels read the agents' states in that sorted order
(arrays ``s*``), so an agent's candidates are contiguous runs of memory; ``order[q]`` maps
sorted position q back to the agent's index. The MVP kernel comes as ``*_parallel``
(``prange`` over blocks of agents) and ``*_serial``: for small N one step's work is too short
for the fork/join of the threads to pay.
"""

from __future__ import annotations

from typing import Literal, TypedDict

import numba  # noqa: F401  (kernels.py asks numba.get_num_threads through it)
import numpy as np
from numba import njit, prange


class _JitOptions(TypedDict):
    """The options every kernel is compiled with (typed, so njit's overloads match them)."""

    cache: bool
    error_model: Literal["python", "numpy"]
    nogil: bool


_OPTS: _JitOptions = {"cache": True, "error_model": "numpy", "nogil": True}
_CHUNK = 256  # agents per parallel work item


@njit(**_OPTS)
def build_grid(px, py, x0, y0, cell, nx, ny):  # pragma: no cover - compiled
    """Agents sorted by cell (stable: ascending index within a cell) and each cell's start
    offset in that order (``start[c] ... start[c + 1] - 1``)."""
    n = px.size
    cid = np.empty(n, dtype=np.int64)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for k in range(n):
        cid[k] = _cell_x(px[k], x0, cell, nx) * ny + _cell_x(py[k], y0, cell, ny)
        start[cid[k] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for k in range(n):
        order[fill[cid[k]]] = k
        fill[cid[k]] += 1
    return order, start


@njit(inline="always", **_OPTS)
def _cell_x(x, x0, cell, nx):
    return min(int((x - x0) / cell), nx - 1)


@njit(**_OPTS)
def _max_block(start, nx, ny, reach):  # pragma: no cover - compiled
    """The most agents in any block of (2 reach + 1)^2 cells: no agent has more candidates."""
    best = 0
    for cx in range(nx):
        for cy in range(ny):
            tot = 0
            lo, hi = max(cy - reach, 0), min(cy + reach + 1, ny)
            for gx in range(max(cx - reach, 0), min(cx + reach + 1, nx)):
                tot += start[gx * ny + hi] - start[gx * ny + lo]
            best = max(best, tot)
    return best


@njit(inline="always", **_OPTS)
def _mvp_pair(dpx, dpy, dvx, dvy, R2, Rp, sens2, thr, lookahead, ignore_past):
    """One directed pair's correction (fx, fy, active); the reference's _mvp_components."""
    d2 = dpx * dpx
    d2 += dpy * dpy
    if not (d2 <= sens2 and d2 > 0.0):  # tested first: most candidates are beyond sensing
        return 0.0, 0.0, False
    dv2 = dvx * dvx
    dv2 += dvy * dvy
    dpdv = dpx * dvx
    dpdv += dpy * dvy
    moving = dv2 > 0.0
    h2 = dpdv * dpdv / dv2 if moving else 0.0
    h2 = d2 - h2
    if not h2 < R2:
        return 0.0, 0.0, False
    tcpa = -dpdv / dv2 if moving else 0.0
    if ignore_past and not tcpa > 0.0:
        return 0.0, 0.0, False
    if not tcpa <= lookahead:
        return 0.0, 0.0, False
    cx = dpx + dvx * tcpa
    cy = dpy + dvy * tcpa
    h = np.sqrt(cx * cx + cy * cy)
    dist = np.sqrt(d2)
    if h <= thr:
        cx = dpy / dist * thr
        cy = -dpx / dist * thr
        h = thr
    if dist > Rp:
        a = Rp / dist
        b = h / dist
        cos_ang = np.sqrt(1.0 - a * a) * np.sqrt(1.0 - b * b) + a * b
        needed = Rp / cos_ang - h
    elif tcpa > 0.0:
        needed = Rp - h
    else:
        needed = 0.0
    t_abs = abs(tcpa)
    scale = needed / (t_abs * h) if t_abs > 1e-9 else 0.0
    return cx * scale, cy * scale, True


@njit(**_OPTS)
def _mvp_chunk(c, cap, order, start, nx, ny, reach, cell, x0, y0, spx, spy, svx, svy, svdx,
               svdy, slayer, R2, Rp, sens2, thr, lookahead, ignore_past, ox, oy):
    """The MVP work of sorted agents c * _CHUNK ... (c + 1) * _CHUNK - 1 (compiled once, called
    by both variants: one call per block of agents costs nothing next to the block's work)."""
    n = spx.size
    # one buffer per work item, never reallocated: arrays (re)bound inside the hot loop would
    # cost reference counting on every iteration
    bj = np.empty(cap, dtype=np.int64)
    bx = np.empty(cap)
    by = np.empty(cap)
    cand = np.empty(cap, dtype=np.int64)
    for k in range(c * _CHUNK, min(n, (c + 1) * _CHUNK)):
        pxi, pyi, vdxi, vdyi, li = spx[k], spy[k], svdx[k], svdy[k], slayer[k]
        cx, cy = _cell_x(pxi, x0, cell, nx), _cell_x(pyi, y0, cell, ny)
        m = 0
        for gx in range(max(cx - reach, 0), min(cx + reach + 1, nx)):
            lo = start[gx * ny + max(cy - reach, 0)]
            hi = start[gx * ny + min(cy + reach + 1, ny)]
            # pass 1 over one run of sorted agents (cells gy - reach ... gy + reach), without
            # branches: the candidates in conflict (miss distance below R within sensing), by
            # the reference's own arithmetic; d2 > 0 leaves out the agent itself (the
            # reference has no such pair)
            nc = 0
            for q in range(lo, hi):
                dpx = pxi - spx[q]
                dpy = pyi - spy[q]
                dvx = vdxi - svx[q]
                dvy = vdyi - svy[q]
                d2 = dpx * dpx + dpy * dpy
                dv2 = dvx * dvx + dvy * dvy
                dpdv = dpx * dvx + dpy * dvy
                h2 = d2 - (dpdv * dpdv / dv2 if dv2 > 0.0 else 0.0)
                cand[nc] = q
                nc += (d2 <= sens2) & (d2 > 0.0) & (h2 < R2) & (slayer[q] == li)
            for e in range(nc):  # pass 2: the full correction of each
                q = cand[e]
                fx, fy, hit = _mvp_pair(pxi - spx[q], pyi - spy[q], vdxi - svx[q],
                                        vdyi - svy[q], R2, Rp, sens2, thr, lookahead,
                                        ignore_past)
                if hit:  # insertion in ascending intruder index
                    j = order[q]
                    p = m
                    while p > 0 and bj[p - 1] > j:
                        bj[p] = bj[p - 1]
                        bx[p] = bx[p - 1]
                        by[p] = by[p - 1]
                        p -= 1
                    bj[p] = j
                    bx[p] = fx
                    by[p] = fy
                    m += 1
        i = order[k]
        if m:
            sx = 0.0
            sy = 0.0
            for p in range(m):
                sx += bx[p]
                sy += by[p]
            ox[i] = vdxi + sx
            oy[i] = vdyi + sy
        else:
            ox[i] = vdxi
            oy[i] = vdyi


@njit(parallel=True, **_OPTS)
def mvp_grid_parallel(order, start, nx, ny, reach, cell, x0, y0, spx, spy, svx, svy, svdx, svdy,
                      slayer, R, sens, thr, lookahead, ignore_past):  # pragma: no cover
    """MVP velocities (vx, vy) = vd + sum of corrections, by agent index, every agent against
    its neighbours within the sensing radius in its layer; sums in ascending intruder index."""
    n = spx.size
    ox, oy = np.empty(n), np.empty(n)
    cap = _max_block(start, nx, ny, reach)
    for c in prange((n + _CHUNK - 1) // _CHUNK):
        _mvp_chunk(c, cap, order, start, nx, ny, reach, cell, x0, y0, spx, spy, svx, svy, svdx,
                   svdy, slayer, R * R, 1.1 * R, sens * sens, thr, lookahead, ignore_past, ox,
                   oy)
    return ox, oy


@njit(**_OPTS)
def mvp_grid_serial(order, start, nx, ny, reach, cell, x0, y0, spx, spy, svx, svy, svdx, svdy,
                    slayer, R, sens, thr, lookahead, ignore_past):  # pragma: no cover
    """mvp_grid_parallel on one thread."""
    n = spx.size
    ox, oy = np.empty(n), np.empty(n)
    cap = _max_block(start, nx, ny, reach)
    for c in range((n + _CHUNK - 1) // _CHUNK):
        _mvp_chunk(c, cap, order, start, nx, ny, reach, cell, x0, y0, spx, spy, svx, svy, svdx,
                   svdy, slayer, R * R, 1.1 * R, sens * sens, thr, lookahead, ignore_past, ox,
                   oy)
    return ox, oy


@njit(inline="always", **_OPTS)
def _los_pair(dpx, dpy, dvx, dvy, dt, R):
    """The reference's _los_components for one pair: (in LoS, tau_enter, tau_exit, d_min)."""
    a = dvx * dvx + dvy * dvy
    b = dpx * dvx + dpy * dvy
    c = (dpx * dpx + dpy * dpy) - R * R
    moving = a > 0
    tau = min(max(-b / a, 0.0), dt) if moving else 0.0
    dmin = np.sqrt(max(c + R * R + 2.0 * b * tau + a * tau * tau, 0.0))
    disc = np.sqrt(max(b * b - a * c, 0.0))
    t1 = min(max((-b - disc) / a, 0.0), dt) if moving else 0.0
    t2 = min(max((-b + disc) / a, 0.0), dt) if moving else dt
    return dmin < R, t1, t2, dmin


@njit(inline="always", **_OPTS)
def _los_agent(k, slot, write, order, start, nx, ny, cell, x0, y0, spx, spy, svx, svy, slayer,
               dt, R, near2, oi, oj, o1, o2, od):
    """The LoS pairs (i < j) of sorted agent k, written from ``slot`` on when ``write``;
    returns the slot after the last. Cells are at least ``near`` wide (reach 1)."""
    i = order[k]
    pxi, pyi, vxi, vyi, li = spx[k], spy[k], svx[k], svy[k], slayer[k]
    cx, cy = _cell_x(pxi, x0, cell, nx), _cell_x(pyi, y0, cell, ny)
    for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
        for q in range(start[gx * ny + max(cy - 1, 0)], start[gx * ny + min(cy + 2, ny)]):
            j = order[q]
            if j <= i or slayer[q] != li:
                continue
            gpx = pxi - spx[q]
            gpy = pyi - spy[q]
            if not gpx * gpx + gpy * gpy < near2:
                continue
            hit, t1, t2, dmin = _los_pair(gpx, gpy, vxi - svx[q], vyi - svy[q], dt, R)
            if hit:
                if write:
                    oi[slot] = i
                    oj[slot] = j
                    o1[slot] = t1
                    o2[slot] = t2
                    od[slot] = dmin
                slot += 1
    return slot


@njit(**_OPTS)
def los_grid(order, start, nx, ny, cell, x0, y0, spx, spy, svx, svy, slayer, dt, R,
             near):  # pragma: no cover - compiled
    """Pairs (i < j, same layer, closer than ``near`` at the step start) in loss of separation
    during the step: (i, j, tau_enter, tau_exit, d_min). Two passes: count, then fill. One
    thread: with cells about ``near`` wide an agent has a few candidates, and the work is too
    short for threads to pay."""
    n = spx.size
    near2 = near * near
    count = np.zeros(n + 1, dtype=np.int64)
    ei, ef = np.empty(0, dtype=np.int64), np.empty(0)
    for k in range(n):
        count[k + 1] = _los_agent(k, 0, False, order, start, nx, ny, cell, x0, y0, spx, spy,
                                  svx, svy, slayer, dt, R, near2, ei, ei, ef, ef, ef)
    for k in range(n):
        count[k + 1] += count[k]
    total = count[n]
    oi, oj = np.empty(total, dtype=np.int64), np.empty(total, dtype=np.int64)
    o1, o2, od = np.empty(total), np.empty(total), np.empty(total)
    if total:
        for k in range(n):
            if count[k + 1] > count[k]:
                _los_agent(k, count[k], True, order, start, nx, ny, cell, x0, y0, spx, spy,
                           svx, svy, slayer, dt, R, near2, oi, oj, o1, o2, od)
    return oi, oj, o1, o2, od
