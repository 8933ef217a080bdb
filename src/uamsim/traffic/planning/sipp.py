"""Preflight planner ``sipp``: Safe Interval Path Planning on an 8-connected grid.

After Phillips & Likhachev, "SIPP: Safe interval path planning for dynamic environments"
(ICRA 2011), as used by Ramee & Mavris (SciTech 2021; repo colineRamee/UAM_simulator_scitech2021).
Assumptions: the grid is aligned on the origin with cells ``cell_size`` wide (default
v_max * dt, about one separation); a move to one of the 8 neighbours takes the fewest whole
steps that keep the speed <= v_max (1 step straight, 2 diagonal at the default size); the goal
snaps to the nearest grid point and a last leg flies to the exact destination. Time is the
simulation's step grid. Per cell, the safe intervals are the maximal runs of steps in which
holding there conflicts with no published plan (closed-form closest approach, segments found
through the (cell, step) index, computed lazily per cell). The search is A* over (cell, safe
interval) with the earliest arrival as cost and the octile move time as heuristic; every move is
checked against the published plans at the departure step chosen (the earliest one within the
source interval whose move is free and lands inside the target interval). Waiting on the ground
before take-off is free and is the ground delay.

Not within a vehicle's envelope: the grid's moves are fixed-speed steps that turn by multiples
of 45 deg at a cell and may hold in the air, which a winged vehicle cannot fly (at the paper's
settings none of its turns fits the Cora's turn rate in a step) and a rotorcraft only at
accelerations above its limits; with ``traffic.envelope = "vehicle"`` the traffic stage refuses
it (``supports_envelope`` is False).
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from uamsim.scenario import SIPPOptions
from uamsim.traffic.interfaces import TrafficContext
from uamsim.traffic.planning.plans import Plan, PlanIndex, PlanRequest, min_distance, ranges

_DIRS = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
_BATCH = 8  # departure times tried per move and round
HEURISTIC_WEIGHT = 1.2  # weighted A*: far fewer expansions; plans at most 1.2 x the optimum


class _Intervals:
    """Lazy safe intervals per grid cell over the planning window."""

    def __init__(self, index: PlanIndex, origin: np.ndarray, g: float, k0: int, K: int,
                 dt: float) -> None:
        self.index, self.origin, self.g, self.k0, self.K, self.dt = index, origin, g, k0, K, dt
        self.cache: dict[tuple[int, int], list[tuple[int, int]]] = {}  # [(first, last)]

    def pos(self, cell: tuple[int, int]) -> np.ndarray:
        return self.origin + self.g * np.array(cell, dtype=float)

    def ensure(self, cells: list[tuple[int, int]]) -> None:
        todo = [c for c in cells if c not in self.cache]
        if not todo:
            return
        xy = self.origin + self.g * np.array(todo, dtype=float)
        unsafe = np.zeros((len(todo), self.K + 1), dtype=bool)
        q, s = self.index.near_window(xy, self.k0, self.k0 + self.K)
        if q.size:
            idx = self.index
            hit = min_distance(xy[q] - idx.p0[s], -idx.v[s], self.dt) < idx.R
            unsafe[q[hit], idx.k[s[hit]] - self.k0] = True
        pad = np.zeros((len(todo), self.K + 3), dtype=np.int8)
        pad[:, 1:-1] = ~unsafe
        edges = np.diff(pad, axis=1)  # +1: a safe run starts, -1: it ended the step before
        rs, cs = np.nonzero(edges == 1)
        _, ce = np.nonzero(edges == -1)  # same rows, same order (one end per start)
        runs: list[list[tuple[int, int]]] = [[] for _ in todo]
        for r, a, b in zip(rs.tolist(), cs.tolist(), (ce - 1).tolist(), strict=True):
            runs[r].append((a, b))
        self.cache.update(zip(todo, runs, strict=True))


def _first_free(index: PlanIndex, k0: int, dt: float, x_from: np.ndarray, w: np.ndarray,
                dur: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """For each try (velocity ``w``, ``dur`` steps, departure steps ``lo .. hi`` relative to
    k0): the earliest departure whose move from ``x_from`` is free of conflicts with the
    published plans, or -1. All tries are tested in one query, ``_BATCH`` departures each per
    round (vectorized: rows = (try, departure), sub-rows = the move's steps)."""
    if len(index) == 0:
        return lo.copy()
    reach = float(np.hypot(*(w * (dur * dt)[:, None]).T).max())  # farthest point of a move
    quiet = index.window(index.cells_around(x_from, reach), k0 + int(lo.min()),
                         k0 + int((hi + dur).max()))
    if quiet.size == 0:  # nothing published near the moves: the earliest departures are free
        return lo.copy()
    out = np.full(len(lo), -1, dtype=np.int64)
    first = lo.copy()
    todo = np.arange(len(lo))
    while todo.size:
        nt = np.minimum(_BATCH, hi[todo] - first[todo] + 1)
        row_try = np.repeat(todo, nt)
        row_tau = first[row_try] + ranges(np.zeros_like(nt), nt)
        nsub = dur[row_try]
        sub_row = np.repeat(np.arange(row_try.size), nsub)
        sub = ranges(np.zeros_like(nsub), nsub)
        wt = w[row_try[sub_row]]
        conf = index.conflicts(k0 + row_tau[sub_row] + sub, x_from + wt * (dt * sub)[:, None], wt)
        blocked = np.bincount(sub_row, weights=conf, minlength=row_try.size) > 0
        free = np.flatnonzero(~blocked)
        tries, at = np.unique(row_try[free], return_index=True)  # rows are in departure order
        out[tries] = row_tau[free[at]]
        left = np.setdiff1d(todo, tries, assume_unique=True)
        first[left] += nt[np.searchsorted(todo, left)]
        todo = left[first[left] <= hi[left]]
    return out


class SIPP:
    """The SIPP planner (see :func:`plan_sipp`)."""

    Options = SIPPOptions
    supports_envelope = False  # see the module docstring

    def __init__(self, options: SIPPOptions, context: TrafficContext) -> None:
        self.options, self.context = options, context

    def plan(self, req: PlanRequest, index: PlanIndex) -> Plan | None:
        return plan_sipp(req, index, self.options)


def plan_sipp(req: PlanRequest, index: PlanIndex,
              options: SIPPOptions | None = None) -> Plan | None:
    """SIPP plan origin -> destination, or None when the search finds none within the bounds
    (departure within ``max_delay`` steps, landing within ``max_delay + max_air`` steps, at most
    ``options.max_expansions`` expanded states; grid cells ``options.cell_size`` wide)."""
    opt = options or SIPPOptions()
    dt, vmax = req.dt, req.v_max
    o = np.asarray(req.origin, float)
    d = np.asarray(req.destination, float)
    g = opt.cell_size or vmax * dt
    hop = vmax * dt
    dur_card = max(1, math.ceil(g / hop - 1e-9))
    dur_diag = max(1, math.ceil(math.sqrt(2.0) * g / hop - 1e-9))
    goal = tuple(np.rint((d - o) / g).astype(int).tolist())
    x_goal = o + g * np.array(goal, dtype=float)
    last = float(np.hypot(*(d - x_goal)))
    dur_last = math.ceil(last / hop - 1e-9) if last > 1e-9 else 0
    K = req.max_delay + req.max_air + 2 * dur_diag + dur_last
    iv = _Intervals(index, o, g, req.k0, K, dt)
    steps = [(a, b, dur_diag if a and b else dur_card,
              g * np.array([a, b], dtype=float) / ((dur_diag if a and b else dur_card) * dt))
             for a, b in _DIRS]

    def h(cell: tuple[int, int]) -> int:
        dx, dy = abs(cell[0] - goal[0]), abs(cell[1] - goal[1])
        return dur_card * (max(dx, dy) - min(dx, dy)) + dur_diag * min(dx, dy) + dur_last

    # nodes: (cell or None for the destination, arrival step, last step it may hold, parent,
    # departure step from the parent)
    nodes: list[tuple] = [((0, 0), 0, req.max_delay - 1, -1, -1)]  # ground: hold is free
    best: dict[tuple, int] = {}
    heap = [(h((0, 0)), 0, 0, 0)]
    counter = 1
    expansions = 0
    while heap:
        _, _, _, ni = heapq.heappop(heap)
        cell, t, hold_end, _, _ = nodes[ni]
        if cell is None:
            return _plan(nodes, ni, iv, d, req.k0)
        expansions += 1
        if expansions > opt.max_expansions:
            return None
        xa = iv.pos(cell)
        moves: list[tuple[tuple[int, int] | None, int, np.ndarray]] = []  # (target cell or
        #                                                    None, duration, velocity)
        if cell == goal:
            if dur_last == 0:
                return _plan(nodes, ni, iv, d, req.k0)
            moves.append((None, dur_last, (d - xa) / (dur_last * dt)))
        nbrs = [(cell[0] + a, cell[1] + b) for a, b, _, _ in steps]
        iv.ensure(nbrs)
        moves.extend((nb, dur, w) for nb, (_, _, dur, w) in zip(nbrs, steps, strict=True))
        combos = []  # (target key, velocity, duration, first and last departure step, hold end)
        for nb, dur, w in moves:
            tau_lo, tau_hi = t, min(hold_end + 1, K - dur)
            if nb is None:
                targets = [(0, tau_lo, tau_hi, 0)]
            else:  # safe intervals of the target reachable from this one
                targets = [(i, max(tau_lo, a - dur), min(tau_hi, b - dur), b)
                           for i, (a, b) in enumerate(iv.cache[nb])
                           if b >= tau_lo + dur and a <= tau_hi + dur]
            for ii, lo, hi, end in targets:
                if lo <= hi and best.get((nb, ii), K + 1) > lo + dur:
                    combos.append(((nb, ii), w, dur, lo, hi, end))
        if not combos:
            continue
        taus = _first_free(index, req.k0, dt, xa, np.array([c[1] for c in combos]),
                           np.array([c[2] for c in combos]), np.array([c[3] for c in combos]),
                           np.array([c[4] for c in combos]))
        for (key, _, dur, _, _, end), tau in zip(combos, taus.tolist(), strict=True):
            arr = tau + dur
            if tau < 0 or best.get(key, K + 1) <= arr:
                continue
            best[key] = arr
            nb = key[0]
            nodes.append((nb, arr, end, ni, tau))
            f = arr + (0 if nb is None else HEURISTIC_WEIGHT * h(nb))
            if arr + (0 if nb is None else h(nb)) <= K:
                heapq.heappush(heap, (f, -arr, counter, len(nodes) - 1))
                counter += 1
    return None


def _plan(nodes: list[tuple], ni: int, iv: _Intervals, dest: np.ndarray, k0: int) -> Plan:
    """Positions per step from the chain of nodes (ground -> ... -> destination)."""
    chain = []
    while ni >= 0:
        chain.append(nodes[ni])
        ni = nodes[ni][3]
    chain.reverse()
    start = chain[1][4] if len(chain) > 1 else 0  # departure from the ground
    pts: list[np.ndarray] = []
    for prev, node in zip(chain[:-1], chain[1:], strict=True):
        xa = iv.pos(prev[0])
        xb = dest if node[0] is None else iv.pos(node[0])
        tau, arr = node[4], node[1]
        if prev is not chain[0]:
            pts.extend([xa] * (tau - prev[1]))  # hold in the air
        dur = arr - tau
        pts.extend(xa + (xb - xa) * (i / dur) for i in range(dur))
    last = chain[-1]
    pts.append(dest if last[0] is None else iv.pos(last[0]))
    return Plan(start=k0 + start, xy=np.array(pts))
