"""Random draws that depend only on (seed, stream, item id, draw index).

A counter-based generator, vectorized over items (missions, flights): the stream key comes from
``numpy.random.SeedSequence([seed, stream])``; the k-th uniform of item m is the SplitMix64
finalizer (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014)
applied to a state derived from (key, m, k). The same seed therefore gives the same draws for an
item whatever the order, number or batching of the items, with no Python loop over them.
(A ``SeedSequence([seed, stream, m])`` Generator per item gives the same guarantee but costs
about 14 us per item in a Python loop.) Used by the dilation stage (per-mission profile draws)
and the traffic demand (per-flight origin/destination), so UTM alternatives compared on one
seed fly the same flight list.
"""

from __future__ import annotations

import numpy as np

#: stream of the dilation stage's draws (kept from its first version: same seed, same profiles)
DILATION_STREAM = 0xD11A7E
#: stream of the traffic demand's origin/destination draws
DEMAND_STREAM = 0xDE3A2D

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


def _mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64 output function (a bijection on uint64), elementwise."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def stage_key(seed: int, stream: int = DILATION_STREAM) -> np.uint64:
    """64-bit key of one stream for a scenario seed."""
    return np.random.SeedSequence([int(seed), stream]).generate_state(1, np.uint64)[0]


def uniforms(seed: int, ids: np.ndarray, n_draws: int, *, stream: int = DILATION_STREAM,
             first: int = 0) -> np.ndarray:
    """Array (n_items, n_draws) of uniforms in [0, 1): row i holds draws ``first`` ..
    ``first + n_draws - 1`` of item ``ids[i]`` in ``stream``."""
    ids = np.asarray(ids, dtype=np.int64).astype(np.uint64)
    with np.errstate(over="ignore"):
        base = _mix(_mix(ids * _GOLDEN + np.uint64(1)) ^ stage_key(seed, stream))
        k = np.arange(first + 1, first + n_draws + 1, dtype=np.uint64) * _GOLDEN
        bits = _mix(base[:, None] + k[None, :])
    return (bits >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
