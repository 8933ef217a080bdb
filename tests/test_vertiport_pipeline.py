"""The vertiport model through the pipeline: measured terminal times and elevations in the
dilation, the atmosphere at the vertiport's elevation, holds against the reserve (Table 2),
the report's vertiport panel, the packaged city example, and the paper run unchanged."""

from __future__ import annotations

import hashlib
import json
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import same_fingerprint, table_fingerprint
from vertiport_helpers import departures, hand_scenario

from uamsim.compare import compare, parse_vary
from uamsim.dilation.dilate import dilate
from uamsim.io import read_table
from uamsim.performance.solver.evaluate import evaluate
from uamsim.pipeline import run_pipeline
from uamsim.report import build_report
from uamsim.scenario import load_scenario, scenario_from_dict
from uamsim.traffic import simulate
from uamsim.vehicles.overrides import scenario_vehicle

V_STALL = 37.29  # m/s; any fixed stall speed: the profile's speeds follow it


def test_dilation_uses_the_measured_terminal_times():
    # the hand-worked run of test_terminal: holds 0, 71 and 142 s at P (arrival procedure
    # 51 s by default); O has no pads, so the departure terminal keeps the profile's draw
    r = simulate(scenario_from_dict(hand_scenario([0, 20, 40])))
    res = dilate(r.trajectories, r.flights, "uber_elevate", V_STALL, seed=5)
    seg = res.segments.set_index(["mission_id", "segment"])
    fl = r.flights.set_index("flight_id")
    for m, f in fl.iterrows():
        arr = seg.loc[(m, "arrival_terminal")]
        hold = f["arrival"] - f["hold_start"] if np.isfinite(f["hold_start"]) else 0.0
        # the arrival terminal = the traffic's hold (to the 2D arrival) + the procedure
        assert arr["t_end"] - arr["t_start"] == pytest.approx(hold + 51.0, abs=1e-9)
        # so the mission reaches the pad as the traffic's flight does, plus the descent
        decel = seg.loc[(m, "decel_descent")]
        assert arr["t_end"] == pytest.approx(
            f["arrival"] + (decel["t_end"] - decel["t_start"]) + 51.0, abs=1e-9)
        cruise = res.segments[(res.segments["mission_id"] == m)
                              & (res.segments["segment"] == "cruise")]
        if np.isfinite(f["hold_start"]):  # the hold is cut out of the cruise
            assert cruise["t_end"].max() == pytest.approx(f["hold_start"])
        dep = seg.loc[(m, "departure_terminal")]
        assert 42.0 <= dep["t_end"] - dep["t_start"] <= 60.0  # the draw: 51 +- 9 s
    assert res.summary["held_missions"] == 2
    assert res.summary["terminal_departures"] == 0


def test_elevations_set_the_datum_and_the_cruise_above_the_higher_vertiport():
    data = hand_scenario([0], pad={"elevation": "1000 m"})
    r = simulate(scenario_from_dict(data))
    seg = dilate(r.trajectories, r.flights, "uber_elevate", V_STALL, seed=5,
                 randomize=False).segments.set_index("segment")
    cruise_ft = 1500 * 0.3048
    assert seg.loc["hover_climb", "elevation"] == 0.0          # O: sea level
    assert seg.loc["hover_descent", "elevation"] == 1000.0     # P: 1000 m
    assert seg.loc["cruise", "alt_start"].min() == pytest.approx(cruise_ft + 1000.0)
    # the cruise above O's datum is the decel descent's start above P's: 1000 m lower
    assert seg.loc["decel_descent", "alt_start"] == pytest.approx(cruise_ft)
    assert seg.loc["hover_descent", "alt_end"] == 0.0


def test_the_atmosphere_is_taken_at_the_altitude_above_sea_level():
    # flying a segment 2000 m above a datum at sea level and 500 m above a datum at 1500 m
    # must give the same physics, and timeseries.altitude_msl says where it was flown
    r = simulate(scenario_from_dict(hand_scenario([0], pad={"elevation": "1500 m"})))
    sc = scenario_from_dict(hand_scenario([0]))
    seg = dilate(r.trajectories, r.flights, "uber_elevate", V_STALL, seed=5).segments
    shifted = seg.drop(columns="elevation").assign(
        alt_start=seg["alt_start"] + seg["elevation"], alt_end=seg["alt_end"] + seg["elevation"])
    vehicle = scenario_vehicle(sc)
    a = evaluate(seg, vehicle).timeseries
    b = evaluate(shifted, vehicle).timeseries
    np.testing.assert_allclose(a["power"], b["power"], rtol=1e-9)
    np.testing.assert_allclose(a["altitude_msl"], b["altitude"], rtol=1e-12, atol=1e-9)
    assert (a["altitude_msl"] - a["altitude"]).max() == pytest.approx(1500.0)


@pytest.fixture(scope="module")
def queued_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Twenty flights 20 s apart into one pad (holds of up to about 20 min), through traffic,
    dilation and evaluation."""
    run = tmp_path_factory.mktemp("queued")
    sc = scenario_from_dict(hand_scenario([20.0 * k for k in range(20)]))
    run_pipeline(sc, run, ["traffic", "dilation", "evaluation"])
    return run


def test_long_holds_use_up_the_reserve(queued_run):
    fl = read_table(queued_run / "flights.parquet").set_index("flight_id")
    mr = read_table(queued_run / "mission_results.parquet").set_index("mission_id")
    hold = fl.loc[mr.index, "hold_time"]
    assert hold.max() > 15 * 60
    # same route, same profile draws aside: the longer the hold, the less reserve is left
    order = hold.sort_values(kind="stable").index
    reserve = mr.loc[order, "margin_reserve"].to_numpy()
    assert np.corrcoef(hold.loc[order], reserve)[0, 1] < -0.95
    assert mr.loc[hold.idxmin(), "feasible"]
    # and the longest holds fail on the reserve, as Table 2 then shows
    worst = mr.loc[hold.nlargest(3).index]
    assert (worst["reason"] == "reserve").all() and not worst["feasible"].any()


def test_report_has_the_vertiport_panel(queued_run):
    sc = load_scenario(queued_run / "scenario.toml")
    sc.report.dpi = 50  # the figures' resolution is not what is tested
    summary = build_report(queued_run, sc)
    assert "vertiport_panel" in summary["figures"]
    html = (queued_run / "report" / "index.html").read_text()
    assert "id='vertiports'" in html and "Vertiports (terminal model)" in html
    replay = (queued_run / "report" / "replay.html").read_text()
    assert '"terminals":[{"name":"P"' in replay


def test_city_example_capacity_study_in_one_command(tmp_path):
    sc = load_scenario("city_example")
    assert {p.name for p in sc.demand.vertiports} >= {"JFK", "WorldTradeCenter"}
    table = compare(sc, parse_vary(["vertiports.JFK.pads=1,2"]), [sc.seed], tmp_path,
                    stages=["traffic"])
    assert table["pads"].tolist() == ["1", "2"]
    one, two = table.iloc[0], table.iloc[1]
    # the same demand: one pad at JFK holds longer than two
    assert one["vertiport_hold_mean"] > two["vertiport_hold_mean"]
    md = (tmp_path / "compare.md").read_text()
    assert "mean hold (s)" in md and "landings / h" in md
    ports = read_table(tmp_path / "runs" / "pads-1-seed2019" / "vertiports.parquet")
    assert ports.set_index("vertiport").loc["JFK", "pads"] == 1


# --- the paper scenario without a vertiport model: its tables as main made them (content
# hashes of every column, computed at main ad7854c; a change to traffic, dilation or
# evaluation that moves the paper run must regenerate them with this file's digest())
PAPER = {
    "flights": "0dd608966e27b5ac", "trajectories": "69c3021c482e476c",
    "los_events": "eff3f0483892c2fe",
}
#: the later stages' tables of the same run (before the vertiports: its digests were segments
#: cd90309059ac4a46, waypoints3d 7e90189c7e81c4ab, timeseries c4dd0d9efff47bb5,
#: segment_results 68656d3102f05758, mission_results 673356fbc552942a), as fingerprints
PAPER_FINGERPRINT = Path(__file__).parent / "data" / "paper_run_fingerprint.json"


def digest(path: Path) -> str:
    """A hash of a table's column names, types and values (not of the file's bytes, which
    carry the writer's version)."""
    t = pq.read_table(path)
    h = hashlib.sha256()
    for name in t.column_names:
        col = t.column(name).combine_chunks()
        h.update(name.encode() + b"\0" + str(col.type).encode() + b"\0")
        a = col.to_numpy(zero_copy_only=False)
        if a.dtype == object:
            h.update("\0".join("" if v is None else str(v) for v in a).encode())
        else:
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def test_paper_scenario_tables_unchanged(tmp_path):
    run_pipeline(load_scenario("paper"), tmp_path, ["traffic", "dilation", "evaluation"])
    # the traffic's tables bit for bit (IEEE-exact arithmetic); the later stages' (whose
    # sin/cos/exp differ in their last bits between CPUs) by fingerprint, within 1e-9
    assert {name: digest(tmp_path / f"{name}.parquet") for name in PAPER} == PAPER
    want = json.loads(PAPER_FINGERPRINT.read_text())
    for name in ("segments", "waypoints3d", "timeseries", "segment_results", "mission_results"):
        same_fingerprint(table_fingerprint(read_table(tmp_path / f"{name}.parquet")),
                         want[name])
    for name in ("vertiports", "vertiport_queues", "pad_operations"):
        assert not (tmp_path / f"{name}.parquet").exists()
    scenario = tomllib.loads((tmp_path / "scenario.toml").read_text())
    assert scenario["demand"]["model"] == "perimeter"
    assert list(pd.read_parquet(tmp_path / "flights.parquet").columns)[-1] == \
        "heading_reversals"


def test_an_elevation_alone_keeps_the_traffic_and_the_draws():
    # no pads: no terminal model (the traffic as without vertiport fields), but the flights
    # carry the elevations and the dilation measures altitudes from them
    ports = [{"name": "Low", "x": 2000, "y": 2000},
             {"name": "High", "x": 18000, "y": 2000, "elevation": "600 m"}]
    base = {"seed": 4, "airspace": {"width": "20 km"},
            "demand": {"model": "vertiports", "vertiports": ports},
            "traffic": {"level": {"n_agents": 4}, "stop": {"valid_flights": 6}}}
    plain = simulate(scenario_from_dict({**base, "demand": {
        "model": "vertiports", "vertiports": [{k: v for k, v in p.items() if k != "elevation"}
                                              for p in ports]}}))
    r = simulate(scenario_from_dict(base))
    assert r.vertiports is None and r.pad_operations is None
    pd.testing.assert_frame_equal(r.trajectories, plain.trajectories)
    fl = r.flights
    assert set(fl["destination_elevation"].dropna()) == {600.0}
    assert fl["arrival_procedure"].isna().all()
    seg = dilate(r.trajectories, fl, "uber_elevate", V_STALL, seed=5).segments
    term = seg[seg["segment"] == "arrival_terminal"]
    assert term["t_end"].sub(term["t_start"]).between(42.0, 60.0).all()  # still drawn
    to_high = fl.loc[fl["destination_vertiport"] == "High", "flight_id"]
    assert (seg.loc[seg["mission_id"].isin(to_high) & (seg["segment"] == "hover_descent"),
                    "elevation"] == 600.0).all()


@pytest.mark.parametrize(("procedure", "expect"), [("37 s", 37.0), (None, 51.0)])
def test_departure_terminal_at_an_origin_with_pads_is_its_procedure(procedure, expect):
    # three departures from P (one pad: they leave at 0, 42, 84 s) to O (no pads). P's
    # departure terminal is its departure_procedure (given, or the 51 s default), with no
    # draw: the same for every mission and every seed; O's arrival terminal keeps the draw
    port = {"pads": 1} | ({} if procedure is None else {"departure_procedure": procedure})
    r = simulate(scenario_from_dict(departures(port)))
    assert r.flights["actual_departure"].tolist() == [0.0, 42.0, 84.0]
    arrivals = []
    for seed in (5, 6):
        res = dilate(r.trajectories, r.flights, "uber_elevate", V_STALL, seed=seed)
        seg = res.segments.set_index(["mission_id", "segment"])
        for m, f in r.flights.set_index("flight_id").iterrows():
            dep = seg.loc[(m, "departure_terminal")]
            assert dep["t_end"] - dep["t_start"] == pytest.approx(expect, abs=1e-9)
            # the cruise (and the 2D flight) starts when the traffic let it leave the pad
            assert seg.loc[(m, "accel_climb"), "t_end"] == pytest.approx(f["actual_departure"])
            arr = seg.loc[(m, "arrival_terminal")]
            arrivals.append(arr["t_end"] - arr["t_start"])
        assert res.summary["terminal_departures"] == 3
        assert res.summary["terminal_arrivals"] == 0
    assert all(42.0 <= a <= 60.0 for a in arrivals)  # the draw: 51 +- 9 s
    assert arrivals[:3] != arrivals[3:]  # and it is one: the seeds differ
