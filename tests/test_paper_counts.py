"""The headline counts in README.md and docs/performance.md are those of the packaged paper
scenario today: a change to traffic, dilation or vehicle that moves a count fails here until
``python docs/paper_counts.py --write`` regenerates the documentation."""

from __future__ import annotations

import importlib.util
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
