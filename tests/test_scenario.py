"""Scenario files: units, defaults, round trip of the resolved scenario, vertiport CSV."""

from __future__ import annotations

import pytest

from uamsim.errors import InputError
from uamsim.scenario import load_scenario, scenario_from_dict


def test_paper_scenario_in_si():
    sc = load_scenario()
    assert sc.name == "paper"
    assert sc.airspace.width == sc.airspace.height == 50_000.0
    assert sc.traffic.v_max == pytest.approx(45.0, rel=1e-4)
    assert sc.traffic.min_separation == 500.0 and sc.traffic.sensing_radius == 5000.0
    assert sc.traffic.level.n_agents == 50 and sc.traffic.stop.valid_flights == 100


def test_resolved_round_trip(tmp_path):
    sc = load_scenario()
    path = tmp_path / "resolved.toml"
    sc.write(path)
    again = load_scenario(path)
    assert again.model_dump() == sc.model_dump()


def test_vertiports_from_csv(tmp_path):
    (tmp_path / "ports.csv").write_text("name,x,y,weight\nA,0,0,1\nB,10 km,0,3\n")
    (tmp_path / "s.toml").write_text('[demand]\nmodel = "vertiports"\n'
                                     'vertiports_file = "ports.csv"\n')
    sc = load_scenario(tmp_path / "s.toml")
    assert [(p.name, p.x, p.weight) for p in sc.demand.vertiports] == [
        ("A", 0.0, 1.0), ("B", 10_000.0, 3.0)]


def test_bad_vertiport_csv(tmp_path):
    (tmp_path / "ports.csv").write_text("name,x,y\nA,0,0\nB,ten,0\n")
    (tmp_path / "s.toml").write_text('[demand]\nmodel = "vertiports"\n'
                                     'vertiports_file = "ports.csv"\n')
    with pytest.raises(InputError, match=r"ports.csv: line 3: x"):
        load_scenario(tmp_path / "s.toml")


@pytest.mark.parametrize("path", ["evaluation.continue_after_failure",
                                  "traffic.record_trajectories", "report.replay",
                                  "dilation.randomize"])
def test_boolean_settings_take_only_true_or_false(path):
    """Review 1, suggestion: "yes", "no" or 1 were read as booleans (pydantic's lax mode);
    a setting that is true or false takes only TOML's true and false."""
    from uamsim.dotted import set_path

    for value in ("yes", "no", 1, "true"):
        data: dict = {}
        set_path(data, path, value, file="test", field=path)
        with pytest.raises(InputError) as err:
            scenario_from_dict(data)
        assert err.value.field == path and "valid boolean" in err.value.problem
    data = {}
    set_path(data, path, False, file="test", field=path)
    scenario_from_dict(data)


def test_a_sweep_files_boolean_is_strict_too(tmp_path):
    from helpers import write_sweep

    from uamsim.sweep.spec import load_sweep

    with pytest.raises(InputError) as err:
        load_sweep(write_sweep(tmp_path, 'stages = ["traffic"]\nkeep_run_dirs = "no"\n'))
    assert err.value.field == "keep_run_dirs"
