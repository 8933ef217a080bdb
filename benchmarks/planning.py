"""Benchmark: preflight planning time per flight (strategic access) and the whole strategic run.

For each planner (decoupled, sipp, local) the packaged paper scenario runs with strategic
access at the paper density (50 agents in 50 km x 50 km) and at 4x that density (200 agents),
until 100 valid flights have finished. Reported: mean and max wall-clock planning time per
planned flight, the run's wall time, cancelled share. Targets (issue 6): decoupled and local
< 20 ms per flight at the paper density, SIPP < 100 ms. For a planner over its target the
functions taking most of its time are printed (what bounds it).

    python benchmarks/planning.py [--densities 50,200] [--planners decoupled,sipp,local]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import platform
import pstats
import time

from uamsim.scenario import load_scenario
from uamsim.traffic.simulator import simulate

TARGET_MS = {"decoupled": 20.0, "local": 20.0, "sipp": 100.0}


def run(planner: str, n_agents: int, profile: bool = False) -> tuple[dict, float, str]:
    sc = load_scenario("paper")
    sc.traffic.access = "strategic"
    sc.traffic.avoidance = "straight"
    sc.traffic.strategic.planner = planner
    sc.traffic.level.n_agents = n_agents
    sc.traffic.record_trajectories = False
    prof = cProfile.Profile() if profile else None
    t = time.perf_counter()
    if prof:
        prof.enable()
    m = simulate(sc).metrics
    if prof:
        prof.disable()
    wall = time.perf_counter() - t
    top = ""
    if prof:
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(6)
        top = "\n".join(ln for ln in s.getvalue().splitlines() if "/" in ln or "ncalls" in ln)
    return m, wall, top


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--densities", default="50,200")
    ap.add_argument("--planners", default="decoupled,local,sipp")
    args = ap.parse_args()
    with open("/proc/cpuinfo") as fh:
        cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                   platform.processor())
    print(f"machine: {os.cpu_count()} cores, {cpu}; python {platform.python_version()}")
    print("| planner | agents | planned flights | planning mean (ms) | planning max (ms) | "
          "run wall (s) | cancelled share | LoS | target |")
    print("|---|---|---|---|---|---|---|---|---|")
    slow = []
    for n in [int(x) for x in args.densities.split(",")]:
        for planner in args.planners.split(","):
            m, wall, _ = run(planner, n)
            mean_ms = 1000 * m["planning_time_mean"]
            target = TARGET_MS[planner]
            ok = "" if n != 50 else ("met" if mean_ms < target else f"MISSED (< {target:.0f})")
            print(f"| {planner} | {n} | {m['planned_flights']} | {mean_ms:.1f} | "
                  f"{1000 * m['planning_time_max']:.1f} | {wall:.1f} | "
                  f"{m['cancelled_share']:.3f} | {m['los_count']} | {ok} |", flush=True)
            if n == 50 and mean_ms >= target:
                slow.append((planner, n))
    for planner, n in slow:
        _, _, top = run(planner, n, profile=True)
        print(f"\n{planner} at {n} agents is over target; most time in:\n{top}")


if __name__ == "__main__":
    main()
