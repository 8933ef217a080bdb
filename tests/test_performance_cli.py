"""The evaluation stage through the CLI: tables out, Table 2 printed, bad vehicles rejected."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest
from synthetic_missions import synthetic_missions
from typer.testing import CliRunner

from uamsim.cli import app
from uamsim.io import write_table
from uamsim.resources import data_dir
from uamsim.scenario import scenario_from_dict
from uamsim.schemas import MISSION_RESULTS, SEGMENT_RESULTS, SEGMENTS, TIMESERIES, conform

OUTPUTS = ("timeseries.parquet", "segment_results.parquet", "mission_results.parquet")


def make_run(tmp_path: Path) -> Path:
    run = tmp_path / "run"
    run.mkdir()
    scenario_from_dict({"name": "t"}).write(run / "scenario.toml")
    write_table(conform(synthetic_missions(4, seed=1), SEGMENTS), run / "segments.parquet")
    return run


def test_evaluate_writes_tables_and_table2(tmp_path):
    run = make_run(tmp_path)
    res = CliRunner().invoke(app, ["evaluate", str(run)])
    assert res.exit_code == 0, res.output
    assert "paper Table 2" in res.output and "UTM simulator alone" in res.output
    # the C-rate definition, with the Cora's capacity by hand: 36 cells x 4.0 Ah = 144.0 Ah
    # (61.7 kWh / 428.4 V)
    assert "C-rate = battery current / nominal capacity 144.0 Ah" in res.output
    for name, schema in zip(OUTPUTS, (TIMESERIES, SEGMENT_RESULTS, MISSION_RESULTS),
                            strict=True):
        table = pq.read_table(run / name)
        assert table.schema.names[: len(schema.names)] == schema.names
    assert pq.read_table(run / "mission_results.parquet").num_rows == 4


def test_evaluate_with_other_vehicle(tmp_path):
    run = make_run(tmp_path)
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", "multicopter_suave"])
    assert res.exit_code == 0, res.output
    assert "multicopter_suave" in res.output


def test_bad_vehicle_file_one_line_exit_2_nothing_written(tmp_path):
    run = make_run(tmp_path)
    before = sorted(p.name for p in run.iterdir())
    bad = tmp_path / "my_vehicle.toml"
    text = (data_dir("vehicles") / "lift_cruise_cora.toml").read_text(encoding="utf-8")
    bad.write_text(text.replace("count = 12", "count = 0"), encoding="utf-8")
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", str(bad)])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert "my_vehicle.toml" in lines[0] and "rotors[0].count" in lines[0]
    assert sorted(p.name for p in run.iterdir()) == before
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", "no_such_vehicle"])
    assert res.exit_code == 2 and "--vehicle" in res.output
    assert sorted(p.name for p in run.iterdir()) == before


def test_bad_cell_file_one_line_exit_2_nothing_written(tmp_path):
    """A vehicle referencing a cell file by path (relative to the vehicle file): a bad number
    in the cell file is one line naming the cell file and its field."""
    run = make_run(tmp_path)
    before = sorted(p.name for p in run.iterdir())
    cell = (data_dir("cells") / "tenpower_inr21700_40tg.toml").read_text(encoding="utf-8")
    (tmp_path / "cells").mkdir()
    (tmp_path / "cells" / "my_cell.toml").write_text(
        cell.replace('capacity = "4000 mAh"', 'capacity = "-4000 mAh"'), encoding="utf-8")
    text = (data_dir("vehicles") / "lift_cruise_cora.toml").read_text(encoding="utf-8")
    vehicle = tmp_path / "my_vehicle.toml"
    vehicle.write_text(text.replace('cell = "tenpower_inr21700_40tg"',
                                    'cell = "cells/my_cell.toml"'), encoding="utf-8")
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", str(vehicle)])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1, res.output
    assert "my_cell.toml: capacity:" in lines[0] and "greater than 0" in lines[0]
    # a cell that does not exist names the vehicle file and battery.cell
    vehicle.write_text(text.replace('cell = "tenpower_inr21700_40tg"', 'cell = "no_cell"'),
                       encoding="utf-8")
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", str(vehicle)])
    assert res.exit_code == 2 and "my_vehicle.toml: battery.cell:" in res.output
    # a pack that cannot power its motors' design point at its minimum state of charge
    vehicle.write_text(text.replace("parallel = 36", "parallel = 1"), encoding="utf-8")
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", str(vehicle)])
    assert res.exit_code == 2
    assert "rotors[0].motor.nominal_voltage" in res.output and "cannot deliver" in res.output
    assert sorted(p.name for p in run.iterdir()) == before


def test_missing_segments_table(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    scenario_from_dict({"name": "t"}).write(run / "scenario.toml")
    res = CliRunner().invoke(app, ["evaluate", str(run)])
    assert res.exit_code == 2 and "segments.parquet" in res.output


def test_bad_segments_table(tmp_path):
    run = make_run(tmp_path)
    seg = synthetic_missions(2, seed=1)
    seg.loc[3, "segment"] = "barrel_roll"
    write_table(conform(seg, SEGMENTS), run / "segments.parquet")
    res = CliRunner().invoke(app, ["evaluate", str(run)])
    assert res.exit_code == 2
    assert "segments.parquet: segment: unknown segment kind 'barrel_roll'" in res.output
    assert not (run / "mission_results.parquet").exists()


def _cora_with(tmp_path: Path, old: str, new: str, name: str = "my_vehicle.toml") -> Path:
    """The packaged Cora's file with one line replaced (the line must be there)."""
    text = (data_dir("vehicles") / "lift_cruise_cora.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def _refused(run: Path, vehicle: Path, *words: str) -> None:
    """`uamsim evaluate RUN --vehicle FILE`: one line with ``words``, exit 2, nothing new."""
    before = sorted(p.name for p in run.iterdir())
    res = CliRunner().invoke(app, ["evaluate", str(run), "--vehicle", str(vehicle)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1, res.output
    for word in words:
        assert word in lines[0], lines[0]
    assert sorted(p.name for p in run.iterdir()) == before


def test_throttle_above_one_is_refused(tmp_path):
    """Review 1, 3: an ESC cannot raise the bus voltage; max_throttle = 3 made throttle 2.9
    a feasible verdict."""
    run = make_run(tmp_path)
    bad = _cora_with(tmp_path, "max_throttle = 1.0 ", "max_throttle = 3.0 ")
    _refused(run, bad, "my_vehicle.toml", "limits.max_throttle", "less than or equal to 1")


@pytest.mark.parametrize("speed, words", [
    # the Cora's stall speed at 1500 ft: sqrt(2 x 1111.3 x 9.80665 / (1.1721 x 10.76 x 1.2))
    # = 37.9 m/s; 1.2 x 37.9 = 45.5 m/s is the slowest reserve speed allowed
    ('"1 m/s"', ("reserve.speed", "below reserve.min_speed_ratio x stall speed", "37.9")),
    # 300 m/s needs megawatts: more than the pack gives at its floor (V_oc^2 / 4 R)
    ('"300 m/s"', ("reserve.speed", "cannot be flown on the pack")),
])
def test_a_fixed_reserve_speed_the_vehicle_cannot_fly_is_refused(tmp_path, speed, words):
    """Review 1, 5: a fixed reserve speed below the stall margin (was: 217 W, every reserve
    met) or beyond what the pack delivers (was: infinite drain, every mission failed)."""
    run = make_run(tmp_path)
    bad = _cora_with(tmp_path, 'speed = "best_endurance"', f"speed = {speed}")
    _refused(run, bad, "my_vehicle.toml", *words)


def test_a_pack_heavier_than_the_aircraft_is_refused(tmp_path):
    """Review 1, 6: 36e9 parallel strings of 70 g cells (3e11 kg) in a 1111 kg aircraft; the
    pack is part of the empty mass (2250 lb = 1020.6 kg)."""
    run = make_run(tmp_path)
    bad = _cora_with(tmp_path, "parallel = 36", "parallel = 36000000000")
    _refused(run, bad, "battery", "heavier than the vehicle's empty mass", "1021 kg")


def test_empty_mass_and_payload_cannot_exceed_take_off(tmp_path):
    """Review 1, 17: 2250 lb empty + 300 lb payload = 2550 lb > 2450 lb take-off."""
    run = make_run(tmp_path)
    bad = _cora_with(tmp_path, 'payload = "200 lb"', 'payload = "300 lb"')
    _refused(run, bad, "mass", "empty mass + payload (1156.7 kg) exceeds takeoff mass "
             "(1111.3 kg)")


def test_packaged_vehicles_masses_add_up():
    """Review 1, 17: every packaged vehicle's empty mass and payload fit in its take-off mass
    (the multicopter's file said the 200 kg were included; 1666 lb + 200 kg = 955.7 kg >
    943.5 kg)."""
    from uamsim.vehicles import load_vehicle

    for path in sorted(data_dir("vehicles").glob("*.toml")):
        m = load_vehicle(path).mass
        assert m.empty + m.payload <= m.takeoff * (1 + 1e-9), path.name


@pytest.mark.parametrize("column, value, words", [
    ("alt_end", 1e6, "above 20000"), ("alt_start", -5000.0, "below -1000"),
    ("speed_end", 1e5, "above 343"), ("vs_start", -400.0, "below -343"),
])
def test_segments_beyond_the_profiles_bounds_are_refused(tmp_path, column, value, words):
    """Review 1, 13: a segments table from elsewhere gets the mission profile's bounds
    (20 km, 343 m/s) and no altitude below the lowest land (-1000 m, the Dead Sea shore is
    -430 m)."""
    run = make_run(tmp_path)
    seg = synthetic_missions(2, seed=1)
    seg.loc[2, column] = value
    write_table(conform(seg, SEGMENTS), run / "segments.parquet")
    res = CliRunner().invoke(app, ["evaluate", str(run)])
    assert res.exit_code == 2, res.output
    assert f"segments.parquet: {column}" in res.output and words in res.output
    assert not (run / "mission_results.parquet").exists()


def test_errors_name_what_drove_the_number(tmp_path):
    """Review 1, suggestion: a large take-off mass is refused at the lift rotors' figure of
    merit, but the line says the design thrust came from mass.takeoff; a huge avionics load is
    blamed on loads.avionics_power, not on the motor's sizing rule."""
    run = make_run(tmp_path)
    heavy = _cora_with(tmp_path, 'takeoff = "2450 lb"', 'takeoff = "5000 kg"', "heavy.toml")
    _refused(run, heavy, "rotors[0].figure_of_merit", "mass.takeoff 5000.0 kg")
    loaded = _cora_with(tmp_path, 'avionics_power = "200 W"', 'avionics_power = "1 MW"',
                        "loaded.toml")
    _refused(run, loaded, "loaded.toml: loads.avionics_power", "avionics and payload 1,000 kW")
