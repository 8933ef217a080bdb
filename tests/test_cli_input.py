"""Bad input through the CLI: one line naming file and field, exit code 2, nothing written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from helpers import assert_bad_scenario_file, assert_one_line_error, invoke

PAPER_OK = """
name = "t"
[airspace]
width = "20 km"
[traffic]
{extra}
[traffic.level]
n_agents = 5
[traffic.stop]
valid_flights = 3
"""

CASES = {
    "unknown_field": ('speedy = 3', "traffic.speedy", "unknown field"),
    "wrong_type": ('dt = "fast"', "traffic.dt", "cannot read"),
    "negative_separation": ('min_separation = -500', "traffic.min_separation", "greater than 0"),
    "vmin_gt_vmax": ('v_min = "50 m/s"\nv_max = "40 m/s"', "traffic", "v_min"),
    "bad_unit": ('v_max = "45 furlongs"', "traffic.v_max", "unknown speed unit"),
    "bad_avoidance": ('avoidance = "magic"', "traffic.avoidance", "unknown avoidance"),
}


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uamsim.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scenario(tmp_path, case):
    """In this process (typer's runner: the same command, its stderr and exit code)."""
    from typer.testing import CliRunner

    from uamsim.cli import app

    extra, field, problem = CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(PAPER_OK.format(extra=extra))
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["traffic", str(path), "-o", str(out)])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert str(path) in lines[0] and field in lines[0] and problem in lines[0]
    assert "Traceback" not in res.stderr
    assert isinstance(res.exception, SystemExit)  # the exit code, not an exception escaping
    assert not out.exists()


def test_bad_scenario_in_a_real_process(tmp_path):
    """The same through ``python -m uamsim.cli``: one line on stderr, no traceback."""
    extra, field, problem = CASES["bad_avoidance"]
    path = tmp_path / "bad.toml"
    path.write_text(PAPER_OK.format(extra=extra))
    res = run_cli("traffic", str(path), "-o", str(tmp_path / "run"), cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and problem in lines[0], res.stderr
    assert not (tmp_path / "run").exists()


def test_missing_file(tmp_path):
    res = run_cli("run", str(tmp_path / "nope.toml"), "-o", str(tmp_path / "r"), cwd=tmp_path)
    assert res.returncode == 2
    assert "nope.toml" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_unparsable_toml(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[traffic\ndt = 3\n")
    res = run_cli("traffic", str(path), "-o", str(tmp_path / "r"), cwd=tmp_path)
    assert res.returncode == 2
    assert "broken.toml" in res.stderr and "not valid TOML" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_good_scenario_writes_run(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(PAPER_OK.format(extra=""))
    out = tmp_path / "run"
    res = run_cli("traffic", str(path), "-o", str(out), "--seed", "4", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for name in ("flights.parquet", "trajectories.parquet", "los_events.parquet",
                 "scenario.toml", "summary.json"):
        assert (out / name).is_file()
    assert "seed = 4" in (out / "scenario.toml").read_text()
    assert not list(out.glob(".*.tmp"))


# more bad input, in-process (typer's CliRunner; stderr separate): each case is a whole
# scenario file, the field the line must name and the words of the problem
WHOLE_FILES = {
    "zero_agents": ("[traffic.level]\nn_agents = 0\n", "traffic.level.n_agents", "greater than 0"),
    "negative_width": ('[airspace]\nwidth = "-5 km"\n', "airspace.width", "greater than 0"),
    "unknown_section": ("[climate]\nwind = 3\n", "climate", "unknown field"),
    "infinite_speed": ("[traffic]\nv_max = inf\n", "traffic.v_max", "finite"),
    "nan_rate": ('[traffic.level]\nmode = "poisson"\ndepartures_per_hour = nan\n',
                 "traffic.level.departures_per_hour", "finite"),
    "demand_too_short": ('[airspace]\nwidth = "1 km"\n[demand]\nmin_distance = "2 km"\n',
                         "demand.min_distance", "farther apart than 2000 m"),
    "vertiports_too_close": ('[demand]\nmodel = "vertiports"\nvertiports = [{name = "a", x = 0, '
                             'y = 0}, {name = "b", x = 300, y = 0}]\n', "demand.min_distance",
                             "farthest possible pair is 300 m apart"),
}


@pytest.mark.parametrize("case", sorted(WHOLE_FILES))
def test_bad_whole_scenario_file(tmp_path, case):
    assert_bad_scenario_file(tmp_path, *WHOLE_FILES[case], command="traffic")


def test_vertiport_csv_bad_row(tmp_path):
    (tmp_path / "ports.csv").write_text("name,x,y\nA,0,0\nB,5 km,0\nC,north,3000\n")
    path = tmp_path / "s.toml"
    path.write_text('[demand]\nmodel = "vertiports"\nvertiports_file = "ports.csv"\n')
    out = tmp_path / "run"
    res = invoke("traffic", str(path), "-o", str(out))
    assert_one_line_error(res, "ports.csv", "line 4: x", "cannot read 'north'")
    assert not out.exists()


@pytest.mark.parametrize("command", [["traffic"], ["run"], ["run", "--from", "traffic"]])
def test_negative_seed(tmp_path, command):
    out = tmp_path / "run"
    if "--from" in command:  # an existing run directory: its scenario is re-read
        out.mkdir()
        (out / "scenario.toml").write_text('name = "x"\n')
    res = invoke(*command, "-o", str(out), "--seed", "-1")
    assert_one_line_error(res, "--seed", "must be >= 0")
    if "--from" in command:
        assert [p.name for p in out.iterdir()] == ["scenario.toml"]
    else:
        assert not out.exists()


def test_scenario_is_a_directory(tmp_path):
    (tmp_path / "sc.toml").mkdir()
    out = tmp_path / "run"
    res = invoke("traffic", str(tmp_path / "sc.toml"), "-o", str(out))
    assert_one_line_error(res, "sc.toml", "is a directory")
    assert not out.exists()


@pytest.mark.parametrize("content, words", [
    (b"name,x,y\nA,0,0\nB,5000,0,7\n", ("line 3", "more values than columns")),
    (b"\xff\xfename,x,y\n", ("not UTF-8 text",)),
])
def test_vertiport_csv_unreadable(tmp_path, content, words):
    (tmp_path / "ports.csv").write_bytes(content)
    path = tmp_path / "s.toml"
    path.write_text('[demand]\nmodel = "vertiports"\nvertiports_file = "ports.csv"\n')
    out = tmp_path / "run"
    assert_one_line_error(invoke("traffic", str(path), "-o", str(out)), "ports.csv", *words)
    assert not out.exists()


def test_vertiport_csv_with_byte_order_mark(tmp_path):
    from uamsim.scenario import load_scenario

    # as a spreadsheet saves "CSV UTF-8": the first column is still 'name'
    (tmp_path / "ports.csv").write_bytes(b"\xef\xbb\xbfname,x,y\nA,0,0\nB,5 km,0\n")
    path = tmp_path / "s.toml"
    path.write_text('[demand]\nmodel = "vertiports"\nvertiports_file = "ports.csv"\n')
    ports = load_scenario(path).demand.vertiports
    assert [(p.name, p.x, p.y) for p in ports] == [("A", 0.0, 0.0), ("B", 5000.0, 0.0)]


def test_run_dir_is_an_existing_file(tmp_path):
    (tmp_path / "taken").write_text("mine")
    res = invoke("traffic", "-o", str(tmp_path / "taken"))
    assert_one_line_error(res, "taken", "not a directory")
    assert (tmp_path / "taken").read_text() == "mine"
