"""The envelope verdict (issue 30): the mission states its solar envelope, every scenario is
judged on the truth model with |p| scheduled by the forecast, the p band from one truth run is
the truth model's, and the failure modes carry their probability, risk and recovery."""

import json
import math

import numpy as np
import pytest

from missionfile import write_mission
from safesep.cli import main
from safesep.mission.files import default_mission, load_mission
from safesep.mission.schema import MissionError
from safesep.studies.envelopes import pband
from safesep.studies.envelopes.envelope import _choose, intervals, run_envelope, sigma_with_forecast
from safesep.studies.failures.recovery import mode_samples, reaction_time_s
from safesep.studies.acceptance.safetycase import camera_window_s, thresholds_of
from safesep.studies.study import Study
from safesep.truth.engine import run_truth
from safesep.truth.fields import camera_setup
from safesep.truth.nonlinear import NonlinearModel

#: The few modes the CLI tests keep (each mode costs a week of propagation).
ONLY_BURN2_MISSED = "".join(
    f"[failure_modes.{m}]\nenabled = false\n" for m in ("nominal_no_third_maneuver", "burn2_timing", "burn2_direction",
                                                         "burn2_partial", "deployer_weak", "deployer_late",
                                                         "deployer_tipoff", "carrier_drag_area"))


@pytest.mark.parametrize("changes, drop, message", [
    ("[solar_scenarios]\nnames = []\n", ("envelope.density_source",),
     "missing [envelope] density_source: where the constant [drag] density_kg_m3 comes from; a mission states the "
     "solar activity it must be safe over: [solar_scenarios] (names, custom or f107_lognormal), or the constant "
     "density with its source"),
    ("[envelope]\nforecast_sigma = 0.2\n", ("envelope.forecast_source",),
     "envelope.forecast_sigma = 0.2: needs envelope.forecast_source (where the forecast's error comes from)"),
    ("[failure_modes.burn2_missed]\nprobability = 0.01\n", (),
     "failure_modes: probability = 0.01 needs its probability_source (an FMECA, a heritage figure)"),
])
def test_a_mission_without_its_envelope_or_sources_is_one_line(tmp_path, changes, drop, message):
    path = write_mission(tmp_path / "m.toml", changes, drop=drop)
    with pytest.raises(MissionError) as exc:
        load_mission(path)
    assert str(exc.value).endswith(message)
    assert "\n" not in str(exc.value)


def test_either_envelope_is_accepted(tmp_path):
    """The scenarios alone, or the constant density with its source alone."""
    load_mission(write_mission(tmp_path / "a.toml", "", drop=("envelope.density_source",)))
    m = load_mission(write_mission(tmp_path / "b.toml", "[solar_scenarios]\nnames = []\n"))
    assert m.envelope.density_source.startswith("the paper's assumed density")


def test_the_forecast_dispersion_has_the_products_variance():
    # Var[(1 + a z1)(1 + b z2)] = a^2 + b^2 + a^2 b^2 for independent standard normals z1, z2.
    rng = np.random.default_rng(1)
    z = rng.standard_normal((2, 400_000))
    prod = (1 + 0.2 * z[0]) * (1 + 0.15 * z[1])
    assert abs(np.std(prod) - sigma_with_forecast(0.2, 0.15)) < 2e-3


def test_the_schedule_picks_the_largest_margin_ties_to_the_missions_p():
    grid = [0.04, 0.05, 0.06, 0.07]
    assert _choose(grid, [False, True, True, True], [2.0, 0.5, 0.4, 0.4], 0.055) == 0.06
    assert _choose(grid, [False] * 4, [3.0, 1.5, 1.2, 2.0], 0.055) == 0.06  # none admissible: the least bad
    assert intervals(grid, [False, True, True, False]) == [[0.05, 0.06]]


@pytest.fixture(scope="module")
def truth_pair():
    """The truth fields of 48 releases at p_ref and, directly, at two other p."""
    m = default_mission()
    study = Study.from_mission(m, samples=48, seed=7)
    cam = camera_setup(m, camera_window_s(m), m.camera.detection_range_m)
    out = {}
    for p in (0.055, 0.045, 0.068):
        nm = NonlinearModel.from_mission(m, "j2+drag", p, design=study.design)
        out[p] = run_truth(m, samples=48, seed=7, p_m_s=p, camera_window_s=cam.window_s, camera_range_m=cam.range_m,
                           model=nm, workers=1).fields
    return m, study, cam, out


@pytest.mark.parametrize("p", [0.045, 0.068])
def test_the_band_estimate_is_within_its_bounds_of_direct_truth_runs(truth_pair, p):
    """The drift fields' first-order estimate from p_ref within DRIFT_SLACK of a direct truth run at
    p, and the minima's bound below the direct values: what the band's settled releases rely on."""
    m, study, cam, fields = truth_pair
    ref, direct = fields[0.055], fields[p]
    th = thresholds_of(m, study.design.bounds_m["ade"][1], study.design.bounds_m["adi"][1])
    slopes = pband.p_slopes(study.model, 7, 48, 0.055)
    rows, _ = pband.band_rows(ref, slopes, p, 0.055, th)
    dp = p - 0.055
    for key, s in (("ada_e2_m", slopes[0][0]), ("adlambda_e24_m", slopes[1][1])):
        rel, slack = pband.DRIFT_SLACK[key]
        est = ref[key] + s * dp
        assert np.all(np.abs(est - direct[key]) <= rel * np.abs(s * dp) + slack), key
    low = ref["rn_min_after_burn2_m"] - pband._rn_bound_m(slopes[0], dp)
    assert np.all(direct["rn_min_after_burn2_m"] >= low)
    # the early phase does not depend on p
    assert np.allclose(direct["d3_min_before_burn2_m"], ref["d3_min_before_burn2_m"], rtol=0, atol=1e-6)


def test_judging_a_p_propagates_only_the_undecided_releases_again(truth_pair):
    m, study, cam, fields = truth_pair
    th = thresholds_of(m, study.design.bounds_m["ade"][1], study.design.bounds_m["adi"][1])
    slopes = pband.p_slopes(study.model, 7, 48, 0.055)
    seen = []

    def evaluate(idx, p):
        seen.append((p, list(idx)))
        return {k: v[idx] for k, v in fields[p].items()}

    events = pband.hard_events(m.acceptance)
    judged, again = pband.judge_p(evaluate, fields[0.055], slopes, 0.068, 0.055, th, events, exact=True)
    exact = {e.name: int(np.count_nonzero(pband._flags(fields[0.068], events, th)[e.name])) for e, _, _ in events}
    assert {k: v["count"] for k, v in judged["events"].items()} == exact
    assert again == sum(len(i) for _, i in seen) < 48


@pytest.mark.parametrize("events_at_p", [60, 0])
def test_an_inadmissible_p_stops_at_the_events_that_prove_it_and_an_admissible_one_is_settled_in_full(
        truth_pair, monkeypatch, events_at_p):
    """``stop_early``: the releases near the R-N limit propagated again the most likely first
    (smallest R-N minimum), in batches; p proven inadmissible by the first batch's events stops
    there (``exact`` False, the same admissibility as settling all), an admissible p is settled in
    full with the exact counts."""
    m, study, cam, fields = truth_pair
    th = thresholds_of(m, study.design.bounds_m["ade"][1], study.design.bounds_m["adi"][1])
    reps = 10  # 480 releases: the 48 of the fixture ten times
    ref = {k: np.tile(v, reps) for k, v in fields[0.055].items()}
    slopes = tuple(np.tile(s, reps) for s in pband.p_slopes(study.model, 7, 48, 0.055))
    n = ref["status"].size
    ref["status"][:] = 0
    ref["rn_min_after_burn2_m"] = th.min_rn_m + np.linspace(1.0, 2.0, n)  # every release near the limit
    at_p = {k: np.array(v, copy=True) for k, v in ref.items()}
    at_p["rn_min_after_burn2_m"] = np.where(np.arange(n) < events_at_p, th.min_rn_m - 1.0, th.min_rn_m + 50.0)
    rn = [(e, 0.05, src) for e, _, src in pband.hard_events(m.acceptance) if e.name == "rn_below_min"]
    calls = []

    def evaluate(idx, p):
        calls.append(len(idx))
        return {k: v[idx] for k, v in at_p.items()}

    monkeypatch.setattr(pband, "FIRST_BATCH", 16)
    full, n_full = pband.judge_p(evaluate, ref, slopes, 0.068, 0.055, th, rn)
    early, n_early = pband.judge_p(evaluate, ref, slopes, 0.068, 0.055, th, rn, stop_early=True)
    assert early["admissible"] == full["admissible"] == (events_at_p == 0)
    assert n_full == n
    if events_at_p:  # 16 events of 480 already put the 95 % bound above 5 %
        assert (n_early, early["exact"], full["exact"]) == (16, False, True)
        assert calls[-1] == 16
    else:
        assert n_early == n and early["exact"]
        assert early["events"] == full["events"]
        assert calls[1:] == [16, 32, 64, 128, 240]  # doubling batches, all 480


def test_the_envelope_judges_every_scenario_on_the_truth_model():
    m = default_mission()
    study = Study.from_mission(m, samples=300, seed=3)
    env = run_envelope(study, workers=1)
    names = [s.scenario.name for s in env.scenarios]
    assert names == ["low", "mean", "high"]
    for s in env.scenarios:
        d = s.to_dict()
        assert d["model"] == "nonlinear" and d["samples"] == 300
        assert d["status"] == "FAIL"  # 300 samples cannot show 0.1 %: said so
        assert any(a.startswith("below resolution: 300 samples") for a in d["advice"])
        assert math.isclose(d["sigma_delta_b"], sigma_with_forecast(0.2, 0.15))
    dens = [s.density_kg_m3 for s in env.scenarios]
    assert dens[0] < 1e-13 < dens[1] < 1e-12 < dens[2]  # ECSS low, moderate, high at 515 km


def test_failure_mode_sizing_and_reaction_time():
    m = default_mission()
    assert mode_samples(m, None) == m.failure_modes.samples
    # 3.84 q / T: 1e-2 / 1e-4 (recontact) resolved by 385 samples
    assert mode_samples(m, 1e-2) == 385
    assert reaction_time_s([100.0, 5000.0, 9000.0], 4000.0, 1800.0) == (2800.0, 5000.0)
    assert reaction_time_s([100.0], 4000.0, 1800.0) == (None, None)


def test_contingency_exits_1_when_a_mode_needs_an_on_board_response(tmp_path, capsys):
    ok = write_mission(tmp_path / "ok.toml", ONLY_BURN2_MISSED)
    assert main(["contingency", str(ok), "--samples", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rec = next(r for r in data["modes"] if r["mode"] == "burn2_missed")["recovery"]
    assert rec["action"] == "retry burn 2" and rec["in_time"]
    # the next Svalbard contact after the missed burn, 2.38 h after the release: 03:32:15 UTC (README's table)
    assert abs(rec["next_contact_s"] - 3.15 * 3600) < 60.0
    slow = write_mission(tmp_path / "slow.toml", ONLY_BURN2_MISSED + "[operations]\ncommand_lead_time_s = 200000.0\n")
    assert main(["contingency", str(slow), "--samples", "1"]) == 1
    err = capsys.readouterr().err
    assert err.strip() == "safesep: 1 failure mode(s) unsafe without a recovery in time: burn 2 missed"
