"""The traffic stage of the pipeline: simulate, write the tables, print the metrics."""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from uamsim.errors import InputError
from uamsim.io import table_stream, write_table
from uamsim.scenario import Scenario
from uamsim.schemas import (
    FLIGHTS,
    LOS_EVENTS,
    PAD_OPERATIONS,
    TRAJECTORIES,
    VERTIPORT_QUEUES,
    VERTIPORTS,
    conform,
)
from uamsim.traffic import kernels, registry
from uamsim.traffic.demand import check_demand
from uamsim.traffic.interfaces import PlannedAccess
from uamsim.traffic.metrics import metrics_table
from uamsim.traffic.simulator import TrafficResult, simulate, traffic_context
from uamsim.traffic.terminal.layout import build_layout


def check(sc: Scenario) -> None:
    """What the validated scenario cannot rule out alone: a demand that makes no flight, the
    options of the chosen algorithms (an installed one's table is validated by its own model),
    the vehicle's envelope and the wind when the traffic flies the envelope."""
    if sc.demand.model == "tracks":  # observed flights, not simulated (uamsim.tracks.stage)
        from uamsim.tracks import stage as tracks_stage

        return tracks_stage.check(sc)
    check_demand(sc)
    kernels.requested()  # UAMSIM_KERNELS names a backend that runs here
    tr = sc.traffic
    chosen = [("access", tr.access), ("avoidance", tr.avoidance),
              ("structure", sc.airspace.structure)]
    if tr.access == "strategic":
        chosen.append(("planner", tr.strategic.planner))
    for kind, name in chosen:
        registry.options(kind, name, sc)
    context = traffic_context(sc)  # the envelope (vehicle file, limits) and the wind file
    if context.envelope is not None:  # holds the envelope can fly (InputError)
        build_layout(sc, context.envelope.min_ground_speed_any_heading())
    planner = tr.strategic.planner
    if (tr.envelope == "vehicle" and tr.access == "strategic"
            and not getattr(registry.get("planner", planner), "supports_envelope", False)):
        raise InputError(sc.source or "scenario", "traffic.strategic.planner",
                         f"the {planner} planner cannot plan within the vehicle's envelope "
                         "(traffic.envelope = \"vehicle\"): use decoupled or local, or "
                         "traffic.envelope = \"none\"")


def write_result(result: TrafficResult, run_dir: Path, trajectories: bool = True) -> None:
    """Write the traffic tables into a run directory (atomically); ``trajectories=False``
    when they were streamed there already."""
    write_table(conform(result.flights, FLIGHTS), run_dir / "flights.parquet")
    if trajectories:
        write_table(conform(result.trajectories, TRAJECTORIES),
                    run_dir / "trajectories.parquet")
    write_table(conform(result.los_events, LOS_EVENTS), run_dir / "los_events.parquet")
    for table, schema, name in ((result.vertiports, VERTIPORTS, "vertiports"),
                                (result.vertiport_queues, VERTIPORT_QUEUES, "vertiport_queues"),
                                (result.pad_operations, PAD_OPERATIONS, "pad_operations")):
        if table is not None:  # vertiports with pads only
            write_table(conform(table, schema), run_dir / f"{name}.parquet")


def run(sc: Scenario, run_dir: Path, console: Console) -> dict:
    """Simulate the scenario's traffic into ``run_dir``; returns the metrics."""
    if sc.demand.model == "tracks":
        from uamsim.tracks import stage as tracks_stage

        return tracks_stage.run(sc, run_dir, console)
    stop = sc.traffic.stop
    by_flights = stop.valid_flights is not None
    total = stop.valid_flights if by_flights else stop.duration
    with Progress(TextColumn("traffic"), BarColumn(), TextColumn("{task.description}"),
                  TimeElapsedColumn(), console=console, transient=True) as bar:
        task = bar.add_task("", total=total)

        def progress(t: float, valid_finished: int, created: int) -> None:
            bar.update(task, completed=valid_finished if by_flights else t,
                       description=f"t = {t:,.0f} s, {valid_finished} valid finished")

        # trajectories streamed to Parquet in row groups as the run goes (bounded memory,
        # rows in step order); the file appears whole when the simulation has ended
        with table_stream(run_dir / "trajectories.parquet", TRAJECTORIES) as sink:
            result = simulate(sc, progress, sink=sink)
    write_result(result, run_dir, trajectories=False)
    planned = issubclass(registry.get("access", sc.traffic.access), PlannedAccess)
    console.print(metrics_table(result.metrics, planned=planned))
    limiter = traffic_context(sc).envelope
    if limiter is not None:
        console.print(envelope_table(limiter.envelope.summary()))
    return result.metrics


def envelope_table(summary: dict) -> Table:
    """The envelope the traffic flew (its first layer), for the terminal."""
    table = Table(title=f"Vehicle envelope flown ({summary['vehicle']}, "
                        f"{summary['altitude_m']:.0f} m)")
    table.add_column("limit")
    table.add_column("value", justify="right")
    rows = [("stall speed", summary["stall_speed_ms"], "{:.2f} m/s"),
            ("slowest airspeed", summary["min_airspeed_ms"], "{:.2f} m/s"),
            ("fastest airspeed", summary["max_airspeed_ms"], "{:.2f} m/s"),
            (f"at {summary['reference_airspeed_ms']:.1f} m/s: acceleration",
             summary["max_acceleration_ms2"], "{:.2f} m/s^2"),
            ("  deceleration", summary["max_deceleration_ms2"], "{:.2f} m/s^2"),
            ("  bank", summary["max_bank_deg"], "{:.1f} deg"),
            ("  turn rate", summary["max_turn_rate_degs"], "{:.2f} deg/s")]
    for label, value, fmt in rows:
        table.add_row(label, "n/a" if value is None else fmt.format(value))
    return table
