"""Algorithms are found through entry points: a package put on the path with an entry point in
the ``uamsim.avoidance`` group adds an avoidance method without any edit of uamsim. The package
here is the example of docs/traffic_alternatives.md, installed as a real distribution (its code,
a dist-info with METADATA and entry_points.txt) and found by importlib.metadata."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error, invoke

from uamsim import algorithms
from uamsim.errors import InputError
from uamsim.scenario import scenario_from_dict
from uamsim.traffic import registry, simulate, stage

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "traffic_alternatives.md"


def example_code() -> str:
    """The plug-in of the docs: the first Python block of its section."""
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("## Adding an algorithm from your own package"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def install(folder: Path, name: str, code: str, entry: str, group: str = "uamsim.avoidance"):
    """A distribution ``name`` in ``folder``: its package and a dist-info declaring ``entry``."""
    pkg = folder / name
    pkg.mkdir()
    (pkg / "__init__.py").write_text(code)
    info = folder / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{group}]\n{entry}\n")


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    install(tmp_path, "uamsim_swerve", example_code(), "swerve = uamsim_swerve:Swerve")
    install(tmp_path, "uamsim_broken", "raise ImportError('no such thing')\n",
            "broken = uamsim_broken:Broken")
    install(tmp_path, "uamsim_shapeless", "class Shapeless:\n    Options = None\n",
            "shapeless = uamsim_shapeless:Shapeless")
    monkeypatch.syspath_prepend(str(tmp_path))
    algorithms.refresh()
    yield tmp_path
    monkeypatch.undo()
    for mod in ("uamsim_swerve", "uamsim_broken", "uamsim_shapeless"):
        sys.modules.pop(mod, None)
    algorithms.refresh()


def scenario(**traffic):
    return scenario_from_dict({"name": "p", "seed": 3, "airspace": {"width": "20 km"},
                               "traffic": {"level": {"n_agents": 8},
                                           "stop": {"valid_flights": 8}, **traffic}})


def test_the_docs_example_is_found_and_flies(plugin):
    assert "swerve" in algorithms.names("avoidance")
    sc = scenario(avoidance="swerve", swerve={"angle": "20 deg"})
    stage.check(sc)
    opts = registry.options("avoidance", "swerve", sc)
    assert opts.angle == pytest.approx(np.radians(20))
    # written back into the resolved scenario as it was given, and read again from it
    assert "[traffic.swerve]" in sc.to_toml()
    again = scenario_from_dict(__import__("tomllib").loads(sc.to_toml()))
    assert again.traffic.algorithm_options == {"swerve": {"angle": "20 deg"}}
    swerved = simulate(sc, backend="numpy").trajectories
    plain = simulate(scenario(avoidance="straight"), backend="numpy").trajectories
    assert not swerved.equals(plain)
    # the envelope applies to it as to every method: never below the Cora's 45.5 m/s
    env = simulate(scenario(avoidance="swerve", envelope="vehicle", v_max=50.0),
                   backend="numpy").trajectories
    for _, f in env.groupby("flight_id"):
        assert np.hypot(f.vx, f.vy).to_numpy()[:-1].min(initial=np.inf) > 45.5


def test_its_options_are_validated_by_its_own_model(plugin, tmp_path):
    with pytest.raises(InputError, match="traffic.swerve.angle"):
        stage.check(scenario(avoidance="swerve", swerve={"angle": "fast"}))
    with pytest.raises(InputError, match="traffic.swerve.wobble: unknown field"):
        stage.check(scenario(avoidance="swerve", swerve={"wobble": 1}))
    # through the CLI: one line, exit 2, nothing written
    path = tmp_path / "bad.toml"
    path.write_text('[traffic]\navoidance = "swerve"\n[traffic.swerve]\nangle = "fast"\n')
    out = tmp_path / "run"
    assert_one_line_error(invoke("traffic", str(path), "-o", str(out)), "traffic.swerve.angle")
    assert not out.exists()


def test_broken_plugins_are_named(plugin):
    with pytest.raises(InputError, match="broken.*does not load: ImportError: no such thing"):
        stage.check(scenario(avoidance="broken"))
    with pytest.raises(InputError, match="has no Options model"):
        stage.check(scenario(avoidance="shapeless"))


def test_a_table_for_an_unknown_algorithm_is_an_unknown_field():
    with pytest.raises(InputError, match="traffic.swerve: unknown field"):
        scenario(swerve={"angle": 1})


def test_a_class_without_the_interface_is_refused(plugin):
    class NoResolve:
        Options = algorithms.load("avoidance", "straight").Options

        def __init__(self, options, context):
            pass

    algorithms.register("avoidance", "no_resolve", NoResolve)
    try:
        with pytest.raises(InputError, match="does not provide the Avoidance interface"):
            simulate(scenario(avoidance="no_resolve"))
    finally:
        algorithms.unregister("avoidance", "no_resolve")


def test_the_scenario_imports_no_traffic_code():
    """Layering: the scenario (below the stages) names algorithms from the registry's metadata;
    it imports nothing of uamsim.traffic, not even inside a function."""
    tree = ast.parse((ROOT / "src" / "uamsim" / "scenario.py").read_text(encoding="utf-8"))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not [m for m in imported if m and m.startswith("uamsim.traffic")]


def test_every_builtin_algorithm_is_an_entry_point():
    """uamsim's own classes are declared in its pyproject.toml, each of the kind it claims."""
    from uamsim.traffic.interfaces import (
        AccessControl,
        AirspaceStructure,
        Avoidance,
        PlannedAccess,
        Planner,
    )

    kinds = {"access": (AccessControl, PlannedAccess), "avoidance": (Avoidance,),
             "structure": (AirspaceStructure,), "planner": (Planner,)}
    for kind, protocols in kinds.items():
        for name in algorithms.names(kind):
            cls = algorithms.load(kind, name)
            assert cls.__module__.startswith("uamsim.")
            assert any(all(hasattr(cls, m) for m in _members(p)) for p in protocols), name


def _members(protocol: type) -> list[str]:
    return [m for m in protocol.__dict__ if not m.startswith("_")
            and callable(getattr(protocol, m, None))]


def test_planner_options_have_their_own_tables_and_old_files_still_read():
    sc = scenario_from_dict({"traffic": {"strategic": {"planner": "sipp", "cell_size": "450 m",
                                                       "lookahead": "30 s"}}})
    assert sc.traffic.sipp.cell_size == 450.0 and sc.traffic.local.lookahead == 30.0
    assert "cell_size" not in sc.traffic.strategic.model_dump()
    assert "[traffic.sipp]" in sc.to_toml()
    with pytest.raises(InputError, match="cell_size is given in .traffic.strategic. and in"):
        scenario_from_dict({"traffic": {"strategic": {"cell_size": 400},
                                        "sipp": {"cell_size": 450}}})


def test_missing_package_metadata_is_one_line(tmp_path, monkeypatch):
    # an install whose entry points are gone (stale metadata): the scenario's name checks
    # cannot list the algorithms; one line saying to reinstall, exit 2, nothing written
    monkeypatch.setattr(algorithms, "_entry_points", lambda kind: {})
    path = tmp_path / "s.toml"
    path.write_text('[traffic]\navoidance = "mvp"\n')
    out = tmp_path / "run"
    assert_one_line_error(invoke("traffic", str(path), "-o", str(out)), str(path),
                          "entry points are installed", "pip install -e .")
    assert not out.exists()


def test_the_typed_option_tables_are_the_builtin_algorithms():
    # a plug-in named like another [traffic] field (level, terminal, dt ...) must not be
    # validated against that field: the typed option tables are exactly the built-ins'
    from pydantic import BaseModel

    from uamsim.scenario import ALGORITHM_SECTIONS, Traffic

    builtin = {n for kind in ("access", "avoidance", "structure", "planner")
               for n in algorithms.names(kind)}
    typed = {n for n, f in Traffic.model_fields.items() if n in builtin
             and isinstance(f.annotation, type) and issubclass(f.annotation, BaseModel)}
    assert typed == set(ALGORITHM_SECTIONS)
