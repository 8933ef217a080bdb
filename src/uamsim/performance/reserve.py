"""Energy reserve as operators define it: a time of level flight left at the end of a mission.

Rule (the vehicle's ``[reserve]``): at the end of each mission the battery must still hold,
above its minimum state of charge, the energy of ``time`` of level flight at ``speed`` and
``altitude`` (e.g. 20 min, the rotorcraft VFR fuel reserve of 14 CFR 91.151(b); 30 min for
aeroplanes by day, 91.151(a)). ``speed = "best_endurance"`` takes the speed of least battery
power: for a winged vehicle wing-borne at or above ``min_speed_ratio`` x its stall speed there,
for a wingless one rotor-borne from 5 to 60 m/s (a 1 m/s grid).

Margin: t_left / time - 1, with t_left = (E_end - E_floor) / (P + I^2 R) the endurance the
energy above the floor gives at the reserve power P, the loss I^2 R taken at the floor (the
lowest voltage, the largest current: conservative by the change in loss, < 1 %). Negative:
the mission fails ``reserve`` (checked after its last segment). Assumption: the reserve flight
itself is not checked against the other limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uamsim.errors import InputError
from uamsim.performance import battery as batt
from uamsim.vehicles.model import BEST_ENDURANCE, Vehicle, filled

#: (speeds m/s, altitude m) -> battery terminal power (W) of level flight at those speeds
LevelPower = Callable[[np.ndarray, float], np.ndarray]


@dataclass(frozen=True)
class ReservePlan:
    time: float        # s (0: no time reserve)
    speed: float       # m/s
    power: float       # W at the battery terminals
    drain: float       # W taken from the stored energy at the floor (power + I^2 R)


def reserve_plan(vehicle: Vehicle, level_power: LevelPower,
                 file: object | None = None, temperature_offset: float = 0.0) -> ReservePlan:
    """The reserve's speed, power and drain rate for a vehicle.

    A fixed ``reserve.speed`` must be one the vehicle can fly level: for a winged vehicle not
    below ``min_speed_ratio`` x its stall speed (wing-borne, the rule best_endurance uses),
    and at a power the pack can deliver at its floor; InputError naming ``file`` (default: the
    vehicle's name) otherwise. A reserve no speed of the search can fly is refused the same
    way: with it every mission would fail ``reserve``. Without a time reserve nothing is
    checked (the plan is not used). ``temperature_offset``: the day (ISA + dT, K) whose stall
    speed bounds the speeds; ``level_power`` must fly the same day.
    """
    res = vehicle.reserve
    h = res.altitude
    where = file if file is not None else vehicle.name
    v_stall = vehicle.stall_speed(h, temperature_offset)
    if res.speed == BEST_ENDURANCE:
        lo = res.min_speed_ratio * v_stall if v_stall is not None else 5.0
        speeds = np.arange(lo, max(lo, 60.0) + 1e-9, 1.0) if v_stall is None else \
            lo * np.linspace(1.0, 2.0, 41)
    else:
        speeds = np.array([float(res.speed)])
        slow = v_stall is not None and speeds[0] < res.min_speed_ratio * v_stall * (1 - 1e-9)
        if res.time > 0 and slow:
            raise InputError(where, "reserve.speed", f"{speeds[0]:g} m/s is below "
                             f"reserve.min_speed_ratio x stall speed = "
                             f"{res.min_speed_ratio:g} x {v_stall:.1f} m/s at the reserve "
                             f"altitude ({res.altitude:g} m)")
    p = level_power(speeds, h)
    finite = np.isfinite(p)
    bat = vehicle.battery
    soc = np.array(bat.min_soc)
    voc = batt.open_circuit_voltage(soc, filled(bat.max_voltage))
    k = int(np.nanargmin(np.where(finite, p, np.nan))) if finite.any() else 0
    r = batt.resistance(bat, soc, np.array(p[k]))
    i, ok = batt.current(np.array(p[k]), voc, r)
    drain = float(voc * i) if bool(ok) and finite[k] else float("inf")
    if res.time > 0 and not np.isfinite(drain):
        at = f"{speeds[k]:g} m/s" if speeds.size == 1 else \
            f"any speed from {speeds[0]:.1f} to {speeds[-1]:.1f} m/s"
        power = f" ({p[k] / 1e3:,.0f} kW)" if finite[k] else ""
        raise InputError(where, "reserve.speed", f"level flight at {at}{power} cannot be "
                         "flown on the pack at its floor (battery.min_soc): every mission "
                         "would fail its reserve")
    return ReservePlan(time=res.time, speed=float(speeds[k]), power=float(p[k]), drain=drain)


def reserve_margin(plan: ReservePlan, energy_end: np.ndarray, energy_floor: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(endurance left above the floor in s, margin t_left / time - 1; NaN without a time
    reserve) for missions ending with ``energy_end`` (J)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_left = np.maximum(energy_end - energy_floor, 0.0) / plan.drain
        margin = t_left / plan.time - 1.0 if plan.time > 0 else np.full_like(t_left, np.nan)
    return t_left, margin
