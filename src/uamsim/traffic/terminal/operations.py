"""Terminal-area operations at vertiports with pads: pads, stands, departure release, arrival
sequencing and metering, holding - vectorized over aircraft, step by step with the traffic.

The simulator (uamsim.traffic.simulator) calls :class:`Terminal` in each step: :meth:`record`
(queue lengths), :meth:`gate` (which waiting flights may take off), :meth:`first_targets`
(where they fly first), :meth:`layers` (holds in a layer of their own), :meth:`flown` and
:meth:`snap` (holding aircraft fly their orbits exactly), :meth:`update` (after the move:
targets, sequencing, holds; returns who has arrived) and :meth:`landed` (the arrivals' pad
times). State is kept in arrays indexed by flight id, so the simulator's own reordering and
filtering of its aligned arrays need no hook.

The model (docs/vertiports.md; after Vascik & Hansman, "Development of Vertiport Capacity
Envelopes and Analysis of Their Sensitivity to Topological and Operational Factors", AIAA
SciTech 2019, AIAA 2019-0526: touchdown/lift-off pads, stands, pad and turnaround times):

- Pad clock = the simulation clock. A departure occupies a pad from its entry into the 2D
  simulation for ``takeoff_time``; an arrival from its 2D arrival for ``landing_time +
  turnaround`` (then it moves to a stand), and the pad is held for it from its clearance.
- Departures wait on the ground (the ground delay) for a pad free now, the vertiport's
  departure interval, and the scenario's access rule (separation at the departure point);
  they are released first come, first served. They do not use stands (they start from
  outside the stand area); a head-of-queue departure that has a pad and a slot but not the
  access rule's clearance counts a missed departure slot.
- Arrivals are sequenced when they come within ``radius`` of the vertiport (inside its
  approach sector, if it has one): first come, first served (strict: no one passes an
  earlier arrival of the same vertiport), each cleared when a pad is free by its earliest
  arrival time (distance / v_max), a stand is free (a full stand area blocks landing), and -
  with ``max_arrivals_per_hour`` - at least 3600 / rate after the previous clearance. That is
  time-based metering at a freeze horizon with the acceptance-rate spacing of the FAA's
  Traffic Management Advisor / Time-Based Flow Management (Swenson et al., "Design and
  Operational Evaluation of the Traffic Management Advisor at the Fort Worth Air Route Traffic
  Control Center", 1st USA/Europe ATM R&D Seminar, 1997), applied tactically each step
  instead of as a frozen schedule (with metering at most one clearance a step per vertiport).
- An arrival not cleared holds: it flies to the nearest free holding fix and orbits it
  (clockwise, at the hold speed) until cleared, then flies straight to the vertiport. Orbits
  are flown exactly (no avoidance: like a published procedure) and are separated from each
  other by the fixes' spacing (layout.py); aircraft in the terminal layer on their way to
  a fix or to the pad avoid holders with the scenario's avoidance (they can come closer
  than the spacing: losses of separation are counted).
- A cleared arrival later than its slot (earliest time + ``slot_tolerance``) counts a missed
  arrival slot; it keeps its pad.
- From the start of its hold to its arrival a flight flies in a terminal layer of its own
  (:meth:`Terminal.layers`): the dilation flies that part at the terminal altitude, 1,200 ft
  below the cruise (Table 4), so it interacts - and counts losses of separation - only with the
  other holding aircraft, not with the traffic at the cruise altitude the 2D simulation also
  holds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from uamsim.scenario import Scenario
from uamsim.traffic.terminal.layout import Layout, bearing, clamp_bearing, in_sector, unit

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

#: terminal phases of a flight (``phase`` array)
GROUND, DEPARTING, EN_ROUTE, TO_HOLD, HOLDING, CLEARED = 0, 1, 2, 3, 4, 5
UNKNOWN, NONE = -2, -1  # vertiport index not yet looked up / not a vertiport
TERMINAL_LAYER = -1  # the layer of holding flights (airspace layers are 0, 1, 2 ...)
_EPS = 1e-9
_OPS = ("vertiport", "pad", "flight_id", "operation", "t_reserved", "t_start", "t_end")


def _group_rank(group: np.ndarray) -> np.ndarray:
    """0, 1, 2 ... within each run of equal values of a sorted ``group`` array."""
    n = group.size
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    start = np.r_[True, group[1:] != group[:-1]]
    first = np.maximum.accumulate(np.where(start, np.arange(n), 0))
    return np.arange(n) - first


class Terminal:
    """The terminal model of one simulation (see the module docstring)."""

    def __init__(self, sc: Scenario, layout: Layout) -> None:
        self.L = layout
        tr = sc.traffic
        self.dt, self.v_max, self.goal = tr.dt, tr.v_max, tr.goal_tolerance
        self.omega = layout.hold_speed / layout.turn_radius  # rad/s in the orbit
        self._cap = 0
        self.f: dict[str, np.ndarray] = {}
        self._grow(1024)
        n_pads = int(layout.pads.sum())
        self.busy = np.full(n_pads, -np.inf)          # pad free from; inf: held for an arrival
        self.fix_taken = np.zeros(len(layout.fix_port), dtype=bool)
        self.stand_reserved = np.zeros(layout.n, dtype=np.int64)
        self.on_stand_port = np.zeros(0, dtype=np.int64)
        self.on_stand_until = np.zeros(0)
        self.last_clear = np.full(layout.n, -np.inf)
        self.last_departure = np.full(layout.n, -np.inf)
        self.ops: list[tuple[np.ndarray, ...]] = []
        self.queue: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self._port_tree: cKDTree | None = None  # built on the first lookup

    # ---------------------------------------------------------------- per-flight state
    _SPEC = {"o_port": (np.int64, UNKNOWN), "d_port": (np.int64, UNKNOWN),
             "phase": (np.int8, GROUND), "entry": (float, np.nan), "hold_start": (float, np.nan),
             "hold_join": (float, np.nan), "hold_end": (float, np.nan),
             "cleared": (float, np.nan), "slot": (float, np.nan), "fix": (np.int64, -1),
             "phi0": (float, 0.0), "pad": (np.int64, -1), "dmiss": (np.int32, 0),
             "amiss": (bool, False),
             "afix_x": (float, np.nan), "afix_y": (float, np.nan), "dfix_x": (float, np.nan),
             "dfix_y": (float, np.nan)}

    def _grow(self, n: int) -> None:
        if n <= self._cap:
            return
        cap = max(n, 2 * self._cap)
        for name, (dtype, fill) in self._SPEC.items():
            new = np.full(cap, fill, dtype=dtype)
            if name in self.f:
                new[: self._cap] = self.f[name]
            self.f[name] = new
        self._cap = cap

    def _ports(self, ids: np.ndarray, orig: np.ndarray, dest: np.ndarray) -> None:
        """Look up (once) which vertiport each flight starts and ends at (-1: none)."""
        self._grow(int(ids.max()) + 1 if ids.size else 0)
        todo = self.f["o_port"][ids] == UNKNOWN
        if not todo.any():
            return
        if self._port_tree is None:
            from scipy.spatial import cKDTree

            self._port_tree = cKDTree(self.L.xy)
        for key, pts in (("o_port", orig[todo]), ("d_port", dest[todo])):
            d, j = self._port_tree.query(pts)
            self.f[key][ids[todo]] = np.where(d <= 1e-6, j, NONE)

    def _terminal(self, port: np.ndarray) -> np.ndarray:
        return (port >= 0) & self.L.terminal[np.maximum(port, 0)]

    # ---------------------------------------------------------------- departures
    def gate(self, waiting: np.ndarray, ok: np.ndarray, orig: np.ndarray,
             dest: np.ndarray, t: float) -> np.ndarray:
        """The access mask ``ok`` of the waiting flights (creation order) with the pads and
        departure slots applied; books the pads of those that go."""
        if waiting.size == 0:
            return ok
        self._ports(waiting, orig, dest)
        port = self.f["o_port"][waiting]
        term = self._terminal(port)
        if not term.any():
            return ok
        L = self.L
        j = np.maximum(port, 0)
        free = self.busy <= t + _EPS
        n_free = np.bincount(L.pad_port[free], minlength=L.n)
        slot = t - self.last_departure >= L.departure_interval - _EPS
        # first come, first served among the flights the access rule lets go
        cand = np.flatnonzero(term & ok)
        order = cand[np.argsort(port[cand], kind="stable")]
        rank = _group_rank(port[order])
        pj = port[order]
        single = L.departure_interval[pj] > 0
        go = (rank < n_free[pj]) & slot[pj] & (~single | (rank == 0))
        out = ok & ~term
        out[order[go]] = True
        # missed slot: the head of a vertiport's queue had a pad and a slot, not the access
        heads = np.flatnonzero(term)
        first = heads[np.unique(port[heads], return_index=True)[1]]
        blocked = first[~ok[first] & (n_free[j[first]] > 0) & slot[j[first]]]
        self.f["dmiss"][waiting[blocked]] += 1
        leaving = order[go]
        if leaving.size:
            self._book_departures(waiting[leaving], port[leaving], rank[go], t)
        return out

    def _book_departures(self, ids: np.ndarray, port: np.ndarray, rank: np.ndarray,
                         t: float) -> None:
        L = self.L
        pad = self._nth_free_pad(port, rank, t)
        end = t + L.takeoff[port]
        self.busy[pad] = end
        self.last_departure[np.unique(port)] = t
        self.ops.append((port, pad - L.pad_first[port], ids, np.zeros(ids.size, np.int8),
                         np.full(ids.size, t), np.full(ids.size, t), end))

    def _nth_free_pad(self, port: np.ndarray, rank: np.ndarray, t: float) -> np.ndarray:
        """The rank-th pad (by index) of each vertiport among those free at ``t``."""
        L = self.L
        free = np.flatnonzero(self.busy <= t + _EPS)  # sorted, hence by port then index
        pos = np.searchsorted(L.pad_port[free], port) + rank
        return free[pos]

    def first_targets(self, ids: np.ndarray, dest: np.ndarray,
                      orig: np.ndarray) -> np.ndarray:
        """Where each departing flight (destinations ``dest``, origins ``orig``) flies first:
        its origin's departure fix (at the terminal radius in the departure sector, the
        bearing nearest to its destination's), else its en-route target."""
        o = self.f["o_port"][ids]
        target = self._en_route_target(ids, dest, orig)
        sect = self._terminal(o) & ~np.isnan(self.L.departure[np.maximum(o, 0), 0])
        self.f["phase"][ids] = np.where(sect, DEPARTING, EN_ROUTE)
        if sect.any():
            k, j = ids[sect], o[sect]
            c = self.L.xy[j]
            b = clamp_bearing(bearing(*(dest[sect] - c).T), *self.L.departure[j].T)
            fix = c + self.L.radius * unit(b)
            self.f["dfix_x"][k], self.f["dfix_y"][k] = fix[:, 0], fix[:, 1]
            target[sect] = fix
        return target

    def _en_route_target(self, ids: np.ndarray, dest: np.ndarray,
                         pos: np.ndarray) -> np.ndarray:
        """The destination, or the approach fix of a destination with an approach sector (at
        the terminal radius, the sector's bearing nearest to the flight's, at ``pos``)."""
        d = self.f["d_port"][ids]
        target = dest.copy()
        sect = self._terminal(d) & ~np.isnan(self.L.approach[np.maximum(d, 0), 0])
        if sect.any():
            k, j = ids[sect], d[sect]
            c = self.L.xy[j]
            b = clamp_bearing(bearing(*(pos[sect] - c).T), *self.L.approach[j].T)
            fix = c + self.L.radius * unit(b)
            self.f["afix_x"][k], self.f["afix_y"][k] = fix[:, 0], fix[:, 1]
            target[sect] = fix
        return target

    def layers(self, air: np.ndarray, layer: np.ndarray) -> np.ndarray:
        """The airborne flights' layers with those holding (from the start of their hold to
        their arrival) in the terminal layer, -1: only they interact with each other."""
        held = np.isfinite(self.f["hold_start"][air])
        if not held.any():
            return layer
        out = layer.astype(np.int32, copy=True)
        out[held] = TERMINAL_LAYER
        return out

    # ---------------------------------------------------------------- holding orbits
    def _orbit(self, ids: np.ndarray, t: float) -> np.ndarray:
        """Positions at time ``t`` of holding flights ``ids`` on their orbits."""
        f = self.f
        phi = f["phi0"][ids] - self.omega * (t - f["hold_join"][ids])  # clockwise
        q = self.L.fix_xy[f["fix"][ids]]
        r = self.L.turn_radius
        return q + r * np.stack([np.cos(phi), np.sin(phi)], axis=1)

    def _entry(self, ids: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The nearest point of each holder's orbit to its position ``p``, and the unit
        vector from the fix to it (east, for a flight exactly on its fix)."""
        q = self.L.fix_xy[self.f["fix"][ids]]
        gap = p - q
        dist = np.hypot(gap[:, 0], gap[:, 1])
        radial = np.where(dist[:, None] > 0, gap / np.where(dist > 0, dist, 1.0)[:, None],
                          np.array([1.0, 0.0]))
        return q + self.L.turn_radius * radial, radial

    def flown(self, air: np.ndarray, p: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
        """Velocities with the holding flights' replaced: on the orbit exactly, and one step
        onto it for those that reach it this step."""
        ph = self.f["phase"][air]
        joining = np.flatnonzero(ph == TO_HOLD)
        if joining.size:
            ids = air[joining]
            entry, radial = self._entry(ids, p[joining])
            reach = np.hypot(*(entry - p[joining]).T) <= self.v_max * self.dt * (1 - 1e-9)
            if reach.any():
                k = ids[reach]
                self.f["phase"][k] = HOLDING
                self.f["hold_join"][k] = t + self.dt
                self.f["phi0"][k] = np.arctan2(radial[reach, 1], radial[reach, 0])
                v = v.copy()
                v[joining[reach]] = (entry[reach] - p[joining[reach]]) / self.dt
        hold = np.flatnonzero(self.f["phase"][air] == HOLDING)
        ph_old = ph[hold] == HOLDING  # already orbiting before this step
        if ph_old.any():
            k = hold[ph_old]
            v = v.copy()
            v[k] = (self._orbit(air[k], t + self.dt) - p[k]) / self.dt
        return v

    def snap(self, air: np.ndarray, p: np.ndarray, t: float) -> np.ndarray:
        """Positions with the holding flights put exactly on their orbits at ``t``."""
        hold = np.flatnonzero(self.f["phase"][air] == HOLDING)
        if hold.size:
            p = p.copy()
            p[hold] = self._orbit(air[hold], t)
        return p

    # ---------------------------------------------------------------- arrivals
    def update(self, air: np.ndarray, p: np.ndarray, dest: np.ndarray, goal: np.ndarray,
               t: float) -> np.ndarray:
        """After the move at time ``t``: switch targets (``dest`` is changed in place),
        sequence the arrivals, start holds; returns the mask of arrived flights. ``goal``:
        the flights' destinations."""
        f, L = self.f, self.L
        ph = f["phase"][air]
        dport = f["d_port"][air]
        bound = self._terminal(dport)
        # departures leave their fix for the en-route target
        dep = np.flatnonzero(ph == DEPARTING)
        if dep.size:
            c = L.xy[f["o_port"][air[dep]]]
            out = np.hypot(*(p[dep] - c).T) >= L.radius * (1 - 1e-9)
            fix = np.stack([f["dfix_x"][air[dep]], f["dfix_y"][air[dep]]], axis=1)
            out |= np.hypot(*(p[dep] - fix).T) <= self.v_max * self.dt
            if out.any():
                k = dep[out]
                f["phase"][air[k]] = EN_ROUTE
                ph[k] = EN_ROUTE
                dest[k] = self._en_route_target(air[k], goal[k], p[k])
        c = L.xy[np.maximum(dport, 0)]
        dc = np.hypot(*(p - c).T)
        # en-route arrivals reaching the freeze horizon ask to be sequenced
        new = bound & (ph == EN_ROUTE) & (dc <= L.radius * (1 + 1e-12))
        if new.any():
            j = dport[new]
            ok = in_sector(bearing(*(p[new] - c[new]).T), *L.approach[j].T)
            afix = np.stack([f["afix_x"][air[new]], f["afix_y"][air[new]]], axis=1)
            ok |= np.hypot(*(p[new] - afix).T) <= self.v_max * self.dt
            new[np.flatnonzero(new)[~ok]] = False
            f["entry"][air[new]] = t
        req = np.flatnonzero(new | (bound & ((ph == TO_HOLD) | (ph == HOLDING))))
        if req.size:
            self._sequence(air, p, dest, req, new, dc, t)
        # holds in flight: the target is the nearest point of the orbit
        going = np.flatnonzero(f["phase"][air] == TO_HOLD)
        if going.size:
            dest[going] = self._entry(air[going], p[going])[0]
        done = ~bound & (np.hypot(*(p - goal).T) < self.goal)
        done |= bound & (f["phase"][air] == CLEARED) & (dc < self.goal)
        return done

    def _sequence(self, air: np.ndarray, p: np.ndarray, dest: np.ndarray, req: np.ndarray,
                  new: np.ndarray, dc: np.ndarray, t: float) -> None:
        """Clear or hold the requesting arrivals ``req`` (indices into ``air``)."""
        f, L = self.f, self.L
        ids = air[req]
        port = f["d_port"][ids]
        order = np.lexsort((ids, f["entry"][ids], port))  # vertiport, first come, id
        ids, port, req = ids[order], port[order], req[order]
        rank = _group_rank(port)
        eta = t + dc[req] / self.v_max  # earliest 2D arrival: straight in at v_max
        # the rank-th pad by free time at each vertiport (a held pad is never free)
        by_free = np.lexsort((self.busy, L.pad_port))
        has_pad = rank < L.pads[port]
        cand = by_free[L.pad_first[port] + np.minimum(rank, L.pads[port] - 1)]
        ok = has_pad & (self.busy[cand] <= eta + _EPS)
        self.on_stand_port = self.on_stand_port[self.on_stand_until > t]
        self.on_stand_until = self.on_stand_until[self.on_stand_until > t]
        used = self.stand_reserved + np.bincount(self.on_stand_port, minlength=L.n)
        ok &= rank < L.stands[port] - used[port]
        metered = L.arrival_interval[port] > 0
        ok &= ~metered | ((rank == 0) & (t - self.last_clear[port] >= L.arrival_interval[port]
                                         - _EPS))
        # strict first come, first served: cleared only behind cleared ones
        bad = np.cumsum(~ok)
        start = np.flatnonzero(rank == 0)
        before = np.repeat(bad[start] - (~ok[start]), np.diff(np.r_[start, rank.size]))
        clear = (bad - before) == 0
        if clear.any():
            k, j, pad = ids[clear], port[clear], cand[clear]
            held = f["fix"][k] >= 0
            self.fix_taken[f["fix"][k[held]]] = False
            f["fix"][k] = -1
            f["hold_end"][k[held]] = t
            f["phase"][k] = CLEARED
            f["cleared"][k], f["slot"][k], f["pad"][k] = t, eta[clear], pad
            self.busy[pad] = np.inf
            np.add.at(self.stand_reserved, j[np.isfinite(L.stands[j])], 1)
            self.last_clear[np.unique(j)] = t
            dest[req[clear]] = L.xy[j]
        start_hold = ~clear & new[req]
        if start_hold.any():
            self._assign_fixes(ids[start_hold], port[start_hold], p[req[start_hold]], t)

    def _assign_fixes(self, ids: np.ndarray, port: np.ndarray, p: np.ndarray,
                      t: float) -> None:
        """The nearest free holding fix of its vertiport to each new holder; ties go to the
        earlier flight (ids are in first-come order), the others try again (rounds)."""
        f = self.f
        f["phase"][ids] = TO_HOLD
        f["hold_start"][ids] = t
        todo = np.arange(ids.size)
        while todo.size:
            L = self.L
            d = np.hypot(p[todo, None, 0] - L.fix_xy[None, :, 0],
                         p[todo, None, 1] - L.fix_xy[None, :, 1])
            d[(L.fix_port[None, :] != port[todo, None]) | self.fix_taken[None, :]] = np.inf
            best = np.argmin(d, axis=1)
            if not np.isfinite(d[np.arange(todo.size), best]).all():
                L.add_ring()  # a vertiport's fixes are all taken: one more ring everywhere
                self.fix_taken = np.r_[self.fix_taken,
                                       np.zeros(len(L.fix_port) - self.fix_taken.size, bool)]
                continue
            _, first = np.unique(best, return_index=True)  # earliest claimant of each fix
            won = todo[first]
            f["fix"][ids[won]] = best[first]
            self.fix_taken[best[first]] = True
            todo = np.setdiff1d(todo, won)

    def landed(self, ids: np.ndarray, t_arrival: np.ndarray) -> None:
        """Arrived flights ``ids`` (2D arrival times): pads occupied for landing +
        turnaround, then a stand for the stand time; missed slots counted."""
        f, L = self.f, self.L
        mine = self._terminal(f["d_port"][ids]) & (f["pad"][ids] >= 0)
        if not mine.any():
            return
        k, ta = ids[mine], t_arrival[mine]
        j, pad = f["d_port"][k], f["pad"][k]
        end = ta + L.landing[j] + L.turnaround[j]
        self.busy[pad] = end
        self.ops.append((j, pad - L.pad_first[j], k, np.ones(k.size, np.int8), f["cleared"][k],
                         ta, end))
        limited = np.isfinite(L.stands[j])
        np.add.at(self.stand_reserved, j[limited], -1)
        self.on_stand_port = np.r_[self.on_stand_port, j[limited]]
        self.on_stand_until = np.r_[self.on_stand_until, end[limited] + L.stand_time[j[limited]]]
        f["amiss"][k] = ta > f["slot"][k] + L.slot_tolerance + _EPS

    # ---------------------------------------------------------------- records
    def record(self, t: float, air: np.ndarray, waiting: np.ndarray, orig: np.ndarray,
               dest: np.ndarray) -> None:
        """Queue lengths at each terminal vertiport at time ``t`` (airborne flights ``air``,
        ``waiting`` on the ground with their origins and destinations)."""
        L, f = self.L, self.f
        ph = f["phase"][air]
        hold = air[(ph == TO_HOLD) | (ph == HOLDING)]
        holding = np.bincount(f["d_port"][hold], minlength=L.n)
        self._ports(waiting, orig, dest)
        wport = f["o_port"][waiting]
        wport = wport[wport >= 0]
        ground = np.bincount(wport, minlength=L.n)
        busy = np.bincount(L.pad_port[self.busy > t + _EPS], minlength=L.n)
        stands = self.stand_reserved + np.bincount(
            self.on_stand_port[self.on_stand_until > t], minlength=L.n)
        self.queue.append((t, holding, ground, busy, stands))

    def pad_operations(self) -> pd.DataFrame:
        """One row per pad operation (schemas.PAD_OPERATIONS)."""
        if not self.ops:
            cols = [np.zeros(0, np.int64)] * 3 + [np.zeros(0, np.int8)] + [np.zeros(0)] * 3
        else:
            cols = [np.concatenate(c) for c in zip(*self.ops, strict=True)]
        df = pd.DataFrame(dict(zip(_OPS, cols, strict=True)))
        df["vertiport"] = np.asarray(self.L.names, dtype=object)[df["vertiport"].to_numpy(int)]
        df["operation"] = np.where(df["operation"].to_numpy() == 1, "arrival", "departure")
        return df.sort_values(["t_start", "flight_id"], kind="stable", ignore_index=True)

    def queues(self) -> pd.DataFrame:
        """Queue lengths over time at each terminal vertiport (schemas.VERTIPORT_QUEUES)."""
        ports = np.flatnonzero(self.L.terminal)
        n = len(self.queue)
        if n == 0:
            return pd.DataFrame({"t": np.zeros(0), "vertiport": np.zeros(0, object),
                                 **{c: np.zeros(0, np.int64) for c in
                                    ("holding", "waiting", "pads_busy", "stands_used")}})
        t = np.array([q[0] for q in self.queue])
        stack = [np.stack([q[i] for q in self.queue])[:, ports] for i in range(1, 5)]
        return pd.DataFrame({
            "t": np.repeat(t, ports.size),
            "vertiport": np.tile(np.asarray(self.L.names, dtype=object)[ports], n),
            "holding": stack[0].ravel(), "waiting": stack[1].ravel(),
            "pads_busy": stack[2].ravel(), "stands_used": stack[3].ravel()})

    # ---------------------------------------------------------------- the flights table
    def flight_columns(self, ids: np.ndarray, orig: np.ndarray, dest: np.ndarray,
                       t_end: float) -> dict[str, np.ndarray]:
        """The terminal columns of the flights table (schemas.VERTIPORT_FLIGHT_EXTRAS) for
        flights ``ids`` (every flight, in id order)."""
        self._ports(ids, orig, dest)
        f, L = self.f, self.L
        o, d = f["o_port"][ids], f["d_port"][ids]
        held = np.isfinite(f["hold_start"][ids])
        end = np.where(np.isfinite(f["hold_end"][ids]), f["hold_end"][ids], t_end)
        hold = np.where(held, end - f["hold_start"][ids],
                        np.where(np.isfinite(f["entry"][ids]), 0.0, np.nan))
        return {
            "terminal_entry": f["entry"][ids].copy(), "hold_start": f["hold_start"][ids].copy(),
            "hold_join": f["hold_join"][ids].copy(), "hold_end": f["hold_end"][ids].copy(),
            "hold_time": hold, "cleared": f["cleared"][ids].copy(),
            "slot": f["slot"][ids].copy(), "missed_arrival_slot": f["amiss"][ids].copy(),
            "missed_departure_slots": f["dmiss"][ids].copy(),
            "arrival_procedure": np.where(self._terminal(d),
                                          L.arrival_procedure[np.maximum(d, 0)], np.nan),
            "departure_procedure": np.where(self._terminal(o),
                                            L.departure_procedure[np.maximum(o, 0)], np.nan),
        }
