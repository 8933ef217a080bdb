"""docs/traffic.md's paper-run table, its MVP-chattering encounter and its ten-seed study are
those of today's code (``python docs/traffic_figures.py --write`` regenerates them), and the
page's words about them hold: the envelope removes every heading reversal (a hand calculation
of the Cora's turn rate says it must at dt = 10 s), MVP without it chatters at dt = 1 s, and at
dt = 10 s uamsim's means sit near the original simulator's."""

from __future__ import annotations

import math
import re

import pytest
from docs_helpers import check_block, load_doc_script, md_rows

from uamsim.scenario import EnvelopeConfig
from uamsim.vehicles import load_vehicle
from uamsim.vehicles.envelope import derive

# The original simulator over ten seeds of the paper settings at dt = 10 s: a measurement of
# colineRamee/UAM_simulator_scitech2021 (public) run outside this repository on 2026-12-15,
# frozen here (mean length ratio 1.0013, 3.2 LoS episodes per run): uamsim must stay near it.
ORIGINAL_DT10 = (1.0013, 3.2)


@pytest.fixture(scope="module")
def script():
    return load_doc_script("traffic_figures")


def test_paper_run_table_is_the_paper_run(script):
    """Two traffic-only runs of the paper scenario (about 1.5 s)."""
    with script.Runs() as done:
        text = script.paper_block(done)
    check_block(script, script.PAPER, text)
    row = next(ln for ln in text.splitlines() if ln.startswith("| valid: finished"))
    # the stop rule: both ramp-up rules stop at the scenario's 100 valid finished flights
    assert [c.strip().split(" / ")[0] for c in row.strip("|").split("|")[1:]] == ["100", "100"]
    # the original's ramp-up reaches n = 50 at 1960 s: one agent at t = 0, then one each 40 s
    # (the first 10 s step after more than 1570 / 50 = 31.4 s), 49 x 40 s = 1960 s
    assert "| t_density / t0 / end of run | 1960 s /" in text
    # the schedule rule: the k-th agent at the first 10 s step >= k x 31.4 s; the 49th (the
    # 50th is the one at t = 0) at >= 1538.6 s, i.e. 1540 s
    assert re.search(r"\| t_density / t0 / end of run \| 1960 s / [^|]* \| 1540 s /", text)


def test_chattering_encounter_and_the_envelope(script):
    """Seed 6 at dt = 1 s, envelope off and on (two traffic-only runs, about 6 s)."""
    with script.Runs() as done:
        text = script.chatter_block(done)
    check_block(script, script.CHATTER, text)
    free, env = text.split("The same run with")
    # without the envelope both flights of the longest episode chatter (hundreds of reversals)
    a, b = (int(n) for n in re.search(r"flight \d+ (\d+), flight \d+ (\d+);", free).groups())
    assert min(a, b) > script.CHATTERING
    # the episode's time to CPA stays short: MVP's correction (R' - h) / t_cpa saturates
    lo, hi = (float(x) for x in re.search(r"sees .*? is ([\d.]+)-([\d.]+) s", free).groups())
    assert hi < 1.1 * 500 / 45.0       # below the time to cover R' = 550 m at v_max (12.2 s)
    assert lo > 0
    # the pair alone, stepped through uamsim's MVP from its recorded state, keeps cycling to
    # the end of the replay: every one of the steps flown, reversals in the last 100 steps
    alone = re.search(r"(\d+) steps flown, .* (\d+) reversals in the last 100 steps", free)
    assert int(alone.group(1)) == script.REPLAY_STEPS and int(alone.group(2)) > 100
    # with the envelope: not one reversal
    assert re.search(r": 0 heading reversals,", env)


@pytest.mark.slow
def test_ten_seed_study(script):
    """Forty traffic-only runs (ten seeds, dt 10 s and 1 s, envelope off and on): about 70 s."""
    with script.Runs() as done:
        text = script.seeds_block(done)
    check_block(script, script.SEEDS, text)
    rows = {(r[0], r[1]): r for r in md_rows(text, "10 s") + md_rows(text, "1 s")}

    def num(key: tuple[str, str], col: int) -> float:
        return float(rows[key][col].split(" ")[0])

    # Hand calculation, the Cora's envelope turn rate at its slowest airspeed (30 deg bank;
    # tests/test_envelope.py works v_min = 1.2 v_stall = 45.54 m/s out by hand):
    # omega = g tan(30 deg) / V = 9.80665 x 0.57735 / 45.54 = 0.1243 rad/s = 7.12 deg/s, so a
    # 10 s step turns at most 71 deg < 90 deg: no reversal (v_k . v_k-1 < 0) can be flown.
    omega = math.degrees(9.80665 * math.tan(math.radians(30)) / 45.54)
    assert omega * 10 < 90
    env = derive(load_vehicle("lift_cruise_cora"), EnvelopeConfig())  # ... and the model's
    assert math.degrees(float(env.turn_rate(float(env.v_min[0])))) == pytest.approx(omega,
                                                                                    rel=1e-3)
    assert rows[("10 s", "vehicle")][5].startswith("0.0 (") and num(("10 s", "vehicle"), 4) == 0
    # at dt = 1 s the limit is 7 deg a step; the page says no flight reverses there either
    assert num(("1 s", "vehicle"), 4) == 0
    # without the envelope MVP chatters at dt = 1 s: far more reversals than at dt = 10 s
    assert num(("1 s", "none"), 4) > 10 * num(("10 s", "none"), 4)
    assert "dt 1 s, envelope none: seeds with a valid flight of more than" in text
    assert "dt 1 s, envelope none: seeds with a valid flight of more than 100 reversals: " \
        "none" not in text
    # at dt = 10 s uamsim's means sit near the original's (length ratio, LoS per run)
    assert abs(num(("10 s", "none"), 2) - ORIGINAL_DT10[0]) < 0.001
    assert abs(num(("10 s", "none"), 3) - ORIGINAL_DT10[1]) < 1.0
    # the envelope brings the dt = 1 s length ratio back to that of dt = 10 s, and costs LoS
    assert abs(num(("1 s", "vehicle"), 2) - num(("10 s", "none"), 2)) < 0.002
    assert num(("1 s", "vehicle"), 3) > num(("1 s", "none"), 3)
    assert num(("10 s", "vehicle"), 3) > num(("10 s", "none"), 3)
