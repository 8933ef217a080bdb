"""``traffic.envelope = "none"`` (the default) and calm air are today's behaviour exactly: the
paper run's tables, and those of the other avoidance methods and planners, hash as a run of the
code before the envelope, wind and the algorithm interfaces (main at ad7854c) gave them (the
digests below were taken from that run with tests/helpers.table_digest; main at c879dcb, with
the vertiports and the catalog, gave the same when issue 13 was merged)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import same_fingerprint, table_digest, table_fingerprint

from uamsim.io import read_table
from uamsim.pipeline import run_pipeline
from uamsim.scenario import Scenario, load_scenario
from uamsim.traffic import kernels
from uamsim.traffic.simulator import simulate

#: configuration -> digests of (flights, trajectories, los_events) of main's code
TRAFFIC = {
    "mvp_numpy": ("49b07c09edfff655402b77d63730ae393a9b96fa72021b13aaae0a3682deca58",
                  "59158fcbf6e75b4f81fdaaf3f612366eddb3779f80a3e4bfc164bf3ee4a7bab0",
                  "04a88770984310aee25aebbabcdedafe0637ae12694a1b300ece8804cde36ac7"),
    "mvp_numba": ("49b07c09edfff655402b77d63730ae393a9b96fa72021b13aaae0a3682deca58",
                  "59158fcbf6e75b4f81fdaaf3f612366eddb3779f80a3e4bfc164bf3ee4a7bab0",
                  "04a88770984310aee25aebbabcdedafe0637ae12694a1b300ece8804cde36ac7"),
    "orca": ("82813974616ca5d25477ba0b70f9c96c554f05514308d713168ef6b11eaabcfe",
             "4fd5f612b72b83df15c412932858d3ec96a792fd7ea9e6dc7a83489df6b2b3e7",
             "0e28320cac9ba2011fa2b1aa938cca9717743cc6172478518460f3abe3afce34"),
    "straight": ("3de388c129ef8f9a25ae91adef49ad3adde4240805c08814561ee33e61cf8b52",
                 "107202cb2ad84fb606992824dc0e505241ace6378909a901b4cddecff4c41b53",
                 "3414b6c7e12092bb90614738d7cc4ad294cd956bef7d02401477c1dc1821475d"),
    "decoupled": ("88966b87a624572b7707b18cb44b634fe84ae983460f6649af9c008f4b0dbc25",
                  "44dd95b1764cdb29f48f44d22cdb97db5c3e5df41ed55c8a8d6f63a3d51b2600",
                  "0e28320cac9ba2011fa2b1aa938cca9717743cc6172478518460f3abe3afce34"),
    "sipp": ("7da7697705534b721aed528317846ce658192436c669f62042e73c20968ccbf8",
             "5f63d3f4e186e9b0e9a76e1d8a8414fbf3af3952ad6b47e3bf4a28c051bd67c5",
             "0e28320cac9ba2011fa2b1aa938cca9717743cc6172478518460f3abe3afce34"),
    "local": ("87be9bd445a2d685a4e80092c89c6ceb1dd2381018a24a72a63bd4e42e1cfd6d",
              "e280e8b510dfee1b6da5174642f90855e780341413b9ac6784669c595b8af0b4",
              "0e28320cac9ba2011fa2b1aa938cca9717743cc6172478518460f3abe3afce34"),
    "decoupled_reactive": ("cbde7cceddb661ea78b96c1dcc9a7e2911673b8ecccc6b161fd54ea7ec62563d",
                           "f48bcda7ffec3733cd47fc1f5f16ba8276648831f79f5039ee315fef12994830",
                           "6a3b96c713cdeb4aeac2ea577b18ae1433b6475629ea3e18396b28f0539e5d43"),
}
#: the paper run through the evaluation (packaged scenario, defaults): the fingerprints
#: (helpers.table_fingerprint) of main's tables, taken when this code still gave main's
#: digests bit for bit (segments 336b665b..., mission_results 567219f6..., segment_results
#: 01ea81a3..., timeseries aa183206...): float columns compared within 1e-9, since the
#: dilation's and the evaluation's sin/cos/exp differ in their last bits between CPUs
#: (NumPy's AVX2 and AVX-512 paths); the traffic digests above are of IEEE-exact arithmetic
#: (sums, products, sqrt), identical on both
PIPELINE = Path(__file__).parent / "data" / "paper_run_fingerprint.json"


def configured(name: str) -> tuple[Scenario, str]:
    """The packaged paper scenario set up as configuration ``name``, and its backend."""
    sc = load_scenario("paper")
    backend = "numba" if name == "mvp_numba" else "numpy"
    if name in ("orca", "straight"):
        sc.traffic.avoidance = name
    elif name not in ("mvp_numpy", "mvp_numba"):
        planner, _, reactive = name.partition("_")
        sc.traffic.access = "strategic"
        sc.traffic.strategic.planner = planner
        sc.traffic.strategic.reactive = reactive == "reactive"
        sc.traffic.level.n_agents = 20
        sc.traffic.stop.valid_flights = 30
    return sc, backend


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "sipp"
                                  else n for n in TRAFFIC])
def test_traffic_tables_are_mains(name):
    sc, backend = configured(name)
    if backend == "numba" and not kernels.available():
        pytest.skip("numba not installed")
    assert sc.traffic.envelope == "none"
    r = simulate(sc, backend=backend)
    got = (table_digest(r.flights), table_digest(r.trajectories), table_digest(r.los_events))
    assert got == TRAFFIC[name]


def test_paper_run_tables_are_mains(tmp_path):
    run_pipeline(load_scenario("paper"), tmp_path, ["traffic", "dilation", "evaluation"])
    want = json.loads(PIPELINE.read_text())
    for table, fingerprint in want.items():
        same_fingerprint(table_fingerprint(read_table(tmp_path / f"{table}.parquet")),
                         fingerprint)
