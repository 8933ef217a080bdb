"""Shared fixtures: small scenarios built from dicts."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from uamsim.scenario import Scenario, scenario_from_dict


def deep_update(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_update(out[k], v)
        else:
            out[k] = v
    return out


def make_scenario(**sections: Any) -> Scenario:
    """A scenario from keyword sections, e.g. make_scenario(traffic={"dt": 1})."""
    return scenario_from_dict(deep_update({}, sections))


def schedule_scenario(flights: list[dict[str, float]], **sections: Any) -> Scenario:
    """A scenario flying exactly ``flights`` (origin/destination/departure dicts)."""
    base = {"airspace": {"width": 100_000.0},
            "demand": {"model": "schedule", "flights": flights, "min_distance": 0.0},
            "traffic": {"dt": 1.0, "access": "none", "goal_tolerance": 100.0}}
    return scenario_from_dict(deep_update(base, sections))


@pytest.fixture
def small_scenario() -> Scenario:
    """A fast perimeter scenario: 10 agents, 20 km square, 20 valid flights."""
    return make_scenario(
        name="small", seed=7, airspace={"width": "20 km"},
        traffic={"level": {"n_agents": 10}, "stop": {"valid_flights": 20}})
