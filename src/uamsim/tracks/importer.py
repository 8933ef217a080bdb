"""The whole import, source to tables: read, clean, project, split, resample (see __init__)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uamsim.errors import InputError
from uamsim.geodesy import LocalPlane
from uamsim.scenario import GeoOrigin, Tracks
from uamsim.tracks import clean
from uamsim.tracks.missions import Missions, on_ground, split_missions
from uamsim.tracks.read import read_sample, read_source
from uamsim.tracks.tables import build_tables


@dataclass
class ImportedTracks:
    """The import's tables (schemas.FLIGHTS / TRAJECTORIES plus the extra columns of
    uamsim.tracks.tables), the local plane's origin and what cleaning did."""

    flights: pd.DataFrame
    trajectories: pd.DataFrame
    origin: GeoOrigin
    summary: dict[str, Any] = field(default_factory=dict)


def unix_time(iso: str) -> float:
    """Unix time (s) of an ISO 8601 instant (UTC unless it names an offset)."""
    when = datetime.fromisoformat(iso.replace("Z", "+00:00"))
    if when.tzinfo is None:
        when = when.replace(tzinfo=UTC)
    return when.timestamp()


def iso_time(unix: float) -> str:
    """ISO 8601 text (UTC, whole seconds dropped of their zero fraction) of a Unix time."""
    text = datetime.fromtimestamp(unix, tz=UTC).isoformat()
    return text.replace("+00:00", "Z")


def read(cfg: Tracks, source: Any = None, base: Any = None) -> tuple[pd.DataFrame, str]:
    """The normalized table of ``source`` (a path, DataFrame or traffic object), or of the
    config's file / sample."""
    if source is not None:
        return read_source(source, altitude=cfg.altitude)
    if cfg.sample is not None:
        return read_sample(cfg.sample, altitude=cfg.altitude)
    path = Path(cfg.file)  # type: ignore[arg-type]
    if base is not None and not path.is_absolute():
        path = Path(base) / path
    return read_source(path, altitude=cfg.altitude)


def import_tracks(source: Any = None, *, config: Tracks | None = None, dt: float = 10.0,
                  origin: GeoOrigin | None = None, base: Any = None,
                  check_size: Callable[[np.ndarray, np.ndarray], None] | None = None
                  ) -> ImportedTracks:
    """Import observed tracks (see the package docstring); InputError on a bad source.

    ``origin``: the local plane's origin and the instant of t = 0; default: the middle of the
    tracks' latitude/longitude box and the first sample's time (whole second).
    ``check_size(take-off times, landing times)``: called with the missions found, before they
    are resampled at ``dt`` (it may refuse a resampling too large: uamsim.tracks.stage).
    """
    if source is None and config is None:
        raise ValueError("give a source or a Tracks config with a file or sample")
    cfg = config or Tracks(file=str(source) if isinstance(source, str | Path) else "<table>")
    raw, name = read(cfg, source, base)
    kept = clean.check(raw, name)
    si = clean.to_si(kept, cfg.units.model_dump())
    ids = kept["id"].to_numpy(object)
    t = kept["time"].to_numpy(float)
    lat, lon = kept["lat"].to_numpy(float), kept["lon"].to_numpy(float)
    dup, stale = clean.repeated(ids, t, lat, lon, si["groundspeed"], cfg.stop_speed)
    start = origin.time if origin is not None and origin.time is not None else \
        iso_time(float(np.floor(t.min())))  # the instant of t = 0
    if origin is None:
        origin = GeoOrigin(lat=round(float(lat.min() + lat.max()) / 2, 6),
                           lon=round(float(lon.min() + lon.max()) / 2, 6), time=start)
    elif origin.time is None:
        origin = origin.model_copy(update={"time": start})
    plane = LocalPlane(origin.lat, origin.lon)
    keep = ~dup & ~stale
    codes = pd.factorize(ids, sort=True)[0]
    alt = clean.interpolate_missing(codes, t, si["altitude"])
    gs = clean.interpolate_missing(codes, t, si["groundspeed"])
    vr = clean.interpolate_missing(codes, t, si["vertical_rate"])
    flag = kept["onground"].fillna(False).to_numpy(bool)
    s = clean.Samples(ids, codes.astype(np.int64), t, lat, lon, alt, gs, vr, flag).take(keep)
    x, y = plane.forward(s.lat, s.lon)
    spikes = clean.remove_spikes(s.track, s.t, x, y, s.altitude, cfg.max_speed,
                                 cfg.max_vertical_speed)
    s, x, y = s.take(spikes), x[spikes], y[spikes]
    s.track = clean.cut_tracks(s.track, s.t, x, y, s.altitude, cfg.max_gap, cfg.max_speed,
                               cfg.max_vertical_speed)
    ground = on_ground(s, x, y, cfg.stop_speed, cfg.min_stop)
    found = split_missions(s, ground)
    long_enough = (found.last > found.first) & \
        (s.t[found.last] - s.t[found.first] >= max(cfg.min_duration, 1e-9))
    missions = Missions(found.first[long_enough], found.last[long_enough],
                        found.takeoff_observed[long_enough], found.landing_observed[long_enough])
    if len(missions) == 0:
        raise InputError(name, None, f"no mission found: {len(found)} airborne stretch(es), "
                         f"none of {cfg.min_duration:g} s or more (demand.tracks.min_duration)")
    if check_size is not None:
        check_size(s.t[missions.first], s.t[missions.last])
    flights, trajectories = build_tables(s, x, y, missions, dt, unix_time(start))
    summary = {
        "source": name,
        "rows": int(len(raw)),
        "rows_without_position": int(len(raw) - len(kept)),
        "duplicates_removed": int(dup.sum()),
        "stale_positions_removed": int(stale.sum()),
        "outliers_removed": int((~spikes).sum()),
        "sources": int(np.unique(ids).size),
        "tracks": int(np.unique(s.track).size),
        "missions": int(len(missions)),
        "missions_dropped_short": int((~long_enough).sum()),
        "takeoffs_observed": int(missions.takeoff_observed.sum()),
        "landings_observed": int(missions.landing_observed.sum()),
        "origin": {"lat": origin.lat, "lon": origin.lon, "time": origin.time},
    }
    return ImportedTracks(flights, trajectories, origin, summary)
