"""Access control: which agents waiting on the ground may take off this step.

A policy has the signature ``allow(origins, airborne_tree, min_separation) -> bool mask``
over the waiting agents (in creation order); ``airborne_tree`` is a cKDTree of the airborne
positions, or None when nothing is airborne.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from uamsim.traffic.registry import register


@register("access", "none")
def take_off_at_once(origins: np.ndarray, airborne_tree: cKDTree | None,
                     min_separation: float) -> np.ndarray:
    """No access control: every waiting agent takes off at once."""
    return np.ones(len(origins), dtype=bool)


@register("access", "free")
def free_access(origins: np.ndarray, airborne_tree: cKDTree | None,
                min_separation: float) -> np.ndarray:
    """Free (reactive) access, as in Ramee & Mavris: wait until no airborne agent is within the
    minimum separation of the origin. Two waiting agents whose origins are closer than the
    separation do not take off in the same step: the earlier-created one goes first.
    """
    n = len(origins)
    if n == 0:
        return np.zeros(0, dtype=bool)
    ok = np.ones(n, dtype=bool)
    if airborne_tree is not None and airborne_tree.n > 0:
        near = airborne_tree.query_ball_point(origins, r=min_separation, return_length=True)
        ok = np.asarray(near) == 0
    cand = np.flatnonzero(ok)
    if cand.size > 1:
        pairs = cKDTree(origins[cand]).query_pairs(min_separation, output_type="ndarray")
        if len(pairs):
            # sequential over conflicting candidates only (few): earlier creation wins
            blocked = np.zeros(cand.size, dtype=bool)
            order = np.lexsort((pairs[:, 1], pairs[:, 0]))
            for a, b in pairs[order]:
                if not blocked[a]:
                    blocked[b] = True
            ok[cand[blocked]] = False
    return ok
