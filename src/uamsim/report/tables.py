"""Reading a run directory for the report: whatever tables exist, checked against the schemas.

A run may hold only some stages' tables (a traffic-only run, a run that failed in stage 3):
the report uses what is there and says which stages are missing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from uamsim.catalog import CATALOG
from uamsim.errors import InputError
from uamsim.schemas import required_names


@dataclass
class RunTables:
    """The tables of one run directory; a table the run lacks is ``None``.

    One field per table of the catalog that the report reads (``TableSpec.report``).
    """

    run_dir: Path
    flights: pd.DataFrame | None = None
    trajectories: pd.DataFrame | None = None
    los_events: pd.DataFrame | None = None
    segments: pd.DataFrame | None = None
    timeseries: pd.DataFrame | None = None
    segment_results: pd.DataFrame | None = None
    mission_results: pd.DataFrame | None = None
    sensitivity: pd.DataFrame | None = None
    vertiports: pd.DataFrame | None = None
    vertiport_queues: pd.DataFrame | None = None
    pad_operations: pd.DataFrame | None = None
    summary: dict[str, Any] = field(default_factory=dict)
    scenario_text: str = ""

    def has(self, *names: str) -> bool:
        """True when every named table is present."""
        return all(getattr(self, n) is not None for n in names)

    def table(self, name: str) -> pd.DataFrame:
        """The named table, for code reached only when it is present (a figure's required
        tables, a section after :meth:`has`); LookupError naming it when the run lacks it."""
        frame = getattr(self, name)
        if frame is None:
            raise LookupError(f"{self.run_dir}: the run has no {name} table")
        return frame

    @property
    def present(self) -> list[str]:
        return [t.name for t in CATALOG.report_tables if getattr(self, t.name) is not None]

    @property
    def missing_stages(self) -> list[str]:
        """Stages that write tables none of which is present, in pipeline order."""
        have = {CATALOG.table(n).stage for n in self.present if not CATALOG.table(n).derived}
        made = [t.stage for t in CATALOG.report_tables if not t.derived]
        return [s for s in CATALOG.stage_names if s in made and s not in have]



def read_checked(path: Path, schema: pa.Schema) -> pd.DataFrame:
    """Read one table; an unreadable file or a missing column is an InputError naming it."""
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:
        raise InputError(path, None, f"not a readable Parquet table: {exc}") from None
    missing = [n for n in required_names(schema) if n not in table.column_names]
    if missing:
        raise InputError(path, missing[0], "column missing (the table does not follow "
                         "uamsim.schemas)")
    df = table.to_pandas()
    for name in schema.names:  # a column added after the table was written: empty
        if name not in df.columns:
            df[name] = None
    return df


def load_run(run_dir: Path) -> RunTables:
    """Every stage table present in ``run_dir``, plus summary.json and scenario.toml text."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(run_dir, None, "run directory not found")
    run = RunTables(run_dir=run_dir)
    for spec in CATALOG.report_tables:
        path = run_dir / spec.file
        if path.is_file():
            setattr(run, spec.name, read_checked(path, spec.schema))
    if not run.present:
        raise InputError(run_dir, None, "no stage tables found (run `uamsim run` or a stage "
                         "command on this directory first)")
    summary = run_dir / "summary.json"
    if summary.is_file():
        try:
            run.summary = json.loads(summary.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(summary, None, f"not valid JSON: {exc}") from None
    scenario = run_dir / "scenario.toml"
    if scenario.is_file():
        run.scenario_text = scenario.read_text(encoding="utf-8")
    return run
