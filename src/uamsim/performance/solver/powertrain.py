"""A vehicle's rotor groups made ready for evaluation: design points, motor constants and limits.

Each group's design point is its design thrust per rotor at its design axial speed and
altitude (ISA) and its design tip Mach number. Its shaft power there comes from the model used
in flight: lift rotors, blade-element momentum theory (performance/rotor.py: induced power with
kappa plus the blades' profile power); the forward propeller, momentum theory with its
efficiency factor (performance/propeller.py). A lift group's hover figure of merit is an output
of its geometry; if the file states one, the two must agree within FM_TOLERANCE.

Motors without Kv and R are sized there (motor.size_motor) at the file's ``nominal_voltage``,
or with ``nominal_voltage = "min_soc_bus"`` at the loaded bus voltage of the battery at its
minimum state of charge while the group runs at its design power (plus avionics and payload):
the motor then reaches its design point at throttle 1 on the most depleted battery it may fly
on. Limits per motor: continuous current (default: the design-point current, the rating the
motor is sized for), peak current (peak_current_ratio x continuous) and the ESC's current
rating if given. A group whose motor cannot be sized, whose design power the battery cannot
deliver, or whose geometry contradicts its stated figure of merit is an InputError.

Rotor speed in flight: variable pitch, the design speed; fixed-pitch lift rotors, the design
thrust coefficient (rotor.rotor_speed); a fixed-pitch forward propeller, the blade-element
thrust coefficient that falls with advance ratio (propeller.propeller_speed), its constants
fixed by the same design point and the file's design_blade_cl. Both speed models pass through
the design point, so the motor sizing does not depend on which one is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uamsim import atmosphere
from uamsim.errors import InputError
from uamsim.performance import battery as batt
from uamsim.performance.motor import MotorConstants, operating_point, size_motor
from uamsim.performance.propeller import (
    FixedPitchBlade,
    fixed_pitch_blade,
    propeller_power,
    propeller_speed,
)
from uamsim.performance.rotor import hover_figure_of_merit, rotor_power, rotor_speed
from uamsim.vehicles.model import MIN_SOC_BUS, RotorGroup, Vehicle

#: largest difference allowed between the figure of merit a lift group's geometry gives and
#: the one its file states
FM_TOLERANCE = 0.05


def _forward_fm(g: RotorGroup) -> float:
    """A forward group's figure of merit (RotorGroup's validator requires one)."""
    if g.figure_of_merit is None:
        raise ValueError(f"rotor group {g.name!r}: a forward group needs figure_of_merit")
    return g.figure_of_merit


def _lift_solidity(g: RotorGroup) -> float:
    """A lift group's blade solidity (RotorGroup's validator requires a chord or solidity)."""
    if g.solidity is None:
        raise ValueError(f"rotor group {g.name!r}: a lift group needs its chord or solidity")
    return g.solidity


@dataclass(frozen=True)
class GroupModel:
    group: RotorGroup
    omega_design: float       # rad/s
    thrust_design: float      # N per rotor
    rho_design: float         # kg/m^3
    power_design: float       # W shaft per rotor
    sizing_voltage: float     # V at which the motor reaches the design point
    motor: MotorConstants
    continuous_current: float  # A per motor
    peak_current: float        # A per motor
    esc_max_current: float | None
    hover_figure_of_merit: float | None   # lift role: from the geometry
    blade: FixedPitchBlade | None = None   # fixed-pitch forward propeller only

    @property
    def count(self) -> int:
        return self.group.count

    def speed(self, thrust: np.ndarray, rho: np.ndarray, v_perp: np.ndarray) -> np.ndarray:
        """Rotor speed (rad/s) for a thrust per rotor (> 0), density and axial speed."""
        if self.blade is not None:
            return propeller_speed(thrust, v_perp, rho, self.blade)
        g = self.group
        return rotor_speed(thrust, rho, g.pitch, self.omega_design, self.thrust_design,
                           self.rho_design)

    def shaft_power(self, thrust: np.ndarray, rho: np.ndarray, v_perp: np.ndarray,
                    v_par: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Shaft power (W) of one rotor."""
        g = self.group
        if g.role == "forward":
            return propeller_power(thrust, v_perp, rho, g.disc_area, _forward_fm(g))
        return rotor_power(thrust, rho, g.disc_area, v_perp, v_par, omega * g.radius,
                           _lift_solidity(g), g.blade_cd0, g.induced_power_factor,
                           g.profile_power_factor)

    def operate(self, thrust_total: np.ndarray, rho: np.ndarray, v_perp: np.ndarray,
                v_par: np.ndarray | float = 0.0) -> dict[str, np.ndarray]:
        """For a total group thrust: bus power of the group (W), and per motor its voltage (V)
        and current (A); all 0 where the group is off (no thrust)."""
        thrust_total, rho, v_perp, v_par = np.broadcast_arrays(thrust_total, rho, v_perp, v_par)
        shape = thrust_total.shape
        on = np.flatnonzero(thrust_total.ravel() > 0)
        t = thrust_total.ravel()[on] / self.count
        r = rho.ravel()[on]
        omega = self.speed(t, r, v_perp.ravel()[on])
        p = self.shaft_power(t, r, v_perp.ravel()[on], v_par.ravel()[on], omega)
        i, vm = operating_point(self.motor, omega, p / omega)
        out = {k: np.zeros(thrust_total.size) for k in ("power", "volts", "current")}
        out["power"][on] = self.count * vm * i / self.group.motor.esc_efficiency
        out["volts"][on] = vm
        out["current"][on] = i
        return {k: a.reshape(shape) for k, a in out.items()}

    @property
    def current_limit(self) -> float:
        """The tighter of the motor's peak and the ESC's rating (A)."""
        return min(self.peak_current, self.esc_max_current or math.inf)


def _design_point(vehicle: Vehicle, g: RotorGroup) -> tuple[float, float, float, float]:
    """(rho, omega, thrust per rotor, shaft power per rotor) at the group's design point."""
    rho_d = float(atmosphere.density(g.design_altitude))
    a_d = float(atmosphere.speed_of_sound(g.design_altitude))
    omega_d = g.design_tip_mach * a_d / g.radius
    t_d = vehicle.design_thrust(g)
    args = (np.array(t_d), np.array(rho_d), np.array(g.design_speed), np.array(0.0),
            np.array(omega_d))
    if g.role == "forward":
        p_d = float(propeller_power(args[0], args[2], args[1], g.disc_area, _forward_fm(g)))
    else:
        p_d = float(rotor_power(args[0], args[1], g.disc_area, args[2], 0.0, omega_d * g.radius,
                                _lift_solidity(g), g.blade_cd0, g.induced_power_factor,
                                g.profile_power_factor))
    return rho_d, omega_d, t_d, p_d


def _hover_fm(vehicle: Vehicle, g: RotorGroup, rho_d: float, omega_d: float, t_d: float,
              where: tuple[object, str]) -> float | None:
    if g.role != "lift":
        return None
    ct = t_d / (rho_d * g.disc_area * (omega_d * g.radius) ** 2)
    fm = hover_figure_of_merit(ct, _lift_solidity(g), g.blade_cd0, g.induced_power_factor)
    if g.figure_of_merit is not None and abs(fm - g.figure_of_merit) > FM_TOLERANCE:
        # the design thrust comes from the take-off mass unless the file states it: say so,
        # or an edit of mass.takeoff reads as a figure-of-merit mistake
        origin = "the group's design_thrust" if g.design_thrust is not None else \
            f"mass.takeoff {vehicle.mass.takeoff:.1f} kg x g / {g.count - g.design_rotors_out}"
        raise InputError(where[0], f"{where[1]}.figure_of_merit",
                         f"the blade geometry gives a hover figure of merit of {fm:.3f} at the "
                         f"design thrust {t_d:,.0f} N per rotor ({origin}; C_T {ct:.4f}, "
                         f"solidity {g.solidity:.4f}, blade_cd0 {g.blade_cd0}, "
                         f"induced_power_factor {g.induced_power_factor}), the file states "
                         f"{g.figure_of_merit}: change the geometry, the design thrust or "
                         "the stated value")
    return fm


def _sizing_voltage(vehicle: Vehicle, g: RotorGroup, p_d: float,
                    where: tuple[object, str]) -> float:
    m = g.motor
    if m.nominal_voltage != MIN_SOC_BUS:
        return float(m.nominal_voltage)
    bat = vehicle.battery
    p_rotors = g.count * p_d / (m.efficiency * m.esc_efficiency)
    loads = vehicle.loads
    p_bus = p_rotors + loads.total
    v = batt.bus_voltage(bat, bat.min_soc, p_bus)
    if v is None:
        # blame the largest part of the power: the rotors' design point (the sizing rule),
        # or the avionics or payload load when it alone is larger
        parts = {f"{where[1]}.motor.nominal_voltage": p_rotors,
                 "loads.avionics_power": loads.avionics_power,
                 "loads.payload_power": loads.payload_power}
        field = max(parts, key=parts.__getitem__)
        raise InputError(where[0], field,
                         f"the battery cannot deliver the group's design power "
                         f"({p_bus / 1e3:,.0f} kW: the rotors {p_rotors / 1e3:,.0f} kW, "
                         f"avionics and payload {loads.total / 1e3:,.0f} kW) at its minimum "
                         f"state of charge {bat.min_soc:g}, where {where[1]}.motor."
                         f"nominal_voltage = \"{MIN_SOC_BUS}\" sizes the motor")
    return v


def group_model(vehicle: Vehicle, g: RotorGroup, file: object = None) -> GroupModel:
    """Design point, motor constants and limits of one rotor group."""
    where = (file or vehicle.name, f"rotors[{vehicle.group_index(g)}]")
    rho_d, omega_d, t_d, p_d = _design_point(vehicle, g)
    fm = _hover_fm(vehicle, g, rho_d, omega_d, t_d, where)
    v_size = _sizing_voltage(vehicle, g, p_d, where)
    m = g.motor
    if m.kv is not None and m.resistance is not None:
        mc = MotorConstants(kv=m.kv, resistance=m.resistance, no_load_current=m.no_load_current)
    else:
        try:
            mc = size_motor(m.efficiency, v_size, m.no_load_current, omega_d, p_d / omega_d)
        except ValueError as exc:
            raise InputError(where[0], f"{where[1]}.motor",
                             f"cannot size the motor: {exc}") from None
    blade = None
    if g.role == "forward" and g.pitch == "fixed":
        blade = fixed_pitch_blade(t_d, g.design_speed, rho_d, omega_d, g.radius,
                                  g.design_blade_cl, g.blade_cl_max)
    i_d, _ = operating_point(mc, np.array(omega_d), np.array(p_d / omega_d))
    i_cont = m.continuous_current if m.continuous_current is not None else float(i_d)
    return GroupModel(group=g, omega_design=omega_d, thrust_design=t_d, rho_design=rho_d,
                      power_design=p_d, sizing_voltage=v_size, motor=mc,
                      continuous_current=i_cont, peak_current=m.peak_current_ratio * i_cont,
                      esc_max_current=m.esc_max_current, hover_figure_of_merit=fm, blade=blade)


@dataclass(frozen=True)
class Powertrain:
    lift: GroupModel
    forward: GroupModel | None


def powertrain(vehicle: Vehicle, file: object = None) -> Powertrain:
    """The vehicle's lift and forward groups, ready to evaluate."""
    fwd = vehicle.forward_group
    return Powertrain(lift=group_model(vehicle, vehicle.lift_group, file),
                      forward=group_model(vehicle, fwd, file) if fwd is not None else None)
