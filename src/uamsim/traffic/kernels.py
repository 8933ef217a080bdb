"""Which implementation runs the per-pair work of a traffic step: compiled or NumPy.

The compiled path (:mod:`uamsim.traffic.kernels_numba`, numba ``njit(parallel=True,
cache=True)``) finds neighbours on a uniform grid and fuses, per agent, the MVP corrections and
their sum, then the loss-of-separation pre-filter and closed form. The NumPy path (a
``cKDTree`` for the pairs, :func:`uamsim.traffic.avoidance.mvp`,
:func:`uamsim.traffic.separation.pair_los`) is the reference; both give the same trajectories
and LoS events (tested).

Choice: the environment variable ``UAMSIM_KERNELS`` = ``auto`` (default: compiled when numba
imports and the run holds at least AUTO_MIN_AGENTS agents), ``numpy`` (force the reference) or
``numba`` (compiled, an error without numba), or the ``backend`` argument of
:class:`uamsim.traffic.simulator.Simulation`. When numba is missing the NumPy path runs and
says so once (a log warning).
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from uamsim.errors import InputError
from uamsim.scenario import MVPOptions

log = logging.getLogger(__name__)

BACKENDS = ("numba", "numpy")
# agents from which the MVP kernel runs on every core (numba's NUMBA_NUM_THREADS): measured on
# the shared 2-core machine (load 7-8), two threads took 33 s against 14 s for one at 10,000
# agents (5 ms of work a step: the threads' fork/join and waits cost more), 17.8 s against
# 26.3 s at 100,000 (BENCHMARKS.md)
PARALLEL_MIN = 50_000
# agents airborne at once from which ``auto`` takes the compiled path: the paper run (50
# agents, 564 steps) saves 0.05 s with it, less than loading numba costs
AUTO_MIN_AGENTS = 100
_numba: ModuleType | None = None
_import_failed = False
_warned = False


def _load() -> ModuleType | None:
    global _numba, _import_failed
    if _numba is None and not _import_failed:
        try:
            from uamsim.traffic import kernels_numba
        except ImportError as exc:  # numba has no wheel for this platform or Python
            _import_failed = True
            log.debug("numba unavailable: %s", exc)
        else:
            _numba = kernels_numba
    return _numba


def _compiled() -> ModuleType:
    """The compiled kernels, for the functions below (run once choose() said numba)."""
    k = _load()
    if k is None:
        raise RuntimeError("the compiled traffic kernels need numba, which does not import here")
    return k


def available() -> bool:
    """Whether the compiled kernels can run here."""
    return _load() is not None


def requested(backend: str | None = None) -> str:
    """The backend asked for: ``backend``, else ``UAMSIM_KERNELS`` (auto | numba | numpy).
    A value that is none of them, or numba asked for where it does not import: InputError
    naming the variable (the traffic stage's check, before anything is written)."""
    where = "backend" if backend else "UAMSIM_KERNELS"
    wish = (backend or os.environ.get("UAMSIM_KERNELS", "auto")).strip().lower() or "auto"
    if wish not in (*BACKENDS, "auto"):
        raise InputError(where, None, f"must be auto, numba or numpy, not {wish!r}")
    if wish == "numba" and not available():
        raise InputError(where, None, "asks for the numba kernels, but numba does not import "
                         "here (pip install numba, or use auto or numpy)")
    return wish


def choose(backend: str | None = None, agents: float | None = None) -> str:
    """The backend to use: ``backend`` if given, else ``UAMSIM_KERNELS``; ``auto`` takes the
    compiled one when numba imports (``numpy`` otherwise, said once in the log), unless the run
    is expected to hold fewer than AUTO_MIN_AGENTS ``agents`` at once: then loading numba and
    its cached kernels (about 1 s per process) costs more than the kernels save."""
    global _warned
    wish = requested(backend)
    if wish == "numpy" or (wish == "auto" and agents is not None and agents < AUTO_MIN_AGENTS):
        return "numpy"
    if available():
        return "numba"
    if not _warned:
        _warned = True
        log.warning("numba is not installed: the traffic simulator runs its NumPy path "
                    "(same results, slower at large N)")
    return "numpy"


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a)


@dataclass
class Grid:
    """Agents binned in square cells for neighbour searches within a radius: the agents'
    order by cell and each cell's start in it (built once per step)."""

    order: np.ndarray
    start: np.ndarray
    nx: int
    ny: int
    reach: int  # cells searched on each side of an agent's own
    cell: float
    x0: float
    y0: float

    def sort(self, a: np.ndarray) -> np.ndarray:
        """``a`` (one value per agent) in the grid's order, contiguous."""
        return np.ascontiguousarray(a[self.order])


def build_grid(px: np.ndarray, py: np.ndarray, radius: float, cells_per_radius: int = 1) -> Grid:
    """The grid of the positions for searches within ``radius``: cells radius / cells_per_radius
    wide (fewer candidates per agent with 2: a block of 2.5 radius squared instead of 3), but
    wider when the agents are sparse, so that there are at most about 4 cells per agent."""
    x0, y0 = float(px.min()), float(py.min())
    w, h = float(px.max()) - x0, float(py.max()) - y0
    sparse = math.sqrt(w * h / (4.0 * px.size)) if w * h > 0 else 0.0
    cell = max(radius / cells_per_radius, sparse, 1e-6)
    reach = math.ceil(radius / cell)
    nx, ny = int(w / cell) + 1, int(h / cell) + 1
    order, start = _compiled().build_grid(_c(px), _c(py), x0, y0, cell, nx, ny)
    return Grid(order, start, nx, ny, reach, cell, x0, y0)


def _runner(name: str, n: int, parallel: bool | None):
    k = _compiled()
    if parallel is None:  # NUMBA_NUM_THREADS = 1: one thread, and no fork/join at all
        parallel = n >= PARALLEL_MIN and k.numba.get_num_threads() > 1
    return getattr(k, f"{name}_parallel" if parallel else f"{name}_serial")


def mvp(grid: Grid, p: np.ndarray, v: np.ndarray, vd: np.ndarray, layer: np.ndarray,
        min_separation: float, sensing_radius: float, options: MVPOptions,
        parallel: bool | None = None) -> np.ndarray:
    """Compiled MVP: the velocities of :func:`uamsim.traffic.avoidance.mvp` with every pair
    within the sensing radius (``grid`` built for it) in one layer."""
    run = _runner("mvp_grid", p.shape[0], parallel)
    look = np.inf if options.lookahead is None else float(options.lookahead)
    s = grid.sort
    ox, oy = run(grid.order, grid.start, grid.nx, grid.ny, grid.reach, grid.cell, grid.x0,
                 grid.y0, s(p[:, 0]), s(p[:, 1]), s(v[:, 0]), s(v[:, 1]), s(vd[:, 0]),
                 s(vd[:, 1]), s(layer), float(min_separation), float(sensing_radius),
                 float(options.head_on_threshold), look, bool(options.ignore_past_cpa))
    return np.stack([ox, oy], axis=1)


def los(p: np.ndarray, v: np.ndarray, layer: np.ndarray, dt: float, R: float,
        near: float) -> tuple[np.ndarray, ...]:
    """Compiled :func:`uamsim.traffic.separation.pair_los` over every pair (i < j) of one
    layer closer than ``near``: (i, j, tau_enter, tau_exit, d_min)."""
    grid = build_grid(p[:, 0], p[:, 1], near)
    s = grid.sort
    return _compiled().los_grid(grid.order, grid.start, grid.nx, grid.ny, grid.cell, grid.x0,
                            grid.y0, s(p[:, 0]), s(p[:, 1]), s(v[:, 0]), s(v[:, 1]), s(layer),
                            float(dt), float(R), float(near))


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel on a tiny problem; seconds taken.
    The first simulation pays this once per process otherwise."""
    t = time.perf_counter()
    if available():
        p = np.array([[0.0, 0.0], [1000.0, 0.0]])
        v = np.array([[45.0, 0.0], [-45.0, 0.0]])
        layer = np.zeros(2, dtype=np.int32)
        for parallel in (True, False):
            mvp(build_grid(p[:, 0], p[:, 1], 5000.0, 2), p, v, v, layer, 500.0, 5000.0,
                MVPOptions(), parallel)
        los(p, v, layer, 10.0, 500.0, 1400.0)
    return time.perf_counter() - t
