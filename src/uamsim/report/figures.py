"""The report's figures (matplotlib, Agg, no pyplot state): one function per figure.

Each function takes the run's tables (:class:`~uamsim.report.tables.RunTables`) and the display
units and returns a :class:`matplotlib.figure.Figure`; :func:`write_figures` saves every figure
the run's tables allow as PNG and SVG. Figures 1-6 are the paper's (Section IV); the airspace
map, the traffic over time and the infeasibility breakdown are additions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from uamsim.report import stats  # noqa: E402
from uamsim.report.display import (  # noqa: E402
    SEGMENT_CODES,
    DisplayUnits,
    reason_label,
    segment_code,
    segment_label,
)
from uamsim.report.tables import RunTables  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

RC: dict[RcKeyType, Any] = {
    "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "svg.fonttype": "none",
    "axes.spines.top": False, "axes.spines.right": False, "svg.hashsalt": "uamsim",
}
FEASIBLE_COLOR, INFEASIBLE_COLOR, FAIL_SHADE = "#1f77b4", "#d62728", "#d62728"
#: profile lines drawn with at most this many points per mission (statistics use all samples)
PROFILE_POINTS = 600
#: map tracks: samples kept after the lossless thinning (beyond it, flights are decimated)
MAP_POINTS = 200_000


def _figure(w: float = 6.5, h: float = 3.6) -> Figure:
    with matplotlib.rc_context(RC):
        return Figure(figsize=(w, h), layout="constrained")


def _t0(run: RunTables, mission_id: int, t: np.ndarray) -> float:
    if run.segments is not None:
        s = run.segments.loc[run.segments["mission_id"] == mission_id, "t_start"]
        if len(s):
            return float(s.min())
    return float(np.nanmin(t)) if len(t) else 0.0


def _mission_series(run: RunTables, mission_id: int) -> pd.DataFrame:
    if run.timeseries is not None:
        ts = run.timeseries[run.timeseries["mission_id"] == mission_id]
        if not ts.empty:
            return ts.sort_values(["seq", "t"], kind="stable")
    if run.segments is not None:
        return stats.planned_profile(run.segments[run.segments["mission_id"] == mission_id])
    return pd.DataFrame(columns=["seq", "t", "altitude", "airspeed"])


def profile_missions(run: RunTables) -> list[tuple[int, str]]:
    """(mission id, caption) of the missions Figs. 1-2 show: a feasible and an infeasible one."""
    if run.mission_results is not None and len(run.mission_results):
        ok, bad = stats.representative_missions(run.mission_results)
        mr = run.mission_results.set_index("mission_id")
        out = []
        if ok is not None:
            out.append((ok, f"Mission {ok}: feasible"))
        if bad is not None:
            row = mr.loc[bad]
            where = segment_label(row["first_failed_segment"])
            out.append((bad, f"Mission {bad}: infeasible in {where} "
                        f"({reason_label(row['reason'])})"))
        return out
    if run.segments is not None and len(run.segments):
        first = int(run.segments["mission_id"].min())
        return [(first, f"Mission {first}: planned profile (not evaluated)")]
    return []


def _profile_figure(run: RunTables, u: DisplayUnits, column: str, ylabel: str,
                    conv: Callable[[object], np.ndarray]) -> Figure:
    missions = profile_missions(run)
    fig = _figure(6.5, 2.5 * max(len(missions), 1) + 0.4)
    # one time axis for both panels (same range, same ticks), each with its own labels
    axes = fig.subplots(max(len(missions), 1), 1, squeeze=False, sharex=True)[:, 0]
    for ax, (mid, caption) in zip(axes, missions, strict=False):
        ts = _mission_series(run, mid)
        t = ts["t"].to_numpy(dtype=float)
        t0 = _t0(run, mid, t)
        seq = ts["seq"].to_numpy()
        keep = stats.downsample_mask(np.zeros(len(ts), dtype=np.int64), seq, PROFILE_POINTS)
        x, y = (t[keep] - t0) / 60.0, conv(ts[column].to_numpy()[keep])
        ax.plot(x, y, color=FEASIBLE_COLOR, lw=1.4, label=caption, gid=f"profile-{mid}")
        failed = stats.failed_seqs(mid, run.segment_results)
        for q in sorted(failed):  # only the failed segment's stretch of the line is red
            on = seq[keep] == q
            ax.plot(x[on], y[on], color=INFEASIBLE_COLOR, lw=1.8, gid=f"failed-line-{mid}-{q}")
        spans = stats.segment_spans(mid, run.segments, run.timeseries)
        labels: list[tuple[float, str, bool]] = []  # x, code, failed
        band, run_a = 0, 0.0
        for i, sp in enumerate(spans.itertuples()):
            a, b = (sp.t_start - t0) / 60.0, (sp.t_end - t0) / 60.0
            if i == 0 or sp.segment != spans["segment"].iloc[i - 1]:
                band, run_a = band + 1, a  # a new kind: cruise legs are one band, one code
                labels.append(((a + b) / 2, segment_code(sp.segment), False))
            else:  # another leg of the same kind: its code moves to the middle of them all
                labels[-1] = ((run_a + b) / 2, *labels[-1][1:])
            if int(sp.seq) in failed:
                labels[-1] = (*labels[-1][:2], True)
            if int(sp.seq) in failed:
                ax.axvspan(a, b, color=FAIL_SHADE, alpha=0.35, lw=0, gid=f"failed-{mid}-{sp.seq}")
            elif band % 2 == 0:
                ax.axvspan(a, b, color="0.92", lw=0, zorder=0)
        # short segments (hover, transition: ~0.2-0.5 min of a 20 min mission) would print
        # their codes on top of each other: keep consecutive codes >= 2.8 % of the mission apart
        gap = 0.028 * (spans["t_end"].max() - spans["t_start"].min()) / 60.0 if len(spans) else 0
        last = -np.inf
        for xc, code, bad in labels:
            xc = max(xc, last + gap)
            ax.text(xc, 1.0, code, transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=6.5, color=INFEASIBLE_COLOR if bad else "0.3",
                    fontweight="bold" if bad else "normal", rotation=90)
            last = xc
        ax.set_ylabel(ylabel)
        # a long caption goes on two lines, the reason on the second
        title = caption.replace(" (", "\n(", 1) if len(caption) > 64 else caption
        ax.set_title(title, loc="left", pad=16)
    for ax in axes:
        ax.set_xlabel("Time since departure (min)")
        ax.tick_params(labelbottom=True)
    axes[0].set_xlim(left=0)
    axes[0].margins(x=0.01)
    if not missions:
        axes[0].text(0.5, 0.5, "no missions in this run", ha="center", transform=axes[0].transAxes)
    codes = [f"{c} {segment_label(k).lower()}" for k, c in SEGMENT_CODES.items()]
    half = len(SEGMENT_CODES) // 2 + 1
    fig.supxlabel("  ".join(codes[:half]) + "\n" + "  ".join(codes[half:])
                  + ";  red: the segment the vehicle cannot fly", fontsize=6.5, color="0.3")
    return fig


def altitude_profiles(run: RunTables, u: DisplayUnits) -> Figure:
    """Fig. 1: altitude vs time of a feasible and an infeasible mission, failed segments red."""
    return _profile_figure(run, u, "altitude", f"Altitude AGL ({u.altitude})", u.alt)


def airspeed_profiles(run: RunTables, u: DisplayUnits) -> Figure:
    """Fig. 2: airspeed vs time of the same two missions, failed segments red."""
    return _profile_figure(run, u, "airspeed", f"Airspeed ({u.speed})", u.spd)


def _feasible(run: RunTables) -> pd.DataFrame:
    mr = run.table("mission_results")
    return mr[mr["feasible"].astype(bool)].sort_values("mission_id")


def energy_fit(run: RunTables, u: DisplayUnits) -> tuple[float, float] | None:
    """Least-squares line of energy (kWh) vs range (display unit) over feasible missions."""
    f = _feasible(run)
    x, y = u.dist(f["range"]), u.en(f["energy_used"])
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2 or np.ptp(x[ok]) == 0:
        return None
    slope, intercept = np.polyfit(x[ok], y[ok], 1)
    return float(slope), float(intercept)


def energy_vs_range(run: RunTables, u: DisplayUnits) -> Figure:
    """Fig. 3: battery energy consumed vs mission range, feasible missions, with a fitted line."""
    f = _feasible(run)
    fig = _figure(5.0, 3.4)
    ax = fig.subplots()
    x, y = u.dist(f["range"]), u.en(f["energy_used"])
    ax.scatter(x, y, s=14, color=FEASIBLE_COLOR, label=f"feasible missions (n = {len(f)})",
               gid="energy-points")
    fit = energy_fit(run, u)
    if fit is not None:
        xs = np.array([np.nanmin(x), np.nanmax(x)])
        ax.plot(xs, fit[0] * xs + fit[1], color="k", lw=1.2, gid="energy-fit",
                label=f"fit: {fit[0]:.3f} kWh/{u.distance} × range + {fit[1]:.2f} kWh")
    ax.set_xlabel(f"Mission range ({u.distance})")
    ax.set_ylabel("Battery energy consumed (kWh)")
    ax.legend(loc="upper left")
    return fig


def voltage_vs_range(run: RunTables, u: DisplayUnits) -> Figure:
    """Fig. 4: battery voltage at mission end vs mission range, feasible missions."""
    f = _feasible(run)
    fig = _figure(5.0, 3.4)
    ax = fig.subplots()
    ax.scatter(u.dist(f["range"]), f["final_voltage"].to_numpy(float), s=14,
               color=FEASIBLE_COLOR, label=f"feasible missions (n = {len(f)})",
               gid="voltage-points")
    ax.set_xlabel(f"Mission range ({u.distance})")
    ax.set_ylabel("Battery voltage at mission end (V)")
    ax.legend(loc="best")
    return fig


def _segment_axis(ax: Axes, kinds: list[str]) -> np.ndarray:
    x = np.arange(len(kinds))
    ax.set_xticks(x, [segment_label(k) for k in kinds], rotation=35, ha="right")
    return x


def _segment_note(fig: Figure, n: int) -> None:
    """What a per-segment bar is (Figs. 5-6): not a peak, not one sample."""
    fig.suptitle(f"Each bar: the time average over the segment in each of {n} feasible "
                 "missions,\nmean over those missions; error bar ±1 std across them",
                 fontsize=7.5, color="0.3")


def c_rate_per_segment(run: RunTables, u: DisplayUnits) -> Figure:
    """Fig. 5: C-rate per segment, time-averaged per mission, mean ± std over feasible missions."""
    m = stats.segment_means(run.timeseries, run.mission_results, ["c_rate"])
    fig = _figure(5.5, 3.6)
    ax = fig.subplots()
    x = _segment_axis(ax, list(m.index))
    n = int(m["n"].max()) if len(m) else 0
    ax.bar(x, m["c_rate_mean"], yerr=m["c_rate_std"], color=FEASIBLE_COLOR, capsize=3,
           label=f"mean over {n} feasible missions (error bar: ±1 std)", gid="c-rate-bars")
    ax.set_ylabel("Segment-average C-rate (1/h)")
    _segment_note(fig, n)
    return fig


def throttle_per_segment(run: RunTables, u: DisplayUnits) -> Figure:
    """Fig. 6: lift and forward motor throttle per segment, mean ± std over feasible missions."""
    m = stats.segment_means(run.timeseries, run.mission_results,
                            ["lift_throttle", "forward_throttle"])
    fig = _figure(5.5, 3.6)
    ax = fig.subplots()
    x = _segment_axis(ax, list(m.index))
    w = 0.4
    ax.bar(x - w / 2, m["lift_throttle_mean"], w, yerr=m["lift_throttle_std"], capsize=2,
           color="#2ca02c", label="lift motors", gid="lift-bars")
    ax.bar(x + w / 2, m["forward_throttle_mean"], w, yerr=m["forward_throttle_std"], capsize=2,
           color="#ff7f0e", label="forward motor", gid="forward-bars")
    ax.set_ylabel("Segment-average throttle")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    _segment_note(fig, int(m["n"].max()) if len(m) else 0)
    return fig


def los_points(run: RunTables) -> tuple[np.ndarray, np.ndarray]:
    """Where each loss of separation happened: midpoint of the pair at its closest sampled time.

    Nine instants spread over [t_start, t_end] are evaluated with the trajectory invariant.
    """
    los = run.los_events
    if los is None or los.empty or run.trajectories is None:
        return np.zeros(0), np.zeros(0)
    frac = np.linspace(0.0, 1.0, 9)
    t = los["t_start"].to_numpy(float)[:, None] + (
        los["t_end"] - los["t_start"]).to_numpy(float)[:, None] * frac[None, :]
    a = np.repeat(los["flight_a"].to_numpy(), len(frac))
    b = np.repeat(los["flight_b"].to_numpy(), len(frac))
    xa, ya = stats.positions_at(run.trajectories, a, t.ravel())
    xb, yb = stats.positions_at(run.trajectories, b, t.ravel())
    d = np.hypot(xa - xb, ya - yb).reshape(t.shape)
    k = np.argmin(d, axis=1) + np.arange(len(los)) * len(frac)
    return (xa[k] + xb[k]) / 2, (ya[k] + yb[k]) / 2


def _scenario_data(run: RunTables) -> dict:
    """The run's resolved scenario as a dict ({} when absent or unreadable)."""
    import tomllib

    try:
        return tomllib.loads(run.scenario_text) if run.scenario_text else {}
    except tomllib.TOMLDecodeError:
        return {}


def _scenario_airspace(run: RunTables) -> tuple[float, float] | None:
    a = _scenario_data(run).get("airspace", {})
    if _scenario_data(run).get("demand", {}).get("model") == "tracks":
        return None  # observed flights: no simulated box
    if "width" in a:
        return float(a["width"]), float(a.get("height", a["width"]))
    return None


def vertiports(run: RunTables) -> list[dict]:
    return list(_scenario_data(run).get("demand", {}).get("vertiports", []))


def airspace_map(run: RunTables, u: DisplayUnits) -> Figure:
    """The airspace from above: every flight track, losses of separation and vertiports marked."""
    tr = run.table("trajectories").sort_values(["flight_id", "t"], kind="stable")
    fid = tr["flight_id"].to_numpy()
    tr = tr[stats.thin_mask(fid, tr["vx"].to_numpy(float), tr["vy"].to_numpy(float))]
    if len(tr) > MAP_POINTS:  # a lossy cap only for very large runs
        n = tr["flight_id"].nunique()
        tr = tr[stats.downsample_mask(tr["flight_id"].to_numpy(), None, max(2, MAP_POINTS // n))]
    fig = _figure(5.6, 5.2)
    ax = fig.subplots()
    x, y = u.dist(tr["x"]), u.dist(tr["y"])
    fid = tr["flight_id"].to_numpy()
    cut = np.flatnonzero(fid[1:] != fid[:-1]) + 1
    segs = [np.column_stack(p) for p in zip(np.split(x, cut), np.split(y, cut), strict=True)]
    ax.add_collection(LineCollection(segs, colors=FEASIBLE_COLOR, linewidths=0.5, alpha=0.45,
                                     label=f"flight tracks ({len(segs)})", gid="tracks"))
    box = _scenario_airspace(run)
    if box is not None:
        ax.add_patch(Rectangle((0, 0), *u.dist(np.array(box)), fill=False, ec="0.4", lw=0.8,
                               ls="--"))
    lx, ly = los_points(run)
    ax.scatter(u.dist(lx), u.dist(ly), marker="x", s=22, color=INFEASIBLE_COLOR, lw=1.0,
               zorder=3, label=f"losses of separation ({len(lx)})", gid="los-points")
    ports = vertiports(run)
    if ports:
        px = u.dist([p["x"] for p in ports])
        py = u.dist([p["y"] for p in ports])
        ax.scatter(px, py, marker="^", s=36, color="k", zorder=4, label="vertiports",
                   gid="vertiports")
        for p, xx, yy in zip(ports, px, py, strict=True):
            ax.annotate(p["name"], (xx, yy), xytext=(3, 3), textcoords="offset points",
                        fontsize=7)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({u.distance})")
    ax.set_ylabel(f"y ({u.distance})")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, frameon=False)
    return fig


def traffic_over_time(run: RunTables, u: DisplayUnits) -> Figure:
    """Aircraft airborne vs time (departures and removals, :func:`stats.airborne_counts`) and
    losses of separation starting."""
    dt = _scenario_data(run).get("traffic", {}).get("dt")
    t_end = (run.summary.get("traffic") or {}).get("t_end")
    t, n = stats.airborne_counts(run.flights, run.trajectories,
                                 float(dt) if dt is not None else None,
                                 float(t_end) if t_end is not None else None)
    fig = _figure(6.5, 2.8)
    ax = fig.subplots()
    ax.step(t / 3600.0, n, where="post", color=FEASIBLE_COLOR, lw=1.0, label="airborne",
            gid="airborne")
    level = _scenario_data(run).get("traffic", {}).get("level", {})
    if level.get("mode") == "density" and "n_agents" in level:
        ax.axhline(level["n_agents"], color="0.5", lw=0.8, ls=":", gid="n-agents",
                   label=f"n_agents = {level['n_agents']} (kept in the system)")
    ax.set_ylim(bottom=0)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))
    ax.set_xlabel("Simulation time (h)")
    ax.set_ylabel("Aircraft airborne")
    if run.los_events is not None and len(run.los_events):
        ts = np.sort(run.los_events["t_start"].to_numpy(float))
        ax2 = ax.twinx()
        ax2.step(np.concatenate([[t[0] / 3600.0], ts / 3600.0, [t[-1] / 3600.0]]),
                 np.concatenate([[0], np.arange(1, len(ts) + 1), [len(ts)]]), where="post",
                 color=INFEASIBLE_COLOR, lw=1.0, label="losses of separation (cumulative)",
                 gid="los-cumulative")
        ax2.set_ylabel("Losses of separation (cumulative)")
        ax2.set_ylim(bottom=0)
        ax2.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax2.spines["right"].set_visible(True)
    h: list[Artist] = []
    labels: list[str] = []
    for a in fig.axes:
        hh, ll = a.get_legend_handles_labels()
        h, labels = h + hh, labels + ll
    ax.legend(h, labels, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    return fig


def infeasibility_breakdown(run: RunTables, u: DisplayUnits) -> Figure:
    """The paper's Table 2 as bars, and the infeasible missions by failing segment and reason."""
    t2 = stats.table2(run.mission_results)
    fig = _figure(7.4, 3.6)
    a1, a2 = fig.subplots(1, 2, width_ratios=[1, 2.2])
    x = np.arange(2)
    a1.bar(x, [t2["utm_feasible"], t2["vehicle_feasible"]], color=FEASIBLE_COLOR,
           label="feasible", gid="table2-feasible")
    a1.bar(x, [t2["utm_infeasible"], t2["vehicle_infeasible"]],
           bottom=[t2["utm_feasible"], t2["vehicle_feasible"]], color=INFEASIBLE_COLOR,
           label="infeasible", gid="table2-infeasible")
    for c in a1.containers:
        a1.bar_label(c, labels=[f"{int(v)}" if v else "" for v in c.datavalues],
                     label_type="center", color="white", fontsize=8)
    a1.set_xticks(x, ["UTM\nalone", "UTM +\nvehicle"])
    a1.set_ylim(0, max(t2["missions"], 1) * 1.08)  # headroom: the bars do not touch the frame
    for ax in (a1, a2):
        ax.yaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))
    a1.set_ylabel("Missions")
    a1.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    kinds = list(t2["by_segment"])
    reasons = sorted(t2["by_reason"], key=lambda r: -t2["by_reason"][r])
    xs = np.arange(len(kinds))
    bottom = np.zeros(len(kinds))
    colors = matplotlib.colormaps["tab10"]
    for i, r in enumerate(reasons):
        h = np.array([t2["by_segment_reason"][k].get(r, 0) for k in kinds], dtype=float)
        a2.bar(xs, h, bottom=bottom, color=colors(i % 10), label=reason_label(r),
               gid=f"reason-{i}")
        bottom += h
    if kinds:
        # the total above each bar: a segment with a handful of failures next to one with
        # hundreds would otherwise be an invisible sliver
        for i, n in enumerate(bottom):
            a2.text(xs[i], n, f"{int(n)}", ha="center", va="bottom", fontsize=8,
                    gid=f"segment-total-{i}")
        a2.set_ylim(0, bottom.max() * 1.15)
        a2.set_xlim(-0.6, len(kinds) - 0.4)
        a2.set_xticks(xs, [segment_label(k) for k in kinds], rotation=25, ha="right")
        # beside the bars, not over them (a tall bar can stand anywhere)
        a2.legend(title="reason", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7,
                  title_fontsize=7.5, frameon=False)
    else:
        a2.text(0.5, 0.5, f"all {t2['missions']} missions feasible", ha="center",
                transform=a2.transAxes)
        a2.set_xticks([])
    a2.set_ylabel("Infeasible missions")
    a2.set_title("Infeasible: first failing segment and reason", loc="left")
    return fig


@dataclass(frozen=True)
class FigureSpec:
    name: str
    title: str
    func: Callable[[RunTables, DisplayUnits], Figure]
    needs: tuple[str, ...]
    when: Callable[[RunTables], bool] | None = None  # a further condition on the tables


#: every figure, in report order, with the tables it needs
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("fig1_altitude_profiles", "Fig. 1 — Altitude profiles of a feasible and an "
               "infeasible mission", altitude_profiles, ("segments",)),
    FigureSpec("fig2_airspeed_profiles", "Fig. 2 — Airspeed profiles of the same missions",
               airspeed_profiles, ("segments",)),
    FigureSpec("fig3_energy_vs_range", "Fig. 3 — Battery energy consumed vs mission range",
               energy_vs_range, ("mission_results",)),
    FigureSpec("fig4_voltage_vs_range", "Fig. 4 — Battery voltage at mission end vs range",
               voltage_vs_range, ("mission_results",)),
    FigureSpec("fig5_c_rate_per_segment", "Fig. 5 — C-rate per segment: time average over "
               "each segment, mean ± std over the feasible missions",
               c_rate_per_segment, ("timeseries", "mission_results")),
    FigureSpec("fig6_throttle_per_segment", "Fig. 6 — Lift and forward throttle per segment: "
               "time average over each segment, mean ± std over the feasible missions",
               throttle_per_segment, ("timeseries", "mission_results")),
    FigureSpec("airspace_map", "Airspace map: flight tracks and losses of separation",
               airspace_map, ("trajectories",)),
    FigureSpec("traffic_over_time", "Traffic over time", traffic_over_time,
               ("flights", "trajectories")),
    FigureSpec("infeasibility_breakdown", "Feasibility: UTM alone vs with the vehicle; "
               "infeasible missions by segment and reason", infeasibility_breakdown,
               ("mission_results",)),
)


def available(run: RunTables, specs: tuple[FigureSpec, ...] = FIGURES) -> list[FigureSpec]:
    """The figures of ``specs`` this run's tables allow."""
    out = []
    for spec in specs:
        if spec.func in (altitude_profiles, airspeed_profiles):
            if run.has("segments") or run.has("timeseries"):
                out.append(spec)
        elif run.has(*spec.needs) and (spec.when is None or spec.when(run)):
            out.append(spec)
    return out


@dataclass(frozen=True)
class WrittenFigure:
    spec: FigureSpec
    png: Path
    svg: Path


def save(fig: Figure, out_dir: Path, name: str, dpi: int = 150) -> tuple[Path, Path]:
    """Write ``fig`` as ``name.png`` and ``name.svg`` in ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    png, svg = out_dir / f"{name}.png", out_dir / f"{name}.svg"
    with matplotlib.rc_context(RC):
        fig.savefig(png, dpi=dpi, pil_kwargs={"compress_level": 3})  # level 6: 2x slower
        fig.set_layout_engine("none")  # keep the layout just computed: the SVG reuses it
        fig.savefig(svg, metadata={"Date": None})
    return png, svg


def write_figures(run: RunTables, u: DisplayUnits, out_dir: Path, dpi: int = 150,
                  specs: tuple[FigureSpec, ...] = FIGURES) -> list[WrittenFigure]:
    """Draw and save every figure of ``specs`` the run allows; returns what was written."""
    out = []
    for spec in available(run, specs):
        fig = spec.func(run, u)
        png, svg = save(fig, out_dir, spec.name, dpi)
        out.append(WrittenFigure(spec, png, svg))
    return out
