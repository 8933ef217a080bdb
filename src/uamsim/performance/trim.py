"""Flight modes and the force balance (trim) of a point: which rotors carry which force, at
what body pitch.

Point-mass model in the vertical plane of flight (x forward, z up), airspeed (u, w), flight
path angle gamma = atan2(w, u), constant accelerations (a_x, a_z) within a segment. Body pitch
theta is nose-up positive; the lift rotors' thrust acts along the body's up axis
(-sin theta, cos theta), the propeller's along its x axis (cos theta, sin theta); lift L is
perpendicular to the airspeed, drag D along it.

Modes (:class:`FlightMode`):

- HOVER (lift+cruise hover segments): the lift rotors carry m (g + a_z); no aerodynamic forces
  (q < 5 Pa at hover speeds); theta = 0. A wind over the pad flows edgewise through the discs.
- TRANSITION: wing, lift rotors and propeller together. The wing's lift follows the body
  attitude, C_L = a (theta - gamma - alpha_0), held within +-``transition_cl_max`` (by default
  the C_L of level flight at 1.2 v_stall), so theta is the trim variable: for each theta on a
  2 deg grid within [min_pitch, max_pitch], refined to 0.5 deg around the best, the two force
  equations give the propeller and lift-rotor thrusts,
  T_p = F_x cos theta + F_z sin theta,  T_l = -F_x sin theta + F_z cos theta,
  F_x = m a_x + L sin gamma + D cos gamma,  F_z = m (a_z + g) - L cos gamma + D sin gamma.
  A theta is admissible if T_l >= 0 and T_p >= -D_wm (the windmilling propeller's drag, 0
  unless the file gives a windmill drag coefficient; between -D_wm and 0 the propeller
  windmills at zero power). Rule (stated, not optimal control): among admissible attitudes
  whose motors stay within their throttle and peak-current limits, the one of least battery
  power; if none, the one that loads the most-loaded motor least; if no attitude is admissible
  the point fails ``trim`` - most often a deceleration neither drag nor nose-up pitch can give.
  A real lift+cruise aircraft does this with a pitch (and flap) schedule, accepting passenger
  attitudes of about +-10-15 deg; the grid search finds the attitude such a schedule would aim
  for at each point.
- WINGBORNE (terminal procedures, accel climb, cruise, decel descent): lift rotors stopped, the
  propeller along the path: L = m (a_n + g cos gamma), T = m a_t + m g sin gamma + D (the thrust
  line's angle of attack, < 10 deg, neglected: cos 10 deg = 0.985). T < -D_wm (a deceleration or
  descent steeper than the drag can hold) fails ``trim``.
  In a coordinated turn (a lateral acceleration a_lat, the cruise maneuvers of
  uamsim.dilation.maneuvers) the lift is banked: |L| = sqrt((m (a_n + g cos gamma))^2 +
  (m a_lat)^2), the load factor n = 1 / cos(phi) in level flight, raising C_L, the induced drag
  and the power (Anderson, Aircraft Performance and Design, sec. 6.12).
- ROTORBORNE (a wingless vehicle, every segment): the rotors give the whole force
  m a + m g - D, the disc tilted along it (theta = -atan2(F_x, F_z)); a tilt beyond the pitch
  limits fails ``trim``.

Trim margins (the fraction of the capability still free, < 0 infeasible): wing-borne
(T - T_min) / (D + D_wm), the share of the available braking force (drag + windmill) not used;
transition (a_x - a_min) / |a_min|, a_min the strongest deceleration any admissible attitude
gives with the propeller windmilling; rotor-borne, the pitch authority left on the side used,
1 - theta / theta_max (or / theta_min).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import cast

import numpy as np

from uamsim.atmosphere import G0
from uamsim.performance import aero
from uamsim.vehicles.model import Vehicle

PITCH_STEP = math.radians(2.0)
#: attitudes tried around the grid's best, for 0.5 deg resolution
REFINE = np.radians([-1.5, -1.0, -0.5, 0.5, 1.0, 1.5])


class FlightMode(IntEnum):
    """How a segment is flown (see the module docstring)."""

    HOVER = 0
    TRANSITION = 1
    WINGBORNE = 2
    ROTORBORNE = 3


HOVER_KINDS = ("hover_climb", "hover_descent")
TRANSITION_KINDS = ("transition_climb", "transition_descent")


def flight_modes(kinds: np.ndarray, winged: bool) -> np.ndarray:
    """FlightMode of each segment kind."""
    if not winged:
        return np.full(len(kinds), FlightMode.ROTORBORNE, dtype=np.int8)
    return np.where(np.isin(kinds, HOVER_KINDS), FlightMode.HOVER,
                    np.where(np.isin(kinds, TRANSITION_KINDS), FlightMode.TRANSITION,
                             FlightMode.WINGBORNE)).astype(np.int8)


@dataclass
class Trim:
    """Per point: thrust of each group (total, N), the flow each sees, attitude and margins."""

    lift_thrust: np.ndarray
    lift_v_perp: np.ndarray     # along the lift rotors' axis, climb positive
    lift_v_par: np.ndarray      # in their disc plane
    fwd_thrust: np.ndarray
    fwd_speed: np.ndarray       # axial, through the propeller
    pitch: np.ndarray           # rad, nose up
    cl: np.ndarray              # wing lift coefficient (0 without a wing or in hover)
    margin_stall: np.ndarray
    margin_trim: np.ndarray

    @classmethod
    def empty(cls, n: int) -> Trim:
        z = np.zeros(n)
        nan = np.full(n, np.nan)
        return cls(z.copy(), z.copy(), z.copy(), z.copy(), z.copy(), z.copy(), z.copy(),
                   nan.copy(), nan.copy())

    def put(self, idx: np.ndarray, other: Trim) -> None:
        for name in self.__dataclass_fields__:
            getattr(self, name)[idx] = getattr(other, name)


#: (lift thrust, lift v_perp, lift v_par, fwd thrust, fwd speed, rho, bus voltage) -> dict with
#: "power", "lift_load" and "fwd_load" (the motors' use of their limits, 1 = at the limit)
PowerFn = Callable[..., dict[str, np.ndarray]]


def windmill_drag(vehicle: Vehicle, q: np.ndarray) -> np.ndarray:
    """Most braking force (N) the unpowered forward propellers give: C_wm q A n."""
    g = vehicle.forward_group
    if g is None:
        return np.zeros_like(q)
    return g.windmill_drag_coefficient * q * g.disc_area * g.count


def _path(u: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = np.hypot(u, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        cg = np.where(v > 0, u / np.where(v > 0, v, 1.0), 1.0)
        sg = np.where(v > 0, w / np.where(v > 0, v, 1.0), 0.0)
    return v, cg, sg


def hover(vehicle: Vehicle, w: np.ndarray, az: np.ndarray,
          u: np.ndarray | None = None) -> Trim:
    """Hover: the lift rotors carry m (g + a_z); ``u`` (a wind over the pad) flows through
    their discs edgewise (its drag neglected, as at hover speeds)."""
    n = w.size
    t = Trim.empty(n)
    t.lift_thrust = np.maximum(vehicle.mass.takeoff * (az + G0), 0.0)
    t.lift_v_perp = w.copy()
    if u is not None:
        t.lift_v_par = np.abs(u)
    return t


def _banked(lift: np.ndarray, m: float, alat: np.ndarray | None) -> np.ndarray:
    """The lift of a coordinated turn: its vertical part ``lift`` and m a_lat sideways,
    |L| = sqrt(lift^2 + (m a_lat)^2) = n m g in level flight (n = 1 / cos phi)."""
    if alat is None or not np.any(alat):
        return lift
    return np.where(alat != 0.0, np.copysign(np.hypot(lift, m * alat), lift), lift)


def wingborne(vehicle: Vehicle, rho: np.ndarray, u: np.ndarray, w: np.ndarray,
              ax: np.ndarray, az: np.ndarray, alat: np.ndarray | None = None) -> Trim:
    """Wing-borne trim; ``alat`` (a turn's lateral acceleration) banks the lift vector, which
    raises the lift, hence C_L, the induced drag and the power (coordinated turn)."""
    wing = vehicle.wing
    assert wing is not None
    m = vehicle.mass.takeoff
    v, cg, sg = _path(u, w)
    q = aero.dynamic_pressure(rho, v)
    a_t = ax * cg + az * sg
    a_n = az * cg - ax * sg
    cl = aero.lift_coefficient(_banked(m * (a_n + G0 * cg), m, alat), q, wing.area)
    cl_d = np.minimum(cl, wing.cl_max)
    drag = q * wing.area * aero.drag_coefficient(cl_d, wing) + q * vehicle.airframe.drag_area
    need = m * a_t + m * G0 * sg + drag
    d_wm = windmill_drag(vehicle, q)
    t = Trim.empty(v.size)
    t.fwd_thrust = np.maximum(need, 0.0)
    t.fwd_speed = v
    t.cl = cl
    t.margin_stall = aero.stall_margin(cl, wing)
    with np.errstate(divide="ignore", invalid="ignore"):
        brake = drag + d_wm
        t.margin_trim = np.where(brake > 0, (need + d_wm) / np.where(brake > 0, brake, 1.0),
                                 np.where(need >= 0, np.inf, -np.inf))
    t.pitch = np.arctan2(w, np.maximum(u, 1e-9)) + np.where(
        np.isfinite(cl), cl_d / wing.lift_slope, 0.0) + wing.zero_lift_angle
    return t


def rotorborne(vehicle: Vehicle, rho: np.ndarray, u: np.ndarray, w: np.ndarray,
               ax: np.ndarray, az: np.ndarray, alat: np.ndarray | None = None) -> Trim:
    """Rotor-borne trim; ``alat`` (a turn) adds a sideways force m a_lat to the thrust (the
    disc rolled into the turn; the pitch is set by the other two components)."""
    m = vehicle.mass.takeoff
    v, cg, sg = _path(u, w)
    d = aero.dynamic_pressure(rho, v) * vehicle.airframe.drag_area
    fx = m * ax + d * cg
    fz = m * (az + G0) + d * sg
    thrust = np.abs(_banked(np.hypot(fx, fz), m, alat))
    theta = -np.arctan2(fx, fz)
    t = Trim.empty(v.size)
    t.lift_thrust = thrust
    t.lift_v_perp = -u * np.sin(theta) + w * np.cos(theta)
    t.lift_v_par = np.abs(u * np.cos(theta) + w * np.sin(theta))
    t.pitch = theta
    lim = vehicle.limits
    t.margin_trim = np.where(theta >= 0, 1.0 - theta / lim.max_pitch,
                             1.0 - theta / lim.min_pitch)
    return t


def col(a: np.ndarray) -> np.ndarray:
    """A per-point array as a column, against the attitudes."""
    return a[:, None]


@dataclass
class _Candidates:
    """Trim candidates: arrays shaped (points, attitudes)."""

    theta: np.ndarray
    t_p: np.ndarray
    t_l: np.ndarray
    t_min: np.ndarray       # the propeller's most negative thrust (windmilling)
    cl: np.ndarray
    admissible: np.ndarray
    a_brake: np.ndarray     # the deceleration with the propeller at its most braking
    v_perp: np.ndarray      # lift rotors' axial flow
    v_par: np.ndarray
    fwd_speed: np.ndarray
    power: np.ndarray       # inf where not admissible
    load: np.ndarray

    def join(self, other: _Candidates) -> _Candidates:
        return _Candidates(*(np.concatenate([getattr(self, f), getattr(other, f)], axis=1)
                             for f in self.__dataclass_fields__))


def _candidates(vehicle: Vehicle, theta: np.ndarray, rho: np.ndarray, u: np.ndarray,
                w: np.ndarray, ax: np.ndarray, az: np.ndarray, v_bus: np.ndarray,
                power: PowerFn) -> _Candidates:
    """Forces, flows and price of every attitude ``theta`` (points, k) of every point."""
    wing = vehicle.wing
    assert wing is not None
    m = vehicle.mass.takeoff
    v, cg, sg = _path(u, w)
    q = aero.dynamic_pressure(rho, v)
    gamma = np.arctan2(w, np.maximum(u, 0.0))
    cl = aero.lift_at_angle(theta - col(gamma), wing, wing.transition_cl_max)
    qs = col(q) * wing.area
    lift = qs * cl
    drag = qs * aero.drag_coefficient(cl, wing) + col(q) * vehicle.airframe.drag_area
    fx = m * col(ax) + lift * col(sg) + drag * col(cg)
    fz = m * (col(az) + G0) - lift * col(cg) + drag * col(sg)
    c, s = np.cos(theta), np.sin(theta)
    t_p = fx * c + fz * s
    t_l = -fx * s + fz * c
    t_min = -col(windmill_drag(vehicle, q))
    admissible = (t_l >= 0) & (t_p >= t_min)
    # strongest deceleration with the propeller at its most braking (t_p = t_min)
    t_l_brake = (m * (col(az) + G0) - lift * col(cg) + drag * col(sg) - t_min * s) / c
    a_brake = (t_min * c - t_l_brake * s - lift * col(sg) - drag * col(cg)) / m
    a_brake = np.where(t_l_brake >= 0, a_brake, np.inf)
    shape = t_p.shape

    def rep(a: np.ndarray) -> np.ndarray:
        return np.broadcast_to(col(a), shape).ravel()

    v_perp = -col(u) * s + col(w) * c
    v_par = np.abs(col(u) * c + col(w) * s)
    fwd_speed = col(u) * c + col(w) * s
    ok = np.flatnonzero(admissible.ravel())   # only admissible attitudes are priced
    priced = power(t_l.ravel()[ok], v_perp.ravel()[ok], v_par.ravel()[ok],
                   np.maximum(t_p.ravel()[ok], 0.0), fwd_speed.ravel()[ok], rep(rho)[ok],
                   rep(v_bus)[ok])
    p, load = np.full(t_p.size, np.inf), np.full(t_p.size, np.inf)
    p[ok] = priced["power"]
    load[ok] = np.maximum(priced["lift_load"], priced["fwd_load"])
    return _Candidates(theta=np.broadcast_to(theta, shape), t_p=t_p, t_l=t_l,
                       t_min=np.broadcast_to(t_min, shape), cl=cl,
                       admissible=admissible, a_brake=a_brake, v_perp=v_perp, v_par=v_par,
                       fwd_speed=fwd_speed, power=p.reshape(shape), load=load.reshape(shape))


def _choose(c: _Candidates) -> tuple[np.ndarray, np.ndarray]:
    """(index of the chosen attitude, no attitude admissible) per point, by the stated rule."""
    within = c.admissible & (c.load <= 1.0)
    cost = np.where(within, c.power, np.where(c.admissible, 1e12 * (1.0 + c.load), np.inf))
    best = np.argmin(cost, axis=1)
    # numpy's stubs type ndarray.any(axis=...) as "bool scalar or array": an array here
    none = cast(np.ndarray, ~c.admissible.any(axis=1))
    if none.any():  # no admissible attitude: the one closest to admissible
        violation = np.maximum(-c.t_l, 0.0) + np.maximum(c.t_min - c.t_p, 0.0)
        best = np.where(none, np.argmin(violation, axis=1), best)
    return best, none


def transition(vehicle: Vehicle, rho: np.ndarray, u: np.ndarray, w: np.ndarray,
               ax: np.ndarray, az: np.ndarray, v_bus: np.ndarray, power: PowerFn) -> Trim:
    """Pitch trim of transition points (1-D arrays); ``power`` prices each candidate at the
    bus voltage ``v_bus`` expected at its point. A grid of PITCH_STEP, then REFINE around the
    best attitude of the grid."""
    lim = vehicle.limits
    n_theta = int(round((lim.max_pitch - lim.min_pitch) / PITCH_STEP)) + 1
    grid = np.linspace(lim.min_pitch, lim.max_pitch, n_theta)[None, :]
    args = (rho, u, w, ax, az, v_bus, power)
    cand = _candidates(vehicle, grid, *args)
    best, _ = _choose(cand)
    rows = np.arange(u.size)
    fine = np.clip(cand.theta[rows, best][:, None] + REFINE[None, :], lim.min_pitch,
                   lim.max_pitch)
    cand = cand.join(_candidates(vehicle, fine, *args))
    best, none = _choose(cand)
    out = Trim.empty(u.size)
    out.lift_thrust = cand.t_l[rows, best].clip(min=0.0)
    out.lift_v_perp = cand.v_perp[rows, best]
    out.lift_v_par = cand.v_par[rows, best]
    out.fwd_thrust = np.maximum(cand.t_p[rows, best], 0.0)
    out.fwd_speed = np.maximum(cand.fwd_speed[rows, best], 0.0)
    out.pitch = cand.theta[rows, best]
    out.cl = cand.cl[rows, best]
    a_min = cand.a_brake.min(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = (ax - a_min) / np.abs(a_min)
    margin = np.where(np.isfinite(a_min), margin, -1.0)
    out.margin_trim = np.where(none, np.minimum(margin, -1e-6), np.maximum(margin, 0.0))
    return out
