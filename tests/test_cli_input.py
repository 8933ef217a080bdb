"""Bad input through the CLI: one line naming file and field, exit code 2, nothing written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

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
    extra, field, problem = CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(PAPER_OK.format(extra=extra))
    out = tmp_path / "run"
    res = run_cli("traffic", str(path), "-o", str(out), cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert str(path) in lines[0] and field in lines[0] and problem in lines[0]
    assert "Traceback" not in res.stderr
    assert not out.exists()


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
