"""The ``uamsim`` command line (typer). User mistakes print one line and exit with code 2."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console

from uamsim.errors import InputError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Evaluate eVTOL aircraft inside simulated Urban Air Mobility traffic.")
console = Console()
err_console = Console(stderr=True)

ScenarioArg = Annotated[str | None, typer.Argument(
    help="Scenario TOML file or packaged name (default: the packaged 'paper' scenario).")]
OutOpt = Annotated[Path | None, typer.Option("-o", "--out", help="Run directory.")]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Override the scenario's seed.")]


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn an InputError into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except InputError as exc:
            err_console.print(f"error: {exc}", markup=False, highlight=False, soft_wrap=True)
            raise typer.Exit(2) from None

    return wrapper


def _scenario(scenario: str | None, seed: int | None):  # noqa: ANN202
    from uamsim.scenario import load_scenario

    sc = load_scenario(scenario)
    if seed is not None:
        if seed < 0:
            raise InputError("--seed", None, "must be >= 0")
        sc.seed = seed
    return sc


def _run_dir(out: Path | None, sc: Any) -> Path:
    return out if out is not None else Path("runs") / f"{sc.name}-seed{sc.seed}"


@app.command()
@guarded
def traffic(scenario: ScenarioArg = None, out: OutOpt = None, seed: SeedOpt = None) -> None:
    """Run the UTM traffic simulation: flights, trajectories, losses of separation, metrics."""
    from uamsim.pipeline import run_pipeline

    sc = _scenario(scenario, seed)
    run_pipeline(sc, _run_dir(out, sc), stages=["traffic"], console=console)


@app.command()
@guarded
def run(scenario: ScenarioArg = None, out: OutOpt = None, seed: SeedOpt = None) -> None:
    """Run the whole pipeline on a scenario (default: the packaged paper scenario)."""
    from uamsim.pipeline import ALL_STAGES, run_pipeline

    sc = _scenario(scenario, seed)
    run_pipeline(sc, _run_dir(out, sc), stages=list(ALL_STAGES), console=console)


RunDirArg = Annotated[Path, typer.Argument(help="Run directory written by the traffic stage.")]
ProfileOpt = Annotated[str | None, typer.Option(
    "--profile", help="Mission profile TOML file or packaged name (default: the scenario's).")]


@app.command()
@guarded
def dilate(run_dir: RunDirArg, profile: ProfileOpt = None, seed: SeedOpt = None) -> None:
    """Dilate a run's finished flights into full 3D mission profiles (the paper's Algorithm 1)."""
    from uamsim.dilation.stage import check_inputs
    from uamsim.pipeline import run_pipeline
    from uamsim.resources import resolve
    from uamsim.scenario import load_scenario

    scenario_file = run_dir / "scenario.toml"
    if not scenario_file.is_file():
        raise InputError(scenario_file, None, "file not found (run the traffic stage first)")
    check_inputs(run_dir)
    sc = load_scenario(scenario_file)
    if profile is not None:
        sc.dilation.profile = str(resolve("profiles", profile, file="--profile").resolve())
    if seed is not None:
        if seed < 0:
            raise InputError("--seed", None, "must be >= 0")
        sc.dilation.seed = seed
    run_pipeline(sc, run_dir, stages=["dilation"], console=console)


def main() -> None:
    """Entry point of the ``uamsim`` script."""
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
