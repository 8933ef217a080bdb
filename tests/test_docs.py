"""The documentation keeps working: the tutorial's code runs, the README stays a front page."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", page.read_text(encoding="utf-8"), re.S | re.M)


@pytest.mark.slow
def test_tutorial_code_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    """Every code block of docs/tutorial.md, in order, in one namespace, from an empty folder
    (as a reader would run them); then what it printed and wrote is checked."""
    blocks = python_blocks(ROOT / "docs" / "tutorial.md")
    assert len(blocks) >= 8
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for i, code in enumerate(blocks):
        exec(compile(code, f"docs/tutorial.md, block {i + 1}", "exec"), namespace)  # noqa: S102
    out = capsys.readouterr().out
    assert "cannot read 'fast' as a speed" in out
    assert re.search(r"\d+ of \d+ missions feasible", out)
    assert out.rstrip().endswith("True")  # stage by stage == run_pipeline
    for name in ("runs/tutorial/report/index.html", "runs/tutorial/mission_results.parquet",
                 "mission_profile.png", "energy_vs_range.svg"):
        assert (tmp_path / name).is_file(), name


def test_readme_is_a_front_page() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.encode("utf-8")) <= 8 * 1024
    # the two set-up commands every user and CI rely on
    assert 'pip install . && uamsim run' in readme
    assert 'pip install ".[test]" && pytest' in readme
    for page in re.findall(r"\]\((docs/[^)#]+)", readme):  # its links to the docs resolve
        assert (ROOT / page).is_file(), page


def test_getting_started_lists_every_command() -> None:
    """The Commands table of docs/getting-started.md has a row for every command of the CLI."""
    import typer.main

    from uamsim.cli import app

    page = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    table = page[page.index("## Commands"):]
    table = table[:table.index("\n\n", table.index("| --- |"))]
    listed = set(re.findall(r"^\| `uamsim ([\w-]+)", table, re.M))
    commands = set(typer.main.get_command(app).commands)
    assert commands - listed == set(), "commands missing from the getting-started table"


_OWN_DIRS = ("solver", "performance", "traffic", "dilation", "report", "sweep", "tracks",
             "vehicles", "export", "data", "planning", "terminal", "benchmarks", "docs",
             "tests")


def test_paths_named_in_the_code_exist() -> None:
    """A file of this repository named in a docstring or comment (``solver/evaluate.py``,
    ``docs/reliability.md``) exists, relative to src/uamsim, to the naming module's package,
    or its parent, or to the repository (paths into other repositories are left alone)."""
    src = ROOT / "src" / "uamsim"
    dirs = "|".join(_OWN_DIRS)
    pattern = re.compile(rf"(?<![\w./-])((?:{dirs})/[\w/.-]*\w\.(?:py|md|toml))")
    missing = []
    for path in sorted(src.rglob("*.py")):
        for name in pattern.findall(path.read_text(encoding="utf-8")):
            if not any((base / name).exists()
                       for base in (src, path.parent, path.parent.parent, ROOT)):
                missing.append(f"{path.relative_to(ROOT)}: {name}")
    assert missing == []
