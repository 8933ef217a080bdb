"""Vehicle files as validated data: masses, wing, rotor groups with motors, battery, limits,
reserve.

A vehicle is a TOML file (see ``data/vehicles/lift_cruise_cora.toml``); every quantity may be
written in SI or with a unit string (``"2450 lb"``, ``"2.8 ft"``, ``"90 kWh"``). Unknown fields
are errors. The classes here hold data only; the physics lives in :mod:`uamsim.performance`.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    AliasChoices,
    BeforeValidator,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from uamsim import units
from uamsim.atmosphere import G0, density
from uamsim.units import (
    Angle,
    Area,
    Current,
    Duration,
    Energy,
    Force,
    Length,
    Mass,
    Power,
    Resistance,
    SpecificEnergy,
    Speed,
    Voltage,
)
from uamsim.vehicles.cells import Cell
from uamsim.vehicles.parts import Part

Fraction = Annotated[float, Field(gt=0, le=1)]

#: keyword for a motor sized at the loaded bus voltage at the battery's minimum state of charge
MIN_SOC_BUS = "min_soc_bus"
#: keyword for the reserve flown at the speed of least battery power
BEST_ENDURANCE = "best_endurance"


def _keyword_or(dimension: str, keyword: str) -> Any:
    def parse(value: object) -> object:
        if isinstance(value, str) and value.strip() == keyword:
            return keyword
        try:
            return units.to_si(value, dimension)
        except ValueError as exc:
            raise ValueError(f"{exc}, or the keyword {keyword!r}") from None
    return BeforeValidator(parse)


def filled(value: float | None) -> float:
    """A quantity the model's validator fills in (a Battery's energy, voltages, resistance and
    C-rate limit: given, or derived from its cells) as a float; None only if never validated."""
    if value is None:
        raise ValueError("a quantity the validator fills in is missing: model not validated")
    return float(value)


SizingVoltage = Annotated[float | str, _keyword_or("voltage", MIN_SOC_BUS)]
ReserveSpeed = Annotated[float | str, _keyword_or("speed", BEST_ENDURANCE)]


class MassProperties(Part):
    takeoff: Mass = Field(gt=0)            # flight mass used for every mission (kg)
    empty: Mass | None = Field(None, gt=0)
    payload: Mass | None = Field(None, ge=0)

    @model_validator(mode="after")
    def _consistent(self) -> MassProperties:
        if self.empty is not None and self.empty > self.takeoff:
            raise ValueError("empty mass exceeds takeoff mass")
        if self.empty is not None and self.payload is not None \
                and self.empty + self.payload > self.takeoff * (1 + 1e-9):
            raise ValueError(f"empty mass + payload ({self.empty + self.payload:.1f} kg) "
                             f"exceeds takeoff mass ({self.takeoff:.1f} kg)")
        return self


class Wing(Part):
    """Lift C_L = a (alpha_body - alpha_0) up to cl_max; drag polar on the reference area
    C_D = cd0 + cd_extra + k C_L^2, k = 1 / (pi AR e) + K cd0 (SUAVE's Fidelity-Zero form:
    inviscid span efficiency e and viscous lift-dependent drag factor K)."""

    area: Area = Field(gt=0)
    span: Length = Field(gt=0)
    aspect_ratio_override: float | None = Field(None, gt=0, alias="aspect_ratio")
    cd0: float = Field(ge=0)                     # zero-lift drag of the airframe
    cd_extra: float = Field(0.0, ge=0)           # drag increments (booms, stopped rotors ...)
    span_efficiency: Fraction = Field(validation_alias=AliasChoices("span_efficiency",
                                                                    "oswald"))
    viscous_lift_drag_factor: float = Field(0.0, ge=0)   # K in k = 1/(pi AR e) + K cd0
    cl_max: float = Field(gt=0)
    #: lift-curve slope (per rad); default Helmbold's a = 2 pi AR / (2 + sqrt(AR^2 + 4))
    lift_slope_override: float | None = Field(None, gt=0, alias="lift_slope")
    #: body pitch at zero lift in level flight (incidence, twist and camber together)
    zero_lift_angle: Angle = Field(0.0, ge=-0.5, le=0.5)
    #: highest wing lift coefficient flown in transitions; default cl_max / 1.2^2, the C_L of
    #: level flight at 1.2 v_stall (the terminal procedures' stall margin)
    transition_cl_max_override: float | None = Field(
        None, gt=0, alias="transition_cl_max",
        validation_alias=AliasChoices("transition_cl_max", "transition_cl"))

    @property
    def aspect_ratio(self) -> float:
        """The file's aspect_ratio if given, else span^2 / area."""
        if self.aspect_ratio_override is not None:
            return self.aspect_ratio_override
        return self.span**2 / self.area

    @property
    def k_induced(self) -> float:
        """Induced-drag factor k in C_Di = k C_L^2."""
        return 1.0 / (math.pi * self.aspect_ratio * self.span_efficiency) \
            + self.viscous_lift_drag_factor * self.cd0

    @property
    def transition_cl_max(self) -> float:
        cl = (self.transition_cl_max_override if self.transition_cl_max_override is not None
              else self.cl_max / 1.44)
        return min(cl, self.cl_max)

    @property
    def lift_slope(self) -> float:
        """dC_L/dalpha per radian (Helmbold's low-speed estimate unless given)."""
        if self.lift_slope_override is not None:
            return self.lift_slope_override
        ar = self.aspect_ratio
        return 2.0 * math.pi * ar / (2.0 + math.sqrt(ar**2 + 4.0))


class Airframe(Part):
    """Drag of the body not referred to a wing: equivalent flat-plate area f, D = q f."""

    drag_area: Area = Field(0.0, ge=0)


class Motor(Part):
    """DC motor + ESC. Give kv and resistance, or neither (then sized at the design point)."""

    efficiency: Fraction                       # at the rotor design point (used for sizing)
    #: motor voltage at the design point: a voltage, or "min_soc_bus" (the loaded bus voltage
    #: at the battery's minimum state of charge with the group at its design power)
    nominal_voltage: SizingVoltage
    no_load_current: Current = Field(ge=0)
    kv: float | None = Field(None, gt=0)       # speed constant, rad/s per volt
    resistance: Resistance | None = Field(None, gt=0)
    esc_efficiency: Fraction = 0.95
    #: continuous current rating per motor (A); default: the current at the design point
    continuous_current: Current | None = Field(None, gt=0)
    #: peak (short-time) current / continuous current
    peak_current_ratio: float = Field(1.5, ge=1)
    #: ESC output current rating per motor (A); default: none beyond the motor's own limits
    esc_max_current: Current | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _pair(self) -> Motor:
        if (self.kv is None) != (self.resistance is None):
            raise ValueError("give both kv and resistance, or neither (sized at design point)")
        if isinstance(self.nominal_voltage, float) and self.nominal_voltage <= 0:
            raise ValueError("nominal_voltage must be positive")
        return self


class RotorGroup(Part):
    """Identical rotors sharing one role (lift: vertical thrust; forward: thrust along path)."""

    name: str
    role: Literal["lift", "forward"]
    count: int = Field(ge=1)
    radius: Length = Field(gt=0)
    blades: int = Field(2, ge=1)
    #: blade geometry for the profile power (lift role): mean chord, or the solidity directly
    chord: Length | None = Field(None, gt=0)
    solidity_override: float | None = Field(None, gt=0, lt=1, alias="solidity")
    blade_cd0: float = Field(0.01, gt=0, lt=0.2)          # aerofoil profile drag coefficient
    induced_power_factor: float = Field(1.15, ge=1, le=2)  # kappa
    #: K in the profile power's advance-ratio factor (1 + K mu^2)
    profile_power_factor: float = Field(4.65, ge=3, le=6)
    #: lift role: the hover figure of merit expected (checked against the one the geometry
    #: gives); forward role: efficiency relative to the ideal actuator disc (used)
    figure_of_merit: Fraction | None = None
    #: fixed: rotor speed set by thrust (lift group: at the design thrust coefficient; forward
    #: group: blade-element thrust coefficient falling with advance ratio); variable: constant
    #: design speed, thrust set by blade pitch
    pitch: Literal["fixed", "variable"] = "fixed"
    design_tip_mach: float = Field(gt=0, lt=1)
    design_altitude: Length = 0.0
    design_speed: Speed = Field(0.0, ge=0)     # axial inflow at the design point
    design_thrust: Force | None = Field(None, gt=0)   # per rotor
    #: if design_thrust is not given: weight / (count - design_rotors_out) per rotor
    design_rotors_out: int = Field(0, ge=0)
    #: forward group with fixed pitch only (blade-element speed model, performance/propeller.py):
    #: blade lift coefficient at the design point, uniform along the blade (SUAVE's
    #: propeller_design input design_Cl, 0.7 for the Cora); it fixes the zero-thrust advance ratio
    design_blade_cl: float = Field(0.7, gt=0)
    #: blade lift coefficient at stall: thrust coefficient capped at C_T,d C_L,max / C_L,d
    blade_cl_max: float = Field(1.4, gt=0)
    #: forward group: drag of the unpowered (windmilling) propeller on its disc area, the most
    #: braking it can give (0: none)
    windmill_drag_coefficient: float = Field(0.0, ge=0, le=1.5)
    motor: Motor

    @property
    def disc_area(self) -> float:
        return math.pi * self.radius**2

    @property
    def solidity(self) -> float | None:
        """Blade area / disc area, B c / (pi R)."""
        if self.solidity_override is not None:
            return self.solidity_override
        if self.chord is None:
            return None
        return self.blades * self.chord / (math.pi * self.radius)

    @model_validator(mode="after")
    def _design(self) -> RotorGroup:
        if self.design_thrust is None and self.design_rotors_out >= self.count:
            raise ValueError("design_rotors_out must be less than count")
        if self.blade_cl_max <= self.design_blade_cl:
            raise ValueError("blade_cl_max must exceed design_blade_cl")
        if self.chord is not None and self.solidity_override is not None:
            raise ValueError("give chord or solidity, not both")
        if self.role == "lift" and self.solidity is None:
            raise ValueError("a lift group needs its blade chord (or solidity) for the rotor's "
                             "profile power")
        if self.role == "forward" and self.figure_of_merit is None:
            raise ValueError("a forward group needs figure_of_merit (its efficiency relative to "
                             "the ideal actuator disc)")
        if self.solidity is not None and self.solidity >= 1:
            raise ValueError(f"blade area exceeds the disc area (solidity {self.solidity:.3g})")
        return self


class Battery(Part):
    """Battery pack, in one of two forms.

    ``model = "cells"``: ``series`` x ``parallel`` cells of a cell file (``cell``: packaged name,
    path or inline table); the pack's voltages, energy, resistance, mass and current limit follow
    from the cell (:attr:`max_voltage` etc. are filled in). ``model = "datta"`` (SUAVE-era generic
    pack): energy (or mass x specific energy), voltages and resistance given for the pack.
    """

    #: pack quantities a ``model = "cells"`` pack derives from its cells (the file may not give
    #: them), and the inputs each follows from
    FROM_CELLS: ClassVar[dict[str, tuple[str, ...]]] = {
        "energy": ("cell.capacity", "cell.nominal_voltage", "series", "parallel"),
        "mass": ("cell.mass", "series", "parallel"),
        "specific_energy": ("cell.capacity", "cell.nominal_voltage", "cell.mass"),
        "max_voltage": ("cell.max_voltage", "series"),
        "nominal_voltage": ("cell.nominal_voltage", "series"),
        "resistance": ("cell.dc_resistance", "series", "parallel"),
    }

    model: Literal["datta", "cells"] = "datta"
    cell: Cell | None = None
    series: int | None = Field(None, ge=1)
    parallel: int | None = Field(None, ge=1)
    energy: Energy | None = Field(None, gt=0)
    mass: Mass | None = Field(None, gt=0)
    specific_energy: SpecificEnergy | None = Field(None, gt=0)
    max_voltage: Voltage | None = Field(None, gt=0)
    nominal_voltage: Voltage | None = Field(None, gt=0)  # capacity (Ah) = energy / this
    resistance: Resistance | None = Field(None, gt=0)    # pack resistance R0 (full charge)
    cutoff_voltage: Voltage | None = Field(None, gt=0)   # loaded voltage below: infeasible
    #: state of charge below this: infeasible (the battery's floor; the operator's reserve is
    #: the vehicle's [reserve])
    min_soc: float = Field(0.2, ge=0, lt=1,
                           validation_alias=AliasChoices("min_soc", "soc_reserve"))
    max_c_rate: float | None = Field(None, gt=0)         # current / capacity (1/h) limit
    initial_soc: float = Field(1.0, gt=0, le=1)

    @model_validator(mode="after")
    def _form(self) -> Battery:
        if self.model == "cells":
            self._from_cells()
        else:
            if self.cell is not None or self.series is not None or self.parallel is not None:
                raise ValueError("cell, series and parallel belong to model = \"cells\"")
            if self.energy is None:
                if self.mass is None or self.specific_energy is None:
                    raise ValueError("give energy, or mass and specific_energy")
                object.__setattr__(self, "energy", self.mass * self.specific_energy)
            missing = [f for f in ("max_voltage", "nominal_voltage", "resistance",
                                   "cutoff_voltage", "max_c_rate") if getattr(self, f) is None]
            if missing:
                raise ValueError(f"a generic (datta) pack needs {', '.join(missing)}")
        v_max, v_cut, v_nom = self.max_voltage, self.cutoff_voltage, self.nominal_voltage
        assert v_max is not None and v_cut is not None and v_nom is not None  # both forms set them
        if v_cut >= v_max:
            raise ValueError("cutoff_voltage must be below max_voltage")
        if v_nom > v_max:
            raise ValueError("nominal_voltage must not exceed max_voltage")
        if self.min_soc >= self.initial_soc:
            raise ValueError("min_soc must be below initial_soc (no usable energy)")
        return self

    def _from_cells(self) -> None:
        if self.cell is None or self.series is None or self.parallel is None:
            raise ValueError("model = \"cells\" needs cell, series and parallel")
        given = [f for f in self.FROM_CELLS if getattr(self, f) is not None]
        if given:
            raise ValueError(f"{given[0]} follows from the cells: remove it")
        c, ns, n_p = self.cell, self.series, self.parallel
        n = ns * n_p
        values: dict[str, float] = {
            "energy": n * c.energy, "mass": n * c.mass, "max_voltage": ns * c.max_voltage,
            "nominal_voltage": ns * c.nominal_voltage,
            "resistance": ns * c.dc_resistance / n_p,
        }
        values["specific_energy"] = values["energy"] / values["mass"]
        if self.cutoff_voltage is None:
            values["cutoff_voltage"] = ns * c.cutoff_voltage
        if self.max_c_rate is None:
            if c.max_continuous_current is None:
                raise ValueError("the cell file gives no max_continuous_current: state the "
                                 "pack's max_c_rate")
            values["max_c_rate"] = c.max_continuous_current / c.capacity_ah
        for k, v in values.items():
            object.__setattr__(self, k, v)

    @property
    def max_energy(self) -> float:
        """Pack energy at full charge (J)."""
        return filled(self.energy)

    @property
    def capacity_ah(self) -> float:
        """Nominal capacity (Ah): energy / nominal voltage."""
        return self.max_energy / 3600.0 / filled(self.nominal_voltage)

    @property
    def max_current(self) -> float:
        """Continuous current limit of the pack (A): max C-rate x capacity."""
        return filled(self.max_c_rate) * self.capacity_ah

    @property
    def resistance_model(self) -> str:
        """How the resistance varies with state of charge (see performance.battery)."""
        return self.cell.resistance_model if self.cell is not None else "datta"


class Loads(Part):
    avionics_power: Power = Field(0.0, ge=0)
    payload_power: Power = Field(0.0, ge=0)

    @property
    def total(self) -> float:
        return self.avionics_power + self.payload_power


class Limits(Part):
    #: motor voltage / bus voltage allowed: at most 1, an ESC cannot raise the bus voltage
    max_throttle: float = Field(1.0, gt=0, le=1)
    #: body pitch (nose up positive) the trim may use in transitions and rotor-borne flight
    min_pitch: Angle = Field(math.radians(-10.0), ge=-1.2, le=0)
    max_pitch: Angle = Field(math.radians(15.0), ge=0, le=1.2)


class Reserve(Part):
    """Energy reserve at the end of every mission: ``time`` of level flight at ``speed`` and
    ``altitude`` on top of the battery's minimum state of charge (0 s: no time reserve)."""

    time: Duration = Field(0.0, ge=0)
    speed: ReserveSpeed = BEST_ENDURANCE
    altitude: Length = Field(units.to_si("1500 ft", "length"), ge=0, le=10_000)
    #: winged vehicle: the slowest reserve speed as a multiple of its stall speed
    min_speed_ratio: float = Field(1.2, ge=1, le=3)

    @model_validator(mode="after")
    def _speed(self) -> Reserve:
        if isinstance(self.speed, float) and self.speed <= 0:
            raise ValueError("the reserve speed must be positive")
        return self


class Vehicle(Part):
    """A vehicle file: all quantities SI."""

    name: str
    description: str = ""
    mass: MassProperties
    wing: Wing | None = None
    airframe: Airframe = Airframe()
    rotors: list[RotorGroup] = Field(min_length=1)
    battery: Battery
    loads: Loads = Loads()
    limits: Limits = Limits()
    reserve: Reserve = Reserve()

    @model_validator(mode="after")
    def _groups(self) -> Vehicle:
        roles = [g.role for g in self.rotors]
        if roles.count("lift") != 1:
            raise ValueError("need exactly one rotor group with role 'lift'")
        if roles.count("forward") > 1:
            raise ValueError("at most one rotor group with role 'forward'")
        if self.wing is not None and roles.count("forward") == 0:
            raise ValueError("a vehicle with a wing needs a rotor group with role 'forward'")
        names = [g.name for g in self.rotors]
        if len(set(names)) != len(names):
            raise ValueError("rotor group names must be unique")
        return self

    @field_validator("battery")
    @classmethod
    def _pack_fits(cls, battery: Battery, info: ValidationInfo) -> Battery:
        """The pack is part of the empty mass (of take-off less payload without one)."""
        m, pack = info.data.get("mass"), battery.mass
        if m is None or pack is None:  # the mass failed validation, or a pack of no mass
            return battery
        room = m.empty if m.empty is not None else m.takeoff - (m.payload or 0.0)
        if pack > room * (1 + 1e-9):
            what = "empty mass" if m.empty is not None else "take-off mass less payload"
            raise ValueError(f"the pack ({pack:.4g} kg) is heavier than the vehicle's {what} "
                             f"({room:.4g} kg)")
        return battery

    @property
    def lift_group(self) -> RotorGroup:
        return next(g for g in self.rotors if g.role == "lift")

    @property
    def forward_group(self) -> RotorGroup | None:
        return next((g for g in self.rotors if g.role == "forward"), None)

    def group_index(self, group: RotorGroup) -> int:
        """Index of a group in the file's ``[[rotors]]`` list (for error messages)."""
        return next(k for k, r in enumerate(self.rotors) if r.name == group.name)

    @property
    def weight(self) -> float:
        """Takeoff weight (N) with standard gravity."""
        return self.mass.takeoff * G0

    def stall_speed(self, altitude_m: float, temperature_offset: float = 0.0) -> float | None:
        """Level-flight stall speed (m/s) at MTOW: sqrt(2 m g / (rho S C_L,max)), in ISA
        (+ ``temperature_offset`` K).

        None if the vehicle has no wing. Standard gravity 9.80665 m/s^2: the Cora gives
        84.27 mph at 1000 ft (the paper's 84.28 mph follows with g = 9.81).
        """
        if self.wing is None:
            return None
        rho = float(density(float(altitude_m), temperature_offset))
        return math.sqrt(2.0 * self.weight / (rho * self.wing.area * self.wing.cl_max))

    def design_thrust(self, group: RotorGroup) -> float:
        """Design thrust per rotor (N): given, or weight / (count - design_rotors_out)."""
        if group.design_thrust is not None:
            return group.design_thrust
        return self.weight / (group.count - group.design_rotors_out)

    def with_mass(self, takeoff_kg: float) -> Vehicle:
        """A copy flying at another takeoff mass; rotors and motors stay as designed."""
        rotors = [g.model_copy(update={"design_thrust": self.design_thrust(g)})
                  for g in self.rotors]
        mass = self.mass.model_copy(update={"takeoff": takeoff_kg, "empty": None})
        return self.model_copy(update={"mass": mass, "rotors": rotors})
