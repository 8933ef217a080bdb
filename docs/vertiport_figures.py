"""The figures of docs/vertiports.md's "The city example", from the packaged ``city_example``
scenario:

- ``city-run``: ``uamsim run city_example``'s per-vertiport table (vertiports.parquet) and its
  Table 2 (missions by first failure);
- ``city-capacity``: ``uamsim compare city_example --vary vertiports.JFK.pads=1,2,4``, with
  JFK's holds and departures and the flights left at the end of each run;
- ``city-vmin``: ``uamsim compare city_example --vary traffic.v_min=0,40`` and where the
  cruise stall failures happen.

    python docs/vertiport_figures.py            # print the blocks
    python docs/vertiport_figures.py --write    # put them into docs/vertiports.md

tests/test_docs_vertiports.py regenerates them and fails when the page disagrees. No number of
these blocks is typed by hand.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import doc_blocks  # noqa: E402
from doc_blocks import ROOT, Run, Runs, compare_table  # noqa: E402

from uamsim.compare import parse_vary  # noqa: E402
from uamsim.io import read_table  # noqa: E402
from uamsim.scenario import load_scenario  # noqa: E402

SCRIPT = "vertiport_figures.py"
PAGE = ROOT / "docs" / "vertiports.md"
RUN, CAPACITY, VMIN = "city-run", "city-capacity", "city-vmin"
STAGES = ["traffic", "dilation", "evaluation"]
CAPACITY_METRICS = ("vertiport_arrivals_per_hour", "vertiport_hold_mean", "vertiport_hold_p95",
                    "vertiport_held_share", "vertiport_pad_utilisation_max", "valid_finished",
                    "feasible_missions", "feasible_share")
VMIN_METRICS = ("vertiport_hold_mean", "vertiport_hold_p95", "valid_finished",
                "feasible_missions", "feasible_share")


def _n(x: float, fmt: str = "{:.0f}") -> str:
    return "no limit" if math.isinf(x) else fmt.format(x)


def _g3(x: float) -> str:
    """Three significant figures (42.4, 249), no exponent."""
    return f"{float(f'{x:.3g}'):g}" if abs(x) < 1e3 else f"{x:.0f}"


def _failures(run: Path) -> str:
    mr = read_table(run / "mission_results.parquet")
    bad = mr[~mr["feasible"]].groupby(["first_failed_segment", "reason"]).size()
    fails = ", ".join(f"`{r}` in the {s.replace('_', ' ')} {n}" for (s, r), n in
                      sorted(bad.items(), key=lambda kv: (-kv[1], kv[0])))
    return (f"{len(mr)} missions, {int(mr['feasible'].sum())} feasible, "
            f"{int((~mr['feasible']).sum())} infeasible ({fails or 'none'})")


def vertiport_table(run: Path) -> str:
    v = read_table(run / "vertiports.parquet")
    lines = ["| vertiport | pads | stands | arrivals / h | departures / h | pad utilisation | "
             "sequenced | held | mean hold (s) | hold p95 (s) | max hold (s) | mean ground "
             "delay (s) | max holding | max waiting |", "|" + " --- |" * 14]
    for r in v.itertuples(index=False):
        lines.append(
            f"| {r.vertiport} | {r.pads} | {_n(r.stands)} | {r.arrivals_per_hour:.0f} | "
            f"{r.departures_per_hour:.0f} | {r.pad_utilisation:.3f} | {r.sequenced} | "
            f"{r.held} | {_g3(r.hold_mean)} | {r.hold_p95:.0f} | {r.hold_max:.0f} | "
            f"{r.ground_delay_mean:.0f} | {r.holding_max} | {r.waiting_max} |")
    return "\n".join(lines)


def run_block(done: Runs) -> str:
    sc = load_scenario("city_example")
    run = done.single(sc, STAGES)
    t = run.summary["traffic"]
    return "\n".join([
        f"`uamsim run city_example` (seed {sc.seed}):", "", vertiport_table(run.path), "",
        f"Table 2 of that run: {_failures(run.path)}. At the end {t['airborne_at_end']} "
        f"flights are in the air and {t['grounded_at_end']} on the ground."])


def _jfk(run: Run) -> str:
    v = read_table(run.path / "vertiports.parquet").set_index("vertiport")
    j = v.loc["JFK"]
    held_elsewhere = ", ".join(f"{name} {int(r.held)}" for name, r in v.iterrows()
                               if name != "JFK" and r.held > 0) or "none"
    hold = (f"{int(j.held)} of its {int(j.sequenced)} arrivals hold, up to {j.hold_max:.0f} s "
            f"(mean {j.hold_mean:.0f} s)") if j.held else "no arrival holds"
    t = run.summary["traffic"]
    mr = read_table(run.path / "mission_results.parquet")
    reserve = int(((~mr["feasible"]) & (mr["reason"] == "reserve")).sum())
    return (f"| {run.values['JFK.pads' if 'JFK.pads' in run.values else 'pads']} | {hold} | "
            f"{j.departures_per_hour:.0f} | {held_elsewhere} | {t['grounded_at_end']} / "
            f"{t['airborne_at_end']} | {reserve} |")


def capacity_block(done: Runs) -> str:
    sc = load_scenario("city_example")
    keys, runs = done.compare(sc, parse_vary(["vertiports.JFK.pads=1,2,4"]), [sc.seed], STAGES)
    lines = ["`uamsim compare city_example --vary vertiports.JFK.pads=1,2,4` "
                 f"(seed {sc.seed}):", "",
             compare_table(keys, runs, CAPACITY_METRICS, headers=["JFK pads"]), "",
             "| JFK pads | JFK's arrivals | JFK's departures / h | arrivals held at the "
             "other vertiports | flights on the ground / in the air at the end | missions "
             "failing the reserve |", "|" + " --- |" * 6]
    lines += [_jfk(r) for r in runs]
    return "\n".join(lines)


def _stall_distances(run: Run) -> np.ndarray:
    """Distance (km) from the end of each cruise leg where a mission first failed on `stall`
    to the nearest vertiport."""
    mr = read_table(run.path / "mission_results.parquet")
    seg = read_table(run.path / "segments.parquet")
    sr = read_table(run.path / "segment_results.parquet")
    v = read_table(run.path / "vertiports.parquet")
    bad = mr.loc[(~mr["feasible"]) & (mr["first_failed_segment"] == "cruise")
                 & (mr["reason"] == "stall"), "mission_id"]
    first = (sr[sr["mission_id"].isin(bad) & ~sr["feasible"]]
             .sort_values(["mission_id", "seq"]).groupby("mission_id").head(1))
    legs = first[["mission_id", "seq"]].merge(seg, on=["mission_id", "seq"])
    dx = legs["x_end"].to_numpy()[:, None] - v["x"].to_numpy()[None, :]
    dy = legs["y_end"].to_numpy()[:, None] - v["y"].to_numpy()[None, :]
    return np.hypot(dx, dy).min(axis=1) / 1000.0


def vmin_block(done: Runs) -> str:
    sc = load_scenario("city_example")
    keys, runs = done.compare(sc, parse_vary(["traffic.v_min=0,40"]), [sc.seed], STAGES)
    lines = [f"`uamsim compare city_example --vary traffic.v_min=0,40` (seed {sc.seed}; "
             "v_min in m/s):", "", compare_table(keys, runs, VMIN_METRICS), ""]
    for r in runs:
        d = _stall_distances(r)
        where = (f"{len(d)} first fail on `stall` in the cruise, the failing leg ending "
                 f"{np.quantile(d, 0.1):.1f}-{np.quantile(d, 0.9):.1f} km from a vertiport "
                 f"(10th-90th percentile; median {np.median(d):.1f} km)"
                 if len(d) else "none fails on `stall` in the cruise")
        lines.append(f"- v_min {r.values['v_min']}: {_failures(r.path)}; {where}.")
    return "\n".join(lines)


def blocks() -> tuple[dict[str, str], int]:
    """Every block, and how many runs made them (the scenario as packaged, JFK's 2 pads and
    v_min 0 are one run)."""
    with Runs() as done:
        texts = {RUN: run_block(done), CAPACITY: capacity_block(done), VMIN: vmin_block(done)}
        return texts, done.count


def main() -> None:
    doc_blocks.main(__doc__, SCRIPT, PAGE, lambda: blocks()[0])


if __name__ == "__main__":
    main()

