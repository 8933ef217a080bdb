"""Sweep files: expansion of axes, ranges, seeds and explicit runs; validation before running."""

from __future__ import annotations

import hashlib
import tomllib

import pytest
from helpers import write_sweep
from typer.testing import CliRunner

from uamsim.cli import app
from uamsim.dotted import set_path
from uamsim.errors import InputError
from uamsim.scenario import scenario_from_dict
from uamsim.sweep.spec import axis_values, flatten, load_sweep


def test_product_of_axes_times_seeds(tmp_path):
    f = write_sweep(tmp_path, 'stages = ["traffic"]\nseeds = 2\n[axes]\n'
                    '"traffic.level.n_agents" = [3, 5, 7]\n'
                    '"traffic.avoidance" = ["mvp", "straight"]\n')
    sw = load_sweep(f)
    assert len(sw.runs) == 3 * 2 * 2
    assert len({r.run_hash for r in sw.runs}) == 12
    combos = {(r.params["traffic.level.n_agents"], r.params["traffic.avoidance"], r.seed)
              for r in sw.runs}
    assert combos == {(n, a, s) for n in (3, 5, 7) for a in ("mvp", "straight") for s in (3, 4)}
    assert sw.columns == {"traffic.level.n_agents": "n_agents", "traffic.avoidance": "avoidance"}
    # each run's scenario carries its values, and its hash is the hash of its TOML
    for r in sw.runs:
        data = tomllib.loads(r.scenario_toml)
        assert data["traffic"]["level"]["n_agents"] == r.params["traffic.level.n_agents"]
        assert data["seed"] == r.seed
        assert r.run_hash == hashlib.sha256(r.scenario_toml.encode()).hexdigest()[:16]
    assert [r.run_hash for r in load_sweep(f).runs] == [r.run_hash for r in sw.runs]


def test_seed_list_set_and_explicit_runs(tmp_path):
    f = write_sweep(tmp_path, 'stages = ["traffic"]\nseeds = [11, 20]\n'
                    '[set]\n"traffic.stop.valid_flights" = 7\n'
                    '[axes.traffic]\ndt = [5, 10]\n'
                    '[[runs]]\n"traffic.avoidance" = "mvp"\n'
                    '[[runs]]\n"traffic.avoidance" = "straight"\n"traffic.v_max" = "50 mph"\n')
    sw = load_sweep(f)
    assert len(sw.runs) == 2 * 2 * 2
    assert {r.seed for r in sw.runs} == {11, 20}
    assert sw.axes == ["traffic.avoidance", "traffic.v_max", "traffic.dt"]
    for r in sw.runs:
        sc = scenario_from_dict(tomllib.loads(r.scenario_toml))
        assert sc.traffic.stop.valid_flights == 7
        if r.params["traffic.avoidance"] == "straight":
            assert sc.traffic.v_max == pytest.approx(50 * 0.44704)  # 1 mph = 0.44704 m/s
            assert r.params["traffic.v_max"] == pytest.approx(22.352)
        else:  # the base scenario's default speed
            assert sc.traffic.v_max == 45.0


def test_ranges_are_inclusive():
    f = "s.toml"
    assert axis_values({"start": 10, "stop": 50, "step": 10}, file=f, field="a") == \
        [10, 20, 30, 40, 50]
    assert axis_values({"start": 0.1, "stop": 0.3, "step": 0.1}, file=f, field="a") == \
        [0.1, 0.2, 0.3]
    assert axis_values({"start": 1.0, "stop": 0.0, "num": 3}, file=f, field="a") == \
        [1.0, 0.5, 0.0]
    assert axis_values({"start": 5, "stop": 1, "step": -2}, file=f, field="a") == [5, 3, 1]
    for bad in ({"start": 1, "stop": 5, "step": -1}, {"start": 1, "stop": 5},
                {"start": "1 km", "stop": 5, "step": 1}, [], "x"):
        with pytest.raises(InputError):
            axis_values(bad, file=f, field="a")


def test_flatten_and_set_path():
    assert flatten({"a": {"b": [1, 2], "c": {"start": 1, "stop": 3, "step": 1}}}) == \
        {"a.b": [1, 2], "a.c": {"start": 1, "stop": 3, "step": 1}}
    d = {"traffic": {"level": {"n_agents": 1}}, "seed": 1, "l": [{"x": 1}]}
    set_path(d, "traffic.level.n_agents", 9, file="f", field="x")
    set_path(d, "traffic.stop.valid_flights", 3, file="f", field="x")
    set_path(d, "l.0.x", 2, file="f", field="x")
    assert d == {"traffic": {"level": {"n_agents": 9}, "stop": {"valid_flights": 3}},
                 "seed": 1, "l": [{"x": 2}]}
    with pytest.raises(InputError, match="is a value, not a section"):
        set_path(d, "seed.x", 1, file="f", field="axes.seed.x")


def test_same_scenario_twice_is_one_run(tmp_path):
    f = write_sweep(tmp_path, 'stages = ["traffic"]\n[axes]\n'
                    '"traffic.min_separation" = [500, "500 m", "0.5 km", "600 m"]\n')
    sw = load_sweep(f)
    assert len(sw.runs) == 2 and sw.duplicates == 2
    assert sorted(r.params["traffic.min_separation"] for r in sw.runs) == [500.0, 600.0]


@pytest.mark.parametrize(("body", "field", "words"), [
    ('[axes]\n"traffic.level.n_agentz" = [1, 2]\n', "axes.traffic.level.n_agentz",
     "unknown field"),
    ('[axes]\n"traffic.level.n_agents" = [5, -1]\n', "axes.traffic.level.n_agents",
     "value -1"),
    ('[axes]\n"traffic.avoidance" = ["mvp", "warp"]\n', "axes.traffic.avoidance", "warp"),
    ('[axes]\n"traffic.v_min" = [0, 60]\n', "axes.traffic.v_min", "greater than v_max"),
    ('[axes]\n"seed" = [1, 2]\n', "axes.seed", "seeds"),
    ('[axes]\n"traffic.dt" = []\n', "axes.traffic.dt", "at least one value"),
    ('[set]\n"airspace.width" = -3\n', "set.airspace.width", "value -3"),
    ('stages = ["traffic", "teleport"]\n', "stages[1]", "unknown stage"),
    ('seeds = 0\n', "seeds", ">= 1"),
    ('colour = "red"\n', "colour", "unknown field"),
    ('[[runs]]\n"traffic.dt" = -1\n', "runs[0].traffic.dt", "value -1"),
])
def test_bad_sweep_is_input_error_naming_file_and_field(tmp_path, body, field, words):
    f = write_sweep(tmp_path, body)
    with pytest.raises(InputError) as err:
        load_sweep(f)
    assert err.value.file == str(f)
    assert err.value.field == field
    assert words in err.value.problem


def test_bad_sweep_via_cli_exit_2_and_nothing_written(tmp_path):
    f = write_sweep(tmp_path, 'stages = ["traffic"]\n[axes]\n"traffic.level.n_agents" = [5, 0]\n')
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["sweep", str(f), "-o", str(out)])
    assert res.exit_code == 2
    assert "sweep.toml: axes.traffic.level.n_agents" in res.output
    assert "Traceback" not in res.output
    assert not out.exists()


def test_missing_base_scenario(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "no_such_scenario"\n')
    with pytest.raises(InputError) as err:
        load_sweep(f)
    assert err.value.field == "base"


def test_packaged_sweep_loads():
    sw = load_sweep("paper_density", check=False)
    assert len(sw.runs) > 1
    assert "traffic" in sw.stages and "report" not in sw.stages


@pytest.mark.parametrize(("body", "field", "words"), [
    # Review 1, 7: checked at load, before any run (they were checked only after every run,
    # and named as the CLI's --metric / --x)
    ('stages = ["traffic"]\n[figures]\nmetrics = ["feasible_share"]\n', "figures.metrics[0]",
     "the evaluation stage, which this sweep does not run"),
    ('stages = ["traffic"]\n[figures]\nmetrics = ["los_per_flight_hour", "warp_factor"]\n',
     "figures.metrics[1]", "unknown metric 'warp_factor'"),
    ('stages = ["traffic"]\n[figures]\nmetrics = ["flights_summary.colour"]\n',
     "figures.metrics[0]", "has no column 'colour'"),
    ('stages = ["traffic"]\n[figures]\nx = "traffic.dt"\n', "figures.x", "not a swept axis"),
    # every run starts in a new folder: the stages must chain from traffic
    ('stages = ["evaluation"]\n', "stages", "does not start with the traffic stage"),
    ('stages = ["traffic", "evaluation"]\n', "stages", "add 'dilation'"),
])
def test_figures_and_stages_are_checked_at_load(tmp_path, body, field, words):
    f = write_sweep(tmp_path, body)
    with pytest.raises(InputError) as err:
        load_sweep(f, check=False)
    assert (err.value.file, err.value.field) == (str(f), field)
    assert words in err.value.problem


def test_figures_naming_a_swept_axis_and_recorded_metrics_load(tmp_path):
    f = write_sweep(tmp_path, 'stages = ["traffic"]\n[axes]\n"traffic.level.n_agents" = [3, 4]'
                    '\n[figures]\nmetrics = ["los_per_flight_hour", "flights_summary.'
                    'actual_length"]\nx = "n_agents"\n')
    assert len(load_sweep(f, check=False).runs) == 2


def test_a_sweep_of_too_many_runs_is_refused_at_once(tmp_path):
    """Review 1, 7: seeds = 1e8 built 10^8 runs (4 GB, no output); the count is checked
    before any run is planned: one line, exit 2, nothing written."""
    f = write_sweep(tmp_path, 'stages = ["traffic"]\nseeds = 100000000\n')
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["sweep", str(f), "-o", str(out)])
    assert res.exit_code == 2, res.output
    assert "100,000,000 runs" in res.output and "at most 100,000" in res.output
    assert not out.exists()
    f = write_sweep(tmp_path, 'stages = ["traffic"]\nseeds = 5\n[axes]\n'
                    '"traffic.level.n_agents" = {start = 1, stop = 100000, step = 1}\n')
    with pytest.raises(InputError, match="500,000 runs"):
        load_sweep(f)


def test_compare_of_too_many_runs_or_a_repeated_value_is_refused(tmp_path):
    scenario = tmp_path / "tiny.toml"
    write_sweep(tmp_path, "")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["compare", str(scenario), "--vary",
                                   "traffic.avoidance=mvp,straight", "--seeds", "100000000",
                                   "-o", str(out)])
    assert res.exit_code == 2 and "200,000,000 runs" in res.output, res.output
    # the same value twice ran the same runs twice (identical rows)
    res = CliRunner().invoke(app, ["compare", str(scenario), "--vary",
                                   "traffic.avoidance=mvp,straight,mvp", "-o", str(out)])
    assert res.exit_code == 2 and "'mvp' is given twice" in res.output, res.output
    assert not out.exists()
