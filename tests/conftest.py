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


#: test modules that build whole runs (pipelines, reports, the docs' generated figures, the
#: browser, a subprocess per case) in shared fixtures: `slow`, kept out of `pytest -m "not slow"`
#: (the development loop, under a minute); `.ci/run` runs them. Measured with `pytest
#: --durations=0` on 2 cores: each module several seconds.
SLOW_MODULES = frozenset({
    "test_docs_vertiports",
    "test_docs_traffic",
    "test_docs_envelope_wind",
    "test_tracks_counts",
    "test_docs_tracks",
    "test_paper_counts",
    "test_rega_zurich",
    "test_browser_report",
    "test_browser_vertiports",
    "test_report_stage",
    "test_report_comparison",
    "test_sensitivity",
    "test_cli_vertiports",
})
#: single tests of 0.5 s or more (a pipeline or a process of their own), same measurement
SLOW_TESTS = frozenset({
    "test_catalog.py::test_the_store_backfills_run_metrics_of_runs_recorded_before_it",
    "test_cli_input.py::test_bad_scenario_in_a_real_process",
    "test_cli_input.py::test_good_scenario_writes_run",
    "test_cli_input.py::test_missing_file",
    "test_cli_input.py::test_unparsable_toml",
    "test_compare.py::test_compare_runs_every_combination_on_the_same_flights",
    "test_compare.py::test_feasible_missions_with_the_vehicle_stages",
    "test_compare.py::test_several_seeds_give_mean_and_std",
    "test_dilation.py::test_invariants_on_random_trajectories",
    "test_envelope.py::test_envelope_traffic_is_the_same_on_both_kernel_paths",
    "test_envelope.py::test_no_command_leaves_the_envelope",
    "test_envelope.py::test_planners_plan_only_what_the_envelope_allows",
    "test_envelope.py::test_random_encounters_fly_only_the_envelope",
    "test_envelope_none.py::test_paper_run_tables_are_mains",
    "test_envelope_none.py::test_traffic_tables_are_mains",
    "test_layering.py::test_allowed_exceptions_still_exist",
    "test_layering.py::test_no_import_cycles",
    "test_orca.py::test_batched_programs_match_an_independent_solver",
    "test_planning_sim.py::test_flown_plans_follow_the_trajectory_invariant",
    "test_planning_sim.py::test_strategic_flights_keep_separation",
    "test_reliability_inputs.py::test_non_finite_override_blames_the_overrides",
    "test_reliability_rundir.py::test_read_only_report_is_refused_and_leaves_nothing_also_as_root",
    "test_reliability_rundir.py::test_report_leftovers_of_a_dead_process_are_removed",
    "test_reliability_rundir.py::test_sensitivity_is_refused_while_the_run_directory_is_written",
    "test_reliability_sweep.py::test_a_sweep_with_failed_runs_exits_non_zero",
    "test_reliability_sweep.py::test_base_seed_at_the_top_of_the_range",
    "test_reliability_sweep.py::test_store_held_by_another_program_is_one_line",
    "test_reliability_sweep.py::test_the_progress_line_shows_the_eta_once_runs_finished",
    "test_sweep_run.py::test_a_run_waits_for_a_dying_worker_of_an_earlier_attempt",
    "test_sweep_run.py::test_summary_frame_and_figures",
    "test_terminal.py::test_a_departure_never_uses_an_occupied_pad",
    "test_terminal.py::test_the_same_scenario_gives_the_same_tables",
    "test_traffic_kernels.py::test_large_run_with_spatial_reordering_same_on_both_paths",
    "test_traffic_kernels.py::test_random_scenarios_same_on_both_paths",
    "test_traffic_mvp.py::test_resolved_velocity_respects_bounds",
    "test_traffic_sim.py::test_paper_scenario_mvp_vs_straight",
    "test_traffic_sim.py::test_poisson_departures_are_a_poisson_process",
    "test_traffic_sim.py::test_property_steps_bounded",
    "test_traffic_stream.py::test_streamed_trajectories_equal_the_in_memory_table",
    "test_vehicle_overrides.py::test_sweep_axis_over_a_vehicle_override",
    "test_vertiport_pipeline.py::test_city_example_capacity_study_in_one_command",
    "test_vertiport_pipeline.py::test_paper_scenario_tables_unchanged",
    "test_vertiport_pipeline.py::test_report_has_the_vertiport_panel",
})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests listed above ``slow`` (besides those marked in their own files)."""
    for item in items:
        module = item.path.stem
        name = f"{item.path.name}::{getattr(item, 'originalname', item.name)}"
        if module in SLOW_MODULES or name in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
