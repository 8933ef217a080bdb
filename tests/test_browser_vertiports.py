"""The replay of a run with vertiports with pads, in headless Chromium: pads, queues and the
holding aircraft (skipped, with the reason, without Chromium or Playwright)."""

from __future__ import annotations

from pathlib import Path

from helpers import CHROMIUM, browser_or_skip
from vertiport_helpers import hand_scenario

from uamsim.io import write_text
from uamsim.pipeline import run_pipeline
from uamsim.report.display import DisplayUnits
from uamsim.report.replay import render_replay
from uamsim.report.tables import load_run
from uamsim.scenario import scenario_from_dict

sync_api = browser_or_skip()


def test_replay_shows_pads_queues_and_holding_aircraft(tmp_path: Path) -> None:
    # the hand-worked run of test_terminal: flight 1 holds from 200 to 271 s, flight 2
    # from 220 to 362 s; the first sample is at t = 0
    run_pipeline(scenario_from_dict(hand_scenario([0, 20, 40])), tmp_path, ["traffic"])
    page_file = tmp_path / "replay.html"
    write_text(render_replay(load_run(tmp_path), DisplayUnits.from_config("metric", "km"),
                             "replay"), page_file)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM),
                                    args=["--headless", "--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1280, "height": 860})
        errors: list[str] = []
        page.on("console", lambda m: m.type == "error" and errors.append(m.text))
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(page_file.as_uri())
        holding = {}
        for t in (150.0, 240.0, 300.0, 400.0):
            page.evaluate(f"window.uamReplay.seek({t}); window.uamReplay.draw()")
            holding[t] = sorted(page.evaluate("window.uamReplay.holdingFlights()"))
        assert "holding" in page.inner_text("#counts")
        browser.close()
    assert holding == {150.0: [], 240.0: [1, 2], 300.0: [2], 400.0: []}
    assert errors == []
