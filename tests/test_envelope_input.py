"""Bad envelope, wind and temperature input through the CLI: one line naming the file, the
field and the problem, exit code 2, nothing written (the stages' checks run before any)."""

from __future__ import annotations

import pytest
from helpers import assert_bad_scenario_file, assert_one_line_error, invoke

CASES = {
    "envelope_mode": ('[traffic]\nenvelope = "aircraft"\n', "traffic.envelope", "'none'"),
    "stall_margin": ("[vehicle.envelope]\nstall_margin = 0.9\n",
                     "vehicle.envelope.stall_margin", "greater than or equal to 1"),
    "bank": ('[vehicle.envelope]\nmax_bank = "85 deg"\n', "vehicle.envelope.max_bank", "less"),
    "speeds_reversed": ('[vehicle.envelope]\nmin_airspeed = "60 m/s"\nmax_airspeed = "50 m/s"\n',
                        "vehicle.envelope", "must be below max_airspeed"),
    "no_airspeed_left": ('[traffic]\nenvelope = "vehicle"\n[vehicle.envelope]\n'
                         'min_airspeed = "90 m/s"\n', "vehicle.envelope", "no airspeed is left"),
    "turn_rate_unit": ('[vehicle.envelope]\nmax_turn_rate = "3 deg"\n',
                       "vehicle.envelope.max_turn_rate", "unknown angular_speed unit"),
    "wind_negative": ('[weather.wind]\nspeed = "-5 m/s"\n', "weather.wind.speed", "greater"),
    "wind_nan": ("[weather.wind]\nspeed = nan\n", "weather.wind.speed", "finite"),
    "wind_two_sources": ('[weather.wind]\nspeed = "5 m/s"\nfile = "w.csv"\n', "weather.wind",
                         "give one of speed, levels or file"),
    "wind_levels_order": ("[weather.wind]\nlevels = [{altitude = 500, speed = 5, direction = 0},"
                          " {altitude = 100, speed = 3, direction = 0}]\n", "weather.wind",
                          "increasing altitude"),
    "wind_file_missing": ('[weather.wind]\nfile = "nowhere.csv"\n', "weather.wind.file",
                          "not found"),
    "cold_day": ('[weather]\ntemperature_offset = "-100 K"\n', "weather.temperature_offset",
                 "greater than or equal to -80"),
    "sipp_in_envelope": ('[traffic]\nenvelope = "vehicle"\naccess = "strategic"\n'
                         '[traffic.strategic]\nplanner = "sipp"\n', "traffic.strategic.planner",
                         "cannot plan within the vehicle's envelope"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_envelope_or_weather(tmp_path, case):
    assert_bad_scenario_file(tmp_path, *CASES[case])


@pytest.mark.parametrize("grid, words", [
    ("x,y,u,v\n0,0,1,1\n1000,1000,1,1\n", ("wind.csv", "not a regular grid")),
    ("x,y,u\n0,0,1\n", ("wind.csv", "missing column(s) v")),
    ("x,y,u,v\n0,0,1,inf\n", ("wind.csv", "row 1", "not a finite number")),
])
def test_bad_wind_grid_file(tmp_path, grid, words):
    (tmp_path / "wind.csv").write_text(grid)
    path = tmp_path / "s.toml"
    path.write_text('[weather.wind]\nfile = "wind.csv"\n')
    out = tmp_path / "run"
    assert_one_line_error(invoke("run", str(path), "-o", str(out)), *words)
    assert not out.exists()
