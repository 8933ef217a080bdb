"""Demand: origin/destination pairs for new flights, vectorized and counter-based per flight.

``perimeter`` is the original simulator's model (Ramee & Mavris 2021): the origin is uniform on
the square's perimeter; a heading drawn uniformly in [0, pi) (or its opposite, whichever points
inward) gives the destination where that line leaves the square. ``vertiports`` draws origin and
destination among named vertiports, with optional weights, or - with ``demand.routes`` - one
of the listed origin -> destination pairs by its weight. Pairs closer than ``min_distance``
are redrawn.
"""

from __future__ import annotations

import numpy as np

from uamsim.counter_rng import DEMAND_STREAM, uniforms
from uamsim.errors import InputError
from uamsim.scenario import Demand, Scenario
from uamsim.traffic.limits import check_size

_MAX_REDRAWS = 1000


def draw_od(sc: Scenario, flight_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origin/destination pairs of the given flights as two (n, 2) arrays, in metres.

    Draws are counter-based (uamsim.counter_rng): flight i's pair depends only on the scenario
    seed and i, not on how flights are batched, so every UTM alternative run on one seed flies
    the same flight list. Each attempt uses two uniforms; rejected pairs try the next two.
    """
    ids = np.asarray(flight_ids, dtype=np.int64)
    draw = _perimeter if sc.demand.model == "perimeter" else \
        _routes if sc.demand.routes else _vertiports
    orig = np.empty((ids.size, 2))
    dest = np.empty((ids.size, 2))
    todo = np.arange(ids.size)
    for attempt in range(_MAX_REDRAWS):
        if todo.size == 0:
            return orig, dest
        u = uniforms(sc.seed, ids[todo], 2, stream=DEMAND_STREAM, first=2 * attempt)
        o, d, ok = draw(sc, u[:, 0], u[:, 1])
        orig[todo], dest[todo] = o, d
        todo = todo[~ok | (np.hypot(*(d - o).T) <= sc.demand.min_distance)]
    raise InputError(sc.source, "demand.min_distance",
                     "no origin/destination pair is farther apart than this")


def _perimeter(sc: Scenario, u1: np.ndarray,
               u2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    W, H = sc.airspace.extent
    s = u1 * 2 * (W + H)  # arclength along the perimeter: uniform per metre
    side = np.select([s < W, s < W + H, s < 2 * W + H], [0, 1, 2], 3)
    u = np.select([side == 0, side == 1, side == 2], [s, s - W, s - W - H], s - 2 * W - H)
    # sides: 0 bottom (y=0) 1 right (x=W) 2 top (y=H) 3 left (x=0), walked counter-clockwise
    x = np.select([side == 0, side == 1, side == 2], [u, W, W - u], 0.0)
    y = np.select([side == 0, side == 1, side == 2], [0.0, u, H], H - u)
    inward = np.array([[0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [1.0, 0.0]])[side]
    theta = u2 * np.pi
    d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    flip = np.einsum("ij,ij->i", d, inward) < 0
    d[flip] *= -1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(d[:, 0] > 1e-12, (W - x) / d[:, 0],
                      np.where(d[:, 0] < -1e-12, -x / d[:, 0], np.inf))
        ty = np.where(d[:, 1] > 1e-12, (H - y) / d[:, 1],
                      np.where(d[:, 1] < -1e-12, -y / d[:, 1], np.inf))
    t = np.minimum(tx, ty)
    t = np.where(np.isfinite(t), t, 0.0)  # heading along the side: redrawn (length 0)
    orig = np.stack([x, y], axis=1)
    dest = orig + d * t[:, None]
    dest[:, 0] = np.clip(dest[:, 0], 0.0, W)
    dest[:, 1] = np.clip(dest[:, 1], 0.0, H)
    return orig, dest, t > 0


def check_demand(sc: Scenario) -> None:
    """InputError (before anything is written) when the demand cannot make a flight: no
    origin/destination pair farther apart than ``demand.min_distance``, or the first flights'
    draws (made exactly as the run makes them) all rejected; or when the run cannot finish or
    fit this machine (uamsim.traffic.limits)."""
    dem = sc.demand
    if dem.model == "schedule":
        fl = dem.flights
        lengths = np.array([np.hypot(dx - ox, dy - oy) for ox, oy, dx, dy in
                            (f.ends for f in fl)])
        check_size(sc, lengths)
        return
    if dem.model == "perimeter":
        span = float(np.hypot(*sc.airspace.extent))  # corner to corner
    elif dem.model == "vertiports" and dem.routes:
        o, d, _ = _route_arrays(dem)
        span = float(np.hypot(*(d - o).T).max())  # the farthest listed pair
    elif dem.model == "vertiports":
        span = _diameter(_port_arrays(dem.vertiports)[0])
    else:
        return  # observed tracks: no drawn demand (uamsim.tracks checks its own input)
    if span <= dem.min_distance:
        raise InputError(sc.source, "demand.min_distance",
                         f"no origin/destination pair is farther apart than {dem.min_distance:g} m"
                         f" (the farthest possible pair is {span:g} m apart)")
    orig, dest = draw_od(sc, np.arange(64))
    check_size(sc, np.hypot(*(dest - orig).T))


def _diameter(xy: np.ndarray) -> float:
    """Largest distance between two of the points: the farthest pair lies on the convex hull
    (collinear points: the lexicographic extremes), so the pairwise check stays small."""
    from scipy.spatial import ConvexHull, QhullError

    pts = np.unique(xy, axis=0)
    if len(pts) < 2:
        return 0.0
    try:
        pts = pts[ConvexHull(pts).vertices] if len(pts) > 3 else pts
    except QhullError:  # all on one line
        pts = pts[[0, -1]]  # np.unique sorts lexicographically: the two ends of the line
    gap = pts[:, None, :] - pts[None, :, :]
    return float(np.sqrt(np.einsum("ijk,ijk->ij", gap, gap).max()))


_PORTS: dict[int, tuple[list, np.ndarray, np.ndarray]] = {}


def _port_arrays(ports: list) -> tuple[np.ndarray, np.ndarray]:
    """Vertiport positions and cumulative normalized weights, built once per vertiport list."""
    cached = _PORTS.get(id(ports))
    if cached is None or cached[0] is not ports:
        xy = np.array([[p.x, p.y] for p in ports])
        w = np.array([p.weight for p in ports])
        cached = _PORTS[id(ports)] = (ports, xy, np.cumsum(w) / w.sum())
    return cached[1], cached[2]


def _vertiports(sc: Scenario, u1: np.ndarray,
                u2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    xy, cdf = _port_arrays(sc.demand.vertiports)
    # weighted choice by inverse CDF: O(log ports) per draw
    a = np.minimum(np.searchsorted(cdf, u1, side="right"), len(cdf) - 1)
    b = np.minimum(np.searchsorted(cdf, u2, side="right"), len(cdf) - 1)
    return xy[a], xy[b], a != b  # same port: drawn again


_ROUTES: dict[int, tuple[list, np.ndarray, np.ndarray, np.ndarray]] = {}


def _route_arrays(dem: Demand) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Origin and destination positions of the listed routes and their cumulative
    normalized weights, built once per route list."""
    routes = dem.routes
    cached = _ROUTES.get(id(routes))
    if cached is None or cached[0] is not routes:
        xy = {p.name: (p.x, p.y) for p in dem.vertiports}
        o = np.array([xy[r.origin] for r in routes], dtype=float)
        d = np.array([xy[r.destination] for r in routes], dtype=float)
        w = np.array([r.weight for r in routes])
        cached = _ROUTES[id(routes)] = (routes, o, d, np.cumsum(w) / w.sum())
    return cached[1], cached[2], cached[3]


def _routes(sc: Scenario, u1: np.ndarray,
            u2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One listed route per draw, chosen by weight with the first uniform (inverse CDF)."""
    o, d, cdf = _route_arrays(sc.demand)
    k = np.minimum(np.searchsorted(cdf, u1, side="right"), len(cdf) - 1)
    return o[k], d[k], np.ones(k.size, dtype=bool)
