"""Feasibility limits: which limit a point breaks, and the first failure per segment.

A point is infeasible if the wing must fly above C_L,max (``stall``), a rotor group's
throttle exceeds the limit (``lift_throttle``, ``forward_throttle``), the battery cannot
deliver the power or its loaded voltage is below cut-off (``voltage``), the C-rate exceeds
the limit (``c_rate``) or the state of charge falls below the reserve (``soc_reserve``).
When a point breaks several limits, the first in REASONS is reported. A segment whose
profile the dilation flagged is infeasible from its start with reason ``profile:<flag>``.
"""

from __future__ import annotations

import numpy as np

#: reason codes in priority order (code = index + 1; 0 = feasible)
REASONS: tuple[str, ...] = (
    "stall", "lift_throttle", "forward_throttle", "voltage", "c_rate", "soc_reserve",
)


def point_codes(masks: dict[str, np.ndarray]) -> np.ndarray:
    """Per point, 1 + index in REASONS of the first broken limit, or 0."""
    shape = next(iter(masks.values())).shape
    code = np.zeros(shape, dtype=np.int8)
    for k in range(len(REASONS) - 1, -1, -1):  # lowest index wins: assign in reverse
        m = masks.get(REASONS[k])
        if m is not None:
            code[m] = k + 1
    return code


def first_failure(code: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For codes shaped (segments, points): (index of the first failing point or -1, its code)."""
    bad = code > 0
    any_bad = bad.any(axis=1)
    first = np.where(any_bad, bad.argmax(axis=1), -1)
    rows = np.arange(code.shape[0])
    return first, np.where(any_bad, code[rows, np.maximum(first, 0)], 0)


def reason_names(codes: np.ndarray) -> np.ndarray:
    """Reason strings for codes ('' for 0)."""
    names = np.array(("",) + REASONS, dtype=object)
    return names[codes]
