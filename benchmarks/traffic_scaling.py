"""Traffic simulator scaling: wall time per step vs number of agents at fixed density.

dt = 1 s, MVP, 5 km sensing, 500 m separation, the density of 1,000 agents in a 50 km square;
the square grows with N. Demand: 4N vertiports spread uniformly (so the density is uniform from
the first step), access 'none', N agents created at t = 0 and each finished one replaced at once.
Trajectories are recorded (they are the stage's output). Each N runs in its own process so that
its peak memory (ru_maxrss) is its own. "x real" is simulated seconds per wall second; on a
shared machine "x real/cpu" (per second of this process's CPU time) is the steadier figure.
Steps per second = x real here, since dt = 1 s.

    python benchmarks/traffic_scaling.py            # N = 50, 1000, 10000, 100000
    python benchmarks/traffic_scaling.py --sizes 50 1000 --seconds 600
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time

import numpy as np
from machine import describe  # benchmarks/machine.py (scripts run from this folder)


def one(n: int, seconds: float) -> dict:
    from uamsim.scenario import scenario_from_dict
    from uamsim.traffic.simulator import Simulation

    side = 50_000.0 * math.sqrt(n / 1000.0)
    rng = np.random.default_rng(n)
    ports = [{"name": str(i), "x": float(x), "y": float(y)}
             for i, (x, y) in enumerate(rng.uniform(0, side, (4 * n, 2)))]
    sc = scenario_from_dict({
        "name": f"scaling-{n}", "seed": 1, "airspace": {"width": side},
        "demand": {"model": "vertiports", "vertiports": ports},
        "traffic": {"dt": 1.0, "access": "none", "avoidance": "mvp",
                    "level": {"n_agents": n, "ramp_time": 0.0},
                    "stop": {"duration": seconds}}})
    sim = Simulation(sc)
    t0, c0 = time.perf_counter(), time.process_time()
    result = sim.run()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"n": n, "side_km": side / 1000, "sim_seconds": result.t_end, "steps": result.steps,
            "wall": wall, "cpu": cpu, "rows": len(result.trajectories),
            "los": len(result.los_events),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[50, 1000, 10_000, 100_000])
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--seconds-100k", type=float, default=300.0)
    ap.add_argument("--single", type=int)
    args = ap.parse_args()
    if args.single:
        print(json.dumps(one(args.single, args.seconds)))
        return
    print(describe())
    print("dt = 1 s, MVP, sensing 5 km, separation 500 m, 0.4 agents per km^2")
    print(f"{'N':>7} {'square':>8} {'sim s':>6} {'wall s':>7} {'cpu s':>7} {'x real':>8}"
          f" {'x real/cpu':>10} {'ms/step':>8} {'peak MB':>8} {'LoS':>7}")
    rows = []
    for n in args.sizes:
        secs = args.seconds_100k if n >= 100_000 else args.seconds
        out = subprocess.run([sys.executable, __file__, "--single", str(n), "--seconds",
                              str(secs)], capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        print(f"{n:>7} {r['side_km']:>6.0f}km {r['sim_seconds']:>6.0f} {r['wall']:>7.2f}"
              f" {r['cpu']:>7.2f} {r['sim_seconds'] / r['wall']:>8.1f}"
              f" {r['sim_seconds'] / r['cpu']:>10.1f} {1000 * r['wall'] / r['steps']:>8.2f}"
              f" {r['peak_mb']:>8.0f} {r['los']:>7}", flush=True)
    big = [r for r in rows if r["n"] >= 1000]
    if len(big) >= 2:
        x = np.log([r["n"] for r in big])
        y = np.log([r["wall"] / r["steps"] for r in big])
        slope = np.polyfit(x, y, 1)[0]
        print(f"fitted exponent of wall time per step vs N (N >= 1000): {slope:.2f}")


if __name__ == "__main__":
    main()
