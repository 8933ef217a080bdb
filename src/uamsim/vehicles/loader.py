"""Loading a vehicle file by packaged name or path; a bad file is an InputError."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from uamsim.errors import InputError
from uamsim.io import read_toml
from uamsim.resources import resolve
from uamsim.scenario import validation_error
from uamsim.vehicles.model import Vehicle


def load_vehicle(name_or_path: str | Path, base: Path | None = None, *,
                 file: object = None, field: str | None = None) -> Vehicle:
    """A packaged vehicle (``"lift_cruise_cora"``) or a vehicle TOML file by path.

    ``base`` is the folder relative paths are taken from (e.g. the scenario's folder);
    ``file``/``field`` name where the reference was written, for the error if it is not found.
    Raises :class:`InputError` naming the file, the field and the problem.
    """
    path = resolve("vehicles", name_or_path, base=base, file=file, field=field)
    data = read_toml(path)
    try:
        vehicle = Vehicle.model_validate(data)
    except ValidationError as exc:
        raise validation_error(path, exc) from None
    except ValueError as exc:  # a unit string that cannot be read, outside pydantic's wrapping
        raise InputError(path, None, str(exc)) from None
    return vehicle
