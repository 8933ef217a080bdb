"""Demand: origin/destination pairs for new flights, drawn in batches (vectorized).

``perimeter`` is the original simulator's model (Ramee & Mavris 2021): the origin is uniform on
the square's perimeter; a heading drawn uniformly in [0, pi) (or its opposite, whichever points
inward) gives the destination where that line leaves the square. ``vertiports`` draws origin and
destination among named vertiports, with optional weights. Pairs closer than ``min_distance``
are redrawn.
"""

from __future__ import annotations

import numpy as np

from uamsim.scenario import Scenario

_MAX_REDRAWS = 1000


def draw_od(sc: Scenario, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` origin/destination pairs as two (n, 2) arrays, in metres."""
    draw = _perimeter if sc.demand.model == "perimeter" else _vertiports
    orig = np.empty((n, 2))
    dest = np.empty((n, 2))
    todo = np.arange(n)
    for _ in range(_MAX_REDRAWS):
        if todo.size == 0:
            return orig, dest
        o, d = draw(sc, todo.size, rng)
        orig[todo], dest[todo] = o, d
        todo = todo[np.hypot(*(d - o).T) <= sc.demand.min_distance]
    raise RuntimeError("demand: could not draw origin/destination pairs farther apart than "
                       "demand.min_distance")


def _perimeter(sc: Scenario, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    W, H = sc.airspace.width, sc.airspace.height
    s = rng.uniform(0.0, 2 * (W + H), n)  # arclength along the perimeter: uniform per metre
    side = np.select([s < W, s < W + H, s < 2 * W + H], [0, 1, 2], 3)
    u = np.select([side == 0, side == 1, side == 2], [s, s - W, s - W - H], s - 2 * W - H)
    # sides: 0 bottom (y=0) 1 right (x=W) 2 top (y=H) 3 left (x=0), walked counter-clockwise
    x = np.select([side == 0, side == 1, side == 2], [u, W, W - u], 0.0)
    y = np.select([side == 0, side == 1, side == 2], [0.0, u, H], H - u)
    inward = np.array([[0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [1.0, 0.0]])[side]
    theta = rng.uniform(0.0, np.pi, n)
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
    return orig, dest


_PORTS: dict[int, tuple[list, np.ndarray, np.ndarray]] = {}


def _port_arrays(ports: list) -> tuple[np.ndarray, np.ndarray]:
    """Vertiport positions and normalized weights, built once per vertiport list."""
    cached = _PORTS.get(id(ports))
    if cached is None or cached[0] is not ports:
        xy = np.array([[p.x, p.y] for p in ports])
        w = np.array([p.weight for p in ports])
        cached = _PORTS[id(ports)] = (ports, xy, w / w.sum())
    return cached[1], cached[2]


def _vertiports(sc: Scenario, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    ports = sc.demand.vertiports
    xy, w = _port_arrays(ports)
    a = rng.choice(len(ports), size=n, p=w)
    b = rng.choice(len(ports), size=n, p=w)
    same = a == b
    while same.any():  # destination differs from origin
        b[same] = rng.choice(len(ports), size=int(same.sum()), p=w)
        same = a == b
    return xy[a], xy[b]


def draw_od_each(sc: Scenario, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` pairs drawn one flight at a time: the i-th flight of a run gets the same pair
    whatever the batches it is created in, so runs of different UTM alternatives with one seed
    fly the same flight list (creation in batches depends on when flights finish)."""
    if n == 1:
        return draw_od(sc, 1, rng)
    pairs = [draw_od(sc, 1, rng) for _ in range(n)]
    if not pairs:
        return np.empty((0, 2)), np.empty((0, 2))
    return np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs])
