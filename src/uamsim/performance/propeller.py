"""Forward propeller: shaft power for a thrust at an axial speed, from momentum theory.

Source: actuator-disc momentum theory in axial flow (McCormick, Aerodynamics, Aeronautics and
Flight Mechanics, 2nd ed., sec. 6.2): v_i = -V/2 + sqrt(V^2/4 + T / (2 rho A)); ideal
(Froude) efficiency V / (V + v_i). Assumption: the real propeller's efficiency is the Froude
efficiency times a constant factor (the file's figure_of_merit, calibrated to a cruise
propulsive efficiency), so eta_p = FM V / (V + v_i) and P = T V / eta_p = T (V + v_i) / FM.
"""

from __future__ import annotations

import numpy as np

from uamsim.performance.rotor import shaft_power


def propeller_power(thrust: np.ndarray, airspeed: np.ndarray, rho: np.ndarray,
                    disc_area: float, figure_of_merit: float) -> np.ndarray:
    """Shaft power (W) of one propeller giving ``thrust`` at axial speed ``airspeed``."""
    return shaft_power(thrust, rho, disc_area, figure_of_merit, np.maximum(airspeed, 0.0))


def propulsive_efficiency(thrust: np.ndarray, airspeed: np.ndarray, rho: np.ndarray,
                          disc_area: float, figure_of_merit: float) -> np.ndarray:
    """eta_p = T V / P (0 where no thrust)."""
    p = propeller_power(thrust, airspeed, rho, disc_area, figure_of_merit)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, thrust * airspeed / np.where(p > 0, p, 1.0), 0.0)
