"""The ``uamsim`` command line (typer). User mistakes print one line and exit with code 2."""

from __future__ import annotations

import errno
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
import typer.core
from rich.console import Console

from uamsim.errors import ExecutorLost, InputError


class _Group(typer.core.TyperGroup):
    """typer's rich help prints a value type after every option, ``<bool>`` after a plain flag
    (``--help``, ``--csv``) too, as if it took a value: flags get an empty type here."""

    def get_params(self, ctx: Any) -> list[Any]:
        return _plain_flags(super().get_params(ctx))

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        cmd = super().get_command(ctx, cmd_name)
        if cmd is not None:  # its parameters and its (cached) help option
            _plain_flags(cmd.get_params(ctx))
        return cmd


def _plain_flags(params: list[Any]) -> list[Any]:
    for p in params:
        if getattr(p, "is_flag", False) and p.metavar is None:
            p.metavar = ""
    return params


app = typer.Typer(cls=_Group, add_completion=False, no_args_is_help=True,
                  help="Evaluate eVTOL aircraft inside simulated Urban Air Mobility traffic.")
console = Console()
err_console = Console(stderr=True)

ScenarioArg = Annotated[str | None, typer.Argument(
    help="Scenario TOML file or packaged name (default: the packaged 'paper' scenario).")]
OutOpt = Annotated[Path | None, typer.Option("-o", "--out", help="Run directory.")]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Override the scenario's seed.")]
ForceOpt = Annotated[bool, typer.Option(
    "--force", help="Write into a non-empty folder uamsim did not make (its files are "
    "never overwritten or removed).")]
WaitOpt = Annotated[bool, typer.Option(
    "--wait", help="If another uamsim process is writing the folder, wait for it instead of "
    "stopping.")]

#: exit codes (docs/reliability.md): 0 done; 1 a sweep finished with failed runs; 2 bad input
#: or a folder uamsim may not write (one line on stderr); 3 a sweep stopped because its
#: executor was lost (runs in flight stay pending: run the same command again)
EXIT_FAILED_RUNS, EXIT_INPUT, EXIT_EXECUTOR_LOST = 1, 2, 3
#: OSErrors that are the environment's, not uamsim's: one line, not a traceback
_USER_ERRNOS = {errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOSPC, errno.EDQUOT}


def _error(text: str, code: int) -> typer.Exit:
    err_console.print(f"error: {text}", markup=False, highlight=False, soft_wrap=True)
    return typer.Exit(code)


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn an InputError (or a permission / disk-full error) into one line on stderr and
    exit code 2; a lost sweep executor into one line and exit code 3."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except InputError as exc:
            raise _error(str(exc), EXIT_INPUT) from None
        except ExecutorLost as exc:
            raise _error(str(exc), EXIT_EXECUTOR_LOST) from None
        except OSError as exc:
            if exc.errno not in _USER_ERRNOS:
                raise
            where = exc.filename if exc.filename is not None else "uamsim"
            raise _error(f"{where}: {exc.strerror}", EXIT_INPUT) from None

    return wrapper


def _scenario(scenario: str | None, seed: int | None):  # noqa: ANN202
    from uamsim.scenario import load_scenario

    return _with_seed(load_scenario(scenario), seed)


def _with_seed(sc: Any, seed: int | None) -> Any:
    """``sc`` with the --seed override applied (a negative seed: one-line error)."""
    if seed is not None:
        _check_seed(seed)
        sc.seed = seed
    return sc


def _check_seed(seed: int) -> None:
    from uamsim.scenario import MAX_SEED

    if seed < 0:
        raise InputError("--seed", None, "must be >= 0")
    if seed > MAX_SEED:
        raise InputError("--seed", None, f"must be <= 2^63 - 1 = {MAX_SEED} (seeds are "
                         "stored as signed 64-bit integers)")


def _run_scenario_file(run_dir: Path) -> Path:
    """The resolved scenario of an existing run directory (missing: one-line error)."""
    path = run_dir / "scenario.toml"
    if not path.is_file():
        raise InputError(path, None, "file not found (not a uamsim run directory: run "
                         "`uamsim traffic` or `uamsim run` first)")
    return path


def _run_dir(out: Path | None, sc: Any) -> Path:
    from uamsim.rundir import safe_name

    run_dir = out if out is not None else Path("runs") / f"{safe_name(sc.name)}-seed{sc.seed}"
    if run_dir.exists() and not run_dir.is_dir():
        raise InputError(run_dir, None, "exists and is not a directory (-o names a run "
                         "directory)")
    return run_dir


@app.command()
@guarded
def traffic(scenario: ScenarioArg = None, out: OutOpt = None, seed: SeedOpt = None,
            force: ForceOpt = False, wait: WaitOpt = False) -> None:
    """Run the UTM traffic simulation: flights, trajectories, losses of separation, metrics."""
    from uamsim.pipeline import run_pipeline

    sc = _scenario(scenario, seed)
    run_pipeline(sc, _run_dir(out, sc), stages=["traffic"], console=console, force=force,
                 wait=wait)


FromOpt = Annotated[str | None, typer.Option(
    "--from", help="Re-run from this stage on an existing run directory (-o), e.g. evaluation.")]
RunVehicleOpt = Annotated[str | None, typer.Option(
    "--vehicle", help="Vehicle TOML file or packaged name (overrides the scenario's).")]


@app.command()
@guarded
def run(scenario: ScenarioArg = None, out: OutOpt = None, seed: SeedOpt = None,
        from_stage: FromOpt = None, vehicle: RunVehicleOpt = None, force: ForceOpt = False,
        wait: WaitOpt = False) -> None:
    """Run the whole pipeline on a scenario (default: the packaged paper scenario).

    With --from STAGE, the stages before STAGE are not run: their tables are read from the
    existing run directory, whose scenario.toml is used unless a scenario is given.
    """
    from uamsim.catalog import CATALOG
    from uamsim.pipeline import run_pipeline, stages_from
    from uamsim.scenario import load_scenario

    stages = list(CATALOG.stage_names)
    if from_stage is not None:
        stages = stages_from(from_stage)
        if out is None:
            raise InputError("--from", None, "needs the existing run directory as -o RUN_DIR")
        resolved = out / "scenario.toml"
        if scenario is None and not resolved.is_file():
            raise InputError(resolved, None, "file not found (not a run directory?)")
        sc = _with_seed(load_scenario(scenario if scenario is not None else resolved), seed)
    else:
        sc = _scenario(scenario, seed)
    if vehicle is not None:
        from uamsim.resources import resolve

        sc.vehicle.file = str(resolve("vehicles", vehicle, file="--vehicle").resolve())
    # with --from a later stage, -o names an existing run directory (an unmarked one holding
    # the earlier stages' tables is adopted); --from the first stage is a new run
    run_pipeline(sc, _run_dir(out, sc), stages=stages, console=console, force=force,
                 adopt=stages[0] != CATALOG.stage_names[0], wait=wait)


RunDirArg = Annotated[Path, typer.Argument(help="Run directory written by the traffic stage.")]
ProfileOpt = Annotated[str | None, typer.Option(
    "--profile", help="Mission profile TOML file or packaged name (default: the scenario's).")]
VehicleOpt = Annotated[str | None, typer.Option(
    "--vehicle", help="Vehicle TOML file or packaged name (default: the scenario's).")]


@app.command()
@guarded
def evaluate(run_dir: RunDirArg, vehicle: VehicleOpt = None, wait: WaitOpt = False) -> None:
    """Fly a run's dilated missions on the vehicle model: feasibility, energy, throttle."""
    from uamsim.io import read_table
    from uamsim.pipeline import run_pipeline
    from uamsim.scenario import load_scenario

    scenario_file = _run_scenario_file(run_dir)
    read_table(run_dir / "segments.parquet")  # missing -> one line, before anything is written
    sc = load_scenario(scenario_file)
    if vehicle is not None:
        from uamsim.resources import resolve

        sc.vehicle.file = str(resolve("vehicles", vehicle, file="--vehicle").resolve())
    run_pipeline(sc, run_dir, stages=["evaluation"], console=console, adopt=True, wait=wait)


@app.command()
@guarded
def dilate(run_dir: RunDirArg, profile: ProfileOpt = None, seed: SeedOpt = None,
           wait: WaitOpt = False) -> None:
    """Dilate a run's finished flights into full 3D mission profiles (the paper's Algorithm 1)."""
    from uamsim.dilation.stage import check_inputs
    from uamsim.pipeline import run_pipeline
    from uamsim.resources import resolve
    from uamsim.scenario import load_scenario

    scenario_file = _run_scenario_file(run_dir)
    check_inputs(run_dir)
    sc = load_scenario(scenario_file)
    if profile is not None:
        sc.dilation.profile = str(resolve("profiles", profile, file="--profile").resolve())
    if seed is not None:
        _check_seed(seed)
        sc.dilation.seed = seed
    run_pipeline(sc, run_dir, stages=["dilation"], console=console, adopt=True, wait=wait)


@app.command()
@guarded
def sensitivity(
    run_dir: Annotated[Path, typer.Argument(help="Run directory with segments.parquet.")],
    step: Annotated[str, typer.Option(
        "--step", help="How far each input moves, in percent (e.g. 10%).")] = "10%",
    inputs: Annotated[list[str] | None, typer.Option(
        "--inputs", help="Inputs to move, by name or dotted vehicle-file path (comma-separated "
        "or repeated; default: all key inputs).")] = None,
    vehicle: VehicleOpt = None,
    fixed_missions: Annotated[bool, typer.Option(
        "--fixed-missions", help="Fly segments.parquet for every variant (default: re-dilate "
        "the variants whose stall speed differs).")] = False,
    wait: WaitOpt = False,
) -> None:
    """Re-fly a run's missions with each key vehicle input moved by -/+ step, one at a time:
    feasible missions and flipped verdicts per input (RUN_DIR/sensitivity.parquet)."""
    from uamsim import sensitivity as sens
    from uamsim.io import read_table
    from uamsim.pipeline import writing_into
    from uamsim.scenario import load_scenario

    if not run_dir.is_dir():
        raise InputError(run_dir, None, "run directory not found")
    fraction = sens.parse_step(step)
    chosen = sens.select_inputs(inputs)
    scenario_file = _run_scenario_file(run_dir)
    read_table(run_dir / "segments.parquet")  # missing -> one line, before any work
    vehicle_file = None
    if vehicle is not None:
        from uamsim.resources import resolve

        vehicle_file = str(resolve("vehicles", vehicle, file="--vehicle").resolve())
    # no input applies (e.g. a pack quantity derived from its cells): one line, before the lock
    sens.applicable(sens.baseline(load_scenario(scenario_file), vehicle_file)[1], chosen)
    # the study reads the run's tables and writes beside them: one writer at a time, so a
    # run into the same folder cannot replace the tables under it
    with writing_into(run_dir, (sens.OUTPUT,), wait=wait, console=console):
        sc = load_scenario(scenario_file)
        result = sens.sensitivity(sc, run_dir, step=fraction, inputs=chosen,
                                  vehicle_file=vehicle_file, fixed_missions=fixed_missions)
        path = sens.write(result, run_dir)
    for line in result.notes + [f"skipped {s}" for s in result.skipped]:
        console.print(line, markup=False, highlight=False, soft_wrap=True)
    sens.print_table(result, console)
    n = len(result.table) - 1
    console.print(f"{n} variant{'' if n == 1 else 's'} in {result.seconds:.2f} s; {path} "
                  f"(`uamsim report {run_dir}` draws the tornado chart)", markup=False,
                  highlight=False, soft_wrap=True)


@app.command()
@guarded
def tracks(
    file: Annotated[Path | None, typer.Argument(
        help="Track table: Parquet, CSV or JSON (id, timestamp, latitude, longitude, "
             "altitude; optional groundspeed, vertical_rate, onground).")] = None,
    out: OutOpt = None,
    sample: Annotated[str | None, typer.Option(
        "--sample", help="A traffic package sample instead of a file, e.g. "
                         "ambulances/rega_zh (needs: pip install 'uamsim[tracks]').")] = None,
    scenario: Annotated[str | None, typer.Option(
        "--scenario", help="Scenario whose other settings (dt, dilation, vehicle, report) the "
                           "run uses (default: the packaged paper scenario).")] = None,
    altitude: Annotated[str | None, typer.Option(
        "--altitude", help="Altitude column (default: altitude, else geoaltitude).")] = None,
    si: Annotated[bool, typer.Option(
        "--si", help="The table is in m and m/s (default: ADS-B's ft, kt, ft/min).")] = False,
    force: ForceOpt = False,
    wait: WaitOpt = False,
) -> None:
    """Import observed flights (ADS-B tracks) as a run's flights and trajectories.

    Then: uamsim run --from dilation -o RUN_DIR (docs/tracks.md).
    """
    from uamsim.pipeline import run_pipeline
    from uamsim.scenario import Tracks, TrackUnits, load_scenario

    if (file is None) == (sample is None):
        raise InputError("tracks", None, "give a track FILE or --sample NAME (one of them)")
    sc = load_scenario(scenario)
    unit = TrackUnits(altitude="m", groundspeed="m/s", vertical_rate="m/s") if si else \
        TrackUnits()
    source = str(file.resolve()) if file is not None else None
    sc.demand.tracks = Tracks(file=source, sample=sample, altitude=altitude, units=unit)
    sc.demand.model = "tracks"
    if out is None:
        stem = file.name.split(".")[0] if file is not None else str(sample).replace("/", "-")
        out = Path("runs") / f"tracks-{stem}"
    run_pipeline(sc, _run_dir(out, sc), stages=["traffic"], console=console, force=force,
                 wait=wait)


@app.command()
@guarded
def export(
    run_dir: Annotated[Path, typer.Argument(help="Run directory (its trajectories).")],
    to: Annotated[str, typer.Option(
        "--to", help="traffic (Parquet for traffic.core.Traffic), bluesky (.scn) or "
                     "geojson (WGS 84).")],
    out: Annotated[Path | None, typer.Option(
        "-o", "--out", help="File to write (default: RUN_DIR/export/<scenario>.<ext>).")] = None,
    wait: WaitOpt = False,
) -> None:
    """Export a run's trajectories to the traffic package, BlueSky or GeoJSON (needs the
    scenario's airspace.origin for simulated x/y runs)."""
    from uamsim.export import export_run

    path = export_run(run_dir, to, out, wait=wait, console=console)
    console.print(str(path), markup=False, highlight=False, soft_wrap=True)


SweepFileArg = Annotated[str, typer.Argument(
    help="Sweep TOML file or packaged sweep name (e.g. paper_density).")]
SweepDirArg = Annotated[Path, typer.Argument(help="Sweep directory (holds results.duckdb).")]


@app.command()
@guarded
def sweep(
    sweep_file: SweepFileArg,
    out: Annotated[Path | None, typer.Option(
        "-o", "--out", help="Sweep directory (default: sweeps/<name>).")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Local worker processes (default: one per core).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Run on a Dask cluster, e.g. tcp://host:8786.")] = None,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="Run again the runs recorded as failed.")] = False,
    figures: Annotated[bool, typer.Option(
        "--figures/--no-figures", help="Draw the summary figures at the end.")] = True,
    force: ForceOpt = False,
    wait: WaitOpt = False,
) -> None:
    """Run many scenarios (axes x seeds); resumable; results in SWEEP_DIR/results.duckdb.

    Exit code 0: every run done; 1: the sweep finished but some runs failed (they are
    recorded; --retry-failed runs them again); 2: bad input, or the folder is not a sweep
    directory or is being written by another sweep; 3: the Dask scheduler was lost (the
    runs in flight stay pending: run the same command again).
    """
    from uamsim.rundir import safe_name
    from uamsim.sweep.figures import sweep_figures
    from uamsim.sweep.runner import run_sweep
    from uamsim.sweep.spec import load_sweep

    if scheduler is not None and workers is not None:
        raise InputError("--workers", None, "sets the local pool; with --scheduler the "
                         "cluster's workers are those started with `dask worker`")
    plan = load_sweep(sweep_file)
    out_dir = out if out is not None else Path("sweeps") / safe_name(plan.name, "sweep")
    report = run_sweep(plan, out_dir, workers=workers, scheduler=scheduler, console=console,
                       retry_failed=retry_failed, force=force, wait=wait)
    console.print(f"{report.done} done, {report.failed} failed, {report.skipped} skipped"
                  + (f"; {report.runs_per_minute:.1f} runs/min" if report.executed else ""))
    if report.failed:
        console.print(f'failed runs: uamsim query {out_dir} "SELECT run_hash, params, error '
                      "FROM runs WHERE status = 'failed'\"", markup=False)
    if figures and (report.done or report.skipped):
        x = plan.columns.get(plan.figures.x or "", plan.figures.x)
        paths = sweep_figures(out_dir, plan.figures.metrics or None, x)
        if paths:
            console.print(f"figures: {paths[0].parent} ({len(paths)})")
    if report.failed:
        raise typer.Exit(EXIT_FAILED_RUNS)


@app.command()
@guarded
def query(
    sweep_dir: SweepDirArg,
    sql: Annotated[str | None, typer.Argument(
        help="SQL (DuckDB). Without it: the tables and their columns.")] = None,
    csv: Annotated[bool, typer.Option("--csv", help="Print CSV instead of a table.")] = False,
) -> None:
    """Query a sweep's results with SQL (tables: runs, traffic_metrics, flights_summary, ...)."""
    from uamsim.sweep.query import describe, print_result
    from uamsim.sweep.query import query as run_query

    df = run_query(sweep_dir, sql) if sql is not None else describe(sweep_dir)
    print_result(df, console, csv=csv)


@app.command("sweep-figures")
@guarded
def sweep_figures_cmd(
    sweep_dir: SweepDirArg,
    metric: Annotated[list[str] | None, typer.Option(
        "--metric", help="traffic metric, feasible_share or table.column (repeatable).")] = None,
    x: Annotated[str | None, typer.Option("--x", help="Swept axis column on the x axis.")] = None,
    out: Annotated[Path | None, typer.Option(
        "-o", "--out", help="Folder (default: SWEEP_DIR/figures).")] = None,
) -> None:
    """Draw a metric vs a swept axis, one line per other axis value, spread over seeds."""
    from uamsim.sweep.figures import sweep_figures

    for path in sweep_figures(sweep_dir, metric or None, x, out):
        console.print(str(path))


UnitsOpt = Annotated[str | None, typer.Option(
    "--units", help="Report units: imperial (ft, mph, km; the paper's) or metric.")]


@app.command()
@guarded
def report(run_dir: Annotated[Path, typer.Argument(help="Run directory (any stages).")],
           units: UnitsOpt = None, wait: WaitOpt = False) -> None:
    """Write RUN_DIR/report/: the paper's figures, index.html and the traffic replay."""
    from pydantic import ValidationError

    from uamsim.config import validation_error
    from uamsim.pipeline import run_pipeline
    from uamsim.report.tables import load_run
    from uamsim.scenario import load_scenario

    scenario_file = _run_scenario_file(run_dir)
    load_run(run_dir)  # unreadable or missing tables -> one line, before anything is written
    sc = load_scenario(scenario_file)
    if units is not None:
        try:
            sc.report = type(sc.report).model_validate({**sc.report.model_dump(),
                                                        "units": units})
        except ValidationError as exc:
            raise validation_error("--units", exc) from None
    summary = run_pipeline(sc, run_dir, stages=["report"], console=console, adopt=True,
                           wait=wait)
    console.print(summary["report"]["path"], markup=False, highlight=False, soft_wrap=True)


VaryOpt = Annotated[list[str] | None, typer.Option(
    "--vary", help="PATH=V1,V2,... scenario values to compare (repeatable; all combinations).")]
SeedsOpt = Annotated[int, typer.Option("--seeds", min=1, help="Seeds per combination "
                                       "(the scenario's seed, +1, ...).")]
TrafficOnlyOpt = Annotated[bool, typer.Option(
    "--traffic-only", help="Run only the traffic stage (no feasible-mission column).")]


@app.command()
@guarded
def compare(scenario: ScenarioArg = None, vary: VaryOpt = None, seeds: SeedsOpt = 1,
            out: OutOpt = None, seed: SeedOpt = None, traffic_only: TrafficOnlyOpt = False,
            workers: Annotated[int | None, typer.Option(
                "--workers", help="Local worker processes (default: one per core).")] = None,
            force: ForceOpt = False, wait: WaitOpt = False) -> None:
    """Compare UTM alternatives side by side on identical demand (same seeds, same flights).

    Runs on the sweep engine: in parallel, resumable (the same command again runs only what
    is missing), results also in OUT/results.duckdb for `uamsim query OUT`. Exit code 1 when
    some runs failed. Example: uamsim compare paper --vary
    traffic.avoidance=mvp,orca,straight --vary traffic.access=free,strategic --seeds 5
    """
    import math

    from uamsim.compare import compare as run_compare
    from uamsim.compare import parse_vary
    from uamsim.rundir import safe_name
    from uamsim.sweep.spec import check_run_count

    sc = _scenario(scenario, seed)
    varies = parse_vary(vary or [])
    combos = math.prod(len(values) for _, values in varies)
    check_run_count(combos * seeds, "--seeds", None, f"{combos} combination(s) x {seeds} "
                    "seed(s)")
    out = out if out is not None else Path("runs") / f"compare-{safe_name(sc.name)}-seed{sc.seed}"
    stages = ["traffic"] if traffic_only else None
    table = run_compare(sc, varies, [sc.seed + i for i in range(seeds)], out, stages,
                        console=console, workers=workers, force=force, wait=wait)
    if table.attrs.get("failed_runs"):
        raise typer.Exit(EXIT_FAILED_RUNS)


def main() -> None:
    """Entry point of the ``uamsim`` script."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
