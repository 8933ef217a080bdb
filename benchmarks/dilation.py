"""Benchmark: dilate 10,000 synthetic trajectories of 100 samples each (target: < 2 s).

Each trajectory flies at 30-45 m/s from a random point on a random heading, with a few
MVP-like manoeuvres (velocity changes held for a few steps), dt = 10 s, last sample at rest.
Prints the wall time of ``dilate`` (and of writing both tables), peak traced memory and the
machine. Run: ``python benchmarks/dilation.py [--missions N] [--samples K]``.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
from machine import describe  # benchmarks/machine.py (scripts run from this folder)

from uamsim.dilation import dilate, load_profile
from uamsim.io import write_table
from uamsim.schemas import SEGMENTS, WAYPOINTS3D, conform

V_STALL = 37.29  # m/s: the Cora at 300 ft


def synthetic(n_missions: int, n_samples: int, seed: int = 0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Trajectories (flight_id, t, x, y, vx, vy) and finished flights, built vectorized."""
    rng = np.random.default_rng(seed)
    m, k = n_missions, n_samples - 1                      # k intervals per trajectory
    heading = rng.uniform(-np.pi, np.pi, m)
    speed = rng.uniform(30.0, 45.0, m)
    ang = np.repeat(heading[:, None], k, axis=1)
    spd = np.repeat(speed[:, None], k, axis=1)
    for _ in range(3):                                     # three manoeuvres per flight
        at = rng.integers(0, k - 5, m)
        length = rng.integers(1, 5, m)
        steps = np.arange(k)[None, :]
        on = (steps >= at[:, None]) & (steps < (at + length)[:, None])
        ang = ang + on * rng.uniform(-0.5, 0.5, m)[:, None]
        spd = np.where(on, spd * rng.uniform(0.8, 1.0, m)[:, None], spd)
    dt = 10.0
    vx, vy = spd * np.cos(ang), spd * np.sin(ang)
    x0, y0 = rng.uniform(0, 50_000, m), rng.uniform(0, 50_000, m)
    x = np.concatenate([x0[:, None], x0[:, None] + np.cumsum(vx * dt, axis=1)], axis=1)
    y = np.concatenate([y0[:, None], y0[:, None] + np.cumsum(vy * dt, axis=1)], axis=1)
    t0 = rng.uniform(0, 36_000, m)
    t = t0[:, None] + dt * np.arange(n_samples)[None, :]
    zeros = np.zeros((m, 1))
    traj = pd.DataFrame({
        "flight_id": np.repeat(np.arange(m, dtype=np.int64), n_samples),
        "t": t.ravel(), "x": x.ravel(), "y": y.ravel(),
        "vx": np.concatenate([vx, zeros], axis=1).ravel(),
        "vy": np.concatenate([vy, zeros], axis=1).ravel()})
    flights = pd.DataFrame({
        "flight_id": np.arange(m, dtype=np.int64), "origin_x": x0, "origin_y": y0,
        "destination_x": x[:, -1], "destination_y": y[:, -1], "status": "finished",
        "cruise_altitude": np.nan})
    return traj, flights


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missions", type=int, default=10_000)
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    traj, flights = synthetic(args.missions, args.samples)
    profile = load_profile("uber_elevate")
    dilate(traj.iloc[:1000], flights.iloc[:10], profile, V_STALL, seed=1)  # warm-up
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = dilate(traj, flights, profile, V_STALL, seed=2021)
        times.append(time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_table(conform(res.segments, SEGMENTS), Path(tmp) / "segments.parquet")
        write_table(conform(res.waypoints3d, WAYPOINTS3D), Path(tmp) / "waypoints3d.parquet")
        t_write = time.perf_counter() - t0
    tracemalloc.start()
    dilate(traj, flights, profile, V_STALL, seed=2021)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB -> MiB on Linux
    print(f"machine: {describe()}")
    print(f"input: {args.missions:,} trajectories x {args.samples} samples "
          f"({len(traj):,} rows)")
    print(f"output: {len(res.segments):,} segments ({res.summary['cruise_legs']:,} cruise legs),"
          f" {len(res.waypoints3d):,} waypoints")
    print(f"dilate wall time: best {min(times):.3f} s, median {np.median(times):.3f} s "
          f"of {args.repeat} (target < 2 s)")
    print(f"writing both tables (conform + Parquet): {t_write:.3f} s")
    print(f"peak traced memory during dilate: {peak / 2**20:.0f} MiB; "
          f"process max RSS: {rss:.0f} MiB")


if __name__ == "__main__":
    main()
