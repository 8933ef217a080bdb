"""Sweeps of many scenarios: plan (spec), execute (runner, worker), record (store), query, plot.

    from uamsim.sweep import load_sweep, run_sweep, query
    sweep = load_sweep("paper_density")          # packaged name or path to a sweep TOML
    report = run_sweep(sweep, "sweeps/paper_density", workers=2)   # or scheduler="tcp://..."
    df = query("sweeps/paper_density", "SELECT * FROM runs")
"""

from uamsim.sweep.figures import sweep_figures
from uamsim.sweep.query import query
from uamsim.sweep.runner import SweepReport, run_sweep
from uamsim.sweep.spec import RunSpec, Sweep, load_sweep, run_hash
from uamsim.sweep.store import ResultsStore

__all__ = ["ResultsStore", "RunSpec", "Sweep", "SweepReport", "load_sweep", "query",
           "run_hash", "run_sweep", "sweep_figures"]
