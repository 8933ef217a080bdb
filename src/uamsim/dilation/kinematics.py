"""Duration and ground distance of a profile segment from its speeds and altitude change.

Model (as the SUAVE segments the paper used, and the SEGMENTS schema): within a segment the
horizontal speed and the vertical speed each vary linearly in time (constant accelerations), so
``dh = (vs_start + vs_end) / 2 * T`` and ``distance = (speed_start + speed_end) / 2 * T``. A
segment that changes altitude takes ``T = dh / mean(vs)``; a level segment (terminal hold) takes
its drawn duration. Values that admit no such T are not fixed: the segment gets T = 0 and a flag.
"""

from __future__ import annotations

import numpy as np

EPS_ALT = 1e-6   # m; below this an altitude change counts as none
EPS_VS = 1e-9    # m/s

#: flag values (machine-readable reasons a segment is kinematically inconsistent)
ZERO_VERTICAL_SPEED = "zero_vertical_speed"                # altitude changes, mean vs is 0
WRONG_DIRECTION = "vertical_speed_against_altitude_change"  # e.g. a climb ending lower
VERTICAL_SPEED_ON_LEVEL = "vertical_speed_on_level_segment"  # level, but vs != 0
INSTANT_SPEED_CHANGE = "instant_speed_change"              # T = 0 while the speed changes
EMPTY_TRAJECTORY = "empty_trajectory"                      # no cruise interval to fly


def segment_kinematics(dh: np.ndarray, vs0: np.ndarray, vs1: np.ndarray, s0: np.ndarray,
                       s1: np.ndarray, hold: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    """Duration, distance and flag of one segment kind for many missions (all shape (M,)).

    ``vs0, vs1`` are signed (positive up); ``hold`` is the drawn duration of a level segment
    (NaN when the profile gives none). Returns (T, distance, flag) with flag "" when consistent.
    """
    m = dh.shape[0]
    flag = np.full(m, "", dtype=object)
    mean_vs = 0.5 * (vs0 + vs1)
    moves = np.abs(dh) > EPS_ALT
    with np.errstate(invalid="ignore", divide="ignore"):
        t_vert = dh / mean_vs
    zero = moves & (np.abs(mean_vs) <= EPS_VS)
    wrong = moves & ~zero & (t_vert <= 0)
    level_vs = ~moves & ((np.abs(vs0) > EPS_VS) | (np.abs(vs1) > EPS_VS))
    hold = np.where(np.isnan(hold), 0.0, hold)
    t = np.where(moves, t_vert, hold)
    bad_t = zero | wrong
    t = np.where(bad_t, 0.0, t)
    flag[zero] = ZERO_VERTICAL_SPEED
    flag[wrong] = WRONG_DIRECTION
    flag[level_vs & (flag == "")] = VERTICAL_SPEED_ON_LEVEL
    instant = (t <= 0) & (np.abs(s1 - s0) > 1e-9) & (flag == "")
    flag[instant] = INSTANT_SPEED_CHANGE
    dist = 0.5 * (s0 + s1) * t
    return t, dist, flag
