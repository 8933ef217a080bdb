"""Size limits of a traffic run: refuse, before anything runs, what cannot fit this machine.

Every figure here is a *lower bound* of what the run needs, so a refusal is certain, not a
guess (the run may well need more: avoidance lengthens flights, traffic bunches up):

- flight time ``T_f >= (L - goal_tolerance) / v_max``, with L the mean origin-destination
  distance of the first 64 flights (drawn exactly as the run draws them);
- agents in the air: ``n_agents`` (density mode), or ``rate x T_f`` (Poisson mode, Little's
  law), or the listed flights (schedule);
- neighbour pairs per step: ``N^2 / 2 x min(1, pi r^2 / area)`` for agents spread evenly, with
  r the pair search radius (sensing radius, or R + 2 v_max dt if larger);
- run time: ``stop.duration``, or, when the run stops after V valid flights, at least
  ``(V + N) T_f / N`` (an agent finishes at most one flight per T_f), capped by
  ``stop.max_time``; steps = run time / dt;
- trajectory rows held in memory: agents in the air x steps (when trajectories are recorded),
  at most one row group plus one step, since the traffic stage streams them to Parquet in row
  groups (:data:`ROW_GROUP`); a caller of ``simulate`` without a sink keeps
  them all.

Bytes per item were measured as peak resident memory (``ru_maxrss``) of real traffic runs
(benchmarks/memory_limits.py, recorded when every row was kept until the end;
docs/reliability.md, "Limits"); they are rounded down.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uamsim.errors import InputError
from uamsim.scenario import Scenario

#: trajectory rows the simulator hands to its sink (the streamed Parquet) at a time (about 48 MB)
ROW_GROUP = 1 << 20
#: at most this many time steps: at the simulator's ~0.1 ms per step at best, 10^8 steps are
#: hours of wall time, and a count above it is almost always a dt typo
MAX_STEPS = 10**8
#: peak bytes per recorded trajectory row (buffers, concatenation, DataFrame, sort, Arrow):
#: 238 B measured for 2.4 million rows (benchmarks/memory_limits.py)
BYTES_PER_ROW = 200
#: bytes per agent in the air (state arrays and per-step temporaries)
BYTES_PER_AGENT = 200
#: bytes per neighbour pair per step: 510 B per estimated pair measured (20 000 agents, 50 km
#: square, 5 km sensing: 3.2 GB; benchmarks/memory_limits.py); halved, since traffic bunches
#: up and makes more pairs than the even-spread estimate counts
BYTES_PER_PAIR = 256
#: bytes per flight of the flights table (columns grown by doubling, then the DataFrame)
BYTES_PER_FLIGHT = 200
#: share of this machine's memory a run may plan to use
MEMORY_SHARE = 0.8


def machine_memory() -> float:
    """Bytes of memory this process may use: physical memory, or a cgroup limit if lower."""
    total = float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    try:
        text = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if text.isdigit():
            total = min(total, float(text))
    except OSError:
        pass
    return total


@dataclass(frozen=True)
class SizeEstimate:
    """Lower bounds of what a traffic run needs (see the module docstring)."""

    flight_time: float   # s
    airborne: float      # agents in the air
    pairs: float         # neighbour pairs per step
    flights: float       # flights created
    run_time: float      # s simulated
    steps: float
    rows: float          # trajectory rows
    memory: dict[str, float]  # bytes, by item

    @property
    def bytes(self) -> float:
        return sum(self.memory.values())


def estimate(sc: Scenario, lengths: np.ndarray) -> SizeEstimate:
    """The size of ``sc``'s traffic run; ``lengths``: origin-destination distances, m."""
    tr, lvl, stop = sc.traffic, sc.traffic.level, sc.traffic.stop
    mean = float(np.mean(lengths)) if len(lengths) else 0.0
    flight_time = max(mean - tr.goal_tolerance, tr.v_max * tr.dt) / tr.v_max
    if sc.demand.model == "schedule":
        airborne, rate = 1.0, 0.0  # a handful of listed flights: only time matters
        flights = float(len(sc.demand.flights))
        planned = max(f.departure for f in sc.demand.flights) + flight_time
    elif lvl.mode == "density":
        airborne, rate = float(lvl.n_agents), 0.0
        flights = airborne
        planned = math.inf
    else:
        rate = lvl.departures_per_hour / 3600.0
        airborne = rate * flight_time
        flights = 0.0
        planned = math.inf
    if stop.duration is not None:
        run_time = stop.duration
    elif sc.demand.model == "schedule":
        run_time = planned
    else:
        valid = float(stop.valid_flights or 0)
        run_time = (valid + airborne) * flight_time / max(airborne, 1e-300)
        if lvl.mode == "poisson":
            run_time = max(run_time, lvl.warmup + valid / rate)
    run_time = min(run_time, stop.max_time)
    if rate:
        flights = rate * run_time
    elif sc.demand.model != "schedule" and stop.valid_flights is not None:
        flights = max(flights, float(stop.valid_flights) + airborne)
    steps = run_time / tr.dt
    area = math.prod(sc.airspace.extent)
    radius = max(tr.sensing_radius, tr.min_separation + 2 * tr.v_max * tr.dt)
    pairs = airborne * airborne / 2.0 * min(1.0, math.pi * radius**2 / area)
    # streamed: one row group (and the step that completes it) in memory at a time
    rows = min(airborne * steps, ROW_GROUP + airborne) if tr.record_trajectories else 0.0
    memory = {"agents in the air": airborne * BYTES_PER_AGENT + pairs * BYTES_PER_PAIR,
              "flights": flights * BYTES_PER_FLIGHT,
              "trajectory rows": rows * BYTES_PER_ROW}
    return SizeEstimate(flight_time, airborne, pairs, flights, run_time, steps, rows, memory)


def _gb(x: float) -> str:
    return f"{x / 1e9:,.3g} GB"


def check_size(sc: Scenario, lengths: np.ndarray) -> SizeEstimate:
    """InputError naming the scenario field to change when the run cannot finish or fit."""
    est = estimate(sc, lengths)
    tr, lvl = sc.traffic, sc.traffic.level
    src = sc.source or "<scenario>"
    if tr.stop.valid_flights is not None and est.flight_time > tr.stop.max_time:
        raise InputError(src, "traffic.v_max", f"a flight takes at least {est.flight_time:.3g} "
                         f"s (mean distance / v_max = {tr.v_max:g} m/s), longer than "
                         f"stop.max_time ({tr.stop.max_time:g} s): no flight could finish")
    if est.steps > MAX_STEPS:
        raise InputError(src, "traffic.dt", f"the run needs at least {est.steps:.3g} time "
                         f"steps ({est.run_time:.3g} s simulated / dt = {tr.dt:g} s); the "
                         f"limit is {MAX_STEPS:.0e} (hours of computing): raise dt")
    have = MEMORY_SHARE * machine_memory()
    if est.bytes > have:
        item = max(est.memory, key=est.memory.__getitem__)
        poisson = lvl.mode == "poisson" and sc.demand.model != "schedule"
        field = {"agents in the air": "traffic.level." + ("departures_per_hour" if poisson
                                                          else "n_agents"),
                 "flights": "traffic.level.departures_per_hour" if poisson else "traffic.stop",
                 "trajectory rows": "traffic.record_trajectories"}[item]
        parts = ", ".join(f"{k} {_gb(v)}" for k, v in est.memory.items() if v >= 1e6)
        raise InputError(src, field, f"the run needs at least {_gb(est.bytes)} of memory "
                         f"({parts}; {est.airborne:.3g} agents in the air, {est.steps:.3g} "
                         f"steps); this machine allows {_gb(have)} "
                         f"({MEMORY_SHARE:.0%} of {_gb(machine_memory())})")
    return est
