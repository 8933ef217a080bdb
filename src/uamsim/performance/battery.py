"""Battery discharge: open-circuit voltage and resistance against state of charge, current for
a terminal power.

Open-circuit voltage (both pack forms): the Li-ion curve of Chen & Rincon-Mora, "Accurate
electrical battery model capable of predicting runtime and I-V performance", IEEE Trans.
Energy Conversion 21(2), 2006, scaled to the pack's maximum voltage as SUAVE's Datta model does
(SUAVE Methods/Power/Battery/Discharge/datta_discharge.py):
  V_oc = V_max (-1.031 e^(-35 x) + 3.685 + 0.2156 x - 0.1178 x^2 + 0.3201 x^3) / 4.1
with x the state of charge E / E_max (as SUAVE's code). The fit is 4.1029 V, not 4.1 V, at
x = 1: V_oc(1) = 1.0007 V_max, V_oc(0) = 0.6473 V_max.

Resistance:
- ``datta`` (SUAVE-era generic pack, after Datta & Johnson, AIAA 2012-5405):
  R = R0 (1 + C f(x)), C = 3600 |P| / E_max, f = max(0, 1 - e^(-20 x) - e^(-20 (1 - x)));
  f -> 0 at both ends, so this resistance *falls* near empty, unlike measured cells.
- ``chen2006`` (packs built from cells): R = R0 r(x), r the shape of the total (series plus
  transient) resistance Chen & Rincon-Mora measured, normalised at full charge:
  r(x) = [0.1710 + 0.1562 e^(-24.37 x) + 0.3208 e^(-29.14 x) + 6.603 e^(-155.2 x)] / 0.1710,
  rising toward empty (+1 % at 20 % SOC, +18 % at 10 %, +72 % at 5 %); R0 from the cell's DC
  resistance. ``constant``: R = R0.

Current: P = V_ul I with V_ul = V_oc - I R gives I = (V_oc - sqrt(V_oc^2 - 4 R P)) / (2 R).
The stored energy falls at V_oc I = P + I^2 R (terminal power plus resistive loss).
Assumptions: no temperature or ageing effects, no regeneration, cells of a pack identical.
"""

from __future__ import annotations

import numpy as np

from uamsim.vehicles.model import Battery, filled

#: Chen & Rincon-Mora (2006): series + transient resistances R_s + R_TS + R_TL (ohm) of their
#: cell, as (constant, amplitude, rate) terms: R(x) = sum(c) + sum(a e^(-b x))
_CHEN_CONST = 0.07446 + 0.04669 + 0.04984
_CHEN_EXP = ((0.1562, 24.37), (0.3208, 29.14), (6.603, 155.2))


def open_circuit_voltage(soc: np.ndarray, max_voltage: float) -> np.ndarray:
    """V_oc (V) at state of charge ``soc`` (0..1)."""
    x = np.clip(soc, 0.0, 1.0)
    return max_voltage * (-1.031 * np.exp(-35.0 * x) + 3.685 + 0.2156 * x
                          - 0.1178 * x**2 + 0.3201 * x**3) / 4.1


def resistance_factor(soc: np.ndarray) -> np.ndarray:
    """r(x) = R(x) / R(1) of Chen & Rincon-Mora's measured cell (1 at full charge)."""
    x = np.clip(np.asarray(soc, dtype=float), 0.0, 1.0)

    def total(s: np.ndarray | float) -> np.ndarray:
        # the sum starts from an array zero (not int 0), so it is typed as the array it is
        return _CHEN_CONST + sum((a * np.exp(-b * s) for a, b in _CHEN_EXP), np.zeros_like(s))

    return total(x) / total(1.0)


def datta_resistance(soc: np.ndarray, power: np.ndarray, r0: float,
                     max_energy: float) -> np.ndarray:
    """Datta's pack resistance (ohm): R0 (1 + C f(x))."""
    x = np.clip(soc, 0.0, 1.0)
    c = 3600.0 * np.abs(power) / max_energy
    f = np.maximum(1.0 - np.exp(-20.0 * x) - np.exp(-20.0 * (1.0 - x)), 0.0)
    return r0 * (1.0 + c * f)


def resistance(battery: Battery, soc: np.ndarray, power: np.ndarray) -> np.ndarray:
    """Pack resistance (ohm) at a state of charge and terminal power, by the pack's model."""
    r0 = filled(battery.resistance)
    model = battery.resistance_model
    if model == "datta":
        return datta_resistance(soc, power, r0, battery.max_energy)
    if model == "chen2006":
        return r0 * resistance_factor(soc) + 0.0 * power
    return np.full(np.broadcast_shapes(np.shape(soc), np.shape(power)), r0)


def current(power: np.ndarray, voc: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(current A, deliverable) for terminal power P. Where P exceeds the maximum power
    V_oc^2 / (4 R) the current is that of the maximum-power point and deliverable is False."""
    disc = voc**2 - 4.0 * r * power
    ok = disc >= 0
    i = (voc - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * r)
    return i, ok


def loaded_voltage(voc: np.ndarray, i: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Terminal voltage under load V_ul = V_oc - I R."""
    return voc - i * r


def bus_voltage(battery: Battery, soc: float, power: float) -> float | None:
    """Loaded pack voltage (V) delivering ``power`` at state of charge ``soc``; None if the
    pack cannot deliver it."""
    voc = open_circuit_voltage(np.array(soc), filled(battery.max_voltage))
    r = resistance(battery, np.array(soc), np.array(power))
    i, ok = current(np.array(power), voc, r)
    return float(loaded_voltage(voc, i, r)) if bool(ok) else None
