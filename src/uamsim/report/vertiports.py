"""The report's vertiport panel and table (runs with vertiports with pads: the traffic's
``vertiports``, ``vertiport_queues`` and ``flights`` tables; docs/vertiports.md).

The panel: the airborne queue (aircraft holding) and the ground queue (departures waiting)
over time at the vertiports with the longest queues, the distribution of the airborne holds
of the sequenced arrivals, and each vertiport's pad utilisation against the arrivals and
departures it handled.
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from uamsim.report.display import DisplayUnits
from uamsim.report.figures import FigureSpec, _figure
from uamsim.report.page import esc
from uamsim.report.tables import RunTables

#: queue lines drawn (the vertiports with the longest queues; the table has every one)
MAX_LINES = 6


def _held(run: RunTables) -> np.ndarray:
    """Airborne hold of every arrival sequenced at a vertiport with pads (s; 0: not held)."""
    fl = run.flights
    if fl is None or "hold_time" not in fl:
        return np.zeros(0)
    h = fl.loc[np.isfinite(fl["terminal_entry"].to_numpy(float)), "hold_time"]
    return h.to_numpy(float)


def vertiport_panel(run: RunTables, u: DisplayUnits) -> Figure:
    """Queues over time, the hold-time histogram and pad utilisation, in one figure."""
    vp = run.table("vertiports")
    vp = vp[vp["pads"] > 0]
    q = run.table("vertiport_queues")
    fig = _figure(7.4, 6.6)
    grid = fig.add_gridspec(2, 2, height_ratios=[1.1, 1.0])
    a_q = fig.add_subplot(grid[0, :])
    a_h = fig.add_subplot(grid[1, 0])
    a_u = fig.add_subplot(grid[1, 1])
    colors = matplotlib.colormaps["tab10"]
    longest = (q.groupby("vertiport")[["holding", "waiting"]].max().sum(axis=1)
               .sort_values(ascending=False, kind="stable"))
    shown = [n for n in longest.index if longest[n] > 0][:MAX_LINES] or list(longest.index[:1])
    for i, name in enumerate(shown):
        g = q[q["vertiport"] == name]
        t = g["t"].to_numpy(float) / 60.0
        a_q.step(t, g["holding"], where="post", color=colors(i % 10), lw=1.2,
                 label=f"{name}: holding", gid=f"holding-{i}")
        a_q.step(t, g["waiting"], where="post", color=colors(i % 10), lw=0.9, ls="--",
                 label=f"{name}: waiting on the ground", gid=f"waiting-{i}")
    a_q.set_xlabel("Simulation time (min)")
    a_q.set_ylabel("Queue length (aircraft)")
    a_q.set_ylim(bottom=0)
    a_q.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    a_q.legend(loc="upper left", fontsize=6.5, ncol=2, frameon=False)
    a_q.set_title("Queues at the vertiports with the longest ones (solid: airborne, dashed: "
                  "ground)", loc="left")
    held = _held(run)
    if held.size:
        top = max(float(held.max()), 60.0)
        bins = np.linspace(0.0, top, min(30, max(5, int(np.sqrt(held.size)) + 1)))
        a_h.hist(held / 60.0, bins=(bins / 60.0).tolist(), color="#9467bd", gid="hold-histogram")
    a_h.set_xlabel("Airborne hold (min)")
    a_h.set_ylabel("Arrivals")
    n_held = int((held > 0).sum())
    a_h.set_title(f"Holds: {n_held} of {held.size} arrivals held", loc="left")
    x = np.arange(len(vp))
    a_u.bar(x, vp["pad_utilisation"].to_numpy(float), color="#1f77b4", gid="pad-utilisation")
    for i, (_, r) in enumerate(vp.iterrows()):
        a_u.text(i, float(r["pad_utilisation"] if np.isfinite(r["pad_utilisation"]) else 0),
                 f"{int(r['pads'])} pad{'s' if r['pads'] != 1 else ''}", ha="center",
                 va="bottom", fontsize=6.5)
    a_u.set_xticks(x, vp["vertiport"].tolist(), rotation=30, ha="right")
    a_u.set_ylabel("Pad utilisation")
    a_u.set_ylim(0, 1.08)
    a_u.set_title("Occupied pad time / (pads x window)", loc="left")
    return fig


def has_vertiports(run: RunTables) -> bool:
    return run.has("vertiports", "vertiport_queues", "flights") and \
        bool((run.table("vertiports")["pads"] > 0).any())


FIGURE = FigureSpec("vertiport_panel", "Vertiports: queues over time, airborne holds, pad "
                    "utilisation", vertiport_panel, ("vertiports", "vertiport_queues",
                                                     "flights"), when=has_vertiports)

#: (column, header, digits) of the HTML table
COLUMNS = (("vertiport", "vertiport", None), ("pads", "pads", 0), ("stands", "stands", 0),
           ("arrivals_per_hour", "arrivals / h", 1), ("departures_per_hour", "departures / h", 1),
           ("pad_utilisation", "pad utilisation", 3), ("held", "held", 0),
           ("hold_mean", "mean hold (s)", 1), ("hold_p95", "hold p95 (s)", 1),
           ("hold_max", "max hold (s)", 1), ("ground_delay_mean", "mean ground delay (s)", 1),
           ("holding_max", "max holding", 0), ("waiting_max", "max waiting", 0),
           ("missed_arrival_slots", "missed arrival slots", 0),
           ("missed_departure_slots", "missed departure slots", 0))


def _cell(v: object, digits: int | None) -> str:
    if digits is None:
        return esc(v)
    x = float(v)  # type: ignore[arg-type]
    if not np.isfinite(x):
        return "-" if np.isnan(x) else "no limit"
    return f"{x:,.{digits}f}"


def vertiport_section(run: RunTables) -> str | None:
    """The per-vertiport metrics as an HTML table (None without vertiports with pads)."""
    vp = run.vertiports
    if vp is None:
        return None
    head = "".join(f"<th class='{'' if d is None else 'num'}'>{esc(h)}</th>"
                   for _, h, d in COLUMNS)
    body = "".join("<tr>" + "".join(f"<td class='{'' if d is None else 'num'}'>"
                                    f"{_cell(r[c], d)}</td>" for c, _, d in COLUMNS) + "</tr>"
                   for _, r in vp.iterrows())
    w0, w1 = float(vp["window_start"].iloc[0]), float(vp["window_end"].iloc[0])
    return (f"<p>Over the window {w0:,.0f} s to {w1:,.0f} s of the run (the traffic's "
            "steady state). Tables: vertiports.parquet, vertiport_queues.parquet, "
            "pad_operations.parquet.</p>"
            f"<table id='vertiports'><thead><tr>{head}</tr></thead><tbody>{body}</tbody>"
            "</table>")
