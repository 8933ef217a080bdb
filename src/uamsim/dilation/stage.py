"""The dilation stage of the pipeline: flights + trajectories -> segments + waypoints3d."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from uamsim.catalog import CATALOG
from uamsim.dilation.air import HotDay
from uamsim.dilation.dilate import DilationResult, dilate
from uamsim.dilation.profile import Profile, load_profile, resolve_profile
from uamsim.errors import InputError
from uamsim.io import read_table, write_table
from uamsim.scenario import Scenario
from uamsim.schemas import SEGMENTS, WAYPOINTS3D, conform
from uamsim.vehicles.envelope import FlightEnvelope, scenario_envelope
from uamsim.weather import WindField, wind_field


def profile_of(sc: Scenario) -> Profile:
    """The scenario's mission profile with its overrides applied."""
    where = f"{sc.source or 'scenario'}: dilation.overrides"
    return load_profile(sc.dilation.profile, sc.dilation.overrides, base=sc.base_dir,
                        file=sc.source or "scenario", field="dilation.profile",
                        overrides_source=where)


def vehicle_of(sc: Scenario, profile: Profile) -> Any:
    """The scenario's vehicle (for its stall speed), or None if the profile needs no v_stall."""
    if not profile.uses_stall_speed:
        return None
    try:
        from uamsim.vehicles import overrides
    except ImportError as exc:
        raise InputError(sc.vehicle.file, None, "the profile writes speeds in v_stall but the "
                         f"vehicle loader (uamsim.vehicles.overrides) is unavailable: {exc}"
                         ) from None
    vehicle = overrides.scenario_vehicle(sc)  # with the scenario's [vehicle.overrides]
    dt = sc.weather.temperature_offset
    return HotDay(vehicle, dt) if dt != 0.0 else vehicle  # v_stall of the day's air


def conditions_of(sc: Scenario) -> tuple[WindField | None, FlightEnvelope | None]:
    """The wind the missions fly in, and the envelope their cruise maneuvers are flown within
    (when the traffic flew it), at the profile's cruise altitude and the layers' altitudes."""
    envelope = None
    if sc.traffic.envelope == "vehicle":
        alts = sorted({profile_of(sc).cruise_altitude,
                       *(ly.altitude for ly in sc.airspace.layers)})
        envelope = scenario_envelope(sc, altitudes=alts)
    return wind_field(sc), envelope


def check(sc: Scenario) -> None:
    """Parse the profile (with overrides) and the vehicle, resolve v_stall, read the wind and
    derive the envelope; write nothing."""
    profile = profile_of(sc)
    resolve_profile(profile, vehicle_of(sc, profile))
    conditions_of(sc)


def check_inputs(run_dir: Path) -> None:
    """The run directory holds the traffic stage's tables."""
    for name in CATALOG.stage("dilation").inputs:
        if not (Path(run_dir) / name).is_file():
            raise InputError(Path(run_dir) / name, None,
                             "file not found (run the traffic stage first)")


def summary_table(result: DilationResult) -> Table:
    s = result.summary
    table = Table(title="Dilation")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("missions", f"{s['missions']:d}")
    table.add_row("segments", f"{s['segments']:d}")
    table.add_row("cruise legs", f"{s['cruise_legs']:d}")
    vs = s.get("stall_speed")
    origin = {"reference_speed": " (profile reference_speed: no wing)"}.get(
        s.get("stall_speed_source", ""), "")
    table.add_row(f"v_stall used{origin}", "n/a" if vs is None else f"{vs:.2f} m/s")
    table.add_row("flagged segments", f"{s['flagged_segments']:d}")
    table.add_row("flagged missions", f"{s['flagged_missions']:d}")
    for flag, count in s["flags"].items():
        table.add_row(f"  {flag}", f"{count:d}")
    if "terminal_arrivals" in s:  # vertiports with pads: measured terminal times
        table.add_row("arrival terminals from the vertiport model", f"{s['terminal_arrivals']:d}")
        table.add_row("  of them held (hold cut from the cruise)", f"{s['held_missions']:d}")
        table.add_row("departure terminals from the vertiport model",
                      f"{s['terminal_departures']:d}")
    if "maneuvers" in s:
        table.add_row("cruise maneuvers (envelope)", f"{s['maneuvers']:d}")
        table.add_row("  flown faster than the envelope", f"{s['maneuvers_too_fast']:d}")
    for note, count in s.get("notes", {}).items():  # observed mode: what the profile lacks
        table.add_row(f"  observed: {note}", f"{count:d} segment(s)")
    return table


def run(sc: Scenario, run_dir: Path, console: Console) -> dict:
    """Dilate every finished flight of ``run_dir`` into segments.parquet and waypoints3d.parquet."""
    run_dir = Path(run_dir)
    check_inputs(run_dir)
    profile = profile_of(sc)
    vehicle = vehicle_of(sc, profile)
    flights = read_table(run_dir / "flights.parquet")
    trajectories = read_table(run_dir / "trajectories.parquet")
    seed = sc.seed if sc.dilation.seed is None else sc.dilation.seed
    wind, envelope = conditions_of(sc)
    result = dilate(trajectories, flights, profile, vehicle, seed,
                    tolerance=sc.dilation.merge_tolerance, randomize=sc.dilation.randomize,
                    mode=sc.dilation.mode, wind=wind, envelope=envelope)
    segments = conform(result.segments, SEGMENTS)
    waypoints = conform(result.waypoints3d, WAYPOINTS3D)
    write_table(segments, run_dir / "segments.parquet")
    write_table(waypoints, run_dir / "waypoints3d.parquet")
    console.print(summary_table(result))
    return {**result.summary, "profile": profile.source, "seed": seed}
