"""The figures of docs/tracks.md (the REGA Zurich table and the Cora's binding limit, the
tutorial's result, the paper-mode run) are those the code gives today: a change to the track
import, the dilation or the vehicle model that moves one fails here until
``python docs/tracks_counts.py --write`` regenerates the page."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "docs" / "tracks_counts.py"

pytestmark = pytest.mark.skipif(importlib.util.find_spec("traffic") is None,
                                reason="the traffic package's files (its ADS-B samples) are "
                                "not installed: pip install 'uamsim[tracks]'")


@pytest.fixture(scope="module")
def tracks_counts():
    spec = importlib.util.spec_from_file_location("tracks_counts", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_documented_tracks_figures_are_todays(tracks_counts):
    texts = tracks_counts.blocks()
    assert set(texts) == set(tracks_counts.BLOCKS)
    for name in tracks_counts.BLOCKS:
        assert tracks_counts.current_block(name) == tracks_counts.block(name, texts[name]), (
            f"docs/tracks.md: the {name} figures changed; run python docs/tracks_counts.py "
            "--write")


def test_worst_window_rms_by_hand(tracks_counts):
    """A current of 10 A for 5 s inside 0 A: the worst 5 s RMS is 10 A, the worst 10 s RMS
    sqrt(10^2 x 5 / 10) = 7.07 A, the worst 20 s RMS sqrt(100 x 5 / 20) = 5 A."""
    import pandas as pd

    t = [0.0, 10.0, 10.0 + 1e-9, 15.0, 15.0 + 1e-9, 40.0]
    ts = pd.DataFrame({"t": t, "i": [0.0, 0.0, 10.0, 10.0, 0.0, 0.0]})
    assert tracks_counts.worst_window_rms(ts, "i", 5.0) == pytest.approx(10.0, rel=1e-6)
    assert tracks_counts.worst_window_rms(ts, "i", 10.0) == pytest.approx(50**0.5, rel=1e-6)
    assert tracks_counts.worst_window_rms(ts, "i", 20.0) == pytest.approx(5.0, rel=1e-6)
    # as the evaluation integrates it, the square is linear between points: a ramp of the
    # current from 0 to 10 A over 10 s has a mean square (0 + 100) / 2 = 50 A^2 over the ramp
    ramp = pd.DataFrame({"t": [0.0, 10.0, 20.0], "i": [0.0, 10.0, 10.0]})
    assert tracks_counts.worst_window_rms(ramp, "i", 10.0) == pytest.approx(10.0)
    assert tracks_counts.worst_window_rms(ramp, "i", 20.0) == pytest.approx((150 / 2) ** 0.5)


def test_the_worst_window_holds_the_binding_segment(tracks_counts):
    # the Cora's binding segment is one 5 s window: the worst 5 s RMS is at least its RMS,
    # 1 - binding margin, in units of the rating
    r = tracks_counts.rega()
    mr = r["lift_cruise_cora"]["mission_results"].iloc[0]
    assert mr["binding_limit"] == "forward_motor_continuous"
    assert r["windows"][5.0] >= (1 - mr["binding_margin"]) * (1 - 1e-9)
