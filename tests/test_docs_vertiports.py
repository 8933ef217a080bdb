"""docs/vertiports.md's city-example figures are those of today's code: a change to the
terminal model, the traffic, the dilation or the vehicle that moves one fails here until
``python docs/vertiport_figures.py --write`` regenerates the page; and the page's words about
the figures (one pad starves JFK's departures, four pads end its holds, a speed floor removes
the cruise stalls) hold for the regenerated ones. One fixture makes every block: four runs of
the packaged scenario (about 6 s)."""

from __future__ import annotations

import pytest
from docs_helpers import check_block, load_doc_script, md_rows


@pytest.fixture(scope="module")
def script():
    return load_doc_script("vertiport_figures")


@pytest.fixture(scope="module")
def made(script):
    return script.blocks()


def test_page_holds_the_generated_blocks(script, made):
    texts, _ = made
    for name, text in texts.items():
        check_block(script, name, text)


def test_the_packaged_run_is_one_run_of_each_study(made):
    # city_example as packaged has JFK at 2 pads and v_min = 0: the plain run, the capacity
    # study's 2-pad run and the speed-floor study's v_min 0 run are one scenario, run once
    # (1 + pads 1 and 4 + v_min 40 = 4 runs), so the three blocks describe the same run
    _, count = made
    assert count == 4


def test_capacity_study_says_what_the_page_says(script, made):
    texts, _ = made
    jfk = {r[0]: r for r in md_rows(texts[script.CAPACITY], "") if len(r) == 6
           and r[0] in ("1", "2", "4")}
    # one pad: JFK's departures starved (arrivals have priority), more reserve failures
    assert int(jfk["1"][2]) < int(jfk["2"][2])
    assert int(jfk["1"][5]) > int(jfk["2"][5])
    # four pads: nobody holds at JFK, the holds left are at the other vertiports
    assert jfk["4"][1] == "no arrival holds" and jfk["4"][3] != "none"
    # the per-vertiport table of the plain run is JFK's 2-pad row of the study
    run = {r[0]: r for r in md_rows(texts[script.RUN], "JFK")}
    assert run["JFK"][1] == "2" and f"up to {run['JFK'][10]} s" in jfk["2"][1]


def test_speed_floor_removes_the_cruise_stalls(script, made):
    texts, _ = made
    text = texts[script.VMIN]
    table = {r[0]: r for r in md_rows(text, "") if len(r) == 6 and r[0] in ("0", "40")}
    assert float(table["40"][5]) > float(table["0"][5])          # feasible share rises
    hold0, hold40 = float(table["0"][1]), float(table["40"][1])
    assert abs(hold40 - hold0) < 0.1 * hold0                     # holds hardly change
    assert "- v_min 40:" in text and "none fails on `stall` in the cruise" in text
