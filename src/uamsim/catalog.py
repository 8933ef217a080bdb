"""The stages, the tables they write and the metrics they report: declared once, read by all.

:data:`CATALOG` is read by the pipeline (which module runs a stage, what it writes into a run
directory, what a re-run removes), the report (which tables a run directory may hold, the words
and units of the summary's numbers), the sweep worker and store (which tables a run sends back,
the store's name for them, every run's metrics), ``uamsim compare`` (its columns), the sweep
figures (default metrics, axis labels) and the traffic stage's terminal table. It is a frozen
value: nothing patches it at run time.

How to add

- **a table**: a :class:`TableSpec` in :data:`TABLES` (its columns in :mod:`uamsim.schemas`).
  The stage writes ``<name>.parquet`` through :func:`uamsim.schemas.conform`; the pipeline then
  owns, registers and (on a re-run of an earlier stage) removes it, the report reads it
  (``report=True``; give :class:`uamsim.report.tables.RunTables` a field of that name to use
  it), and sweeps record it in their store when ``store`` names the store's table.
- **a metric**: a :class:`MetricSpec` in :data:`METRICS`: the stage whose summary
  (``summary.json``, what the stage's ``run`` returns) holds the value and its key there
  (``source``), or ``derive``, a function of that summary section. The flags say where it shows
  (the stage's terminal table, ``uamsim compare``'s columns, the sweep's default figures); the
  report labels it and sweeps record it in their store's ``run_metrics`` table either way.
- **a stage of uamsim**: a :class:`StageSpec` in :data:`STAGES` (its module has
  ``check(scenario)`` and ``run(scenario, run_dir, console) -> dict``), its tables and metrics
  as above.
- **a stage of your own** (no edit of uamsim): ``CATALOG.with_stages(StageSpec("mine",
  "my_package.my_stage"))`` is a catalog that also runs it, after the built-in stages
  (``uamsim.pipeline.run_pipeline(..., catalog=...)``); a sweep file names such stages in its
  ``[stage_modules]`` table (``mine = "my_package.my_stage"``) and every worker builds the same
  catalog (uamsim.sweep.spec, uamsim.sweep.worker).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import pyarrow as pa

from uamsim import schemas

#: what every run directory holds besides the stages' outputs
RUN_FILES = ("scenario.toml", "summary.json")


@dataclass(frozen=True)
class StageSpec:
    """A pipeline stage: its name, the module that implements it, what else it writes."""

    name: str
    module: str                      # has check(scenario) and run(scenario, run_dir, console)
    title: str = ""                  # heading of its summary section in the report
    extra_outputs: tuple[str, ...] = ()   # files or folders it writes besides its tables
    swept: bool = True               # run by default by sweeps and compare (not the report)
    #: the earlier stages' tables it reads from the run directory (a re-run from this stage,
    #: ``run --from``, needs them there before anything is written)
    inputs: tuple[str, ...] = ()
    #: files or folders commands outside the pipeline make from its tables (a re-run of the
    #: stage, or of an earlier one, removes them), besides the tables marked ``derived``
    derived: tuple[str, ...] = ()


@dataclass(frozen=True)
class ColumnLabel:
    """How a per-row column reads on a sweep figure's axis (its mean over a run's rows)."""

    label: str
    unit: str = ""
    scale: float = 1.0               # shown = stored (SI) x scale


@dataclass(frozen=True)
class TableSpec:
    """A table a stage writes into a run directory (``<name>.parquet``)."""

    name: str
    stage: str                       # the stage writing it (or whose tables it is made from)
    schema: pa.Schema
    store: str | None = None         # the sweep store's table recording it (None: not recorded)
    derived: bool = False            # written by a command outside the pipeline (sensitivity)
    report: bool = True              # read by the report
    labels: Mapping[str, ColumnLabel] = field(default_factory=dict, hash=False)

    @property
    def file(self) -> str:
        return f"{self.name}.parquet"


@dataclass(frozen=True)
class MetricSpec:
    """A number a stage reports in its summary, with its words, unit and format."""

    key: str                         # unique: a column of run_metrics and of compare's tables
    stage: str                       # the summary section (the stage) that holds it
    label: str                       # words, with the unit of the shown value
    fmt: str = "{:.3f}"              # str.format pattern of the shown value
    scale: float = 1.0               # shown = stored (SI) x scale, e.g. s -> ms
    source: str | None = None        # its key in the stage's summary (default: ``key``)
    derive: Callable[[Mapping[str, Any]], float | None] | None = field(
        default=None, compare=False)   # computed from the stage's summary instead
    short: str | None = None         # compact header (compare's table); default: label
    terminal: bool = False           # a row of the stage's terminal table
    planned: bool = False            # ... shown only when the access control plans flights
    optional: bool = False           # ... shown only when the summary has it (vertiports)
    compare: bool = False            # a column of ``uamsim compare``'s table
    figure: bool = False             # drawn by default at the end of a sweep

    @property
    def summary_key(self) -> str:
        return self.source or self.key

    @property
    def header(self) -> str:
        return self.short or self.label

    def value(self, section: Mapping[str, Any]) -> float | None:
        """The metric from its stage's summary section (None: the run has none)."""
        if self.derive is not None:
            return self.derive(section)
        value = section.get(self.summary_key)
        return None if value is None or isinstance(value, dict | list | str) else value

    def text(self, value: float | None) -> str:
        """The value as shown (``n/a`` for a missing or NaN value)."""
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return "n/a"
        return self.fmt.format(float(value) * self.scale if self.scale != 1.0 else value)


def _feasible_share(evaluation: Mapping[str, Any]) -> float | None:
    """Share of the evaluated missions that are feasible (NaN when none was evaluated)."""
    missions, feasible = evaluation.get("missions"), evaluation.get("feasible")
    if missions is None or feasible is None:
        return None
    return feasible / missions if missions else float("nan")


STAGES: tuple[StageSpec, ...] = (
    # uamsim export writes RUN_DIR/export/ from the traffic tables
    StageSpec("traffic", "uamsim.traffic.stage", "Traffic", derived=("export",)),
    StageSpec("dilation", "uamsim.dilation.stage", "Dilation (mission profiles)",
              inputs=("flights.parquet", "trajectories.parquet")),
    StageSpec("evaluation", "uamsim.performance.stage", "Evaluation (vehicle performance)",
              inputs=("segments.parquet",)),
    StageSpec("report", "uamsim.report.stage", "Report", extra_outputs=("report",),
              swept=False),
)

_KWH, _KM = 1 / 3.6e6, 1e-3
TABLES: tuple[TableSpec, ...] = (
    TableSpec("flights", "traffic", schemas.FLIGHTS, store="flights_summary", labels={
        "ideal_length": ColumnLabel("mean straight-line flight length", "km", _KM),
        "actual_length": ColumnLabel("mean flown flight length", "km", _KM)}),
    TableSpec("trajectories", "traffic", schemas.TRAJECTORIES),
    TableSpec("los_events", "traffic", schemas.LOS_EVENTS),
    TableSpec("segments", "dilation", schemas.SEGMENTS),
    TableSpec("waypoints3d", "dilation", schemas.WAYPOINTS3D, report=False),
    TableSpec("timeseries", "evaluation", schemas.TIMESERIES),
    TableSpec("segment_results", "evaluation", schemas.SEGMENT_RESULTS,
              store="segment_results", labels={
                  "energy_used": ColumnLabel("mean energy used per segment", "kWh", _KWH),
                  "max_c_rate": ColumnLabel("mean of the segments' peak C-rate", "1/h"),
                  "min_voltage": ColumnLabel("mean of the segments' lowest voltage", "V"),
                  "max_lift_throttle": ColumnLabel("mean of the segments' peak lift throttle"),
                  "max_forward_throttle": ColumnLabel(
                      "mean of the segments' peak forward throttle")}),
    TableSpec("mission_results", "evaluation", schemas.MISSION_RESULTS,
              store="mission_results", labels={
                  "energy_used": ColumnLabel("mean energy used per mission", "kWh", _KWH),
                  "range": ColumnLabel("mean mission range", "km", _KM),
                  "final_voltage": ColumnLabel("mean battery voltage at mission end", "V"),
                  "final_soc": ColumnLabel("mean state of charge at mission end"),
                  "feasible": ColumnLabel("feasible share of missions")}),
    # vertiports with pads (uamsim.traffic.terminal): absent from runs without them
    TableSpec("vertiports", "traffic", schemas.VERTIPORTS),
    TableSpec("vertiport_queues", "traffic", schemas.VERTIPORT_QUEUES),
    TableSpec("pad_operations", "traffic", schemas.PAD_OPERATIONS),
    # uamsim sensitivity re-flies the evaluation's missions: made from its tables
    TableSpec("sensitivity", "evaluation", schemas.SENSITIVITY, derived=True),
)


def _traffic(key: str, label: str, fmt: str, **kw: Any) -> MetricSpec:
    return MetricSpec(key, "traffic", label, fmt, **kw)


_COUNT = "{:.0f}"
METRICS: tuple[MetricSpec, ...] = (
    # the traffic stage's terminal table, in its order
    _traffic("finished", "flights finished", _COUNT, terminal=True),
    _traffic("valid_finished", "valid flights finished", _COUNT, terminal=True,
             short="valid finished", compare=True),
    _traffic("airborne_at_end", "airborne at end", _COUNT, terminal=True),
    _traffic("grounded_at_end", "waiting on the ground at end", _COUNT, terminal=True),
    _traffic("flight_hours", "valid flight hours", "{:.1f}", terminal=True),
    _traffic("los_count", "losses of separation", _COUNT, terminal=True),
    _traffic("los_per_flight_hour", "LoS per flight hour", "{:.3f}", terminal=True,
             short="LoS / flight h", compare=True, figure=True),
    _traffic("los_mean_severity", "mean LoS severity", "{:.3f}", terminal=True),
    _traffic("nmac_count", "NMAC", _COUNT, terminal=True),
    _traffic("nmac_per_flight_hour", "NMAC per flight hour", "{:.3f}", terminal=True,
             short="NMAC / flight h", compare=True, figure=True),
    _traffic("flight_hours_finished", "valid finished flight hours", "{:.1f}", terminal=True),
    _traffic("los_per_finished_hour", "LoS per finished flight hour", "{:.3f}", terminal=True),
    _traffic("heading_reversals_per_flight_hour", "heading reversals per flight hour",
             "{:.2f}", terminal=True),
    _traffic("throughput_per_min", "throughput (flights/min)", "{:.3f}", terminal=True,
             short="throughput / min", compare=True, figure=True),
    _traffic("time_efficiency", "time efficiency", "{:.3f}", terminal=True, compare=True,
             figure=True),
    _traffic("length_ratio", "length ratio", "{:.3f}", terminal=True),
    _traffic("ground_delay_mean", "mean ground delay (s)", "{:.1f}", terminal=True,
             short="ground delay (s)", compare=True, figure=True),
    # shown when the access control plans flights (strategic)
    _traffic("cancelled", "cancelled flights (all)", _COUNT, terminal=True, planned=True),
    _traffic("cancelled_share", "cancelled share (valid flights)", "{:.3f}", terminal=True,
             planned=True, short="cancelled share", compare=True),
    _traffic("planning_time_mean", "mean planning time (ms/flight)", "{:.2f}", scale=1000.0,
             terminal=True, planned=True, short="planning (ms/flight)", compare=True),
    # shown when vertiports have pads (the terminal model, uamsim.traffic.terminal)
    _traffic("vertiport_arrivals_per_hour", "landings per hour, vertiports with pads",
             "{:.1f}", terminal=True, optional=True, short="landings / h", compare=True),
    _traffic("vertiport_hold_mean", "mean airborne hold (s)", "{:.1f}", terminal=True,
             optional=True, short="mean hold (s)", compare=True),
    _traffic("vertiport_hold_p95", "airborne hold, 95th percentile (s)", "{:.1f}",
             terminal=True, optional=True, short="hold p95 (s)", compare=True),
    _traffic("vertiport_hold_max", "longest airborne hold (s)", "{:.1f}", terminal=True,
             optional=True),
    _traffic("vertiport_held_share", "share of arrivals held", "{:.3f}", terminal=True,
             optional=True, short="held share", compare=True),
    _traffic("vertiport_pad_utilisation_max", "highest pad utilisation", "{:.3f}",
             terminal=True, optional=True, short="max pad utilisation", compare=True),
    _traffic("vertiport_holding_max", "most aircraft holding at one vertiport", _COUNT,
             terminal=True, optional=True),
    _traffic("vertiport_missed_slots", "missed slots", _COUNT, terminal=True, optional=True),
    # in the summary and the report only
    _traffic("flights_created", "flights created", _COUNT),
    _traffic("valid_flights", "valid flights (counted in the metrics)", _COUNT),
    _traffic("nmac_per_finished_hour", "NMAC per finished flight hour", "{:.3f}"),
    _traffic("heading_reversals", "heading reversals", _COUNT),
    _traffic("ground_delay_max", "max ground delay (s)", "{:.1f}"),
    _traffic("planning_time_max", "max planning time (ms/flight)", "{:.2f}", scale=1000.0),
    _traffic("planned_flights", "flights planned (strategic access)", _COUNT),
    _traffic("t_density", "n_agents first in the system at (s)", "{:.0f}"),
    _traffic("t0", "steady state from t0 (s)", "{:.0f}"),
    _traffic("t_end", "simulation end (s)", "{:.0f}"),
    _traffic("steps", "simulation steps", _COUNT),
    # dilation
    MetricSpec("dilated_missions", "dilation", "missions", _COUNT, source="missions"),
    MetricSpec("dilated_segments", "dilation", "mission segments", _COUNT, source="segments"),
    MetricSpec("cruise_legs", "dilation", "cruise legs (constant velocity)", _COUNT),
    MetricSpec("flagged_segments", "dilation", "segments flagged kinematically impossible",
               _COUNT),
    MetricSpec("flagged_missions", "dilation", "missions with a flagged segment", _COUNT),
    # when the traffic flew the vehicle's envelope (uamsim.dilation.maneuvers)
    MetricSpec("maneuvers", "dilation", "cruise maneuvers (envelope)", _COUNT, optional=True),
    MetricSpec("maneuvers_too_fast", "dilation", "maneuvers flown faster than the envelope",
               _COUNT, optional=True),
    # evaluation
    MetricSpec("evaluated_missions", "evaluation", "missions flown", _COUNT, source="missions"),
    MetricSpec("feasible_missions", "evaluation", "feasible missions", _COUNT,
               source="feasible", compare=True),
    MetricSpec("infeasible_missions", "evaluation", "infeasible missions", _COUNT,
               source="infeasible"),
    MetricSpec("feasible_share", "evaluation", "feasible share of missions", "{:.3f}",
               derive=_feasible_share, short="feasible share", compare=True, figure=True),
    MetricSpec("evaluated_segments", "evaluation", "segments flown", _COUNT, source="segments"),
)


@dataclass(frozen=True)
class Catalog:
    """Stages in pipeline order, their tables and their metrics (see the module docstring)."""

    stages: tuple[StageSpec, ...]
    tables: tuple[TableSpec, ...]
    metrics: tuple[MetricSpec, ...]

    def __post_init__(self) -> None:
        for kind, names in (("stage", [s.name for s in self.stages]),
                            ("table", [t.name for t in self.tables]),
                            ("metric", [m.key for m in self.metrics])):
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                raise ValueError(f"{kind} {twice[0]!r} is declared twice")
        known = set(self.stage_names)
        for name, stage in [*((t.name, t.stage) for t in self.tables),
                            *((m.key, m.stage) for m in self.metrics)]:
            if stage not in known:
                raise ValueError(f"{name!r} names an unknown stage {stage!r}")

    # ------------------------------------------------------------ stages
    @property
    def stage_names(self) -> tuple[str, ...]:
        """Every stage, in pipeline order."""
        return tuple(s.name for s in self.stages)

    @property
    def swept_stages(self) -> tuple[str, ...]:
        """The stages sweeps and compare run by default (every one but the report)."""
        return tuple(s.name for s in self.stages if s.swept)

    def stage(self, name: str) -> StageSpec:
        """The stage called ``name`` (KeyError if there is none)."""
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(name)

    def with_stages(self, *specs: StageSpec) -> Catalog:
        """This catalog with ``specs`` added after its stages (a stage of the same name and
        module is already there: kept once; another module under a taken name: ValueError)."""
        new = [s for s in specs if s not in self.stages]
        return replace(self, stages=(*self.stages, *new))

    # ------------------------------------------------------------ run directory layout
    def outputs(self, stage: str) -> tuple[str, ...]:
        """What a run of ``stage`` writes into a run directory."""
        return (*(t.file for t in self.tables if t.stage == stage and not t.derived),
                *self.stage(stage).extra_outputs)

    def derived_outputs(self, stage: str) -> tuple[str, ...]:
        """Files commands outside the pipeline make from ``stage``'s tables (a re-run of the
        stage, or of an earlier one, removes them)."""
        return (*(t.file for t in self.tables if t.stage == stage and t.derived),
                *self.stage(stage).derived)

    def run_layout(self) -> tuple[str, ...]:
        """Every name uamsim writes in a run directory."""
        return (*RUN_FILES, *(n for s in self.stage_names for n in self.outputs(s)),
                *(n for s in self.stage_names for n in self.derived_outputs(s)))

    # ------------------------------------------------------------ tables
    def table(self, name: str) -> TableSpec:
        for t in self.tables:
            if t.name == name:
                return t
        raise KeyError(name)

    @property
    def report_tables(self) -> tuple[TableSpec, ...]:
        return tuple(t for t in self.tables if t.report)

    @property
    def stored_tables(self) -> tuple[TableSpec, ...]:
        """The tables a sweep's worker sends back and its store records."""
        return tuple(t for t in self.tables if t.store)

    def column_label(self, store_table: str, column: str) -> ColumnLabel | None:
        for t in self.stored_tables:
            if t.store == store_table:
                return t.labels.get(column)
        return None

    # ------------------------------------------------------------ metrics
    def metric(self, key: str) -> MetricSpec | None:
        return next((m for m in self.metrics if m.key == key), None)

    def summary_metric(self, stage: str, summary_key: str) -> MetricSpec | None:
        """The metric a stage's summary holds under ``summary_key`` (None: not declared)."""
        return next((m for m in self.metrics if m.stage == stage and m.derive is None
                     and m.summary_key == summary_key), None)

    def metrics_where(self, **flags: bool | str) -> tuple[MetricSpec, ...]:
        """The metrics with every given flag set as given, e.g. ``compare=True``."""
        return tuple(m for m in self.metrics
                     if all(getattr(m, k) == v for k, v in flags.items()))

    def run_metrics(self, summary: Mapping[str, Any]) -> dict[str, float]:
        """Every declared metric a run's summary (summary.json) holds, as floats (NaN kept)."""
        out: dict[str, float] = {}
        for m in self.metrics:
            section = summary.get(m.stage)
            if isinstance(section, Mapping):
                value = m.value(section)
                if value is not None and not isinstance(value, bool | str):
                    out[m.key] = float(value)
        return out


CATALOG = Catalog(STAGES, TABLES, METRICS)


def stage_specs(modules: Mapping[str, str] | Iterable[tuple[str, str]]) -> tuple[StageSpec, ...]:
    """Stages of one's own from ``name -> module`` pairs (a sweep file's ``[stage_modules]``)."""
    items = modules.items() if isinstance(modules, Mapping) else modules
    return tuple(StageSpec(name, module) for name, module in items)
