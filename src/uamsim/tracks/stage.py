"""The traffic stage for ``demand.model = "tracks"``: observed flights instead of a simulation.

Writes the tables a simulated traffic run writes (flights, trajectories, an empty los_events:
separation between observed flights is not analysed) and the traffic metrics that apply to
observed flights (counts, flight hours, length ratio; the loss-of-separation figures are n/a).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
from rich.console import Console
from rich.table import Table

from uamsim.errors import InputError
from uamsim.io import write_table
from uamsim.scenario import Scenario
from uamsim.schemas import (
    FLIGHTS,
    LOS_EVENTS,
    TRACKS_FLIGHT_EXTRAS,
    TRACKS_TRAJECTORY_EXTRAS,
    TRAJECTORIES,
    conform,
)
from uamsim.tracks.importer import ImportedTracks, import_tracks
from uamsim.traffic import limits
from uamsim.traffic.metrics import metrics_table, traffic_metrics

NOT_ANALYSED = ("los_count", "los_per_flight_hour", "los_mean_severity", "nmac_count",
                "nmac_per_flight_hour", "throughput_per_min", "time_efficiency")


def load(sc: Scenario) -> ImportedTracks:
    """Import the scenario's tracks (demand.tracks) at traffic.dt about airspace.origin."""
    if sc.demand.tracks is None:
        raise InputError(sc.source or "scenario", "demand.tracks",
                         "the tracks demand model needs a [demand.tracks] section")
    return import_tracks(config=sc.demand.tracks, dt=sc.traffic.dt, origin=sc.airspace.origin,
                         base=sc.base_dir, check_size=lambda t0, t1: check_size(sc, t0, t1))


def check_size(sc: Scenario, takeoff: np.ndarray, landing: np.ndarray) -> None:
    """The limits of a simulated traffic run (uamsim.traffic.limits) for the missions found,
    resampled at traffic.dt: time steps from the first take-off to the last landing, and the
    memory of the trajectory rows (one per mission per step, all held until written)."""
    dt, src = sc.traffic.dt, sc.source or "<scenario>"
    if takeoff.size == 0:
        return
    span = float(landing.max() - takeoff.min())
    steps = span / dt
    if steps > limits.MAX_STEPS:
        raise InputError(src, "traffic.dt", f"resampling the tracks at dt = {dt:g} s makes at "
                         f"least {steps:.3g} time steps ({span:.3g} s from the first take-off "
                         f"to the last landing); the limit is {limits.MAX_STEPS:.0e}: raise dt")
    rows = float(np.sum(np.floor((landing - takeoff) / dt) + 1))
    need, have = rows * limits.BYTES_PER_ROW, limits.MEMORY_SHARE * limits.machine_memory()
    if need > have:
        raise InputError(src, "traffic.dt", f"resampling the tracks at dt = {dt:g} s makes "
                         f"{rows:.3g} trajectory rows, at least {need / 1e9:,.3g} GB of memory; "
                         f"this machine allows {have / 1e9:,.3g} GB "
                         f"({limits.MEMORY_SHARE:.0%} of its memory): raise dt")


def check(sc: Scenario) -> None:
    """Import the tracks (InputError if bad; writes nothing) and fix the local plane's origin
    in the scenario, so the resolved scenario.toml of the run records it."""
    sc.airspace.origin = load(sc).origin


def import_table(result: ImportedTracks) -> Table:
    s = result.summary
    table = Table(title=f"Observed tracks: {s['source']}")
    table.add_column("step")
    table.add_column("count", justify="right")
    for key, label in (("rows", "rows read"), ("rows_without_position", "rows without position"),
                       ("duplicates_removed", "duplicate times removed"),
                       ("stale_positions_removed", "stale positions removed"),
                       ("outliers_removed", "outliers removed"), ("tracks", "tracks after cuts"),
                       ("missions", "missions"),
                       ("missions_dropped_short", "missions dropped (too short)"),
                       ("takeoffs_observed", "take-offs observed"),
                       ("landings_observed", "landings observed")):
        table.add_row(label, f"{s[key]:d}")
    o = s["origin"]
    table.add_row("local plane origin", f"{o['lat']:.5f} N, {o['lon']:.5f} E, t = 0 at {o['time']}")
    return table


def run(sc: Scenario, run_dir: Path, console: Console) -> dict:
    """Import the observed flights into ``run_dir``; returns the import summary and metrics."""
    result = load(sc)
    fl, tr = result.flights, result.trajectories
    t_end = float(fl["arrival"].max())
    los = pd.DataFrame({name: pd.Series(dtype=LOS_EVENTS.field(name).type.to_pandas_dtype())
                        for name in LOS_EVENTS.names})
    metrics = traffic_metrics(fl, los, min_separation=sc.traffic.min_separation,
                              nmac_distance=sc.traffic.nmac_distance, v_max=sc.traffic.v_max,
                              t0=float(fl["desired_departure"].min()), t_end=t_end)
    metrics.update({key: float("nan") for key in NOT_ANALYSED})
    # the traffic tables with the import's extra columns typed as schemas.py declares them
    write_table(conform(fl, pa.schema(list(FLIGHTS) + list(TRACKS_FLIGHT_EXTRAS))),
                run_dir / "flights.parquet")
    write_table(conform(tr, pa.schema(list(TRAJECTORIES) + list(TRACKS_TRAJECTORY_EXTRAS))),
                run_dir / "trajectories.parquet")
    write_table(conform(los, LOS_EVENTS), run_dir / "los_events.parquet")
    console.print(import_table(result))
    console.print(metrics_table(metrics, title="Observed flights"))
    return {**metrics, "tracks": result.summary}
