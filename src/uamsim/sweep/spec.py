"""Sweep files: a base scenario, the axes to vary (dotted scenario paths), seeds.

A sweep file is TOML::

    name = "paper_density"              # default: the file's stem
    base = "paper"                      # packaged scenario name or path (relative to this file)
    stages = ["traffic"]                # default: every pipeline stage except "report"
    # stage_modules = { probe = "my_package.probe_stage" }   # stages of one's own (below)
    seeds = 5                           # a count (base seed, base seed + 1, ...) or a list
    keep_run_dirs = true                # false: run in a temporary folder, keep only the tables

    [set]                               # applied to every run
    "traffic.stop.valid_flights" = 50

    [axes]                              # Cartesian product of the axes
    "traffic.level.n_agents" = {start = 10, stop = 50, step = 10}   # inclusive range
    "traffic.avoidance" = ["mvp", "straight"]

    [[runs]]                            # optional explicit points (each crossed with the axes)
    "vehicle.file" = "lift_cruise_cora"

``[stage_modules]`` names stages that are not uamsim's: ``name = "module"``, a module with
``check(scenario)`` and ``run(scenario, run_dir, console) -> dict`` importable on every worker.
They run after uamsim's stages (uamsim.catalog.Catalog.with_stages) when ``stages`` lists them.

The runs are ``runs x product(axes) x seeds``. Every run's scenario is validated through
:func:`uamsim.scenario.scenario_from_dict` and checked by the stages before anything runs: a
bad path or value is an :class:`~uamsim.errors.InputError` naming the sweep file and the field.
A run is identified by the hash of its resolved scenario TOML.
"""

from __future__ import annotations

import copy
import importlib.util
import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import StrictBool, ValidationError, field_validator

from uamsim import pipeline
from uamsim.catalog import CATALOG, Catalog, StageSpec, stage_specs
from uamsim.config import Section, validation_error
from uamsim.dotted import get_path, set_path
from uamsim.errors import InputError
from uamsim.io import read_toml
from uamsim.resources import resolve
from uamsim.scenario import MAX_SEED, Scenario, scenario_from_dict, scenario_hash

_RANGE_KEYS = {"start", "stop", "step", "num"}
#: columns of the runs table an axis column may not take
RESERVED_COLUMNS = {
    "run_hash", "sweep", "seq", "seed", "params", "status", "error", "stages", "worker",
    "started_at", "finished_at", "wall_time", "timings", "summary", "run_dir", "uamsim_version",
}


class FiguresConfig(Section):
    """Which summary figures the sweep draws at its end (empty: sensible defaults)."""

    metrics: list[str] = []
    x: str | None = None


class SweepFile(Section):
    name: str | None = None
    base: str = "paper"
    stages: list[str] | None = None
    stage_modules: dict[str, str] = {}
    seeds: int | list[int] | None = None
    keep_run_dirs: StrictBool = True
    set: dict[str, Any] = {}
    axes: dict[str, Any] = {}
    runs: list[dict[str, Any]] = []
    figures: FiguresConfig = FiguresConfig()

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, value: int | list[int] | None) -> int | list[int] | None:
        if isinstance(value, int) and value < 1:
            raise ValueError("a seed count must be >= 1")
        if isinstance(value, list):
            if not value:
                raise ValueError("the seed list is empty")
            if any(s < 0 for s in value):
                raise ValueError("seeds must be >= 0")
            if len(set(value)) != len(value):
                raise ValueError("the seed list repeats a seed")
        return value


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its hash, position, swept values and resolved scenario."""

    run_hash: str
    seq: int
    seed: int
    params: dict[str, Any]        # dotted path -> resolved (SI) value, in axis order
    scenario_toml: str
    folder: str | None = None     # its run directory's name under runs/ (default: the hash)

    @property
    def dir_name(self) -> str:
        return self.folder or self.run_hash


@dataclass
class Sweep:
    """A planned sweep: every run validated, identified by its hash."""

    name: str
    file: Path | None             # the sweep file (None: planned in Python, e.g. by compare)
    base_source: Path | None      # the base scenario's file (relative paths are from there)
    stages: list[str]
    axes: list[str]               # dotted paths that vary (explicit runs' keys, then [axes])
    columns: dict[str, str]       # dotted path -> column name in the runs table
    runs: list[RunSpec]
    keep_run_dirs: bool = True
    figures: FiguresConfig = field(default_factory=FiguresConfig)
    duplicates: int = 0           # points that resolved to a scenario already in the sweep
    stage_modules: dict[str, str] = field(default_factory=dict)   # stages of one's own

    def run(self, run_hash: str) -> RunSpec:
        return next(r for r in self.runs if r.run_hash == run_hash)

    @property
    def catalog(self) -> Catalog:
        """uamsim's catalog with the sweep's own stages (what its workers run)."""
        return CATALOG.with_stages(*stage_specs(self.stage_modules))


def run_hash(sc: Scenario | str) -> str:
    """The id of a run: a hash of its resolved scenario TOML (a scenario or that TOML)."""
    return scenario_hash(sc)


def flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested TOML tables -> dotted paths; a range table ``{start, stop, step}`` is a leaf."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and value and not _is_range(value):
            out.update(flatten(value, path + "."))
        else:
            out[path] = value
    return out


def _is_range(value: dict[str, Any]) -> bool:
    return "start" in value and set(value) <= _RANGE_KEYS


def axis_values(value: Any, *, file: Path, field: str) -> list[Any]:
    """The values of one axis: a non-empty list, or an inclusive range table."""
    if isinstance(value, list):
        if not value:
            raise InputError(file, field, "an axis needs at least one value")
        return value
    if isinstance(value, dict) and _is_range(value):
        return _range(value, file=file, field=field)
    raise InputError(file, field, "an axis is a list of values or a range "
                     "{start, stop, step} / {start, stop, num}")


def _range(spec: dict[str, Any], *, file: Path, field: str) -> list[Any]:
    for key, v in spec.items():
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise InputError(file, f"{field}.{key}", "range bounds are plain numbers (SI units)")
    if "stop" not in spec or ("step" in spec) == ("num" in spec):
        raise InputError(file, field, "a range is {start, stop, step} or {start, stop, num}")
    start, stop = spec["start"], spec["stop"]
    if "num" in spec:
        num = spec["num"]
        if not isinstance(num, int) or num < 1:
            raise InputError(file, f"{field}.num", "must be a whole number >= 1")
        if num == 1:
            return [start]
        return [_tidy(start + (stop - start) * i / (num - 1)) for i in range(num)]
    step = spec["step"]
    if step == 0 or (stop - start) * step < 0:
        raise InputError(file, f"{field}.step", "must be non-zero and point from start to stop")
    n = math.floor((stop - start) / step + 1e-9) + 1
    if n > 1_000_000:
        raise InputError(file, field, f"range has {n} values")
    ints = all(isinstance(v, int) for v in (start, stop, step))
    return [start + i * step if ints else _tidy(start + i * step) for i in range(n)]


def _tidy(x: float) -> float:
    return float(round(x, 12))


def column_names(paths: list[str]) -> dict[str, str]:
    leaves = [p.split(".")[-1] for p in paths]
    out = {}
    for path, leaf in zip(paths, leaves, strict=True):
        if leaves.count(leaf) == 1 and leaf not in RESERVED_COLUMNS and leaf.isidentifier():
            out[path] = leaf
        else:
            out[path] = "".join(c if c.isalnum() else "_" for c in path)
    return out


def load_sweep(path: str | Path, *, check: bool = True) -> Sweep:
    """Read, expand and validate a sweep file (packaged name or path).

    With ``check`` every run's scenario also goes through the stages' ``check`` (once per
    distinct scenario apart from its seed): nothing runs unless every run can start.
    """
    file = resolve("sweeps", path, file=path)
    spec = _read(file)
    catalog = CATALOG.with_stages(*_own_stages(spec, file))
    stages = stage_list(spec.stages, catalog, file, "stages")
    base_file, base = _base(spec, file)
    axes, points = _axes(spec, file)
    varied = list(dict.fromkeys(k for pt in points for k in pt)) + list(axes)
    n_seeds = 1 if spec.seeds is None else (spec.seeds if isinstance(spec.seeds, int)
                                             else len(spec.seeds))
    combos = math.prod(len(v) for v in axes.values())
    check_run_count(len(points) * combos * n_seeds, file, None,
                    f"{len(points)} [[runs]] point(s) x {combos} axis combination(s) x "
                    f"{n_seeds} seed(s)")
    _check_figures(spec.figures, stages, varied, column_names(varied), catalog, file)
    seeds = _seeds(spec, base, base_file, file)
    expansion = Expansion(file, base_file, base, stages, varied, check, catalog)
    for i_pt, point in enumerate(points):
        for combo in (itertools.product(*axes.values()) if axes else [()]):
            values = dict(point) | dict(zip(axes, combo, strict=True))
            fields = {p: (f"runs[{i_pt}].{p}" if p in point else f"axes.{p}") for p in values}
            for seed in seeds:
                expansion.add(values, fields, seed)
    return Sweep(name=spec.name or file.stem, file=file, base_source=base_file, stages=stages,
                 axes=varied, columns=column_names(varied), runs=expansion.runs,
                 keep_run_dirs=spec.keep_run_dirs, figures=spec.figures,
                 duplicates=expansion.duplicates, stage_modules=dict(spec.stage_modules))


def _check_figures(figures: FiguresConfig, stages: list[str], varied: list[str],
                   columns: dict[str, str], catalog: Catalog, file: Path) -> None:
    """The ``[figures]`` metrics and x axis exist and the sweep records them (checked before
    any run: the figures are drawn only at the end)."""
    for i, metric in enumerate(figures.metrics):
        where = f"figures.metrics[{i}]"
        spec = catalog.metric(metric)
        if spec is None and "." in metric:
            table, col = metric.split(".", 1)
            found = next((t for t in catalog.stored_tables if t.store == table), None)
            if found is None:
                raise InputError(file, where, f"{metric!r}: no table {table!r} in a sweep's "
                                 f"store (tables: "
                                 f"{', '.join(str(t.store) for t in catalog.stored_tables)})")
            if col not in found.schema.names:
                raise InputError(file, where, f"{metric!r}: table {table!r} has no column "
                                 f"{col!r} (columns: {', '.join(found.schema.names)})")
            stage = found.stage
        elif spec is None:
            known = ", ".join(m.key for m in catalog.metrics if m.stage == "traffic")
            raise InputError(file, where, f"unknown metric {metric!r} (traffic metrics: "
                             f"{known}; also feasible_share and other metrics of the "
                             "catalog, and table.column)")
        else:
            stage = spec.stage
        if stage not in stages:
            raise InputError(file, where, f"{metric!r} comes from the {stage} stage, which "
                             f"this sweep does not run (stages: {', '.join(stages)})")
    x = figures.x
    if x is not None and x not in varied and x not in columns.values():
        raise InputError(file, "figures.x", f"{x!r} is not a swept axis (axes: "
                         f"{', '.join(varied) or 'none'})")


def _read(file: Path) -> SweepFile:
    try:
        return SweepFile.model_validate(read_toml(file))
    except ValidationError as exc:
        raise validation_error(file, exc) from None


def _own_stages(spec: SweepFile, file: Path) -> tuple[StageSpec, ...]:
    """The sweep file's ``[stage_modules]``: importable here, not a name uamsim uses."""
    for name, module in spec.stage_modules.items():
        if name in CATALOG.stage_names:
            raise InputError(file, f"stage_modules.{name}", f"{name!r} is one of uamsim's "
                             "stages: give your stage another name")
        try:
            found = bool(module) and importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):  # a parent package that is missing or broken
            found = False
        if not found:
            raise InputError(file, f"stage_modules.{name}", f"module {module!r} not found "
                             "(it must be importable by the workers too)")
    return stage_specs(spec.stage_modules)


def stage_list(stages: list[str] | None, catalog: Catalog, file: object,
            field: str) -> list[str]:
    """The stages to run, known and in pipeline order (default: the catalog's swept ones)."""
    stages = stages if stages is not None else list(catalog.swept_stages)
    if not stages:
        raise InputError(file, field, "no stage to run")
    order = catalog.stage_names
    for i, s in enumerate(stages):
        if s not in order:
            raise InputError(file, f"{field}[{i}]", f"unknown stage {s!r} "
                             f"(known: {', '.join(order)})")
    stages = sorted(dict.fromkeys(stages), key=order.index)
    # every run starts in a new folder: from the first stage, each stage after the ones
    # whose tables it reads (the catalog's StageSpec.inputs)
    if stages[0] != order[0]:
        raise InputError(file, field, f"{stages!r} does not start with the {order[0]} stage: "
                         "each run starts in a new folder, so every stage before "
                         f"{stages[0]} must run too")
    written: set[str] = set()
    for name in stages:
        lacking = [n for n in catalog.stage(name).inputs if n not in written]
        if lacking:
            by = next(t.stage for t in catalog.tables if t.file == lacking[0])
            raise InputError(file, field, f"the {name} stage reads {lacking[0]}, which the "
                             f"{by} stage writes: add {by!r} to {field}")
        written |= set(catalog.outputs(name))
    return stages


#: most runs a sweep (or a comparison) may plan: planning validates every run's scenario
#: before anything runs, about 3 ms and 15 kB each (measured on the paper scenario), so 10^5
#: runs take minutes and over a gigabyte before the first one starts; split a larger study
MAX_RUNS = 100_000


def check_run_count(count: int, file: object, field: str | None, what: str) -> None:
    """InputError when a sweep would plan more than :data:`MAX_RUNS` runs (``what``: how)."""
    if count > MAX_RUNS:
        raise InputError(file, field, f"{what} make {count:,} runs; at most {MAX_RUNS:,} can "
                         "be planned (split the study into several sweeps)")


def _base(spec: SweepFile, file: Path) -> tuple[Path, dict[str, Any]]:
    """The base scenario (its file, absolute: workers may run elsewhere) with ``[set]``."""
    base_file = resolve("scenarios", spec.base, base=file.parent, file=file,
                        field="base").resolve()
    base = read_toml(base_file)
    scenario_from_dict(copy.deepcopy(base), source=base_file)  # the base itself must be valid
    fixed = flatten(spec.set)
    for p, v in fixed.items():
        set_path(base, p, v, file=file, field=f"set.{p}")
    _validate(copy.deepcopy(base), base_file, file, fixed, {p: f"set.{p}" for p in fixed})
    return base_file, base


def _axes(spec: SweepFile, file: Path) -> tuple[dict[str, list[Any]], list[dict[str, Any]]]:
    """The ``[axes]`` (path -> values) and the explicit ``[[runs]]`` points."""
    axes = {p: axis_values(v, file=file, field=f"axes.{p}") for p, v in flatten(spec.axes).items()}
    points = [flatten(r) for r in spec.runs] or [{}]
    run_keys = list(dict.fromkeys(k for pt in points for k in pt))
    for p in [*axes, *run_keys]:
        if p == "seed" or p.startswith("seed."):
            raise InputError(file, "axes.seed" if p in axes else "runs", "vary seeds with `seeds`")
    both = set(axes) & set(run_keys)
    if both:
        raise InputError(file, f"axes.{sorted(both)[0]}", "is also set in [[runs]]")
    return axes, points


def _seeds(spec: SweepFile, base: dict[str, Any], base_file: Path, file: Path) -> list[int]:
    """The seeds: the base scenario's, a count from it, or a list; each within the store's
    signed 64-bit column."""
    base_seed = scenario_from_dict(copy.deepcopy(base), source=base_file).seed
    if spec.seeds is None:
        seeds = [base_seed]
    elif isinstance(spec.seeds, int):
        seeds = [base_seed + i for i in range(spec.seeds)]
    else:
        seeds = list(spec.seeds)
    if max(seeds) > MAX_SEED:
        raise InputError(file, "seeds", f"seeds run up to {max(seeds)}: a seed must be at most "
                         f"2^63 - 1 = {MAX_SEED} (stored as a signed 64-bit integer; base "
                         f"seed {base_seed})")
    return seeds


class Expansion:
    """The runs of a sweep as its points are added: validated, de-duplicated, checked
    (used by :func:`load_sweep` and by ``uamsim compare``, whose ``file`` is ``--vary``)."""

    def __init__(self, file: object, base_file: Path | None, base: dict[str, Any],
                 stages: list[str], varied: list[str], check: bool, catalog: Catalog) -> None:
        self.file, self.base_file, self.base = file, base_file, base
        self.stages, self.varied, self.check = stages, varied, check
        self.catalog = catalog
        self.runs: list[RunSpec] = []
        self.duplicates = 0
        self._seen: set[str] = set()
        self._checked: set[str] = set()

    def add(self, values: dict[str, Any], fields: dict[str, str], seed: int,
            folder: str | None = None) -> str:
        """Add the run of ``values`` (dotted path -> value, each blamed on ``fields[path]``)
        and ``seed``, in ``runs/<folder>`` (default: its hash); returns its hash (a run that
        resolves to a scenario already added is not added twice)."""
        data = copy.deepcopy(self.base)
        for p, v in values.items():
            set_path(data, p, v, file=self.file, field=fields[p])
        data["seed"] = seed
        sc = _validate(data, self.base_file, self.file, values, fields)
        text = sc.to_toml()
        h = run_hash(text)
        if h in self._seen:
            self.duplicates += 1
            return h
        self._seen.add(h)
        if self.check:
            _check(sc, text, self.stages, self.file, values, self._checked, self.catalog)
        dumped = sc.model_dump(mode="json")
        params = {p: get_path(dumped, p) for p in self.varied}
        self.runs.append(RunSpec(h, len(self.runs), sc.seed, params, text, folder))
        return h


def _validate(data: dict[str, Any], base_file: Path | None, file: object, values: dict[str, Any],
              fields: dict[str, str]) -> Scenario:
    try:
        return scenario_from_dict(data, source=base_file)
    except InputError as exc:
        where = exc.field or ""
        for p in sorted(values, key=len, reverse=True):
            if where == p or where.startswith(p + ".") or where.startswith(p + "[") \
                    or p.startswith(where + ".") or not where:
                raise InputError(file, fields[p], f"value {values[p]!r}: {exc.problem}"
                                 + (f" (scenario field {where})" if where and where != p else "")
                                 ) from None
        point = ", ".join(f"{p} = {v!r}" for p, v in values.items())
        raise InputError(file, None, f"the run with {point}: {exc}") from None


def _check(sc: Scenario, text: str, stages: list[str], file: object, values: dict[str, Any],
           checked: set[str], catalog: Catalog) -> None:
    """Run the stages' checks once per scenario apart from its seed (checks read files only)."""
    key = re.sub(r"^seed = \d+\n", "", text, count=1, flags=re.MULTILINE)  # top-level seed
    if key in checked:
        return
    checked.add(key)
    for name in stages:
        try:
            pipeline.stage_module(name, catalog).check(sc)
        except InputError as exc:
            point = ", ".join(f"{p} = {v!r}" for p, v in values.items()) or "the base scenario"
            raise InputError(file, None, f"run with {point}: stage {name}: {exc}") from None
