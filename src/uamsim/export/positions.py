"""A run's trajectories as geographic positions: the table every export format is written from.

x/y go back to WGS 84 through the local plane about ``airspace.origin`` (uamsim.geodesy);
t = 0 is ``airspace.origin.time`` (default 2000-01-01T00:00:00Z for a simulated run, the first
sample's time for a tracks import). Altitude: the observed altitude of a tracks run
(trajectories.altitude), else the flight's cruise altitude (flights.cruise_altitude, set by
a layered airspace), else the mission profile's cruise altitude: the UTM simulation is 2D and
flies its trajectories at that altitude.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from uamsim.errors import InputError
from uamsim.geodesy import LocalPlane
from uamsim.io import read_table
from uamsim.scenario import Scenario, load_scenario
from uamsim.tracks.importer import unix_time

DEFAULT_EPOCH = "2000-01-01T00:00:00Z"


@dataclass
class GeoRun:
    """Positions of every trajectory sample (sorted by flight, t) and what places them."""

    samples: pd.DataFrame   # flight_id, t, lat, lon, altitude (m), groundspeed (m/s),
    #                         track (deg, clockwise from north), vertical_rate (m/s)
    plane: LocalPlane
    epoch: float            # Unix time of t = 0
    scenario: Scenario
    source_id: dict[int, str]


def cruise_altitude(sc: Scenario) -> float:
    """The scenario's mission profile's cruise altitude (m)."""
    from uamsim.dilation.stage import profile_of

    return profile_of(sc).cruise_altitude


def geo_run(run_dir: Path) -> GeoRun:
    """The run's trajectories as :class:`GeoRun`; InputError without airspace.origin."""
    run_dir = Path(run_dir)
    scenario_file = run_dir / "scenario.toml"
    if not scenario_file.is_file():
        raise InputError(scenario_file, None, "file not found (not a uamsim run directory)")
    sc = load_scenario(scenario_file)
    origin = sc.airspace.origin
    if origin is None:
        raise InputError(scenario_file, "airspace.origin", "exporting x/y positions needs the "
                         "plane's geographic origin: add [airspace.origin] lat = ..., lon = ... "
                         "to the scenario and run it again")
    flights = read_table(run_dir / "flights.parquet")
    tr = read_table(run_dir / "trajectories.parquet").sort_values(["flight_id", "t"],
                                                                  kind="stable")
    plane = LocalPlane(origin.lat, origin.lon)
    lat, lon = plane.inverse(tr["x"].to_numpy(float), tr["y"].to_numpy(float))
    fid = tr["flight_id"].to_numpy(np.int64)
    if "altitude" in tr.columns:
        alt = tr["altitude"].to_numpy(float)
    else:
        per_flight = flights.set_index("flight_id")["cruise_altitude"].astype(float)
        alt = per_flight.reindex(fid).to_numpy(float)
        alt = np.where(np.isfinite(alt), alt, cruise_altitude(sc))
    vx, vy = tr["vx"].to_numpy(float), tr["vy"].to_numpy(float)
    t = tr["t"].to_numpy(float)
    nxt = np.r_[fid[1:] == fid[:-1], False]
    with np.errstate(divide="ignore", invalid="ignore"):
        vz = np.where(nxt, np.r_[np.diff(alt), 0.0] / np.r_[np.diff(t), 1.0], 0.0)
    samples = pd.DataFrame({
        "flight_id": fid, "t": t, "lat": lat, "lon": lon, "altitude": alt,
        "groundspeed": np.hypot(vx, vy),
        "track": np.degrees(np.arctan2(vx, vy)) % 360.0,  # x east, y north: clockwise from N
        "vertical_rate": vz,
    })
    ids = flights.set_index("flight_id")
    source = ids["source_id"].astype(str).to_dict() if "source_id" in ids else {}
    return GeoRun(samples, plane, unix_time(origin.time or DEFAULT_EPOCH), sc, source)


def callsign(flight_id: int) -> str:
    """The name a flight is exported under (BlueSky aircraft id, traffic callsign)."""
    return f"UAM{int(flight_id)}"
