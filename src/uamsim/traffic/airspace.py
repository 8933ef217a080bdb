"""Airspace structures. ``free``: any heading, one shared layer (the paper's experiment)."""

from __future__ import annotations

import numpy as np

from uamsim.traffic.registry import register


@register("structure", "free")
def free_structure(origins: np.ndarray, destinations: np.ndarray, layers: list) -> np.ndarray:
    """Every flight in layer 0."""
    return np.zeros(len(origins), dtype=np.int32)


_TWO_PI = 2.0 * np.pi
_TOL = 1e-9


def _ranges(layers: list) -> tuple[np.ndarray, np.ndarray]:
    """Each layer's heading range as (start, length), start in [0, 2 pi); a range whose
    heading_max is below its heading_min wraps through 0 (e.g. 315 deg to 45 deg)."""
    lo = np.array([ly.heading_min for ly in layers], dtype=float) % _TWO_PI
    hi = np.array([ly.heading_max for ly in layers], dtype=float)
    span = (hi - np.array([ly.heading_min for ly in layers], dtype=float))
    span = np.where(span <= 0.0, span % _TWO_PI, span)
    return lo, span


def check_layers(layers: list) -> None:
    """Raise ValueError unless the layers' heading ranges cover [0, 2 pi) exactly once."""
    if not layers:
        raise ValueError("a layered airspace needs at least one layer")
    lo, span = _ranges(layers)
    if np.any(span <= _TOL) or np.any(span > _TWO_PI + _TOL):
        raise ValueError("every layer needs heading_min < heading_max (a range of at most 360 "
                         "deg; heading_max below heading_min wraps through 0)")
    order = np.argsort(lo, kind="stable")
    lo, span = lo[order], span[order]
    ends = lo + span
    gaps = np.append(lo[1:], lo[0] + _TWO_PI) - ends  # > 0: uncovered, < 0: overlap
    if np.any(gaps < -1e-7):
        i = int(np.argmax(gaps < -1e-7))
        raise ValueError(f"heading ranges overlap near {np.degrees(ends[i] % _TWO_PI):.1f} deg")
    if np.any(gaps > 1e-7):
        i = int(np.argmax(gaps > 1e-7))
        raise ValueError(f"headings from {np.degrees(ends[i] % _TWO_PI):.1f} deg to "
                         f"{np.degrees((ends[i] + gaps[i]) % _TWO_PI):.1f} deg are in no layer")


@register("structure", "layers")
def layered_structure(origins: np.ndarray, destinations: np.ndarray, layers: list) -> np.ndarray:
    """Layered airspace: the heading of the straight line origin -> destination (atan2, counter-
    clockwise from +x, in [0, 2 pi)) picks the layer whose [heading_min, heading_max) holds it.
    Only flights of one layer can conflict (the simulator pairs agents within a layer)."""
    check_layers(layers)
    d = destinations - origins
    heading = np.arctan2(d[:, 1], d[:, 0]) % _TWO_PI
    lo, span = _ranges(layers)
    rel = (heading[:, None] - lo[None, :]) % _TWO_PI  # angle past each range's start
    inside = rel < span[None, :]
    return np.argmax(inside, axis=1).astype(np.int32)
