"""The paper run's headline counts, from the packaged paper scenario, for both readings of the
paper's mission (the Table 4 profile ``uber_elevate`` and the authors' own SUAVE driver,
``sarkar2021_code``), as a Markdown table.

    python docs/paper_counts.py            # print the tables
    python docs/paper_counts.py --write    # put them into README.md and docs/performance.md

The counts table sits in those files between the markers below, and the figures that
docs/performance.md's prose quotes (mission ranges and energies, the reserve, each segment's
margins) between the ``paper-figures`` markers of that page; tests/test_paper_counts.py runs
the scenario again and fails when the files disagree with it, so a change to the traffic, the
dilation or the vehicle that moves a number forces the documentation to be regenerated.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uamsim import units
from uamsim.io import read_json, read_table
from uamsim.performance import evaluate
from uamsim.performance.stage import vehicle_of
from uamsim.pipeline import run_pipeline
from uamsim.scenario import load_scenario
from uamsim.schemas import SEGMENT_KINDS

BEGIN = "<!-- paper-counts:begin (python docs/paper_counts.py --write) -->"
END = "<!-- paper-counts:end -->"
PROFILES = (("uber_elevate", "Table 4 (`uber_elevate`)"),
            ("sarkar2021_code", "authors' code (`sarkar2021_code`)"))
ROOT = Path(__file__).resolve().parent.parent
FILES = (ROOT / "README.md", ROOT / "docs" / "performance.md")
FIGURES_BEGIN = "<!-- paper-figures:begin (python docs/paper_counts.py --write) -->"
FIGURES_END = "<!-- paper-figures:end -->"
FIGURES_FILE = ROOT / "docs" / "performance.md"
KM, KWH = 1e-3, 1 / 3.6e6
CRUISE_ALTITUDE = 1500 * units.FT   # m: the paper's cruise altitude (both profiles)
TERMINAL_ALTITUDE = 300 * units.FT  # m: Table 4's terminal procedures
CONDITIONS_BEGIN = "<!-- vehicle-conditions:begin (python docs/paper_counts.py --write) -->"
CONDITIONS_END = "<!-- vehicle-conditions:end -->"


def paper_counts() -> dict[str, dict[str, Any]]:
    """Per profile: missions, feasible, the infeasible ones by first failed segment and
    reason, the feasible ones by binding limit (packaged paper scenario, its seed)."""
    sc = load_scenario("paper")
    out: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp)
        run_pipeline(sc, run, ["traffic"])
        for name, _ in PROFILES:
            sc.dilation.profile = name
            run_pipeline(sc, run, ["dilation", "evaluation"])
            mr = read_table(run / "mission_results.parquet")
            sr = read_table(run / "segment_results.parquet")
            summary = read_json(run / "summary.json")
            bad = mr[~mr["feasible"]]
            fails = bad.groupby(["first_failed_segment", "reason"]).size()
            binding = mr.loc[mr["feasible"], "binding_limit"].value_counts()
            out[name] = {
                "missions": int(len(mr)), "feasible": int(mr["feasible"].sum()),
                "fails": sorted(((str(s), str(r), int(n)) for (s, r), n in fails.items()),
                                key=lambda x: (-x[2], x[0], x[1])),
                "binding": sorted(((str(k), int(n)) for k, n in binding.items()),
                                  key=lambda x: (-x[1], x[0])),
                "missions_figures": mission_figures(mr, summary, sc),
                "segments_figures": segment_figures(sr),
            }
    out["_seed"] = {"seed": sc.seed}
    return out


def mission_figures(mr: pd.DataFrame, summary: dict[str, Any], sc: Any) -> dict[str, Any]:
    """The missions' ranges and energies and the reserve rule's energy budget (kWh, km)."""
    ev, vehicle = summary["evaluation"], vehicle_of(sc)
    bat = vehicle.battery
    e_max = bat.max_energy
    e_floor, e_start = bat.min_soc * e_max, bat.initial_soc * e_max
    e_end = e_start - mr["energy_used"].to_numpy()
    t_left = mr["reserve_time_left"].to_numpy()
    ok = t_left > 0
    # the reserve's drain rate (P + I^2 R at the floor): the energy above the floor per second
    # of reserve flight it gives, the same for every mission
    drain = float(np.median((e_end[ok] - e_floor) / t_left[ok]))
    reserve = drain * ev["reserve_time_s"]
    short = mr["reason"] == "reserve"
    passed = mr["margin_reserve"] >= 0
    return {
        "range": [float(f(mr["range"])) * KM for f in (np.min, np.mean, np.max)],
        "energy": [float(f(mr["energy_used"])) * KWH for f in (np.min, np.max)],
        "pack": e_max * KWH, "floor": e_floor * KWH, "start": e_start * KWH,
        "reserve_time_min": ev["reserve_time_s"] / 60, "reserve_power_kw": ev["reserve_power_kw"],
        "reserve": reserve * KWH, "budget": (e_start - e_floor - reserve) * KWH,
        "reserve_short": int(short.sum()),
        "shortest_short": float(mr.loc[short, "range"].min()) * KM if short.any() else None,
        "longest_feasible": (float(mr.loc[mr["feasible"], "range"].max()) * KM
                             if mr["feasible"].any() else None),
        # (for the tests: the reserve rule splits the missions at the budget)
        "energy_passed_max": float(mr.loc[passed, "energy_used"].max()) * KWH,
        "energy_short_min": (float(mr.loc[short, "energy_used"].min()) * KWH
                             if short.any() else None),
        "stall_speed": summary["dilation"].get("stall_speed"),
        "stall_1500ft": vehicle.stall_speed(CRUISE_ALTITUDE),
    }


def _span(values: pd.Series) -> str:
    v = values.dropna()
    return f"{v.min():.2f} – {v.max():.2f}" if len(v) else "–"


def segment_figures(sr: pd.DataFrame) -> list[list[str]]:
    """Per segment kind (flight order): segments, feasible, the feasible ones' binding limits
    and binding margin (min / median / max), and the stall and trim margins' ranges."""
    rows = []
    for kind in SEGMENT_KINDS:
        s = sr[sr["segment"] == kind]
        if s.empty:
            continue
        ok = s[s["feasible"]]
        limits = ok["binding_limit"].value_counts()
        top = ", ".join(f"{k} {n}" for k, n in
                        sorted(limits.items(), key=lambda x: (-x[1], x[0]))[:3]) or "–"
        m = ok["binding_margin"].dropna()
        margin = (f"{m.min():.2f} / {m.median():.2f} / {m.max():.2f}" if len(m) else "–")
        rows.append([kind, str(len(s)), str(len(ok)), top, margin,
                     _span(s["margin_stall"]), _span(s["margin_trim"])])
    return rows


def figures_markdown(counts: dict[str, dict[str, Any]]) -> str:
    """The figures docs/performance.md's prose quotes, as Markdown tables."""
    f = {name: counts[name]["missions_figures"] for name, _ in PROFILES}
    a = f[PROFILES[0][0]]

    def km(x: float | None) -> str:
        return "–" if x is None else f"{x:.1f}"

    lines = [f"Packaged `paper` scenario, seed {counts['_seed']['seed']}: the pack holds "
             f"{a['pack']:.1f} kWh ({a['start']:.1f} kWh at take-off); the floor keeps "
             f"{a['floor']:.1f} kWh and the {a['reserve_time_min']:.0f}-min reserve at "
             f"{a['reserve_power_kw']:.1f} kW needs {a['reserve']:.1f} kWh above it, so a "
             f"mission may use at most {a['budget']:.1f} kWh. The Cora's stall speed at "
             f"the cruise altitude, 1500 ft: {a['stall_1500ft']:.1f} m/s.", "",
             "| missions | " + " | ".join(label for _, label in PROFILES) + " |",
             "| --- | ---: | ---: |"]
    rows = (
        ("range, km: min / mean / max", lambda x: " / ".join(f"{v:.1f}" for v in x["range"])),
        ("energy used, kWh: min / max", lambda x: " / ".join(f"{v:.1f}" for v in x["energy"])),
        ("v_stall of the profile's speeds (at its `stall_speed_altitude`), m/s",
         lambda x: f"{x['stall_speed']:.1f}"),
        ("failing `reserve`", lambda x: str(x["reserve_short"])),
        ("the shortest of them, km", lambda x: km(x["shortest_short"])),
        ("the longest feasible mission, km", lambda x: km(x["longest_feasible"])),
    )
    for label, cell in rows:
        lines.append(f"| {label} | " + " | ".join(cell(f[n]) for n, _ in PROFILES) + " |")
    for name, label in PROFILES:
        lines += ["", f"Segments, {label}: margins (the fraction of a limit still free; the "
                  "binding one of the feasible segments, and the stall and trim margins of "
                  "all):", "",
                  "| segment | flown | feasible | binding limit (feasible) | binding margin: "
                  "min / median / max | stall margin | trim margin |",
                  "| --- | ---: | ---: | --- | --- | --- | --- |"]
        lines += ["| " + " | ".join(r) + " |" for r in counts[name]["segments_figures"]]
    return "\n".join(lines)


def counts_markdown(counts: dict[str, dict[str, Any]]) -> str:
    """The counts as a Markdown table (one row per profile)."""
    lines = [f"Packaged `paper` scenario, seed {counts['_seed']['seed']}, vehicle "
             "`lift_cruise_cora`:", "",
             "| mission profile | missions | feasible | infeasible: first failed segment "
             "(reason) | feasible missions: binding limit |",
             "| --- | ---: | ---: | --- | --- |"]
    for name, label in PROFILES:
        c = counts[name]
        fails = ", ".join(f"{s} ({r}) {n}" for s, r, n in c["fails"]) or "none"
        binding = ", ".join(f"{k} {n}" for k, n in c["binding"]) or "-"
        lines.append(f"| {label} | {c['missions']} | {c['feasible']} | {fails} | {binding} |")
    return "\n".join(lines)


def _one_segment(kind: str, h0: float, h1: float, u0: float, u1: float, vs: float,
                 dur: float) -> dict[str, Any]:
    dist = 0.5 * (u0 + u1) * dur
    return {"segment": kind, "t_start": 0.0, "t_end": dur, "alt_start": h0, "alt_end": h1,
            "speed_start": u0, "speed_end": u1, "vs_start": vs, "vs_end": vs, "heading": 0.0,
            "distance": dist, "x_start": 0.0, "y_start": 0.0, "x_end": dist, "y_end": 0.0,
            "flag": "", "note": ""}


def vehicle_conditions() -> list[dict[str, Any]]:
    """The packaged paper scenario's vehicle (the Cora) at take-off mass, ISA, full battery,
    in six conditions, each a one-segment mission: the first grid point's power, throttles,
    C-rate and pitch, and the segment's binding limit and margin."""
    sc = load_scenario("paper")
    vehicle = vehicle_of(sc)
    fpm, mph = units.to_si("1 ft/min", "speed"), units.to_si("1 mph", "speed")
    v_t = 1.2 * vehicle.stall_speed(TERMINAL_ALTITUDE)
    v_max = sc.traffic.v_max
    climb = (CRUISE_ALTITUDE - TERMINAL_ALTITUDE) / (500 * fpm)   # 1200 ft at 500 ft/min
    cases = [
        ("hover, sea level", _one_segment("hover_climb", 0.0, 0.0, 0.0, 0.0, 0.0, 10.0)),
        ("hover climb 500 ft/min", _one_segment("hover_climb", 0.0, 500 * fpm * 10.0,
                                                0.0, 0.0, 500 * fpm, 10.0)),
        ("1.2 v_stall level at 300 ft (terminal)", _one_segment(
            "departure_terminal", TERMINAL_ALTITUDE, TERMINAL_ALTITUDE, v_t, v_t, 0.0, 10.0)),
        (f"{v_max / mph:.1f} mph (UTM v_max) level at 1500 ft", _one_segment(
            "cruise", CRUISE_ALTITUDE, CRUISE_ALTITUDE, v_max, v_max, 0.0, 10.0)),
        ("110 mph level at 1500 ft", _one_segment(
            "cruise", CRUISE_ALTITUDE, CRUISE_ALTITUDE, 110 * mph, 110 * mph, 0.0, 10.0)),
        (f"accel climb 500 ft/min (1.2 v_stall to {v_max:.0f} m/s; first point)", _one_segment(
            "accel_climb", TERMINAL_ALTITUDE, CRUISE_ALTITUDE, v_t, v_max, 500 * fpm, climb)),
    ]
    seg = pd.DataFrame([{"mission_id": i, "seq": 0, **row} for i, (_, row) in enumerate(cases)])
    res = evaluate(seg, vehicle, sc.evaluation)
    ts = res.timeseries.groupby("mission_id").first()
    sr = res.segment_results.set_index("mission_id")
    out = []
    for i, (label, _) in enumerate(cases):
        out.append({"label": label, "power": float(ts.at[i, "power"]),
                    "lift_throttle": float(ts.at[i, "lift_throttle"]),
                    "forward_throttle": float(ts.at[i, "forward_throttle"]),
                    "c_rate": float(ts.at[i, "c_rate"]), "pitch": float(ts.at[i, "pitch"]),
                    "binding_limit": str(sr.at[i, "binding_limit"]),
                    "binding_margin": float(sr.at[i, "binding_margin"]),
                    "margin_stall": float(sr.at[i, "margin_stall"]),
                    "speed": float(seg.at[i, "speed_start"]),
                    "altitude": float(seg.at[i, "alt_start"])})
    return out


def conditions_markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| condition | battery power | lift throttle | forward throttle | C-rate | pitch "
             "| binding (margin) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['label']} | {r['power'] / 1e3:.0f} kW | {r['lift_throttle']:.2f} | "
                     f"{r['forward_throttle']:.2f} | {r['c_rate']:.2f} | "
                     f"{np.degrees(r['pitch']):.1f}° | {r['binding_limit']} "
                     f"({r['binding_margin']:.2f}) |")
    return "\n".join(lines)


def block(text: str, begin: str = BEGIN, end: str = END) -> str:
    return f"{begin}\n{text}\n{end}"


def current_block(path: Path, begin: str = BEGIN, end: str = END) -> str | None:
    """The block between ``begin`` and ``end`` of a file as it stands (None if it has none)."""
    doc = path.read_text(encoding="utf-8")
    if begin not in doc or end not in doc:
        return None
    return doc[doc.index(begin): doc.index(end) + len(end)]


def write(text: str, figures: str, conditions: str) -> None:
    for path, begin, end, new in [(p, BEGIN, END, text) for p in FILES] + [
            (FIGURES_FILE, FIGURES_BEGIN, FIGURES_END, figures),
            (FIGURES_FILE, CONDITIONS_BEGIN, CONDITIONS_END, conditions)]:
        doc = path.read_text(encoding="utf-8")
        old = current_block(path, begin, end)
        if old is None:
            raise SystemExit(f"{path}: no {begin!r} ... {end!r} block to replace")
        path.write_text(doc.replace(old, block(new, begin, end)), encoding="utf-8")
        print(f"updated {path.relative_to(ROOT)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true",
                    help="replace the blocks in README.md and docs/performance.md")
    args = ap.parse_args()
    counts = paper_counts()
    text, figures = counts_markdown(counts), figures_markdown(counts)
    conditions = conditions_markdown(vehicle_conditions())
    print(text, figures, conditions, sep="\n\n")
    if args.write:
        write(text, figures, conditions)


if __name__ == "__main__":
    main()
