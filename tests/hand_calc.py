"""Hand calculations shared by the performance tests, written from the formulas (not by calling
the model): ISA, the Chen & Rincon-Mora open-circuit voltage and resistance shape, the DC
motor, a rotor's fixed-pitch speed and power."""

from __future__ import annotations

import math

G = 9.80665


def isa(h: float) -> tuple[float, float]:
    """ISA troposphere: (density, speed of sound)."""
    t = 288.15 - 0.0065 * h
    rho = 1.225 * (t / 288.15) ** 4.2559
    return rho, math.sqrt(1.4 * 287.053 * t)


def voc(soc: float, vmax: float) -> float:
    """Chen & Rincon-Mora's open-circuit curve scaled to the pack's maximum voltage."""
    x = soc
    return vmax * (-1.031 * math.exp(-35 * x) + 3.685 + 0.2156 * x - 0.1178 * x**2
                   + 0.3201 * x**3) / 4.1


def chen_factor(soc: float) -> float:
    """R(x) / R(1) of Chen & Rincon-Mora's total resistance R_s + R_TS + R_TL."""
    def r(x: float) -> float:
        return (0.07446 + 0.1562 * math.exp(-24.37 * x) + 0.04669 + 0.3208 * math.exp(-29.14 * x)
                + 0.04984 + 6.603 * math.exp(-155.2 * x))
    return r(soc) / r(1.0)


def battery_current(p: float, v_oc: float, r: float) -> float:
    """I from P = (V_oc - I R) I."""
    return (v_oc - math.sqrt(v_oc**2 - 4 * r * p)) / (2 * r)


def motor_constants(efficiency: float, volts: float, i0: float, omega: float,
                    power: float) -> tuple[float, float]:
    """(Kv, R) of the motor giving ``power`` at ``omega`` from ``volts`` at ``efficiency``:
    i = P / (eta V), x = P / (V (i - i0)), Kv = omega / (x V), R = V (1 - x) / i."""
    i = power / (efficiency * volts)
    x = power / (volts * (i - i0))
    return omega / (x * volts), volts * (1 - x) / i


def motor_point(kv: float, res: float, i0: float, omega: float, power: float
                ) -> tuple[float, float]:
    """(current, voltage) for a shaft power at a speed: i = Q Kv + i0, V = omega / Kv + i R."""
    i = power / omega * kv + i0
    return i, omega / kv + i * res


def rotor_hover_power(thrust: float, rho: float, area: float, tip: float, solidity: float,
                      cd0: float, kappa: float, v_climb: float = 0.0) -> float:
    """Axial climb (or hover): T (V_c + kappa v_i) + (sigma C_d0 / 8) rho A (Omega R)^3."""
    vh2 = thrust / (2 * rho * area)
    vi = -v_climb / 2 + math.sqrt(v_climb**2 / 4 + vh2)
    return thrust * (v_climb + kappa * vi) + solidity * cd0 / 8 * rho * area * tip**3


def lift_design(vehicle) -> dict[str, float]:
    """The lift group's design point by hand (weight / (count - out) at the design climb rate,
    design altitude and tip Mach)."""
    g = vehicle.lift_group
    rho_d, a_d = isa(g.design_altitude)
    tip_d = g.design_tip_mach * a_d
    t_d = vehicle.mass.takeoff * G / (g.count - g.design_rotors_out)
    area = math.pi * g.radius**2
    p_d = rotor_hover_power(t_d, rho_d, area, tip_d, g.solidity, g.blade_cd0,
                            g.induced_power_factor, g.design_speed)
    return dict(rho_d=rho_d, tip_d=tip_d, omega_d=tip_d / g.radius, t_d=t_d, area=area,
                p_d=p_d)


def forward_design(vehicle) -> dict[str, float]:
    """The forward group's design point by hand: its design thrust at the design speed and
    altitude, shaft power T (V + v_i) / FM with the axial-flow induced velocity
    v_i = -V/2 + sqrt(V^2/4 + T / (2 rho A)), at the design tip Mach."""
    g = vehicle.forward_group
    rho_d, a_d = isa(g.design_altitude)
    area = math.pi * g.radius**2
    t_d, v = g.design_thrust, g.design_speed
    vi = -v / 2 + math.sqrt(v**2 / 4 + t_d / (2 * rho_d * area))
    tip_d = g.design_tip_mach * a_d
    return dict(rho_d=rho_d, tip_d=tip_d, omega_d=tip_d / g.radius, t_d=t_d, area=area,
                p_d=t_d * (v + vi) / g.figure_of_merit)


def sizing_voltage_by_hand(vehicle, p_shaft_design: float, group) -> float:
    """Loaded bus voltage at the battery's minimum SOC with the group at its design power
    (the ``"min_soc_bus"`` sizing rule): P_bus = n P / (eta eta_ESC) + loads drawn from
    V_oc(min SOC) through R(min SOC)."""
    bat = vehicle.battery
    m = group.motor
    p_bus = group.count * p_shaft_design / (m.efficiency * m.esc_efficiency) \
        + vehicle.loads.total
    v_oc = voc(bat.min_soc, bat.max_voltage)
    r = bat.resistance * chen_factor(bat.min_soc)
    return v_oc - battery_current(p_bus, v_oc, r) * r


def lift_motor_by_hand(vehicle, thrust: float, rho: float, v_climb: float = 0.0
                       ) -> tuple[float, float]:
    """(current A, voltage V) of one lift motor whose rotor gives ``thrust`` (N) in axial flow
    ``v_climb`` at density ``rho``: fixed-pitch tip speed tip_d sqrt((T / T_d) (rho_d / rho)),
    shaft power T (V_c + kappa v_i) + P0, the motor sized by hand at the loaded bus of the
    min-SOC rule; i = Q Kv + i0 (at the design point itself i = P_d / (eta V_n))."""
    g = vehicle.lift_group
    d = lift_design(vehicle)
    tip = d["tip_d"] * math.sqrt(thrust / d["t_d"] * d["rho_d"] / rho)
    p = rotor_hover_power(thrust, rho, d["area"], tip, g.solidity, g.blade_cd0,
                          g.induced_power_factor, v_climb)
    m = g.motor
    volts = sizing_voltage_by_hand(vehicle, d["p_d"], g)
    kv, r = motor_constants(m.efficiency, volts, m.no_load_current, d["omega_d"], d["p_d"])
    return motor_point(kv, r, m.no_load_current, tip / g.radius, p)


def lift_design_current(vehicle) -> float:
    """The lift motors' default continuous rating: the design-point current P_d / (eta V_n)."""
    g = vehicle.lift_group
    d = lift_design(vehicle)
    return d["p_d"] / (g.motor.efficiency * sizing_voltage_by_hand(vehicle, d["p_d"], g))


def cora_level_cruise(vehicle, h: float, v: float) -> dict[str, float]:
    """The Cora in steady level flight at airspeed ``v`` and altitude ``h``, by hand from its
    file's numbers: C_L = W / (q S), C_D = 0.0286 + 0.0243 + k C_L^2 with
    k = 1 / (pi 10.76 0.636) + 0.388 x 0.0286 = 0.0576 (SUAVE's polar); thrust = drag; the
    propeller's shaft power D (V + v_i) / FM (FM 0.88); its fixed-pitch speed from
    blade-element theory (design blade C_L 0.7, a = 2 pi); the motor (efficiency 0.95, no-load
    current 2 A) sized at the loaded bus at minimum SOC; bus power V i / eta_ESC (0.95) plus
    the 200 W avionics."""
    rho, _ = isa(h)
    q = 0.5 * rho * v**2
    cl = vehicle.mass.takeoff * G / (q * 10.76)
    k = 1 / (math.pi * 10.76 * 0.636) + 0.388 * 0.0286
    drag = q * 10.76 * (0.0286 + 0.0243 + k * cl**2)
    prop = vehicle.forward_group
    area = math.pi * prop.radius**2
    vi = -v / 2 + math.sqrt(v**2 / 4 + drag / (2 * rho * area))
    p_prop = drag * (v + vi) / 0.88
    rho_d, a_d = isa(prop.design_altitude)
    tip_d = prop.design_tip_mach * a_d
    vd, td = prop.design_speed, prop.design_thrust
    vi_d = -vd / 2 + math.sqrt(vd**2 / 4 + td / (2 * rho_d * area))
    ct_d = td / (rho_d * area * tip_d**2)
    lam0 = (vd + vi_d) / tip_d + 2 * 0.7 / (3 * 2 * math.pi)
    slope = 3 * 2 * math.pi * ct_d / (2 * 0.7)
    u, load = v + vi, drag / (rho * area)
    omega = (u + math.sqrt(u**2 + 4 * lam0 * load / slope)) / (2 * lam0) / prop.radius
    p_d = td * (vd + vi_d) / 0.88
    volts = sizing_voltage_by_hand(vehicle, p_d, prop)
    kv, r = motor_constants(0.95, volts, 2.0, tip_d / prop.radius, p_d)
    i, vm = motor_point(kv, r, 2.0, omega, p_prop)
    return dict(rho=rho, q=q, cl=cl, k=k, drag=drag, area=area, p_prop=p_prop, omega=omega,
                i=i, vm=vm, p_elec=vm * i / 0.95 + 200.0, design_current=p_d / (0.95 * volts))
