"""Scenario files: TOML validated by pydantic models, every default filled in.

``load_scenario(path)`` returns a :class:`Scenario` (all quantities SI) or raises
:class:`~uamsim.errors.InputError` naming the file, the field and the problem.
Quantities may be written in SI or with a unit string (``"1500 ft"``, ``"45 m/s"``).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, Literal

from pydantic import (
    Field,
    PrivateAttr,
    StrictBool,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from uamsim import algorithms, dotted, units
from uamsim.config import Section, dotted_location, error_message, to_toml, validation_error
from uamsim.errors import InputError
from uamsim.headings import check_layers
from uamsim.io import read_toml, write_text
from uamsim.resources import resolve
from uamsim.units import (
    Acceleration,
    Angle,
    AngularSpeed,
    Duration,
    Length,
    Speed,
    TemperatureDifference,
)
from uamsim.vertiports import read_vertiport_rows, resolve_vertiports

#: largest seed: seeds are stored in the sweep store's BIGINT (signed 64-bit) column
MAX_SEED = 2**63 - 1
#: largest airspace side and traffic length, m. The traffic model is planar (x, y on a flat
#: plane): 1000 km keeps it a city or regional airspace, where a flat plane is a fair model
#: (distances 500 km from the centre are off by about 0.1 %, (d/R)^2/6 with R = 6371 km).
MAX_EXTENT = 1_000_000.0
#: largest traffic speed, m/s: the speed of sound at sea level (ISA); the vehicles are subsonic
MAX_SPEED = 343.0


def _registered(kind: str, value: str) -> str:
    """``value`` if it names an installed traffic algorithm of ``kind``, else a ValueError
    (names come from the entry points' metadata: no traffic code is imported)."""
    names = algorithms.names(kind)
    if value not in names:
        raise ValueError(f"unknown {kind} {value!r} (known: {', '.join(names)})")
    return value


class Vertiport(Section):
    """A vertiport: where flights start and end (demand), and - with ``pads`` - a terminal the
    traffic models: pads, stands, arrival sequencing, holds (uamsim.traffic.terminal;
    docs/vertiports.md). Position as x/y in the local plane or as WGS 84 lat/lon (projected
    about ``airspace.origin``, uamsim.vertiports). Fields left unset (None) take the
    ``[traffic.terminal]`` defaults; a vertiport without ``pads`` has no terminal model."""

    name: str = Field(min_length=1)
    x: Length | None = None   # m east of the local plane's origin (or give lat/lon)
    y: Length | None = None   # m north
    lat: float | None = Field(None, ge=-90, le=90)     # deg, WGS 84
    lon: float | None = Field(None, ge=-180, le=180)   # deg, WGS 84
    weight: float = Field(1.0, gt=0)
    elevation: Length | None = None   # m above mean sea level of the pads; None: sea level
    # ---- the terminal model (on where pads is set)
    pads: int | None = Field(None, gt=0)      # FATO / touchdown and lift-off pads
    stands: int | None = Field(None, gt=0)    # parking stands; None: no limit
    turnaround: Duration | None = Field(None, ge=0)     # on the pad after touchdown
    landing_time: Duration | None = Field(None, ge=0)   # pad occupied by the final descent
    takeoff_time: Duration | None = Field(None, ge=0)   # pad occupied by a take-off
    stand_time: Duration | None = Field(None, gt=0)     # a landed aircraft's time on a stand
    arrival_procedure: Duration | None = Field(None, ge=0)    # arrival terminal procedure
    departure_procedure: Duration | None = Field(None, ge=0)  # departure terminal procedure
    # bearings [from, to], clockwise from true north (as on a chart); None: any direction
    approach_sector: list[Angle] | None = Field(None, min_length=2, max_length=2)
    departure_sector: list[Angle] | None = Field(None, min_length=2, max_length=2)
    max_arrivals_per_hour: float | None = Field(None, gt=0)    # interval metering of arrivals
    max_departures_per_hour: float | None = Field(None, gt=0)  # spacing of departures
    _where: tuple[str, str] | None = PrivateAttr(None)  # (file, row) if read from a file

    @model_validator(mode="after")
    def _terminal_needs_pads(self) -> Vertiport:
        if self.pads is None:
            given = [f for f in TERMINAL_FIELDS if getattr(self, f) is not None]
            if given:
                raise ValueError(f"{given[0]} is a terminal setting: it needs pads (the "
                                 "terminal model is on where pads is set)")
        if (self.x is None) != (self.y is None):
            raise ValueError("give both x and y (or lat and lon)")
        if (self.lat is None) != (self.lon is None):
            raise ValueError("give both lat and lon (or x and y)")
        if self.x is None and self.lat is None:
            raise ValueError("give the position: x and y, or lat and lon")
        return self


#: Vertiport fields of the terminal model (they need ``pads``)
TERMINAL_FIELDS = ("stands", "turnaround", "landing_time", "takeoff_time", "stand_time",
                   "arrival_procedure", "departure_procedure", "approach_sector",
                   "departure_sector", "max_arrivals_per_hour", "max_departures_per_hour")


class Route(Section):
    """A demand weight between two named vertiports (one direction)."""

    origin: str
    destination: str
    weight: float = Field(1.0, gt=0)


class Layer(Section):
    """An altitude layer of a layered airspace: flights whose heading is in [min, max) fly in it."""

    heading_min: Angle
    heading_max: Angle
    altitude: Length = Field(gt=0)  # the layer's cruise altitude (dilation), m AGL


class GeoOrigin(Section):
    """Where the local plane's (0, 0) is on Earth (WGS 84 degrees), and optionally the UTC
    instant of t = 0: needed to export x/y runs as latitude/longitude (uamsim.geodesy)."""

    lat: float = Field(ge=-90, le=90)
    lon: float = Field(ge=-180, le=180)
    # t = 0 as ISO 8601 (UTC unless it names an offset); None: a tracks import sets the first
    # sample's time, an export of a simulated run uses 2000-01-01T00:00:00Z
    time: str | None = None

    @field_validator("time")
    @classmethod
    def _instant(cls, value: str | None) -> str | None:
        from datetime import datetime

        if value is None:
            return None
        try:
            datetime.fromisoformat(value.replace("Z", "+00:00"))
        except ValueError:
            raise ValueError(f"cannot read {value!r} as an ISO 8601 time") from None
        return value


class Airspace(Section):
    width: Length = Field(50_000.0, gt=0, le=MAX_EXTENT)
    height: Length | None = Field(None, gt=0, le=MAX_EXTENT)
    structure: str = "free"
    layers: list[Layer] = Field([], validate_default=True)
    origin: GeoOrigin | None = None  # geographic position of (x, y) = (0, 0)

    @field_validator("structure")
    @classmethod
    def _known_structure(cls, value: str) -> str:
        return _registered("structure", value)

    @field_validator("layers")
    @classmethod
    def _layers_cover(cls, value: list[Layer], info: ValidationInfo) -> list[Layer]:
        structure = info.data.get("structure", "free")
        if structure == "layers" or (structure != "free" and value):
            check_layers(value)  # ValueError: the ranges must cover [0, 2 pi) once
        return value

    @model_validator(mode="after")
    def _square(self) -> Airspace:
        if self.height is None:
            self.height = self.width
        return self

    @property
    def extent(self) -> tuple[float, float]:
        """(width, height) in m: the height, when not given, is the width (a square)."""
        return self.width, self.width if self.height is None else self.height


class FlightRequest(Section):
    """One flight of a ``schedule`` demand: origin, destination and desired departure. The
    ends are x/y or the names of vertiports (``origin = "JFK"``: its position is filled in)."""

    origin_x: Length | None = None
    origin_y: Length | None = None
    destination_x: Length | None = None
    destination_y: Length | None = None
    origin: str | None = None        # a vertiport's name instead of origin_x/origin_y
    destination: str | None = None   # a vertiport's name instead of destination_x/_y
    departure: Duration = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _ends(self) -> FlightRequest:
        for end in ("origin", "destination"):
            xy = (getattr(self, f"{end}_x"), getattr(self, f"{end}_y"))
            if getattr(self, end) is None and None in xy:
                raise ValueError(f"give {end}_x and {end}_y, or {end} (a vertiport's name)")
        return self

    @property
    def ends(self) -> tuple[float, float, float, float]:
        """(origin_x, origin_y, destination_x, destination_y) in m, once the scenario's loading
        has placed the vertiports named (uamsim.vertiports)."""
        ox, oy = self.origin_x, self.origin_y
        dx, dy = self.destination_x, self.destination_y
        if ox is None or oy is None or dx is None or dy is None:
            raise ValueError("a flight's vertiport ends are not placed yet")
        return ox, oy, dx, dy


class TrackUnits(Section):
    """Units of the track table's columns (default: ADS-B's, as the traffic package keeps them)."""

    altitude: str = "ft"
    groundspeed: str = "kt"
    vertical_rate: str = "ft/min"

    @field_validator("altitude")
    @classmethod
    def _length_unit(cls, value: str) -> str:
        return _unit("length", value)

    @field_validator("groundspeed", "vertical_rate")
    @classmethod
    def _speed_unit(cls, value: str) -> str:
        return _unit("speed", value)


def _unit(dimension: str, value: str) -> str:
    if value not in units.UNITS[dimension]:
        raise ValueError(f"unknown {dimension} unit {value!r} (known: "
                         f"{', '.join(units.UNITS[dimension])})")
    return value


class Tracks(Section):
    """Observed flights (``demand.model = "tracks"``; uamsim.tracks, docs/tracks.md): a table
    file or a sample of the ``traffic`` package, cleaned, split into missions, resampled to
    traffic.dt. Each rule's threshold is a field here."""

    file: str | None = None          # Parquet, CSV or JSON table (relative to this file)
    sample: str | None = None        # a traffic package sample, e.g. "ambulances/rega_zh"
    altitude: str | None = None      # altitude column (default: altitude, else geoaltitude)
    units: TrackUnits = TrackUnits()
    max_gap: Duration = Field(60.0, gt=0)            # longer gaps split a flight
    max_speed: Speed = Field(150.0, gt=0)            # faster jumps are outliers
    max_vertical_speed: Speed = Field(40.0, gt=0)    # steeper altitude jumps are outliers
    stop_speed: Speed = Field(1.0, ge=0)             # at most this ground speed ...
    min_stop: Duration = Field(30.0, gt=0)           # ... for this long: on the ground
    min_duration: Duration = Field(30.0, ge=0)       # shorter missions are dropped

    @model_validator(mode="after")
    def _one_source(self) -> Tracks:
        if (self.file is None) == (self.sample is None):
            raise ValueError("give either file or sample")
        return self


class Demand(Section):
    """Where flights go. ``schedule`` flies exactly the listed flights (traffic.level ignored);
    ``tracks`` flies observed flights (no simulation; see Tracks)."""

    model: Literal["perimeter", "vertiports", "schedule", "tracks"] = "perimeter"
    min_distance: Length = Field(1000.0, ge=0)
    vertiports: list[Vertiport] = []
    vertiports_file: str | None = None   # CSV or TOML (uamsim.vertiports.read_vertiports)
    #: vertiports model: weighted origin -> destination pairs (else ends drawn independently)
    routes: list[Route] = []
    flights: list[FlightRequest] = []
    tracks: Tracks | None = None

    @model_validator(mode="after")
    def _ports(self, info: ValidationInfo) -> Demand:
        if self.vertiports_file and not self.vertiports:
            base = (info.context or {}).get("base")
            path = Path(self.vertiports_file)
            if base is not None and not path.is_absolute():
                path = Path(base) / path
            # not `self.vertiports = ...`: an assignment validates the model again, which
            # would read the file again (and for ever if it had no rows)
            self.__dict__["vertiports"] = _read_vertiports(path)
        if self.model == "vertiports" and len(self.vertiports) < 2:
            raise ValueError("the vertiports demand model needs at least two vertiports")
        if self.routes and self.model != "vertiports":
            raise ValueError("routes weight the vertiports demand model: set model = "
                             "\"vertiports\"")
        if self.model == "schedule" and not self.flights:
            raise ValueError("the schedule demand model needs a list of flights")
        if self.model == "tracks" and self.tracks is None:
            raise ValueError("the tracks demand model needs a [demand.tracks] section")
        return self


def _read_vertiports(path: Path) -> list[Vertiport]:
    """The vertiports of a CSV or TOML file, each validated (InputError naming its row)."""
    out = []
    for row, where in read_vertiport_rows(path):
        try:
            port = Vertiport.model_validate(row)
        except ValidationError as exc:
            err = exc.errors()[0]
            loc = dotted_location(tuple(err["loc"]))
            raise InputError(path, where if loc == "(top level)" else f"{where}: {loc}",
                             error_message(dict(err))) from None
        port._where = (str(path), where)
        out.append(port)
    if not out:
        raise InputError(path, None, "no vertiports in the file")
    return out


class Level(Section):
    """How many flights: a constant number in the system (the original) or a Poisson rate."""

    mode: Literal["density", "poisson"] = "density"
    n_agents: int = Field(50, gt=0)
    ramp_time: Duration = Field(1570.0, ge=0)  # ramp-up: about one agent per ramp_time / n_agents
    # "original": at most one agent per step, when strictly more than ramp_time / n_agents has
    # passed since the last one (the original simulator's rule); "schedule": the k-th agent at
    # the first step >= k ramp_time / n_agents. ramp_time = 0: all n_agents at t = 0 (both).
    ramp: Literal["original", "schedule"] = "original"
    departures_per_hour: float = Field(120.0, gt=0)
    warmup: Duration = Field(0.0, ge=0)  # poisson mode: flights desired before it are not valid


class Stop(Section):
    valid_flights: int | None = Field(100, gt=0)
    duration: Duration | None = Field(None, gt=0)
    max_time: Duration = Field(720_000.0, gt=0)  # safeguard: 200 simulated hours

    @model_validator(mode="after")
    def _some_rule(self) -> Stop:
        if self.valid_flights is None and self.duration is None:
            raise ValueError("give valid_flights or duration")
        return self


class MVPOptions(Section):
    """Options of MVP reactive avoidance (uamsim.traffic.avoidance.MVP), off in the original."""

    lookahead: Duration | None = Field(None, gt=0)  # ignore intruders whose CPA is later than this
    ignore_past_cpa: StrictBool = False  # ignore intruders whose closest approach is past
    head_on_threshold: Length = Field(10.0, gt=0)


class ORCAOptions(Section):
    """Settings of ORCA reactive avoidance (uamsim.traffic.orca; van den Berg et al. 2011)."""

    horizon: Duration = Field(250.0, gt=0)  # time horizon tau of the velocity obstacles
    max_neighbours: int = Field(10, gt=0)  # nearest neighbours (within sensing) considered
    radius_factor: float = Field(1.01, ge=1.0)  # combined radius = factor x min separation


class StrategicOptions(Section):
    """Strategic access (4D contracts; uamsim.traffic.planning.strategic): which preflight
    planner, the bounds of a plan, and whether reactive avoidance flies on top of it."""

    planner: str = "decoupled"  # decoupled | sipp | local (or an installed planner)
    max_ground_delay: Duration = Field(1800.0, ge=0)  # later departures are not tried: cancelled
    max_time_factor: float = Field(2.0, ge=1.0)  # lands <= max_ground_delay + factor x ideal
    reactive: StrictBool = False  # fly traffic.avoidance on top of the plan (else the plan exactly)

    @field_validator("planner")
    @classmethod
    def _known_planner(cls, value: str) -> str:
        return _registered("planner", value)


class TerminalOptions(Section):
    """The terminal model at vertiports with ``pads`` (uamsim.traffic.terminal): the geometry
    of sequencing and holding, and the defaults of the vertiports' terminal times. The times'
    defaults are the paper's Table 4 at its nominal values (uber_elevate profile): landing =
    transition + hover descent (37.5 s + 20 s), take-off = hover + transition climb
    (12 s + 30 s), the terminal procedures 51 s each; turnaround and stand time are ours."""

    radius: Length = Field(3000.0, gt=0)   # arrivals are sequenced when this close (freeze)
    hold_radius: Length | None = Field(None, gt=0)   # first ring of holding fixes (: radius)
    hold_speed: Speed | None = Field(None, gt=0)     # speed in the hold (: traffic.v_max)
    hold_turn_radius: Length | None = Field(None, gt=0)  # orbit radius (: a rate-one turn)
    turnaround: Duration = Field(60.0, ge=0)
    landing_time: Duration = Field(57.5, ge=0)
    takeoff_time: Duration = Field(42.0, ge=0)
    stand_time: Duration = Field(600.0, gt=0)
    arrival_procedure: Duration = Field(51.0, ge=0)
    departure_procedure: Duration = Field(51.0, ge=0)
    slot_tolerance: Duration = Field(30.0, ge=0)  # later than this past its slot: missed


class SIPPOptions(Section):
    """Options of the SIPP preflight planner (uamsim.traffic.planning.sipp)."""

    cell_size: Length | None = Field(None, gt=0)  # grid cell; default v_max * dt
    max_expansions: int = Field(20_000, gt=0)  # expanded search states per flight


class LocalOptions(Section):
    """Options of the local (velocity-obstacle) planner (uamsim.traffic.planning.local)."""

    lookahead: Duration = Field(60.0, gt=0)  # velocity-obstacle horizon


#: planner options that [traffic.strategic] held before each planner had its own table
_MOVED_PLANNER_OPTIONS = {"cell_size": "sipp", "max_expansions": "sipp", "lookahead": "local"}
#: kinds of algorithm whose options are a [traffic.NAME] table
_TRAFFIC_KINDS = ("access", "avoidance", "structure", "planner")
#: the built-in algorithms' option tables, typed fields of [traffic] (a plug-in's table is
#: kept in ``Traffic.algorithm_options``; its name never selects another [traffic] field)
ALGORITHM_SECTIONS = ("mvp", "orca", "strategic", "sipp", "local")


class Traffic(Section):
    dt: Duration = Field(10.0, gt=0)
    min_separation: Length = Field(500.0, gt=0, le=MAX_EXTENT)
    sensing_radius: Length = Field(5000.0, gt=0, le=MAX_EXTENT)
    v_max: Speed = Field(45.0, gt=0, le=MAX_SPEED)
    v_min: Speed = Field(0.0, ge=0, le=MAX_SPEED)
    goal_tolerance: Length = Field(1000.0, gt=0, le=MAX_EXTENT)
    nmac_distance: Length = Field(152.4, ge=0, le=MAX_EXTENT)
    access: str = "free"
    avoidance: str = "mvp"
    # "vehicle": every commanded velocity is one the scenario's vehicle can fly (its speed,
    # acceleration and turn limits, [vehicle.envelope]; docs/envelope_wind.md); "none": any
    # velocity within [v_min, v_max] at once (the original's point-mass traffic)
    envelope: Literal["none", "vehicle"] = "none"
    mvp: MVPOptions = MVPOptions()
    orca: ORCAOptions = ORCAOptions()
    strategic: StrategicOptions = StrategicOptions()
    sipp: SIPPOptions = SIPPOptions()
    local: LocalOptions = LocalOptions()
    level: Level = Level()
    stop: Stop = Stop()
    terminal: TerminalOptions = TerminalOptions()  # vertiports with pads (docs/vertiports.md)
    record_trajectories: StrictBool = True
    #: [traffic.NAME] tables of installed algorithms without a section here (plug-ins): kept as
    #: given, validated by the algorithm's own Options model when the traffic stage is checked
    algorithm_options: dict[str, dict[str, Any]] = {}

    @model_validator(mode="before")
    @classmethod
    def _sort_tables(cls, data: Any) -> Any:
        """Plug-in option tables into ``algorithm_options``; planner options written under
        [traffic.strategic] (their place before each planner had its own table) moved."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        strategic = data.get("strategic")
        if isinstance(strategic, dict) and set(strategic) & set(_MOVED_PLANNER_OPTIONS):
            strategic = dict(strategic)
            for key, table in _MOVED_PLANNER_OPTIONS.items():
                if key in strategic:
                    moved = dict(data.get(table) or {})
                    if key in moved:
                        raise ValueError(f"{key} is given in [traffic.strategic] and in "
                                         f"[traffic.{table}]: keep the one in [traffic.{table}]")
                    moved[key] = strategic.pop(key)
                    data[table] = moved
            data["strategic"] = strategic
        extra = [k for k, v in data.items() if k not in cls.model_fields and isinstance(v, dict)]
        if extra:
            known = {n for kind in _TRAFFIC_KINDS for n in algorithms.names(kind)}
            opts = dict(data.get("algorithm_options") or {})
            for key in extra:
                if key in known:
                    opts[key] = data.pop(key)
            data["algorithm_options"] = opts
        return data

    @model_serializer(mode="wrap")
    def _flat(self, handler: Any) -> Any:
        """Plug-in option tables written back as [traffic.NAME], as they were read."""
        out = handler(self)
        if isinstance(out, dict):
            out.update(out.pop("algorithm_options", None) or {})
        return out

    @field_validator("access", "avoidance")
    @classmethod
    def _known_algorithm(cls, value: str, info: ValidationInfo) -> str:
        assert info.field_name is not None  # None only for model validators, not field ones
        return _registered(info.field_name, value)

    @model_validator(mode="after")
    def _bounds(self) -> Traffic:
        if self.v_min > self.v_max:
            raise ValueError(f"v_min ({self.v_min} m/s) is greater than v_max ({self.v_max} m/s)")
        for name in ("duration", "max_time"):
            length = getattr(self.stop, name)
            if length is not None and self.dt > length:
                raise ValueError(f"dt ({self.dt:g} s) is longer than the run (stop.{name} = "
                                 f"{length:g} s): the run would be a single step")
        return self


class EnvelopeConfig(Section):
    """The vehicle's flight envelope as the traffic flies it (``traffic.envelope = "vehicle"``),
    derived from the vehicle file by uamsim.vehicles.envelope; any limit given here replaces
    the derived one (docs/envelope_wind.md)."""

    stall_margin: float = Field(1.2, ge=1.0, le=3.0)  # winged: min airspeed = margin x v_stall
    max_bank: Angle = Field(0.5235987755982988, gt=0, lt=1.3962634015954636)  # 30 deg (< 80)
    # where v_stall and the wind of the traffic are evaluated (a layered airspace: each
    # layer's altitude); the Table 4 cruise altitude, 1500 ft
    altitude: Length = Field(457.2, ge=0, le=10_000)
    min_airspeed: Speed | None = Field(None, ge=0, le=MAX_SPEED)
    max_airspeed: Speed | None = Field(None, gt=0, le=MAX_SPEED)
    max_acceleration: Acceleration | None = Field(None, gt=0)
    max_deceleration: Acceleration | None = Field(None, gt=0)
    max_turn_rate: AngularSpeed | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _speeds(self) -> EnvelopeConfig:
        lo, hi = self.min_airspeed, self.max_airspeed
        if lo is not None and hi is not None and lo >= hi:
            raise ValueError(f"min_airspeed ({lo:g} m/s) must be below max_airspeed "
                             f"({hi:g} m/s)")
        return self


class WindLevel(Section):
    """The wind at one altitude of a wind table (linear in between, constant beyond)."""

    altitude: Length = Field(ge=0, le=10_000)
    speed: Speed = Field(ge=0, le=MAX_SPEED)
    direction: Angle  # where it blows from, clockwise from north (meteorological)


class Wind(Section):
    """Steady wind (uamsim.weather; docs/envelope_wind.md). One source: ``speed`` and
    ``direction`` (the same at every altitude, or a power law in altitude with
    ``shear_exponent``), ``levels`` (a table by altitude), or ``file`` (a gridded field)."""

    speed: Speed = Field(0.0, ge=0, le=MAX_SPEED)
    direction: Angle = 0.0  # where it blows from, clockwise from north: "270 deg" = westerly
    shear_exponent: float | None = Field(None, ge=0, le=1)  # W(h) = speed (h / h_ref)^alpha
    reference_altitude: Length = Field(10.0, gt=0)  # h_ref: the height ``speed`` is measured at
    levels: list[WindLevel] = []
    file: str | None = None  # CSV or Parquet: x, y, [altitude,] u, v (relative to this file)

    @model_validator(mode="after")
    def _one_source(self) -> Wind:
        sources = [name for name, used in (("speed", self.speed > 0), ("levels", self.levels),
                                           ("file", self.file is not None)) if used]
        if len(sources) > 1:
            raise ValueError(f"give one of speed, levels or file, not {' and '.join(sources)}")
        if self.shear_exponent is not None and sources != ["speed"]:
            raise ValueError("shear_exponent scales a wind speed: give speed with it")
        alts = [lv.altitude for lv in self.levels]
        if any(b <= a for a, b in zip(alts, alts[1:], strict=False)):
            raise ValueError("levels must be in increasing altitude, each altitude once")
        return self


class Weather(Section):
    """The air the missions fly in: temperature (ISA + dT) and wind (docs/envelope_wind.md)."""

    temperature_offset: TemperatureDifference = Field(0.0, ge=-80.0, le=60.0)  # dT, K
    wind: Wind = Wind()


class DilationConfig(Section):
    """Settings of the dilation stage (owned by uamsim.dilation; see docs/dilation.md).

    ``overrides``: profile fields to change without editing the profile file - top-level
    fields (``stall_speed_altitude = "1000 ft"``) or a segment kind's fields
    (``departure_terminal = { duration = { delta = "0 s" } }``).
    """

    profile: str = "uber_elevate"                 # packaged name or path (relative to this file)
    # profile: the paper's (the trajectory is the cruise, the profile's terminal procedures at
    # both ends); observed: fly the observed altitude and speed history (tracks runs only)
    mode: Literal["profile", "observed"] = "profile"
    seed: int | None = Field(None, ge=0, le=MAX_SEED)  # None: the scenario's seed
    randomize: StrictBool = True                  # False: every quantity at its mu (no draws)
    merge_tolerance: Speed = Field(1e-3, gt=0)    # m/s; cruise compression velocity tolerance
    overrides: dict[str, Any] = {}


class VehicleConfig(Section):
    """The vehicle flown by the performance stage: a packaged name or a TOML path (relative
    paths are relative to the scenario file).

    ``overrides``: vehicle-file values to change without editing the file, by dotted path
    (``"battery.cell.dc_resistance" = "30 mohm"``, rotor groups by name:
    ``"rotors.propeller.motor.nominal_voltage" = "425 V"``); kept as nested tables, checked
    against the vehicle by uamsim.vehicles.overrides when the vehicle is loaded.
    """

    file: str = "lift_cruise_cora"
    overrides: dict[str, Any] = {}
    envelope: EnvelopeConfig = EnvelopeConfig()

    @field_validator("overrides")
    @classmethod
    def _nested(cls, value: dict[str, Any]) -> dict[str, Any]:
        return dotted.canonical(value)  # ValueError names the malformed path


class EvaluationConfig(Section):
    """Settings of the performance stage (owned by uamsim.performance).

    points_per_segment: evaluation points per segment, evenly spaced in time, both ends
    included (the time grid). continue_after_failure: if true, every segment is still flown
    after a mission's first failure (battery state carried on, for plots); if false, segments
    after the first failed one are not flown (reason ``not_flown``, no timeseries rows).
    chunk_missions: missions evaluated together in one vectorized batch (memory bound only;
    results do not depend on it).
    """

    points_per_segment: int = Field(9, ge=3, le=1000)
    continue_after_failure: StrictBool = True
    chunk_missions: int = Field(2000, ge=1)


class ReportConfig(Section):
    """Settings of the report stage (owned by uamsim.report; see docs/report.md)."""

    # imperial: the paper's ft, mph, ft/min with ranges in km; metric: m, km/h, m/s, km
    units: Literal["imperial", "metric"] = "imperial"
    distance: Literal["km", "mi"] = "km"  # unit of mission range and map axes
    dpi: int = Field(150, ge=50, le=600)  # PNG resolution
    replay: StrictBool = True  # write replay.html
    replay_max_samples: int = Field(1_500_000, ge=1000)  # cap on embedded trajectory samples
    profile_points: int = Field(240, ge=10, le=5000)  # per mission, for the HTML profile plots


class Scenario(Section):
    name: str = "scenario"
    seed: int = Field(0, ge=0, le=MAX_SEED)
    airspace: Airspace = Airspace()
    demand: Demand = Demand()
    traffic: Traffic = Traffic()
    dilation: DilationConfig = DilationConfig()
    vehicle: VehicleConfig = VehicleConfig()
    weather: Weather = Weather()
    evaluation: EvaluationConfig = EvaluationConfig()
    report: ReportConfig = ReportConfig()
    _source: str | None = PrivateAttr(None)  # path the scenario was read from

    def to_toml(self) -> str:
        """The resolved scenario (every default filled in) as TOML."""
        return to_toml(self.model_dump(mode="json"))

    def write(self, path: Path) -> None:
        write_text(self.to_toml(), path)

    @property
    def source(self) -> str | None:
        return self._source

    @property
    def base_dir(self) -> Path | None:
        """Folder of the scenario file: relative paths in it are relative to this."""
        return Path(self._source).parent if self._source else None


def scenario_hash(sc: Scenario | str) -> str:
    """The id of a resolved scenario: a hash of its TOML (a scenario or that TOML)."""
    text = sc if isinstance(sc, str) else sc.to_toml()
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def scenario_from_dict(data: dict[str, Any], *, source: Path | None = None) -> Scenario:
    """Validate a scenario given as a dict (as parsed from TOML)."""
    base = source.parent if source is not None else None
    try:
        sc = Scenario.model_validate(data, context={"base": base, "source": source})
    except ValidationError as exc:
        raise validation_error(source or "<scenario>", exc) from None
    sc._source = str(source) if source is not None else None
    resolve_vertiports(sc, source or "<scenario>")  # positions, names (InputError)
    if base is not None:
        _absolute_paths(sc, base)
    return sc


def _absolute_paths(sc: Scenario, base: Path) -> None:
    """Make file paths relative to the scenario file absolute, so the resolved scenario written
    into a run directory still finds them (packaged names are left as they are)."""
    for section, name in (("vehicle", "file"), ("dilation", "profile"),
                          ("demand", "vertiports_file"), ("demand.tracks", "file"),
                          ("weather.wind", "file")):
        obj = sc
        for part in section.split("."):
            obj = getattr(obj, part) if obj is not None else None
        if obj is None:
            continue
        value = getattr(obj, name)
        if value and not Path(value).is_absolute() and (base / value).is_file():
            setattr(obj, name, str((base / value).resolve()))


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load a scenario by path or packaged name (``None`` means the packaged ``paper``)."""
    file = resolve("scenarios", path if path is not None else "paper", file=path)
    return scenario_from_dict(read_toml(file), source=file)
