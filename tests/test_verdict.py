"""The report's verdict and check statuses (issue 12): every bound its own line, WAIVED only
with the mission's reason, PASS/FAIL against the mission's acceptance thresholds."""

import pytest

from safesep.design import design_separation
from safesep.mission import default_mission
from safesep.pipeline import run_all
from safesep.summary import build_summary
from safesep.verdict import checks_with_status, verdict

#: Small runs: the logic is under test, not the statistics.
SAMPLES = 2000


def lower_bound(checks):
    (c,) = [c for c in checks if c["identifier"] == "Eq. (22)" and "lower bound" in c["description"]]
    return c


def test_the_built_in_mission_waives_the_eq22_lower_bound_with_the_papers_reason():
    m = default_mission()
    c = lower_bound(checks_with_status(design_separation(m), m))
    assert c["value"] == 0.055 and c["limit"] == pytest.approx(0.0732231, abs=1e-7)  # SPEC's 3-sigma p
    assert not c["passed"] and c["status"] == "WAIVED"
    assert c["waiver"].startswith("drag helps")


def test_below_the_lower_bound_without_a_waiver_fails_the_verdict_and_names_the_line():
    m = default_mission().replace(acceptance={"eq22_lower_bound_waiver": None, "approach_max": 1.0,
                                              "evaporation_max": 1.0, "visibility_max": 1.0})
    s = build_summary(run_all(m, samples=SAMPLES))
    c = lower_bound(s["checks"])
    assert c["status"] == "FAIL" and c["waiver"] is None
    assert s["verdict"]["status"] == "FAIL"
    assert s["verdict"]["reasons"] == ["Eq. (22): |p| at least the 3-sigma value of Eq. (21) (lower bound of the "
                                       "drift-reduction range) is not met"]


def test_within_every_threshold_and_bound_the_verdict_passes():
    m = default_mission().replace(montecarlo={"p_m_s": 0.08}, acceptance={"approach_max": 0.5, "evaporation_max": 0.5,
                                                                           "visibility_max": 0.5})
    s = build_summary(run_all(m, samples=SAMPLES))
    assert lower_bound(s["checks"])["status"] == "PASS"
    assert s["verdict"] == {**s["verdict"], "status": "PASS", "reasons": []}
    assert len(s["verdict"]["smallest_margins"]) == 3


def test_the_95_percent_upper_bound_decides_not_the_estimate():
    """0 events in 2000 samples: the estimate is 0 but the Wilson upper bound (0.19 %) is above
    the paper's 0.1 %: too few samples to accept."""
    probs = {"approach_e2": {"estimate": 0.0, "ci95": [0.0, 0.0019], "count": 0, "samples": 2000}}
    v = verdict([], probs, default_mission().acceptance)
    assert v["status"] == "FAIL"
    assert v["reasons"] == ["probability of approach at E2: 95 % upper bound 0.19 % above the acceptance threshold "
                            "0.1 % (acceptance.approach_max)"]


def test_a_failed_check_fails_the_verdict():
    c = {"identifier": "visibility 2", "description": "camera FOV in R", "status": "FAIL"}
    assert verdict([c], {}, default_mission().acceptance)["reasons"] == ["visibility 2: camera FOV in R is not met"]
