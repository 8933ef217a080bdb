"""The 2D agent-based UTM simulation loop (fixed time step), vectorized over agents.

After Ramee & Mavris, "Development of a framework to compare low-altitude unmanned air traffic
management systems" (AIAA SciTech 2021; repo colineRamee/UAM_simulator_scitech2021).
State is a struct of NumPy arrays; neighbours come from a uniform grid in compiled kernels
(uamsim.traffic.kernels, numba) or from a k-d tree (scipy cKDTree) on the NumPy reference path,
which gives the same bits, so a step costs O(N + pairs), never O(N^2). Each step:

1. waiting agents ask access control whether they may take off;
2. every airborne agent computes its next velocity from the same snapshot (avoidance);
3. all agents move p <- p + v dt (losses of separation are found in closed form along it);
4. arrived agents (within the goal tolerance) are removed, new agents are created;
5. the stop rule is tested.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import pyarrow as pa
from scipy.spatial import cKDTree

from uamsim.scenario import Scenario
from uamsim.schemas import FLIGHTS, LOS_EVENTS, TRAJECTORIES, VERTIPORT_FLIGHT_EXTRAS
from uamsim.traffic import kernels, registry
from uamsim.traffic.avoidance import clamp_speed
from uamsim.traffic.demand import draw_od
from uamsim.traffic.envelope import EnvelopeLimiter
from uamsim.traffic.interfaces import CompiledAvoidance, PlannedAccess, TrafficContext
from uamsim.traffic.limits import ROW_GROUP
from uamsim.traffic.metrics import traffic_metrics
from uamsim.traffic.separation import EpisodeTracker, pair_los
from uamsim.traffic.terminal import build_terminal
from uamsim.traffic.terminal.tables import (
    has_vertiport_model,
    summary_metrics,
    vertiport_columns,
    vertiport_metrics,
)
from uamsim.vehicles.envelope import scenario_envelope
from uamsim.weather import wind_field

WAITING, AIRBORNE, FINISHED, CANCELLED = 0, 1, 2, 3
_STATUS = {WAITING: "grounded_at_end", AIRBORNE: "airborne_at_end", FINISHED: "finished",
           CANCELLED: "cancelled"}

_NONE = np.zeros(0, dtype=np.int64)
_REORDER_MIN, _REORDER_EVERY = 2000, 10  # agents, steps: spatial reordering (_reorder)
_OD_BATCH, _OD_BATCH_MAX = 256, 1 << 16  # origin/destination pairs drawn ahead

Progress = Callable[[float, int, int], None]  # (t, valid finished, flights created)
Sink = Callable[[pa.Table], None]  # takes trajectory rows, one row group at a time


def _expected_agents(sc: Scenario) -> float:
    """About how many agents a run holds at once (the choice of kernels): n in density mode,
    the listed flights of a schedule, rate x a mean trip (half the airspace's width plus
    height, at v_max) for Poisson departures."""
    if sc.demand.model == "schedule":
        return float(len(sc.demand.flights))
    lvl = sc.traffic.level
    if lvl.mode == "density":
        return float(lvl.n_agents)
    trip = sum(sc.airspace.extent) / 2 / sc.traffic.v_max
    return lvl.departures_per_hour / 3600.0 * trip


@dataclass
class TrafficResult:
    """The traffic stage's tables (pandas) and the time markers of the run."""

    flights: pd.DataFrame
    trajectories: pd.DataFrame
    los_events: pd.DataFrame
    t_end: float
    t_density: float | None
    t0: float
    steps: int
    metrics: dict = field(default_factory=dict)
    trajectory_rows: int = 0  # recorded; with a sink they went there, not into trajectories
    #: vertiports with pads (uamsim.traffic.terminal): pad operations and queues, else None
    pad_operations: pd.DataFrame | None = None
    vertiport_queues: pd.DataFrame | None = None
    vertiports: pd.DataFrame | None = None  # per-vertiport metrics (schemas.VERTIPORTS)


class _Flights:
    """Every flight ever created, as growing columns indexed by flight id."""

    def __init__(self, capacity: int = 1024) -> None:
        self.n = 0
        self._cap = 0
        self.cols: dict[str, np.ndarray] = {}
        self._spec = {"orig": (2, float), "dest": (2, float), "desired": (0, float),
                      "departed": (0, float), "arrival": (0, float), "status": (0, np.int8),
                      "length": (0, float), "layer": (0, np.int32), "valid": (0, bool),
                      "reversals": (0, np.int32)}
        self._grow(capacity)

    def _grow(self, cap: int) -> None:
        for name, (width, dtype) in self._spec.items():
            shape = (cap, width) if width else (cap,)
            new = np.full(shape, np.nan) if dtype is float else np.zeros(shape, dtype=dtype)
            if name in self.cols:
                new[: self.n] = self.cols[name][: self.n]
            self.cols[name] = new
        self._cap = cap

    def add(self, orig: np.ndarray, dest: np.ndarray, desired: np.ndarray,
            layer: np.ndarray) -> np.ndarray:
        k = len(orig)
        while self.n + k > self._cap:
            self._grow(self._cap * 2)
        ids = np.arange(self.n, self.n + k)
        c = self.cols
        c["orig"][ids], c["dest"][ids], c["desired"][ids] = orig, dest, desired
        c["status"][ids], c["length"][ids], c["layer"][ids] = WAITING, 0.0, layer
        self.n += k
        return ids

    def __getitem__(self, name: str) -> np.ndarray:
        return self.cols[name][: self.n]


class Simulation:
    """One traffic simulation; call :meth:`run` once."""

    def __init__(self, sc: Scenario, progress: Progress | None = None,
                 backend: str | None = None, sink: Sink | None = None) -> None:
        self.sc = sc
        tr = sc.traffic
        self.dt = tr.dt
        self.R = tr.min_separation
        self.rng = np.random.default_rng(np.random.SeedSequence([sc.seed, 0x7AFF1C]))
        self.context = context = traffic_context(sc)
        self.limiter = context.envelope  # the vehicle's envelope, or None (traffic.envelope)
        self.v_bound = context.max_ground_speed  # no flight is faster over the ground
        self.access = registry.build("access", tr.access, sc, context)
        self.access_needs_tree = getattr(self.access, "needs_tree", True)
        # planned access (strategic): flights fly published 4D plans (uamsim.traffic.planning)
        self.strategic = self.access if isinstance(self.access, PlannedAccess) else None
        self.avoid = registry.build("avoidance", tr.avoidance, sc, context)
        self.structure = registry.build("structure", sc.airspace.structure, sc, context)
        # vertiports with pads (None: no terminal model), holds no slower than the envelope
        self.terminal = build_terminal(sc, 0.0 if self.limiter is None
                                       else self.limiter.min_ground_speed_any_heading())
        if self.terminal is not None:  # a hold may be faster than v_max (the envelope's floor)
            self.v_bound = max(self.v_bound, self.terminal.L.hold_speed)
        self.layered = sc.airspace.structure != "free"  # pairs must share a layer to interact
        self.layered |= self.terminal is not None  # holds fly in a terminal layer of their own
        # compiled kernels or the NumPy reference (uamsim.traffic.kernels; same results): the
        # compiled path finds no pairs for the avoidance, so it needs a method that finds its
        # own (a compiled kernel) or needs none
        self.backend = kernels.choose(backend, _expected_agents(sc))
        self.kernel = isinstance(self.avoid, CompiledAvoidance)  # once: Protocol checks are slow
        self.compiled = self.backend == "numba" and (self.kernel or not self.avoid.needs_pairs)
        # pairs that can come within R during a step must be found even if beyond sensing
        self.pair_radius = max(tr.sensing_radius, self.R + 2 * self.v_bound * self.dt)
        self.progress = progress
        self.f = _Flights()
        # (np.ndarray: not the shapes NumPy's stubs infer from these empty starts)
        self.air: np.ndarray = np.zeros(0, dtype=np.int64)  # flight ids of airborne agents
        self.dest: np.ndarray = np.zeros((0, 2))  # their destinations (aligned with air, p, v)
        self.p: np.ndarray = np.zeros((0, 2))
        self.v: np.ndarray = np.zeros((0, 2))
        # airborne since this step (envelope: no limit yet)
        self.fresh: np.ndarray = np.zeros(0, dtype=bool)
        self.waiting = np.zeros(0, dtype=np.int64)  # flight ids, creation order
        self.episodes = EpisodeTracker()
        self.traj: list[tuple[np.ndarray, ...]] = []  # trajectory rows not yet handed on
        self._traj_rows = 0  # rows in self.traj
        self.trajectory_rows = 0  # rows recorded in all
        self.sink = sink
        self._writer = ThreadPoolExecutor(1, "uamsim-trajectories") if sink is not None else None
        self._pending: Future | None = None  # the row group being written
        self.t = 0.0
        self.steps = 0
        self.t_density: float | None = None
        self.t0 = tr.level.warmup if tr.level.mode == "poisson" else np.inf
        if sc.demand.model == "schedule":  # every listed flight counts
            self.t0 = 0.0
            deps = [r.departure for r in sc.demand.flights]
            self._order = sorted(range(len(deps)), key=lambda i: (deps[i], i))
        self._next_request = 0
        self._od: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 2)), np.zeros((0, 2)))
        self._od_first = self._od_next = 0  # flight ids [first, next) drawn ahead in _od
        self._od_batch = _OD_BATCH // 2
        self._allowed = 0  # density ramp-up: agents allowed in the system so far
        self._last_added = 0.0  # time of the last ramp-up addition (rule "original")
        self._old_left = -1  # agents created before t_density still in the system
        self.valid_finished = 0
        self.last_valid_removal: float | None = None
        # Poisson departures: the first one an exponential gap after t = 0, like every other
        self._next_poisson = (self.rng.exponential(3600.0 / tr.level.departures_per_hour)
                              if tr.level.mode == "poisson" else 0.0)

    # ---------------------------------------------------------------- demand
    def _create(self, k: int, desired: np.ndarray) -> None:
        if k > 0:
            first = self.f.n
            if first + k > self._od_next:
                # draws are counter-based (flight i's pair depends on the seed and i only), so
                # drawing ahead in batches gives the same pairs at a fraction of the calls; the
                # batch doubles each time (up to _OD_BATCH_MAX): a call costs O(vertiports)
                self._od_batch = min(2 * self._od_batch, _OD_BATCH_MAX)
                ids = np.arange(first, first + max(k, self._od_batch))
                self._od, self._od_first, self._od_next = draw_od(self.sc, ids), first, ids[-1] + 1
            lo = first - self._od_first
            self._add(self._od[0][lo:lo + k], self._od[1][lo:lo + k], desired)

    def _add(self, o: np.ndarray, d: np.ndarray, desired: np.ndarray) -> None:
        layer = self.structure.assign(o, d)
        ids = self.f.add(o, d, desired, layer)
        self.f.cols["valid"][ids] = desired >= self.t0
        self.waiting = np.concatenate([self.waiting, ids])

    def _spawn(self) -> None:
        lvl = self.sc.traffic.level
        if self.sc.demand.model == "schedule":
            reqs = self.sc.demand.flights
            k = 0
            while self._next_request + k < len(reqs) and \
                    reqs[self._order[self._next_request + k]].departure <= self.t + 1e-9:
                k += 1
            if k:
                chosen = [reqs[i] for i in self._order[self._next_request:self._next_request + k]]
                self._next_request += k
                o = np.array([[r.origin_x, r.origin_y] for r in chosen])
                d = np.array([[r.destination_x, r.destination_y] for r in chosen])
                self._add(o, d, np.array([r.departure for r in chosen]))
        elif lvl.mode == "density":
            # ramp-up: the allowed count grows to n; every agent that left meanwhile (and
            # after it) is replaced at once, so the count stays at the allowed one
            n = lvl.n_agents
            self._allowed = self._ramp_allowed(n, lvl.ramp_time / n, lvl.ramp)
            in_system = self.air.size + self.waiting.size
            k = max(self._allowed - in_system, 0)
            self._create(k, np.full(k, self.t))
            if self.t_density is None and in_system + k >= n:
                self.t_density = self.t
                self._old_left = in_system + k
        else:
            rate = lvl.departures_per_hour / 3600.0
            times = []
            while self._next_poisson <= self.t:
                times.append(self._next_poisson)
                self._next_poisson += self.rng.exponential(1.0 / rate)
            self._create(len(times), np.asarray(times))

    def _ramp_allowed(self, n: int, interval: float, rule: str) -> int:
        """How many agents the density ramp-up allows in the system at time t."""
        if interval == 0.0 or self._allowed >= n:
            return n
        if rule == "schedule":  # the k-th agent at the first step time >= k interval
            return min(n, int(np.floor(self.t / interval + 1e-9)) + 1)
        # the original's environment.add_agents: one agent at t = 0, then at most one per step
        # and only when strictly more than the interval has passed since the last addition
        if self._allowed == 0 or self.t - self._last_added > interval:
            self._last_added = self.t
            return self._allowed + 1
        return self._allowed

    # ---------------------------------------------------------------- loop
    def _take_off(self) -> None:
        if self.terminal is not None:  # queue lengths at the vertiports, at every step
            w = self.waiting
            self.terminal.record(self.t, self.air, w, self.f["orig"][w], self.f["dest"][w])
        if self.waiting.size == 0:
            return
        if self.strategic is not None:
            ok = self._planned_departures(self.strategic)
        else:
            origins = self.f["orig"][self.waiting]
            tree = cKDTree(self.p) if self.access_needs_tree and self.air.size else None
            ok = self.access.allow(origins, tree, self.R)
            if self.terminal is not None:  # pads and departure slots
                ok = self.terminal.gate(self.waiting, ok, origins,
                                        self.f["dest"][self.waiting], self.t)
        go = self.waiting[ok]
        if go.size:
            self.waiting = self.waiting[~ok]
            self.f.cols["departed"][go] = self.t
            self.f.cols["status"][go] = AIRBORNE
            self.air = np.concatenate([self.air, go])
            first = self.f["dest"][go]
            if self.terminal is not None:  # a departure fix, an approach fix
                first = self.terminal.first_targets(go, first, self.f["orig"][go])
            self.dest = np.concatenate([self.dest, first])
            self.p = np.concatenate([self.p, self.f["orig"][go]])
            self.v = np.concatenate([self.v, np.zeros((go.size, 2))])
            self.fresh = np.concatenate([self.fresh, np.ones(go.size, dtype=bool)])

    def _planned_departures(self, strategic: PlannedAccess) -> np.ndarray:
        """Strategic access: plan the flights that have no plan yet (creation order), cancel
        those without one; the mask of waiting flights whose plan starts now."""
        new = self.waiting[~strategic.has_plan(self.waiting)]
        if new.size:
            start = strategic.plan(new, self.f["orig"][new], self.f["dest"][new],
                                        self.f["layer"][new], self.steps)
            cancelled = new[start < 0]
            if cancelled.size:
                self.f.cols["status"][cancelled] = CANCELLED
                self.waiting = self.waiting[~np.isin(self.waiting, cancelled)]
                self._left_system(cancelled)
        return strategic.departures(self.waiting, self.steps)

    def _reorder(self) -> None:
        """Sort the airborne agents by cells half the sensing radius wide (row by row): agents
        near in space are then near in memory, which keeps the neighbour searches' accesses
        in cache at large N. Done the same way on both kernel paths (the order of an ownship's
        corrections, hence their rounding, follows the agents' order)."""
        x, y = self.p[:, 0], self.p[:, 1]
        cell = self.sc.traffic.sensing_radius / 2
        cx = ((x - x.min()) / cell).astype(np.int64)
        cy = ((y - y.min()) / cell).astype(np.int64)
        perm = np.argsort(cx * (int(cy.max()) + 1) + cy, kind="stable")
        self.air, self.p, self.v, self.dest, self.fresh = (
            a[perm] for a in (self.air, self.p, self.v, self.dest, self.fresh))

    def _desired(self) -> np.ndarray:
        to_goal = self.dest - self.p
        d = np.hypot(to_goal[:, 0], to_goal[:, 1])
        speed = np.minimum(self.sc.traffic.v_max, d / self.dt)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(d[:, None] > 0, to_goal * (speed / d)[:, None], 0.0)

    def step(self) -> None:
        """Advance one time step."""
        tr = self.sc.traffic
        self._take_off()
        n = self.air.size
        if n >= _REORDER_MIN and self.steps % _REORDER_EVERY == 0:
            self._reorder()
        if n:
            vd = self._desired()
            if self.strategic is not None:
                vd = self.strategic.desired(self.air, self.steps, self.p, vd)
            # the flights' airspace layers; the terminal puts its holders in a layer of their
            # own (pairs, LoS), but they fly at their airspace layer's altitude (envelope, wind)
            flight_layer = (self.f["layer"][self.air] if self.layered
                            else np.zeros(n, dtype=np.int32))
            layer = flight_layer
            if self.terminal is not None:
                layer = self.terminal.layers(self.air, flight_layer)
            if self.compiled:
                if self.kernel:
                    v_new = self.avoid.resolve_compiled(self.p, self.v, vd, layer)
                else:
                    v_new = self.avoid.resolve(self.p, self.v, vd, _NONE, _NONE)
            else:
                pairs = (cKDTree(self.p).query_pairs(self.pair_radius, output_type="ndarray")
                         if n > 1 else np.zeros((0, 2), dtype=np.int64))
                if len(pairs) and self.layered:
                    pairs = pairs[layer[pairs[:, 0]] == layer[pairs[:, 1]]]
                own = np.concatenate([pairs[:, 0], pairs[:, 1]])
                intr = np.concatenate([pairs[:, 1], pairs[:, 0]])
                v_new = self.avoid.resolve(self.p, self.v, vd, own, intr)
            v_new = clamp_speed(v_new, vd, tr.v_min, tr.v_max)
            if self.limiter is not None:  # only what the vehicle can fly (one pass)
                v_new = self.limiter.limit(self.v, v_new, self.p, flight_layer, self.fresh)
                self.fresh[:] = False
            if self.strategic is not None:
                v_new = self.strategic.flown(self.air, self.steps, v_new)
            if self.terminal is not None:  # holding aircraft fly their orbits exactly
                v_new = self.terminal.flown(self.air, self.p, v_new, self.t)
            # heading reversals (chattering): a turn of more than 90 degrees in one step
            turned = self.v[:, 0] * v_new[:, 0] + self.v[:, 1] * v_new[:, 1] < 0.0
            if turned.any():
                self.f.cols["reversals"][self.air[turned]] += 1
            self.v = v_new
            if tr.record_trajectories:
                self._record(self.air.copy(), np.full(n, self.t), self.p[:, 0].copy(),
                             self.p[:, 1].copy(), v_new[:, 0].copy(), v_new[:, 1].copy())
            # only pairs closer than R + 2 v dt can come within R during the step
            near = self.R + 2 * self.v_bound * self.dt
            if self.compiled:
                i, j, t1, t2, dmin = kernels.los(self.p, v_new, layer, self.dt, self.R, near)
            else:
                i, j, t1, t2, dmin = pair_los(self.p[:, 0], self.p[:, 1], v_new[:, 0],
                                              v_new[:, 1], pairs[:, 0], pairs[:, 1], self.dt,
                                              self.R, near)
            self.episodes.update(self.air[i], self.air[j], self.t + t1, self.t + t2, dmin,
                                 self.t)
            self.p = self.p + v_new * self.dt
            if self.strategic is not None:  # exactly on the plan (no rounding drift)
                self.p = self.strategic.snap(self.air, self.steps + 1, self.p)
            if self.terminal is not None:  # exactly on the holding orbits
                self.p = self.terminal.snap(self.air, self.p, self.t + self.dt)
            self.f.cols["length"][self.air] += np.hypot(v_new[:, 0], v_new[:, 1]) * self.dt
        self.t += self.dt
        self.steps += 1
        self._arrive()
        self._spawn()

    def _record(self, *cols: np.ndarray) -> None:
        """Trajectory rows (flight_id, t, x, y, vx, vy); with a sink, handed on in row groups
        (the run's memory does not grow with them), otherwise kept for the result."""
        self.traj.append(cols)
        self._traj_rows += cols[0].size
        self.trajectory_rows += cols[0].size
        if self.sink is not None and self._traj_rows >= ROW_GROUP:
            self._flush()

    def _flush(self) -> None:
        """Hand the buffered rows to the sink, on a writer thread: Parquet encoding and
        compression release the GIL, so they overlap the next steps (one row group in flight
        at a time, so memory stays bounded)."""
        sink, writer = self.sink, self._writer
        if sink is None or writer is None:  # both or neither: the writer is made for the sink
            raise RuntimeError("trajectory rows flushed without a sink")
        if self.traj:
            cols = [np.concatenate(c) for c in zip(*self.traj, strict=True)]
            table = pa.Table.from_arrays(cols, schema=TRAJECTORIES)
            self._written()
            self._pending = writer.submit(sink, table)
        self.traj, self._traj_rows = [], 0

    def _written(self) -> None:
        """Wait for the row group in flight; its write's error, if any, is raised here."""
        if self._pending is not None:
            pending, self._pending = self._pending, None
            pending.result()

    def _arrive(self) -> None:
        if self.air.size == 0:
            return
        if self.terminal is None:
            dest = self.dest
            gap = dest - self.p
            d = np.hypot(gap[:, 0], gap[:, 1])
            done = d < self.sc.traffic.goal_tolerance
        else:  # fixes, sequencing and holds at the vertiports with pads
            dest = self.f["dest"][self.air]
            done = self.terminal.update(self.air, self.p, self.dest, dest, self.t)
            gap = dest - self.p
            d = np.hypot(gap[:, 0], gap[:, 1])
        if self.strategic is not None:
            done = self.strategic.may_arrive(self.air, self.steps, done)
        if not done.any():
            return
        ids, pd_, dd, gd = self.air[done], self.p[done], d[done], gap[done]
        tau = dd / self._arrival_speed(done, gd, dd)
        if self.sc.traffic.record_trajectories:
            vf = np.where(tau[:, None] > 0, gd / np.where(tau > 0, tau, 1.0)[:, None], 0.0)
            self._record(ids, np.full(ids.size, self.t), pd_[:, 0], pd_[:, 1], vf[:, 0],
                         vf[:, 1])
            last = tau > 0
            self._record(ids[last], self.t + tau[last], dest[done][last, 0],
                         dest[done][last, 1], np.zeros(last.sum()), np.zeros(last.sum()))
        c = self.f.cols
        c["arrival"][ids] = self.t + tau
        if self.terminal is not None:  # the pads' landing and turnaround
            self.terminal.landed(ids, self.t + tau)
        c["status"][ids] = FINISHED
        c["length"][ids] += dd
        n_valid = int(c["valid"][ids].sum())
        if n_valid:
            self.last_valid_removal = self.t  # throughput's end (the reference's removal time)
        self.valid_finished += n_valid
        keep = ~done
        self.air, self.p, self.v, self.dest, self.fresh = (
            a[keep] for a in (self.air, self.p, self.v, self.dest, self.fresh))
        self._left_system(ids)

    def _arrival_speed(self, done: np.ndarray, gap: np.ndarray,
                       dist: np.ndarray) -> np.ndarray | float:
        """Ground speed of the last leg to the destination: v_max (as the original), or under
        the envelope the one that keeps the airspeed flown the step before (the vehicle cannot
        jump to v_max)."""
        v_max = self.sc.traffic.v_max
        if self.limiter is None:
            return v_max
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(dist[:, None] > 0, gap / dist[:, None], 0.0)
        layer = self.f["layer"][self.air[done]]
        speed = self.limiter.keep_airspeed(self.v[done], u, self.p[done], layer)
        return np.where(speed > 0.0, speed, v_max)

    def _left_system(self, ids: np.ndarray) -> None:
        """Flights ``ids`` left the system (arrived or cancelled): update the t0 marker."""
        if self._old_left > 0:
            self._old_left -= int((self.f["desired"][ids] <= self.t_density).sum())
        if self._old_left == 0 and not np.isfinite(self.t0):
            self.t0 = self.t  # every agent now present was created after t_density
            self._old_left = -1

    def _stop(self) -> bool:
        stop = self.sc.traffic.stop
        if stop.valid_flights is not None and self.valid_finished >= stop.valid_flights:
            return True
        if stop.duration is not None and self.t >= stop.duration - 1e-9:
            return True
        if (self.sc.demand.model == "schedule" and self._next_request == len(self._order)
                and self.air.size == 0 and self.waiting.size == 0):
            return True  # every scheduled flight has flown
        return self.t >= stop.max_time

    def run(self) -> TrafficResult:
        """Simulate until the stop rule holds; return the tables."""
        try:
            self._spawn()
            while not self._stop():
                self.step()
                if self.progress is not None:
                    self.progress(self.t, self.valid_finished, self.f.n)
            return self._result()
        finally:  # a row group still being written is finished before the sink is closed
            if self._writer is not None:
                self._writer.shutdown(wait=True)

    # ---------------------------------------------------------------- output
    def _result(self) -> TrafficResult:
        f = self.f
        status = f["status"]
        departed = f["departed"]
        length = np.where(np.isnan(departed), np.nan, f["length"])
        flights = pd.DataFrame({
            "flight_id": np.arange(f.n, dtype=np.int64),
            "origin_x": f["orig"][:, 0], "origin_y": f["orig"][:, 1],
            "destination_x": f["dest"][:, 0], "destination_y": f["dest"][:, 1],
            "desired_departure": f["desired"], "actual_departure": departed,
            "arrival": f["arrival"],
            "status": pd.Series(status).map(_STATUS).astype(str).to_numpy(),
            "ideal_length": np.hypot(*(f["dest"] - f["orig"]).T),
            "actual_length": length, "valid": f["valid"].copy(),
            "layer": f["layer"].copy(),
            "cruise_altitude": self._cruise_altitude(f["layer"]),
            "heading_reversals": f["reversals"].copy(),  # an extra column (not in FLIGHTS)
        })
        if self.sink is not None:
            self._flush()
            self._written()
        if self.traj:
            cols = [np.concatenate(c) for c in zip(*self.traj, strict=True)]
            self.traj = []
        else:
            cols = [np.zeros(0, dtype=np.int64)] + [np.zeros(0)] * 5
        traj = pd.DataFrame(dict(zip(TRAJECTORIES.names, cols, strict=True)))
        traj = traj.sort_values(["flight_id", "t"], kind="stable", ignore_index=True)
        los = self.episodes.finish()[LOS_EVENTS.names]
        tr = self.sc.traffic
        metrics = traffic_metrics(flights, los, min_separation=tr.min_separation,
                                  nmac_distance=tr.nmac_distance, v_max=tr.v_max,
                                  t0=float(self.t0), t_end=self.t,
                                  last_removal=self.last_valid_removal)
        metrics.update(steps=self.steps, t_density=self.t_density)
        metrics.update(self.strategic.metrics(f["valid"]) if self.strategic is not None else
                       {"planning_time_mean": float("nan"), "planning_time_max": float("nan"),
                        "planned_flights": 0})
        columns = [*FLIGHTS.names, "heading_reversals"]
        ops = queues = ports = None
        if has_vertiport_model(self.sc):
            term = None if self.terminal is None else self.terminal.flight_columns(
                flights["flight_id"].to_numpy(), f["orig"], f["dest"], self.t)
            flights = vertiport_columns(self.sc, flights, term)
            columns += VERTIPORT_FLIGHT_EXTRAS.names
        if self.terminal is not None:
            ops, queues = self.terminal.pad_operations(), self.terminal.queues()
            ports = vertiport_metrics(self.sc, flights, ops, queues, float(self.t0), self.t)
            metrics.update(summary_metrics(ports, flights))
        return TrafficResult(
            flights=flights[columns], trajectories=traj,
            los_events=los, t_end=self.t,
            t_density=self.t_density, t0=float(self.t0), steps=self.steps, metrics=metrics,
            trajectory_rows=self.trajectory_rows, pad_operations=ops, vertiport_queues=queues,
            vertiports=ports)

    def _cruise_altitude(self, layer: np.ndarray) -> np.ndarray:
        layers = self.sc.airspace.layers
        if not layers or self.sc.airspace.structure == "free":
            return np.full(layer.shape, np.nan)
        alt = np.array([ly.altitude for ly in layers])
        return alt[layer]


def traffic_context(sc: Scenario) -> TrafficContext:
    """What the scenario's algorithms are built with: its separation, speeds and time step,
    and with ``traffic.envelope = "vehicle"`` the vehicle's envelope and the wind."""
    tr = sc.traffic
    limiter, v_max, bound = None, tr.v_max, tr.v_max
    wind = None
    if tr.envelope == "vehicle":
        wind = wind_field(sc)
        limiter = EnvelopeLimiter(scenario_envelope(sc), wind, tr.dt)
        # the UTM's cap yields to the vehicle's minimum airspeed (a winged aircraft cannot
        # fly slower); the fastest ground speed follows from the cap, the envelope and the
        # strongest wind (EnvelopeLimiter.max_ground_speed)
        v_max = max(tr.v_max, float(limiter.envelope.v_min.max()))
        bound = max(v_max, limiter.max_ground_speed(tr.v_max))
    return TrafficContext(dt=tr.dt, min_separation=tr.min_separation,
                          sensing_radius=tr.sensing_radius, v_min=tr.v_min, v_max=v_max,
                          max_ground_speed=bound, envelope=limiter, wind=wind, scenario=sc)


def simulate(sc: Scenario, progress: Progress | None = None, backend: str | None = None,
             sink: Sink | None = None) -> TrafficResult:
    """Run the traffic simulation of a scenario; tables as pandas DataFrames. ``backend``:
    ``"numba"`` or ``"numpy"`` (default: ``UAMSIM_KERNELS``, see uamsim.traffic.kernels).
    ``sink``: takes the trajectory rows in row groups of about ROW_GROUP rows, in step order
    (e.g. :func:`uamsim.io.table_stream`); the result's trajectories are then empty."""
    return Simulation(sc, progress, backend, sink).run()
