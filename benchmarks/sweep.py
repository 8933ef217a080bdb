"""Benchmark of `uamsim sweep` on the local process pool.

A sweep of the packaged paper scenario (density x avoidance x seeds, 200 runs by default) is
run once with 1 worker and once with 2 workers, each into a fresh directory. Printed: runs per
minute, the speed-up and parallel efficiency of 2 workers, the coordinator's own time per run
(submitting, collecting results, DuckDB transactions) and the planning time per run
(expanding and validating the sweep file). Wall times include the workers' start-up. The mean
wall time of one run (measured in the worker) and the load average show how much of a low
speed-up comes from other processes on the machine: a run that takes longer with 2 workers
than with 1 was slowed by CPU contention, not by the sweep machinery.

    python benchmarks/sweep.py                      # 200 runs, default stages
    python benchmarks/sweep.py --seeds 4 --stages traffic
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from multiprocessing import get_context
from pathlib import Path

from machine import cpu_model  # benchmarks/machine.py (scripts run from this folder)

from uamsim.sweep import load_sweep, query, run_sweep


def sweep_file(folder: Path, densities: list[int], seeds: int, stages: list[str] | None) -> Path:
    lines = ['name = "bench"', 'base = "paper"', f"seeds = {seeds}"]
    if stages:
        lines.append("stages = [" + ", ".join(f'"{s}"' for s in stages) + "]")
    lines += ["[axes]", f'"traffic.level.n_agents" = {densities}',
              '"traffic.avoidance" = ["mvp", "straight"]']
    path = folder / "bench.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _bare_runs(k: int, barrier, out) -> None:  # noqa: ANN001
    """k paper runs (traffic, dilation, evaluation) straight through run_pipeline."""
    from uamsim.pipeline import run_pipeline
    from uamsim.scenario import load_scenario

    sc = load_scenario("paper")
    sc.traffic.level.n_agents = 30
    with tempfile.TemporaryDirectory() as tmp:
        run_pipeline(sc, Path(tmp), ["traffic", "dilation", "evaluation"])  # warm up
        barrier.wait()
        t0 = time.perf_counter()
        for seed in range(k):
            sc.seed = seed
            run_pipeline(sc, Path(tmp), ["traffic", "dilation", "evaluation"])
        out.put(time.perf_counter() - t0)


def machine_ceiling(k: int = 6) -> float:
    """How much faster 2 plain processes do the same runs than 1, on this machine, now.

    No sweep machinery: the upper bound of the sweep's speed-up under the current load.
    """
    ctx = get_context("spawn")
    rates = {}
    for n in (1, 2):
        barrier, out = ctx.Barrier(n), ctx.Queue()
        procs = [ctx.Process(target=_bare_runs, args=(k, barrier, out)) for _ in range(n)]
        for p in procs:
            p.start()
        times = [out.get() for _ in procs]
        for p in procs:
            p.join()
        rates[n] = n * k / max(times)
    return rates[2] / rates[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--densities", default="10,20,30,40,50",
                    help="n_agents values (comma separated)")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--stages", default=None, help="comma separated (default: the sweep's)")
    ap.add_argument("--workers", default="1,2")
    args = ap.parse_args()
    densities = [int(x) for x in args.densities.split(",")]
    stages = args.stages.split(",") if args.stages else None
    print(f"machine: {os.cpu_count()} cores, {cpu_model()} (shared with other users: "
          "figures under load)")
    with tempfile.TemporaryDirectory(prefix="uamsim-bench-") as tmp:
        f = sweep_file(Path(tmp), densities, args.seeds, stages)
        t0 = time.perf_counter()
        sweep = load_sweep(f)
        plan = time.perf_counter() - t0
        n = len(sweep.runs)
        print(f"sweep: {n} runs = {len(densities)} densities x 2 avoidance x {args.seeds} seeds, "
              f"stages {', '.join(sweep.stages)}; planning {1000 * plan / n:.1f} ms/run")
        rates = {}
        for w in [int(x) for x in args.workers.split(",")]:
            load0 = os.getloadavg()[0]
            rep = run_sweep(sweep, Path(tmp) / f"w{w}", workers=w)
            assert rep.done + rep.failed == n, rep
            rates[w] = rep.runs_per_minute
            runs = query(Path(tmp) / f"w{w}", "SELECT avg(wall_time) AS mean, "
                         "sum(wall_time) AS total FROM runs")
            busy = runs["total"].iloc[0] / (rep.wall_time * w)
            print(f"{w} worker{'s' if w > 1 else ' '}: {rep.wall_time:7.1f} s, "
                  f"{rep.runs_per_minute:7.1f} runs/min, coordinator "
                  f"{1000 * rep.overhead_per_run:.1f} ms/run, mean run "
                  f"{runs['mean'].iloc[0]:.2f} s, workers busy {100 * busy:.0f}%, "
                  f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f} ({rep.failed} failed)")
        if 1 in rates and 2 in rates:
            speedup = rates[2] / rates[1]
            print(f"speed-up with 2 workers: {speedup:.2f}x (target >= 1.8x), "
                  f"parallel efficiency {100 * speedup / 2:.0f}%")
            print(f"machine ceiling now: 2 plain processes doing paper runs are "
                  f"{machine_ceiling():.2f}x faster than 1 (no sweep machinery; "
                  f"load average {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
