"""Rotor power by blade-element momentum theory: induced power (momentum theory, kappa) plus
profile power of the blades, in climb, descent (vortex ring, windmill) and edgewise flow.

Sources: Leishman, Principles of Helicopter Aerodynamics, 2nd ed. (2006). Induced velocity:
axial climb and windmill-brake branches (sec. 2.12-2.13), the empirical fit in the vortex ring
region (sec. 2.14, v_i/v_h = kappa + k1 x + k2 x^2 + k3 x^3 + k4 x^4, x = V_c/v_h in [-2, 0],
kappa = 1.15, k1..k4 = -1.125, -1.372, -1.718, -0.655) and Glauert's forward-flight inflow
v_i = v_h^2 / sqrt(V_par^2 + (V_perp + v_i)^2) (sec. 2.19). Power (blade-element momentum
theory, ch. 3; forward flight, ch. 5):

  P = T (V_perp + kappa v_i) + P0,   P0 = (sigma C_d0 / 8) rho A (Omega R)^3 (1 + K mu^2)

with kappa the induced power factor (non-uniform inflow, tip losses; 1.15 typical), sigma the
solidity B c / (pi R), C_d0 the blades' mean profile drag coefficient, mu = V_par / (Omega R)
the advance ratio and K = 4.65 (Leishman ch. 5: K = 4.5-4.7 for the profile power of a
rotor in forward flight, reverse flow included). The hover figure of merit is then an output:
FM = (C_T^1.5 / sqrt 2) / (kappa C_T^1.5 / sqrt 2 + sigma C_d0 / 8) (Leishman sec. 2.8).

Assumptions: thrust shared equally by the rotors of a group; uniform inflow; mean C_d0
(no stall or compressibility in the profile drag); shaft power floored at 0 (a windmilling
rotor in steep descent is held in autorotation: no energy is recovered). The vortex ring fit
is divided by its kappa so the induced branches join at hover (1.0) and at x = -2 (1.02 vs
1.0); kappa multiplies all branches. In descent with edgewise flow the axial value is blended
linearly into Glauert's as V_par grows from 0 to v_h.
"""

from __future__ import annotations

import math

import numpy as np

_KAPPA_FIT = 1.15
_K = (-1.125, -1.372, -1.718, -0.655)
_NEWTON_STEPS = 10  # converged to round-off after 8 from this start (tested)


def hover_induced_velocity(thrust: np.ndarray, rho: np.ndarray, disc_area: float) -> np.ndarray:
    """v_h = sqrt(T / (2 rho A)) (m/s), per rotor."""
    return np.sqrt(np.maximum(thrust, 0.0) / (2.0 * rho * disc_area))


def _axial_lambda(x: np.ndarray) -> np.ndarray:
    """Axial v_i / v_h for climb (x >= 0), vortex ring (-2 <= x < 0) and windmill (x < -2)."""
    climb = -x / 2 + np.sqrt(x**2 / 4 + 1.0)
    k1, k2, k3, k4 = _K
    vrs = (_KAPPA_FIT + k1 * x + k2 * x**2 + k3 * x**3 + k4 * x**4) / _KAPPA_FIT
    wind = -x / 2 - np.sqrt(np.maximum(x**2 / 4 - 1.0, 0.0))
    return np.where(x >= 0, climb, np.where(x >= -2.0, vrs, wind))


def _glauert_lambda(x: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Solve lam * sqrt(mu^2 + (x + lam)^2) = 1 by Newton from the right (x + lam > 0).

    In descent with -x mu > 1 there is no root with x + lam > 0 (the rotor windmills: the
    true root has x + lam < 0); lam is then held at -x, i.e. zero ideal power, which is what
    the power's floor at 0 gives for the true root too."""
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
    (climb positive) and v_par in the disc plane (momentum theory, kappa not included)."""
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


def profile_power(rho: np.ndarray, disc_area: float, solidity: float, cd0: float,
                  tip_speed: np.ndarray | float, v_par: np.ndarray | float = 0.0,
                  k_mu: float = 4.65) -> np.ndarray:
    """P0 = (sigma C_d0 / 8) rho A (Omega R)^3 (1 + K mu^2) (W), one rotor."""
    tip = np.asarray(tip_speed, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(tip > 0, np.abs(v_par) / np.where(tip > 0, tip, 1.0), 0.0)
    return solidity * cd0 / 8.0 * rho * disc_area * tip**3 * (1.0 + k_mu * mu**2)


def rotor_power(thrust: np.ndarray, rho: np.ndarray, disc_area: float, v_perp: np.ndarray,
                v_par: np.ndarray | float, tip_speed: np.ndarray | float, solidity: float,
                cd0: float,
                kappa: float = 1.15, k_mu: float = 4.65) -> np.ndarray:
    """Shaft power (W) of one rotor: max(T (v_perp + kappa v_i) + P0, 0)."""
    vi = induced_velocity(thrust, rho, disc_area, v_perp, v_par)
    t = np.maximum(thrust, 0.0)
    p = t * (np.asarray(v_perp, dtype=float) + kappa * vi) + profile_power(
        rho, disc_area, solidity, cd0, tip_speed, v_par, k_mu)
    return np.maximum(p, 0.0)


def hover_figure_of_merit(ct: float, solidity: float, cd0: float, kappa: float) -> float:
    """FM = ideal / actual hover power at thrust coefficient C_T (Leishman sec. 2.8)."""
    ideal = ct**1.5 / math.sqrt(2.0)
    return ideal / (kappa * ideal + solidity * cd0 / 8.0)


def rotor_speed(thrust: np.ndarray, rho: np.ndarray, pitch: str, omega_design: float,
                thrust_design: float, rho_design: float) -> np.ndarray:
    """Rotor speed (rad/s). Fixed pitch: the thrust coefficient stays at its design value,
    so omega = omega_d sqrt((T / T_d) (rho_d / rho)). Variable pitch: omega = omega_d."""
    if pitch == "variable":
        return np.full(np.shape(thrust), omega_design)
    ratio = np.maximum(thrust, 0.0) / thrust_design * (rho_design / rho)
    return omega_design * np.sqrt(ratio)
