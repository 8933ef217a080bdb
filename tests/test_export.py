"""Exports (traffic Parquet, BlueSky .scn, GeoJSON) read back to the run's positions within 1 m;
the local plane (geodesy) against hand-worked WGS 84 arcs."""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
import textwrap
import types

import numpy as np
import pandas as pd
import pytest
from conftest import schedule_scenario
from rich.console import Console
from tracks_helpers import LAT0, LON0, T0, l_track, meridian_arc
from typer.testing import CliRunner

from uamsim import pipeline
from uamsim.cli import app
from uamsim.errors import InputError
from uamsim.export import export_run
from uamsim.export.formats import read_bluesky, read_geojson, read_traffic
from uamsim.geodesy import LocalPlane, distance
from uamsim.scenario import scenario_from_dict
from uamsim.tracks import import_tracks

ORIGIN = {"lat": 47.3769, "lon": 8.5417}   # Zurich
FLIGHTS = [dict(origin_x=-8000, origin_y=-6000, destination_x=9000, destination_y=7000),
           dict(origin_x=8000, origin_y=-9000, destination_x=-7000, destination_y=9000,
                departure=40)]


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory):
    """A simulated two-flight run with a geographic origin."""
    run_dir = tmp_path_factory.mktemp("sim")
    sc = schedule_scenario(FLIGHTS, airspace={"width": 40_000.0, "origin": ORIGIN},
                           traffic={"dt": 10.0, "avoidance": "mvp"})
    pipeline.run_pipeline(sc, run_dir, ["traffic"], Console(quiet=True))
    return run_dir


def _check_positions(back: pd.DataFrame, run_dir, time_offset: float = 0.0) -> None:
    """Every exported (flight, time, lat, lon) maps back to the run's (x, y) within 1 m."""
    tr = pd.read_parquet(run_dir / "trajectories.parquet")
    plane = LocalPlane(ORIGIN["lat"], ORIGIN["lon"])
    x, y = plane.forward(back["lat"].to_numpy(), back["lon"].to_numpy())
    fid = back["flight"].str.replace("UAM", "").astype(int).to_numpy()
    # the sample of that flight nearest in time: formats round times (BlueSky to 0.01 s)
    tr = tr.sort_values(["flight_id", "t"]).reset_index(drop=True)
    key = tr["flight_id"].to_numpy() * 1e7 + tr["t"].to_numpy()
    q = fid * 1e7 + back["time"].to_numpy(float) + time_offset
    k = np.clip(np.searchsorted(key, q), 1, len(key) - 1)
    k = np.where(np.abs(key[k - 1] - q) < np.abs(key[k] - q), k - 1, k)
    assert np.abs(key[k] - q).max() <= 0.0051
    assert len(back) == len(tr) and np.unique(k).size == len(tr)
    err = np.hypot(x - tr["x"].to_numpy()[k], y - tr["y"].to_numpy()[k])
    assert err.max() < 1.0


def test_traffic_parquet_round_trip(sim_run):
    path = export_run(sim_run, "traffic")
    back = read_traffic(path)
    t = (back["time"] - pd.Timestamp("2000-01-01", tz="UTC")).dt.total_seconds()
    _check_positions(back.assign(time=t), sim_run)
    df = pd.read_parquet(path)
    assert {"timestamp", "latitude", "longitude", "altitude", "groundspeed", "track",
            "vertical_rate", "icao24", "callsign", "flight_id"} <= set(df.columns)
    # 2D run: altitude is the profile's cruise altitude, 1500 ft
    assert np.allclose(df["altitude"], 1500.0)


def test_traffic_package_reads_the_parquet(sim_run):
    """traffic's ``Traffic.from_file`` reads the export; where traffic cannot be imported (CI
    installs its files only, and traffic 2.13 does not import under pandas 3: xoolive/traffic
    issue 537) the same steps run without it: from_file of a ``.parquet`` is
    ``cls(pd.read_parquet(path))`` (traffic/core/mixins.py, DataFrameMixin.from_file, 2.13),
    ``flight_ids`` is the ``flight_id`` of each flight, the frame grouped by that column
    (traffic/core/traffic.py), and a Flight is a time-indexed frame of tz-aware timestamps."""
    path = export_run(sim_run, "traffic")
    try:
        from traffic.core import Traffic
    except ImportError:
        df = pd.read_parquet(path)
        t = types.SimpleNamespace(data=df, flight_ids=[str(k) for k, _ in
                                                       df.groupby("flight_id", sort=False)])
        # traffic compares and shifts timestamps as UTC instants
        assert isinstance(df["timestamp"].dtype, pd.DatetimeTZDtype)
        assert str(df["timestamp"].dt.tz) == "UTC"
        assert (df.groupby("flight_id")["timestamp"].diff().dropna() > pd.Timedelta(0)).all()
    else:
        t = Traffic.from_file(path)
    assert sorted(t.flight_ids) == ["UAM0", "UAM1"]
    # and it imports back as observed tracks (a traffic object is a track source: its .data)
    r = import_tracks(t, dt=10.0)
    assert len(r.flights) == 2


def test_bluesky_scenario_round_trip(sim_run):
    path = export_run(sim_run, "bluesky")
    lines = path.read_text().splitlines()
    assert lines[2] == "00:00:00.00>CASMACHTHR 0"
    assert sum(" CRE " in f" {ln.split('>')[1]}" for ln in lines if ">" in ln) == 2
    assert sum(ln.endswith(("DEL UAM0", "DEL UAM1")) for ln in lines) == 2
    back = read_bluesky(path)
    _check_positions(back, sim_run)  # the first sample is at t = 0: no offset


def test_geojson_round_trip(sim_run):
    path = export_run(sim_run, "geojson")
    data = json.loads(path.read_text())
    assert data["type"] == "FeatureCollection" and len(data["features"]) == 2
    c = data["features"][0]["geometry"]["coordinates"]
    assert all(len(p) == 3 for p in c)  # lon, lat, altitude
    assert abs(c[0][1] - ORIGIN["lat"]) < 0.2 and abs(c[0][0] - ORIGIN["lon"]) < 0.2
    _check_positions(read_geojson(path), sim_run)


def test_observed_track_exports_back_to_its_samples(tmp_path):
    """A tracks run resampled at 1 s: the GeoJSON vertices are the input latitude/longitude."""
    track = l_track()
    r = import_tracks(track, dt=1.0)
    run = tmp_path / "run"
    run.mkdir()
    r.flights.to_parquet(run / "flights.parquet")
    r.trajectories.to_parquet(run / "trajectories.parquet")
    (run / "scenario.toml").write_text(
        f'[airspace.origin]\nlat = {r.origin.lat}\nlon = {r.origin.lon}\ntime = "{r.origin.time}"'
        "\n", encoding="utf-8")
    back = read_geojson(export_run(run, "geojson"))
    src = track.set_index(track["timestamp"] - T0)
    want = src.loc[back["time"].to_numpy()]
    d = distance(back["lat"].to_numpy(), back["lon"].to_numpy(), want["latitude"].to_numpy(),
                 want["longitude"].to_numpy())
    assert d.max() < 1.0


def test_export_needs_a_geographic_origin(tmp_path):
    sc = schedule_scenario(FLIGHTS[:1])
    pipeline.run_pipeline(sc, tmp_path, ["traffic"], Console(quiet=True))
    result = CliRunner().invoke(app, ["export", str(tmp_path), "--to", "geojson"])
    assert result.exit_code == 2
    assert "airspace.origin" in result.output and len(result.output.strip().splitlines()) == 1
    assert not (tmp_path / "export").exists()


def test_export_does_not_overwrite_a_foreign_file(sim_run, tmp_path):
    mine = tmp_path / "notes.geojson"
    mine.write_text("keep me")
    with pytest.raises(InputError, match="does not overwrite"):
        export_run(sim_run, "geojson", mine)
    assert mine.read_text() == "keep me"
    with pytest.raises(InputError, match="unknown format"):
        export_run(sim_run, "kml")


@pytest.mark.parametrize("origin, field", [({"lat": 95, "lon": 8}, "airspace.origin.lat"),
                                           ({"lat": 47, "lon": 181}, "airspace.origin.lon"),
                                           ({"lat": 47, "lon": 8, "time": "noon"},
                                            "airspace.origin.time")])
def test_origin_is_validated(origin, field):
    with pytest.raises(InputError) as err:
        scenario_from_dict({"airspace": {"origin": origin}})
    assert err.value.field == field


def test_local_plane_against_hand_worked_arcs():
    plane = LocalPlane(LAT0, LON0)
    # due north 0.1 deg: y is the meridian arc (azimuthal equidistant: distances from the
    # origin are exact), x is 0
    x, y = plane.forward(np.array([LAT0 + 0.1]), np.array([LON0]))
    assert x[0] == pytest.approx(0.0, abs=1e-6)
    assert y[0] == pytest.approx(meridian_arc(LAT0, LAT0 + 0.1), abs=1e-3)
    # forward then inverse gives the point back (to 1e-9 deg = 0.1 mm)
    lat = LAT0 + np.linspace(-0.3, 0.3, 7)
    lon = LON0 + np.linspace(0.4, -0.4, 7)
    la, lo = plane.inverse(*plane.forward(lat, lon))
    np.testing.assert_allclose(la, lat, atol=1e-9)
    np.testing.assert_allclose(lo, lon, atol=1e-9)
    with pytest.raises(ValueError, match="latitude"):
        LocalPlane(91.0, 0.0)


def test_equator_length_is_a_times_the_angle():
    # the equator is a geodesic of the ellipsoid: 0.5 deg of longitude is a * 0.5 * pi / 180
    want = 6378137.0 * math.radians(0.5)      # 55 659.745 m
    assert distance(0.0, 0.0, 0.0, 0.5) == pytest.approx(want, abs=1e-3)


BLUESKY_SCRIPT = textwrap.dedent("""
    import sys
    import bluesky as bs
    bs.init(mode="sim", detached=True, workdir=sys.argv[2])
    bs.stack.stack("IC " + sys.argv[1])
    rows, seen = [], set()
    for _ in range(int(sys.argv[3])):
        bs.sim.step()
        for i, acid in enumerate(bs.traf.id):
            seen.add(acid)
            rows.append(f"{acid},{float(bs.sim.simt)!r},{float(bs.traf.lat[i])!r},"
                        f"{float(bs.traf.lon[i])!r}")
    print("SEEN", " ".join(sorted(seen)), "LEFT", bs.traf.ntraf)
    print("\\n".join(rows))
""")


def test_bluesky_replays_the_run(sim_run, tmp_path_factory):
    """Where bluesky-simulator is installed: BlueSky flies the exported scenario; at every
    BlueSky step (0.05 s) each aircraft is within 1 m of the run's trajectory plus 0.5 % of
    the distance flown since the last sample. The 0.5 %: BlueSky moves aircraft on a sphere
    of radius 6371 km (bluesky/traffic/traffic.py update_pos, tools/aero.py Rearth), WGS 84's
    radii of curvature at 47 deg N are 6370 km (north-south) and 6390 km (east-west): 0.3 %."""
    if importlib.util.find_spec("bluesky") is None:
        pytest.skip("bluesky-simulator is not installed (it needs numpy < 2.4, so it is no "
                    "uamsim dependency): pip install bluesky-simulator 'numpy<2.4'")
    path = export_run(sim_run, "bluesky")
    tr = pd.read_parquet(sim_run / "trajectories.parquet")
    steps = int((tr["t"].max() + 10.0) / 0.05)
    work = tmp_path_factory.mktemp("bluesky")
    out = subprocess.run([sys.executable, "-c", BLUESKY_SCRIPT, str(path), str(work),
                          str(steps)], capture_output=True, text=True, timeout=600, check=True,
                         cwd=work).stdout.splitlines()
    head = next(i for i, ln in enumerate(out) if ln.startswith("SEEN"))
    assert out[head].split() == ["SEEN", "UAM0", "UAM1", "LEFT", "0"]
    rows = pd.DataFrame([ln.split(",") for ln in out[head + 1:]],
                        columns=["acid", "t", "lat", "lon"])
    rows[["t", "lat", "lon"]] = rows[["t", "lat", "lon"]].astype(float)
    plane = LocalPlane(ORIGIN["lat"], ORIGIN["lon"])
    x, y = plane.forward(rows["lat"].to_numpy(), rows["lon"].to_numpy())
    fid = rows["acid"].str.replace("UAM", "").astype(int).to_numpy()
    t = rows["t"].to_numpy()
    # the run's position at t (trajectory invariant: constant velocity between samples)
    tr = tr.sort_values(["flight_id", "t"])
    key = tr["flight_id"].to_numpy() * 1e7 + tr["t"].to_numpy()
    # BlueSky runs a command stamped T in the first step starting at or after T: a step that
    # ends at T itself still flies the previous sample's velocity (side="left")
    k = np.searchsorted(key, fid * 1e7 + t, side="left") - 1
    dt = t - tr["t"].to_numpy()[k]
    xr = tr["x"].to_numpy()[k] + tr["vx"].to_numpy()[k] * dt
    yr = tr["y"].to_numpy()[k] + tr["vy"].to_numpy()[k] * dt
    assert (tr["flight_id"].to_numpy()[k] == fid).all()
    flown = np.hypot(tr["vx"].to_numpy()[k], tr["vy"].to_numpy()[k]) * dt
    err = np.hypot(x - xr, y - yr)
    assert (err < 1.0 + 0.005 * flown).all()
    just_moved = dt <= 0.05 + 1e-9  # the step that ran a sample's MOVE
    assert just_moved.sum() > 50 and err[just_moved].max() < 1.0
