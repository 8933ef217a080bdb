"""The evaluation stage of the pipeline: fly the dilated missions on the scenario's vehicle.

Reads ``segments.parquet``; writes ``timeseries.parquet``, ``segment_results.parquet`` and
``mission_results.parquet``; prints the paper's Table 2 (feasible / infeasible missions for
the UTM alone and with the vehicle model, infeasible ones split by failing segment and
reason).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pandas as pd
from rich.console import Console
from rich.table import Table

from uamsim.io import read_table, write_table
from uamsim.performance.solver.evaluate import EvaluationResult, check_vehicle, evaluate
from uamsim.performance.solver.powertrain import powertrain
from uamsim.scenario import Scenario
from uamsim.schemas import MISSION_RESULTS, SEGMENT_KINDS, SEGMENT_RESULTS, TIMESERIES, conform
from uamsim.vehicles import Vehicle, VehicleFile
from uamsim.vehicles.overrides import scenario_vehicle_file


def vehicle_file_of(sc: Scenario) -> VehicleFile:
    """The scenario's vehicle file with its overrides, motors sized (InputError if bad)."""
    vf = scenario_vehicle_file(sc)
    where = sc.vehicle.file
    if sc.vehicle.overrides:  # a motor that cannot be sized may be the overrides' doing
        where = f"{sc.source or '<scenario>'}: vehicle.overrides applied to {sc.vehicle.file}"
    powertrain(vf.vehicle, file=where)
    check_vehicle(vf.vehicle, where, sc.weather.temperature_offset)  # its reserve, that day
    return vf


def vehicle_of(sc: Scenario) -> Vehicle:
    """The scenario's vehicle with its overrides, motors sized (InputError if bad)."""
    return vehicle_file_of(sc).vehicle


def vehicle_hash(vehicle: Vehicle) -> str:
    """The id of a validated vehicle: a hash of every value the model flies (SI), so an edit
    of its file, of a cell file it names or of the scenario's overrides changes it."""
    text = json.dumps(vehicle.model_dump(mode="json"), sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def check(sc: Scenario) -> None:
    """The vehicle file exists, parses, validates and its motors can be sized."""
    vehicle_of(sc)


def table2(result: EvaluationResult) -> tuple[Table, Table | None]:
    """The paper's Table 2 for this run, and the split of infeasible missions."""
    mis = result.mission_results
    n = len(mis)
    n_ok = int(mis["feasible"].sum())
    t = Table(title="Mission feasibility (paper Table 2)")
    t.add_column("simulation framework")
    t.add_column("feasible missions", justify="right")
    t.add_column("infeasible missions", justify="right")
    t.add_row("UTM simulator alone", str(n), "0")
    t.add_row(f"UTM + vehicle model ({result.info.get('vehicle', '')})", str(n_ok), str(n - n_ok))
    bad = mis[~mis["feasible"]]
    if bad.empty:
        return t, None
    split = Table(title="Infeasible missions by first failed segment and reason")
    split.add_column("segment")
    split.add_column("reason")
    split.add_column("missions", justify="right")
    counts = bad.groupby(["first_failed_segment", "reason"]).size().reset_index(name="n")
    order = {k: i for i, k in enumerate(SEGMENT_KINDS)}
    counts = counts.sort_values(["first_failed_segment", "n"],
                                key=lambda s: s.map(order) if s.name == "first_failed_segment"
                                else -s)
    for row in counts.itertuples():
        split.add_row(row.first_failed_segment, row.reason, str(row.n))
    return t, split


def write_result(result: EvaluationResult, run_dir: Path) -> None:
    """Write the three evaluation tables (atomically)."""
    write_table(conform(result.timeseries, TIMESERIES), run_dir / "timeseries.parquet")
    write_table(conform(result.segment_results, SEGMENT_RESULTS),
                run_dir / "segment_results.parquet")
    write_table(conform(result.mission_results, MISSION_RESULTS),
                run_dir / "mission_results.parquet")


def summary(result: EvaluationResult) -> dict:
    mis = result.mission_results
    bad = mis[~mis["feasible"]]
    by_seg = bad.groupby("first_failed_segment").size().to_dict()
    by_reason = bad.groupby("reason").size().to_dict()
    binding = mis.loc[mis["feasible"], "binding_limit"].value_counts().to_dict()
    return {"missions": int(len(mis)), "feasible": int(mis["feasible"].sum()),
            "infeasible": int(len(bad)), "infeasible_by_segment": by_seg,
            "infeasible_by_reason": by_reason, "feasible_by_binding_limit": binding,
            **result.info}


def run(sc: Scenario, run_dir: Path, console: Console) -> dict:
    """Evaluate ``run_dir/segments.parquet`` on the scenario's vehicle; returns a summary."""
    run_dir = Path(run_dir)
    vehicle = vehicle_of(sc)
    segments: pd.DataFrame = read_table(run_dir / "segments.parquet")
    result = evaluate(segments, vehicle, sc.evaluation, source=run_dir / "segments.parquet",
                      temperature_offset=sc.weather.temperature_offset)
    result.info["vehicle"] = vehicle.name
    # which vehicle flew: `uamsim sensitivity` checks its baseline is this one
    result.info["vehicle_file"] = sc.vehicle.file
    result.info["vehicle_hash"] = vehicle_hash(vehicle)
    result.info["c_rate_definition"] = c_rate_definition(vehicle)
    write_result(result, run_dir)
    out = summary(result)
    main, split = table2(result)
    console.print(main)
    if split is not None:
        console.print(split)
    console.print(f"C-rate = {result.info['c_rate_definition']}")
    console.print(reserve_line(vehicle, result.info))
    return out


def reserve_line(vehicle: Vehicle, info: dict) -> str:
    """The reserve rule as flown, for the terminal."""
    floor = f"battery floor {100 * vehicle.battery.min_soc:.0f} % SOC"
    if not info.get("reserve_time_s"):
        return f"Reserve: {floor}, no time reserve"
    return (f"Reserve: {info['reserve_time_s'] / 60:.0f} min at {info['reserve_speed_ms']:.1f} m/s "
            f"({info['reserve_power_kw']:.0f} kW) above the {floor}")


def c_rate_definition(vehicle: Vehicle) -> str:
    """How the C-rate columns are defined, with the vehicle's capacity."""
    bat = vehicle.battery
    return (f"battery current / nominal capacity {bat.capacity_ah:.1f} Ah "
            f"(= {bat.max_energy / 3.6e6:.1f} kWh / {bat.nominal_voltage:.1f} V nominal)")
