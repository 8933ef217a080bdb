"""Layered airspace: heading ranges -> altitude layers; conflicts only inside a layer."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import schedule_scenario

from uamsim.errors import InputError
from uamsim.scenario import scenario_from_dict
from uamsim.traffic import simulate
from uamsim.traffic.airspace import layered_structure

TWO = [{"heading_min": "0 deg", "heading_max": "180 deg", "altitude": "1000 ft"},
       {"heading_min": "180 deg", "heading_max": "360 deg", "altitude": "1500 ft"}]
# flight 0 heads east (0 deg), flight 1 north (90 deg), flight 2 west (180 deg); 0 and 1 cross
# at (50 km, 50 km) at the same time, 0 and 2 fly head-on along y = 50 km
EAST = dict(origin_x=10_000, origin_y=50_000, destination_x=90_000, destination_y=50_000)
NORTH = dict(origin_x=50_000, origin_y=10_000, destination_x=50_000, destination_y=90_000)
WEST = dict(origin_x=90_000, origin_y=50_000, destination_x=10_000, destination_y=50_000)


def layered(flights, layers=TWO):
    return schedule_scenario(flights, airspace={"width": 100_000.0, "structure": "layers",
                                                "layers": layers},
                             traffic={"avoidance": "straight"})


def test_heading_picks_the_layer():
    sc = layered([EAST])
    o = np.zeros((5, 2))
    d = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 1e-9], [-1.0, -1e-9], [0.0, -1.0]])
    assert layered_structure(o, d, sc.airspace.layers).tolist() == [0, 0, 0, 1, 1]


def test_wrapping_range():
    layers = [{"heading_min": "-45 deg", "heading_max": "45 deg", "altitude": 300},
              {"heading_min": "45 deg", "heading_max": "315 deg", "altitude": 450}]
    sc = layered([EAST], layers)
    o = np.zeros((4, 2))
    d = np.array([[1.0, 0.0], [1.0, -0.9], [1.0, 1.1], [-1.0, 0.0]])
    assert layered_structure(o, d, sc.airspace.layers).tolist() == [0, 0, 1, 1]


def test_different_layers_never_conflict():
    r = simulate(layered([EAST, WEST]))  # head-on, but east and west are in different layers
    assert r.los_events.empty
    assert r.flights.layer.tolist() == [0, 1]
    assert r.flights.cruise_altitude.tolist() == pytest.approx([304.8, 457.2])


def test_same_layer_can_conflict():
    r = simulate(layered([EAST, NORTH]))  # 0 and 90 deg: both in [0, 180)
    assert r.flights.layer.tolist() == [0, 0]
    assert len(r.los_events) == 1
    free = simulate(schedule_scenario([EAST, WEST], traffic={"avoidance": "straight"}))
    assert len(free.los_events) == 1  # without layers the head-on pair does conflict


@pytest.mark.parametrize("layers, problem", [
    ([{"heading_min": "0 deg", "heading_max": "170 deg", "altitude": 300},
      {"heading_min": "180 deg", "heading_max": "360 deg", "altitude": 450}], "in no layer"),
    ([{"heading_min": "0 deg", "heading_max": "190 deg", "altitude": 300},
      {"heading_min": "180 deg", "heading_max": "360 deg", "altitude": 450}], "overlap"),
    ([], "at least one layer"),
])
def test_layers_must_cover_every_heading_once(layers, problem):
    with pytest.raises(InputError, match=problem) as err:
        scenario_from_dict({"airspace": {"structure": "layers", "layers": layers}})
    assert err.value.field == "airspace.layers"


def test_unknown_structure_is_an_input_error():
    with pytest.raises(InputError) as err:
        scenario_from_dict({"airspace": {"structure": "tubes"}})
    assert err.value.field == "airspace.structure"


def test_strategic_plans_only_against_the_same_layer():
    # the west-bound flight departs from the east-bound one's destination while it is on the
    # way: on one shared line, decoupled planning makes it wait until the first has landed;
    # in separate layers it departs at once
    west = dict(WEST, departure=0)
    traffic = {"avoidance": "straight", "access": "strategic", "dt": 10.0}
    one = simulate(schedule_scenario([EAST, west], traffic=traffic))
    two = simulate(schedule_scenario([EAST, west], traffic=traffic,
                                     airspace={"width": 100_000.0, "structure": "layers",
                                               "layers": TWO}))
    assert one.flights.actual_departure.tolist()[0] == 0.0
    assert one.flights.actual_departure.tolist()[1] >= 80_000 / 45.0 - 10.0
    assert two.flights.actual_departure.tolist() == [0.0, 0.0]
    assert one.los_events.empty and two.los_events.empty


def test_layer_altitude_must_be_positive():
    layers = [dict(TWO[0]), dict(TWO[1], altitude="0 ft")]
    with pytest.raises(InputError) as err:
        scenario_from_dict({"airspace": {"structure": "layers", "layers": layers}})
    assert err.value.field == "airspace.layers[1].altitude"


def test_layer_altitude_is_the_cruise_altitude_of_the_dilated_missions(tmp_path):
    from rich.console import Console

    from uamsim import pipeline

    four = [{"heading_min": f"{a} deg", "heading_max": f"{a + 90} deg", "altitude": f"{h} ft"}
            for a, h in [(0, 1000), (90, 1500), (180, 2000), (270, 2500)]]
    sc = scenario_from_dict({
        "seed": 7, "airspace": {"width": "20 km", "structure": "layers", "layers": four},
        "traffic": {"level": {"n_agents": 10, "ramp_time": "600 s"},
                    "stop": {"valid_flights": 20}}})
    pipeline.run_pipeline(sc, tmp_path, ["traffic", "dilation"], Console(quiet=True))
    fl = pd.read_parquet(tmp_path / "flights.parquet").set_index("flight_id")
    seg = pd.read_parquet(tmp_path / "segments.parquet")
    heading = np.degrees(np.arctan2(fl.destination_y - fl.origin_y,
                                    fl.destination_x - fl.origin_x)) % 360.0
    assert (fl.layer == (heading // 90).astype(int)).all()
    feet = np.array([1000, 1500, 2000, 2500]) * 0.3048
    cruise = seg[seg.segment == "cruise"]
    assert len(cruise) > 0 and set(fl.loc[cruise.mission_id.unique(), "layer"]) == {0, 1, 2, 3}
    want = feet[fl.loc[cruise.mission_id, "layer"].to_numpy()]
    np.testing.assert_allclose(cruise.alt_start, want, atol=1e-6)
    np.testing.assert_allclose(cruise.alt_end, want, atol=1e-6)
