"""Helpers of the sweep tests: tiny sweep files, a probe stage, reading a store back.

The probe stage (registered in ``pipeline.STAGE_MODULES`` by the tests that use it, and sent
to the workers through the task) raises for ``n_agents == PROBE_FAIL_AGENTS``, so a sweep has
a run that fails inside a stage after passing validation, and kills its worker process for
``n_agents == PROBE_CRASH_AGENTS``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd

from uamsim.sweep.store import ResultsStore

PROBE_FAIL_AGENTS = 4
PROBE_CRASH_AGENTS = 6  # the probe kills its worker process (as an out-of-memory kill would)
#: columns that legitimately differ between two executions of the same run
VOLATILE = {"worker", "started_at", "finished_at", "wall_time", "timings", "summary", "run_dir"}

TINY_SCENARIO = """\
name = "tiny"
seed = 3
[airspace]
width = "8 km"
[traffic.level]
n_agents = 5
ramp_time = "100 s"
[traffic.stop]
valid_flights = {valid_flights}
"""


def check(sc: Any) -> None:
    """The probe needs nothing."""


def run(sc: Any, run_dir: Path, console: Any) -> dict:
    """Fail for the probe's n_agents value, else report it."""
    if sc.traffic.level.n_agents == PROBE_CRASH_AGENTS:
        os._exit(137)
    if sc.traffic.level.n_agents == PROBE_FAIL_AGENTS:
        raise RuntimeError(f"probe: refusing n_agents = {PROBE_FAIL_AGENTS}")
    return {"n_agents": sc.traffic.level.n_agents}


def write_sweep(folder: Path, body: str, *, valid_flights: int = 5) -> Path:
    """A tiny base scenario and a sweep file ``sweep.toml`` using it, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tiny.toml").write_text(TINY_SCENARIO.format(valid_flights=valid_flights))
    path = folder / "sweep.toml"
    path.write_text('base = "tiny.toml"\n' + body)
    return path


@contextmanager
def connect(db: Path, wait: float = 30.0) -> Iterator[duckdb.DuckDBPyConnection]:
    """A read-only connection, asking a running coordinator to let go of the file."""
    with ResultsStore(Path(db)).reading(wait=wait) as con:
        yield con


ORDER = {"runs": ["run_hash"], "traffic_metrics": ["run_hash"],
         "flights_summary": ["run_hash", "flight_id"],
         "mission_results": ["run_hash", "mission_id"],
         "segment_results": ["run_hash", "mission_id", "seq"], "sweep_axes": ["path"]}


def tables_of(sweep_dir: Path) -> dict[str, pd.DataFrame]:
    """Every table of a sweep's store, volatile columns dropped, rows in a canonical order."""
    with connect(Path(sweep_dir) / "results.duckdb") as con:
        names = [r[0] for r in con.execute("SHOW TABLES").fetchall()]
        out = {}
        for name in names:
            df = con.execute(f'SELECT * FROM "{name}"').df()
            df = df.drop(columns=[c for c in df.columns if c in VOLATILE])
            df = df[sorted(df.columns)]
            out[name] = df.sort_values(ORDER.get(name, list(df.columns))).reset_index(drop=True)
        return out


def assert_same_tables(a: dict[str, pd.DataFrame], b: dict[str, pd.DataFrame]) -> None:
    assert sorted(a) == sorted(b)
    for name in a:
        pd.testing.assert_frame_equal(a[name], b[name], check_like=False, obj=name)
