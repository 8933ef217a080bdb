"""Importing observed tracks: hand-worked lengths and times, units, cleaning rules, bad files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from tracks_helpers import DLAT, DLON, LAT0, LON0, T0, l_track, meridian_arc, parallel_arc
from typer.testing import CliRunner

from uamsim import units
from uamsim.cli import app
from uamsim.errors import InputError
from uamsim.scenario import Tracks, TrackUnits
from uamsim.tracks import clean, import_tracks

# WGS 84: semi-major axis a and first eccentricity squared e2 = f (2 - f), f = 1/298.257223563








@pytest.mark.parametrize("flag", [False, True])
def test_synthetic_track_length_and_times(flag):
    r = import_tracks(l_track(flag), dt=10.0)
    fl = r.flights
    assert len(fl) == 1
    row = fl.iloc[0]
    # t = 0 is the first sample's time, so the times come back as written
    assert row.actual_departure == pytest.approx(100.0)
    assert row.arrival == pytest.approx(700.0)
    assert bool(row.takeoff_observed) and bool(row.landing_observed)
    north = meridian_arc(LAT0, LAT0 + 300 * DLAT)     # about 12.0 km
    east = parallel_arc(LAT0 + 300 * DLAT, 300 * DLON)  # about 11.9 km
    want = north + east
    assert 23_000 < want < 25_000
    assert row.actual_length == pytest.approx(want, rel=1e-3)
    # the resampled trajectory in the local plane has that length too
    tr = r.trajectories
    planar = np.hypot(np.diff(tr.x), np.diff(tr.y)).sum()
    assert planar == pytest.approx(want, rel=1e-3)
    assert tr.t.iloc[0] == pytest.approx(100.0) and tr.t.iloc[-1] == pytest.approx(700.0)
    assert np.allclose(np.diff(tr.t.to_numpy()), 10.0)
    # vertiport elevation: the first sample's altitude, 1300 ft = 396.24 m
    assert row.origin_elevation == pytest.approx(1300 * 0.3048)


def test_trajectory_invariant_and_last_sample_at_rest():
    tr = import_tracks(l_track(), dt=7.0).trajectories  # 600 s: the last step is 5 s
    dt = np.diff(tr.t.to_numpy())
    np.testing.assert_allclose(tr.x.to_numpy()[:-1] + tr.vx.to_numpy()[:-1] * dt,
                               tr.x.to_numpy()[1:], atol=1e-6)
    assert tr.vx.iloc[-1] == 0.0 and tr.vy.iloc[-1] == 0.0


def test_altitude_feet_to_metres():
    tr = import_tracks(l_track(), dt=10.0).trajectories
    # first sample 1300 ft -> 1300 * 0.3048 = 396.24 m; at t = 200 s: 2300 ft = 701.04 m
    assert tr.altitude.iloc[0] == pytest.approx(396.24)
    assert tr.set_index("t").altitude[200.0] == pytest.approx(701.04)


def test_knots_and_feet_per_minute_to_si():
    table = pd.DataFrame({"altitude": [1000.0], "groundspeed": [100.0],
                          "vertical_rate": [1000.0]})
    si = clean.to_si(table, TrackUnits().model_dump())
    assert si["altitude"][0] == pytest.approx(304.8)            # 1000 * 0.3048 m
    assert si["groundspeed"][0] == pytest.approx(51.444444)     # 100 * 1852 / 3600 m/s
    assert si["vertical_rate"][0] == pytest.approx(5.08)        # 1000 * 0.3048 / 60 m/s
    assert units.ADSB["groundspeed"] == ("speed", "kt")


def _hover_then_fly(gs_kt: float, vr_fpm: float | None = None) -> pd.DataFrame:
    """60 s at one spot and altitude reporting the given speeds, then 200 s level east at
    40 m/s (77.75 kt): the first 60 s are a stop, and the take-off observed, only if they
    count as standing still."""
    t = np.arange(260.0)
    moved = np.clip(t - 59, 0, None)
    df = pd.DataFrame({"icao24": "4b1234", "timestamp": T0 + t, "latitude": LAT0,
                       "longitude": LON0 + DLON * moved, "altitude": 1400.0,
                       "groundspeed": np.where(t < 60, gs_kt, 77.75)})
    if vr_fpm is not None:
        df["vertical_rate"] = np.where(t < 60, vr_fpm, 0.0)
    return df


def test_ground_speed_knots_decide_a_stop():
    # stop_speed 1 m/s: 1.9 kt = 1.9 * 0.514444 = 0.977 m/s is still; 2.0 kt = 1.029 m/s moves
    still = import_tracks(_hover_then_fly(gs_kt=1.9), dt=10.0).flights.iloc[0]
    moving = import_tracks(_hover_then_fly(gs_kt=2.0), dt=10.0).flights.iloc[0]
    assert bool(still.takeoff_observed) and not bool(moving.takeoff_observed)


def test_vertical_rate_feet_per_minute_decides_a_stop():
    # 150 ft/min = 0.762 m/s <= 1 m/s: standing; 250 ft/min = 1.27 m/s: a slow vertical climb
    still = import_tracks(_hover_then_fly(gs_kt=0.0, vr_fpm=150.0), dt=10.0).flights.iloc[0]
    climbing = import_tracks(_hover_then_fly(gs_kt=0.0, vr_fpm=250.0), dt=10.0).flights.iloc[0]
    assert bool(still.takeoff_observed) and not bool(climbing.takeoff_observed)


def test_si_units_option():
    df = l_track()
    df["altitude"] = df["altitude"] * 0.3048
    cfg = Tracks(file="x", units=TrackUnits(altitude="m", groundspeed="m/s",
                                            vertical_rate="m/s"))
    df["groundspeed"] = df["groundspeed"] * 1852 / 3600
    tr = import_tracks(df, config=cfg, dt=10.0).trajectories
    assert tr.altitude.iloc[0] == pytest.approx(396.24)


def test_duplicates_stale_positions_and_spikes_are_removed():
    df = l_track()
    dup = df.iloc[[300]]
    stale = df.iloc[[350]].assign(timestamp=df.timestamp.iloc[350] + 0.5)  # same fix, moving
    df.loc[df.index[500], "latitude"] += 0.05   # 5.6 km off for one second: a spike
    df = pd.concat([df, dup, stale]).sort_values("timestamp", kind="stable")
    r = import_tracks(df, dt=10.0)
    s = r.summary
    assert s["duplicates_removed"] == 1 and s["stale_positions_removed"] == 1
    assert s["outliers_removed"] == 1
    assert len(r.flights) == 1
    assert r.flights.actual_length.iloc[0] == pytest.approx(
        meridian_arc(LAT0, LAT0 + 300 * DLAT) + parallel_arc(LAT0 + 300 * DLAT, 300 * DLON),
        rel=1e-3)


def test_a_long_gap_splits_the_flight():
    df = l_track()
    df = df[(df.timestamp < T0 + 250) | (df.timestamp > T0 + 400)]  # 150 s without samples
    r = import_tracks(df, dt=10.0)
    assert len(r.flights) == 2
    first, second = r.flights.iloc[0], r.flights.iloc[1]
    assert bool(first.takeoff_observed) and not bool(first.landing_observed)
    assert not bool(second.takeoff_observed) and bool(second.landing_observed)
    assert first.arrival == pytest.approx(249.0) and second.actual_departure == pytest.approx(401)
    # the ends in the air have no known vertiport elevation
    assert np.isnan(first.destination_elevation) and np.isnan(second.origin_elevation)
    assert first.origin_elevation == pytest.approx(396.24)


def test_same_input_same_tables():
    a, b = import_tracks(l_track(), dt=10.0), import_tracks(l_track(), dt=10.0)
    pd.testing.assert_frame_equal(a.flights, b.flights)
    pd.testing.assert_frame_equal(a.trajectories, b.trajectories)


def test_iso_text_times_and_traffic_like_object():
    df = l_track()
    df["timestamp"] = pd.to_datetime(df["timestamp"], unit="s", utc=True)

    class FlightLike:  # what uamsim reads of a traffic Flight / Traffic: its .data
        data = df

    r = import_tracks(FlightLike(), dt=10.0)
    assert r.origin.time == "2020-09-13T12:26:40Z"
    assert r.flights.actual_departure.iloc[0] == pytest.approx(100.0)


# ---- bad files: one line naming the file and the problem, exit 2, nothing written

def _bad(tmp_path, name: str, df: pd.DataFrame | str) -> tuple[object, object]:
    path = tmp_path / name
    if isinstance(df, str):
        path.write_text(df, encoding="utf-8")
    else:
        df.to_csv(path, index=False)
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["tracks", str(path), "-o", str(out)])
    return result, out


@pytest.mark.parametrize("case, problem", [
    ("missing", "missing column(s): latitude or lat"),
    ("backwards", "not in time order"),
    ("latitude", "latitude: 95 out of range [-90, 90] deg"),
    ("longitude", "longitude: 190 out of range [-180, 180] deg"),
    ("one", "only 1 sample(s): a track needs at least two"),
    ("empty", "empty"),
    ("header_only", "empty table: no rows"),
    ("text", "not numbers"),
])
def test_bad_track_files(tmp_path, case, problem):
    df = l_track().iloc[:120].copy()
    if case == "missing":
        df = df.drop(columns="latitude")
    elif case == "backwards":
        df.loc[df.index[60], "timestamp"] = T0 + 10
    elif case == "latitude":
        df.loc[df.index[5], "latitude"] = 95.0
    elif case == "longitude":
        df.loc[df.index[5], "longitude"] = 190.0
    elif case == "one":
        df = df.iloc[:1]
    elif case == "text":
        df["altitude"] = df["altitude"].astype(object)
        df.loc[df.index[3], "altitude"] = "high"
    content = "" if case == "empty" else df.iloc[:0] if case == "header_only" else df
    result, out = _bad(tmp_path, f"{case}.csv", content)
    assert result.exit_code == 2, result.output
    line = result.output.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert f"{case}.csv" in line and problem in line
    assert not out.exists()


def test_backwards_time_names_the_row():
    df = l_track().iloc[:120].copy()
    df.loc[df.index[60], "timestamp"] = T0 + 10
    with pytest.raises(InputError, match=r"row 61"):
        import_tracks(df)


def test_unknown_sample_and_missing_source():
    with pytest.raises(InputError, match="file not found"):
        import_tracks("/no/such/file.parquet")
    result = CliRunner().invoke(app, ["tracks"])
    assert result.exit_code == 2 and "give a track FILE or --sample" in result.output


def test_tracks_demand_model_in_a_scenario_file(tmp_path):
    """[demand] model = "tracks" with a file relative to the scenario, through the pipeline;
    the tables carry schemas.py's extra columns."""
    import pyarrow.parquet as pq
    from rich.console import Console

    from uamsim import pipeline
    from uamsim.scenario import load_scenario
    from uamsim.schemas import FLIGHTS, TRACKS_FLIGHT_EXTRAS, TRACKS_TRAJECTORY_EXTRAS

    l_track().to_csv(tmp_path / "track.csv", index=False)
    (tmp_path / "s.toml").write_text('name = "obs"\n[demand]\nmodel = "tracks"\n'
                                     '[demand.tracks]\nfile = "track.csv"\n'
                                     '[dilation]\nmode = "observed"\n', encoding="utf-8")
    sc = load_scenario(tmp_path / "s.toml")
    run = tmp_path / "run"
    pipeline.run_pipeline(sc, run, ["traffic", "dilation", "evaluation"], Console(quiet=True))
    fl = pq.read_table(run / "flights.parquet").schema
    assert fl.names == list(FLIGHTS.names) + list(TRACKS_FLIGHT_EXTRAS.names)
    for field in TRACKS_FLIGHT_EXTRAS:
        assert fl.field(field.name).type == field.type
    tr = pq.read_table(run / "trajectories.parquet").schema
    assert tr.field("altitude").type == TRACKS_TRAJECTORY_EXTRAS.field("altitude").type
    resolved = load_scenario(run / "scenario.toml")
    assert resolved.airspace.origin is not None and resolved.airspace.origin.time == \
        "2020-09-13T12:26:40Z"
    assert len(pd.read_parquet(run / "mission_results.parquet")) == 1


def test_tracks_demand_needs_its_section():
    from uamsim.scenario import scenario_from_dict

    with pytest.raises(InputError, match=r"\[demand.tracks\]"):
        scenario_from_dict({"demand": {"model": "tracks"}})
    with pytest.raises(InputError, match="either file or sample"):
        scenario_from_dict({"demand": {"model": "tracks", "tracks": {}}})
    with pytest.raises(InputError, match="unknown length unit"):
        scenario_from_dict({"demand": {"model": "tracks", "tracks": {
            "file": "x.csv", "units": {"altitude": "furlong"}}}})


def test_epoch_millisecond_timestamps_are_one_line(tmp_path):
    """Review 1, 4: numeric times in milliseconds (1.6e12) were read as seconds and crashed in
    datetime (year 52,670 out of range, a traceback); a time a date cannot have is one line
    naming the file and the column, with the likely fix."""
    df = l_track().iloc[:120].copy()
    df["timestamp"] = df["timestamp"] * 1000.0
    result, out = _bad(tmp_path, "ms.csv", df)
    assert result.exit_code == 2, result.output
    line = result.output.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert "ms.csv: timestamp: 1.6e+12 is not a time in seconds" in line
    assert "epoch milliseconds? divide by 1000" in line
    assert not out.exists()


def test_resampling_beyond_the_size_limits_is_one_line(tmp_path):
    """Review 1, 12: a tracks run skipped the traffic stage's size limits. The L track flies
    from t = 100 s to 700 s: at dt = 1e-6 s that is 6e8 time steps, beyond the 1e8 limit of
    a simulated run (uamsim.traffic.limits.MAX_STEPS); refused before any row is made."""
    path = tmp_path / "track.csv"
    l_track().to_csv(path, index=False)
    scenario = tmp_path / "fine.toml"
    scenario.write_text('name = "fine"\n[traffic]\ndt = "1e-6 s"\n', encoding="utf-8")
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["tracks", str(path), "--scenario", str(scenario),
                                      "-o", str(out)])
    assert result.exit_code == 2, result.output
    line = result.output.strip()
    assert len(line.splitlines()) == 1
    assert "fine.toml: traffic.dt" in line and "6e+08 time steps" in line and "1e+08" in line
    assert not out.exists()


def test_tracks_into_a_folder_being_written_or_not_its_own(tmp_path):
    """Review 1, suggestion: `uamsim tracks` has --force and --wait like the other writers."""
    from uamsim.locks import exclusive

    path = tmp_path / "track.csv"
    l_track().to_csv(path, index=False)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    args = ["tracks", str(path), "-o", str(mine)]
    assert CliRunner().invoke(app, args).exit_code == 2  # not uamsim's: refused
    assert CliRunner().invoke(app, [*args, "--force"]).exit_code == 0
    assert (mine / "notes.txt").read_text() == "keep" and (mine / "flights.parquet").is_file()
    with exclusive(mine):
        result = CliRunner().invoke(app, args)
    assert result.exit_code == 2 and "--wait" in result.output
