"""Vertiports as data: reading vertiport files, placing vertiports on the local plane, and the
checks that tie them to the rest of a scenario.

A vertiport (``uamsim.scenario.Vertiport``; docs/vertiports.md) is written in the scenario
(``[[demand.vertiports]]``) or in a file named by ``demand.vertiports_file``:

- CSV: one row per vertiport, a header of field names (``name`` and ``x, y`` or ``lat, lon``,
  any other Vertiport field); a cell may carry its unit (``"25 ft"``, ``"90 s"``); an empty
  cell leaves the field unset; a sector is two bearings separated by ``;`` (``"200 deg; 340
  deg"``).
- TOML: ``[[vertiport]]`` tables with the same fields.

Positions given as WGS 84 latitude/longitude are projected onto the local plane with the
azimuthal equidistant projection about ``airspace.origin`` (uamsim.geodesy.LocalPlane:
distances and bearings from the origin are exact). This module sits below the scenario: it
reads files into plain rows and checks a validated scenario, it never builds one.
"""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uamsim.errors import InputError
from uamsim.io import read_toml

if TYPE_CHECKING:  # typing only: the scenario module imports this one
    from uamsim.scenario import Scenario

#: fields of a vertiport row (uamsim.scenario.Vertiport), in the order the docs list them
FIELDS = ("name", "x", "y", "lat", "lon", "weight", "elevation", "pads", "stands",
          "turnaround", "landing_time", "takeoff_time", "stand_time", "arrival_procedure",
          "departure_procedure", "approach_sector", "departure_sector",
          "max_arrivals_per_hour", "max_departures_per_hour")
SECTORS = ("approach_sector", "departure_sector")
#: x/y given with lat/lon (a resolved scenario holds both) must agree with the projection
AGREE = 1.0  # m


def read_vertiport_rows(path: Path) -> Iterator[tuple[dict[str, Any], str]]:
    """(row, where) for each vertiport of a CSV or TOML file; ``where`` names the row in
    errors (``"line 4"``, ``"vertiport[2]"``). File-level problems are InputErrors."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, None, "vertiport file not found")
    if path.suffix.lower() == ".toml":
        yield from _toml_rows(path)
    else:
        yield from _csv_rows(path)


def _toml_rows(path: Path) -> Iterator[tuple[dict[str, Any], str]]:
    data = read_toml(path)
    extra = sorted(set(data) - {"vertiport"})
    if extra:
        raise InputError(path, extra[0], "unknown table (write [[vertiport]] tables)")
    rows = data.get("vertiport", [])
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise InputError(path, "vertiport", "write [[vertiport]] tables")
    for i, row in enumerate(rows):
        yield row, f"vertiport[{i}]"


def _csv_rows(path: Path) -> Iterator[tuple[dict[str, Any], str]]:
    # utf-8-sig: a spreadsheet's byte-order mark is not part of the first column's name
    with path.open(newline="", encoding="utf-8-sig") as fh:
        try:
            reader = csv.DictReader(fh)
            header = [h.strip() for h in (reader.fieldnames or [])]
            reader.fieldnames = header
            unknown = [h for h in header if h not in FIELDS]
            if unknown:
                raise InputError(path, unknown[0], "unknown column (vertiport fields: "
                                 f"{', '.join(FIELDS)})")
            missing = {"name"} - set(header)
            if not ({"x", "y"} <= set(header) or {"lat", "lon"} <= set(header)):
                missing |= {"x", "y"}
            if missing:
                raise InputError(path, None, f"missing column(s) {', '.join(sorted(missing))}")
            for row in reader:
                where = f"line {reader.line_num}"
                if row.get(None):  # DictReader's key for values beyond the header's columns
                    raise InputError(path, where, "more values than columns")
                yield {k: _cell(k, v) for k, v in row.items()
                       if k is not None and v is not None and v.strip() != ""}, where
        except UnicodeDecodeError:
            raise InputError(path, None, "not UTF-8 text") from None
        except csv.Error as exc:
            raise InputError(path, None, f"not valid CSV: {exc}") from None


def _cell(name: str, text: str) -> Any:
    text = text.strip()
    if name in SECTORS:
        return [part.strip() for part in text.split(";")]
    return text


def _where(port: Any, i: int, source: object, field: str) -> tuple[object, str]:
    """(file, field) naming ``field`` of the i-th vertiport where it was written."""
    if port._where is not None:
        file, row = port._where
        return file, f"{row}: {field}"
    return source, f"demand.vertiports[{i}].{field}"


def resolve_vertiports(sc: Scenario, source: object) -> None:
    """Check a validated scenario's vertiports against the rest of it and place them.

    Names are unique; lat/lon are projected about ``airspace.origin`` (x/y filled in; x/y
    given as well must agree within :data:`AGREE`); routes and schedule flights name known
    vertiports (a schedule flight's named ends get their positions); the terminal model
    (any vertiport with pads) is used with a demand and access control that support it.
    InputError naming the file and field otherwise."""
    ports = sc.demand.vertiports
    _unique(ports, source)
    _place(sc, ports, source)
    _inside(sc, ports, source)
    names = {p.name: p for p in ports}
    known = ", ".join(names) or "none"
    for i, r in enumerate(sc.demand.routes):
        for end in ("origin", "destination"):
            if getattr(r, end) not in names:
                raise InputError(source, f"demand.routes[{i}].{end}", f"unknown vertiport "
                                 f"{getattr(r, end)!r} (known: {known})")
        if r.origin == r.destination:
            raise InputError(source, f"demand.routes[{i}].destination",
                             f"is the origin ({r.origin!r}): a route joins two vertiports")
    for i, f in enumerate(sc.demand.flights):
        for end in ("origin", "destination"):
            name = getattr(f, end)
            if name is None:
                continue
            if name not in names:
                raise InputError(source, f"demand.flights[{i}].{end}", f"unknown vertiport "
                                 f"{name!r} (known: {known})")
            port = names[name]
            for axis in ("x", "y"):
                given = getattr(f, f"{end}_{axis}")
                if given is not None and abs(given - getattr(port, axis)) > AGREE:
                    raise InputError(source, f"demand.flights[{i}].{end}_{axis}",
                                     f"{given:g} m is not where vertiport {name!r} is "
                                     f"({getattr(port, axis):g} m)")
                f.__dict__[f"{end}_{axis}"] = getattr(port, axis)
    if any(p.pads is not None for p in ports):
        _terminal_fits(sc, source)


def _unique(ports: list[Any], source: object) -> None:
    seen: dict[str, int] = {}
    for i, port in enumerate(ports):
        if port.name in seen:
            j = seen[port.name]
            first = ports[j]._where[1] if ports[j]._where else f"demand.vertiports[{j}]"
            file, field = _where(port, i, source, "name")
            raise InputError(file, field, f"vertiport name {port.name!r} is used twice (first "
                             f"at {first})")
        seen[port.name] = i


def _place(sc: Scenario, ports: list[Any], source: object) -> None:
    """x/y of the vertiports given by lat/lon, on the plane about airspace.origin."""
    geo = [i for i, p in enumerate(ports) if p.lat is not None]
    if not geo:
        return
    origin = sc.airspace.origin
    if origin is None:
        file, field = _where(ports[geo[0]], geo[0], source, "lat")
        raise InputError(file, field, "a position in lat/lon needs airspace.origin (the "
                         "geographic point of the local plane's (0, 0))")
    from uamsim.geodesy import LocalPlane  # pyproj: loaded only for geographic positions

    plane = LocalPlane(origin.lat, origin.lon)
    x, y = plane.forward(np.array([ports[i].lat for i in geo]),
                         np.array([ports[i].lon for i in geo]))
    for k, i in enumerate(geo):
        port = ports[i]
        if port.x is not None:
            gap = float(np.hypot(port.x - x[k], port.y - y[k]))
            if gap > AGREE:
                file, field = _where(port, i, source, "x")
                raise InputError(file, field, f"x/y are {gap:.1f} m from where lat/lon put "
                                 "the vertiport: give one of them")
        port.__dict__["x"], port.__dict__["y"] = float(x[k]), float(y[k])


def _inside(sc: Scenario, ports: list[Any], source: object) -> None:
    """Vertiports lie in the airspace [0, width] x [0, height] (after lat/lon are placed)."""
    w, h = sc.airspace.extent
    for i, port in enumerate(ports):
        if not (0.0 <= port.x <= w and 0.0 <= port.y <= h):
            file, field = (port._where if port._where is not None
                           else (source, f"demand.vertiports[{i}]"))
            raise InputError(file, field, f"vertiport {port.name!r} at ({port.x:g}, "
                             f"{port.y:g}) m is outside the airspace (x in 0..{w:g} m, "
                             f"y in 0..{h:g} m)")


def _terminal_fits(sc: Scenario, source: object) -> None:
    tr = sc.traffic
    if sc.demand.model not in ("vertiports", "schedule"):
        raise InputError(source, "demand.model", "vertiports with pads (the terminal model) "
                         "need the vertiports or schedule demand model")
    if tr.access == "strategic":
        raise InputError(source, "traffic.access", "strategic access flies 4D contracts to "
                         "the destination and cannot hold: it does not combine with vertiports "
                         "with pads (the terminal model)")
    ports = sc.demand.vertiports
    from scipy.spatial import cKDTree  # loaded only for the terminal model

    same = cKDTree(np.array([[p.x, p.y] for p in ports], dtype=float)).query_pairs(
        1e-6, output_type="ndarray")
    if len(same):  # flights find their vertiport by position
        i, j = np.sort(same, axis=1)[np.lexsort((same.max(axis=1), same.min(axis=1)))[0]]
        file, field = _where(ports[j], int(j), source, "x")
        raise InputError(file, field, f"vertiport {ports[j].name!r} is where "
                         f"{ports[i].name!r} is: with pads (the terminal model) each vertiport "
                         "needs its own position")
    term = tr.terminal
    if term.radius <= tr.goal_tolerance:
        raise InputError(source, "traffic.terminal.radius", f"{term.radius:g} m is not "
                         f"beyond traffic.goal_tolerance ({tr.goal_tolerance:g} m): arrivals "
                         "must be sequenced before they arrive")
    if term.hold_speed is not None and term.hold_speed > tr.v_max:
        raise InputError(source, "traffic.terminal.hold_speed", f"{term.hold_speed:g} m/s "
                         f"is above traffic.v_max ({tr.v_max:g} m/s)")
