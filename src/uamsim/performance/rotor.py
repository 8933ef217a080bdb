"""Rotor power from momentum theory: climb, descent (vortex ring, windmill) and edgewise flow.

Sources: Leishman, Principles of Helicopter Aerodynamics, 2nd ed. (2006): axial climb and
windmill-brake branches (sec. 2.12-2.13), the empirical induced-velocity fit in the vortex ring
region (sec. 2.14, v_i/v_h = kappa + k1 x + k2 x^2 + k3 x^3 + k4 x^4, x = V_c/v_h in [-2, 0],
kappa = 1.15, k1..k4 = -1.125, -1.372, -1.718, -0.655) and Glauert's forward-flight inflow
v_i = v_h^2 / sqrt(V_par^2 + (V_perp + v_i)^2) (sec. 2.19).

Assumptions: thrust shared equally by the rotors of a group; uniform inflow; shaft power =
ideal power T (V_perp + v_i) / figure of merit (the figure of merit lumps profile and
non-ideal losses); ideal power clipped at 0 (no energy recovered when windmilling). The vortex
ring fit is divided by its kappa so the branches join at hover (1.0) and at x = -2 (1.02 vs
1.0). In descent with edgewise flow the axial value is blended linearly into Glauert's as
V_par grows from 0 to v_h.
"""

from __future__ import annotations

import numpy as np

_KAPPA = 1.15
_K = (-1.125, -1.372, -1.718, -0.655)
_NEWTON_STEPS = 20


def hover_induced_velocity(thrust: np.ndarray, rho: np.ndarray, disc_area: float) -> np.ndarray:
    """v_h = sqrt(T / (2 rho A)) (m/s), per rotor."""
    return np.sqrt(np.maximum(thrust, 0.0) / (2.0 * rho * disc_area))


def _axial_lambda(x: np.ndarray) -> np.ndarray:
    """Axial v_i / v_h for climb (x >= 0), vortex ring (-2 <= x < 0) and windmill (x < -2)."""
    climb = -x / 2 + np.sqrt(x**2 / 4 + 1.0)
    k1, k2, k3, k4 = _K
    vrs = (_KAPPA + k1 * x + k2 * x**2 + k3 * x**3 + k4 * x**4) / _KAPPA
    wind = -x / 2 - np.sqrt(np.maximum(x**2 / 4 - 1.0, 0.0))
    return np.where(x >= 0, climb, np.where(x >= -2.0, vrs, wind))


def _glauert_lambda(x: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Solve lam * sqrt(mu^2 + (x + lam)^2) = 1 by Newton from the right (x + lam > 0).

    In descent with -x mu > 1 there is no root with x + lam > 0 (the rotor windmills: the
    true root has x + lam < 0); lam is then held at -x, i.e. zero ideal power, which is what
    shaft_power's clip at 0 gives for the true root too."""
    lam = np.maximum(1.0, 1.0 - x)
    for _ in range(_NEWTON_STEPS):  # fixed small count: vectorized over all points
        s = np.sqrt(mu**2 + (x + lam) ** 2)
        g = lam * s - 1.0
        dg = s + lam * (x + lam) / s
        lam = np.maximum(lam - g / dg, np.maximum(-x, 0.0) + 1e-9)
    return lam


def induced_velocity(thrust: np.ndarray, rho: np.ndarray, disc_area: float,
                     v_perp: np.ndarray, v_par: np.ndarray | float = 0.0) -> np.ndarray:
    """Induced velocity (m/s) of one rotor with thrust T, flow v_perp along the thrust axis
    (climb positive) and v_par in the disc plane."""
    vh = hover_induced_velocity(thrust, rho, disc_area)
    safe = np.where(vh > 0, vh, 1.0)
    x = np.asarray(v_perp, dtype=float) / safe
    mu = np.abs(np.asarray(v_par, dtype=float)) / safe
    x, mu = np.broadcast_arrays(x, mu)
    lam = _axial_lambda(x)
    edge = np.flatnonzero(mu.ravel() > 0)  # Glauert only where there is edgewise flow
    if edge.size:
        xe, me = x.ravel()[edge], mu.ravel()[edge]
        glauert = _glauert_lambda(xe, me)
        w = np.clip(me, 0.0, 1.0)
        lam_e = np.where(xe >= 0, glauert, (1 - w) * lam.ravel()[edge] + w * glauert)
        lam = lam.copy().ravel()
        lam[edge] = lam_e
        lam = lam.reshape(x.shape)
    return np.where(vh > 0, lam * vh, 0.0)


def shaft_power(thrust: np.ndarray, rho: np.ndarray, disc_area: float, figure_of_merit: float,
                v_perp: np.ndarray, v_par: np.ndarray | float = 0.0) -> np.ndarray:
    """Shaft power (W) of one rotor: T (v_perp + v_i) / FM, at least 0."""
    vi = induced_velocity(thrust, rho, disc_area, v_perp, v_par)
    ideal = np.maximum(thrust, 0.0) * (np.asarray(v_perp, dtype=float) + vi)
    return np.maximum(ideal, 0.0) / figure_of_merit


def rotor_speed(thrust: np.ndarray, rho: np.ndarray, pitch: str, omega_design: float,
                thrust_design: float, rho_design: float) -> np.ndarray:
    """Rotor speed (rad/s). Fixed pitch: the thrust coefficient stays at its design value,
    so omega = omega_d sqrt((T / T_d) (rho_d / rho)). Variable pitch: omega = omega_d."""
    if pitch == "variable":
        return np.full(np.shape(thrust), omega_design)
    ratio = np.maximum(thrust, 0.0) / thrust_design * (rho_design / rho)
    return omega_design * np.sqrt(ratio)
