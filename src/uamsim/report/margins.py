"""The report's margin figure: how close the segments came to infeasible, per segment kind.

Reads the evaluation's margin columns of segment_results: ``margin_<limit>`` (fraction of the
limit still free: 0.2 = 20 % left, negative = violated, NaN where the limit does not apply),
``binding_limit`` and ``binding_margin`` (the smallest margin of the segment). It works over
whatever ``margin_*`` columns the table has; without ``binding_margin`` the binding margin is
the smallest of them. Margins are put in the classes of :data:`EDGES` (left-closed: a margin
of exactly 0 is not violated).
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from uamsim.report.display import DisplayUnits, segment_label
from uamsim.report.figures import FigureSpec, _figure
from uamsim.report.tables import RunTables
from uamsim.schemas import SEGMENT_KINDS

PREFIX = "margin_"
#: class edges of a margin (fraction of the limit free); [a, b) per class
EDGES = (-np.inf, 0.0, 0.05, 0.10, 0.25, 0.50, np.inf)
LABELS = ("violated (< 0)", "0-5 %", "5-10 %", "10-25 %", "25-50 %", ">= 50 %")


def margin_columns(sr: pd.DataFrame | None) -> list[str]:
    """The ``margin_<limit>`` columns of a segment_results table, in table order."""
    if sr is None:
        return []
    return [c for c in sr.columns if c.startswith(PREFIX) and c != PREFIX]


def has_margins(run: RunTables) -> bool:
    return bool(margin_columns(run.segment_results))


def binding(sr: pd.DataFrame) -> pd.DataFrame:
    """Per segment: ``binding_limit`` and ``binding_margin`` - the table's own if it has them,
    else the smallest ``margin_*`` (NaN / "" where no limit applies)."""
    if "binding_margin" in sr.columns:
        limit = sr["binding_limit"] if "binding_limit" in sr.columns else ""
        return pd.DataFrame({"binding_limit": limit, "binding_margin": sr["binding_margin"]},
                            index=sr.index)
    cols = margin_columns(sr)
    m = sr[cols].to_numpy(float)
    none = ~np.isfinite(m).any(axis=1)
    filled = np.where(np.isfinite(m), m, np.inf)
    idx = filled.argmin(axis=1)
    names = np.array([c[len(PREFIX):] for c in cols], dtype=object)
    return pd.DataFrame({"binding_limit": np.where(none, "", names[idx]),
                         "binding_margin": np.where(none, np.nan, filled.min(axis=1))},
                        index=sr.index)


def classify(values: np.ndarray) -> np.ndarray:
    """Class index (into :data:`LABELS`) of each margin; -1 for NaN."""
    v = np.asarray(values, dtype=float)
    k = np.searchsorted(np.asarray(EDGES[1:-1]), v, side="right")
    return np.where(np.isfinite(v), k, -1)


def _counts(groups: np.ndarray, classes: np.ndarray, order: list[str]) -> pd.DataFrame:
    out = pd.DataFrame(0, index=order, columns=list(LABELS), dtype=np.int64)
    ok = classes >= 0
    if ok.any():
        tab = pd.crosstab(pd.Series(groups[ok], name="g"), pd.Series(classes[ok], name="c"))
        for c in tab.columns:
            out.loc[tab.index, LABELS[int(c)]] = tab[c].to_numpy()
    return out


def counts_by_segment(sr: pd.DataFrame) -> pd.DataFrame:
    """Segments per kind (rows, flight order) and binding-margin class (columns)."""
    kinds = sr["segment"].astype(str).to_numpy()
    order = [k for k in SEGMENT_KINDS if k in set(kinds)]
    return _counts(kinds, classify(binding(sr)["binding_margin"].to_numpy(float)), order)


def counts_by_limit(sr: pd.DataFrame) -> pd.DataFrame:
    """Segments per limit (rows, table order) and margin class (columns); a segment counts for
    a limit where that limit applies (margin not NaN)."""
    cols = margin_columns(sr)
    names = [c[len(PREFIX):] for c in cols]
    groups = np.repeat(np.array(names, dtype=object), len(sr))
    classes = np.concatenate([classify(sr[c].to_numpy(float)) for c in cols]) if cols else \
        np.zeros(0, int)
    return _counts(groups, classes, names)


def _stacked(ax: Axes, counts: pd.DataFrame, labels: list[str], gid: str) -> None:
    """One bar per row of ``counts``: the share of its segments in each margin class."""
    colors = matplotlib.colormaps["RdYlGn"](np.linspace(0.05, 0.95, len(LABELS)))
    n = counts.sum(axis=1).to_numpy(float)
    share = counts.to_numpy(float) / np.where(n > 0, n, 1.0)[:, None] * 100.0
    y = np.arange(len(counts))[::-1]
    left = np.zeros(len(counts))
    for j, name in enumerate(LABELS):
        ax.barh(y, share[:, j], left=left, color=colors[j], label=name, gid=f"{gid}-{j}")
        left += share[:, j]
    ax.set_yticks(y, labels)
    for yy, k in zip(y, n, strict=True):
        ax.text(100.5, yy, f" n = {int(k)}", va="center", ha="left", fontsize=7)
    ax.set_xlim(0, 100)
    ax.set_xlabel("Share of the segments (%)")


def margin_distribution(run: RunTables, u: DisplayUnits) -> Figure:
    """How close to infeasible: binding margin per segment kind, and each limit's margins."""
    sr = run.segment_results
    by_seg, by_limit = counts_by_segment(sr), counts_by_limit(sr)
    fig = _figure(6.5, 2.4 + 0.26 * (len(by_seg) + len(by_limit)))
    a1, a2 = fig.subplots(2, 1, height_ratios=[max(len(by_seg), 1), max(len(by_limit), 1)])
    _stacked(a1, by_seg, [segment_label(k) for k in by_seg.index], "margin-segment")
    _stacked(a2, by_limit, list(by_limit.index), "margin-limit")
    a1.set_title("Smallest margin, per segment kind", loc="left")
    a2.set_title("Margin to each limit (where it applies)", loc="left")
    handles, names = a1.get_legend_handles_labels()
    fig.legend(handles, names, title="margin (fraction of the limit still free)",
               loc="outside upper center", ncol=len(LABELS), frameon=False, fontsize=7)
    return fig


FIGURE = FigureSpec("margin_distribution", "Margins: how close the segments came to "
                    "infeasible, per segment kind and per limit", margin_distribution,
                    ("segment_results",), when=has_margins)
