"""Running sweeps: same tables with 1 worker, 2 workers and a Dask LocalCluster; failed runs
recorded without stopping the sweep; resuming; `uamsim query`; summary figures."""

from __future__ import annotations

import io

import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import assert_same_tables, tables_of, write_sweep
from probe_stage import PROBE_CRASH_AGENTS, PROBE_FAIL_AGENTS, PROBED
from typer.testing import CliRunner

from uamsim.cli import app
from uamsim.sweep import load_sweep, query, run_sweep, sweep_figures
from uamsim.sweep.figures import summary_frame

AXES = ('stages = ["traffic"]\nseeds = 2\n[axes]\n"traffic.level.n_agents" = [3, 5]\n'
        '"traffic.avoidance" = ["mvp", "straight"]\n')


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    """The reference: the 8-run sweep with one local worker."""
    root = tmp_path_factory.mktemp("one")
    sw = load_sweep(write_sweep(root, AXES))
    report = run_sweep(sw, root / "out", workers=1)
    assert (report.done, report.failed, report.skipped) == (8, 0, 0)
    return root / "out"


def test_worker_tables_match_run_directories(one_worker):
    t = tables_of(one_worker)
    assert set(t) == {"runs", "traffic_metrics", "run_metrics", "flights_summary", "sweep_axes"}
    assert (t["runs"]["status"] == "done").all() and len(t["runs"]) == 8
    assert t["traffic_metrics"]["run_hash"].tolist() == t["runs"]["run_hash"].tolist()
    for h in t["runs"]["run_hash"]:
        flights = pq.read_table(one_worker / "runs" / h / "flights.parquet").to_pandas()
        mine = t["flights_summary"][t["flights_summary"]["run_hash"] == h]
        assert len(mine) == len(flights) > 0
        assert sorted(mine["flight_id"]) == sorted(flights["flight_id"])
        # the metric recomputed by hand from the run's own flights table
        valid_finished = int((flights["valid"] & (flights["status"] == "finished")).sum())
        got = t["traffic_metrics"].set_index("run_hash").loc[h, "valid_finished"]
        assert got == valid_finished
        # the catalog's metrics of the run: the same number
        assert t["run_metrics"].set_index("run_hash").loc[h, "valid_finished"] == valid_finished
    # seeds matter: the two seeds of one point have different flights
    r = t["runs"].sort_values(["n_agents", "avoidance", "seed"])
    a, b = r["run_hash"].iloc[0], r["run_hash"].iloc[1]
    fl = t["flights_summary"]
    fa = fl[fl["run_hash"] == a]["desired_departure"].to_numpy()
    fb = fl[fl["run_hash"] == b]["desired_departure"].to_numpy()
    assert len(fa) != len(fb) or not (fa == fb).all()


@pytest.mark.slow
def test_two_local_workers_same_tables(one_worker, tmp_path):
    sw = load_sweep(write_sweep(tmp_path, AXES))
    report = run_sweep(sw, tmp_path / "out", workers=2)
    assert report.done == 8
    assert_same_tables(tables_of(one_worker), tables_of(tmp_path / "out"))


@pytest.mark.slow
def test_dask_local_cluster_same_tables(one_worker, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        sw = load_sweep(write_sweep(tmp_path, AXES))
        report = run_sweep(sw, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert (report.done, report.failed) == (8, 0)
    assert "Dask cluster" in report.executor
    assert_same_tables(tables_of(one_worker), tables_of(tmp_path / "out"))


@pytest.mark.slow
def test_dask_failed_and_worker_killing_runs_are_recorded(tmp_path):
    """On Dask a run that raises is failed with its error; one that kills every worker it
    lands on comes back as KilledWorker, is failed, and the sweep goes on."""
    distributed = pytest.importorskip("distributed")
    body = (PROBED + '[axes]\n"traffic.level.n_agents" = '
            f'[3, {PROBE_FAIL_AGENTS}, {PROBE_CRASH_AGENTS}, 5]\n')
    sw = load_sweep(write_sweep(tmp_path, body))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        report = run_sweep(sw, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert (report.done, report.failed) == (2, 2)
    runs = query(tmp_path / "out", "SELECT n_agents, status, error FROM runs ORDER BY 1")
    assert runs["status"].tolist() == ["done", "failed", "done", "failed"]
    assert "probe: refusing" in runs["error"].iloc[1]
    assert runs["error"].iloc[3].startswith("KilledWorker")


@pytest.mark.slow
def test_failed_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    body = (PROBED + '[axes]\n'
            f'"traffic.level.n_agents" = [3, {PROBE_FAIL_AGENTS}, 5]\n')
    sw = load_sweep(write_sweep(tmp_path, body))
    report = run_sweep(sw, tmp_path / "out", workers=2)
    assert (report.done, report.failed) == (2, 1)
    runs = query(tmp_path / "out", "SELECT n_agents, status, error FROM runs ORDER BY 1")
    assert runs["status"].tolist() == ["done", "failed", "done"]
    assert "probe: refusing" in runs["error"].iloc[1]
    assert (runs["error"].iloc[[0, 2]] == "").all()
    # the failed run's tables are absent, not half there
    n = query(tmp_path / "out", "SELECT count(*) AS n FROM traffic_metrics m JOIN runs r "
              "USING (run_hash) WHERE r.status = 'failed'")["n"].iloc[0]
    assert n == 0
    # resuming skips everything recorded; --retry-failed runs the failed one again
    again = run_sweep(sw, tmp_path / "out", workers=2)
    assert (again.skipped, again.executed) == (3, 0)
    retry = run_sweep(sw, tmp_path / "out", workers=1, retry_failed=True)
    assert (retry.skipped, retry.failed) == (2, 1)
    assert len(query(tmp_path / "out", "SELECT * FROM runs")) == 3


@pytest.mark.slow
def test_a_run_that_kills_its_worker_is_failed_alone(tmp_path):
    """The pool breaks for everyone in flight; only the run that breaks it alone fails."""
    body = (PROBED + 'seeds = 2\n[axes]\n'
            f'"traffic.level.n_agents" = [3, {PROBE_CRASH_AGENTS}, 5, 7]\n')
    sw = load_sweep(write_sweep(tmp_path, body))
    report = run_sweep(sw, tmp_path / "out", workers=2)
    assert (report.done, report.failed) == (6, 2)
    runs = query(tmp_path / "out", "SELECT n_agents, status, error FROM runs ORDER BY 1, seed")
    crashed = runs[runs["n_agents"] == PROBE_CRASH_AGENTS]
    assert (crashed["status"] == "failed").all()
    assert crashed["error"].str.contains("worker process died").all()
    assert (runs[runs["n_agents"] != PROBE_CRASH_AGENTS]["status"] == "done").all()


@pytest.mark.slow
def test_resume_after_growing_the_sweep(one_worker, tmp_path):
    """A sweep that covers half the points, then the whole sweep: only the rest runs."""
    half = AXES.replace('[3, 5]', '[3]')
    first = run_sweep(load_sweep(write_sweep(tmp_path, half)), tmp_path / "out", workers=2)
    assert first.done == 4
    whole = run_sweep(load_sweep(write_sweep(tmp_path, AXES)), tmp_path / "out", workers=2)
    assert (whole.skipped, whole.done) == (4, 4)
    assert_same_tables(tables_of(one_worker), tables_of(tmp_path / "out"))


def test_query_cli(one_worker):
    cli = CliRunner()
    res = cli.invoke(app, ["query", str(one_worker),
                           "SELECT avoidance, count(*) AS n FROM runs GROUP BY 1 ORDER BY 1"])
    assert res.exit_code == 0, res.output
    assert "mvp" in res.output and "straight" in res.output and "2 rows" in res.output
    res = cli.invoke(app, ["query", str(one_worker), "--csv",
                           "SELECT run_hash, los_count FROM traffic_metrics ORDER BY 1"])
    assert res.exit_code == 0
    got = pd.read_csv(io.StringIO(res.output))
    want = tables_of(one_worker)["traffic_metrics"][["run_hash", "los_count"]]
    assert got["run_hash"].tolist() == want["run_hash"].tolist()
    assert got["los_count"].tolist() == want["los_count"].tolist()
    res = cli.invoke(app, ["query", str(one_worker)])
    assert res.exit_code == 0 and "traffic_metrics" in res.output
    res = cli.invoke(app, ["query", str(one_worker), "SELEC nonsense"])
    assert res.exit_code == 2 and "SQL" in res.output and "Traceback" not in res.output
    res = cli.invoke(app, ["query", str(one_worker / "nope"), "SELECT 1"])
    assert res.exit_code == 2


def test_summary_frame_and_figures(one_worker, tmp_path):
    df, axes = summary_frame(one_worker, "los_count")
    assert axes == ["n_agents", "avoidance"] and len(df) == 8
    m = tables_of(one_worker)
    joined = m["runs"].merge(m["traffic_metrics"], on="run_hash")
    want = joined.groupby(["n_agents", "avoidance"])["los_count"].mean()
    got = df.groupby(["n_agents", "avoidance"])["value"].mean()
    pd.testing.assert_series_equal(got, want, check_names=False)
    paths = sweep_figures(one_worker, ["los_count", "time_efficiency"], out_dir=tmp_path)
    assert [p.name for p in paths] == ["los_count_vs_n_agents.png",
                                       "time_efficiency_vs_n_agents.png"]
    assert all(p.stat().st_size > 5000 for p in paths)
    cat = sweep_figures(one_worker, ["los_count"], x="avoidance", out_dir=tmp_path)
    assert cat[0].name == "los_count_vs_avoidance.png"
    res = CliRunner().invoke(app, ["sweep-figures", str(one_worker), "--metric", "warp"])
    assert res.exit_code == 2 and "unknown metric" in res.output


@pytest.mark.slow
def test_sweep_cli_end_to_end(tmp_path):
    f = write_sweep(tmp_path, 'stages = ["traffic"]\n[axes]\n"traffic.level.n_agents" = [3, 5]\n')
    res = CliRunner().invoke(app, ["sweep", str(f), "-o", str(tmp_path / "out"),
                                   "--workers", "2"])
    assert res.exit_code == 0, res.output
    assert "2 done, 0 failed, 0 skipped" in res.output
    assert (tmp_path / "out" / "figures" / "los_per_flight_hour_vs_n_agents.png").is_file()
    assert (tmp_path / "out" / "sweep.toml").read_text() == f.read_text()
    res = CliRunner().invoke(app, ["sweep", str(f), "-o", str(tmp_path / "out")])
    assert res.exit_code == 0 and "0 done, 0 failed, 2 skipped" in res.output
    res = CliRunner().invoke(app, ["sweep", str(f), "--workers", "0"])
    assert res.exit_code == 2


def test_a_run_waits_for_a_dying_worker_of_an_earlier_attempt(tmp_path):
    """A run folder's lock held by a worker of a killed coordinator (it exits within half a
    second) or of a broken pool: the run's new attempt waits for it, not fails."""
    import threading
    import time

    from uamsim.locks import exclusive
    from uamsim.sweep.worker import make_task, run_one

    sw = load_sweep(write_sweep(tmp_path, AXES))
    run = sw.runs[0]
    rd = tmp_path / "out" / "runs" / run.dir_name
    rd.mkdir(parents=True)
    held, release = threading.Event(), threading.Event()

    def old_worker() -> None:
        with exclusive(rd):
            held.set()
            release.wait(10)

    t = threading.Thread(target=old_worker)
    t.start()
    held.wait(5)
    threading.Timer(1.0, release.set).start()
    t0 = time.monotonic()
    out = run_one(make_task(run, sw, rd))
    t.join()
    assert out["status"] == "done", out.get("error")
    assert time.monotonic() - t0 >= 0.9  # it waited for the lock (a sanity bound, not a speed)
