"""Wing-borne aerodynamics: parabolic drag polar and stall.

Source: the classical drag polar C_D = C_D0 + dC_D + C_L^2 / (pi AR e) (Anderson, Aircraft
Performance and Design, sec. 2.9; Raymer, Aircraft Design, ch. 12). Assumptions: quasi-steady,
incompressible (M < 0.2), no ground effect, lift coefficient linear up to C_L,max where the wing
stalls; fuselage drag not referred to the wing enters as a flat-plate area f (D = q f).
"""

from __future__ import annotations

import numpy as np

from uamsim.vehicles.model import Wing


def dynamic_pressure(rho: np.ndarray, airspeed: np.ndarray) -> np.ndarray:
    """q = rho V^2 / 2 (Pa)."""
    return 0.5 * rho * airspeed**2


def lift_coefficient(lift: np.ndarray, q: np.ndarray, area: float) -> np.ndarray:
    """C_L = L / (q S); infinite where q = 0 and lift is asked for, 0 where no lift is asked."""
    qs = q * area
    with np.errstate(divide="ignore", invalid="ignore"):
        cl = np.where(qs > 0, lift / np.where(qs > 0, qs, 1.0), np.where(lift > 0, np.inf, 0.0))
    return cl


def drag_coefficient(cl: np.ndarray, wing: Wing) -> np.ndarray:
    """C_D = C_D0 + dC_D + k C_L^2 with k = 1 / (pi AR e)."""
    return wing.cd0 + wing.cd_extra + wing.k_induced * cl**2


def stalled(cl: np.ndarray, wing: Wing) -> np.ndarray:
    """True where the required lift coefficient exceeds C_L,max."""
    return cl > wing.cl_max
