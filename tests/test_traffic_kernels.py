"""The compiled traffic kernels against the NumPy reference: same bits, on random pair sets,
random scenarios and the paper run; the NumPy fallback when numba is missing."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from conftest import make_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from uamsim.errors import InputError
from uamsim.scenario import MVPOptions, load_scenario
from uamsim.traffic import kernels, simulate
from uamsim.traffic.avoidance import mvp
from uamsim.traffic.separation import pair_los

needs_numba = pytest.mark.skipif(not kernels.available(), reason="numba not installed")


def random_states(seed: int, n: int, side: float, clustered: bool = False):
    rng = np.random.default_rng(seed)
    p = rng.uniform(0, side, (n, 2))
    if clustered:  # exact duplicates and head-on pairs: the special cases of the formula
        p[1] = p[0]
        p[3] = p[2] + [3000.0, 0.0]
    ang = rng.uniform(0, 2 * np.pi, n)
    v = 45.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    vd = v + rng.normal(0, 10, (n, 2))
    if clustered:
        v[2], v[3], vd[2], vd[3] = (45, 0), (-45, 0), (45, 0), (-45, 0)
        v[5] = vd[4]  # zero relative velocity
        p[5] = p[4] + [800.0, 0.0]
    return p, v, vd


R, SENSING = 500.0, 5000.0


def reference_mvp(p, v, vd, layer, params):
    pairs = cKDTree(p).query_pairs(SENSING, output_type="ndarray")
    pairs = pairs[layer[pairs[:, 0]] == layer[pairs[:, 1]]]
    own = np.concatenate([pairs[:, 0], pairs[:, 1]])
    intr = np.concatenate([pairs[:, 1], pairs[:, 0]])
    return mvp(p, v, vd, own, intr, R, SENSING, params), pairs


@needs_numba
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 400), side=st.floats(2_000, 60_000),
       lookahead=st.sampled_from([None, 30.0]), past=st.booleans(), layers=st.booleans(),
       clustered=st.booleans())
def test_mvp_and_los_kernels_equal_the_reference(seed, n, side, lookahead, past, layers,
                                                 clustered):
    if clustered and n < 6:
        n = 6
    p, v, vd = random_states(seed, n, side, clustered)
    layer = (np.arange(n) % 2 if layers else np.zeros(n)).astype(np.int32)
    params = MVPOptions(lookahead=lookahead, ignore_past_cpa=past)
    ref, pairs = reference_mvp(p, v, vd, layer, params)
    grid = kernels.build_grid(p[:, 0], p[:, 1], SENSING, 2)
    got = kernels.mvp(grid, p, v, vd, layer, R, SENSING, params, parallel=False)
    np.testing.assert_array_equal(got, ref)  # bit for bit
    # the multi-threaded variant (used from kernels.PARALLEL_MIN agents on) likewise
    np.testing.assert_array_equal(kernels.mvp(grid, p, v, vd, layer, R, SENSING, params,
                                              parallel=True), ref)
    # losses of separation during a step of 10 s, flying the resolved velocities
    near = 500.0 + 2 * 45.0 * 10.0
    pairs = cKDTree(p).query_pairs(near, output_type="ndarray")
    pairs = pairs[layer[pairs[:, 0]] == layer[pairs[:, 1]]]
    a = pair_los(p[:, 0], p[:, 1], ref[:, 0], ref[:, 1], pairs[:, 0], pairs[:, 1], 10.0, 500.0,
                 near)
    b = kernels.los(p, got, layer, 10.0, 500.0, near)
    key_a, key_b = np.lexsort((a[1], a[0])), np.lexsort((b[1], b[0]))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x[key_a], y[key_b])


def test_reference_sum_does_not_depend_on_pair_order():
    p, v, vd = random_states(3, 300, 20_000.0)
    params = MVPOptions()
    ref, pairs = reference_mvp(p, v, vd, np.zeros(300, dtype=np.int32), params)
    rng = np.random.default_rng(0)
    own = np.concatenate([pairs[:, 0], pairs[:, 1]])
    intr = np.concatenate([pairs[:, 1], pairs[:, 0]])
    perm = rng.permutation(own.size)
    np.testing.assert_array_equal(mvp(p, v, vd, own[perm], intr[perm], R, SENSING, params),
                                  ref)


def assert_same_run(sc):
    a, b = simulate(sc, backend="numba"), simulate(sc, backend="numpy")
    for name in ("flights", "trajectories", "los_events"):
        pd.testing.assert_frame_equal(getattr(a, name), getattr(b, name), check_exact=True)
    assert a.metrics == pytest.approx(b.metrics, nan_ok=True)
    return a


@needs_numba
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 1000), n=st.integers(2, 40), width=st.floats(5_000, 30_000),
       dt=st.sampled_from([1.0, 5.0, 10.0]), avoidance=st.sampled_from(["mvp", "straight"]),
       layered=st.booleans(), access=st.sampled_from(["free", "none"]))
def test_random_scenarios_same_on_both_paths(seed, n, width, dt, avoidance, layered, access):
    airspace = {"width": width}
    if layered:
        airspace.update(structure="layers", layers=[
            {"altitude": 300, "heading_min": "0 deg", "heading_max": "180 deg"},
            {"altitude": 400, "heading_min": "180 deg", "heading_max": "360 deg"}])
    sc = make_scenario(seed=seed, airspace=airspace, traffic={
        "dt": dt, "avoidance": avoidance, "access": access,
        "level": {"n_agents": n, "ramp_time": 0.0}, "stop": {"duration": 40 * dt}})
    assert_same_run(sc)


@needs_numba
def test_paper_run_same_on_both_paths():
    r = assert_same_run(load_scenario("paper"))
    assert r.metrics["valid_finished"] >= 100


def test_backend_choice(monkeypatch):
    monkeypatch.setenv("UAMSIM_KERNELS", "numpy")
    assert kernels.choose() == "numpy"
    assert kernels.choose("numpy") == "numpy"
    monkeypatch.setenv("UAMSIM_KERNELS", "fortran")
    with pytest.raises(InputError, match="UAMSIM_KERNELS"):
        kernels.choose()
    monkeypatch.setenv("UAMSIM_KERNELS", "auto")
    assert kernels.choose() == ("numba" if kernels.available() else "numpy")
    # a small run (the paper's 50 agents) is not worth loading numba for, unless asked
    assert kernels.choose(agents=50) == "numpy"
    assert kernels.choose(agents=kernels.AUTO_MIN_AGENTS) == kernels.choose()
    if kernels.available():
        assert kernels.choose("numba", agents=50) == "numba"


@pytest.mark.slow
def test_numpy_path_without_numba_says_so_once():
    # numba made unimportable in a fresh interpreter: the simulator runs the NumPy path and
    # logs one warning for two simulations
    code = """
import logging, sys
sys.modules["numba"] = None
records = []
class Keep(logging.Handler):
    def emit(self, record):
        records.append(record.getMessage())
logging.getLogger("uamsim").addHandler(Keep())
from uamsim.scenario import scenario_from_dict
from uamsim.traffic import kernels, simulate
sc = scenario_from_dict({"airspace": {"width": 30000.0}, "traffic": {
    "level": {"n_agents": 150, "ramp_time": 0.0}, "stop": {"duration": 40.0}}})
a, b = simulate(sc), simulate(sc)
assert not kernels.available()
assert len(a.trajectories) == len(b.trajectories) > 0
print(len([r for r in records if "NumPy path" in r]))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={"UAMSIM_KERNELS": "auto", "PATH": ""})
    assert out.stdout.strip() == "1"
    with pytest.raises(subprocess.CalledProcessError):  # asked for numba, none to be had
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       check=True, env={"UAMSIM_KERNELS": "numba", "PATH": ""})


@needs_numba
def test_large_run_with_spatial_reordering_same_on_both_paths():
    # 2,500 agents: above the size from which the simulator sorts its agents by cell every
    # 10 steps (both paths alike)
    sc = make_scenario(seed=11, airspace={"width": "80 km"}, traffic={
        "dt": 1.0, "access": "none", "level": {"n_agents": 2500, "ramp_time": 0.0},
        "stop": {"duration": 25.0}})
    r = assert_same_run(sc)
    assert r.metrics["steps"] == 25


def test_an_unknown_kernels_variable_is_one_line_and_writes_nothing(tmp_path, monkeypatch):
    """Review 1, 11: UAMSIM_KERNELS=gpu was a ValueError traceback after scenario.toml was
    written; it is checked with the traffic stage's inputs."""
    from typer.testing import CliRunner

    from uamsim.cli import app

    monkeypatch.setenv("UAMSIM_KERNELS", "gpu")
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["traffic", "-o", str(out)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines == ["error: UAMSIM_KERNELS: must be auto, numba or numpy, not 'gpu'"]
    assert not out.exists()
