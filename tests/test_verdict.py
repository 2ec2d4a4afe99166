"""The report's verdict and check statuses (issue 12): every bound its own line, WAIVED only
with the mission's reason, PASS/FAIL against the mission's acceptance thresholds."""

import pytest

from safesep.mission.design import design_separation
from safesep.mission.files import default_mission
from safesep.studies.pipeline import run_all
from safesep.studies.acceptance.safetycase import run_safety_case
from safesep.report.summary import build_summary
from safesep.studies.acceptance.verdict import checks_with_status, verdict

#: Small runs: the logic is under test, not the statistics.
SAMPLES = 2000


def _with_case(m):
    """A run bundle and its safety case on the truth model (same samples)."""
    b = run_all(m, samples=SAMPLES)
    return b, run_safety_case(m, b.design, samples=200, seed=b.nominal.seed, p_m_s=b.nominal.p_m_s)


def lower_bound(checks):
    (c,) = [c for c in checks if c["identifier"] == "Eq. (22)" and "lower bound" in c["description"]]
    return c


def test_the_built_in_mission_waives_the_eq22_lower_bound_with_the_papers_reason():
    m = default_mission()
    c = lower_bound(checks_with_status(design_separation(m), m))
    assert c["value"] == 0.055 and c["limit"] == pytest.approx(0.0732231, abs=1e-7)  # SPEC's 3-sigma p
    assert not c["passed"] and c["status"] == "WAIVED"
    assert c["waiver"].startswith("reproduces the paper, not a granted waiver")


def test_below_the_lower_bound_without_a_waiver_fails_the_verdict_and_names_the_line():
    m = default_mission().replace(acceptance={"eq22_lower_bound_waiver": None, "approach_max": 1.0,
                                              "evaporation_max": 1.0, "visibility_max": 1.0, "passive_safety_max": 1.0,
                                              "recontact_max": 1.0, "distance_3d_max": 1.0, "early_phase_max": 1.0})
    b, case = _with_case(m)
    s = build_summary(b, case=case)
    c = lower_bound(s["checks"])
    assert c["status"] == "FAIL" and c["waiver"] is None
    assert s["verdict"]["status"] == "FAIL"
    assert s["verdict"]["reasons"] == ["Eq. (22): |p| at least the 3-sigma value of Eq. (21) (lower bound of the "
                                       "drift-reduction range) is not met"]


def test_within_every_threshold_and_bound_the_verdict_passes():
    m = default_mission().replace(montecarlo={"p_m_s": 0.08}, acceptance={"approach_max": 0.5, "evaporation_max": 0.5,
                                                                           "visibility_max": 0.5, "passive_safety_max": 0.5,
                                                                           "recontact_max": 0.5, "distance_3d_max": 0.5, "early_phase_max": 0.5})
    b, case = _with_case(m)
    s = build_summary(b, case=case)
    assert lower_bound(s["checks"])["status"] == "PASS"
    assert s["verdict"] == {**s["verdict"], "status": "PASS", "reasons": []}
    assert len(s["verdict"]["smallest_margins"]) == 3


def _event(count, samples, threshold=0.001, advisory=False):
    """A judged event of the safety case (safesep.studies.acceptance.safetycase) with its Wilson interval."""
    from safesep.engine.stats import wilson_interval

    upper = wilson_interval(count, samples)[1]
    status = "PASS" if upper <= threshold else ("ADVISORY" if advisory else "FAIL")
    return {"event": "approach_e2", "label": "Approach", "threshold": threshold, "estimate": count / samples,
            "upper95": upper, "count": count, "samples": samples, "status": status, "advisory": advisory,
            "source": "paper", "acceptance_field": "acceptance.approach_max"}


def test_the_95_percent_upper_bound_decides_not_the_estimate():
    """0 events in 2000 samples: the estimate is 0 but the Wilson upper bound (0.19 %) is above
    the paper's 0.1 %: too few samples to accept."""
    v = verdict([], [_event(0, 2000)])
    assert v["status"] == "FAIL" and v["model"] == "nonlinear"
    assert v["reasons"] == ["Approach: 95 % upper bound 0.1917 % > threshold 0.1 % (acceptance.approach_max, paper)"]
    assert verdict([], [_event(0, 20000)])["status"] == "PASS"


def test_an_advisory_event_is_listed_not_failing():
    v = verdict([], [_event(0, 2000, advisory=True)], "linear")
    assert v["status"] == "PASS" and v["reasons"] == [] and len(v["advisories"]) == 1
    assert v["advisories"][0].endswith("(acceptance.approach_max, paper; linear model)")


def test_a_judged_event_not_computed_fails():
    v = verdict([], [{"event": "recontact", "status": "NOT COMPUTED", "acceptance_field": "acceptance.recontact_max"}],
                "linear")
    assert v["reasons"] == ["recontact: not computed on the linear model (acceptance.recontact_max)"]


def test_a_failed_check_fails_the_verdict():
    c = {"identifier": "visibility 2", "description": "camera FOV in R", "status": "FAIL"}
    assert verdict([c], [])["reasons"] == ["visibility 2: camera FOV in R is not met"]
