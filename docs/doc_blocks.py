"""Helpers of the documentation's generator scripts (docs/envelope_wind.py,
docs/vertiport_figures.py, docs/traffic_figures.py): generated blocks between markers in a
page, and ``uamsim compare`` runs in this process.

A block sits in its page between ``<!-- NAME:begin (python docs/SCRIPT --write) -->`` and
``<!-- NAME:end -->``; the script's ``--write`` replaces it, and a test in tests/ regenerates it
and fails when the page disagrees.

``uamsim compare`` runs its combinations in worker processes; the scripts run the same plan
(``uamsim.compare.plan_compare``: the same scenarios, seeds and run hashes) one run after the
other in this process, read each run's metrics from its summary.json with the catalog (as the
comparison's store does) and format the cells with the comparison's own ``cell``, so a table
here is the one ``uamsim compare`` prints, restricted to the columns a page shows.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from rich.console import Console

from uamsim.catalog import CATALOG
from uamsim.compare import _aggregate, plan_compare
from uamsim.pipeline import run_pipeline
from uamsim.report.comparison import cell
from uamsim.scenario import Scenario, scenario_from_dict
from uamsim.sweep.spec import run_hash

ROOT = Path(__file__).resolve().parent.parent


# ---------------------------------------------------------------- blocks in a page
def markers(name: str, script: str) -> tuple[str, str]:
    return (f"<!-- {name}:begin (python docs/{script} --write) -->", f"<!-- {name}:end -->")


def block(name: str, script: str, text: str) -> str:
    begin, end = markers(name, script)
    return f"{begin}\n{text}\n{end}"


def current_block(name: str, script: str, path: Path) -> str | None:
    """The block ``name`` of a page as it stands (None if it has none)."""
    begin, end = markers(name, script)
    doc = path.read_text(encoding="utf-8")
    if begin not in doc or end not in doc:
        return None
    return doc[doc.index(begin): doc.index(end) + len(end)]


def write_blocks(script: str, blocks: dict[str, tuple[Path, str]]) -> None:
    """Replace every block (name -> (page, text)) in its page."""
    for name, (path, text) in blocks.items():
        old = current_block(name, script, path)
        if old is None:
            begin, end = markers(name, script)
            raise SystemExit(f"{path}: no {begin!r} ... {end!r} block to replace")
        doc = path.read_text(encoding="utf-8")
        path.write_text(doc.replace(old, block(name, script, text)), encoding="utf-8")
        print(f"updated {path.relative_to(ROOT)} ({name})")


def main(doc: str | None, script: str, page: Path, make: Callable[[], dict[str, str]]) -> None:
    """A generator script's command line: print its blocks, ``--write`` puts them in ``page``."""
    ap = argparse.ArgumentParser(description=(doc or script).splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"replace the blocks in {page.name}")
    args = ap.parse_args()
    texts = make()
    for name, text in texts.items():
        print(f"--- {name}\n{text}\n")
    if args.write:
        write_blocks(script, {n: (page, t) for n, t in texts.items()})


def mission_split(mr: pd.DataFrame) -> tuple[str, str]:
    """(infeasible missions by first failed segment and reason, feasible by binding limit),
    most first, as docs/paper_sensitivity.py words them."""
    bad = mr[~mr["feasible"]].groupby(["first_failed_segment", "reason"]).size()
    fails = ", ".join(f"{s} ({r}) {n}" for (s, r), n in
                      sorted(bad.items(), key=lambda kv: (-kv[1], kv[0])))
    binding = mr.loc[mr["feasible"], "binding_limit"].value_counts()
    bound = ", ".join(f"{k} {n}" for k, n in sorted(binding.items(),
                                                      key=lambda kv: (-kv[1], kv[0])))
    return fails or "none", bound or "none"


# ---------------------------------------------------------------- compare, in this process
@dataclass
class Run:
    values: dict[str, str]     # compare's key column -> the value as given
    seed: int
    scenario: Scenario
    path: Path                 # its run directory (until the Runs are closed)
    summary: dict[str, Any]


class Runs:
    """Pipeline runs in one temporary directory, each scenario run once (by its run hash,
    as ``uamsim sweep`` and ``compare`` de-duplicate): ``with Runs() as runs:``."""

    def __init__(self) -> None:
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self._done: dict[tuple[str, tuple[str, ...]], Run] = {}

    def __enter__(self) -> Runs:
        self._tmp = tempfile.TemporaryDirectory(prefix="uamsim-docs-")
        return self

    def __exit__(self, *exc: object) -> None:
        assert self._tmp is not None
        self._tmp.cleanup()
        self._done.clear()

    @property
    def count(self) -> int:
        """How many pipeline runs were made."""
        return len(self._done)

    def _run(self, sc: Scenario, stages: list[str], values: dict[str, str]) -> Run:
        assert self._tmp is not None, "use Runs() as a context manager"
        key = (run_hash(sc.to_toml()), tuple(stages))
        if key not in self._done:
            path = Path(self._tmp.name) / f"run{len(self._done)}"
            run_pipeline(sc, path, stages, console=Console(quiet=True))
            summary = json.loads((path / "summary.json").read_text(encoding="utf-8"))
            self._done[key] = Run(values, sc.seed, sc, path, summary)
        done = self._done[key]
        return Run(values, done.seed, done.scenario, done.path, done.summary)

    def single(self, sc: Scenario, stages: list[str]) -> Run:
        """``uamsim run`` of ``sc`` through ``stages``."""
        return self._run(sc, stages, {})

    def compare(self, sc: Scenario, varies: list[tuple[str, list[Any]]], seeds: Sequence[int],
                stages: list[str]) -> tuple[list[str], list[Run]]:
        """``uamsim compare``'s plan for ``varies`` x ``seeds``, one run after the other;
        returns (the table's key columns, the runs in the plan's order)."""
        plan = plan_compare(sc, varies, list(seeds), stages)
        by_hash = {r.run_hash: r for r in plan.sweep.runs}
        source = plan.sweep.base_source
        runs = []
        for values, _seed, h in plan.cases:
            spec = by_hash[h]
            run_sc = scenario_from_dict(tomllib.loads(spec.scenario_toml), source=source)
            runs.append(self._run(run_sc, stages, values))
        return plan.keys, runs


def compare_table(keys: list[str], runs: list[Run], metrics: Sequence[str],
                  headers: Sequence[str] | None = None) -> str:
    """The comparison's table as ``uamsim compare`` aggregates and formats it (mean over
    seeds, ``± sd`` with several), restricted to ``metrics`` (catalog keys), as Markdown."""
    rows = [{**r.values, "seed": r.seed, **CATALOG.run_metrics(r.summary)} for r in runs]
    per_run = pd.DataFrame(rows)
    for m in CATALOG.metrics_where(compare=True):
        if m.key not in per_run:
            per_run[m.key] = float("nan")
    n_seeds = len({r.seed for r in runs})
    table = _aggregate(per_run, keys, n_seeds)
    specs = [CATALOG.metric(k) for k in metrics]
    head = list(headers or keys) + [m.header for m in specs if m is not None]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, row in table.iterrows():
        cells = [str(row[k]) for k in keys] + [cell(row, m) for m in specs if m is not None]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
