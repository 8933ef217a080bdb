"""docs/envelope_wind.md's paper-run tables are those of today's code: a change to the traffic,
the envelope, the wind, the dilation or the vehicle that moves a figure fails here until
``python docs/envelope_wind.py --write`` regenerates the page; and the page's claims about
the tables (the stall failures gone with the envelope, the envelope-free traffic deaf to the
wind) hold for the regenerated figures."""

from __future__ import annotations

import pytest
from docs_helpers import check_block, load_doc_script, md_rows


@pytest.fixture(scope="module")
def script():
    return load_doc_script("envelope_wind")


def test_envelope_comparison_is_the_paper_run(script):
    text = script.paper_block()
    check_block(script, script.PAPER, text)
    missions = {(r[0], r[1].split(" (")[0]): r for r in md_rows(text, "none |")
                + md_rows(text, "vehicle |") if len(r) == 6}
    # the page: with the envelope every Table 4 failure is the reserve, the stall failures of
    # the envelope-free run are gone; the authors' profile keeps only its procedures' stalls
    assert "(stall)" in missions[("none", "Table 4")][4]
    assert "(stall)" not in missions[("vehicle", "Table 4")][4]
    assert missions[("vehicle", "Table 4")][4].startswith("hover_descent (reserve) ")
    assert "," not in missions[("vehicle", "Table 4")][4]    # ... and nothing else
    assert "cruise (stall)" in missions[("none", "authors'")][4]
    assert "cruise (stall)" not in missions[("vehicle", "authors'")][4]
    # both readings fly the same traffic: as many missions per envelope
    for env in ("none", "vehicle"):
        assert missions[(env, "Table 4")][2] == missions[(env, "authors'")][2]


@pytest.mark.slow
def test_wind_comparison_is_the_paper_run(script):
    """Twenty runs (two envelopes x two winds x five seeds): about 25 s."""
    text = script.wind_block()
    check_block(script, script.WIND, text)
    compare = {(r[0], r[1]): r for r in md_rows(text, "none |") + md_rows(text, "vehicle |")}
    # the envelope-free traffic ignores the wind: LoS, NMAC, throughput, time efficiency alike
    assert compare[("none", "0")][3:7] == compare[("none", "10")][3:7]
    assert compare[("vehicle", "0")][3:7] != compare[("vehicle", "10")][3:7]
    # under the envelope no mission stalls, calm or windy; without it the wind adds stalls
    stalls = [r for r in md_rows(text, "") if len(r) == 5 and r[0].endswith(": stall")]
    assert stalls and all(r[3] == r[4] == "0" for r in stalls)
    assert sum(int(r[2]) for r in stalls) > sum(int(r[1]) for r in stalls)
    # a headwind costs more than a tailwind saves: energy per km rises with the wind
    per_km = [float(c) for c in md_rows(text, "mission energy per km")[0][1:]]
    assert per_km[1] > per_km[0] and per_km[3] > per_km[2]


def test_the_coras_envelope_is_the_models(script):
    # the sentence's figures are derive()'s (tests/test_envelope.py checks derive by hand)
    check_block(script, script.CORA, script.cora_block())
