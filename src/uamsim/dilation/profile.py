"""Mission profile specifications (the paper's Table 4 as data): models, loader, resolution.

A profile file lists the mission's segments in flight order (``[[segment]]`` tables, exactly one
``cruise``). Every speed, vertical speed and hold duration is a *randomized quantity*: a plain
value (fixed), or ``{ mu = ..., delta = ... }``, drawn per mission uniformly from
``[mu - delta, mu + delta]``. Horizontal speeds may be written relative to the vehicle's stall
speed (``"1.2 v_stall"``, delta e.g. ``"0.1 v_stall"``); they are resolved once the vehicle is
known (:func:`resolve_profile`). Altitudes are fixed, as in the paper. See docs/dilation.md.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    field_validator,
    model_validator,
)

from uamsim import units
from uamsim.config import validation_error
from uamsim.errors import InputError
from uamsim.io import read_toml
from uamsim.resources import resolve
from uamsim.schemas import SEGMENT_KINDS

#: altitude direction of each segment kind: +1 climbs, -1 descends, 0 level
DIRECTION: dict[str, int] = {
    "hover_climb": 1, "transition_climb": 1, "accel_climb": 1,
    "departure_terminal": 0, "cruise": 0, "arrival_terminal": 0,
    "decel_descent": -1, "transition_descent": -1, "hover_descent": -1,
}
CONTINUE = "continue"
#: the randomized fields of a segment, in draw order (fixes each field's random stream)
FIELDS = ("vs_start", "vs_end", "speed_start", "speed_end", "duration")

#: physical bounds of a profile's numbers (every one must also be finite)
MAX_ALTITUDE = 20_000.0  # m AGL: above any rotorcraft's or eVTOL's ceiling
MAX_SPEED = 343.0        # m/s, horizontal or vertical: the speed of sound at sea level (ISA)
MAX_STALL_FACTOR = 10.0  # "k v_stall": a larger multiple is above MAX_SPEED for any wing
MAX_HOLD = 86_400.0      # s: a hold longer than a day is a typo
_BOUND = {"speed": MAX_SPEED, "time": MAX_HOLD, "length": MAX_ALTITUDE}
_UNIT = {"speed": "m/s", "time": "s", "length": "m"}

_STALL = re.compile(
    r"^\s*(?:([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?:\*|x|×)?\s*)?v_stall\s*$")


@dataclass(frozen=True)
class Quantity:
    """A value in SI, or a multiple of the stall speed (``per_stall``)."""

    value: float
    per_stall: StrictBool = False

    def si(self, v_stall: float | None) -> float:
        return self.value * v_stall if self.per_stall else self.value  # type: ignore[operator]

    def __str__(self) -> str:
        return f"{self.value:g} v_stall" if self.per_stall else f"{self.value:g}"


@dataclass(frozen=True)
class Random:
    """A randomized quantity: drawn uniformly from [mu - delta, mu + delta] per mission."""

    mu: Quantity
    delta: Quantity


def _quantity(value: Any, dimension: str) -> Quantity:
    if dimension == "speed" and isinstance(value, str):
        m = _STALL.match(value)
        if m:
            factor = float(m.group(1)) if m.group(1) else 1.0
            if not math.isfinite(factor) or abs(factor) > MAX_STALL_FACTOR:
                raise ValueError(f"{value!r}: a multiple of v_stall must be finite and at most "
                                 f"{MAX_STALL_FACTOR:g}")
            return Quantity(factor, per_stall=True)
    return Quantity(bounded(units.to_si(value, dimension), dimension, value))


def bounded(x: float, dimension: str, written: Any = None) -> float:
    """``x`` (SI) if finite and within the physical bound of its dimension, else ValueError."""
    shown = written if written is not None else x
    if not math.isfinite(x):
        raise ValueError(f"must be a finite number (got {shown!r})")
    limit = _BOUND[dimension]
    if abs(x) > limit:
        raise ValueError(f"{shown!r} is beyond the physical bound of {limit:g} "
                         f"{_UNIT[dimension]}")
    return x


def _random(value: Any, dimension: str, *, allow_continue: bool = False) -> Random | str | None:
    if value is None:
        return None
    if isinstance(value, str) and value.strip() == CONTINUE:
        if not allow_continue:
            raise ValueError(f"{CONTINUE!r} is not allowed here")
        return CONTINUE
    if isinstance(value, dict):
        unknown = set(value) - {"mu", "delta"}
        if unknown:
            raise ValueError(f"unknown key(s) {', '.join(sorted(unknown))} (write mu and delta)")
        if "mu" not in value:
            raise ValueError("a randomized quantity needs mu")
        mu = _quantity(value["mu"], dimension)
        delta = _quantity(value.get("delta", 0.0), dimension)
    else:
        mu, delta = _quantity(value, dimension), Quantity(0.0, False)
    if mu.value < 0:
        raise ValueError(f"must not be negative (got {mu})")
    if delta.value < 0:
        raise ValueError(f"delta must not be negative (got {delta})")
    if mu.per_stall == delta.per_stall and delta.value > mu.value:
        raise ValueError(f"delta ({delta}) is larger than mu ({mu}): a draw could be negative")
    return Random(mu, delta)


def _altitude(value: Any) -> float:
    alt = bounded(units.to_si(value, "length"), "length", value)
    if alt < 0:
        raise ValueError(f"an altitude above ground must not be negative (got {value!r})")
    return alt


class Segment(BaseModel):
    """One ``[[segment]]`` table of a profile file (values as written, parsed to SI)."""

    model_config = ConfigDict(extra="forbid", arbitrary_types_allowed=True)

    kind: str
    alt_end: float | None = None          # m AGL; fixed (not randomized)
    vertical_speed: Any = None            # magnitude, constant over the segment (vs_start = vs_end)
    vs_start: Any = None                  # magnitude at the start ("continue": previous vs_end)
    vs_end: Any = None                    # magnitude at the end
    #: the first segment's start speed (default 0); on a later segment a jump from the previous
    #: speed_end (kinematically impossible; for profiles read from other tools' inputs, whose
    #: segments start at their own speed, e.g. sarkar2021_code)
    speed_start: Any = None
    speed_end: Any = None                 # horizontal speed at the end ("continue": constant)
    #: horizontal acceleration (m/s^2, fixed) instead of speed_end: speed_end = speed_start +
    #: acceleration x the segment's duration
    acceleration: float | None = None
    duration: Any = None                  # level segments only: how long the hold lasts
    altitude: float | None = None         # cruise only: cruise altitude AGL
    speed: Any = None                     # cruise only: the table's nominal cruise speed (notes)

    @field_validator("kind")
    @classmethod
    def _kind(cls, value: str) -> str:
        if value not in SEGMENT_KINDS:
            raise ValueError(f"unknown segment kind {value!r} (known: {', '.join(SEGMENT_KINDS)})")
        return value

    @field_validator("alt_end", "altitude", mode="before")
    @classmethod
    def _length(cls, value: Any) -> float | None:  # the sign is checked with the sequence
        return None if value is None else bounded(units.to_si(value, "length"), "length", value)

    @field_validator("vertical_speed", "vs_start", mode="before")
    @classmethod
    def _vs_continue(cls, value: Any) -> Random | str | None:
        return _random(value, "speed", allow_continue=True)

    @field_validator("vs_end", mode="before")
    @classmethod
    def _vs(cls, value: Any) -> Random | str | None:
        return _random(value, "speed")

    @field_validator("speed_end", mode="before")
    @classmethod
    def _speed_end(cls, value: Any) -> Random | str | None:
        return _random(value, "speed", allow_continue=True)

    @field_validator("speed_start", "speed", mode="before")
    @classmethod
    def _speed(cls, value: Any) -> Random | str | None:
        return _random(value, "speed")

    @field_validator("acceleration", mode="before")
    @classmethod
    def _acceleration(cls, value: Any) -> float | None:
        return None if value is None else units.to_si(value, "acceleration")

    @field_validator("duration", mode="before")
    @classmethod
    def _duration(cls, value: Any) -> Random | str | None:
        return _random(value, "time")

    @model_validator(mode="after")
    def _fields(self) -> Segment:
        if self.vertical_speed is not None:
            if self.vs_start is not None or self.vs_end is not None:
                raise ValueError("give either vertical_speed or vs_start/vs_end, not both")
            # one draw for the whole segment: vs_end takes this segment's vs_start
            self.vs_start, self.vs_end = self.vertical_speed, CONTINUE
        if self.kind == "cruise":
            extra = [f for f in ("alt_end", "vertical_speed", "speed_start", "speed_end",
                                 "duration", "acceleration") if getattr(self, f) is not None]
            if extra:
                raise ValueError(f"the cruise takes only altitude and speed (not {extra[0]})")
            if self.altitude is None or self.altitude <= 0:
                raise ValueError("the cruise needs a positive altitude")
            return self
        if self.altitude is not None or self.speed is not None:
            raise ValueError("altitude and speed belong to the cruise segment (use alt_end, "
                             "speed_end)")
        if self.acceleration is not None and self.speed_end is not None:
            raise ValueError("give speed_end or acceleration, not both")
        if self.speed_end is None and self.acceleration is None:
            raise ValueError("speed_end is required (or an acceleration)")
        if self.vs_start is None or self.vs_end is None:
            raise ValueError("give vertical_speed, or vs_start and vs_end")
        if DIRECTION[self.kind] == 0 and self.duration is None:
            raise ValueError(f"a {self.kind} is a level hold: give its duration")
        if DIRECTION[self.kind] != 0 and self.duration is not None:
            raise ValueError("duration of a climb or descent follows from its altitude change "
                             "and vertical speeds: remove it")
        return self


class Profile(BaseModel):
    """A mission profile file: segments in flight order around exactly one cruise."""

    model_config = ConfigDict(extra="forbid")

    name: str = "profile"
    description: str = ""
    start_altitude: float = 0.0          # m AGL at the start of the first segment
    stall_speed_altitude: float = Field(default=units.to_si("300 ft", "length"))
    reference_speed: float | None = None  # m/s, replaces v_stall for a wingless vehicle
    segment: list[Segment]
    _source: str = "<profile>"

    @field_validator("start_altitude", "stall_speed_altitude", mode="before")
    @classmethod
    def _length(cls, value: Any) -> float:
        return _altitude(value)

    @field_validator("reference_speed", mode="before")
    @classmethod
    def _ref(cls, value: Any) -> float | None:
        if value is None:
            return None
        v = bounded(units.to_si(value, "speed"), "speed", value)
        if v <= 0:
            raise ValueError("must be positive")
        return v

    @property
    def source(self) -> str:
        return self._source

    @property
    def cruise_index(self) -> int:
        return next(i for i, s in enumerate(self.segment) if s.kind == "cruise")

    @property
    def cruise_altitude(self) -> float:
        altitude = self.segment[self.cruise_index].altitude
        if altitude is None:  # the segment's validator requires one of a cruise
            raise ValueError("the cruise segment has no altitude")
        return float(altitude)

    @property
    def uses_stall_speed(self) -> bool:
        return any(isinstance(r, Random) and (r.mu.per_stall or r.delta.per_stall)
                   for s in self.segment
                   for r in (getattr(s, f) for f in (*FIELDS, "speed")))

    def check_structure(self) -> None:
        """Sequence rules: one cruise, continuity keywords, altitude directions."""
        src = self._source
        cruises = [i for i, s in enumerate(self.segment) if s.kind == "cruise"]
        if len(cruises) != 1:
            raise InputError(src, "segment", f"needs exactly one cruise segment "
                             f"(found {len(cruises)})")
        ci = cruises[0]
        if ci == 0 or ci == len(self.segment) - 1:
            raise InputError(src, f"segment[{ci}]", "the cruise needs a segment before and "
                             "after it (departure ends, arrival starts at the trajectory)")
        alt = self.start_altitude
        for i, s in enumerate(self.segment):
            field = f"segment[{i}]"
            if s.kind == "cruise":
                alt = s.altitude  # type: ignore[assignment]
                continue
            if i == 0 and CONTINUE in (s.vs_start, s.speed_end):
                raise InputError(src, field, f"the first segment cannot {CONTINUE!r}")
            if i == ci - 1 and s.acceleration is not None:
                raise InputError(src, f"{field}.acceleration", "the segment before the cruise "
                                 "ends at the trajectory's speed: give a nominal speed_end")
            if i == ci + 1 and s.vs_start == CONTINUE:
                raise InputError(src, f"{field}.vs_start", "cannot continue the cruise's "
                                 "vertical speed (it is 0)")
            if i == ci - 1 and s.speed_end == CONTINUE:
                raise InputError(src, f"{field}.speed_end", "the segment before the cruise ends "
                                 "at the trajectory's speed: give a nominal speed_end")
            end = s.alt_end
            if i == ci - 1:  # ends at the cruise altitude
                cruise_alt = self.segment[ci].altitude
                if end is not None and not math.isclose(end, cruise_alt, abs_tol=1e-6):  # type: ignore[arg-type]
                    raise InputError(src, f"{field}.alt_end", "the segment before the cruise "
                                     f"ends at the cruise altitude ({cruise_alt:g} m), not "
                                     f"{end:g} m; set the cruise's altitude instead")
                end = cruise_alt
            direction = DIRECTION[s.kind]
            if end is None:
                if direction != 0:
                    raise InputError(src, f"{field}.alt_end", f"a {s.kind} needs alt_end")
                end = alt
            if direction > 0 and end < alt - 1e-9:
                raise InputError(src, f"{field}.alt_end", f"a {s.kind} must end at or above "
                                 f"its start altitude ({end:g} m < {alt:g} m)")
            if direction < 0 and end > alt + 1e-9:
                raise InputError(src, f"{field}.alt_end", f"a {s.kind} must end at or below "
                                 f"its start altitude ({end:g} m > {alt:g} m)")
            if direction == 0 and not math.isclose(end, alt, abs_tol=1e-6):
                raise InputError(src, f"{field}.alt_end", f"a {s.kind} is level: it must end "
                                 f"at its start altitude ({alt:g} m)")
            if end < 0:
                raise InputError(src, f"{field}.alt_end", f"ends below ground ({end:g} m AGL)")
            s.alt_end = end
            alt = end


def _merge(data: dict[str, Any], overrides: dict[str, Any],
           where: object = "dilation.overrides") -> dict[str, Any]:
    """Apply scenario overrides: top-level fields, or ``{segment_kind: {field: value}}``.

    A segment override applies to every segment of that kind. A ``{mu/delta}`` table updates
    the keys it names (so ``{delta = 0}`` keeps mu); a plain value replaces the quantity.
    """
    out = copy.deepcopy(data)
    segments = out.get("segment", [])
    for key, value in overrides.items():
        if key in SEGMENT_KINDS:
            hits = [s for s in segments if isinstance(s, dict) and s.get("kind") == key]
            if not hits:
                raise InputError(where, key, "the profile has no such segment")
            if not isinstance(value, dict):
                raise InputError(where, key, "expected a table of fields")
            for seg in hits:
                for field, new in value.items():
                    old = seg.get(field)
                    if isinstance(new, dict) and isinstance(old, dict):
                        seg[field] = {**old, **new}
                    elif isinstance(new, dict) and old is not None and set(new) <= {"delta"}:
                        seg[field] = {"mu": old, **new}
                    else:
                        seg[field] = new
        elif key in Profile.model_fields and key != "segment":
            out[key] = value
        else:
            known = [f for f in Profile.model_fields if f != "segment"] + list(SEGMENT_KINDS)
            raise InputError(where, key, f"not a profile field or segment kind (known: "
                             f"{', '.join(known)})")
    return out


def profile_from_dict(data: dict[str, Any], source: object = "<profile>",
                      overrides: dict[str, Any] | None = None,
                      overrides_source: object = "dilation.overrides") -> Profile:
    """Validate a profile given as a dict (as parsed from TOML), after applying overrides.

    The profile is validated alone first, so an error is blamed on the file that holds the
    bad value: the profile file, or the overrides (named by segment kind and field).
    """
    prof = _validated(data, source)
    if not overrides:
        return prof
    merged = _merge(data, overrides, overrides_source)
    try:
        return _validated(merged, overrides_source)
    except InputError as exc:
        raise InputError(overrides_source, _override_field(exc.field, merged),
                         exc.problem) from None


def _validated(data: dict[str, Any], source: object) -> Profile:
    try:
        prof = Profile.model_validate(data)
    except ValidationError as exc:
        raise validation_error(source, exc) from None
    except ValueError as exc:  # from a unit parser outside pydantic's wrapping
        raise InputError(source, None, str(exc)) from None
    prof._source = str(source)
    prof.check_structure()
    return prof


def _override_field(field: str | None, merged: dict[str, Any]) -> str | None:
    """``segment[3].duration`` as the override writes it: ``departure_terminal.duration``."""
    m = re.match(r"^segment\[(\d+)\](.*)$", field or "")
    segments = merged.get("segment", [])
    if m is None or int(m.group(1)) >= len(segments):
        return field
    kind = segments[int(m.group(1))].get("kind", f"segment[{m.group(1)}]")
    return f"{kind}{m.group(2)}"


def load_profile(name_or_path: str | Path, overrides: dict[str, Any] | None = None, *,
                 base: Path | None = None, file: object = None, field: str | None = None,
                 overrides_source: object = "dilation.overrides") -> Profile:
    """Load a packaged profile (``"uber_elevate"``) or a profile file; bad input -> InputError.

    ``overrides`` change fields after reading (see :func:`_merge`); ``base`` is the folder a
    relative path is taken from; ``file``/``field`` say where the name was written.
    """
    path = resolve("profiles", name_or_path, base=base, file=file or name_or_path, field=field)
    return profile_from_dict(read_toml(path), path, overrides, overrides_source)


# ---------------------------------------------------------------- resolution (vehicle known)
@dataclass(frozen=True)
class ResolvedProfile:
    """A profile with every quantity in SI (v_stall applied), as arrays over segments.

    ``mu[f]``, ``delta[f]`` for each field f of :data:`FIELDS` have shape (n_segments,);
    ``cont[f]`` marks "continue" (take the previous segment's value), NaN mu marks "absent".
    """

    kinds: tuple[str, ...]
    alt_end: np.ndarray          # m; NaN for the cruise and the segment before it
    mu: dict[str, np.ndarray]
    delta: dict[str, np.ndarray]
    cont: dict[str, np.ndarray]
    cruise_index: int
    cruise_altitude: float
    cruise_speed: float          # m/s; the table's nominal cruise speed (NaN if not given)
    start_altitude: float
    stall_speed: float | None    # m/s used for "v_stall" (None if the profile does not need it)
    source: str
    stall_speed_source: str = ""  # "vehicle", "given", "reference_speed" or "" (none)
    acceleration: np.ndarray | None = None  # m/s^2 per segment, NaN where speed_end is given

    @property
    def n(self) -> int:
        return len(self.kinds)


def stall_speed_of(vehicle_or_stall_speed: Any, profile: Profile) -> float | None:
    """The speed used for ``v_stall``: a float, or ``vehicle.stall_speed(altitude)``.

    The stall speed is evaluated at ``profile.stall_speed_altitude`` (default 300 ft, the
    terminal-procedure altitude where 1.2 v_stall is flown). A wingless vehicle (None) falls
    back to ``profile.reference_speed``; without one, a profile using v_stall is an error.
    """
    return _stall_speed(vehicle_or_stall_speed, profile)[0]


def _stall_speed(vehicle_or_stall_speed: Any, profile: Profile) -> tuple[float | None, str]:
    """(speed, where it came from: "given", "vehicle", "reference_speed" or "")."""
    if vehicle_or_stall_speed is None or isinstance(vehicle_or_stall_speed, int | float):
        v, origin = vehicle_or_stall_speed, "given"
    else:
        v, origin = vehicle_or_stall_speed.stall_speed(profile.stall_speed_altitude), "vehicle"
    if v is not None and (not math.isfinite(v) or v <= 0):
        raise InputError(profile.source, "v_stall", f"stall speed must be positive (got {v})")
    if v is None:
        if profile.reference_speed is None and profile.uses_stall_speed:
            raise InputError(profile.source, "reference_speed", "the vehicle has no stall speed "
                             "(no wing) and the profile writes speeds in v_stall: set "
                             "reference_speed")
        v = profile.reference_speed
        origin = "reference_speed" if v is not None else ""
    return (None if v is None else float(v)), origin


def resolve_profile(profile: Profile, vehicle_or_stall_speed: Any) -> ResolvedProfile:
    """Resolve v_stall-relative speeds to m/s and lay the profile out as arrays."""
    vs, origin = _stall_speed(vehicle_or_stall_speed, profile)
    n = len(profile.segment)
    mu = {f: np.full(n, np.nan) for f in FIELDS}
    delta = {f: np.zeros(n) for f in FIELDS}
    cont = {f: np.zeros(n, dtype=bool) for f in FIELDS}
    for i, seg in enumerate(profile.segment):
        for f in FIELDS:
            r = getattr(seg, f)
            if r == CONTINUE:
                cont[f][i] = True
            elif isinstance(r, Random):
                m, d = r.mu.si(vs), r.delta.si(vs)
                if d > m:
                    raise InputError(profile.source, f"segment[{i}].{f}", f"delta ({d:.4g}) is "
                                     f"larger than mu ({m:.4g}) once v_stall = {vs:.4g} m/s is "
                                     "applied: a draw could be negative")
                mu[f][i], delta[f][i] = m, d
    ci = profile.cruise_index
    alt_end = np.array([np.nan if s.alt_end is None else s.alt_end for s in profile.segment])
    alt_end[ci - 1] = np.nan  # the cruise altitude of each flight
    spd = profile.segment[ci].speed
    return ResolvedProfile(
        kinds=tuple(s.kind for s in profile.segment), alt_end=alt_end, mu=mu, delta=delta,
        cont=cont, cruise_index=ci, cruise_altitude=profile.cruise_altitude,
        cruise_speed=spd.mu.si(vs) if isinstance(spd, Random) else math.nan,
        start_altitude=profile.start_altitude, stall_speed=vs, source=profile.source,
        stall_speed_source=origin,
        acceleration=np.array([np.nan if s.acceleration is None else s.acceleration
                               for s in profile.segment]))
