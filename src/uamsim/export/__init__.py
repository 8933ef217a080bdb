"""Standard formats out: a run's traffic for the traffic package, BlueSky, and GIS (GeoJSON).

``export_run(run_dir, to)`` writes RUN_DIR/export/<scenario>.<ext> (or ``out``); see
uamsim.export.formats for what each format holds and uamsim.export.positions for how x/y, t
and altitude become WGS 84 positions and times.

The run directory is locked while the export reads it and writes (uamsim.pipeline.writing_into).
RUN_DIR/export/ is an output of the run directory's (its marker lists it): made from the
traffic stage's tables, it is removed when they are replaced. A file written elsewhere (``-o``)
is recorded in the run's marker with its SHA-256, so exporting again to the same name replaces
it, while any other existing file there (the user's, or one changed since) is never
overwritten.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from rich.console import Console

from uamsim.errors import InputError
from uamsim.export.formats import WRITERS
from uamsim.export.positions import GeoRun, geo_run
from uamsim.io import read_marker, register, write_marker
from uamsim.pipeline import writing_into

FORMATS = tuple(WRITERS)
#: the folder of RUN_DIR the exports go to by default (in the catalog's run layout)
FOLDER = "export"
#: the run marker's record of the files exported outside the run directory: path -> SHA-256
RECORD = "exports"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def export_run(run_dir: Path, to: str, out: Path | None = None, *, wait: bool = False,
               console: Console | None = None) -> Path:
    """Export ``run_dir``'s trajectories as ``to`` (traffic | bluesky | geojson)."""
    run_dir = Path(run_dir)
    if to not in WRITERS:
        raise InputError("--to", None, f"unknown format {to!r} (formats: {', '.join(FORMATS)})")
    if out is not None and out.is_dir():
        raise InputError(out, None, "is a directory: -o names the file to write")
    inside = out is None or out.resolve().parent == (run_dir / FOLDER).resolve()
    if out is not None and not inside and not os.access(run_dir, os.W_OK):
        # a run directory read-only to this user: export from it without locking or
        # recording it; only a new file is written
        if out.exists():
            raise InputError(out, None, "exists: uamsim does not overwrite a file it did not "
                             "write (remove it or give another name)")
        return _write(geo_run(run_dir), to, out)
    with writing_into(run_dir, (FOLDER,) if inside else (), wait=wait, console=console):
        run = geo_run(run_dir)
        path = out if out is not None else run_dir / FOLDER / f"{run.scenario.name}" \
            f"{WRITERS[to][1]}"
        if inside:
            _write(run, to, path)
            register(run_dir, FOLDER)
            return path
        key = str(path.resolve())
        record = dict((read_marker(run_dir) or {}).get(RECORD, {}))
        if path.exists() and record.get(key) != _sha256(path):
            raise InputError(path, None, "exists and was not written by this export (or was "
                             "changed since): uamsim does not overwrite it (remove it or give "
                             "another name)")
        _write(run, to, path)
        marker = read_marker(run_dir)
        if marker is not None:
            write_marker(run_dir, {**marker, RECORD: {**marker.get(RECORD, {}),
                                                      key: _sha256(path)}})
        return path


def _write(run: GeoRun, to: str, path: Path) -> Path:
    """Write the export; an OS refusal (permissions, a full disk) is one line."""
    write, _ = WRITERS[to]
    try:
        return write(run, path)
    except OSError as exc:
        raise InputError(path, None, f"cannot write: {exc.strerror}") from None


__all__ = ["FORMATS", "export_run"]
