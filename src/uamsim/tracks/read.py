"""Reading observed tracks: a table file, a DataFrame, a ``traffic`` Flight/Traffic, or a sample.

The result is one normalized table (:data:`COLUMNS`), still in the source's units, with the
source's row order kept (the cleaning rules need it). Column names are recognized by the
aliases in :data:`ALIASES` - the ``traffic`` package's names (xoolive/traffic:
``flight_id``/``icao24``, ``timestamp``, ``latitude``, ``longitude``, ``altitude``,
``geoaltitude``, ``groundspeed``, ``vertical_rate``, ``onground``) come first.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from uamsim.errors import InputError

#: normalized column -> accepted source names, first match wins; None: optional
ALIASES: dict[str, tuple[str, ...]] = {
    "id": ("flight_id", "id", "icao24", "callsign"),
    "time": ("timestamp", "time", "t"),
    "lat": ("latitude", "lat"),
    "lon": ("longitude", "lon", "lng"),
    "altitude": ("altitude", "alt", "geoaltitude"),
    "groundspeed": ("groundspeed", "ground_speed", "gs"),
    "vertical_rate": ("vertical_rate", "vertical_speed", "vrate"),
    "onground": ("onground", "on_ground"),
}
REQUIRED = ("id", "time", "lat", "lon", "altitude")
COLUMNS = ("id", "time", "lat", "lon", "altitude", "groundspeed", "vertical_rate", "onground")
#: numeric times are seconds (Unix time, or from any zero): those a date can have, years 1 to
#: 9999 (what Python's datetime represents)
UNIX_RANGE = (-62_135_596_800.0, 253_402_300_799.0)
SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv", ".json": "json",
            ".jsonl": "jsonl"}


def sample_path(name: str) -> Path:
    """The file of a ``traffic`` package sample (``"collection/name"``), located in the
    installed distribution without importing it (``import traffic`` loads a large stack and,
    as of traffic 2.13, fails under pandas 3: xoolive/traffic issue 537). InputError with the
    install command if the package is absent."""
    spec = importlib.util.find_spec("traffic")
    if spec is None or not spec.submodule_search_locations:
        raise InputError(f"sample {name!r}", None, "needs the traffic package: "
                         "pip install 'uamsim[tracks]' (or pip install traffic)")
    root = Path(next(iter(spec.submodule_search_locations))) / "data" / "samples"
    parts = name.strip("/").split("/")
    matches = sorted(root.glob(f"{parts[0]}/{parts[1]}.json.gz")) if len(parts) == 2 else \
        sorted(root.glob(f"*/{parts[0]}.json.gz"))
    if not matches:
        known = sorted(f"{p.parent.name}/{p.name[:-8]}" for p in root.glob("*/*.json.gz"))
        shown = ", ".join(k for k in known if k.startswith(parts[0].split("/")[0])) or \
            ", ".join(known[:8]) + " ..."
        raise InputError(f"sample {name!r}", None, f"no such traffic sample (e.g. {shown})")
    return matches[0]


def read_source(source: Any, *, altitude: str | None = None) -> tuple[pd.DataFrame, str]:
    """(normalized table, name for messages) of a path, DataFrame or object with ``.data``."""
    if isinstance(source, str | Path):
        path = Path(source)
        frame = _read_file(path)
        name = str(path)
    elif isinstance(source, pd.DataFrame):
        frame, name = source, "<table>"
    elif isinstance(getattr(source, "data", None), pd.DataFrame):  # traffic Flight / Traffic
        frame, name = source.data, f"<{type(source).__name__}>"
    else:
        raise InputError("<tracks>", None, f"cannot read tracks from a {type(source).__name__}"
                         " (give a file, a DataFrame or a traffic Flight/Traffic)")
    return normalize(frame, name, altitude=altitude), name


def read_sample(name: str, *, altitude: str | None = None) -> tuple[pd.DataFrame, str]:
    path = sample_path(name)
    return normalize(_read_file(path), f"traffic sample {name}", altitude=altitude), \
        f"traffic sample {name}"


def _read_file(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise InputError(path, None, "file not found")
    suffixes = [s.lower() for s in path.suffixes]
    if suffixes and suffixes[-1] in (".gz", ".bz2", ".xz", ".zip"):
        suffixes = suffixes[:-1]
    kind = SUFFIXES.get(suffixes[-1] if suffixes else "")
    if kind is None:
        raise InputError(path, None, "unknown table format (give a .parquet, .csv, .json or "
                         ".jsonl file, optionally .gz)")
    try:
        if kind == "parquet":
            return pd.read_parquet(path)
        if kind == "csv":
            return pd.read_csv(path, encoding="utf-8-sig")
        # pandas reads a "timestamp" column of epoch numbers (traffic's JSON: milliseconds)
        # or ISO text as datetimes, detecting the epoch unit
        return pd.read_json(path, lines=kind == "jsonl")
    except (ValueError, OSError, UnicodeDecodeError, pa.ArrowException,
            pd.errors.ParserError) as exc:
        if isinstance(exc, pd.errors.EmptyDataError):
            raise InputError(path, None, "empty file: no rows") from None
        raise InputError(path, None, f"not a readable {kind} table: "
                         f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                         ) from None


def _pick(frame: pd.DataFrame, key: str, altitude: str | None) -> str | None:
    names = (altitude,) if key == "altitude" and altitude else ALIASES[key]
    lower = {str(c).lower(): c for c in frame.columns}
    for n in names:
        if n in frame.columns:
            return n
        if n.lower() in lower:
            return lower[n.lower()]
    return None


def normalize(frame: pd.DataFrame, name: str, *, altitude: str | None = None) -> pd.DataFrame:
    """The table with the :data:`COLUMNS` names (InputError naming missing columns); time as
    float seconds (Unix time for datetimes), ``id`` as text, optional columns NaN if absent."""
    cols = {key: col for key in ALIASES if (col := _pick(frame, key, altitude)) is not None}
    missing = [key for key in REQUIRED if key not in cols]
    if missing:
        wanted = [altitude if (k == "altitude" and altitude) else " or ".join(ALIASES[k][:3])
                  for k in missing]
        raise InputError(name, None, f"missing column(s): {'; '.join(wanted)}")
    if frame.empty:
        raise InputError(name, None, "empty table: no rows")
    out = pd.DataFrame({"id": frame[cols["id"]].astype(str).to_numpy(object)})
    out["time"] = _seconds(frame[cols["time"]], name, cols["time"])
    for key in ("lat", "lon", "altitude", "groundspeed", "vertical_rate"):
        src = cols.get(key)
        out[key] = np.nan if src is None else _numbers(frame[src], name, src)
    src = cols.get("onground")
    if src is None:
        out["onground"] = pd.array([pd.NA] * len(out), dtype="boolean")
    else:
        try:
            out["onground"] = pd.array(frame[src].to_numpy(object), dtype="boolean")
        except (TypeError, ValueError):
            raise InputError(name, src, "not true/false values") from None
    return out


def _numbers(col: pd.Series, name: str, field: str) -> np.ndarray:
    try:
        return pd.to_numeric(col, errors="raise").to_numpy(dtype=float, na_value=np.nan)
    except (TypeError, ValueError):
        raise InputError(name, field, "not numbers") from None


def _seconds(col: pd.Series, name: str, field: str) -> np.ndarray:
    """Times as float seconds: numbers as they are; datetimes and ISO text as Unix time (UTC;
    a time without zone is read as UTC)."""
    if pd.api.types.is_numeric_dtype(col) and not pd.api.types.is_bool_dtype(col):
        out = col.to_numpy(dtype=float, na_value=np.nan)
        outside = np.isfinite(out) & ((out < UNIX_RANGE[0]) | (out > UNIX_RANGE[1]))
        if outside.any():
            v = out[outside][0]
            hint = " (epoch milliseconds? divide by 1000, or give ISO 8601 text)" \
                if UNIX_RANGE[1] < v <= 1000 * UNIX_RANGE[1] else ""
            raise InputError(name, field, f"{v:.6g} is not a time in seconds: Unix time runs "
                             f"from year 1 to year 9999 ({UNIX_RANGE[0]:.0f} to "
                             f"{UNIX_RANGE[1]:.0f} s){hint}")
        return out
    try:
        when = pd.to_datetime(col, utc=True, errors="raise", format="ISO8601") \
            if not pd.api.types.is_datetime64_any_dtype(col) else pd.to_datetime(col, utc=True)
    except (TypeError, ValueError, OverflowError):
        raise InputError(name, field, "not times (give ISO 8601 text, datetimes or seconds)"
                         ) from None
    ns = when.dt.tz_convert("UTC").astype("datetime64[ns, UTC]")
    out = (ns - pd.Timestamp(0, tz="UTC")).dt.total_seconds().to_numpy(dtype=float,
                                                                          na_value=np.nan)
    return out
