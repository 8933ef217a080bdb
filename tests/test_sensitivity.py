"""``uamsim sensitivity``: each input moved -/+ step, verdicts compared with the baseline; the
counts are checked against an independent re-evaluation of each perturbed vehicle."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from hand_calc import forward_design, lift_design, sizing_voltage_by_hand
from rich.console import Console
from typer.testing import CliRunner

from uamsim import sensitivity as S
from uamsim.cli import app
from uamsim.errors import InputError
from uamsim.io import read_table
from uamsim.performance.solver.evaluate import evaluate
from uamsim.performance.stage import vehicle_of
from uamsim.pipeline import _remove_stale, run_pipeline
from uamsim.report import sensitivity as sensitivity_report
from uamsim.report.display import DisplayUnits
from uamsim.report.figures import available, write_figures
from uamsim.report.html import render_index
from uamsim.report.stage import REPORT_FIGURES
from uamsim.report.tables import load_run
from uamsim.scenario import load_scenario, scenario_from_dict
from uamsim.vehicles import load_vehicle, load_vehicle_file

LB = 0.45359237
#: a small run: 8 agents in 50 km, 12 valid flights (about 35 missions of up to 80 km, the
#: longer ones infeasible: they come back short of the 20-min reserve)
SMALL = {"name": "small", "seed": 7, "airspace": {"width": "50 km"},
         "traffic": {"level": {"n_agents": 8}, "stop": {"valid_flights": 12}},
         "report": {"replay": False}}
INPUTS = ["forward_motor_voltage", "cell_resistance", "takeoff_mass", "forward_motor_losses",
          "lift_motor_voltage", "lift_motor_continuous"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("run")
    run_pipeline(scenario_from_dict(SMALL), d, ["traffic", "dilation", "evaluation"])
    return d


@pytest.fixture(scope="module")
def result(run_dir: Path) -> S.SensitivityResult:
    sc = load_scenario(run_dir / "scenario.toml")
    return S.sensitivity(sc, run_dir, step=0.1, inputs=S.select_inputs(INPUTS))


def _copy(run_dir: Path, dest: Path) -> Path:
    shutil.copytree(run_dir, dest)
    return dest


def _flips(base: pd.DataFrame, var: pd.DataFrame) -> tuple[int, int, int]:
    b = base.set_index("mission_id")["feasible"]
    v = var.set_index("mission_id")["feasible"].reindex(b.index)
    return int(v.sum()), int((~b & v).sum()), int((b & ~v).sum())


def test_baseline_row_is_the_run(run_dir, result):
    t = result.table
    base = t[t["direction"] == 0]
    assert len(base) == 1
    mr = read_table(run_dir / "mission_results.parquet")
    assert base["feasible"].iloc[0] == mr["feasible"].sum()
    assert base["n_missions"].iloc[0] == len(mr)
    assert (base[["to_feasible", "to_infeasible"]].to_numpy() == 0).all()
    # the run has feasible and infeasible missions (the 20-min reserve on the longer ones), so
    # there is something to flip both ways
    assert 0 < mr["feasible"].sum() < len(mr)


def test_perturbed_values_by_hand(result):
    t = result.table.set_index(["input", "direction"])
    cora = load_vehicle("lift_cruise_cora")
    # the lift motors are sized by the rule "min_soc_bus": at the loaded bus at the battery
    # floor with the group at its design power (tests/hand_calc.py, about 393 V); the input
    # moves that voltage, and the continuous rating left to its default, the design-point
    # current P_d / (eta V) (about 56 A)
    d = lift_design(cora)
    v_lift = sizing_voltage_by_hand(cora, d["p_d"], cora.lift_group)
    i_lift = d["p_d"] / (0.85 * v_lift)
    assert 385 < v_lift < 400 and 50 < i_lift < 60
    for name, value in (("lift_motor_voltage", v_lift), ("lift_motor_continuous", i_lift)):
        assert t.loc[(name, -1), "baseline_value"] == pytest.approx(value, rel=1e-4)
        assert t.loc[(name, -1), "value"] == pytest.approx(0.9 * value, rel=1e-4)
        assert t.loc[(name, 1), "value"] == pytest.approx(1.1 * value, rel=1e-4)
    # the forward motor too: the propeller's design point 3054 N at 110 mph, 1000 ft, FM 0.88
    f = forward_design(cora)
    v_fwd = sizing_voltage_by_hand(cora, f["p_d"], cora.forward_group)
    assert t.loc[("forward_motor_voltage", 1), "value"] == pytest.approx(1.1 * v_fwd, rel=1e-4)
    assert any(n.startswith("forward_motor_voltage:") and "'min_soc_bus'" in n
               for n in result.notes)
    # cell DC resistance 20 mohm: +10 % = 22 mohm
    assert t.loc[("cell_resistance", 1), "value"] == pytest.approx(0.022)
    assert t.loc[("cell_resistance", 1), "path"] == "battery.cell.dc_resistance"
    # losses 1 - 0.95 = 0.05 moved by -/+10 %: efficiency 1 - 0.045 = 0.955, 1 - 0.055 = 0.945
    assert t.loc[("forward_motor_losses", -1), "value"] == pytest.approx(0.955)
    assert t.loc[("forward_motor_losses", 1), "value"] == pytest.approx(0.945)
    assert t.loc[("takeoff_mass", 1), "value"] == pytest.approx(2450 * LB * 1.1)
    assert t.loc[("takeoff_mass", 1), "path"] == "mass.takeoff, mass.empty, mass.payload"


def _hand_value(name: str, cora) -> tuple[str, float]:
    """(the override path, the baseline value worked out here) of an input on the Cora."""
    if name == "forward_motor_voltage":
        f = forward_design(cora)
        return ("rotors.propeller.motor.nominal_voltage",
                sizing_voltage_by_hand(cora, f["p_d"], cora.forward_group))
    if name == "lift_motor_continuous":
        d = lift_design(cora)
        volts = sizing_voltage_by_hand(cora, d["p_d"], cora.lift_group)
        return "rotors.lift.motor.continuous_current", d["p_d"] / (0.85 * volts)
    if name == "cell_resistance":
        return "battery.cell.dc_resistance", 0.020     # the cell file: 20 mohm
    return "rotors.propeller.motor.efficiency", 0.95   # forward_motor_losses


@pytest.mark.parametrize("name", ["forward_motor_voltage", "cell_resistance",
                                  "forward_motor_losses", "lift_motor_continuous"])
def test_flips_equal_an_independent_reevaluation(run_dir, result, name):
    # independently: the scenario's own [vehicle.overrides] with the value computed here,
    # the run's segments evaluated on that vehicle, verdicts compared mission by mission
    cora = load_vehicle("lift_cruise_cora")
    base_mr = read_table(run_dir / "mission_results.parquet")
    segments = read_table(run_dir / "segments.parquet")
    path, value = _hand_value(name, cora)
    for direction in (-1, 1):
        if name == "forward_motor_losses":
            new = 1 - (1 - value) * (1 + 0.1 * direction)
        else:
            new = value * (1 + 0.1 * direction)
        sc = load_scenario(run_dir / "scenario.toml")
        sc.vehicle.overrides = {path: new}
        mr = evaluate(segments, vehicle_of(sc), sc.evaluation).mission_results
        row = result.table[(result.table["input"] == name)
                           & (result.table["direction"] == direction)].iloc[0]
        # the model's resolved value agrees with the hand one to 1e-4 (above); the verdicts of
        # a variant flown at the hand value must then be the table's
        assert row["value"] == pytest.approx(new, rel=1e-4)
        assert (row["feasible"], row["to_feasible"], row["to_infeasible"]) == \
            _flips(base_mr, mr)
        assert row["missions"] == "run"
        infeasible = mr[~mr["feasible"]]
        assert json.loads(row["reasons"]) == infeasible["reason"].value_counts().to_dict()


def test_the_lift_motors_rating_flips_verdicts(result):
    # the hover climb draws about 91 % of the lift motors' design-point current (the rating
    # left to its default, docs/performance.md), so with a rating 10 % lower every mission
    # fails in its first segment, the hover climb, on that rating; 10 % higher flips none of
    # the small run's infeasible missions (they fail on the reserve or stall where MVP slowed
    # them, which no current rating changes)
    t = result.table.set_index(["input", "direction"])
    minus, plus = t.loc[("lift_motor_continuous", -1)], t.loc[("lift_motor_continuous", 1)]
    base = t.loc[("baseline", 0)]
    assert minus["feasible"] == 0 and minus["to_infeasible"] == base["feasible"]
    assert json.loads(minus["reasons"]) == {"lift_motor_continuous": int(base["n_missions"])}
    base_reasons = json.loads(base["reasons"])
    assert set(base_reasons) <= {"reserve", "stall"}
    assert sum(base_reasons.values()) == base["n_missions"] - base["feasible"]
    assert plus["to_feasible"] == 0


def test_mass_variants_are_dilated_again_like_a_scenario_override(run_dir, result, tmp_path):
    # take-off mass moves the stall speed, so the variant flies the profile's speeds for its
    # own v_stall: the same as re-running dilation and evaluation with the override
    m, empty, payload = 2450 * LB, 2250 * LB, 200 * LB
    base_mr = read_table(run_dir / "mission_results.parquet")
    for direction in (-1, 1):
        f = 1 + 0.1 * direction
        d = _copy(run_dir, tmp_path / f"m{direction}")
        sc = load_scenario(d / "scenario.toml")
        sc.vehicle.overrides = {"mass.takeoff": m * f, "mass.empty": empty * f,
                                "mass.payload": payload * f}
        run_pipeline(sc, d, ["dilation", "evaluation"])
        mr = read_table(d / "mission_results.parquet")
        row = result.table[(result.table["input"] == "takeoff_mass")
                           & (result.table["direction"] == direction)].iloc[0]
        assert row["missions"] == "re-dilated"
        assert (row["feasible"], row["to_feasible"], row["to_infeasible"]) == \
            _flips(base_mr, mr)


def test_fixed_missions_fly_the_run_segments(run_dir):
    sc = load_scenario(run_dir / "scenario.toml")
    r = S.sensitivity(sc, run_dir, inputs=S.select_inputs(["takeoff_mass"]),
                      fixed_missions=True)
    assert set(r.table["missions"]) == {"run"}
    segments = read_table(run_dir / "segments.parquet")
    sc.vehicle.overrides = {"mass.takeoff": 2450 * LB * 1.1, "mass.empty": 2250 * LB * 1.1,
                            "mass.payload": 200 * LB * 1.1}
    mr = evaluate(segments, vehicle_of(sc), sc.evaluation).mission_results
    row = r.table[r.table["direction"] == 1].iloc[0]
    assert row["feasible"] == mr["feasible"].sum()


def test_deterministic(run_dir, result):
    sc = load_scenario(run_dir / "scenario.toml")
    again = S.sensitivity(sc, run_dir, step=0.1, inputs=S.select_inputs(INPUTS))
    pd.testing.assert_frame_equal(result.table, again.table)


def test_inputs_a_vehicle_lacks_are_skipped(run_dir):
    sc = load_scenario(run_dir / "scenario.toml")
    r = S.sensitivity(sc, run_dir, inputs=S.select_inputs(["cd0", "forward_motor_voltage",
                                                            "cell_resistance"]),
                      vehicle_file="multicopter_suave")
    assert set(r.table["input"]) == {"baseline", "cell_resistance"}
    assert any(s.startswith("cd0:") and "no [wing] table" in s for s in r.skipped)
    assert any(s.startswith("forward_motor_voltage:") and "no forward rotor group" in s
               for s in r.skipped)


def test_derived_values_and_rules_are_skipped_with_a_message(run_dir):
    # a pack of cells derives its resistance: moving battery.resistance is refused, naming the
    # cell input to move instead; the reserve speed is a rule ("best_endurance") without a
    # number to move
    sc = load_scenario(run_dir / "scenario.toml")
    r = S.sensitivity(sc, run_dir, inputs=S.select_inputs(["battery.resistance",
                                                            "reserve.speed", "cell_resistance"]))
    assert set(r.table["input"]) == {"baseline", "cell_resistance"}
    assert any(s.startswith("battery.resistance:") and "follows from the cells" in s
               and "battery.cell.dc_resistance" in s for s in r.skipped)
    assert any(s.startswith("reserve.speed:") and "'best_endurance'" in s and "rule" in s
               for s in r.skipped)


def test_a_direction_the_model_rejects_is_skipped(run_dir):
    # 900 %: the reserve time x 10 (20 -> 200 min) and x -8 (rejected: must be >= 0)
    sc = load_scenario(run_dir / "scenario.toml")
    r = S.sensitivity(sc, run_dir, step=S.parse_step("900%"),
                      inputs=S.select_inputs(["reserve.time"]))
    moved = r.table[r.table["direction"] != 0]
    assert moved["direction"].tolist() == [1]
    assert moved["value"].iloc[0] == pytest.approx(12000.0)
    assert moved["feasible"].iloc[0] == 0   # no mission keeps 200 min of reserve
    assert len(r.skipped) == 1 and "greater than or equal to 0" in r.skipped[0]


def test_step_and_inputs_parsing():
    assert S.parse_step("10%") == pytest.approx(0.1)
    assert S.parse_step(" 2.5 % ") == pytest.approx(0.025)
    # a bare number is refused: 0.1 would be read as 0.1 %, a step 100 times too small
    for bad in ("abc", "0", "-5%", "nan", "inf", "%", "10", "0.1", 10):
        with pytest.raises(InputError, match="--step"):
            S.parse_step(bad)
    chosen = S.select_inputs(["cd0,battery.cell.dc_resistance", "wing.cl_max",
                              "loads.payload_power"])
    assert [i.name for i in chosen] == ["cd0", "cell_resistance", "cl_max",
                                        "loads.payload_power"]
    with pytest.raises(InputError, match="unknown input"):
        S.select_inputs(["drag"])
    assert len(S.INPUTS) >= 10 and len({i.name for i in S.INPUTS}) == len(S.INPUTS)


def test_the_docs_list_every_input():
    doc = (Path(__file__).parents[1] / "docs" / "sensitivity.md").read_text(encoding="utf-8")
    for inp in S.INPUTS:
        assert f"| `{inp.name}` |" in doc, inp.name


def test_every_listed_input_resolves_on_the_packaged_vehicles():
    # the list is data: every path must be a field of the vehicle model (absent is fine)
    for vehicle in ("lift_cruise_cora", "multicopter_suave"):
        vf = load_vehicle_file(vehicle)
        for inp in S.INPUTS:
            S.resolve_input(inp, vf)  # an unknown path raises InputError
    applied = [S.resolve_input(i, load_vehicle_file("lift_cruise_cora")) for i in S.INPUTS]
    assert sum(isinstance(a, S.Applied) for a in applied) >= 10
    # none of the list is a quantity the Cora's pack of cells derives (those are refused)
    assert not any(isinstance(a, str) and "follows from the cells" in a for a in applied)


def test_print_table(result):
    console = Console(record=True, width=160)
    S.print_table(result, console)
    text = console.export_text()
    row = result.table[(result.table["input"] == "forward_motor_voltage")
                       & (result.table["direction"] == -1)].iloc[0]
    assert f"{row['feasible']} (+{row['to_feasible']} / -{row['to_infeasible']})" in text


# ---------------------------------------------------------------- the command line
def test_the_report_draws_the_table(run_dir, result, tmp_path):
    d = _copy(run_dir, tmp_path / "run")
    S.write(result, d)
    run = load_run(d)
    pd.testing.assert_frame_equal(run.sensitivity, result.table, check_dtype=False)
    assert sensitivity_report.FIGURE in available(run, REPORT_FIGURES)
    assert sensitivity_report.FIGURE not in available(load_run(run_dir), REPORT_FIGURES)
    written = write_figures(run, DisplayUnits(), tmp_path / "fig",
                            specs=(sensitivity_report.FIGURE,))
    html = render_index(run, DisplayUnits(), written, "t", replay=False)
    assert "id='sec-sensitivity'" in html and "id='sensitivity_tornado'" in html
    assert "id='sec-sensitivity'" not in render_index(load_run(run_dir), DisplayUnits(), [],
                                                      "t", replay=False)


def test_cli_writes_the_table_and_reruns_remove_it(run_dir, tmp_path):
    d = _copy(run_dir, tmp_path / "run")
    res = CliRunner().invoke(app, ["sensitivity", str(d), "--inputs",
                                   "forward_motor_voltage,cd0", "--step", "10%"])
    assert res.exit_code == 0, res.output
    table = read_table(d / "sensitivity.parquet")
    assert table["input"].tolist() == ["baseline", "forward_motor_voltage",
                                       "forward_motor_voltage", "cd0", "cd0"]
    assert "Sensitivity" in res.output and "sensitivity.parquet" in res.output
    # re-running the report stage keeps the table; re-running the evaluation removes it
    # (it was made from the tables being replaced)
    # (the report itself is not built here: the stale-output rule is what is under test)
    _remove_stale(d, ["report"], {"timings": {}}, Console(quiet=True))
    assert (d / "sensitivity.parquet").is_file()
    res = CliRunner().invoke(app, ["evaluate", str(d)])
    assert res.exit_code == 0, res.output
    assert not (d / "sensitivity.parquet").exists()
    assert "removed sensitivity.parquet" in res.output


def _one_line_exit_2(args: list[str]) -> str:
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1, res.output
    return lines[0]


def test_cli_missing_run_dir(tmp_path):
    line = _one_line_exit_2(["sensitivity", str(tmp_path / "nope")])
    assert "run directory not found" in line


def test_cli_run_dir_without_segments(tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    scenario_from_dict({"name": "t"}).write(d / "scenario.toml")
    line = _one_line_exit_2(["sensitivity", str(d)])
    assert "segments.parquet" in line and "file not found" in line
    assert sorted(p.name for p in d.iterdir()) == ["scenario.toml"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "scenario.toml" in _one_line_exit_2(["sensitivity", str(empty)])


@pytest.mark.parametrize("args, words", [
    (["--step", "ten"], "--step"), (["--step", "0%"], "--step"), (["--step", "-10"], "--step"),
    (["--inputs", "wingspan"], "--inputs"), (["--vehicle", "no_such"], "--vehicle"),
])
def test_cli_bad_options(run_dir, tmp_path, args, words):
    d = _copy(run_dir, tmp_path / "run")
    before = sorted(p.name for p in d.iterdir())
    assert words in _one_line_exit_2(["sensitivity", str(d), *args])
    assert sorted(p.name for p in d.iterdir()) == before


def test_no_applicable_input_is_one_line_and_keeps_the_table(run_dir, tmp_path):
    """Review 1, 10: an input the file derives (a pack of cells' resistance) was skipped and
    the full sensitivity.parquet replaced by a baseline-only table, exit 0."""
    d = _copy(run_dir, tmp_path / "run")
    assert CliRunner().invoke(app, ["sensitivity", str(d), "--inputs", "cd0"]).exit_code == 0
    before = (d / "sensitivity.parquet").read_bytes()
    line = _one_line_exit_2(["sensitivity", str(d), "--inputs", "battery.resistance"])
    assert "--inputs" in line and "no input applies" in line and "follows from the cells" in line
    assert (d / "sensitivity.parquet").read_bytes() == before


def test_a_vehicle_edited_after_the_run_is_refused(run_dir, tmp_path):
    """Review 1, 9: the run records the vehicle its evaluation flew (a hash of its validated
    values); editing the vehicle file afterwards would give a baseline that is not the run's
    verdicts, so the study refuses until the run is evaluated again."""
    d = _copy(run_dir, tmp_path / "run")
    mine = tmp_path / "myv.toml"
    text = load_vehicle_file("lift_cruise_cora").path.read_text(encoding="utf-8")
    mine.write_text(text, encoding="utf-8")
    res = CliRunner().invoke(app, ["evaluate", str(d), "--vehicle", str(mine)])
    assert res.exit_code == 0, res.output
    summary = json.loads((d / "summary.json").read_text())["evaluation"]
    assert summary["vehicle_file"] == str(mine) and len(summary["vehicle_hash"]) == 16
    mine.write_text(text.replace("cd0 = 0.0286", "cd0 = 0.03"), encoding="utf-8")
    line = _one_line_exit_2(["sensitivity", str(d), "--inputs", "cell_resistance"])
    assert "myv.toml" in line and "differs from the vehicle the run's evaluation flew" in line
    assert not (d / "sensitivity.parquet").exists()
    # evaluated again, the study runs and records the vehicle it moved
    assert CliRunner().invoke(app, ["evaluate", str(d), "--vehicle", str(mine)]).exit_code == 0
    res = CliRunner().invoke(app, ["sensitivity", str(d), "--inputs", "cell_resistance"])
    assert res.exit_code == 0, res.output
    table = read_table(d / "sensitivity.parquet")
    assert set(table["vehicle_file"]) == {str(mine)}
    assert set(table["vehicle_hash"]) == {json.loads((d / "summary.json").read_text())
                                          ["evaluation"]["vehicle_hash"]}


def test_another_vehicle_is_named_in_the_table_and_the_report(run_dir, tmp_path):
    """Review 1, 9: `--vehicle other` studies another vehicle than the run flew: the terminal,
    the table and the report say which, and that it is not the run's."""
    d = _copy(run_dir, tmp_path / "run")
    res = CliRunner().invoke(app, ["sensitivity", str(d), "--inputs", "cell_resistance",
                                   "--vehicle", "multicopter_suave"])
    assert res.exit_code == 0, res.output
    assert "not the one the run's evaluation flew" in res.output
    assert "Sensitivity of multicopter_suave" in " ".join(res.output.split())
    assert set(read_table(d / "sensitivity.parquet")["vehicle"]) == {"multicopter_suave"}
    section = sensitivity_report.sensitivity_section(load_run(d))
    assert "Vehicle: multicopter_suave" in section
    assert "not the vehicle the run's evaluation flew" in section


def test_a_table_written_before_the_vehicle_columns_still_reports(run_dir, tmp_path):
    """sensitivity.parquet of an older uamsim (no vehicle columns) is read, without the
    vehicle line."""
    d = _copy(run_dir, tmp_path / "run")
    assert CliRunner().invoke(app, ["sensitivity", str(d), "--inputs", "cd0"]).exit_code == 0
    old = read_table(d / "sensitivity.parquet").drop(columns=["vehicle", "vehicle_file",
                                                              "vehicle_hash"])
    old.to_parquet(d / "sensitivity.parquet")
    section = sensitivity_report.sensitivity_section(load_run(d))
    assert "Baseline:" in section and "Vehicle:" not in section


def test_a_hot_windy_run_is_flown_on_its_own_day(tmp_path):
    # ISA + 30 K, a 10 m/s westerly and the traffic within the envelope: the baseline row must
    # be the run's own verdicts (the evaluation on the run's day), and a mass variant - which
    # moves v_stall, so its missions are dilated again - the same as re-running dilation and
    # evaluation with the override on that day, in that wind, with the envelope's maneuvers
    hot = {**SMALL, "name": "hot", "weather": {"temperature_offset": "30 K",
                                              "wind": {"speed": "10 m/s", "direction": "270 deg"}},
           "traffic": {**SMALL["traffic"], "envelope": "vehicle"}}
    d = tmp_path / "run"
    run_pipeline(scenario_from_dict(hot), d, ["traffic", "dilation", "evaluation"])
    sc = load_scenario(d / "scenario.toml")
    res = S.sensitivity(sc, d, step=0.1, inputs=S.select_inputs(["takeoff_mass"]))
    base_mr = read_table(d / "mission_results.parquet")
    base = res.table[res.table["direction"] == 0].iloc[0]
    assert base["feasible"] == base_mr["feasible"].sum()
    # the day matters here: the same segments on the standard day give other energies
    seg = read_table(d / "segments.parquet")
    std = evaluate(seg, vehicle_of(sc), sc.evaluation).mission_results
    assert not std["energy_used"].round(6).equals(base_mr["energy_used"].round(6))
    m, empty, payload = 2450 * LB, 2250 * LB, 200 * LB
    v = _copy(d, tmp_path / "heavy")
    sc_v = load_scenario(v / "scenario.toml")
    sc_v.vehicle.overrides = {"mass.takeoff": m * 1.1, "mass.empty": empty * 1.1,
                              "mass.payload": payload * 1.1}
    run_pipeline(sc_v, v, ["dilation", "evaluation"])
    row = res.table[res.table["direction"] == 1].iloc[0]
    assert row["missions"] == "re-dilated"
    assert (row["feasible"], row["to_feasible"], row["to_infeasible"]) == \
        _flips(base_mr, read_table(v / "mission_results.parquet"))
