"""Per-mission random draws that depend only on (seed, mission id, draw index).

A counter-based generator, vectorized over missions: the stage key comes from
``numpy.random.SeedSequence([seed, STAGE_CONSTANT])``; the k-th uniform of mission m is the
SplitMix64 finalizer (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
OOPSLA 2014) applied to a state derived from (key, m, k). The same seed therefore gives the same
draws for a mission whatever the order, number or partitioning of the missions, and with no
Python loop over missions. (A ``SeedSequence([seed, STAGE_CONSTANT, m])`` Generator per mission
gives the same guarantee but costs about 14 us per mission in a Python loop.)
"""

from __future__ import annotations

import numpy as np

#: mixes the dilation stage's stream away from other stages using the same scenario seed
STAGE_CONSTANT = 0xD11A7E

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


def _mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64 output function (a bijection on uint64), elementwise."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def stage_key(seed: int) -> np.uint64:
    """64-bit key of the dilation stream for a scenario seed."""
    return np.random.SeedSequence([int(seed), STAGE_CONSTANT]).generate_state(1, np.uint64)[0]


def uniforms(seed: int, mission_ids: np.ndarray, n_draws: int) -> np.ndarray:
    """Array (n_missions, n_draws) of uniforms in [0, 1), one independent row per mission id."""
    ids = np.asarray(mission_ids, dtype=np.int64).astype(np.uint64)
    with np.errstate(over="ignore"):
        base = _mix(_mix(ids * _GOLDEN + np.uint64(1)) ^ stage_key(seed))
        k = np.arange(1, n_draws + 1, dtype=np.uint64) * _GOLDEN
        bits = _mix(base[:, None] + k[None, :])
    return (bits >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
