"""The headline counts in README.md and docs/performance.md are those of the packaged paper
scenario today: a change to traffic, dilation or vehicle that moves a count fails here until
``python docs/paper_counts.py --write`` regenerates the documentation."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "docs" / "paper_counts.py"


@pytest.fixture(scope="module")
def paper_counts():
    spec = importlib.util.spec_from_file_location("paper_counts", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_documented_counts_are_the_paper_run(paper_counts):
    counts = paper_counts.paper_counts()
    expected = paper_counts.block(paper_counts.counts_markdown(counts))
    for path in paper_counts.FILES:
        assert paper_counts.current_block(path) == expected, (
            f"{path.name}: the paper-run counts changed; run python docs/paper_counts.py --write")
    # both readings of the paper's mission are flown, on the same traffic
    assert counts["uber_elevate"]["missions"] == counts["sarkar2021_code"]["missions"] > 200
    figures = paper_counts.block(paper_counts.figures_markdown(counts),
                                 paper_counts.FIGURES_BEGIN, paper_counts.FIGURES_END)
    assert paper_counts.current_block(paper_counts.FIGURES_FILE, paper_counts.FIGURES_BEGIN,
                                      paper_counts.FIGURES_END) == figures, (
        "docs/performance.md: the paper-run figures changed; run python docs/paper_counts.py "
        "--write")
    check_figures(counts)
    conditions = paper_counts.vehicle_conditions()
    assert paper_counts.current_block(
        paper_counts.FIGURES_FILE, paper_counts.CONDITIONS_BEGIN, paper_counts.CONDITIONS_END
    ) == paper_counts.block(paper_counts.conditions_markdown(conditions),
                            paper_counts.CONDITIONS_BEGIN, paper_counts.CONDITIONS_END), (
        "docs/performance.md: the vehicle's conditions changed; run python "
        "docs/paper_counts.py --write")
    check_conditions(conditions, counts["sarkar2021_code"]["missions_figures"]["stall_speed"])


def check_conditions(rows: list[dict], v_stall_1500ft: float) -> None:
    """Level, unaccelerated wing-borne flight: L = W, so C_L / C_L,max = (v_stall / v)^2 at the
    same density and the stall margin is 1 - (v_stall / v)^2 (thrust line's angle neglected,
    as the model does): 1.2 v_stall gives 1 - 1/1.44 = 0.30556. Hovering, the wing is off."""
    def by(prefix: str) -> dict:
        (row,) = (r for r in rows if r["label"].startswith(prefix))
        return row

    assert by("1.2 v_stall")["margin_stall"] == pytest.approx(1 - 1 / 1.44, abs=1e-4)
    cruise = by("110 mph")
    assert cruise["margin_stall"] == pytest.approx(1 - (v_stall_1500ft / cruise["speed"]) ** 2,
                                                   abs=1e-4)
    hover, climb = by("hover, sea level"), by("hover climb 500 ft/min")
    assert hover["forward_throttle"] == 0 and math.isnan(hover["margin_stall"])
    # climbing at 500 ft/min = 2.54 m/s adds T V_c (and more current) to the hover's power
    assert climb["power"] > hover["power"] and climb["lift_throttle"] > hover["lift_throttle"]
    for r in rows:
        if "hover" not in r["label"]:
            assert r["lift_throttle"] == 0 and r["forward_throttle"] > 0   # lift rotors stopped


def check_figures(counts: dict) -> None:
    """The figures the prose quotes obey the rules that produce them (not numbers copied from
    a run: relations that hold whatever the counts are)."""
    for name in ("uber_elevate", "sarkar2021_code"):
        f = counts[name]["missions_figures"]
        # reserve rule (performance/reserve.py): a mission passes iff the energy above the floor
        # at its end flies the reserve, E_start - E_used - E_floor >= drain x time, i.e. iff
        # E_used <= budget = E_start - E_floor - reserve energy
        assert f["budget"] == pytest.approx(f["start"] - f["floor"] - f["reserve"])
        assert f["energy_passed_max"] <= f["budget"] + 1e-6
        if f["energy_short_min"] is not None:
            assert f["energy_short_min"] > f["budget"] - 1e-6
        # the reserve's energy is its power for its time plus the pack's loss I^2 R >= 0, a few
        # per cent of P (I^2 R / P = P R / V^2): 73 kW x 20 min = 24.4 kWh and a little more
        p_t = f["reserve_power_kw"] * f["reserve_time_min"] / 60
        assert p_t <= f["reserve"] <= 1.1 * p_t
        lo, mean, hi = f["range"]
        assert lo <= mean <= hi
        # a mission failing `reserve` flew every segment: its range is within the missions'
        if f["shortest_short"] is not None:
            assert lo <= f["shortest_short"] <= hi
        rows = {r[0]: r for r in counts[name]["segments_figures"]}
        # each mission's first failure is one infeasible segment of that kind (a `reserve`
        # failure is the mission's, after a feasible last segment)
        for kind, reason, n in counts[name]["fails"]:
            flown, feasible = int(rows[kind][1]), int(rows[kind][2])
            assert n <= flown - feasible if reason != "reserve" else kind == "hover_descent"
        for r in rows.values():
            if r[4] != "–":  # a feasible segment's binding margin is >= 0, min <= median <= max
                lo_m, med, hi_m = (float(x) for x in r[4].split(" / "))
                assert 0 <= lo_m <= med <= hi_m, r
    # v_stall ∝ 1/sqrt(rho): Table 4 takes it at 300 ft, the authors' profile and the cruise
    # at 1500 ft. ISA: T = 288.15 - 0.0065 h, rho = 1.225 (T/288.15)^4.2559;
    # 300 ft = 91.44 m: T 287.556 K, rho 1.21428; 1500 ft = 457.2 m: T 285.178 K, rho 1.17209;
    # ratio sqrt(1.21428 / 1.17209) = 1.01784
    t4 = counts["uber_elevate"]["missions_figures"]
    auth = counts["sarkar2021_code"]["missions_figures"]
    assert auth["stall_speed"] / t4["stall_speed"] == pytest.approx(1.01784, rel=1e-3)
    assert auth["stall_speed"] == pytest.approx(t4["stall_1500ft"], rel=1e-9)


SENSITIVITY_SCRIPT = SCRIPT.parent / "paper_sensitivity.py"


@pytest.mark.slow
def test_documented_sensitivity_figures_are_the_paper_run():
    """docs/sensitivity.md's study and docs/performance.md's one-at-a-time edits are those of
    the packaged paper run today (python docs/paper_sensitivity.py --write regenerates them),
    and the pages' claim that the edits and the sensitivity's steps agree holds."""
    import re
    import sys

    spec = importlib.util.spec_from_file_location("paper_sensitivity", SENSITIVITY_SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up
    spec.loader.exec_module(module)
    texts = module.blocks()
    for name, path in (module.STUDY, module.EDITS):
        assert module.current_block(name, path) == module.block(name, texts[name]), (
            f"{path.name}: the paper-run sensitivity figures changed; run python "
            "docs/paper_sensitivity.py --write")
    study, edits = texts[module.STUDY[0]], texts[module.EDITS[0]]

    def step(name: str, side: str) -> int:
        line = next(ln for ln in study.splitlines() if f"--inputs {name}`" in ln)
        return int(re.search(rf"\{side}side \(value [^)]*\) (\d+) feasible", line).group(1))

    def edit(label: str) -> int:
        row = next(ln for ln in edits.splitlines() if ln.startswith(f"| {label}"))
        return int(row.split("|")[2])

    assert step("cell_resistance", "+") == edit("cell DC resistance 30")
    assert step("takeoff_mass", "+") == edit("take-off mass +5 %")
    assert step("reserve_time", "+") == edit("reserve 30 min")
    assert step("min_soc", "+") == edit("minimum SOC 0.2")
