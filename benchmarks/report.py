"""Benchmark: the report stage on the packaged paper scenario, and the replay with 1,000 aircraft.

Part 1 runs traffic, dilation and evaluation of the paper scenario into a temporary run
directory (not timed; with ``--sensitivity`` also ``uamsim sensitivity``, so the report has its
tornado), then times ``build_report`` (read the tables, draw the figures as PNG + SVG, write
index.html and replay.html) with wall and CPU time, best and median of N. Part 2 (when Playwright
and /usr/bin/chromium are present) opens a replay of 1,000 aircraft airborne at once, all
turning every sample, plays it for 3 s in headless Chromium and reports the frames drawn and
the mean JS draw time per frame.
Run: ``python benchmarks/report.py [--repeat N] [--sensitivity] [--no-replay]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from machine import describe  # benchmarks/machine.py (scripts run from this folder)
from rich.console import Console

from uamsim.pipeline import run_pipeline
from uamsim.report import build_report
from uamsim.report.display import DisplayUnits
from uamsim.report.replay import render_replay
from uamsim.report.tables import RunTables
from uamsim.scenario import load_scenario
from uamsim.sensitivity import sensitivity
from uamsim.sensitivity import write as write_sensitivity

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def paper_report(repeat: int, with_sensitivity: bool = False) -> None:
    sc = load_scenario("paper")
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "paper"
        run_pipeline(sc, run_dir, ["traffic", "dilation", "evaluation"], Console(quiet=True))
        if with_sensitivity:  # the default inputs and step, as `uamsim sensitivity RUN_DIR`
            write_sensitivity(sensitivity(sc, run_dir), run_dir)
        walls, cpus = [], []
        for _ in range(repeat):
            w, c = time.perf_counter(), time.process_time()
            build_report(run_dir, sc)
            walls.append(time.perf_counter() - w)
            cpus.append(time.process_time() - c)
        rep = run_dir / "report"
        n_missions = len(pd.read_parquet(run_dir / "mission_results.parquet"))
        n_traj = len(pd.read_parquet(run_dir / "trajectories.parquet"))
        print(f"paper scenario: {n_missions} missions, {n_traj} trajectory rows")
        print(f"build_report wall: best {min(walls):.2f} s, median {statistics.median(walls):.2f} s"
              f"; CPU: best {min(cpus):.2f} s, median {statistics.median(cpus):.2f} s")
        for name in ("index.html", "replay.html"):
            print(f"{name}: {(rep / name).stat().st_size / 1e6:.2f} MB")
        figs = sorted(rep.glob("*.png"))
        print(f"{len(figs)} figures, PNG {sum(p.stat().st_size for p in figs) / 1e6:.2f} MB: "
              + ", ".join(p.stem for p in figs))


def replay_1000(seconds: float = 3.0) -> None:
    if not Path("/usr/bin/chromium").exists():
        print("replay benchmark skipped: /usr/bin/chromium not installed")
        return
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("replay benchmark skipped: playwright not installed")
        return
    n, steps, dt = 1000, 360, 10.0
    rng = np.random.default_rng(0)
    fid = np.repeat(np.arange(n), steps)
    t = np.tile(np.arange(steps) * dt, n)
    ang = rng.uniform(0, 2 * np.pi, n)[fid] + t / 300.0
    centre = rng.uniform(5_000, 45_000, (n, 2))
    tr = pd.DataFrame({"flight_id": fid, "t": t,
                       "x": centre[fid, 0] + 2000 * np.cos(ang),
                       "y": centre[fid, 1] + 2000 * np.sin(ang),
                       "vx": -np.sin(ang) * 2000 / 300, "vy": np.cos(ang) * 2000 / 300})
    with tempfile.TemporaryDirectory() as tmp:
        page_file = Path(tmp) / "replay.html"
        w = time.perf_counter()
        page_file.write_text(render_replay(RunTables(run_dir=Path(tmp), trajectories=tr),
                                           DisplayUnits(), "1000 aircraft"), encoding="utf-8")
        build = time.perf_counter() - w
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            page = b.new_page(viewport={"width": 1280, "height": 860})
            page.goto(page_file.as_uri())
            page.wait_for_function("window.uamReplay !== undefined")
            page.evaluate("uamReplay.state.frameMs.length = 0")
            n0 = page.evaluate("performance.now()")
            page.click("#play")
            page.wait_for_timeout(seconds * 1000)
            frames = page.evaluate("uamReplay.state.frameMs.length")
            elapsed = (page.evaluate("performance.now()") - n0) / 1000
            mean = page.evaluate("uamReplay.meanFrameMs()")
            worst = page.evaluate("Math.max.apply(null, uamReplay.state.frameMs)")
            airborne = len(page.evaluate("uamReplay.positions()"))
            b.close()
        print(f"replay, {airborne} aircraft airborne ({n * steps} samples, page "
              f"{page_file.stat().st_size / 1e6:.1f} MB, built in {build:.2f} s): "
              f"{frames / elapsed:.0f} frames/s over {elapsed:.1f} s, JS draw mean {mean:.2f} ms, "
              f"worst of last 120 {worst:.2f} ms (target: mean < 16 ms, one 60 Hz frame, "
              "with room for the rest of the page)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sensitivity", action="store_true",
                    help="run uamsim sensitivity first (not timed): the report draws its tornado")
    ap.add_argument("--no-replay", action="store_true", help="skip part 2")
    args = ap.parse_args()
    print(describe())
    paper_report(args.repeat, args.sensitivity)
    if not args.no_replay:
        replay_1000()
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
