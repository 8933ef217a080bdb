"""Fault injection, run directories: ownership, one writer at a time, names, leftovers,
damaged files. Each test is an attack of issue 11 (docs/reliability.md lists them)."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from reliability_helpers import (  # noqa: F401 (stop_leftovers: an autouse fixture)
    PROBE,
    TESTS,
    TINY,
    gated,
    invoke,
    one_line,
    read_marker,
    start,
    stop_leftovers,
    tiny,
    wait_for,
)

from uamsim.io import write_table
from uamsim.pipeline import run_pipeline
from uamsim.scenario import scenario_from_dict

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX locks and signals")


def test_o_on_a_foreign_folder_is_refused_and_keeps_its_files(tmp_path):
    mine = tmp_path / "mine"
    (mine / "report").mkdir(parents=True)
    (mine / "report" / "notes.txt").write_text("my notes")
    (mine / "segments.parquet").write_bytes(b"my own table")
    one_line(invoke("run", tiny(tmp_path), "-o", mine), str(mine), "not a uamsim run",
             "--force")
    assert sorted(p.name for p in mine.iterdir()) == ["report", "segments.parquet"]
    assert (mine / "report" / "notes.txt").read_text() == "my notes"
    assert (mine / "segments.parquet").read_bytes() == b"my own table"


def test_o_on_the_scenarios_own_folder_never_overwrites_it(tmp_path):
    folder = tmp_path / "study"
    folder.mkdir()
    text = "# my commented scenario\n" + TINY.format(seed=1)
    (folder / "scenario.toml").write_text(text)
    one_line(invoke("traffic", folder / "scenario.toml", "-o", folder), "not a uamsim run")
    one_line(invoke("traffic", folder / "scenario.toml", "-o", folder, "--force"),
             "scenario.toml", "is the scenario file being run")
    assert (folder / "scenario.toml").read_text() == text
    assert sorted(p.name for p in folder.iterdir()) == ["scenario.toml"]  # nothing written


def test_force_writes_beside_user_files_and_never_removes_them(tmp_path):
    folder = tmp_path / "shared"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep")
    res = invoke("traffic", tiny(tmp_path), "-o", folder, "--force")
    assert res.exit_code == 0, res.output
    marker = read_marker(folder)
    assert "notes.txt" not in marker["files"]
    assert {"flights.parquet", "scenario.toml", "summary.json"} <= set(marker["files"])
    assert invoke("traffic", tiny(tmp_path, 2), "-o", folder).exit_code == 0  # owned now
    assert (folder / "notes.txt").read_text() == "keep"


def test_only_files_the_marker_lists_are_removed(tmp_path):
    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    # a user copies a table named like an evaluation output into the run directory
    (run / "timeseries.parquet").write_bytes(b"the user's")
    res = invoke("run", "-o", run, "--from", "traffic")  # would remove stale evaluation outputs
    one_line(res, "timeseries.parquet", "not written by uamsim")
    assert (run / "timeseries.parquet").read_bytes() == b"the user's"


def test_new_outputs_are_registered_by_the_writer(tmp_path):
    """A stage's extra table (another helper's new output) needs no registration of its own."""
    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    write_table(pd.DataFrame({"a": [1]}), run / "sensitivity.parquet")
    assert "sensitivity.parquet" in read_marker(run)["files"]
    assert read_marker(run)["scenario_hash"]


def test_a_run_directory_from_before_markers_is_adopted(tmp_path):
    run = tmp_path / "old"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    from uamsim.io import MARKER

    (run / MARKER).unlink()  # as the previous uamsim version left it
    res = invoke("traffic", tiny(tmp_path, 2), "-o", run)
    assert res.exit_code == 0, res.output
    assert "flights.parquet" in read_marker(run)["files"]


@pytest.mark.parametrize("stage", ["dilation", "evaluation", "report"])
def test_run_from_a_later_stage_on_a_users_folder_writes_nothing(tmp_path, stage):
    """Review 1, 1: `run --from STAGE -o DIR` on a folder holding only the user's scenario.toml
    (no tables of the earlier stages): refused before anything is written; the user's file is
    not taken as uamsim's resolved scenario."""
    folder = tmp_path / "study"
    folder.mkdir()
    text = "# my commented scenario\n" + TINY.format(seed=1)
    (folder / "scenario.toml").write_text(text)
    one_line(invoke("run", "--from", stage, "-o", folder), str(folder))
    one_line(invoke("run", tiny(tmp_path), "--from", stage, "-o", folder), str(folder))
    assert (folder / "scenario.toml").read_text() == text
    assert sorted(p.name for p in folder.iterdir()) == ["scenario.toml"]


def test_run_from_the_first_stage_does_not_adopt_a_users_folder(tmp_path):
    """`run --from traffic` is a new run: a folder of the user's is refused as `-o` is."""
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "scenario.toml").write_text(TINY.format(seed=1))
    one_line(invoke("run", "--from", "traffic", "-o", folder), "not a uamsim run", "--force")
    assert sorted(p.name for p in folder.iterdir()) == ["scenario.toml"]


# ---------------------------------------------------------------- 3: one writer per run dir
def _first_writer(tmp_path: Path, command: str, before: str) -> tuple[subprocess.Popen, Path]:
    """``uamsim COMMAND tiny1 -o same`` held at the gate before stage ``before``."""
    gate = tmp_path / "gate"
    gate.mkdir()
    first = start([command, tiny(tmp_path, 1), "-o", tmp_path / "same"], tmp_path, "first",
                  UAMSIM_GATE=str(gate), UAMSIM_GATE_BEFORE=before)
    wait_for(lambda: gated(gate), first, f"first {command} at the gate before {before}")
    return first, gate


@pytest.mark.slow
def test_second_run_into_a_run_directory_being_written_is_refused(tmp_path):
    first, gate = _first_writer(tmp_path, "traffic", "traffic")  # holds the lock, no table yet
    out = tmp_path / "same"
    second = start(["traffic", tiny(tmp_path, 2), "-o", out], tmp_path, "second")
    _, err = second.communicate(timeout=120)
    (gate / "release").touch()
    _, err1 = first.communicate(timeout=300)
    assert first.returncode == 0, err1
    assert second.returncode == 2
    assert len(err.strip().splitlines()) == 1, err
    assert f"pid {first.pid}" in err and "--wait" in err
    # one whole run of seed 1: no table, summary or scenario of seed 2
    assert json.loads((out / "summary.json").read_text())["seed"] == 1
    assert "seed = 1\n" in (out / "scenario.toml").read_text()
    ref = tmp_path / "ref"
    run_pipeline(scenario_from_dict({**_toml(tiny(tmp_path, 1))}), ref, ["traffic"])
    for table in ("flights", "trajectories", "los_events"):
        pd.testing.assert_frame_equal(pd.read_parquet(out / f"{table}.parquet"),
                                      pd.read_parquet(ref / f"{table}.parquet"))


@pytest.mark.slow
def test_second_run_with_wait_runs_after_the_first(tmp_path):
    first, gate = _first_writer(tmp_path, "traffic", "traffic")
    out = tmp_path / "same"
    second = start(["traffic", tiny(tmp_path, 2), "-o", out, "--wait"], tmp_path, "second")
    wait_for(lambda: "waiting for" in (tmp_path / "second.out").read_text(), second,
             "second run waiting")
    assert f"pid {first.pid}" in (tmp_path / "second.out").read_text()
    (gate / "release").touch()
    assert first.wait(timeout=300) == 0
    assert second.wait(timeout=300) == 0, second.stderr.read()
    assert json.loads((out / "summary.json").read_text())["seed"] == 2
    assert read_marker(out)["seed"] == 2


def test_readers_are_not_blocked_by_a_writer(tmp_path):
    """Reading a run's tables takes no lock: they are whole files, replaced atomically."""
    from uamsim.locks import exclusive
    from uamsim.report.tables import load_run

    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    with exclusive(run):
        assert len(load_run(run).flights) > 0
        one_line(invoke("traffic", tiny(tmp_path), "-o", run), "being written by",
                 f"pid {os.getpid()}")


def _evaluated(tmp_path: Path, seed: int = 1) -> Path:
    run = tmp_path / "run"
    assert invoke("run", tiny(tmp_path, seed), "-o", run).exit_code == 0
    return run


def test_sensitivity_is_refused_while_the_run_directory_is_written(tmp_path):
    """Review 1, 2: `uamsim sensitivity` reads a run's tables and writes beside them, so it
    takes the run directory's lock: while another uamsim writes there it stops with one line
    naming the writer, and writes nothing."""
    from uamsim.locks import exclusive

    run = _evaluated(tmp_path)
    with exclusive(run):
        one_line(invoke("sensitivity", run, "--inputs", "cd0"), "being written by",
                 f"pid {os.getpid()}", "--wait")
    assert not (run / "sensitivity.parquet").exists()
    assert invoke("sensitivity", run, "--inputs", "cd0").exit_code == 0
    assert "sensitivity.parquet" in read_marker(run)["files"]


@pytest.mark.slow
def test_sensitivity_with_wait_studies_the_run_that_was_being_written(tmp_path):
    """While `run --from evaluation --vehicle multicopter_suave` holds the folder (at the gate
    before its report), `sensitivity --wait` waits, then studies the new evaluation: its
    baseline is the run's verdicts and its vehicle the multicopter (no mixed tables)."""
    run = _evaluated(tmp_path)
    gate = tmp_path / "gate"
    gate.mkdir()
    first = start(["run", "-o", run, "--from", "evaluation", "--vehicle", "multicopter_suave"],
                  tmp_path, "first", UAMSIM_GATE=str(gate), UAMSIM_GATE_BEFORE="report")
    wait_for(lambda: gated(gate), first, "the re-evaluation at the gate before its report")
    second = start(["sensitivity", run, "--inputs", "cell_resistance", "--step", "10%",
                    "--wait"], tmp_path, "second")
    wait_for(lambda: "waiting for" in (tmp_path / "second.out").read_text(), second,
             "sensitivity waiting")
    (gate / "release").touch()
    assert first.wait(timeout=300) == 0
    assert second.wait(timeout=300) == 0, second.stderr.read()
    table = pd.read_parquet(run / "sensitivity.parquet")
    base = table[table["direction"] == 0].iloc[0]
    mr = pd.read_parquet(run / "mission_results.parquet")
    assert base["feasible"] == int(mr["feasible"].sum())
    assert set(table["vehicle"]) == {"multicopter_suave"}


def test_export_folder_is_the_run_directorys_and_goes_with_a_rerun(tmp_path):
    """Review 1, 8: RUN_DIR/export/ is listed in the marker, so a new run removes the stale
    exports made from the tables it replaces."""
    run = tmp_path / "geo"
    assert invoke("traffic", _geo(tmp_path), "-o", run).exit_code == 0
    assert invoke("export", run, "--to", "geojson").exit_code == 0
    assert "export" in read_marker(run)["files"]
    assert invoke("traffic", _geo(tmp_path, seed=2), "-o", run).exit_code == 0
    assert not (run / "export").exists()


def test_export_is_refused_while_the_run_directory_is_written(tmp_path):
    from uamsim.locks import exclusive

    run = tmp_path / "geo"
    assert invoke("traffic", _geo(tmp_path), "-o", run).exit_code == 0
    with exclusive(run):
        one_line(invoke("export", run, "--to", "geojson"), "being written by", "--wait")
    assert not (run / "export").exists()


def test_export_again_to_the_same_file_replaces_only_its_own(tmp_path):
    """An export to `-o FILE` outside the run is recorded with its hash: exporting again
    replaces it; a file of that name that is the user's, or was changed since, is not
    overwritten."""
    run = tmp_path / "geo"
    assert invoke("traffic", _geo(tmp_path), "-o", run).exit_code == 0
    out = tmp_path / "out.geojson"
    assert invoke("export", run, "--to", "geojson", "-o", out).exit_code == 0
    assert invoke("export", run, "--to", "geojson", "-o", out).exit_code == 0
    out.write_text("edited by hand")
    one_line(invoke("export", run, "--to", "geojson", "-o", out), "out.geojson",
             "not written by this export")
    assert out.read_text() == "edited by hand"


def test_export_to_a_place_it_cannot_write_is_one_line(tmp_path):
    run = tmp_path / "geo"
    assert invoke("traffic", _geo(tmp_path), "-o", run).exit_code == 0
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    one_line(invoke("export", run, "--to", "bluesky", "-o", blocker / "x.scn"), "x.scn",
             "cannot write")


def _geo(tmp_path: Path, seed: int = 1) -> Path:
    path = tmp_path / f"geo{seed}.toml"
    path.write_text(TINY.format(seed=seed).replace("[airspace]\n",
                                                   "[airspace]\norigin = { lat = 47.4, "
                                                   "lon = 8.5 }\n"))
    return path


# ---------------------------------------------------------------- 8: environment errors
@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores file permissions")
def test_read_only_output_folder_is_one_line(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        one_line(invoke("traffic", tiny(tmp_path), "-o", ro / "run"), str(ro), "ermission denied")
    finally:
        ro.chmod(0o755)


def _deny(monkeypatch, cls, name, blocked):
    """``cls.name`` (a path method) raising EACCES as the kernel does for a user without write
    permission, for the paths ``blocked`` says: root ignores permissions, this does not."""
    import errno

    real = getattr(cls, name)

    def denied(self, *args, **kwargs):
        if blocked(Path(self)):
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(cls, name, denied)


def test_read_only_output_folder_is_one_line_also_as_root(tmp_path, monkeypatch):
    """The run directory cannot be made inside a folder without write permission: one line
    naming it, exit 2, nothing made (the folder's mkdir refused as for a non-root user)."""
    ro = tmp_path / "ro"
    ro.mkdir()
    _deny(monkeypatch, Path, "mkdir", lambda p: ro in p.parents)
    one_line(invoke("traffic", tiny(tmp_path), "-o", ro / "run"), str(ro), "ermission denied")
    assert list(ro.iterdir()) == []


def test_read_only_file_system_error_is_one_line(tmp_path, monkeypatch):
    """EROFS / EACCES from deep inside a stage: one line, exit 2 (also for root)."""
    import errno

    import uamsim.traffic.stage as traffic

    def refuse(result, run_dir, **_):
        raise OSError(errno.EROFS, "Read-only file system", str(run_dir / "flights.parquet"))

    monkeypatch.setattr(traffic, "write_result", refuse)
    one_line(invoke("traffic", tiny(tmp_path), "-o", tmp_path / "run"), "flights.parquet",
             "Read-only file system")


def test_corrupted_summary_json_is_one_line(tmp_path):
    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    (run / "summary.json").write_text('{"traffic": {"los_count": 3,')
    before = (run / "flights.parquet").read_bytes()
    one_line(invoke("run", "-o", run, "--from", "dilation"), "summary.json", "not valid JSON")
    assert (run / "flights.parquet").read_bytes() == before
    assert not (run / "segments.parquet").exists()


# ---------------------------------------------------------------- 9: names
@pytest.mark.parametrize("name", ["{tmp}/abs/path", "../../x", "..", ".hidden", "a/../../b"])
def test_scenario_names_stay_inside_runs(tmp_path, monkeypatch, name):
    # an absolute name inside tmp_path: on code that lets it escape, nothing lands outside
    name = name.format(tmp=tmp_path / "outside")
    work = tmp_path / "work" / "here"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    path = work / "s.toml"
    path.write_text(TINY.format(seed=1).replace('name = "tiny"', f'name = "{name}"'))
    res = invoke("traffic", path)
    assert res.exit_code == 0, res.output
    made = [p for p in (work / "runs").iterdir()]
    assert len(made) == 1 and (made[0] / "flights.parquet").is_file()
    assert made[0].resolve().parent == (work / "runs").resolve()
    assert not made[0].name.startswith(".")
    assert sorted(p.name for p in work.iterdir()) == ["runs", "s.toml"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]


# ---------------------------------------------------------------- 10: leftovers
def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_report_leftovers_of_a_dead_process_are_removed(tmp_path):
    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    dead = _dead_pid()
    for left in (f".report-{dead}-k1ll3d", f".report-old-{dead}-k1ll3d"):
        (run / left).mkdir()
        (run / left / "index.html").write_text("half a report")
    alive = run / f".report-{os.getpid()}-running"  # a report being built right now
    alive.mkdir()
    assert invoke("report", run).exit_code == 0
    assert sorted(p.name for p in run.glob(".report-*")) == [alive.name]
    assert (run / "report" / "index.html").is_file()


def test_half_written_files_of_a_dead_writer_are_removed(tmp_path):
    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    dead = run / f".flights.parquet.{_dead_pid()}.k1ll3d.tmp"  # a write killed mid-way
    dead.write_bytes(b"PAR1 half")
    live = run / f".flights.parquet.{os.getpid()}.writing.tmp"
    live.write_bytes(b"PAR1 being written")
    assert invoke("dilate", run).exit_code == 0
    assert not dead.exists() and live.exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores file permissions")
def test_read_only_report_is_refused_and_leaves_nothing(tmp_path):
    run = tmp_path / "run"
    assert invoke("run", tiny(tmp_path), "-o", run).exit_code == 0
    before = sorted(p.name for p in (run / "report").iterdir())
    (run / "report").chmod(0o555)
    try:
        one_line(invoke("report", run), "report", "read-only")
        assert sorted(p.name for p in (run / "report").iterdir()) == before
        assert not list(run.glob(".report-*"))
    finally:
        (run / "report").chmod(0o755)


def test_read_only_report_is_refused_and_leaves_nothing_also_as_root(tmp_path, monkeypatch):
    """As root, os.access says a mode-555 report/ is writable, so the two ways a read-only
    report/ shows are injected: the access check refusing it (refused before anything is
    built), and its rename to the old-report folder failing with EACCES after the new report
    was built (one line; the old report kept, the new one's temporary folder removed)."""
    import uamsim.report.stage as stage

    run = tmp_path / "run"
    assert invoke("run", tiny(tmp_path), "-o", run).exit_code == 0
    report = run / "report"
    before = {p.name: p.read_bytes() for p in report.iterdir() if p.is_file()}
    assert "index.html" in before
    real_access = os.access

    def access(path, mode, **kw):
        if Path(path) == report and mode & os.W_OK:
            return False
        return real_access(path, mode, **kw)

    with monkeypatch.context() as m:
        m.setattr(stage.os, "access", access)
        one_line(invoke("report", run), "report", "read-only")
    assert {p.name: p.read_bytes() for p in report.iterdir() if p.is_file()} == before
    assert not list(run.glob(".report-*"))

    _deny(monkeypatch, Path, "rename", lambda p: p == report)
    one_line(invoke("report", run), "report", "ermission denied")
    assert {p.name: p.read_bytes() for p in report.iterdir() if p.is_file()} == before
    assert not list(run.glob(".report-*"))


# ---------------------------------------------------------------- 11: damaged tables
def test_bit_flipped_table_with_intact_footer_is_refused(tmp_path):
    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    path = run / "trajectories.parquet"
    data = bytearray(path.read_bytes())
    footer = int.from_bytes(data[-8:-4], "little") + 8  # metadata length + "PAR1" + length
    pos = (len(data) - footer) // 2  # inside the column chunks, far from the footer
    data[pos] ^= 0x10
    path.write_bytes(bytes(data))
    one_line(invoke("run", "-o", run, "--from", "dilation"), "trajectories.parquet",
             "checksum")
    assert not (run / "segments.parquet").exists()


def test_lock_file_is_not_an_output(tmp_path):
    from uamsim.locks import LOCK

    run = tmp_path / "run"
    assert invoke("traffic", tiny(tmp_path), "-o", run).exit_code == 0
    assert (run / LOCK).exists() and LOCK not in read_marker(run)["files"]


def _toml(path: Path) -> dict:
    import tomllib

    return tomllib.loads(path.read_text())
