"""The verdict as a safety case (issue 21) and the one table of events (issue 19): the plumbing
of `safesep run` with a stand-in of the truth engine's interface (tests/fake_truth.py), an
event added in a test-only table counted, summarised and labelled, acceptance with sources."""

import json
import sys

import numpy as np
import pytest

import fake_truth
import safesep.report.sections
import safesep.truth.engine
import safesep.truth.fields
from safesep.cli import main
from safesep.mission.events import EVENT, EVENT_TABLE, Event
from safesep.report.htmlreport import environment
from safesep.mission.files import default_mission
from safesep.studies.pipeline import run_all
from safesep.studies.acceptance.safetycase import run_safety_case, safety_case, thresholds_of
from safesep.report.summary import build_summary
from safesep.studies.acceptance.verdict import verdict

SAMPLES = 2000


@pytest.fixture
def truth(monkeypatch):
    """The stand-in truth engine in place of safesep.truth.engine.run_truth and the linear model's
    safesep.truth.fields.linear_physical_fields (what the safety case calls)."""
    monkeypatch.setattr(safesep.truth.fields, "linear_physical_fields", fake_truth.linear_physical_fields)
    monkeypatch.setattr(safesep.truth.engine, "run_truth", fake_truth.run_truth)
    monkeypatch.setattr(fake_truth, "RN_SHIFT_M", 0.0)
    fake_truth.CALLS.clear()
    return fake_truth


def _case(mission, model="nonlinear", table=EVENT_TABLE, samples=SAMPLES):
    b = run_all(mission, samples=samples, seed=5)
    case = run_safety_case(mission, b.design, samples=samples, seed=5, p_m_s=b.nominal.p_m_s, model=model, table=table)
    return b, case


def test_the_truth_model_decides_and_the_linear_counts_stand_beside(truth):
    m = default_mission().replace(acceptance={"approach_max": 1.0, "evaporation_max": 1.0, "passive_safety_max": 1.0,
                                              "recontact_max": 1.0, "distance_3d_max": 1.0, "early_phase_max": 1.0})
    truth.RN_SHIFT_M = 1e4  # every truth sample below the R-N limit, no linear one shifted
    b, case = _case(m)
    s = build_summary(b, case=case)
    rn = s["events"]["rn_below_min"]
    assert s["verdict"]["model"] == "nonlinear" and rn["truth"]["count"] == SAMPLES
    assert rn["linear"]["count"] < SAMPLES and rn["paired"]["truth_only"] == SAMPLES - rn["linear"]["count"]
    assert rn["paired"]["mcnemar_p_value"] < 1e-6
    assert rn["source"] == "mission" and rn["advisory"] is False and rn["threshold"] == 1.0
    assert s["verdict"]["status"] == "PASS"  # every threshold at 1
    # the window and range of [camera] reach the engine; the same seed and samples for both models
    assert truth.CALLS == [(SAMPLES, 5, 0.055, (0.0, 3600.0), 10000.0)]


def test_only_the_truth_models_r_n_violation_fails_the_verdict(truth):
    m = default_mission().replace(acceptance={"approach_max": 1.0, "evaporation_max": 1.0, "recontact_max": 1.0, "distance_3d_max": 1.0, "early_phase_max": 1.0,
                                              "passive_safety_max": 0.5})
    truth.RN_SHIFT_M = 1e4
    b, case = _case(m)
    s = build_summary(b, case=case)
    assert s["events"]["rn_below_min"]["linear"]["count"] < 0.1 * SAMPLES
    assert s["verdict"]["status"] == "FAIL"
    assert len(s["verdict"]["reasons"]) == 1 and s["verdict"]["reasons"][0].startswith(EVENT["rn_below_min"].label)
    assert "acceptance.passive_safety_max" in s["verdict"]["reasons"][0]
    b, lin = _case(m, model="linear")  # the fast path does not see it
    s = build_summary(b, case=lin)
    assert s["verdict"]["model"] == "linear" and s["verdict"]["status"] == "PASS"


def test_an_advisory_threshold_is_shown_not_failing():
    th = thresholds_of(default_mission(), 596.0, 805.0)
    n = 100
    f = {"ada_e2_m": -np.ones(n), "adlambda_e24_m": np.full(n, 9e3), "ade_e2_m": np.full(n, 590.0),
         "adi_e2_m": np.full(n, 400.0), "rn_min_after_burn2_m": np.full(n, 400.0), "d3_min_m": np.full(n, 900.0),
         "d3_min_before_burn2_m": np.full(n, 2800.0), "cam_fov_out_frac": np.zeros(n), "cam_range_out_frac": np.ones(n), "cam_out_frac": np.ones(n)}
    acc = default_mission().acceptance.model_copy(update={"approach_max": 0.5, "evaporation_max": 0.5,
                                                          "passive_safety_max": 0.5, "recontact_max": 0.5, "distance_3d_max": 0.5, "early_phase_max": 0.5})
    case = safety_case(f, f, acc, th)
    v = verdict([], case["verdict_events"], case["model"])
    assert v["status"] == "PASS" and len(v["advisories"]) == 1 and v["advisories"][0].startswith("Camera: out of view")
    assert case["events"]["camera_out"]["fraction"]["truth"] == {"mean": 1.0, "max": 1.0}


def test_every_event_with_a_limit_is_judged_or_says_why_not():
    for e in EVENT_TABLE:
        assert (e.acceptance is None) != (e.not_judged is None), e.name
        assert e.acceptance is None or e.acceptance in {"approach", "evaporation", "visibility", "passive_safety",
                                                       "recontact", "early_phase", "distance_3d"}
    a = default_mission().acceptance
    assert (a.approach_source, a.evaporation_source, a.visibility_advisory, a.approach_advisory) == \
        ("paper", "paper", True, False)
    assert (a.passive_safety_advisory, a.distance_3d_advisory, a.recontact_advisory) == (False, False, False)


def test_an_event_added_in_a_test_table_is_counted_summarised_and_labelled(truth):
    far = Event("far_e24", "Far at E24 (test event)", "far (test)", "a dlambda beyond 9 km at E24",
                "a test event", "E24", "drift", ("adlambda_e24",),
                lambda rows, th: th.want * rows["adlambda_e24"] - 9000.0, not_judged="a test event")
    m = default_mission()
    b, case = _case(m, table=EVENT_TABLE + (far,))
    s = build_summary(b, case=case)
    adl = case["events"]["far_e24"]["truth"]
    # its count is that of the run's own per-sample fields
    f = truth.run_truth(m, samples=SAMPLES, seed=5, p_m_s=0.055, camera_range_m=1e4).fields
    assert adl["count"] == int(np.count_nonzero(f["adlambda_e24_m"] > 9000.0)) > 0
    assert s["events"]["far_e24"]["label"] == "Far at E24 (test event)"
    html = environment().get_template("section_safety_case.html").render(s=s, sec={})
    assert 'id="event-far_e24"' in html and "Far at E24 (test event)" in html


def test_cli_run_model_and_truth_samples(truth, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(safesep.report.sections, "build_sections", lambda *a, **k: ({}, {}))  # the options are under test
    out = tmp_path / "r"
    code = main(["run", "--samples", "1000", "--truth-samples", "300", "--model", "linear", "-o", str(out)])
    s = json.loads((out / "summary.json").read_text())
    assert code == 1 and s["verdict"]["status"] == "FAIL"  # 0 of 300 cannot show 0.1 %: exit status 1
    assert s["verdict"]["model"] == "linear" and s["safety_case"]["samples"] == 300
    assert s["events"]["approach_e2"]["truth"] is None and s["events"]["approach_e2"]["linear"]["samples"] == 300
    assert "Decided on the <b>linear model</b>" in (out / "report.html").read_text()
    capsys.readouterr()
    assert main(["run", "--samples", "1000", "--truth-samples", "0", "-o", str(tmp_path / "x")]) == 2
    assert capsys.readouterr().err == ("safesep: error: --truth-samples = 0: must be a whole number of at "
                                       "least 1\n")
    assert not (tmp_path / "x").exists()


def test_a_mission_where_only_the_truth_model_breaks_the_r_n_limit_fails():
    """Low inclination (20 deg): J2 turns the relative e vector about 12 deg a day against the
    i vector, which the linear (Keplerian) model keeps fixed, so the truth model's R-N
    distance after burn 2 shrinks below a limit of 175 m that the linear model clears by
    7 m. The linear model's 0 of 100 (95 % bound 3.7 %) passes a 5 % threshold; the truth
    model's count fails it."""
    m = default_mission().replace(carrier={"inclination_deg": 20.0}, constraints={"min_rn_distance_m": 175.0},
                                  acceptance={"approach_max": 1.0, "evaporation_max": 1.0, "recontact_max": 1.0, "distance_3d_max": 1.0, "early_phase_max": 1.0,
                                              "passive_safety_max": 0.05})
    n = 100
    b = run_all(m, samples=n, seed=2015)
    verdicts = {}
    for model in ("nonlinear", "linear"):
        case = run_safety_case(m, b.design, samples=n, seed=2015, p_m_s=b.nominal.p_m_s, model=model)
        verdicts[model] = build_summary(b, case=case)
    rn = verdicts["nonlinear"]["events"]["rn_below_min"]
    assert rn["linear"]["count"] == 0 and rn["truth"]["count"] >= 2
    assert rn["paired"]["truth_only"] == rn["truth"]["count"] and rn["paired"]["linear_only"] == 0
    assert verdicts["linear"]["verdict"]["status"] == "PASS"
    v = verdicts["nonlinear"]["verdict"]
    assert v["status"] == "FAIL" and v["model"] == "nonlinear"
    assert len(v["reasons"]) == 1 and v["reasons"][0].startswith(EVENT["rn_below_min"].label + ": 95 % upper bound")
