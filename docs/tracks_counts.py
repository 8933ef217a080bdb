"""The figures of docs/tracks.md, from the packaged ``rega_zurich`` scenario and the traffic
package's ambulance samples: the Cora and the multicopter on the REGA Zurich mission (table,
binding limit, how the verdict depends on the continuous-current window), the tutorial's
St. Gallen flight and the Zurich flight in the paper's dilation mode.

    python docs/tracks_counts.py            # print the blocks
    python docs/tracks_counts.py --write    # put them into docs/tracks.md

Each block sits in docs/tracks.md between its markers; tests/test_tracks_counts.py computes
them again and fails when the page disagrees, so a change to the import, the dilation or the
vehicle model that moves a figure forces the page to be regenerated. Needs the traffic
package's files (``pip install traffic --no-deps`` is enough: its samples are read without
importing it).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import doc_blocks  # noqa: E402

from uamsim.dilation import dilate  # noqa: E402
from uamsim.io import read_table  # noqa: E402
from uamsim.performance import evaluate  # noqa: E402
from uamsim.performance.solver.powertrain import powertrain  # noqa: E402
from uamsim.pipeline import run_pipeline  # noqa: E402
from uamsim.scenario import Tracks, load_scenario  # noqa: E402
from uamsim.tracks import import_tracks  # noqa: E402
from uamsim.units import FT  # noqa: E402
from uamsim.vehicles import load_vehicle  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "tracks.md"
VEHICLES = (("lift_cruise_cora", "Cora (lift + cruise)"), ("multicopter_suave", "multicopter"))
#: RMS windows (s) over which the Cora's forward-motor current is compared with its rating
WINDOWS = (5.0, 10.0, 20.0, 30.0, 60.0)
#: the other resampling step shown (the scenario's is 5 s)
OTHER_DT = 10.0
BLOCKS = ("tracks-rega", "tracks-tutorial", "tracks-profile-mode")
KWH = 3.6e6


SCRIPT = "tracks_counts.py"


def _run(sc: Any, stages: list[str]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp)
        run_pipeline(sc, run, stages)
        out: dict[str, Any] = {name: read_table(run / f"{name}.parquet")
                               for name in ("flights", "segments", "segment_results",
                                            "mission_results", "timeseries")}
        out["summary"] = json.loads((run / "summary.json").read_text(encoding="utf-8"))
        return out


def worst_window_rms(ts: pd.DataFrame, column: str, window: float) -> float:
    """The largest RMS of ``column`` over any ``window`` seconds of the mission, the way the
    evaluation takes a segment's RMS: the square of the column linear in time between the
    timeseries points (a trapezoid), integrated exactly; windows start every 0.1 s and at
    every point."""
    ts = ts.sort_values("t", kind="stable")  # ties (segment ends) keep the table's order
    t = ts["t"].to_numpy(float)
    sq = ts[column].to_numpy(float) ** 2
    dt = np.diff(t)
    cum = np.r_[0.0, np.cumsum(0.5 * (sq[1:] + sq[:-1]) * dt)]

    def integral(x: np.ndarray) -> np.ndarray:  # of the square from t[0] to x
        i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)
        h = x - t[i]
        slope = np.where(dt[i] > 0, (sq[i + 1] - sq[i]) / np.where(dt[i] > 0, dt[i], 1.0), 0.0)
        return cum[i] + sq[i] * h + 0.5 * slope * h**2

    starts = np.unique(np.r_[np.arange(t[0], t[-1] - window + 1e-9, 0.1), t])
    starts = starts[starts + window <= t[-1] + 1e-9]
    mean_sq = (integral(starts + window) - integral(starts)) / window
    return float(np.sqrt(mean_sq.max()))


def rega() -> dict[str, Any]:
    """Both vehicles on rega_zurich; the Cora's forward motor against its rating."""
    out: dict[str, Any] = {}
    for file, _ in VEHICLES:
        sc = load_scenario("rega_zurich")
        sc.vehicle.file = file
        out[file] = _run(sc, ["traffic", "dilation", "evaluation"])
    cora = load_vehicle("lift_cruise_cora")
    fwd = powertrain(cora).forward
    assert fwd is not None
    ts = out["lift_cruise_cora"]["timeseries"]
    out["rating"] = fwd.continuous_current
    out["peak_ratio"] = fwd.peak_current / fwd.continuous_current
    out["thrust_design"] = fwd.thrust_design
    out["largest_current"] = float(ts["forward_motor_current"].max())
    out["windows"] = {w: worst_window_rms(ts, "forward_motor_current", w) / fwd.continuous_current
                      for w in WINDOWS}
    sc = load_scenario("rega_zurich")
    sc.traffic.dt = OTHER_DT
    out["other_dt"] = _run(sc, ["traffic", "dilation", "evaluation"])["mission_results"]
    return out


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def rega_markdown(r: dict[str, Any]) -> str:
    lines = ["| vehicle | feasible | first failure | range | energy | final state of charge "
             "| binding limit (margin, segment) | largest throttle |",
             "| --- | --- | --- | ---: | ---: | ---: | --- | --- |"]
    for file, label in VEHICLES:
        m = r[file]["mission_results"].iloc[0]
        sr = r[file]["segment_results"]
        first = f"{m['first_failed_segment']} ({m['reason']})" if not m["feasible"] else "-"
        thr = max(("lift", float(sr["max_lift_throttle"].max())),
                  ("forward", float(sr["max_forward_throttle"].max())), key=lambda x: x[1])
        lines.append(
            f"| {label} | {'yes' if m['feasible'] else 'no'} | {first} "
            f"| {m['range'] / 1000:.1f} km | {m['energy_used'] / KWH:.2f} kWh "
            f"| {_pct(m['final_soc'])} | {m['binding_limit']} ({m['binding_margin']:+.3f}, "
            f"{m['binding_segment']}) | {thr[0]} {thr[1]:.2f} |")
    c = r["lift_cruise_cora"]
    m = c["mission_results"].iloc[0]
    sr, seg = c["segment_results"], c["segments"]
    k = int(sr["margin_forward_motor_continuous"].idxmin())
    s, row = seg.loc[k], sr.loc[k]
    dur = float(seg["t_end"].max() - seg["t_start"].min())
    acc = (s["speed_end"] - s["speed_start"]) / (s["t_end"] - s["t_start"])
    win = ", ".join(f"{w:g} s {v:.3f}" for w, v in r["windows"].items())
    o = r["other_dt"].iloc[0]
    lines += [
        "",
        f"The mission lasts {dur:.0f} s. The Cora's binding limit is its forward (pusher) "
        f"motor's continuous current: over segment {int(s['seq'])} ({s['segment']}, "
        f"t = {s['t_start']:.0f}-{s['t_end']:.0f} s) the helicopter accelerated from "
        f"{s['speed_start']:.1f} to {s['speed_end']:.1f} m/s ({acc:.2f} m/s²) while climbing "
        f"at {s['vs_start'] / FT * 60:.0f} ft/min, and the motor's RMS current over those "
        f"{s['t_end'] - s['t_start']:.0f} s is {1 - row['margin_forward_motor_continuous']:.3f} "
        f"× its continuous rating ({r['rating']:.0f} A, the current at its design point, "
        f"{r['thrust_design']:.0f} N at 110 mph). Its largest current is "
        f"{r['largest_current'] / r['rating']:.3f} × the rating, below the peak limit "
        f"({r['peak_ratio']:g} ×), and its largest throttle "
        f"{row['max_forward_throttle']:.2f}, below 1: only the continuous rating is exceeded. "
        f"Its largest RMS over any window of the mission, as a multiple of the rating: {win}.",
        "",
        f"So the verdict rests on the window: the continuous limit is an RMS over each segment "
        f"(docs/performance.md), and in the observed-profile mode a segment is one resampling "
        f"step, `traffic.dt`. With `traffic.dt = \"{OTHER_DT:g} s\"` the same flight is "
        f"{'feasible' if o['feasible'] else 'infeasible'} for the Cora (binding "
        f"{o['binding_limit']} {o['binding_margin']:+.3f}, energy "
        f"{o['energy_used'] / KWH:.2f} kWh). A motor's continuous rating is a thermal limit "
        f"whose time constant is tens of seconds or more, so read this result as *the Cora "
        f"flies the mission at its pusher's continuous rating*, not as a clear no.",
        "",
        f"The energies are power × time: the Cora draws {m['energy_used'] / dur / 1e3:.0f} kW "
        f"on average, the multicopter "
        f"{r['multicopter_suave']['mission_results']['energy_used'].iloc[0] / dur / 1e3:.0f}"
        f" kW (tests/test_rega_zurich.py checks both against hand estimates).",
    ]
    return "\n".join(lines)


def tutorial() -> dict[str, Any]:
    """The tutorial's computation (docs/tracks.md), on the sample's table."""
    tracks = import_tracks(config=Tracks(sample="ambulances/rega_sg"), dt=5.0)
    cora = load_vehicle("lift_cruise_cora")
    missions = dilate(tracks.trajectories, tracks.flights, "uber_elevate", cora, seed=0,
                      mode="observed")
    result = evaluate(missions.segments, cora)
    sr = result.segment_results
    return {"summary": tracks.summary, "missions": result.mission_results,
            "throttle_over": int((sr["max_forward_throttle"] > 1).sum()),
            "segments": len(sr), "largest_throttle": float(sr["max_forward_throttle"].max())}


def tutorial_markdown(t: dict[str, Any]) -> str:
    m = t["missions"]
    n = len(m)
    first = m.iloc[0]
    verdict = ("can fly" if bool(first["feasible"]) else
               f"cannot fly: the first failure is a `{first['first_failed_segment']}` on "
               f"`{first['reason']}`")
    return (f"It prints {n} mission{'s' if n != 1 else ''} of {first['range'] / 1000:.0f} km "
            f"({t['summary']['stale_positions_removed']} stale positions removed) that the Cora "
            f"{verdict}. The pusher's throttle exceeds 1 in {t['throttle_over']} of its "
            f"{t['segments']} segments (largest {t['largest_throttle']:.2f}).")


def profile_mode() -> dict[str, Any]:
    """rega_zh in the paper's dilation mode, as ``uamsim tracks --sample ambulances/rega_zh``
    then ``uamsim run --from dilation`` fly it (the packaged paper scenario's settings)."""
    sc = load_scenario("paper")
    sc.demand.tracks = Tracks(sample="ambulances/rega_zh")
    sc.demand.model = "tracks"
    r = _run(sc, ["traffic", "dilation", "evaluation"])
    seg, sr = r["segments"], r["segment_results"]
    cruise = seg[seg["segment"] == "cruise"]
    return {"mission": r["mission_results"].iloc[0], "first_cruise_speed":
            float(cruise["speed_start"].iloc[0]),
            "v_stall": float(r["summary"]["dilation"]["stall_speed"]),
            "stalls": int((sr["reason"] == "stall").sum()), "dt": sc.traffic.dt}


def profile_markdown(p: dict[str, Any]) -> str:
    m = p["mission"]
    verdict = "feasible" if bool(m["feasible"]) else "infeasible"
    return (f"In the paper's dilation mode (`uamsim tracks --sample ambulances/rega_zh -o "
            f"runs/zh`, then `uamsim run --from dilation -o runs/zh`: the paper scenario's "
            f"settings, {p['dt']:g} s steps) the same flight is {verdict} for the Cora: the "
            f"accel climb must end at the track's first speed, {p['first_cruise_speed']:.1f} m/s, "
            f"below the Cora's {p['v_stall']:.1f} m/s stall speed, and {p['stalls']} segments "
            f"stall (first failure: {m['first_failed_segment']}, {m['reason']}). Which mode "
            "answers \"could it fly this mission\" depends on whether the mission is the route "
            "(paper) or the flight as flown (observed).")


def blocks() -> dict[str, str]:
    return {"tracks-rega": rega_markdown(rega()),
            "tracks-tutorial": tutorial_markdown(tutorial()),
            "tracks-profile-mode": profile_markdown(profile_mode())}


def block(name: str, text: str) -> str:
    return doc_blocks.block(name, SCRIPT, text)


def current_block(name: str, path: Path = PAGE) -> str | None:
    return doc_blocks.current_block(name, SCRIPT, path)


def write(texts: dict[str, str]) -> None:
    doc_blocks.write_blocks(SCRIPT, {name: (PAGE, texts[name]) for name in BLOCKS})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace the blocks in docs/tracks.md")
    args = ap.parse_args()
    texts = blocks()
    for name in BLOCKS:
        print(block(name, texts[name]), end="\n\n")
    if args.write:
        write(texts)


if __name__ == "__main__":
    main()
