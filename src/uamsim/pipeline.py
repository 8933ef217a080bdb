"""Chaining the stages over one run directory.

A stage is a module with ``check(scenario)`` (validate every input it will need, write
nothing) and ``run(scenario, run_dir, console) -> dict`` (write its tables, return a summary).
All stages are checked before anything is written, so bad input leaves no run directory.
"""

from __future__ import annotations

import importlib
import json
import time
from pathlib import Path
from types import ModuleType
from typing import Any

from rich.console import Console

from uamsim.io import write_json
from uamsim.scenario import Scenario

#: stage name -> module implementing check() and run(), in pipeline order
STAGE_MODULES: dict[str, str] = {
    "traffic": "uamsim.traffic.stage",
    "dilation": "uamsim.dilation.stage",
    "evaluation": "uamsim.performance.stage",
}
ALL_STAGES: tuple[str, ...] = tuple(STAGE_MODULES)


def stage_module(name: str) -> ModuleType:
    return importlib.import_module(STAGE_MODULES[name])


def run_pipeline(sc: Scenario, run_dir: Path, stages: list[str],
                 console: Console | None = None) -> dict[str, Any]:
    """Check, then run, the named stages on ``run_dir``; returns the stages' summaries."""
    console = console or Console(quiet=True)
    modules = [(name, stage_module(name)) for name in stages]
    for _, mod in modules:
        mod.check(sc)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    sc.write(run_dir / "scenario.toml")
    summary_path = run_dir / "summary.json"
    summaries: dict[str, Any] = {}
    if summary_path.is_file():  # a stage re-run on an existing run keeps the others' summaries
        summaries = json.loads(summary_path.read_text(encoding="utf-8"))
    summaries.update(scenario=sc.name, seed=sc.seed)
    summaries.setdefault("timings", {})
    for name, mod in modules:
        t0 = time.perf_counter()
        summaries[name] = mod.run(sc, run_dir, console)
        summaries["timings"][name] = time.perf_counter() - t0
        write_json(summaries, summary_path)  # after every stage: a later failure keeps it
    console.print(f"run directory: {run_dir}")
    return summaries
