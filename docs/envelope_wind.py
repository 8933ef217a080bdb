"""The figures of docs/envelope_wind.md's "The effect on the paper run", from the packaged
paper scenario:

- ``envelope-paper``: ``uamsim compare paper --vary traffic.envelope=none,vehicle`` (its
  seed), and per envelope the missions of both readings of the paper's mission (Table 4's
  ``uber_elevate``, the authors' ``sarkar2021_code``) by first failure and binding limit;
- ``envelope-cora``: the Cora's envelope at the paper's cruise altitude (uamsim.vehicles.envelope
  .derive) against the paper's UTM speed cap;
- ``envelope-wind``: ``uamsim compare paper --vary traffic.envelope=none,vehicle --vary
  weather.wind.speed=0,10 --vary weather.wind.direction=270 --seeds 5``, the first failures
  over the five seeds' missions, the maneuvers and the energies by segment.

    python docs/envelope_wind.py            # print both blocks
    python docs/envelope_wind.py --write    # put them into docs/envelope_wind.md

tests/test_docs_envelope_wind.py regenerates them and fails when the page disagrees. No
number of these blocks is typed by hand.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import doc_blocks  # noqa: E402
from doc_blocks import ROOT, Run, Runs, compare_table  # noqa: E402

from uamsim.compare import parse_vary  # noqa: E402
from uamsim.io import read_table  # noqa: E402
from uamsim.pipeline import run_pipeline  # noqa: E402
from uamsim.scenario import load_scenario  # noqa: E402
from uamsim.units import FT  # noqa: E402
from uamsim.vehicles import load_vehicle  # noqa: E402
from uamsim.vehicles.envelope import derive  # noqa: E402

SCRIPT = "envelope_wind.py"
PAGE = ROOT / "docs" / "envelope_wind.md"
PAPER, WIND, CORA = "envelope-paper", "envelope-wind", "envelope-cora"
STAGES = ["traffic", "dilation", "evaluation"]
PROFILES = (("uber_elevate", "Table 4"), ("sarkar2021_code", "authors'"))
PAPER_METRICS = ("los_per_flight_hour", "nmac_per_flight_hour", "throughput_per_min",
                 "time_efficiency", "valid_finished", "feasible_missions", "feasible_share")
WIND_METRICS = ("los_per_flight_hour", "nmac_per_flight_hour", "throughput_per_min",
                "time_efficiency", "feasible_missions", "feasible_share")
WIND_SEEDS = 5
KWH = 3.6e6


def paper_block() -> str:
    """The seed's comparison, its missions per envelope and profile, its LoS and maneuvers."""
    sc = load_scenario("paper")
    varies = parse_vary(["traffic.envelope=none,vehicle"])
    with Runs() as done:  # its own: the second profile is flown in the same run folders
        keys, runs = done.compare(sc, varies, [sc.seed], STAGES)
        lines = [f"`uamsim compare paper --vary traffic.envelope=none,vehicle` (seed {sc.seed}, "
                 "the packaged scenario):", "",
                 compare_table(keys, runs, PAPER_METRICS), "",
                 "| envelope | mission profile | missions | feasible | infeasible: first failed "
                 "segment (reason) | feasible missions: binding limit |",
                 "| --- | --- | ---: | ---: | --- | --- |"]
        for i, (profile, label) in enumerate(PROFILES):
            for r in runs:
                if i:  # the same traffic, the other reading of the mission
                    r.scenario.dilation.profile = profile
                    run_pipeline(r.scenario, r.path, ["dilation", "evaluation"])
                mr = read_table(r.path / "mission_results.parquet")
                fails, bound = doc_blocks.mission_split(mr)
                lines.append(f"| {r.values['envelope']} | {label} (`{profile}`) | {len(mr)} | "
                             f"{int(mr['feasible'].sum())} | {fails} | {bound} |")
        lines.append("")
        for r in runs:
            t, d = r.summary["traffic"], r.summary["dilation"]
            lines.append(f"- envelope {r.values['envelope']}: {t['los_count']} losses of "
                         f"separation, {t['nmac_count']} NMAC; {d.get('maneuvers', 0)} maneuvers, "
                         f"{d.get('maneuvers_too_fast', 0)} flown faster than the envelope allows.")
    return "\n".join(lines)


def _total(summaries: list[dict], key: str) -> int:
    """A dilation count summed over runs (a run without the envelope has no maneuvers)."""
    return sum(int(d.get(key, 0)) for d in summaries)


def _label(r: Run) -> str:
    return f"{r.values['envelope']}, {r.values['speed']} m/s"


def wind_block(seeds: int = WIND_SEEDS) -> str:
    """The wind comparison over ``seeds`` seeds, its first failures, maneuvers, energies."""
    sc = load_scenario("paper")
    varies = parse_vary(["traffic.envelope=none,vehicle", "weather.wind.speed=0,10",
                         "weather.wind.direction=270"])
    seed_list = [sc.seed + i for i in range(seeds)]
    with Runs() as done:
        keys, runs = done.compare(sc, varies, seed_list, STAGES)
        table = compare_table(keys, runs, WIND_METRICS,
                              headers=["envelope", "wind speed (m/s)", "wind from (deg)"])
        configs = list(dict.fromkeys(_label(r) for r in runs))
        missions = {c: [] for c in configs}
        segments = {c: [] for c in configs}
        for r in runs:
            mr = read_table(r.path / "mission_results.parquet")
            missions[_label(r)].append(mr)
            sr = read_table(r.path / "segment_results.parquet")
            segments[_label(r)].append(sr)
        mr = {c: pd.concat(v, ignore_index=True) for c, v in missions.items()}
        sr = {c: pd.concat(v, ignore_index=True) for c, v in segments.items()}
        dil = {c: [r.summary["dilation"] for r in runs if _label(r) == c] for c in configs}
    lines = [f"`uamsim compare paper --vary traffic.envelope=none,vehicle --vary "
             f"weather.wind.speed=0,10 --vary weather.wind.direction=270 --seeds {seeds}` "
             f"(seeds {seed_list[0]}-{seed_list[-1]}; mean ± standard deviation over seeds):",
             "", table, "",
             f"Over the {seeds} seeds' missions, the first failures:", "",
             "| first failure | " + " | ".join(configs) + " |",
             "| --- |" + " ---: |" * len(configs)]
    keys = sorted({(s, r) for m in mr.values()
                   for s, r in m.loc[~m["feasible"], ["first_failed_segment", "reason"]]
                   .itertuples(index=False)})
    for s, why in keys:
        counts = [int(((m["first_failed_segment"] == s) & (m["reason"] == why)
                       & ~m["feasible"]).sum()) for m in mr.values()]
        lines.append(f"| {s}: {why} | " + " | ".join(map(str, counts)) + " |")
    lines.append("| missions | " + " | ".join(str(len(m)) for m in mr.values()) + " |")
    lines.append("| segments per run (mean) | " + " | ".join(
        f"{sum(d['segments'] for d in dil[c]) / len(dil[c]):,.0f}" for c in configs) + " |")
    lines.append("| maneuvers / flown faster than the envelope allows | " + " | ".join(
        f"{_total(dil[c], 'maneuvers')} / {_total(dil[c], 'maneuvers_too_fast')}"
        for c in configs) + " |")
    lines += ["", "Energy, mean over the missions (kWh per mission or segment):", "",
              "| energy | " + " | ".join(configs) + " |", "| --- |" + " ---: |" * len(configs)]
    per_km = [float((m["energy_used"] / m["range"]).mean()) * 1000 / KWH for m in mr.values()]
    lines.append("| mission energy per km (kWh/km) | "
                 + " | ".join(f"{v:.3f}" for v in per_km) + " |")
    for seg in ("departure_terminal", "hover_climb", "transition_climb", "transition_descent",
                "hover_descent", "arrival_terminal"):
        vals = [float(s.loc[s["segment"] == seg, "energy_used"].mean()) / KWH for s in sr.values()]
        lines.append(f"| {seg} | " + " | ".join(f"{v:.2f}" for v in vals) + " |")
    return "\n".join(lines)


def cora_block() -> str:
    """The Cora's envelope limits at the paper's cruise altitude, and the UTM's speed cap."""
    sc = load_scenario("paper")
    cfg = sc.vehicle.envelope
    env = derive(load_vehicle(sc.vehicle.file), cfg, [cfg.altitude])
    vs, v_min, v_max = (float(a[0]) for a in (env.stall_speed, env.v_min, env.v_max))
    stall_bank = math.degrees(math.acos((vs / v_min) ** 2))  # n = (V / v_stall)^2 at C_L,max
    lower = cfg.stall_margin - 0.02
    return (
        f"For the Cora at {cfg.altitude / FT:.0f} ft (ISA): v_stall = {vs:.2f} m/s, so the "
        f"slowest airspeed is **{v_min:.2f} m/s** ({cfg.stall_margin:g} v_stall), the top "
        f"speed {v_max:.1f} m/s; at {v_min:.2f} m/s it accelerates at up to "
        f"{float(env.acceleration(v_min)):.2f} m/s^2, decelerates at up to "
        f"{float(env.deceleration(v_min)):.2f} m/s^2 and turns at up to "
        f"{math.degrees(float(env.turn_rate(v_min))):.1f} deg/s "
        f"({math.degrees(float(env.bank(v_min))):.0f} deg bank; the wing would stall at "
        f"{stall_bank:.0f} deg). The paper's UTM flies at most `v_max` = "
        f"{sc.traffic.v_max:.1f} m/s: "
        + ("**below the Cora's slowest airspeed**" if sc.traffic.v_max < v_min else
           "above the Cora's slowest airspeed")
        + f". Under the envelope the traffic's speed cap yields to the aircraft: every Cora "
        f"flies at least {v_min:.2f} m/s, and with the cap below that it resolves conflicts by "
        f"turning only (the figure depends strongly on the margin: {lower:g} v_stall would "
        f"leave it {sc.traffic.v_max - lower * vs:.1f} m/s of speed authority; "
        "`vehicle.envelope.stall_margin` sets it).")


def blocks(names: Sequence[str] = (PAPER, WIND, CORA)) -> dict[str, str]:
    makers = {PAPER: paper_block, WIND: wind_block, CORA: cora_block}
    return {n: makers[n]() for n in names}


def main() -> None:
    doc_blocks.main(__doc__, SCRIPT, PAGE, blocks)


if __name__ == "__main__":
    main()
