"""The self-contained HTML report (RUN_DIR/report/index.html).

One file that works offline from disk: inline CSS and JS, figures embedded as base64 SVG,
the run's numbers as inline JSON. The mission explorer draws each mission's profiles
(altitude, airspeed, throttle, voltage, C-rate) with canvas from downsampled timeseries.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np
import pandas as pd

from uamsim.report import labels, stats
from uamsim.report.comparison import comparison_section
from uamsim.report.display import (
    SEGMENT_CODES,
    DisplayUnits,
    reason_label,
    segment_code,
    segment_label,
)
from uamsim.report.figures import WrittenFigure, energy_fit
from uamsim.report.page import asset, esc, kv_table, page
from uamsim.report.sensitivity import sensitivity_section
from uamsim.report.tables import RunTables
from uamsim.report.vertiports import vertiport_section

#: timeseries points per mission embedded for the profile plots (statistics use all samples)
PROFILE_POINTS = 240
#: cap on embedded profile samples over all missions (7 series each; keeps the page < ~20 MB)
PROFILE_BUDGET = 300_000


def clean(values: object, digits: int) -> list:
    """Rounded floats as a JSON-ready list, NaN/inf as None."""
    r = np.round(np.asarray(values, dtype=float), digits)
    obj = r.astype(object)
    obj[~np.isfinite(r)] = None
    return obj.tolist()


def summary_section(run: RunTables, u: DisplayUnits) -> str:
    """Every section of summary.json (stage metrics, timings) as tables of labelled values."""
    s = run.summary
    if not s:
        return "<p>No summary.json in this run directory.</p>"
    parts, top = [], []
    for key, value in s.items():
        if key == "report":  # the previous report's own summary: superseded by this page
            continue
        if isinstance(value, dict):
            hidden = labels.HIDDEN.get(key, set()) | ({"report"} if key == "timings" else set())
            rows = [(labels.label(key, k), labels.text(key, k, v, u) or v)
                    for k, v in value.items()
                    if not isinstance(v, dict | list) and k not in hidden]
            if rows:
                title = labels.TITLES.get(key, key.replace("_", " ").capitalize())
                parts.append(f"<div><h3>{esc(title)}</h3>"
                             f"{kv_table(rows, 'summary-' + esc(key))}</div>")
        elif not isinstance(value, list):
            top.append((key.replace("_", " "), value))
    head = kv_table(top) if top else ""
    return head + "<div class='grid'>" + "".join(parts) + "</div>"


def table2_section(run: RunTables, u: DisplayUnits) -> str:
    """The paper's Table 2 and the energy / C-rate extremes."""
    if run.mission_results is None:
        return "<p>No evaluation results in this run (the evaluation stage has not run).</p>"
    t2 = stats.table2(run.mission_results)
    by_seg = ", ".join(f"{n} in {segment_label(k).lower()}" for k, n in t2["by_segment"].items())
    rows = (f"<tr><td>UTM simulator alone</td><td class='num'>{t2['utm_feasible']}</td>"
            f"<td class='num'>{t2['utm_infeasible']}</td></tr>"
            f"<tr><td>With the vehicle model</td><td class='num'>{t2['vehicle_feasible']}</td>"
            f"<td class='num'>{t2['vehicle_infeasible']}"
            + (f" ({esc(by_seg)})" if by_seg else "") + "</td></tr>")
    out = ["<table id='table2'><thead><tr><th>Simulation framework</th>"
           "<th class='num'>Feasible missions</th><th class='num'>Infeasible missions</th>"
           f"</tr></thead><tbody>{rows}</tbody></table>"]
    if t2["by_segment_reason"]:
        reasons = sorted(t2["by_reason"], key=lambda r: -t2["by_reason"][r])
        head = "".join(f"<th class='num'>{esc(reason_label(r))}</th>" for r in reasons)
        body = "".join(
            f"<tr><td>{esc(segment_label(k))}</td>"
            + "".join(f"<td class='num'>{t2['by_segment_reason'][k].get(r, 0)}</td>"
                      for r in reasons)
            + f"<td class='num'>{t2['by_segment'][k]}</td></tr>"
            for k in t2["by_segment"])
        out.append("<h3>Infeasible missions by failing segment and reason</h3>"
                   f"<table id='breakdown'><thead><tr><th>Failing segment</th>{head}"
                   f"<th class='num'>total</th></tr></thead><tbody>{body}</tbody></table>")
    out.append("<h3>Extremes</h3>" + kv_table(extremes(run, u)))
    return "".join(out)


def extremes(run: RunTables, u: DisplayUnits) -> list[tuple[str, object]]:
    """Energy, voltage and C-rate extremes over the feasible missions (as the terminal's run
    summary states them: an infeasible mission's numbers are those of a flight it cannot fly)."""
    mr = run.table("mission_results")
    rows: list[tuple[str, object]] = []
    feas = mr[mr["feasible"].astype(bool)]
    if not len(feas):
        return [("feasible missions", "none: no extremes to show")]
    e = u.en(feas["energy_used"])
    ids = feas["mission_id"].to_numpy()
    i_max, i_min = int(np.nanargmax(e)), int(np.nanargmin(e))
    v = feas["final_voltage"].to_numpy(float)
    i_v = int(np.nanargmin(v))
    rows += [("most energy, feasible missions (kWh)", f"{e[i_max]:.2f} (mission {ids[i_max]})"),
             ("least energy, feasible missions (kWh)", f"{e[i_min]:.2f} (mission {ids[i_min]})"),
             ("lowest end voltage, feasible missions (V)", f"{v[i_v]:.1f} (mission {ids[i_v]})")]
    fit = energy_fit(run, u)
    if fit is not None:
        rows.append((f"energy per {u.distance} of range, fit over the feasible missions "
                     f"(kWh/{u.distance})", f"{fit[0]:.4f}"))
    sr = run.segment_results
    if sr is not None and len(sr):
        fs = sr[sr["mission_id"].isin(ids)]
        for label, column, pick, digits in (
                ("highest C-rate, feasible missions (1/h)", "max_c_rate", np.nanargmax, 2),
                ("lowest voltage in flight, feasible missions (V)", "min_voltage", np.nanargmin,
                 1)):
            values = fs[column].to_numpy(float)
            if np.isfinite(values).any():
                r = fs.iloc[int(pick(values))]
                rows.append((label, f"{r[column]:.{digits}f} (mission {r['mission_id']}, "
                             f"{segment_label(r['segment']).lower()})"))
    return rows


def figures_section(written: list[WrittenFigure]) -> str:
    if not written:
        return "<p>No figures: the run lacks the tables they need.</p>"
    items = []
    for w in written:
        b64 = base64.b64encode(w.svg.read_bytes()).decode("ascii")
        items.append(
            f"<figure id='{esc(w.spec.name)}'><img alt='{esc(w.spec.title)}' "
            f"src='data:image/svg+xml;base64,{b64}'><figcaption>{esc(w.spec.title)} "
            f"(files: {esc(w.png.name)}, {esc(w.svg.name)})</figcaption></figure>")
    return "<div class='grid'>" + "".join(items) + "</div>"


def mission_table(run: RunTables, u: DisplayUnits) -> dict[str, Any]:
    """Columns and rows of the sortable per-mission table."""
    cols = [{"label": "mission", "kind": "num"},
            {"label": f"range ({u.distance})", "kind": "num", "digits": 2},
            {"label": "energy (kWh)", "kind": "num", "digits": 2},
            {"label": "feasible", "kind": "bool"},
            {"label": "failing segment", "kind": "str"},
            {"label": "reason", "kind": "str"},
            {"label": "end voltage (V)", "kind": "num", "digits": 1},
            {"label": "end SoC (%)", "kind": "num", "digits": 1}]
    mr = run.mission_results
    if mr is not None:
        mr = mr.sort_values("mission_id")
        seg = [segment_label(s) if s else "" for s in mr["first_failed_segment"].fillna("")]
        data = [mr["mission_id"].astype(int).tolist(), clean(u.dist(mr["range"]), 3),
                clean(u.en(mr["energy_used"]), 3), mr["feasible"].astype(bool).tolist(), seg,
                [reason_label(r) for r in mr["reason"].fillna("")],
                clean(mr["final_voltage"], 2),
                clean(100 * mr["final_soc"].to_numpy(float), 2)]
    elif run.segments is not None:
        g = run.segments.groupby("mission_id")["distance"].sum().sort_index()
        n = len(g)
        data = [g.index.astype(int).tolist(), clean(u.dist(g.to_numpy()), 3), [None] * n,
                [None] * n, [""] * n, ["not evaluated"] * n, [None] * n, [None] * n]
    else:
        return {"columns": cols, "rows": []}
    return {"columns": cols, "rows": [list(r) for r in zip(*data, strict=True)]}


def profile_data(run: RunTables, u: DisplayUnits, points: int = PROFILE_POINTS) -> dict[str, Any]:
    """Per mission: downsampled profile series in display units and the segment spans."""
    if run.timeseries is not None:
        ts = run.timeseries.sort_values(["mission_id", "seq", "t"], kind="stable")
        evaluated = True
    elif run.segments is not None:
        ts = stats.planned_profile(run.segments)
        evaluated = False
    else:
        return {}
    if ts.empty:
        return {}
    mid = ts["mission_id"].to_numpy()
    n = len(np.unique(mid))
    if n * points <= PROFILE_BUDGET:
        ts = ts[stats.downsample_mask(mid, ts["seq"].to_numpy(), points)]
    else:  # many missions: fewer points each, segment boundaries not forced (spans are separate)
        ts = ts[stats.downsample_mask(mid, None, max(8, PROFILE_BUDGET // n))]
    mid = ts["mission_id"].to_numpy()
    if run.segments is not None:
        t0s = run.segments.groupby("mission_id")["t_start"].min()
    else:
        t0s = ts.groupby("mission_id")["t"].min()
    t_rel = ts["t"].to_numpy(float) - t0s.reindex(mid).to_numpy(float)
    cols = {"t": clean(t_rel, 1), "alt": clean(u.alt(ts["altitude"]), 1),
            "v": clean(u.spd(ts["airspeed"]), 2)}
    if evaluated:
        cols |= {"lt": clean(ts["lift_throttle"], 3), "ft": clean(ts["forward_throttle"], 3),
                 "volt": clean(ts["voltage"], 2), "c": clean(ts["c_rate"], 3)}
    cut = np.flatnonzero(mid[1:] != mid[:-1]) + 1
    bounds = np.concatenate([[0], cut, [len(mid)]])
    spans = _spans(run, t0s)
    status = _status(run)
    out: dict[str, Any] = {}
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        m = int(mid[a])
        prof: dict[str, list | str] = {k: v[a:b] for k, v in cols.items()}
        prof["spans"] = spans.get(m, [])
        prof["title"] = f"Mission {m}: {status.get(m, 'planned profile (not evaluated)')}"
        out[str(m)] = prof
    return out


def _spans(run: RunTables, t0s: pd.Series) -> dict[int, list]:
    if run.segments is not None:
        s = run.segments.sort_values(["mission_id", "seq"])
    elif run.timeseries is not None:
        s = run.timeseries.groupby(["mission_id", "seq"], as_index=False).agg(
            segment=("segment", "first"), t_start=("t", "min"), t_end=("t", "max"))
    else:
        return {}
    failed = set()
    if run.segment_results is not None:
        sr = run.segment_results[~run.segment_results["feasible"].astype(bool)]
        failed = set(zip(sr["mission_id"].astype(int), sr["seq"].astype(int), strict=True))
    t0 = t0s.reindex(s["mission_id"]).to_numpy(float)
    a = clean(s["t_start"].to_numpy(float) - t0, 1)
    b = clean(s["t_end"].to_numpy(float) - t0, 1)
    out: dict[int, list] = {}
    for m, q, kind, x, y in zip(s["mission_id"].astype(int), s["seq"].astype(int), s["segment"],
                                a, b, strict=True):
        out.setdefault(m, []).append([x, y, segment_code(kind), (m, q) in failed])
    return out


def _status(run: RunTables) -> dict[int, str]:
    mr = run.mission_results
    if mr is None:
        return {}
    out = {}
    for m, ok, seg, reason in zip(mr["mission_id"].astype(int), mr["feasible"].astype(bool),
                                  mr["first_failed_segment"].fillna(""),
                                  mr["reason"].fillna(""), strict=True):
        out[m] = ("feasible" if ok else
                  f"infeasible in {segment_label(seg).lower()} ({reason_label(reason)})")
    return out


def profile_key() -> str:
    """The key of the segment codes written above the mission plots."""
    items = "".join(f"<span><b>{esc(c)}</b> {esc(segment_label(k).lower())}</span>"
                    for k, c in SEGMENT_CODES.items())
    return ("<p id='profile-key' class='key'>" + items + "<span><i class='swatch bad'></i>"
            "the segment the vehicle cannot fly (its code in red)</span>"
            "<span><i class='swatch band'></i>alternate segments</span></p>")


def _plots(u: DisplayUnits) -> list[dict[str, Any]]:
    return [
        {"id": "plot-altitude", "label": f"altitude ({u.altitude})",
         "series": [{"key": "alt", "label": "altitude", "color": "#1f77b4"}]},
        {"id": "plot-airspeed", "label": f"airspeed ({u.speed})",
         "series": [{"key": "v", "label": "airspeed", "color": "#1f77b4"}]},
        {"id": "plot-throttle", "label": "throttle",
         "series": [{"key": "lt", "label": "lift motors", "color": "#2ca02c"},
                    {"key": "ft", "label": "forward motor", "color": "#ff7f0e"}]},
        {"id": "plot-voltage", "label": "battery voltage (V)",
         "series": [{"key": "volt", "label": "voltage", "color": "#9467bd"}]},
        {"id": "plot-c-rate", "label": "C-rate (1/h)",
         "series": [{"key": "c", "label": "C-rate", "color": "#d62728"}]},
    ]


def render_index(run: RunTables, u: DisplayUnits, written: list[WrittenFigure],
                 title: str, replay: bool, profile_points: int = PROFILE_POINTS) -> str:
    """The whole index.html as a string."""
    missing = run.missing_stages
    notice = ""
    if missing:
        notice = ("<p class='notice' id='missing'>This run lacks the tables of the "
                  f"{esc(', '.join(missing))} stage(s); their figures and tables are left out. "
                  f"Tables present: {esc(', '.join(run.present))}.</p>")
    profiles = profile_data(run, u, profile_points)
    missions = mission_table(run, u)
    initial = None
    if run.mission_results is not None and len(run.mission_results):
        ok, bad = stats.representative_missions(run.mission_results)
        initial = bad if bad is not None else ok
    elif profiles:
        initial = int(next(iter(profiles)))
    sections = [
        ("summary", "Summary", notice + summary_section(run, u)),
        ("feasibility", "Feasibility (the paper's Table 2)", table2_section(run, u)),
        ("figures", "Figures", figures_section(written)),
    ]
    if missions["rows"]:
        canvases = "".join(f"<canvas id='{p['id']}'></canvas>" for p in _plots(u))
        sections.append(("missions", "Missions", (
            "<p>Click a column header to sort, a row to show that mission's profiles "
            "(red: segments the vehicle cannot fly).</p><div class='explorer'>"
            "<div id='missions-wrap'><table id='missions'><thead></thead><tbody></tbody>"
            "</table></div><div style='flex:1;min-width:400px'><div id='profile-title'></div>"
            f"<div class='profiles'>{canvases}</div>{profile_key()}</div></div>")))
    compared = comparison_section(run.run_dir)
    if compared is not None:
        sections.append(("comparison", "Comparison (uamsim compare)", compared))
    sensitivity = sensitivity_section(run)
    if sensitivity is not None:
        sections.append(("sensitivity", "Sensitivity (uamsim sensitivity)", sensitivity))
    ports = vertiport_section(run)
    if ports is not None:
        sections.append(("vertiports", "Vertiports (terminal model)", ports))
    if replay:
        sections.append(("replay", "Traffic replay",
                         "<p><a href='replay.html'>Open the traffic replay</a> (replay.html in "
                         "this folder).</p>"))
    sections.append(("scenario", "Scenario (as resolved)",
                     f"<pre id='scenario-toml'>{esc(run.scenario_text or '(no scenario.toml)')}"
                     "</pre>"))
    body = "".join(f"<section id='sec-{k}'><h2>{esc(h)}</h2>{c}</section>" for k, h, c in sections)
    nav = "".join(f"<a href='#sec-{k}'>{esc(h.split(' (')[0])}</a>" for k, h, _ in sections)
    units = u.as_dict()
    subtitle = (f"Run directory {run.run_dir.resolve()} · units: altitude {units['altitude']}"
                f", speed {units['speed']}, distance {units['distance']}, energy kWh")
    data = {"missions": missions, "profiles": profiles, "plots": _plots(u), "initial": initial,
            "units": units, "missing_stages": missing}
    return page(title, subtitle, body, nav=nav, data=data, script=asset("index.js"))
