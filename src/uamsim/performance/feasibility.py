"""Feasibility limits as margins: how much of each limit is still free, the first failure per
segment, the binding limit.

Every limit has a margin, the fraction of the limit still free: (limit - used) / limit for an
upper limit (throttle, motor and ESC current, C-rate, lift coefficient), (value - floor) /
floor for a lower limit (loaded voltage over the cut-off, state of charge over its floor), and
a stated scale where a limit has no natural size (``trim``: see performance/trim.py). Negative =
violated; NaN where the limit does not apply (the lift motors when stopped, stall in hover).

``POINT_LIMITS`` are checked at every point, in priority order: when a point breaks several,
the first is its reason. ``SEGMENT_LIMITS`` (the motors' continuous current, an RMS over the
segment) are checked per segment. ``reserve`` (performance/reserve.py) is checked at the end
of each mission. A segment whose profile the dilation flagged is infeasible from its start
with reason ``profile:<flag>``.
"""

from __future__ import annotations

import numpy as np

#: limits checked at every point, in priority order
POINT_LIMITS: tuple[str, ...] = (
    "stall", "trim", "lift_throttle", "forward_throttle", "lift_motor_current",
    "forward_motor_current", "lift_esc_current", "forward_esc_current", "voltage", "c_rate",
    "soc",
)
#: limits checked per segment
SEGMENT_LIMITS: tuple[str, ...] = ("lift_motor_continuous", "forward_motor_continuous")
#: every limit with a margin column in segment_results (margin_<name>)
LIMITS: tuple[str, ...] = POINT_LIMITS + SEGMENT_LIMITS
#: the mission-level limit (margin_reserve in mission_results)
RESERVE = "reserve"
#: the point code of a point that breaks no limit (a broken limit k: k + 1)
PASSED = 0


def upper_margin(used: np.ndarray, limit: float | np.ndarray) -> np.ndarray:
    """(limit - used) / limit."""
    return (limit - used) / limit


def lower_margin(value: np.ndarray, floor: float) -> np.ndarray:
    """(value - floor) / floor, or value - floor when the floor is 0."""
    return (value - floor) / floor if floor > 0 else value - floor


def point_codes(margins: dict[str, np.ndarray]) -> np.ndarray:
    """Per point, 1 + index in POINT_LIMITS of the first broken limit (margin < 0), or
    :data:`PASSED`."""
    shape = next(iter(margins.values())).shape
    code = np.full(shape, PASSED, dtype=np.int8)
    for k in range(len(POINT_LIMITS) - 1, -1, -1):  # lowest index wins: assign in reverse
        m = margins.get(POINT_LIMITS[k])
        if m is not None:
            code[m < 0] = k + 1   # NaN < 0 is False: a limit that does not apply never fails
    return code


def first_failure(code: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For codes shaped (segments, points): (index of the first failing point or -1, its code)."""
    bad = code != PASSED
    any_bad = bad.any(axis=1)
    first = np.where(any_bad, bad.argmax(axis=1), -1)
    rows = np.arange(code.shape[0])
    return first, np.where(any_bad, code[rows, np.maximum(first, 0)], PASSED)


def reason_names(codes: np.ndarray) -> np.ndarray:
    """Reason strings for codes ('' for :data:`PASSED`)."""
    names = np.array(("",) + POINT_LIMITS, dtype=object)
    return names[codes]


def segment_margins(point: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Smallest margin over each segment's points (rows), NaN where a limit never applies."""
    return {name: np.fmin.reduce(m, axis=1) for name, m in point.items()}  # fmin skips NaN


def binding(margins: dict[str, np.ndarray], names: tuple[str, ...]
            ) -> tuple[np.ndarray, np.ndarray]:
    """(name of the smallest margin, its value) per row over ``names``; ('', NaN) when no
    limit applies."""
    stack = np.stack([margins[n] for n in names], axis=1)
    finite = np.isfinite(stack)
    any_f = finite.any(axis=1)
    idx = np.argmin(np.where(finite, stack, np.inf), axis=1)
    rows = np.arange(stack.shape[0])
    value = np.where(any_f, stack[rows, idx], np.nan)
    label = np.where(any_f, np.array(names, dtype=object)[idx], "").astype(object)
    return label, value
