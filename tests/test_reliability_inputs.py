"""Fault injection, inputs: every number validated at load time, before anything is written,
and blamed on the file and field that hold it; sizes this machine cannot run refused."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest
import tomli_w
from helpers import assert_bad_scenario_file
from reliability_helpers import invoke, one_line

from uamsim.resources import data_dir

PROFILE = tomllib.loads((data_dir("profiles") / "uber_elevate.toml").read_text("utf-8"))
SMALL = '[airspace]\nwidth = "10 km"\n[traffic.level]\nn_agents = 3\n[traffic.stop]\n' \
        'valid_flights = 3\n'


def _profile_with(tmp_path: Path, kind: str | None, field: str, value: object) -> Path:
    """The packaged profile with one field of the first segment of ``kind`` (None: a
    top-level field) set to ``value``."""
    data = copy.deepcopy(PROFILE)
    target = data if kind is None else next(s for s in data["segment"] if s["kind"] == kind)
    target[field] = value
    path = tmp_path / "prof.toml"
    path.write_text(tomli_w.dumps(data))
    return path


# ---------------------------------------------------------------- 4: the profile's numbers
# (segment kind or None, field, value, words of the field the error must name)
NAN = float("nan")
PROFILE_CASES = {
    "duration_nan": ("departure_terminal", "duration", NAN, "].duration"),
    "mu_nan": ("departure_terminal", "duration", {"mu": NAN}, "].duration"),
    "duration_overflow": ("departure_terminal", "duration", "1e400 s", "].duration"),
    "vs_end_inf": ("hover_climb", "vs_end", float("inf"), "segment[0].vs_end"),
    "start_altitude_nan": (None, "start_altitude", NAN, "start_altitude"),
    "cruise_speed_beyond_sound": ("cruise", "speed", "2000 mph", "].speed"),
    "altitude_beyond_bound": ("cruise", "altitude", "1e6 m", "].altitude"),
}


@pytest.mark.parametrize("case", sorted(PROFILE_CASES))
def test_non_finite_profile_number_blames_the_profile_file(tmp_path, case):
    kind, name, value, field = PROFILE_CASES[case]
    prof = _profile_with(tmp_path, kind, name, value)
    scen = tmp_path / "s.toml"
    scen.write_text(f'[dilation]\nprofile = "{prof}"\n' + SMALL)
    out = tmp_path / "run"
    one_line(invoke("run", scen, "-o", out), "prof.toml", field)
    assert not out.exists()


@pytest.mark.parametrize("override, field", [
    ("departure_terminal = { duration = nan }", "departure_terminal.duration"),
    ('departure_terminal = { duration = { mu = nan } }', "departure_terminal.duration"),
    ('departure_terminal = { duration = "1e400 s" }', "departure_terminal.duration"),
    ("start_altitude = inf", "start_altitude"),
])
def test_non_finite_override_blames_the_overrides(tmp_path, override, field):
    scen = tmp_path / "s.toml"
    scen.write_text(SMALL + f"[dilation.overrides]\n{override}\n")
    out = tmp_path / "run"
    line = one_line(invoke("run", scen, "-o", out), "s.toml", "dilation.overrides", field,
                    "finite")
    assert "uber_elevate" not in line
    assert not out.exists()


# ---------------------------------------------------------------- 6, 12: vertiports
def _ports(tmp_path: Path, csv: str, extra: str = "") -> Path:
    (tmp_path / "ports.csv").write_text(csv)
    path = tmp_path / "s.toml"
    path.write_text('[demand]\nmodel = "vertiports"\nvertiports_file = "ports.csv"\n' + extra)
    return path


def test_vertiports_csv_with_a_header_and_no_rows(tmp_path):
    out = tmp_path / "run"
    one_line(invoke("traffic", _ports(tmp_path, "name,x,y\n"), "-o", out), "ports.csv",
             "no vertiports")
    assert not out.exists()


def test_vertiports_csv_with_a_header_and_no_rows_in_a_sweep(tmp_path):
    _ports(tmp_path, "name,x,y\n")
    sweep = tmp_path / "sw.toml"
    sweep.write_text('base = "s.toml"\nstages = ["traffic"]\n[axes]\n'
                     '"traffic.level.n_agents" = [3, 4]\n')
    out = tmp_path / "out"
    one_line(invoke("sweep", sweep, "-o", out), "ports.csv", "no vertiports")
    assert not out.exists()


def _inline_ports(tmp_path: Path, second: str) -> Path:
    """A scenario listing vertiport A at the origin and ``second`` inline."""
    path = tmp_path / "inline.toml"
    path.write_text('[demand]\nmodel = "vertiports"\nvertiports = [{name = "A", x = 0, y = 0}, '
                    f"{second}]\n")
    return path


def test_duplicate_vertiport_names(tmp_path):
    path = _ports(tmp_path, "name,x,y\nA,0,0\nB,5000,0\nA,9000,9000\n")
    one_line(invoke("traffic", path, "-o", tmp_path / "run"), "ports.csv", "line 4",
             "'A' is used twice", "line 2")
    inline = _inline_ports(tmp_path, '{name = "A", x = 9000, y = 0}')
    one_line(invoke("traffic", inline, "-o", tmp_path / "run"), "inline.toml",
             "demand.vertiports[1].name", "used twice")
    assert not (tmp_path / "run").exists()


def test_vertiports_outside_the_airspace(tmp_path):
    path = _ports(tmp_path, "name,x,y\nA,0,0\nB,60 km,0\n", '[airspace]\nwidth = "50 km"\n')
    one_line(invoke("traffic", path, "-o", tmp_path / "run"), "ports.csv", "line 3",
             "'B'", "outside the airspace")
    inline = _inline_ports(tmp_path, '{name = "B", x = -10, y = 0}')
    one_line(invoke("traffic", inline, "-o", tmp_path / "run"), "inline.toml",
             "demand.vertiports[1]", "outside")
    assert not (tmp_path / "run").exists()


# ---------------------------------------------------------------- 7, 12: sizes and steps
BOUND_CASES = {
    "width_1e300": ("[airspace]\nwidth = 1e300\n", "airspace.width", "less than or equal"),
    "agents_1e9": ("[traffic.level]\nn_agents = 1e9\n", "traffic.level.n_agents", "memory"),
    "agents_1e6": ("[traffic.level]\nn_agents = 1000000\n", "traffic.level.n_agents",
                   "memory"),
    "dt_1e-9": ("[traffic]\ndt = 1e-9\n", "traffic.dt", "time steps"),
    "v_max_1e-9": ("[traffic]\nv_max = 1e-9\n", "traffic.v_max", "no flight could finish"),
    "poisson_1e12": ('[traffic.level]\nmode = "poisson"\ndepartures_per_hour = 1e12\n',
                     "traffic.level.departures_per_hour", "memory"),
    "dt_longer_than_run": ("[traffic]\ndt = 100\n[traffic.stop]\nduration = 50\n"
                           "valid_flights = 5\n", "traffic", "longer than the run"),
    "dt_longer_than_max_time": ("[traffic]\ndt = 100\n[traffic.stop]\nmax_time = 50\n",
                                "traffic", "longer than the run"),
}


@pytest.mark.parametrize("case", sorted(BOUND_CASES))
def test_sizes_beyond_the_limits_are_one_line_and_write_nothing(tmp_path, case):
    assert_bad_scenario_file(tmp_path, *BOUND_CASES[case], name="s.toml")  # not even
    # scenario.toml is written


def test_the_memory_limit_names_this_machine(tmp_path):
    from uamsim.traffic.limits import MEMORY_SHARE, machine_memory

    path = tmp_path / "s.toml"
    path.write_text("[traffic.level]\nn_agents = 1e9\n")
    line = one_line(invoke("traffic", path, "-o", tmp_path / "run"), "GB")
    assert f"{MEMORY_SHARE * machine_memory() / 1e9:,.3g} GB" in line


def test_size_estimate_is_a_lower_bound_of_a_real_run(tmp_path):
    """The estimate must never exceed what a run actually does (else it refuses wrongly)."""
    import numpy as np

    from uamsim.pipeline import run_pipeline
    from uamsim.scenario import scenario_from_dict
    from uamsim.traffic.demand import draw_od
    from uamsim.traffic.limits import estimate

    sc = scenario_from_dict({"airspace": {"width": "20 km"},
                             "traffic": {"level": {"n_agents": 10}, "stop":
                                         {"valid_flights": 20}}})
    o, d = draw_od(sc, np.arange(64))
    est = estimate(sc, np.hypot(*(d - o).T))
    summary = run_pipeline(sc, tmp_path / "run", ["traffic"])
    import pyarrow.parquet as pq

    rows = pq.ParquetFile(tmp_path / "run" / "trajectories.parquet").metadata.num_rows
    assert est.steps <= summary["traffic"]["steps"]
    assert est.rows <= rows
    flights = pq.ParquetFile(tmp_path / "run" / "flights.parquet").metadata.num_rows
    assert est.flights <= flights


def test_seed_beyond_the_store_column_is_refused(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(f"seed = {2**63}\n" + SMALL)
    one_line(invoke("traffic", path, "-o", tmp_path / "r"), "seed", "less than or equal")
    one_line(invoke("traffic", "-o", tmp_path / "r", "--seed", str(2**63)), "--seed", "2^63")
    assert not (tmp_path / "r").exists()


# ---------------------------------------------------------------- 7: progress output
def test_every_stage_reports_progress_while_it_runs(tmp_path, monkeypatch):
    """A stage without a progress bar of its own still prints a line every HEARTBEAT s."""
    import io

    from rich.console import Console

    from uamsim import pipeline
    from uamsim.scenario import scenario_from_dict

    monkeypatch.setattr(pipeline, "HEARTBEAT", 0.01)
    out = io.StringIO()
    console = Console(file=out, force_terminal=False, width=200)
    import uamsim.traffic.stage as traffic

    real = traffic.run

    def slow(sc, run_dir, con):  # runs until the heartbeat has spoken: no sleep, no clock
        while "still running" not in out.getvalue():
            pass
        return real(sc, run_dir, con)

    monkeypatch.setattr(traffic, "run", slow)
    sc = scenario_from_dict({"airspace": {"width": "10 km"},
                             "traffic": {"level": {"n_agents": 3}, "stop": {"valid_flights": 3}}})
    pipeline.run_pipeline(sc, tmp_path / "run", ["traffic"], console=console)
    assert "[1/1] traffic stage" in out.getvalue()
    assert "traffic stage still running" in out.getvalue()
