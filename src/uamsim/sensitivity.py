"""``uamsim sensitivity``: which vehicle input a run's feasibility verdicts hang on.

Each key input of the vehicle file (:data:`INPUTS`) is moved by -step and +step, one at a time
(one-at-a-time local sensitivity), as a ``[vehicle.overrides]`` edit of the run's vehicle, and
the run's missions are flown again; the verdicts are compared mission by mission with the
baseline (the run's vehicle, re-evaluated the same way). The table (schemas.SENSITIVITY) goes
to RUN_DIR/sensitivity.parquet; the report draws it as a tornado chart (report/sensitivity.py).

Missions: the run's segments.parquet. The profile writes its speeds in multiples of the stall
speed, so a variant whose stall speed differs (take-off mass, C_L,max) would fly other speeds
under the same procedure: those variants are dilated again from the run's flights and
trajectories with the same seed (the draws depend only on seed and mission id, so they are the
same missions at the variant's speeds) - as a sweep over ``vehicle.overrides`` would. With
``fixed_missions`` every variant flies segments.parquet as it is.

The input list is data (:data:`INPUTS`, dotted paths with labels); ``{lift}`` and ``{forward}``
in a path stand for the vehicle's lift and forward rotor group names. Baseline values are read
from the validated vehicle (SI); the variants are edits of the vehicle file's dict
(uamsim.vehicles.overrides), so what the model derives (a pack of cells' energy and
resistance, design thrust, motor sizing, stall speed) follows. A value the file leaves to a
rule (``nominal_voltage = "min_soc_bus"``, a continuous current rating left to the design
point) is resolved to the number the powertrain computes, and the variants set that number
moved (a note says so); other rules (keywords) are skipped. An input the vehicle file lacks
(no wing, no forward group, value unset or zero) or a pack quantity derived from its cells is
skipped with a message.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from rich.console import Console
from rich.table import Table

from uamsim.dilation.air import HotDay
from uamsim.dilation.dilate import dilate
from uamsim.dilation.profile import Profile, stall_speed_of
from uamsim.dilation.stage import conditions_of, profile_of
from uamsim.dilation.stage import vehicle_of as dilation_vehicle
from uamsim.errors import InputError
from uamsim.io import read_json, read_table, write_table
from uamsim.performance.solver.evaluate import evaluate
from uamsim.performance.solver.powertrain import powertrain
from uamsim.performance.stage import vehicle_file_of, vehicle_hash
from uamsim.scenario import Scenario
from uamsim.schemas import SENSITIVITY, conform
from uamsim.vehicles import Vehicle, VehicleFile
from uamsim.vehicles.overrides import PathError, apply_overrides, settable, value_at

OUTPUT = "sensitivity.parquet"
DEFAULT_STEP = 0.10


@dataclass(frozen=True)
class Input:
    """One key input: dotted paths into the vehicle file, scaled together where present.

    ``scale="loss"`` moves the loss 1 - value instead of the value (efficiencies near 1, where
    +10 % of the value would exceed 1): +step means 10 % more loss. ``resolved``: for a value
    the file leaves to a rule (a keyword such as ``"min_soc_bus"``, or unset with a default the
    powertrain computes), the attribute of the path's rotor group in
    :class:`~uamsim.performance.solver.powertrain.GroupModel` that holds the number the rule
    gives; the variants set that number moved by the step.
    """

    name: str
    label: str
    paths: tuple[str, ...]
    scale: Literal["value", "loss"] = "value"
    resolved: str | None = None


#: The key inputs, in display order. Keep this the one list (add or re-point entries here).
#: Take-off mass scales the empty mass and the payload with it (the file requires empty +
#: payload <= take-off); the cell's capacity moves the pack's energy at constant pack mass;
#: quantities a pack of cells derives (pack energy, resistance) are moved through the cell.
INPUTS: tuple[Input, ...] = (
    Input("takeoff_mass", "take-off mass", ("mass.takeoff", "mass.empty", "mass.payload")),
    Input("cd0", "zero-lift drag C_D0", ("wing.cd0",)),
    Input("cd_extra", "drag increments C_D,extra", ("wing.cd_extra",)),
    Input("span_efficiency", "span efficiency e (induced drag)", ("wing.span_efficiency",)),
    Input("viscous_lift_drag_factor", "viscous lift-drag factor K",
          ("wing.viscous_lift_drag_factor",)),
    Input("cl_max", "C_L,max", ("wing.cl_max",)),
    Input("drag_area", "body drag area f", ("airframe.drag_area",)),
    Input("cell_resistance", "cell DC resistance", ("battery.cell.dc_resistance",)),
    Input("cell_capacity", "cell capacity (pack energy)", ("battery.cell.capacity",)),
    Input("min_soc", "battery floor (minimum SOC)", ("battery.min_soc",)),
    Input("cutoff_voltage", "cut-off voltage", ("battery.cutoff_voltage",)),
    Input("max_c_rate", "C-rate limit", ("battery.max_c_rate",)),
    Input("reserve_time", "reserve time", ("reserve.time",)),
    Input("lift_motor_losses", "lift motor losses (1 - efficiency)",
          ("rotors.{lift}.motor.efficiency",), scale="loss"),
    Input("forward_motor_losses", "forward motor losses (1 - efficiency)",
          ("rotors.{forward}.motor.efficiency",), scale="loss"),
    Input("lift_motor_voltage", "lift motor sizing voltage",
          ("rotors.{lift}.motor.nominal_voltage",), resolved="sizing_voltage"),
    Input("forward_motor_voltage", "forward motor sizing voltage",
          ("rotors.{forward}.motor.nominal_voltage",), resolved="sizing_voltage"),
    Input("lift_motor_continuous", "lift motor continuous rating",
          ("rotors.{lift}.motor.continuous_current",), resolved="continuous_current"),
    Input("forward_motor_continuous", "forward motor continuous rating",
          ("rotors.{forward}.motor.continuous_current",), resolved="continuous_current"),
    Input("peak_current_ratio", "motor peak / continuous current",
          ("rotors.{lift}.motor.peak_current_ratio",
           "rotors.{forward}.motor.peak_current_ratio")),
    Input("lift_blade_cd0", "lift rotor blade C_d0", ("rotors.{lift}.blade_cd0",)),
    Input("propeller_figure_of_merit", "propeller figure of merit",
          ("rotors.{forward}.figure_of_merit",)),
    Input("propeller_design_thrust", "propeller design thrust",
          ("rotors.{forward}.design_thrust",)),
    Input("windmill_drag", "propeller windmill drag",
          ("rotors.{forward}.windmill_drag_coefficient",)),
    Input("avionics_power", "avionics power", ("loads.avionics_power",)),
)


def parse_step(text: str) -> float:
    """A step in percent (``"10%"``) as a fraction (0.1).

    The ``%`` is required: a bare ``10`` (or ``0.1``) could mean either 10 % or a fraction,
    and reading 0.1 as 0.1 % would silently study a step a hundred times too small. Steps of
    100 % or more are allowed (``900%``: ten times the value); the -step side is then skipped
    for inputs that must stay positive.
    """
    raw = str(text).strip()
    if not raw.endswith("%"):
        raise InputError("--step", None, f"{raw!r} has no %: write the step as a percentage, "
                         "e.g. 10% (a bare number could mean 10 % or a fraction)")
    try:
        pct = float(raw[:-1].strip())
    except ValueError:
        raise InputError("--step", None, f"cannot read {raw!r} as a percentage (write e.g. "
                         "10%)") from None
    if not math.isfinite(pct) or pct <= 0:
        raise InputError("--step", None, f"must be a positive percentage (got {raw})")
    return pct / 100.0


def select_inputs(names: Sequence[str] | None) -> list[Input]:
    """The inputs named (by name or dotted path; comma-separated items allowed), or all.

    A dotted path not in :data:`INPUTS` is taken as an input of its own (labelled by its path).
    """
    if not names:
        return list(INPUTS)
    by_key = {i.name: i for i in INPUTS} | {p: i for i in INPUTS for p in i.paths}
    out: list[Input] = []
    for item in (s.strip() for n in names for s in n.split(",")):
        if not item:
            continue
        inp = by_key.get(item)
        if inp is None and "." in item:
            inp = Input(item, item, (item,))
        if inp is None:
            raise InputError("--inputs", item, "unknown input (known: "
                             f"{', '.join(i.name for i in INPUTS)}, or a dotted path into the "
                             "vehicle file)")
        if inp not in out:
            out.append(inp)
    if not out:
        raise InputError("--inputs", None, "no input named")
    return out


@dataclass(frozen=True)
class Applied:
    """An input resolved on one vehicle: the paths it has and their baseline values (SI);
    ``note`` says how a value left to a rule was resolved."""

    input: Input
    paths: tuple[str, ...]
    base: tuple[float, ...]
    note: str = ""

    def overrides(self, direction: int, step: float) -> dict[str, float]:
        """The ``[vehicle.overrides]`` moving this input by ``direction`` x ``step``."""
        f = 1.0 + direction * step
        if self.input.scale == "loss":
            return {p: 1.0 - (1.0 - b) * f for p, b in zip(self.paths, self.base, strict=True)}
        return {p: b * f for p, b in zip(self.paths, self.base, strict=True)}


def _resolved(inp: Input, template: str, vehicle: Vehicle) -> float:
    """The number a rule gives for ``template``'s rotor group (``inp.resolved``)."""
    pt = powertrain(vehicle)
    group = pt.lift if "{lift}" in template else pt.forward
    return float(getattr(group, str(inp.resolved)))


def resolve_input(inp: Input, vf: VehicleFile) -> Applied | str:
    """The input on this vehicle file, or why it does not apply (a message).

    Values are read from the validated vehicle (SI); whether a path may be set, from the file
    (a pack of cells' derived quantities may not). A path whose rotor group the vehicle lacks is
    left out; the input applies if any of its paths does.
    """
    vehicle = vf.vehicle
    groups = {"lift": vehicle.lift_group.name,
              "forward": vehicle.forward_group.name if vehicle.forward_group else None}
    paths, base, why, notes = [], [], [], []
    for template in inp.paths:
        if "{forward}" in template and groups["forward"] is None:
            why.append(f"{inp.name}: the vehicle has no forward rotor group")
            continue
        path = template.format(**groups)
        try:
            settable(vf.data, path)
            value = value_at(vehicle, path)
        except PathError as exc:
            if exc.absent or exc.derived:
                why.append(f"{inp.name}: {exc}")
                continue
            raise InputError("--inputs", inp.name, str(exc)) from None
        if inp.resolved is not None and (value is None or isinstance(value, str)):
            rule = repr(value) if isinstance(value, str) else "unset (the model's default)"
            value = _resolved(inp, template, vehicle)
            notes.append(f"{path} is {rule}: resolved to {value:.6g} (SI) on this vehicle "
                         f"({inp.resolved}); the variants set that number moved")
        if value is None:
            why.append(f"{inp.name}: the vehicle file does not set {path}")
            continue
        if isinstance(value, str):
            why.append(f"{inp.name}: {path} is {value!r}, a rule rather than a number (set a "
                       "number with [vehicle.overrides] to study it)")
            continue
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError("--inputs", inp.name, f"{path} is not a number ({value!r})")
        paths.append(path)
        base.append(float(value))
    if not paths:
        return why[0] if why else f"{inp.name}: no path applies"
    moved = base[0] if inp.scale == "value" else 1.0 - base[0]
    if moved == 0:
        return f"{inp.name}: {paths[0]} is 0 (moving it by a percentage changes nothing)"
    return Applied(inp, tuple(paths), tuple(base), "; ".join(f"{inp.name}: {n}" for n in notes))


# ---------------------------------------------------------------- flying the variants
class Missions:
    """Where a variant's missions come from: segments.parquet, or - when the variant's stall
    speed differs from the one the run was dilated with - the run's flights and trajectories
    dilated again at that stall speed (cached per stall speed), on the run's day, in its wind
    and with the envelope the traffic flew (the baseline vehicle's: the traffic is not flown
    again per variant, so a variant's turns keep the baseline's timing)."""

    def __init__(self, sc: Scenario, run_dir: Path, segments: pd.DataFrame,
                 fixed: bool) -> None:
        self.sc, self.run_dir, self.segments = sc, Path(run_dir), segments
        self.note = ""
        self.profile: Profile | None = None
        self.stall: float | None = None
        self._tables: tuple[pd.DataFrame, pd.DataFrame] | None = None
        self._cache: dict[float, pd.DataFrame] = {}
        if fixed:
            return
        profile = profile_of(sc)
        if not profile.uses_stall_speed:
            return
        needed = [self.run_dir / n for n in ("flights.parquet", "trajectories.parquet")]
        if not all(p.is_file() for p in needed):
            self.note = ("the run has no flights or trajectories table: every variant flies "
                         "segments.parquet (a variant with another stall speed flies the "
                         "baseline's speeds)")
            return
        self.profile = profile
        self.stall = stall_speed_of(dilation_vehicle(sc, profile), profile)

    def of(self, vehicle: Vehicle) -> tuple[pd.DataFrame, str]:
        """(segments for this vehicle, "run" or "re-dilated")."""
        if self.profile is None or self.stall is None:
            return self.segments, "run"
        dt = self.sc.weather.temperature_offset  # the stall speed in the day's air, as dilated
        vs = stall_speed_of(HotDay(vehicle, dt) if dt != 0.0 else vehicle, self.profile)
        if vs is None or math.isclose(vs, self.stall, rel_tol=1e-12):
            return self.segments, "run"
        if vs not in self._cache:
            if self._tables is None:
                self._tables = (read_table(self.run_dir / "flights.parquet"),
                                read_table(self.run_dir / "trajectories.parquet"))
            flights, trajectories = self._tables
            d = self.sc.dilation
            seed = self.sc.seed if d.seed is None else d.seed  # as the dilation stage does
            wind, envelope = conditions_of(self.sc)  # the run's wind and envelope, as dilated
            self._cache[vs] = dilate(trajectories, flights, self.profile, vs, seed,
                                     tolerance=d.merge_tolerance, randomize=d.randomize,
                                     mode=d.mode, wind=wind, envelope=envelope).segments
        return self._cache[vs], "re-dilated"


def _counts(values: pd.Series) -> str:
    """JSON object of value -> count (sorted by count, then name), empty strings left out."""
    s = values.astype(str)
    counts = s[s != ""].value_counts()
    pairs = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
    return json.dumps({k: int(v) for k, v in pairs})


def verdicts(vehicle: Vehicle, segments: pd.DataFrame, sc: Scenario,
             source: object) -> pd.DataFrame:
    """Mission results of ``segments`` flown on ``vehicle``, indexed by mission id."""
    res = evaluate(segments, vehicle, sc.evaluation, source=source,
                   temperature_offset=sc.weather.temperature_offset)  # the day the run flew
    return res.mission_results.set_index("mission_id").sort_index()


def compare(base: pd.DataFrame, var: pd.DataFrame) -> dict[str, object]:
    """A variant's verdicts against the baseline's, mission by mission.

    A mission the variant lacks (its dilation dropped it) counts as infeasible. energy_change:
    relative change of the energy summed over the missions feasible in both.
    """
    ok_b = base["feasible"].astype(bool)
    ok_v = var["feasible"].astype(bool).reindex(base.index, fill_value=False)
    both = ok_b & ok_v
    e_b = float(base.loc[both, "energy_used"].sum())
    e_v = float(var["energy_used"].reindex(base.index)[both].sum())
    binding = _counts(var["binding_limit"]) if "binding_limit" in var.columns else "{}"
    return {"feasible": int(ok_v.sum()), "n_missions": int(len(base)),
            "to_feasible": int((~ok_b & ok_v).sum()), "to_infeasible": int((ok_b & ~ok_v).sum()),
            "energy_change": e_v / e_b - 1.0 if e_b > 0 else math.nan,
            "reasons": _counts(var.loc[~var["feasible"].astype(bool), "reason"]),
            "binding_limits": binding}


@dataclass
class SensitivityResult:
    table: pd.DataFrame          # schemas.SENSITIVITY
    skipped: list[str]           # inputs (or directions) not evaluated, and why
    notes: list[str]
    seconds: float
    step: float = DEFAULT_STEP   # the fraction each input moved by
    vehicle: str = ""            # the baseline vehicle's name (and file, below)
    vehicle_file: str = ""


def baseline(sc: Scenario, vehicle_file: str | None = None) -> tuple[Scenario, VehicleFile]:
    """The scenario flown and the baseline vehicle file (with the scenario's overrides):
    the run's, or ``vehicle_file`` (a path or packaged name) with the same overrides."""
    if vehicle_file is not None:
        sc = sc.model_copy(deep=True)
        sc.vehicle.file = vehicle_file
    return sc, vehicle_file_of(sc)


def applicable(base_file: VehicleFile, inputs: Sequence[Input]
               ) -> tuple[list[Applied], list[str]]:
    """(the inputs that apply to the baseline vehicle, why the others do not); none applies:
    InputError listing why (before any mission is flown or anything written)."""
    resolved = [resolve_input(inp, base_file) for inp in inputs]
    found = [a for a in resolved if isinstance(a, Applied)]
    skipped = [a for a in resolved if isinstance(a, str)]
    if not found:
        raise InputError("--inputs", None, f"no input applies to the vehicle "
                         f"{base_file.vehicle.name!r}, nothing to study: {'; '.join(skipped)}")
    return found, skipped


def run_vehicle(run_dir: Path) -> dict[str, str] | None:
    """The vehicle the run's evaluation flew, as summary.json records it (name, file, hash);
    None for a run whose summary has no record of it (an older uamsim, or no evaluation)."""
    path = Path(run_dir) / "summary.json"
    if not path.is_file():
        return None
    section = read_json(path)
    section = section.get("evaluation") if isinstance(section, dict) else None
    if not isinstance(section, dict) or not section.get("vehicle_hash"):
        return None
    return {k: str(section.get(k, "")) for k in ("vehicle", "vehicle_file", "vehicle_hash")}


def _same_vehicle(sc: Scenario, base_file: VehicleFile, run_dir: Path,
                  other: bool) -> tuple[str, list[str]]:
    """The baseline's hash; InputError when the run's own vehicle (no ``--vehicle``) is no
    longer the one its evaluation flew: its verdicts would not be the run's."""
    ident = vehicle_hash(base_file.vehicle)
    flown = run_vehicle(run_dir)
    if flown is None:
        return ident, ["the run does not record the vehicle its evaluation flew (an older "
                       "uamsim): the baseline is the vehicle file as it is now"]
    if other:
        if flown["vehicle_hash"] == ident:
            return ident, []
        return ident, [f"baseline vehicle {base_file.vehicle.name!r} ({sc.vehicle.file}) is "
                       f"not the one the run's evaluation flew ({flown['vehicle']!r}, "
                       f"{flown['vehicle_file']})"]
    if flown["vehicle_hash"] != ident:
        raise InputError(sc.vehicle.file, None, "differs from the vehicle the run's "
                         f"evaluation flew (id {flown['vehicle_hash']}, now {ident}: the file, "
                         "a cell file it names or the scenario's vehicle.overrides changed "
                         "since): the baseline would not be the run's verdicts. Run `uamsim "
                         f"evaluate {run_dir}` again first, or pass --vehicle to study it as "
                         "another vehicle")
    return ident, []


def sensitivity(sc: Scenario, run_dir: Path, *, step: float = DEFAULT_STEP,
                inputs: Sequence[Input] | None = None, vehicle_file: str | None = None,
                fixed_missions: bool = False) -> SensitivityResult:
    """Fly the run's missions with each input moved by -step and +step (writes nothing).

    ``sc``: the run's scenario; its vehicle with its overrides is the baseline (it must be
    the one the run's evaluation flew), or ``vehicle_file`` (a path or packaged name) with the
    same overrides. InputError when no input applies or every variant is refused.
    """
    t0 = time.perf_counter()
    run_dir = Path(run_dir)
    seg_file = run_dir / "segments.parquet"
    segments = read_table(seg_file)
    missions = Missions(sc, run_dir, segments, fixed_missions)  # the run's own stall speed
    sc, base_file = baseline(sc, vehicle_file)
    vehicle = base_file.vehicle
    found, skipped = applicable(base_file, list(inputs) if inputs is not None else INPUTS)
    ident, notes = _same_vehicle(sc, base_file, run_dir, vehicle_file is not None)
    if missions.note:
        notes.append(missions.note)
    base_segments, base_origin = missions.of(vehicle)
    base = verdicts(vehicle, base_segments, sc, seg_file)
    if base_origin != "run":
        notes.append(f"the vehicle's stall speed differs from the one the run was dilated "
                     f"with: its missions (the baseline) are dilated again ({base_origin})")
    rows = [{"input": "baseline", "label": "baseline", "path": "", "direction": 0, "step": 0.0,
             "baseline_value": math.nan, "value": math.nan, "missions": base_origin,
             **compare(base, base)}]
    for applied in found:
        inp = applied.input
        if applied.note:
            notes.append(applied.note)
        for direction in (-1, 1):
            overrides = applied.overrides(direction, step)
            try:
                variant = apply_overrides(base_file, overrides, where="sensitivity",
                                          field=inp.name).vehicle
                segs, origin = missions.of(variant)
                var = verdicts(variant, segs, sc, seg_file)
            except InputError as exc:  # the moved value is outside what the model accepts
                skipped.append(f"{inp.name} {direction * step:+.0%}: {exc.problem}")
                continue
            rows.append({"input": inp.name, "label": inp.label, "path": ", ".join(applied.paths),
                         "direction": direction, "step": step,
                         "baseline_value": applied.base[0],
                         "value": overrides[applied.paths[0]], "missions": origin,
                         **compare(base, var)})
    if len(rows) == 1:
        raise InputError("--step", None, f"every variant was refused by the vehicle model, "
                         f"nothing to study: {'; '.join(skipped)}")
    table = pd.DataFrame(rows)
    table["vehicle"], table["vehicle_file"], table["vehicle_hash"] = \
        vehicle.name, str(sc.vehicle.file), ident
    return SensitivityResult(table[SENSITIVITY.names], skipped, notes,
                             time.perf_counter() - t0, step, vehicle.name, str(sc.vehicle.file))


def write(result: SensitivityResult, run_dir: Path) -> Path:
    """Write the table to RUN_DIR/sensitivity.parquet (atomically)."""
    path = Path(run_dir) / OUTPUT
    write_table(conform(result.table, SENSITIVITY), path)
    return path


def _cell(r: pd.Series) -> str:
    return f"{r['feasible']} (+{r['to_feasible']} / -{r['to_infeasible']})"


def print_table(result: SensitivityResult, console: Console) -> None:
    """The table as the terminal shows it: one line per input, both directions."""
    t = result.table
    base = t[t["direction"] == 0].iloc[0]
    moved = t[t["direction"] != 0]
    step = result.step
    table = Table(title=f"Sensitivity of {result.vehicle} ({result.vehicle_file}): feasible "
                  f"missions of {base['n_missions']} (baseline {base['feasible']}) with each "
                  f"input moved by -/+{step:.0%}; in brackets the verdicts flipped to "
                  "feasible / to infeasible")
    table.add_column("input")
    for head in (f"-{step:.0%}", f"+{step:.0%}", "energy -/+"):
        table.add_column(head, justify="right")
    for _, g in moved.groupby("input", sort=False):
        side = {int(r["direction"]): r for _, r in g.iterrows()}
        energy = ["n/a" if d not in side or not np.isfinite(side[d]["energy_change"])
                  else f"{side[d]['energy_change']:+.1%}" for d in (-1, 1)]
        table.add_row(str(g["input"].iloc[0]),
                      *[_cell(side[d]) if d in side else "skipped" for d in (-1, 1)],
                      " / ".join(energy))
    console.print(table)
