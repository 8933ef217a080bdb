"""What a worker does for one run: run the pipeline, read back the small tables, return them.

:func:`run_one` is the only function shipped to workers (local processes or Dask workers), so
it takes and returns plain picklable data. It never raises for a failing run: the error comes
back as ``status = "failed"`` and the coordinator records it.

With ``keep_run_dirs = false`` a run goes to ``<tmp>/uamsim-<hash>-<pid>-*``, removed when it
ends; the first run of a worker process removes those left by dead processes (a worker killed
with its coordinator), on whichever machine it runs.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import shutil
import socket
import tempfile
import time
import tomllib
import traceback
from pathlib import Path
from typing import Any

import pyarrow as pa

from uamsim.catalog import CATALOG, Catalog, stage_specs
from uamsim.io import read_arrow
from uamsim.rundir import clear_owned, stale

#: a run's temporary folder (keep_run_dirs = false)
TEMP_RUN = re.compile(r"^uamsim-[0-9a-f]{16}-(?P<pid>\d+)-\w+$")
_swept = False  # this process has removed the temporary folders of dead processes


def clean_temp_runs(folder: Path | None = None) -> int:
    """Remove the temporary run folders of dead processes in ``folder`` (default: the
    temporary directory): what their marker lists, then the folder if nothing else is in it.
    Returns how many folders were removed."""
    return sum(clear_owned(path) for path in stale(Path(folder or tempfile.gettempdir()),
                                                    TEMP_RUN))


def _temp_run_dir(run_hash: str) -> Path:
    global _swept
    if not _swept:
        _swept = True
        clean_temp_runs()
    return Path(tempfile.mkdtemp(prefix=f"uamsim-{run_hash}-{os.getpid()}-"))


def make_task(run: Any, sweep: Any, run_dir: Path) -> dict[str, Any]:
    """The picklable description of one run (a :class:`~uamsim.sweep.spec.RunSpec`); the
    sweep's own stages (``[stage_modules]``) go as ``name -> module``, the worker adds them to
    its catalog."""
    return {
        "run_hash": run.run_hash,
        "scenario_toml": run.scenario_toml,
        "source": str(sweep.base_source) if sweep.base_source else "",
        "stages": list(sweep.stages),
        "stage_modules": dict(sweep.stage_modules),
        "run_dir": str(Path(run_dir).resolve()),
        "keep_run_dir": bool(sweep.keep_run_dirs),
    }


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Run one scenario of a sweep; returns its status, timings, summary and small tables."""
    from uamsim import __version__

    started = time.time()
    t0 = time.perf_counter()
    out: dict[str, Any] = {
        "uamsim_version": __version__,
        "run_hash": task["run_hash"], "status": "done", "error": "",
        "worker": f"{socket.gethostname()}:{os.getpid()}", "started_at": started,
        "timings": {}, "summary": {}, "traffic_metrics": None, "tables": {},
    }
    tmp: str | None = None
    try:
        from rich.console import Console

        from uamsim import pipeline
        from uamsim.scenario import scenario_from_dict
        from uamsim.sweep.spec import run_hash

        catalog = CATALOG.with_stages(*stage_specs(task["stage_modules"]))
        for name in task["stages"]:  # a stage that cannot be imported fails the run here
            importlib.import_module(catalog.stage(name).module)
        sc = scenario_from_dict(tomllib.loads(task["scenario_toml"]),
                                source=Path(task["source"]) if task["source"] else None)
        if run_hash(sc) != task["run_hash"]:
            raise RuntimeError("the scenario resolves differently on this worker "
                               "(is the same uamsim version installed everywhere?)")
        if task["keep_run_dir"]:  # one left by an interrupted attempt is replaced whole
            run_dir = Path(task["run_dir"])
        else:
            run_dir = _temp_run_dir(task["run_hash"])
            tmp = str(run_dir)
        # adopt: SWEEP_DIR/runs/ is the sweep's own, and so is a run folder an interrupted
        # attempt (or an older uamsim) left there. wait: the coordinator holds the sweep's
        # lock, so a run folder's lock can only be held by a worker of an earlier attempt
        # that is ending (a killed coordinator's workers exit within half a second, their
        # watchdog; a broken pool's are stopped) - wait for it instead of failing the run
        summaries = pipeline.run_pipeline(sc, run_dir, stages=task["stages"],
                                          console=Console(quiet=True), adopt=True,
                                          wait=True, catalog=catalog)
        out.update(collect(run_dir, summaries, catalog))
    except Exception as exc:  # a failing run is data, not a crash of the sweep
        out["status"] = "failed"
        tb = traceback.format_exception(exc)
        out["error"] = f"{type(exc).__name__}: {exc}\n" + "".join(tb[-6:])
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    out["finished_at"] = time.time()
    out["wall_time"] = time.perf_counter() - t0
    return out


def collect(run_dir: Path, summaries: dict[str, Any],
            catalog: Catalog = CATALOG) -> dict[str, Any]:
    """The small results of a finished run directory: its summary, the catalog's metrics of
    it, and the tables the catalog has sweeps record (those absent are skipped)."""
    summary_path = run_dir / "summary.json"
    summary = (json.loads(summary_path.read_text(encoding="utf-8"))
               if summary_path.is_file() else dict(summaries))
    tables: dict[str, pa.Table] = {}
    for spec in catalog.stored_tables:
        path = run_dir / spec.file
        if path.is_file() and spec.store is not None:
            tables[spec.store] = read_arrow(path)
    traffic = summary.get("traffic")
    return {
        "summary": summary,
        "timings": dict(summary.get("timings") or summaries.get("timings") or {}),
        "traffic_metrics": flat_scalars(traffic) if isinstance(traffic, dict) else None,
        "run_metrics": catalog.run_metrics(summary),
        "tables": tables,
    }


def flat_scalars(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Scalar entries of a (nested) dict, nested keys joined with ``_``."""
    out: dict[str, Any] = {}
    for key, value in d.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flat_scalars(value, name + "_"))
        elif value is None or isinstance(value, bool | int | float | str):
            out[name] = value
    return out
