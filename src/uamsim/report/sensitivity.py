"""The report's sensitivity part: a tornado chart of feasible missions per input and the table
of flipped verdicts, drawn from RUN_DIR/sensitivity.parquet (``uamsim sensitivity``).

Tornado: one row per input, largest swing on top; from the baseline's feasible-mission count a
bar to the count with the input moved by -step and one to the count at +step. A bar's length
is the net change; the flips (verdicts changed mission by mission, both ways) are in the table.
"""

from __future__ import annotations

import html

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from uamsim.report.display import DisplayUnits
from uamsim.report.figures import FigureSpec, _figure
from uamsim.report.tables import RunTables

MINUS_COLOR, PLUS_COLOR = "#1f77b4", "#ff7f0e"
COLUMNS = ["input", "label", "path", "missions", "baseline", "minus", "plus", "swing",
           "flips_minus", "flips_plus", "energy_minus", "energy_plus"]


def tornado_rows(table: pd.DataFrame) -> pd.DataFrame:
    """One row per input: feasible missions at -step (``minus``) and +step (``plus``, NaN if
    that side was skipped), the baseline's count, the swing (largest |change|), the flips per
    side; sorted by swing, then by flips, largest first (ties keep the table's order)."""
    base = table.loc[table["direction"] == 0, "feasible"]
    n0 = int(base.iloc[0]) if len(base) else 0
    out = []
    for name, g in table[table["direction"] != 0].groupby("input", sort=False):
        side = {int(r["direction"]): r for _, r in g.iterrows()}

        def get(d: int, col: str, side: dict = side) -> float:
            return float(side[d][col]) if d in side else np.nan

        flips = {d: get(d, "to_feasible") + get(d, "to_infeasible") for d in (-1, 1)}
        out.append({"input": name, "label": g["label"].iloc[0], "path": g["path"].iloc[0],
                    "missions": ", ".join(dict.fromkeys(g["missions"].astype(str))),
                    "baseline": n0, "minus": get(-1, "feasible"), "plus": get(1, "feasible"),
                    "swing": max(abs(float(r["feasible"]) - n0) for r in side.values()),
                    "flips_minus": flips[-1], "flips_plus": flips[1],
                    "energy_minus": get(-1, "energy_change"),
                    "energy_plus": get(1, "energy_change")})
    df = pd.DataFrame(out, columns=COLUMNS)
    total = df[["flips_minus", "flips_plus"]].fillna(0).sum(axis=1)
    order = np.lexsort((np.arange(len(df)), -total.to_numpy(), -df["swing"].to_numpy(float)))
    return df.iloc[order].reset_index(drop=True)


def step_of(table: pd.DataFrame) -> float:
    moved = table.loc[table["direction"] != 0, "step"]
    return float(moved.max()) if len(moved) else 0.0


def tornado(run: RunTables, u: DisplayUnits) -> Figure:
    """Tornado chart: feasible missions with each input moved by -/+ step, one at a time."""
    table = run.table("sensitivity")
    rows = tornado_rows(table)
    step = step_of(table)
    n_missions = int(table["n_missions"].iloc[0])
    fig = _figure(6.5, 1.2 + 0.28 * max(len(rows), 1))
    ax = fig.subplots()
    y = np.arange(len(rows))[::-1]  # largest swing on top
    n0 = rows["baseline"].iloc[0] if len(rows) else int(table["feasible"].iloc[0])
    for col, color, sign in (("minus", MINUS_COLOR, "-"), ("plus", PLUS_COLOR, "+")):
        v = rows[col].to_numpy(float)
        ok = np.isfinite(v)
        ax.barh(y[ok], v[ok] - n0, left=n0, height=0.7 if col == "minus" else 0.4,
                color=color, label=f"input {sign}{step:.0%}", gid=f"tornado-{col}")
        for yy, vv in zip(y[ok], v[ok], strict=True):
            if vv == n0:
                continue
            inside = vv < n0 and vv < 0.08 * n_missions  # no room left of the bar's end
            ax.text(vv, yy, f" {int(vv)} ", va="center", fontsize=7,
                    ha="left" if vv > n0 or inside else "right",
                    color="white" if inside else "black")
    ax.axvline(n0, color="black", lw=0.8, gid="tornado-baseline")
    ax.set_yticks(y, rows["label"].tolist())
    ax.set_xlim(0, n_missions * 1.04 if n_missions else 1)
    ax.set_xlabel(f"Feasible missions of {n_missions} (baseline {n0}: vertical line)")
    # a figure title: the axes are narrow beside long input labels
    name = str(table["vehicle"].iloc[0] or "") if "vehicle" in table else ""
    fig.suptitle(f"{name + ': e' if name else 'E'}ach input moved by -/+{step:.0%}, one at a "
                 "time", fontsize="medium")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    return fig


FIGURE = FigureSpec("sensitivity_tornado", "Sensitivity (uamsim sensitivity): feasible missions "
                    "with each vehicle input moved by -/+ step", tornado, ("sensitivity",))


def _pct(v: float) -> str:
    return "" if not np.isfinite(v) else f"{v:+.1%}"


def _side(feasible: float, flips: float) -> str:
    if not np.isfinite(feasible):
        return "skipped"
    return f"{int(feasible)} ({int(flips)} flipped)"


def vehicle_words(run: RunTables) -> str:
    """Which vehicle the study moved (HTML): its name and file, and whether it is the one the
    run's evaluation flew ("" for a table written before the vehicle was recorded)."""
    table = run.table("sensitivity")
    name, file, ident = (str(table[c].iloc[0] or "") if c in table else ""
                         for c in ("vehicle", "vehicle_file", "vehicle_hash"))
    if not name:
        return ""
    flown = (run.summary.get("evaluation") or {}) if isinstance(run.summary, dict) else {}
    other = ""
    if flown.get("vehicle_hash") and flown["vehicle_hash"] != ident:
        other = (f" <strong>This is not the vehicle the run's evaluation flew</strong> "
                 f"({html.escape(str(flown.get('vehicle', '')))}, "
                 f"<code>{html.escape(str(flown.get('vehicle_file', '')))}</code>): its "
                 "baseline differs from the run's verdicts.")
    return (f"Vehicle: {html.escape(name)} (<code>{html.escape(file)}</code>).{other} ")


def sensitivity_section(run: RunTables) -> str | None:
    """The HTML table of the sensitivity run (None if the run has none)."""
    table = run.sensitivity
    if table is None or table.empty:
        return None
    rows = tornado_rows(table)
    step = step_of(table)
    base = table[table["direction"] == 0].iloc[0]
    head = ("<tr><th>input</th><th>vehicle-file path</th>"
            f"<th class='num'>-{step:.0%}: feasible</th><th class='num'>+{step:.0%}: "
            "feasible</th><th class='num'>energy change -/+</th></tr>")
    body = []
    for r in rows.itertuples():
        label = html.escape(str(r.label)) + (" (re-dilated)" if "re-dilated" in r.missions
                                             else "")
        body.append(f"<tr><td>{label}</td><td><code>{html.escape(str(r.path))}</code></td>"
                    f"<td class='num'>{_side(r.minus, r.flips_minus)}</td>"
                    f"<td class='num'>{_side(r.plus, r.flips_plus)}</td>"
                    f"<td class='num'>{_pct(r.energy_minus)} / {_pct(r.energy_plus)}</td></tr>")
    return (f"<p>{vehicle_words(run)}Baseline: {int(base['feasible'])} of "
            f"{int(base['n_missions'])} missions feasible. Each vehicle input moved by "
            f"-{step:.0%} and +{step:.0%}, one at a time "
            "(<code>uamsim sensitivity</code>); flipped: missions whose verdict changed "
            "either way; re-dilated: the variant's stall speed differs, so its missions were "
            "dilated again at its own speeds. Energy: over the missions feasible in both. See "
            "the tornado chart in the figures.</p>"
            f"<table id='sensitivity'><thead>{head}</thead><tbody>{''.join(body)}</tbody></table>")
