"""``uamsim compare``: UTM alternatives side by side on identical demand.

Every combination of the ``--vary PATH=V1,V2,...`` values (Cartesian product) runs through
the pipeline with the same seed(s), hence the same flight list: the i-th flight of a run has
the same origin, destination and (Poisson/schedule) desired departure in every combination
(demand draws one pair per flight from the scenario's seed; see ``traffic.demand.draw_od``);
only when it is created (density mode: when an earlier flight finishes) depends on the traffic.

A comparison is a sweep (uamsim.sweep): planned and checked the same way (every combination's
scenario validated, every stage checked, before anything runs), run by the same engine (local
worker processes, ``--workers``; resumable: the same command again runs only what is not
recorded yet) into ``OUT/results.duckdb``, which ``uamsim query OUT`` reads. The runs go into
``OUT/runs/<combination>-seed<N>/``; the table into ``OUT/compare.parquet``, ``compare.csv`` and
``compare.md`` (one row per combination, mean over seeds, and ``*_std`` columns with several
seeds), the per-run rows into ``OUT/compare_runs.parquet`` and an HTML page of the table with
links to the runs into ``OUT/index.html`` (uamsim.report.comparison; a run's own report, built
afterwards with ``uamsim report``, shows the table too). The columns are the catalog's metrics
marked ``compare`` (uamsim.catalog).
"""

from __future__ import annotations

import itertools
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from rich.console import Console
from rich.table import Table

from uamsim import rundir
from uamsim.catalog import CATALOG
from uamsim.config import drop_none
from uamsim.errors import InputError
from uamsim.io import register, write_table, write_text
from uamsim.report.comparison import cell, render_compare_page
from uamsim.scenario import Scenario
from uamsim.sweep.runner import record_runs
from uamsim.sweep.spec import Expansion, Sweep, column_names, stage_list
from uamsim.sweep.store import DB_NAME, ResultsStore

#: the compared metrics, in column order
METRICS = CATALOG.metrics_where(compare=True)
#: what a comparison writes into its folder (owned and locked like a run directory)
WRITES = ("runs", "compare_runs.parquet", "compare.parquet", "compare.csv", "compare.md",
          "index.html", DB_NAME)
LAYOUT = (*WRITES, f"{DB_NAME}.wal")


def parse_vary(items: list[str]) -> list[tuple[str, list[Any]]]:
    """``["traffic.avoidance=mvp,orca"]`` -> ``[("traffic.avoidance", ["mvp", "orca"])]``.

    Values are read as TOML scalars when they parse as one (numbers, booleans, quoted
    strings), else as plain strings (``"500 m"`` works either way)."""
    out: list[tuple[str, list[Any]]] = []
    for item in items:
        path, sep, values = item.partition("=")
        path = path.strip()
        if not sep or not path or not values.strip():
            raise InputError("--vary", item, "expected PATH=VALUE1,VALUE2,...")
        if any(p == path for p, _ in out):
            raise InputError("--vary", item, f"{path} is varied twice")
        parsed = [_scalar(v.strip()) for v in values.split(",")]
        keys = [(type(v).__name__, v) for v in parsed]  # 1 and true are different values
        twice = [v for i, v in enumerate(parsed) if keys[i] in keys[:i]]
        if twice:  # the same runs again: a column of identical rows, twice the work
            raise InputError("--vary", item, f"the value {twice[0]!r} is given twice")
        out.append((path, parsed))
    return out


def _scalar(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _keys(paths: list[str]) -> list[str]:
    """Column names of the varied paths: the last part, or the last two where the last part
    repeats (``JFK.pads``, ``LGA.pads``)."""
    leaves = [p.split(".")[-1] for p in paths]
    return [".".join(p.split(".")[-2:]) if leaves.count(leaf) > 1 else leaf
            for p, leaf in zip(paths, leaves, strict=True)]


def _label(params: dict[str, Any]) -> str:
    parts = [f"{k}-{v}" for k, v in zip(_keys(list(params)), params.values(), strict=True)]
    return "_".join("".join(c if c.isalnum() or c in "-." else "-" for c in s) for s in parts)


@dataclass
class Plan:
    """A comparison as a sweep, and which run each combination and seed is."""

    sweep: Sweep
    keys: list[str]                                  # the table's key columns (path leaves)
    cases: list[tuple[dict[str, str], int, str]]     # (key -> value as given, seed, run hash)


def plan_compare(sc: Scenario, varies: list[tuple[str, list[Any]]], seeds: list[int],
                 stages: list[str] | None = None) -> Plan:
    """Every (combination, seed) validated and checked, in product order, as a sweep whose
    runs are named ``<combination>-seed<N>``."""
    if not varies:
        raise InputError("--vary", None, "give at least one PATH=VALUE1,VALUE2,...")
    stages = stage_list(stages, CATALOG, "--traffic-only", "stages")
    paths = [p for p, _ in varies]
    source = Path(sc.source) if sc.source else None
    expansion = Expansion("--vary", source, drop_none(sc.model_dump(mode="json")), stages,
                          paths, True, CATALOG)
    keys = _keys(paths)
    cases = []
    for combo in itertools.product(*(vals for _, vals in varies)):
        values = dict(zip(paths, combo, strict=True))
        for seed in seeds:
            folder = rundir.safe_name(f"{_label(values)}-seed{seed}")
            h = expansion.add(values, {p: p for p in paths}, seed, folder)
            cases.append(({k: str(v) for k, v in zip(keys, combo, strict=True)}, seed, h))
    sweep = Sweep(name=f"compare-{sc.name}", file=None, base_source=source, stages=stages,
                  axes=paths, columns=column_names(paths), runs=expansion.runs)
    return Plan(sweep, keys, cases)


def compare(sc: Scenario, varies: list[tuple[str, list[Any]]], seeds: list[int], out: Path,
            stages: list[str] | None = None, console: Console | None = None, *,
            workers: int | None = None, force: bool = False,
            wait: bool = False) -> pd.DataFrame:
    """Run every combination x seed not yet recorded in ``out``, write and print the
    side-by-side table; returns it (``table.attrs["failed_runs"]``: runs that failed)."""
    console = console or Console(quiet=True)
    if workers is not None and workers < 1:
        raise InputError("--workers", None, "must be >= 1")
    plan = plan_compare(sc, varies, seeds, stages)
    out = Path(out)
    with rundir.writing(out, "compare", layout=LAYOUT, force=force, wait=wait, console=console,
                        legacy=lambda d: (d / "compare.parquet").is_file(), writes=WRITES):
        record_runs(plan.sweep, out, workers=workers, console=console)
        per_run = per_run_table(plan, out)
        table = _aggregate(per_run, plan.keys, len(seeds))
        identical = same_flight_list(out, plan)
        write_table(per_run, out / "compare_runs.parquet")
        write_table(table, out / "compare.parquet")
        write_text(table.to_csv(index=False), out / "compare.csv")
        write_text(_markdown(table, plan.keys, seeds, identical), out / "compare.md")
        write_text(render_compare_page(out), out / "index.html")
        register(out, "runs")
    failed = int((per_run["status"] != "done").sum())
    table.attrs["failed_runs"] = failed
    console.print(rich_table(table, plan.keys, seeds))
    console.print(f"same flight list in every combination: {'yes' if identical else 'NO'}")
    if failed:
        console.print(f"{failed} run{'s' if failed > 1 else ''} failed (no metrics): uamsim "
                      f"query {out} \"SELECT run_hash, run_dir, error FROM runs WHERE status = "
                      "'failed'\"", markup=False)
    console.print(f"comparison written to {out}")
    return table


def _store_rows(out: Path, table: str, sql: str, hashes: list[str]) -> pd.DataFrame:
    """``sql`` on the comparison's store, ``_plan(run_hash)`` holding this plan's runs; an
    empty frame if the store has no ``table`` (no run produced it)."""
    with ResultsStore(out / DB_NAME).reading() as con:
        present = con.execute("SELECT table_name FROM information_schema.tables WHERE "
                              "table_name = ?", [table]).fetchall()
        if not present:
            return pd.DataFrame({"run_hash": pd.Series(dtype=str)})
        con.register("_plan", pd.DataFrame({"run_hash": hashes}))
        return con.execute(sql).df()


def per_run_table(plan: Plan, out: Path) -> pd.DataFrame:
    """One row per (combination, seed): the varied values as given, seed, the compared
    metrics (from the store's run_metrics), status and run directory."""
    hashes = [h for _, _, h in plan.cases]
    runs = _store_rows(out, "runs", "SELECT run_hash, status, run_dir FROM runs JOIN _plan "
                       "USING (run_hash)", hashes).set_index("run_hash")
    metrics = _store_rows(out, "run_metrics", "SELECT * FROM run_metrics JOIN _plan "
                          "USING (run_hash)", hashes).set_index("run_hash")
    rows = []
    for values, seed, h in plan.cases:
        got = metrics.loc[h] if h in metrics.index else pd.Series(dtype=float)
        rows.append({**values, "seed": seed,
                     **{m.key: float(got.get(m.key, np.nan)) for m in METRICS},
                     "status": runs.loc[h, "status"], "run_dir": runs.loc[h, "run_dir"]})
    return pd.DataFrame(rows)


def same_flight_list(out: Path, plan: Plan) -> bool:
    """Do the runs of each seed list the same origin/destination pairs, flight by flight,
    over the flights that all of them created? (From the store's flights_summary.)"""
    hashes = sorted({h for _, _, h in plan.cases})
    flights = _store_rows(out, "flights_summary", "SELECT run_hash, flight_id, origin_x, "
                          "origin_y, destination_x, destination_y FROM flights_summary "
                          "JOIN _plan USING (run_hash) ORDER BY run_hash, flight_id", hashes)
    cols = ["origin_x", "origin_y", "destination_x", "destination_y"]
    by_run = {h: g[cols].to_numpy() for h, g in flights.groupby("run_hash")}
    for seed in dict.fromkeys(s for _, s, _ in plan.cases):
        tabs = [by_run.get(h, np.empty((0, 4))) for _, s, h in plan.cases if s == seed]
        n = min(len(t) for t in tabs)
        if not all(np.array_equal(t[:n], tabs[0][:n]) for t in tabs[1:]):
            return False
    return True


def _aggregate(per_run: pd.DataFrame, keys: list[str], n_seeds: int) -> pd.DataFrame:
    cols = [m.key for m in METRICS if per_run[m.key].notna().any()]
    grouped = per_run.groupby(keys, sort=False)[cols]
    table = grouped.mean().reset_index()
    if n_seeds > 1:
        std = grouped.std(ddof=1).reset_index()
        for k in cols:
            table[f"{k}_std"] = std[k]
    table.insert(len(keys), "seeds", n_seeds)
    return table


def _shown(table: pd.DataFrame) -> list[Any]:
    return [m for m in METRICS if m.key in table.columns]


def rich_table(table: pd.DataFrame, keys: list[str], seeds: list[int]) -> Table:
    """The comparison as a rich table, one column per combination (mean ± standard deviation
    over seeds), one row per metric."""
    t = Table(title=f"UTM alternatives on identical demand (seeds {_seed_text(seeds)})")
    t.add_column("\n".join(keys), style="bold")
    for _, row in table.iterrows():
        t.add_column("\n".join(str(row[k]) for k in keys), justify="right")
    for m in _shown(table):
        t.add_row(m.header, *[cell(row, m) for _, row in table.iterrows()])
    return t


def _seed_text(seeds: list[int]) -> str:
    return ", ".join(map(str, seeds)) if len(seeds) <= 5 else f"{seeds[0]}..{seeds[-1]}"


def _markdown(table: pd.DataFrame, keys: list[str], seeds: list[int], identical: bool) -> str:
    shown = _shown(table)
    head = keys + [m.header for m in shown]
    lines = [f"# UTM alternatives on identical demand (seeds {_seed_text(seeds)})", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, row in table.iterrows():
        cells = [str(row[k]) for k in keys] + [cell(row, m) for m in shown]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Same flight list in every combination: {'yes' if identical else 'no'}.",
              "Mean over seeds" + (" ± sample standard deviation." if len(seeds) > 1 else ".")]
    return "\n".join(lines) + "\n"
