"""The report pages in headless Chromium (Debian's /usr/bin/chromium, driven by Playwright).

Skipped, with the reason, only when Chromium or Playwright is not installed (.ci/browser-setup
installs both). Screenshots are written to the test's temporary folder, or to
$UAMSIM_SCREENSHOT_DIR when set.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import CHROMIUM, browser_or_skip
from synthetic_run import WIDTH, V, make_run

from uamsim.report import build_report
from uamsim.report.display import SEGMENT_CODES, DisplayUnits
from uamsim.report.figures import FIGURES
from uamsim.report.replay import render_replay
from uamsim.report.tables import RunTables
from uamsim.scenario import load_scenario

sync_api = browser_or_skip()

#: a browser per module and a report to load: seconds of Chromium (CI runs them)
pytestmark = pytest.mark.slow

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser():  # noqa: ANN201
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = make_run(tmp_path_factory.mktemp("run"))
    build_report(d, load_scenario(d / "scenario.toml"))
    return d / "report"


class Page:
    """A page that records console errors and uncaught exceptions."""

    def __init__(self, browser, url: str, width: int = 1280,  # noqa: ANN001
                 height: int = 860) -> None:
        self.page = browser.new_page(viewport={"width": width, "height": height})
        self.errors: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(url)

    def shot(self, name: str, tmp_path: Path, full: bool = False) -> Path:
        path = tmp_path / name
        self.page.screenshot(path=str(path), full_page=full)
        assert path.stat().st_size > 10_000
        out = os.environ.get("UAMSIM_SCREENSHOT_DIR")
        if out:
            Path(out).mkdir(parents=True, exist_ok=True)
            shutil.copy(path, Path(out) / name)
        return path


def test_index_renders_figures_tables_and_mission_profiles(browser, report_dir: Path,
                                                          tmp_path: Path) -> None:
    p = Page(browser, (report_dir / "index.html").as_uri())
    page = p.page
    loaded = page.eval_on_selector_all(
        "figure img", "els => els.map(e => e.complete && e.naturalWidth > 0)")
    # one image per figure the report drew (margins appear when segment_results has them)
    assert loaded == [True] * len(list(report_dir.glob("*.png")))
    assert len(loaded) >= len(FIGURES)
    assert page.locator("#table2 tbody tr").count() == 2
    mr = pd.read_parquet(report_dir.parent / "mission_results.parquet")
    rows = page.locator("#missions tbody tr")
    assert rows.count() == len(mr)
    # the page opens on the representative infeasible mission
    assert "infeasible" in page.inner_text("#profile-title")
    before = page.evaluate("document.getElementById('plot-altitude').toDataURL()")
    feasible = int(mr.loc[mr["feasible"], "mission_id"].iloc[0])
    page.click(f"#missions tbody tr[data-mission='{feasible}']")
    assert page.inner_text("#profile-title") == f"Mission {feasible}: feasible"
    after = page.evaluate("document.getElementById('plot-altitude').toDataURL()")
    assert after != before
    # sorting by range orders the rows by range
    page.click("#missions th:nth-child(2)")
    ranges = [float(v) for v in page.eval_on_selector_all(
        "#missions tbody tr td:nth-child(2)", "els => els.map(e => e.textContent)")]
    assert ranges == sorted(ranges)
    page.click("#missions th:nth-child(2)")
    ranges = [float(v) for v in page.eval_on_selector_all(
        "#missions tbody tr td:nth-child(2)", "els => els.map(e => e.textContent)")]
    assert ranges == sorted(ranges, reverse=True)
    p.shot("index.png", tmp_path, full=True)
    page.locator("#sec-missions").scroll_into_view_if_needed()
    p.shot("index_missions.png", tmp_path)
    assert p.errors == []
    page.close()


@pytest.mark.parametrize("width", [800, 1280])
def test_mission_plots_label_every_segment_and_have_a_key(browser, report_dir: Path,
                                                          tmp_path: Path, width: int) -> None:
    p = Page(browser, (report_dir / "index.html").as_uri(), width=width)
    page = p.page
    segs = pd.read_parquet(report_dir.parent / "segments.parquet")
    sr = pd.read_parquet(report_dir.parent / "segment_results.parquet")
    key = page.inner_text("#profile-key")
    for mid in (2, 0):  # an infeasible mission (fails in its departure terminal), a feasible one
        page.evaluate(f"uamReport.select({mid})")
        kinds = segs.loc[segs["mission_id"] == mid].sort_values("seq")["segment"]
        want = [SEGMENT_CODES[k] for k in kinds[kinds != kinds.shift()]]
        failed = sr[(sr["mission_id"] == mid) & ~sr["feasible"]]["segment"].map(SEGMENT_CODES)
        labels = page.evaluate("uamReport.labels")
        assert len(labels) == 5  # altitude, airspeed, throttle, voltage, C-rate
        for drawn in labels.values():
            assert [d["code"] for d in drawn] == want  # every segment kind, in flight order
            assert {d["code"] for d in drawn if d["failed"]} == set(failed)
            for row in (0, 1):  # no two codes of one row overlap
                xs = [(d["x"] - d["half"], d["x"] + d["half"]) for d in drawn if d["row"] == row]
                assert all(a[1] <= b[0] + 1e-6 for a, b in zip(xs, xs[1:], strict=False))
        for code in want:
            assert code in key
    assert "cannot fly" in key
    p.shot(f"index_missions_{width}.png", tmp_path)
    assert p.errors == []
    page.close()


@pytest.mark.parametrize("width,height", [(800, 800), (1280, 860)])
def test_replay_panels_leave_the_airspace_uncovered(browser, report_dir: Path, tmp_path: Path,
                                                    width: int, height: int) -> None:
    p = Page(browser, (report_dir / "replay.html").as_uri(), width=width, height=height)
    page = p.page
    page.wait_for_function("window.uamReplay !== undefined")
    m = page.evaluate("uamReplay.mapRect()")
    assert m["right"] - m["left"] > 0.5 * min(width, height)  # still a usable map
    for sel in ("#info", "#legend", "#bar"):
        b = page.locator(sel).bounding_box()
        apart = (b["x"] >= m["right"] or b["x"] + b["width"] <= m["left"]
                 or b["y"] >= m["bottom"] or b["y"] + b["height"] <= m["top"])
        assert apart, f"{sel} covers the airspace at {width} px: {b} vs {m}"
    p.shot(f"replay_{width}.png", tmp_path)
    assert p.errors == []
    page.close()


def test_replay_plays_highlights_losses_and_identifies_aircraft(browser, report_dir: Path,
                                                               tmp_path: Path) -> None:
    p = Page(browser, (report_dir / "replay.html").as_uri())
    page = p.page
    page.wait_for_function("window.uamReplay !== undefined")
    page.evaluate("uamReplay.seek(100)")
    page.wait_for_timeout(100)
    start = {r[0]: r[1:3] for r in page.evaluate("uamReplay.positions()")}
    assert {0, 1} <= set(start)
    page.click("#play")
    page.wait_for_timeout(600)
    assert page.inner_text("#play") == "Pause"
    moved = {r[0]: r[1:3] for r in page.evaluate("uamReplay.positions()")}
    assert page.evaluate("uamReplay.state.t") > 100
    # flight 0 flies east at V: it moved east, not north
    assert moved[0][0] > start[0][0] + 1.0
    assert abs(moved[0][1] - start[0][1]) < 2.0
    page.click("#play")
    assert page.inner_text("#play") == "Play"
    # flights 0 and 1 cross the centre together: both highlighted there
    page.evaluate(f"uamReplay.seek({WIDTH / 2 / V})")
    page.wait_for_timeout(100)
    flags = {r[0]: r[3] for r in page.evaluate("uamReplay.positions()")}
    assert flags[0] == 1 and flags[1] == 1
    assert sum(flags.values()) == 2
    assert "2 in loss of separation" in page.inner_text("#counts")
    # click an aircraft away from the crossing: its id, speed and mission show
    page.evaluate("uamReplay.seek(150)")
    page.wait_for_timeout(100)
    x, y = page.evaluate("uamReplay.screen(0)")
    box = page.locator("#canvas").bounding_box()
    page.mouse.click(box["x"] + x, box["y"] + y)
    info = page.inner_text("#info-body")
    assert "flight: 0" in info
    assert "speed: 100.7 mph" in info  # 45 m/s
    assert "mission: feasible" in info
    p.shot("replay.png", tmp_path)
    assert p.errors == []
    page.close()


def test_replay_plays_1000_aircraft(browser, tmp_path: Path) -> None:
    """1,000 aircraft airborne at once, each turning every sample (nothing to thin), all drawn
    while it plays. How fast a frame is drawn is benchmarks/report.py's figure, not a test."""
    n, steps, dt = 1000, 120, 10.0
    rng = np.random.default_rng(0)
    fid = np.repeat(np.arange(n), steps)
    t = np.tile(np.arange(steps) * dt, n)
    phase = rng.uniform(0, 2 * np.pi, n)
    centre = rng.uniform(5_000, 45_000, (n, 2))
    ang = phase[fid] + t / 300.0
    x = centre[fid, 0] + 2000 * np.cos(ang)
    y = centre[fid, 1] + 2000 * np.sin(ang)
    tr = pd.DataFrame({"flight_id": fid, "t": t, "x": x, "y": y})
    tr["vx"] = -np.sin(ang) * 2000 / 300
    tr["vy"] = np.cos(ang) * 2000 / 300
    run = RunTables(run_dir=tmp_path, trajectories=tr)
    page_file = tmp_path / "replay.html"
    page_file.write_text(render_replay(run, DisplayUnits(), "1000 aircraft"), encoding="utf-8")
    p = Page(browser, page_file.as_uri())
    page = p.page
    page.wait_for_function("window.uamReplay !== undefined")
    page.select_option("#speed", "10")
    page.click("#play")
    page.wait_for_timeout(1500)
    assert len(page.evaluate("uamReplay.positions()")) == n
    assert page.evaluate("uamReplay.state.frameMs.length") >= 2  # it animates
    assert page.evaluate("uamReplay.state.t") > 0
    p.shot("replay_1000.png", tmp_path)
    assert p.errors == []
    page.close()
