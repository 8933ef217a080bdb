"""The sensitivity figures of the documentation, from the packaged paper scenario: the
``uamsim sensitivity`` study of the paper run (docs/sensitivity.md) and the one-at-a-time
vehicle edits on both readings of the paper's mission (docs/performance.md).

    python docs/paper_sensitivity.py            # print both blocks
    python docs/paper_sensitivity.py --write    # put them into the pages (and the tornado PNG)

Each block sits in its page between the markers below; tests/test_paper_counts.py runs this
again and fails when a page disagrees with it, so a change of the model, the vehicle file or
the traffic that moves a figure forces the pages to be regenerated (as docs/paper_counts.py
does for the headline counts). No number of these blocks is typed by hand.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import doc_blocks  # noqa: E402

from uamsim import sensitivity as S  # noqa: E402
from uamsim.io import read_table  # noqa: E402
from uamsim.pipeline import run_pipeline  # noqa: E402
from uamsim.scenario import Scenario, load_scenario  # noqa: E402
from uamsim.vehicles import VehicleFile, vehicle_from_dict  # noqa: E402
from uamsim.vehicles.overrides import apply_overrides  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STUDY = ("paper-sensitivity", ROOT / "docs" / "sensitivity.md")
EDITS = ("paper-vehicle-edits", ROOT / "docs" / "performance.md")
TORNADO = ROOT / "docs" / "img" / "paper_sensitivity_tornado.png"
PROFILES = (("uber_elevate", "Table 4"), ("sarkar2021_code", "authors'"))
LB = 0.45359237


SCRIPT = "paper_sensitivity.py"


# ---------------------------------------------------------------- the sensitivity study
def _cell(r: pd.Series | None) -> str:
    if r is None:
        return "skipped"
    return f"{int(r['feasible'])} (+{int(r['to_feasible'])} / -{int(r['to_infeasible'])})"


def _energy(r: pd.Series | None) -> str:
    if r is None or not math.isfinite(float(r["energy_change"])):
        return "n/a"
    return f"{float(r['energy_change']):+.1%}"


def _counts(text: str) -> str:
    return ", ".join(f"{k} {v}" for k, v in json.loads(text).items()) or "none"


def _mission_split(run: Path) -> tuple[str, str]:
    """(infeasible by first failed segment and reason, feasible by binding limit)."""
    return doc_blocks.mission_split(read_table(run / "mission_results.parquet"))


def study_table(result: S.SensitivityResult) -> list[str]:
    """The +/-step table, largest swing first; inputs that move nothing in one row."""
    from uamsim.report.sensitivity import tornado_rows

    t = result.table
    order = list(tornado_rows(t)["input"])
    lines = ["| input (baseline value, SI) | -10 % | +10 % | energy -/+ |",
             "| --- | --- | --- | --- |"]
    still = []
    base = int(t.loc[t["direction"] == 0, "feasible"].iloc[0])
    for name in order:
        g = t[(t["input"] == name) & (t["direction"] != 0)]
        side = {int(r["direction"]): r for _, r in g.iterrows()}
        label = str(g["label"].iloc[0]) + (" (re-dilated)" if (g["missions"] == "re-dilated")
                                           .any() else "")
        flips = sum(int(r["to_feasible"]) + int(r["to_infeasible"]) for r in side.values())
        if flips == 0 and len(side) == 2:
            still.append(str(g["label"].iloc[0]))
            continue
        value = float(g["baseline_value"].iloc[0])
        lines.append(f"| {label} ({value:.4g}) | {_cell(side.get(-1))} | "
                     f"{_cell(side.get(1))} | {_energy(side.get(-1))} / "
                     f"{_energy(side.get(1))} |")
    if still:
        lines.append(f"| {', '.join(still)} | {base} | {base} | |")
    return lines


def _side(result: S.SensitivityResult, name: str, direction: int) -> pd.Series | None:
    t = result.table
    rows = t[(t["input"] == name) & (t["direction"] == direction)]
    return None if rows.empty else rows.iloc[0]


@dataclass
class Study:
    text: str
    result: S.SensitivityResult   # the +/-10 % study (for the tornado chart)


def study(sc: Scenario, run: Path) -> Study:
    """The sensitivity block: the run, the +/-10 % table, fixed missions, other steps."""
    run_pipeline(sc, run, ["traffic", "dilation", "evaluation"])
    fails, bound = _mission_split(run)
    mr = read_table(run / "mission_results.parquet")
    result = S.sensitivity(sc, run)
    S.write(result, run)
    fixed = S.sensitivity(sc, run, inputs=S.select_inputs(["takeoff_mass", "cl_max"]),
                          fixed_missions=True)
    lines = [f"Packaged `paper` scenario, seed {sc.seed}, the Cora as packaged, Table 4 "
             f"profile (`uamsim run -o runs/paper && uamsim sensitivity runs/paper`): "
             f"{len(mr)} missions, {int(mr['feasible'].sum())} feasible. Infeasible, by first "
             f"failed segment (reason): {fails}. Feasible, by binding limit: {bound}.", ""]
    lines += study_table(result)
    skipped = "; ".join(result.skipped) or "none"
    lines += ["", f"Skipped: {skipped}.", ""]
    both = []
    for name in ("takeoff_mass", "cl_max"):
        f = [int(_side(fixed, name, d)["feasible"]) for d in (-1, 1)]
        r = [int(_side(result, name, d)["feasible"]) for d in (-1, 1)]
        both.append(f"{name} {f[0]} / {f[1]} (re-dilated: {r[0]} / {r[1]})")
    lines.append("Flown on the run's fixed missions instead (`--fixed-missions`), -10 % / "
                 f"+10 %: {'; '.join(both)}.")
    lines.append("")
    other = []
    for name, step in (("windmill_drag", 1.0), ("min_soc", 1.0), ("cell_resistance", 0.5),
                       ("takeoff_mass", 0.05), ("reserve_time", 0.5)):
        r = S.sensitivity(sc, run, step=step, inputs=S.select_inputs([name]))
        sides = []
        for d in (-1, 1):
            row = _side(r, name, d)
            if row is None:
                sides.append(f"{'-+'[d > 0]}side skipped")
                continue
            sides.append(f"{'-+'[d > 0]}side (value {float(row['value']):.4g}) "
                         f"{int(row['feasible'])} feasible (infeasible: "
                         f"{_counts(str(row['reasons']))})")
        other.append(f"- `--step {step:.0%} --inputs {name}`: {'; '.join(sides)}")
    lines += ["Other steps:", "", *other]
    return Study("\n".join(lines), result)


def write_tornado(run: Path, path: Path) -> None:
    """The tornado chart of the study in ``run`` (its sensitivity.parquet), as the report
    draws it."""
    from uamsim.report.display import DisplayUnits
    from uamsim.report.sensitivity import tornado
    from uamsim.report.tables import load_run

    tornado(load_run(run), DisplayUnits.from_config()).savefig(path, dpi=110)


# ---------------------------------------------------------------- one-at-a-time edits
def _paper_pack(data: dict[str, Any]) -> None:
    """SUAVE's paper-era generic pack (tests/suave_reference.py) at the Cora's own floor."""
    data["battery"] = {"model": "datta", "mass": "300 kg", "specific_energy": "300 Wh/kg",
                       "max_voltage": "500 V", "nominal_voltage": "428.6 V",
                       "resistance": "0.005 ohm", "cutoff_voltage": "357 V",
                       "max_c_rate": 5.0, "min_soc": data["battery"].get("min_soc", 0.1)}


MASS = ("mass.takeoff", "mass.empty", "mass.payload")
#: (label, dotted overrides of the Cora's file, or an edit of its dict)
EDIT_LIST: tuple[tuple[str, Any], ...] = (
    ("reserve 0 min (instead of 20)", {"reserve.time": 0.0}),
    ("reserve 30 min (instead of 20)", {"reserve.time": 1800.0}),
    ("119s48p cells (400 kg, 82 kWh; take-off mass unchanged)", {"battery.parallel": 48}),
    ("paper-era pack (90 kWh, 0.005 Ω, Datta; take-off mass unchanged)", _paper_pack),
    ("minimum SOC 0.2 (instead of 0.1)", {"battery.min_soc": 0.2}),
    ("no propeller braking (windmill drag 0)",
     {"rotors.propeller.windmill_drag_coefficient": 0.0}),
    ("motors sized as SUAVE (375 V lift, 500 V propeller)",
     {"rotors.lift.motor.nominal_voltage": 375.0,
      "rotors.propeller.motor.nominal_voltage": 500.0}),
    ("lift motors' continuous rating 0.9 × the design current", "lift_continuous_0.9"),
    ("take-off mass +5 % (empty mass and payload with it)", "mass_1.05"),
    ("the earlier polar (C_D0 0.023, e 0.74, K 0)",
     {"wing.cd0": 0.023, "wing.span_efficiency": 0.74, "wing.viscous_lift_drag_factor": 0.0}),
    ("cell DC resistance 30 mΩ (instead of 20)", {"battery.cell.dc_resistance": 0.030}),
    ("lift-rotor blade C_d0 0.012 (instead of 0.01)", {"rotors.lift.blade_cd0": 0.012}),
    ("pitch limits ±10° (instead of ±15°)",
     {"limits.min_pitch": "-10 deg", "limits.max_pitch": "10 deg"}),
    ("peak current 1.2 × continuous (instead of 1.5)",
     {"rotors.lift.motor.peak_current_ratio": 1.2,
      "rotors.propeller.motor.peak_current_ratio": 1.2}),
)


def _variant(base: VehicleFile, edit: Any) -> VehicleFile:
    if callable(edit):
        data = copy.deepcopy(base.data)
        edit(data)
        return VehicleFile(data, base.path, vehicle_from_dict(data, base.path))
    if edit == "lift_continuous_0.9":
        from uamsim.performance.solver.powertrain import powertrain

        i_design = powertrain(base.vehicle).lift.continuous_current
        edit = {"rotors.lift.motor.continuous_current": 0.9 * i_design}
    elif edit == "mass_1.05":
        from uamsim.vehicles.overrides import value_at

        edit = {p: 1.05 * value_at(base.vehicle, p) for p in MASS}
    return apply_overrides(base, edit, where="docs/paper_sensitivity.py")


def edits(sc: Scenario, run: Path) -> str:
    """The table of one-at-a-time edits: feasible missions per profile (same traffic)."""
    counts: dict[str, list[int]] = {label: [] for label, _ in EDIT_LIST}
    baseline = []
    for profile, _ in PROFILES:
        p = sc.model_copy(deep=True)
        p.dilation.profile = profile
        run_pipeline(p, run, ["dilation", "evaluation"])
        segments = read_table(run / "segments.parquet")
        missions = S.Missions(p, run, segments, fixed=False)
        _, base_file = S.baseline(p)
        baseline.append(int(read_table(run / "mission_results.parquet")["feasible"].sum()))
        for label, edit in EDIT_LIST:
            variant = _variant(base_file, edit).vehicle
            segs, _ = missions.of(variant)
            counts[label].append(int(S.verdicts(variant, segs, p, "segments")["feasible"]
                                     .sum()))
    lines = [f"Packaged `paper` scenario, seed {sc.seed}, one edit of the Cora's file at a "
             f"time, each flown on the same traffic (re-dilated where it moves the stall "
             f"speed); baseline {baseline[0]} (Table 4) / {baseline[1]} (authors') feasible:",
             "", "| change | Table 4 | authors' |", "| --- | ---: | ---: |"]
    lines += [f"| {label} | {c[0]} | {c[1]} |" for label, c in counts.items()]
    return "\n".join(lines)


# ---------------------------------------------------------------- the pages
def blocks(tornado: Path | None = None) -> dict[str, str]:
    """name -> the text of its block (both on the same paper run); ``tornado``: also draw
    the study's tornado chart there."""
    sc = load_scenario("paper")
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp)
        out = {STUDY[0]: study(sc, run).text}
        if tornado is not None:
            write_tornado(run, tornado)
        out[EDITS[0]] = edits(sc, run)
    return out


def block(name: str, text: str) -> str:
    return doc_blocks.block(name, SCRIPT, text)


def current_block(name: str, path: Path) -> str | None:
    return doc_blocks.current_block(name, SCRIPT, path)


def write(texts: dict[str, str]) -> None:
    doc_blocks.write_blocks(SCRIPT, {name: (path, texts[name]) for name, path in (STUDY, EDITS)})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true",
                    help="replace the blocks in docs/sensitivity.md and docs/performance.md, "
                         "and redraw docs/img/paper_sensitivity_tornado.png")
    args = ap.parse_args()
    texts = blocks(TORNADO if args.write else None)
    for name, text in texts.items():
        print(f"--- {name}\n{text}\n")
    if args.write:
        print(f"updated {TORNADO.relative_to(ROOT)}")
        write(texts)


if __name__ == "__main__":
    main()
