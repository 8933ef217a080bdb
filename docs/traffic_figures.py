"""The figures of docs/traffic.md, from the packaged paper scenario (traffic stage only):

- ``traffic-paper``: the paper run with the original's ramp-up (default) and the schedule rule;
- ``traffic-chatter``: the MVP chattering encounter at dt = 1 s (seed 6, schedule ramp-up): the
  pair, how long it stays in loss of separation, its distances and times to CPA, its heading
  reversals; and the same run under the vehicle's envelope (``traffic.envelope = "vehicle"``);
- ``traffic-seeds``: ten seeds (0-9) of the paper settings at dt = 10 s and 1 s, with the
  envelope off and on: mean length ratio, LoS episodes, heading reversals per flight hour.

    python docs/traffic_figures.py            # print the blocks
    python docs/traffic_figures.py --write    # put them into docs/traffic.md

tests/test_docs_traffic.py regenerates them and fails when the page disagrees. No number of
these blocks is typed by hand.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import doc_blocks  # noqa: E402
from doc_blocks import ROOT, Run, Runs  # noqa: E402

from uamsim.compare import parse_vary  # noqa: E402
from uamsim.io import read_table  # noqa: E402
from uamsim.scenario import load_scenario  # noqa: E402

SCRIPT = "traffic_figures.py"
PAGE = ROOT / "docs" / "traffic.md"
PAPER, CHATTER, SEEDS = "traffic-paper", "traffic-chatter", "traffic-seeds"
STAGES = ["traffic"]
CHATTER_SEED = 6
TEN_SEEDS = tuple(range(10))
#: a flight with more reversals than this chatters (the others have a handful at most)
CHATTERING = 100
#: the pair-alone replay starts this long before the episode (where the replay through the
#: original's code started, docs/traffic.md) and runs this long
REPLAY_LEAD, REPLAY_STEPS = 7.0, 700


def _s(x: float) -> str:
    return f"{x:.0f} s"


def paper_block(done: Runs) -> str:
    sc = load_scenario("paper")
    _, runs = done.compare(sc, parse_vary(["traffic.level.ramp=original,schedule"]),
                           [sc.seed], STAGES)
    t = [r.summary["traffic"] for r in runs]

    def row(label: str, cells: Sequence[str]) -> str:
        return f"| {label} | " + " | ".join(cells) + " |"

    lines = [f"`uamsim traffic` on the packaged `paper` scenario (seed {sc.seed}), and with "
             "`traffic.level.ramp = \"schedule\"`:", "",
             "| | original ramp-up (default) | schedule ramp-up |", "| --- | --- | --- |",
             row("t_density / t0 / end of run",
                 [f"{_s(m['t_density'])} / {_s(m['t0'])} / {_s(m['t_end'])}" for m in t]),
             row("flights created / finished",
                 [f"{m['flights_created']} / {m['finished']}" for m in t]),
             row("valid: finished / airborne at end / waiting at end",
                 [f"{m['valid_finished']} / {m['airborne_at_end']} / {m['grounded_at_end']}"
                  for m in t]),
             row("flight hours: all valid / valid finished",
                 [f"{m['flight_hours']:.2f} h / {m['flight_hours_finished']:.2f} h" for m in t]),
             row("LoS, NMAC", [f"{m['los_count']}, {m['nmac_count']}" for m in t]),
             row("throughput", [f"{m['throughput_per_min']:.3f} per min" for m in t]),
             row("time efficiency, length ratio",
                 [f"{m['time_efficiency']:.5f}, {m['length_ratio']:.5f}" for m in t]),
             row("mean ground delay", [f"{m['ground_delay_mean']:.1f} s" for m in t]),
             row("heading reversals", [str(m["heading_reversals"]) for m in t])]
    return "\n".join(lines)


def _pair_track(run: Run, a: int, b: int, t0: float, t1: float) -> pd.DataFrame:
    """The pair at the step times of [t0, t1]: its distance, and the time to CPA each
    ownship's MVP sees (its desired velocity, at v_max towards its destination, against the
    velocity the intruder flew into that step), both ownships' values in one column."""
    tr = read_table(run.path / "trajectories.parquet")
    fl = read_table(run.path / "flights.parquet").set_index("flight_id")
    v_max = float(run.scenario.traffic.v_max)
    own = {}
    for f in (a, b):
        g = tr[tr["flight_id"] == f].sort_values("t").set_index("t")
        g["vx_in"], g["vy_in"] = g["vx"].shift(1), g["vy"].shift(1)  # flown into t
        own[f] = g
    both = own[a].merge(own[b], left_index=True, right_index=True, suffixes=("_a", "_b"))
    both = both[(both.index >= t0) & (both.index <= t1)]
    out = {"d": np.hypot(both["x_b"] - both["x_a"], both["y_b"] - both["y_a"])}
    for me, you in (("a", "b"), ("b", "a")):
        goal = fl.loc[a if me == "a" else b, ["destination_x", "destination_y"]]
        gx = float(goal.iloc[0]) - both[f"x_{me}"]
        gy = float(goal.iloc[1]) - both[f"y_{me}"]
        norm = np.hypot(gx, gy)
        dpx, dpy = both[f"x_{you}"] - both[f"x_{me}"], both[f"y_{you}"] - both[f"y_{me}"]
        dvx = both[f"vx_in_{you}"] - v_max * gx / norm
        dvy = both[f"vy_in_{you}"] - v_max * gy / norm
        out[f"t_cpa_{me}"] = -(dpx * dvx + dpy * dvy) / (dvx ** 2 + dvy ** 2)
    return pd.DataFrame(out, index=both.index)


def _longest_episode(run: Run) -> pd.Series:
    los = read_table(run.path / "los_events.parquet")
    los = los.assign(duration=los["t_end"] - los["t_start"])
    return los.sort_values("duration", ascending=False).iloc[0]


def pair_alone(run: Run, a: int, b: int, t_start: float) -> dict[str, float]:
    """uamsim's MVP, speed clamp and move on the pair alone, from its recorded state at the
    step time REPLAY_LEAD before ``t_start`` (positions, the velocities flown into that step,
    destinations), REPLAY_STEPS steps of the run's dt: the reversals of each flight, the step
    times in loss of separation, and the reversals in the last 100 steps (still cycling?)."""
    from uamsim.traffic.avoidance import clamp_speed, mvp

    tr = run.scenario.traffic
    dt = float(tr.dt)
    t0 = np.floor(t_start) - REPLAY_LEAD
    rec = read_table(run.path / "trajectories.parquet")
    fl = read_table(run.path / "flights.parquet").set_index("flight_id")
    now = rec[rec["flight_id"].isin([a, b]) & (rec["t"] == t0)].set_index("flight_id")
    before = rec[rec["flight_id"].isin([a, b]) & (rec["t"] == t0 - dt)].set_index("flight_id")
    p = now.loc[[a, b], ["x", "y"]].to_numpy(float)
    v = before.loc[[a, b], ["vx", "vy"]].to_numpy(float)
    dest = fl.loc[[a, b], ["destination_x", "destination_y"]].to_numpy(float)
    own, intr = np.array([0, 1]), np.array([1, 0])
    reversals = np.zeros((REPLAY_STEPS, 2), dtype=bool)
    in_los = 0
    steps = 0
    for k in range(REPLAY_STEPS):
        to_goal = dest - p
        d = np.hypot(to_goal[:, 0], to_goal[:, 1])
        if (d < float(tr.goal_tolerance)).any():
            break
        steps = k + 1
        vd = to_goal * (np.minimum(float(tr.v_max), d / dt) / d)[:, None]
        v_new = mvp(p, v, vd, own, intr, float(tr.min_separation), float(tr.sensing_radius),
                    tr.mvp)
        v_new = clamp_speed(v_new, vd, float(tr.v_min), float(tr.v_max))
        reversals[k] = (v_new * v).sum(axis=1) < 0
        p, v = p + v_new * dt, v_new
        in_los += int(np.hypot(*(p[0] - p[1])) < float(tr.min_separation))
    flown = reversals[:steps]
    return {"t0": t0, "steps": steps, "rev_a": int(flown[:, 0].sum()),
            "rev_b": int(flown[:, 1].sum()), "los_steps": in_los,
            "last": int(flown[-100:].sum())}


def chatter_block(done: Runs) -> str:
    sc = load_scenario("paper")
    varies = parse_vary(['traffic.dt="1 s"', "traffic.level.ramp=schedule",
                         "traffic.envelope=none,vehicle"])
    _, (free, env) = done.compare(sc, varies, [CHATTER_SEED], STAGES)
    v_max = float(free.scenario.traffic.v_max)
    ep = _longest_episode(free)
    a, b = int(ep["flight_a"]), int(ep["flight_b"])
    track = _pair_track(free, a, b, float(ep["t_start"]), float(ep["t_end"]))
    fl = read_table(free.path / "flights.parquet").set_index("flight_id")
    tc = pd.concat([track["t_cpa_a"], track["t_cpa_b"]]).dropna()
    flown = fl["arrival"] - fl["actual_departure"]
    slow = max((a, b), key=lambda f: flown[f] / fl.loc[f, "ideal_length"])
    tf, te = free.summary["traffic"], env.summary["traffic"]
    ep_env = _longest_episode(env)
    rep = pair_alone(free, a, b, float(ep["t_start"]))
    return "\n".join([
        f"Seed {CHATTER_SEED}, `traffic.dt = \"1 s\"`, `traffic.level.ramp = \"schedule\"`, "
        "`traffic.envelope = \"none\"`:", "",
        f"- longest loss of separation: flights {a} and {b}, from {ep['t_start']:.0f} s for "
        f"{ep['t_end'] - ep['t_start']:.0f} s, closest {ep['min_separation']:.1f} m; over it "
        f"the two stay {track['d'].min():.0f}-{track['d'].max():.0f} m apart at the step "
        f"times, and the time to CPA each one's MVP sees (its desired velocity against the "
        f"other's) is {tc.quantile(0.1):.1f}-{tc.quantile(0.9):.1f} s (10th-90th percentile; "
        f"R = {float(free.scenario.traffic.min_separation):.0f} m);",
        f"- heading reversals: flight {a} {int(fl.loc[a, 'heading_reversals'])}, flight {b} "
        f"{int(fl.loc[b, 'heading_reversals'])}; the run's valid flights "
        f"{tf['heading_reversals']} ({tf['heading_reversals_per_flight_hour']:.1f} per flight "
        f"hour), {tf['los_count']} LoS episodes;",
        f"- flight {slow} flies {flown[slow]:.0f} s for a trip of "
        f"{fl.loc[slow, 'ideal_length']:.0f} m, {fl.loc[slow, 'ideal_length'] / v_max:.0f} s "
        "at v_max.", "",
        f"The pair alone (`pair_alone` of docs/traffic_figures.py: uamsim's `mvp`, "
        f"`clamp_speed` and move, stepped from the recorded state at {rep['t0']:.0f} s for "
        f"{REPLAY_STEPS} steps of {float(free.scenario.traffic.dt):g} s): {rep['steps']} steps "
        f"flown, {rep['rev_a']} and {rep['rev_b']} reversals, in loss of separation at "
        f"{rep['los_steps']} step times, {rep['last']} reversals in the last 100 steps.", "",
        "The same run with `traffic.envelope = \"vehicle\"`: "
        f"{te['heading_reversals']} heading reversals, {te['los_count']} LoS episodes "
        f"({te['nmac_count']} NMAC), the longest flights {int(ep_env['flight_a'])} and "
        f"{int(ep_env['flight_b'])} for {ep_env['t_end'] - ep_env['t_start']:.0f} s, closest "
        f"{ep_env['min_separation']:.1f} m."])


def _chatters(run: Run) -> bool:
    """Has a valid flight of the run more than CHATTERING heading reversals?"""
    fl = read_table(run.path / "flights.parquet")
    return bool((fl.loc[fl["valid"], "heading_reversals"] > CHATTERING).any())


def seeds_block(done: Runs, seeds: Sequence[int] = TEN_SEEDS) -> str:
    sc = load_scenario("paper")
    cases = [("10 s", "none"), ("10 s", "vehicle"), ("1 s", "none"), ("1 s", "vehicle")]
    lines = [f"Seeds {seeds[0]}-{seeds[-1]} of the paper settings (the original's ramp-up); "
             "mean over the seeds, the per-seed values in brackets:", "",
             "| dt | envelope | mean length ratio | LoS episodes per run | heading reversals "
             "per flight hour (valid flights, pooled) | heading reversals per run |",
             "| --- | --- | --- | --- | --- | --- |"]
    chattering: dict[tuple[str, str], list[int]] = {}
    for dt, envelope in cases:
        _, runs = done.compare(sc, parse_vary([f'traffic.dt="{dt}"',
                                               f"traffic.envelope={envelope}"]),
                               list(seeds), STAGES)
        t = [r.summary["traffic"] for r in runs]
        los = [m["los_count"] for m in t]
        rev = [m["heading_reversals"] for m in t]
        hours = sum(m["flight_hours"] for m in t)
        chattering[(dt, envelope)] = [r.seed for r in runs if _chatters(r)]
        lines.append(
            f"| {dt} | {envelope} | {np.mean([m['length_ratio'] for m in t]):.4f} | "
            f"{np.mean(los):.1f} ({', '.join(map(str, los))}) | {sum(rev) / hours:.2f} | "
            f"{np.mean(rev):.1f} ({', '.join(map(str, rev))}) |")
    lines.append("")
    for (dt, envelope), hit in chattering.items():
        lines.append(f"- dt {dt}, envelope {envelope}: seeds with a valid flight of more than "
                     f"{CHATTERING} reversals: {', '.join(map(str, hit)) or 'none'}.")
    return "\n".join(lines)


def blocks(names: Sequence[str] = (PAPER, CHATTER, SEEDS)) -> dict[str, str]:
    makers = {PAPER: paper_block, CHATTER: chatter_block, SEEDS: seeds_block}
    with Runs() as done:
        return {n: makers[n](done) for n in names}


def main() -> None:
    doc_blocks.main(__doc__, SCRIPT, PAGE, blocks)


if __name__ == "__main__":
    main()
