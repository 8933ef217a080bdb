"""Airspace structures. ``free``: any heading, one shared layer (the paper's experiment)."""

from __future__ import annotations

import numpy as np

from uamsim.traffic.registry import register


@register("structure", "free")
def free_structure(origins: np.ndarray, destinations: np.ndarray, layers: list) -> np.ndarray:
    """Every flight in layer 0."""
    return np.zeros(len(origins), dtype=np.int32)
