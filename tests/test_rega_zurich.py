"""The packaged observed-flight example: `uamsim run rega_zurich` (needs the tracks extra)."""

from __future__ import annotations

import importlib.util
import math

import pandas as pd
import pytest
from typer.testing import CliRunner

from uamsim.cli import app
from uamsim.pipeline import run_pipeline
from uamsim.scenario import load_scenario

HAS_SAMPLES = importlib.util.find_spec("traffic") is not None
needs_samples = pytest.mark.skipif(not HAS_SAMPLES, reason="the traffic package (its ADS-B "
                                   "samples) is not installed: pip install 'uamsim[tracks]'")


def test_without_the_extra_one_line_says_how_to_install(tmp_path, monkeypatch):
    import uamsim.tracks.read as read

    monkeypatch.setattr(read.importlib.util, "find_spec", lambda name: None)
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["run", "rega_zurich", "-o", str(out)])
    assert result.exit_code == 2
    line = result.output.strip()
    assert len(line.splitlines()) == 1
    assert "pip install 'uamsim[tracks]'" in line and "ambulances/rega_zh" in line
    assert not out.exists()


def test_the_scenario_validates_without_the_extra():
    sc = load_scenario("rega_zurich")
    assert sc.demand.model == "tracks" and sc.demand.tracks.sample == "ambulances/rega_zh"
    assert sc.dilation.mode == "observed" and sc.vehicle.file == "lift_cruise_cora"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """``uamsim run rega_zurich`` with the Cora and with the multicopter (one run each)."""
    if not HAS_SAMPLES:
        pytest.skip("the traffic package (its ADS-B samples) is not installed: "
                    "pip install 'uamsim[tracks]'")
    root = tmp_path_factory.mktemp("rega")
    out = {}
    for name, extra in (("cora", []), ("multicopter", ["--vehicle", "multicopter_suave"])):
        result = CliRunner().invoke(app, ["run", "rega_zurich", *extra, "-o",
                                          str(root / name)])
        assert result.exit_code == 0, result.output
        out[name] = (root / name, result.output)
    return out


def _tables(run_dir):
    return {name: pd.read_parquet(run_dir / f"{name}.parquet")
            for name in ("segments", "segment_results", "mission_results", "timeseries")}


@needs_samples
def test_rega_zurich_end_to_end_with_the_cora_and_the_multicopter(runs):
    (cora, output), (multi, _) = runs["cora"], runs["multicopter"]
    assert "Mission feasibility (paper Table 2)" in output
    fl = pd.read_parquet(cora / "flights.parquet")
    assert fl["source_id"].tolist() == ["4b43ac"]  # REGA1's ICAO address in the sample
    assert 5 < fl["arrival"].iloc[0] / 60 < 6        # a 5.6 min track
    seg = pd.read_parquet(cora / "segments.parquet")
    assert seg["note"].str.contains("observed:takeoff_not_observed").sum() == 1
    assert (cora / "report" / "airspace_map.png").is_file()
    a = pd.read_parquet(cora / "mission_results.parquet")
    b = pd.read_parquet(multi / "mission_results.parquet")
    assert len(a) == len(b) == 1
    # the same observed mission, two vehicles: the same range, their own energy
    assert a["range"].iloc[0] == pytest.approx(b["range"].iloc[0])
    assert a["energy_used"].iloc[0] != pytest.approx(b["energy_used"].iloc[0], rel=1e-3)
    for to in ("traffic", "bluesky", "geojson"):
        assert CliRunner().invoke(app, ["export", str(cora), "--to", to]).exit_code == 0


G = 9.80665
RHO = 1.20      # ISA between 0 and 500 m above the reference (1.225-1.167 kg/m^3)


def _mission(seg):
    """Duration, time-mean airspeed, total climb, and the speed gained from the first
    sample to the fastest, of the observed mission (the dilation's segments: the evaluation's
    input, not its output)."""
    dur = seg["t_end"] - seg["t_start"]
    v = 0.5 * (seg["speed_start"] + seg["speed_end"])
    dh = seg["alt_end"] - seg["alt_start"]
    vmax = float(seg[["speed_start", "speed_end"]].max().max())
    return (float(dur.sum()), float((v * dur).sum() / dur.sum()), float(dh[dh > 0].sum()),
            float(seg["speed_start"].iloc[0]), vmax)


@needs_samples
def test_cora_verdict_the_pusher_continuous_rating_binds_in_the_transition_climb(runs):
    """The Cora fails the REGA flight on its pusher motor's continuous current, in the
    transition climb where the helicopter accelerated while climbing, and on nothing else.

    Hand reasoning for the failing segment (Cora file: m = 2450 lb = 1111.3 kg, W = 10,898 N;
    S = 10.76 m^2, C_D0 + increment = 0.0286 + 0.0243 = 0.0529; the pusher's design point,
    which sets its continuous rating, is 3054 N at 110 mph): the pusher must give at least
    m a + D0 (the lift rotors may carry the weight and the climb) and at most
    m a + D + W sin(gamma) (all of the climb). For the segment that fails (checked below:
    a > 1 m/s^2, about 900 ft/min at about 39 m/s) m a ~ 1111 x 1.2 = 1330 N,
    D0 = 0.5 x 1.2 x 39^2 x 10.76 x 0.0529 = 520 N, W sin(gamma) = 10,898 x 4.57 / 39
    = 1280 N: between ~1850 and ~3300 N, so about its design thrust - about its rated
    current, not 1.5 x it (the peak limit) - at a lower speed: a small excess, and only of
    the continuous rating.
    """
    seg_in = _tables(runs["cora"][0])
    seg, sr, mr = seg_in["segments"], seg_in["segment_results"], seg_in["mission_results"]
    m = mr.iloc[0]
    assert not bool(m["feasible"])
    assert m["first_failed_segment"] == "transition_climb"
    assert m["reason"] == m["binding_limit"] == "forward_motor_continuous"
    bad = sr[~sr["feasible"]]
    assert set(bad["reason"]) == {"forward_motor_continuous"}
    k = int(sr["margin_forward_motor_continuous"].idxmin())
    s = seg.loc[k]
    a = (s["speed_end"] - s["speed_start"]) / (s["t_end"] - s["t_start"])
    v = 0.5 * (s["speed_start"] + s["speed_end"])
    mass, w = 1111.3, 1111.3 * G
    lo = mass * a + 0.5 * RHO * v**2 * 10.76 * 0.0529
    hi = lo + w * s["vs_start"] / v + 0.5 * RHO * v**2 * 10.76 * 0.0576 * 1.2**2  # C_L <= 1.2
    assert a > 1.0 and s["vs_start"] > 500 * 0.3048 / 60 and s["segment"] == "transition_climb"
    assert lo < 3054.0 < hi
    # a small excess of the rating (within 25 %), below the peak (1.5 x) and throttle 1
    assert -0.25 < m["binding_margin"] < 0
    assert sr["margin_forward_motor_current"].min() > 0   # NaN (motor off) skipped
    assert sr["max_forward_throttle"].max() < 1
    # battery: 61.7 kWh pack (119s36p of 4.0 Ah, 3.6 V cells); the state of charge falls by
    # about the energy drawn over the pack's energy (charge x a voltage near nominal)
    assert m["final_soc"] == pytest.approx(1 - m["energy_used"] / 3.6e6 / 61.7, abs=0.02)


@needs_samples
def test_cora_verdict_rests_on_the_continuous_current_window(tmp_path):
    """The continuous limit is an RMS over each segment, and an observed segment is one
    resampling step: at 10 s steps instead of 5 s the RMS window doubles, the 5 s excess is
    averaged with the milder seconds around it and the Cora flies the mission - still bound
    by the same limit, now with a small margin (docs/tracks.md)."""
    sc = load_scenario("rega_zurich")
    sc.traffic.dt = 10.0
    run_pipeline(sc, tmp_path / "run", ["traffic", "dilation", "evaluation"])
    m = pd.read_parquet(tmp_path / "run" / "mission_results.parquet").iloc[0]
    assert bool(m["feasible"])
    assert m["binding_limit"] == "forward_motor_continuous" and 0 < m["binding_margin"] < 0.25


@needs_samples
def test_cora_energy_is_level_flight_power_times_time_plus_climb(runs):
    """The Cora's energy against a hand estimate from the mission's duration t, time-mean
    airspeed V, total climb H and speed gained (from the dilation's segments).

    Level wing-borne flight at V (Cora file: W = 10,898 N, S = 10.76 m^2, C_D0 0.0529 with the
    increment, k = 0.0576): C_L = W / (q S), D = q S (C_D0 + k C_L^2). At V = 40.3 m/s:
    q = 974 Pa, C_L = 1.04, D = 1208 N, P = D V = 48.7 kW. Chain: propeller by momentum
    theory with the file's figure of merit 0.88, eta_p = 0.88 V / (V + v_i),
    v_i = -V/2 + sqrt(V^2/4 + T / (2 rho A)), A = pi 1.0668^2 = 3.575 m^2: v_i = 3.2 m/s,
    eta_p = 0.815; motor and ESC 0.95 each: 0.736. So 66 kW x 338 s = 22.3 MJ; the climbs
    (H = 335 m) W H / 0.736 = 5.0 MJ; the speed gained (28 -> 52.8 m/s)
    0.5 m (52.8^2 - 28^2) / 0.736 = 1.5 MJ. Sum 28.8 MJ = 8.0 kWh. Not credited: the descents
    (a pusher cannot recover energy: the estimate is high there), and not counted: the
    rotor-borne transitions at both ends (lift rotors turning), the pack's I^2 R loss (a few
    %), the accelerations beyond the net gain. So the model's energy is at least the
    estimate and not more than a third above it.
    """
    t = _tables(runs["cora"][0])
    dur, v, climb, v0, vmax = _mission(t["segments"])
    w, mass, s_ref = 1111.3 * G, 1111.3, 10.76
    q = 0.5 * RHO * v**2
    cl = w / (q * s_ref)
    drag = q * s_ref * (0.0529 + 0.0576 * cl**2)
    vi = -v / 2 + (v**2 / 4 + drag / (2 * RHO * 3.575)) ** 0.5
    eta = 0.88 * v / (v + vi) * 0.95 * 0.95
    e_hand = (drag * v * dur + w * climb + 0.5 * mass * (vmax**2 - v0**2)) / eta
    e = t["mission_results"]["energy_used"].iloc[0]
    assert 1.0 < e / e_hand < 4 / 3, (e / 3.6e6, e_hand / 3.6e6)


@needs_samples
def test_multicopter_verdict_and_energy(runs):
    """The multicopter flies the REGA flight, bound by its rotors' throttle in the same
    accelerating climb that binds the Cora (the flight's largest demand: the tilted rotors give
    the acceleration and the climb besides the weight), with an energy near the hand estimate.

    Edgewise rotor flight at the time-mean airspeed V = 40.3 m/s (multicopter file:
    m = 2080 lb = 943.5 kg, W = 9253 N; six rotors of R = 3.95 ft = 1.204 m, A = 27.32 m^2,
    three blades of chord 0.066 m, sigma = 3 x 0.066 / (pi 1.204) = 0.0524, C_d0 0.01,
    kappa 1.15; drag area 0.25 m^2; fixed pitch at its design C_T: the design thrust W/5 at
    tip Mach 0.7 at 1000 ft (237.4 m/s, rho_d 1.112), so in flight at W/6 the tip speed is
    237.4 sqrt((5/6)(1.112/1.20)) = 208.6 m/s, mu = 0.19):
    parasite 0.5 rho f V^3 = 9.8 kW; induced (Glauert, high speed) kappa W^2 / (2 rho A V)
    = 37.3 kW; profile (sigma C_d0 / 8) rho A (Omega R)^3 (1 + 4.65 mu^2) = 22.7 kW;
    total 69.8 kW, / (0.95 x 0.95) = 77.4 kW. x 338 s = 26.2 MJ; climbs W H / 0.9025 = 3.4 MJ;
    speed gained 0.5 m (52.8^2 - 28^2) / 0.9025 = 1.0 MJ: 30.6 MJ = 8.5 kWh. The slow minute
    before the track ends (near hover: about twice the power) is not in it, the unrecovered
    descents are counted as level flight: within -10 % / +30 %.
    """
    t = _tables(runs["multicopter"][0])
    seg, sr, mr = t["segments"], t["segment_results"], t["mission_results"]
    m = mr.iloc[0]
    assert bool(m["feasible"]) and m["first_failed_segment"] == ""
    assert m["binding_limit"] == "lift_throttle" and 0 < m["binding_margin"] < 1
    cora = pd.read_parquet(runs["cora"][0] / "segment_results.parquet")
    assert sr["max_lift_throttle"].idxmax() == cora["margin_forward_motor_continuous"].idxmin()
    dur, v, climb, v0, vmax = _mission(seg)
    mass = 2080 * 0.45359237
    w = mass * G
    area = 6 * math.pi * 1.204**2
    tip = 0.7 * 340.3 * 0.9966 * math.sqrt((5 / 6) * (1.112 / RHO))  # a at 1000 ft: 339.2 m/s
    mu = v / tip
    shaft = (0.5 * RHO * 0.25 * v**3 + 1.15 * w**2 / (2 * RHO * area * v)
             + 3 * 0.066 / (math.pi * 1.204) * 0.01 / 8 * RHO * area * tip**3 * (1 + 4.65 * mu**2))
    eta = 0.95 * 0.95
    e_hand = (shaft * dur + w * climb + 0.5 * mass * (vmax**2 - v0**2)) / eta
    e = m["energy_used"]
    assert 0.9 < e / e_hand < 1.3, (e / 3.6e6, e_hand / 3.6e6)
