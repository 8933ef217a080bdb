"""Chaining the stages over one run directory.

A stage is a module with ``check(scenario)`` (validate every input it will need, write
nothing) and ``run(scenario, run_dir, console) -> dict`` (write its tables, return a summary);
which stages there are, in which order, and what each writes is :data:`uamsim.catalog.CATALOG`
(or the catalog a caller passes: a sweep's, with stages of its own).
All stages are checked before anything is written, so bad input leaves no run directory.
The run directory is owned and locked while the stages write (uamsim.rundir): one writer at a
time, and only files uamsim wrote there are ever replaced or removed.
"""

from __future__ import annotations

import contextlib
import importlib
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from rich.console import Console
from rich.table import Table

from uamsim import rundir
from uamsim.catalog import CATALOG, RUN_FILES, Catalog
from uamsim.errors import InputError
from uamsim.io import owned_files, read_arrow, read_json, register, remove_owned, write_json
from uamsim.scenario import Scenario, scenario_hash

#: seconds between "still running" lines of a stage (progress of stages without a bar)
HEARTBEAT = 30.0


def stage_module(name: str, catalog: Catalog = CATALOG) -> ModuleType:
    """The module implementing stage ``name`` (imported on first use)."""
    return importlib.import_module(catalog.stage(name).module)


def _legacy_run(folder: Path) -> bool:
    """A run directory written before ownership markers: scenario.toml and a summary.json
    with uamsim's keys."""
    if not (folder / "scenario.toml").is_file():
        return False
    try:
        summary = read_json(folder / "summary.json")
    except InputError:
        return False
    return isinstance(summary, dict) and {"scenario", "timings"} <= set(summary)


def run_pipeline(sc: Scenario, run_dir: Path, stages: list[str],
                 console: Console | None = None, *, force: bool = False, adopt: bool = False,
                 wait: bool = False, catalog: Catalog = CATALOG) -> dict[str, Any]:
    """Check, then run, the named stages on ``run_dir``; returns the stages' summaries.

    ``force``: write into a non-empty folder uamsim did not make (its files stay untouched);
    ``adopt``: ``run_dir`` was named by the user as an existing run directory; ``wait``: wait
    for another writer of ``run_dir`` instead of refusing; ``catalog``: the stages there are
    (default: uamsim's; :meth:`~uamsim.catalog.Catalog.with_stages` adds one's own).
    """
    console = console or Console(quiet=True)
    modules = [(name, stage_module(name, catalog)) for name in stages]
    run_dir = Path(run_dir)
    writes = (*RUN_FILES, *(n for s in stages for n in catalog.outputs(s)))
    opts: dict[str, Any] = {"layout": catalog.run_layout(), "legacy": _legacy_run,
                            "force": force, "adopt": adopt, "writes": writes,
                            "check": lambda owned: _check_scenario_file(sc, run_dir, owned)}
    rundir.claim(run_dir, "run", **opts)  # a refusal costs no stage check
    order = catalog.stage_names
    fresh = min(order.index(name) for name in stages) == 0
    if not fresh:  # a re-run reads the earlier stages' tables: they must be there
        check_inputs(run_dir, min(stages, key=order.index), catalog)
    for _, mod in modules:
        mod.check(sc)
    info = {"scenario_hash": scenario_hash(sc), "scenario": sc.name, "seed": sc.seed}
    with rundir.writing(run_dir, "run", wait=wait, console=console, info=info, **opts):
        summary_path = run_dir / "summary.json"
        summaries: dict[str, Any] = {}
        if not fresh and summary_path.is_file():  # a stage re-run keeps the others' summaries
            summaries = _old_summary(summary_path)
        if fresh:
            _remove_previous(run_dir, console)
        else:
            _remove_stale(run_dir, stages, summaries, console, catalog)
        sc.write(run_dir / "scenario.toml")
        summaries.update(scenario=sc.name, seed=sc.seed)
        summaries.setdefault("timings", {})
        for i, (name, mod) in enumerate(modules, 1):
            t0 = time.perf_counter()
            console.print(f"[{i}/{len(modules)}] {name} stage", style="bold", highlight=False)
            with _Heartbeat(console, name):
                summaries[name] = mod.run(sc, run_dir, console)
            summaries["timings"][name] = time.perf_counter() - t0
            register(run_dir, *(n for n in catalog.outputs(name) if (run_dir / n).exists()))
            write_json(summaries, summary_path)  # after every stage: a later failure keeps it
    console.print(run_summary(summaries, run_dir, ran=stages, order=order))
    return summaries


@contextlib.contextmanager
def writing_into(run_dir: Path, writes: Sequence[str], *, wait: bool = False,
                 console: Console | None = None,
                 catalog: Catalog = CATALOG) -> Iterator[dict[str, Any]]:
    """Own and lock an existing run directory while a command outside the pipeline
    (``uamsim sensitivity``, ``uamsim export``) writes ``writes`` into it: one writer at a time
    (a run into the same folder waits or is refused), and a user's file of the same name is
    never overwritten. Yields the marker (uamsim.rundir.writing)."""
    opts: dict[str, Any] = {"layout": catalog.run_layout(), "legacy": _legacy_run,
                            "adopt": True, "writes": tuple(writes)}
    with rundir.writing(Path(run_dir), "run", wait=wait, console=console, **opts) as marker:
        yield marker


def check_inputs(run_dir: Path, first: str, catalog: Catalog = CATALOG) -> None:
    """``run_dir`` holds what a run from stage ``first`` on reads: the tables ``first``
    declares as its inputs, and at least one table of an earlier stage (InputError if not,
    before anything is written: a folder that is not a run directory is not taken as one)."""
    order = catalog.stage_names
    earlier = order[:order.index(first)]
    for name in catalog.stage(first).inputs:
        if not (run_dir / name).is_file():
            writer = next((t.stage for t in catalog.tables if t.file == name), None)
            hint = f"run the {writer} stage first" if writer else "run the earlier stages first"
            raise InputError(run_dir / name, None, f"file not found: the {first} stage reads "
                             f"it ({hint})")
    if not any((run_dir / n).exists() for s in earlier for n in catalog.outputs(s)):
        raise InputError(run_dir, None, f"holds no table of the {', '.join(earlier)} "
                         f"stage{'s' if len(earlier) > 1 else ''}: not a run directory to "
                         f"re-run from {first} (run `uamsim run -o {run_dir}` first)")


def _check_scenario_file(sc: Scenario, run_dir: Path, owned: set[str]) -> None:
    """Refuse to write the resolved scenario over the user's scenario file being run."""
    scenario_file = run_dir / "scenario.toml"
    if (sc.source and "scenario.toml" not in owned and scenario_file.exists()
            and Path(sc.source).resolve() == scenario_file.resolve()):
        raise InputError(scenario_file, None, "is the scenario file being run: uamsim would "
                         "overwrite it with the resolved scenario, so it refuses; choose "
                         "another run directory (-o)")


def _old_summary(path: Path) -> dict[str, Any]:
    summary = read_json(path)
    if not isinstance(summary, dict):
        raise InputError(path, None, "not a uamsim summary (expected a JSON object)")
    return summary


class _Heartbeat:
    """A line every :data:`HEARTBEAT` seconds while a stage runs: progress for stages that
    have no progress bar of their own (and a sign of life for those that do)."""

    def __init__(self, console: Console, name: str) -> None:
        self.console, self.name = console, name
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> _Heartbeat:
        if not self.console.quiet:
            self._thread = threading.Thread(target=self._beat, daemon=True,
                                            name=f"uamsim-heartbeat-{self.name}")
            self._thread.start()
        return self

    def _beat(self) -> None:
        t0 = time.monotonic()
        while not self._stop.wait(HEARTBEAT):
            self.console.print(f"  {self.name} stage still running "
                               f"({time.monotonic() - t0:,.0f} s)", highlight=False)

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


def _remove_previous(run_dir: Path, console: Console) -> None:
    """A run from the first stage replaces the whole previous run: remove what it wrote."""
    removed = [n for n in sorted(owned_files(run_dir) or ()) if remove_owned(run_dir, n)]
    if removed:
        console.print(f"replacing the previous run in {run_dir} ({len(removed)} outputs "
                      "removed)", highlight=False)


def _remove_stale(run_dir: Path, stages: list[str], summaries: dict[str, Any],
                  console: Console, catalog: Catalog = CATALOG) -> None:
    """Remove the outputs (and summaries) of the stages after the last one being run, and
    what commands outside the pipeline made from the tables being replaced."""
    order = catalog.stage_names
    first = min(order.index(name) for name in stages)
    last = max(order.index(name) for name in stages)
    for later in order[last + 1:]:
        removed = [n for n in catalog.outputs(later) if remove_owned(run_dir, n)]
        summaries.pop(later, None)
        summaries.get("timings", {}).pop(later, None)
        if removed:
            console.print(f"removed the {later} stage's outputs ({', '.join(removed)}): they "
                          "were made from the tables being replaced")
    for stage in order[first:]:
        removed = [n for n in catalog.derived_outputs(stage) if remove_owned(run_dir, n)]
        if removed:
            console.print(f"removed {', '.join(removed)}: made from the {stage} stage's "
                          "tables, which are being replaced")


def stages_from(first: str, catalog: Catalog = CATALOG) -> list[str]:
    """The pipeline's stages from ``first`` on (for ``uamsim run --from``)."""
    names = catalog.stage_names
    if first not in names:
        raise InputError("--from", None, f"unknown stage {first!r} (stages: "
                         f"{', '.join(names)})")
    return list(names[names.index(first):])


def run_summary(summaries: dict[str, Any], run_dir: Path, ran: list[str] | None = None,
                order: tuple[str, ...] = CATALOG.stage_names) -> Table:
    """Closing table of a run: time per stage, energy and C-rate extremes, where things are.

    ``ran``: the stages this invocation ran (default: every stage timed); the total counts
    only them, an earlier run's stage times are shown as such (``run --from``).
    """
    table = Table(title=f"Run summary: {summaries.get('scenario', '')}", show_header=False)
    table.add_column("what")
    table.add_column("value", justify="right")
    timings = summaries.get("timings", {})
    ran = list(timings) if ran is None else ran
    for name in order:
        if name in timings:
            when = "" if name in ran else " (earlier run)"
            table.add_row(f"{name} stage{when}", f"{timings[name]:.2f} s")
    this_run = [timings[name] for name in ran if name in timings]
    if this_run:
        label = "total" if len(this_run) == len(timings) else "total, this run"
        table.add_row(label, f"{sum(this_run):.2f} s")
    mission_file = run_dir / "mission_results.parquet"
    seg_file = run_dir / "segment_results.parquet"
    if mission_file.is_file() and seg_file.is_file():
        m = read_arrow(mission_file).to_pandas()
        seg = read_arrow(seg_file).to_pandas()
        ok = m[m["feasible"]]
        if len(ok):
            kwh = ok["energy_used"] / 3.6e6
            table.add_row("energy, feasible missions", f"{kwh.min():.2f} - {kwh.max():.2f} kWh")
            fseg = seg[seg["mission_id"].isin(ok["mission_id"])]
            worst = fseg.loc[fseg["max_c_rate"].idxmax()]
            table.add_row("max C-rate, feasible missions",
                          f"{worst['max_c_rate']:.2f} C ({worst['segment']})")
            table.add_row("min voltage, feasible missions", f"{fseg['min_voltage'].min():.1f} V")
    report = run_dir / "report" / "index.html"
    if report.is_file():
        table.add_row("report", str(report))
    table.add_row("run directory", str(run_dir))
    return table
