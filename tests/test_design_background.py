"""The report's design chart section computed faster (issue 31) gives the numbers of the plain
computation: designs of the search without design_separation's checks, the verdict's events
counted in a background thread (VerdictCounts) or taken from the safety case's linear fields
of the same releases, the study's truth runs asked what they hold (TruthRuns.propagated)."""

import dataclasses
import json

import numpy as np
import pytest

from safesep.dynamics.fastdynamics import fast_dynamics
from safesep.engine.model import Model
from safesep.mission.design import design_checks, design_separation
from safesep.mission.files import default_mission
from safesep.report.sections import _own_fields
from safesep.studies.design.confirm import FRESH_FIRST_SAMPLE, confirm_result
from safesep.studies.design.optimize import CrnEvaluator, optimize_design
from safesep.studies.design.searchrule import VerdictCounts, physical_counts
from safesep.studies.study import Study
from safesep.truth.fields import PHYSICAL_FIELDS, linear_physical_fields

SAMPLES = 4000  # above the 3838 below which no design can show a 0.1 % upper bound of recontact
SEED = 11


def mission_small():
    """The built-in mission with the recontact threshold at 1e-3, which SAMPLES resolve."""
    return default_mission().replace(acceptance={"recontact_max": 0.001})


def _json(x):
    return json.dumps(x, sort_keys=True, default=repr)


def test_a_design_without_its_checks_is_the_same_design():
    m = default_mission()
    full, bare = design_separation(m), design_separation(m, checks=False)
    assert bare.checks == [] and full.checks
    assert bare == dataclasses.replace(full, checks=[])
    assert design_checks(bare, m) == full.checks  # the checks at the mission's p, computed when asked


@pytest.fixture(scope="module")
def plain_and_background():
    """The search and its confirmation computed plainly, and with the verdict's events counted in
    the background, the baseline's on the search's samples given as fields computed elsewhere."""
    m = mission_small()
    plain = optimize_design(m, samples=SAMPLES, seed=SEED, candidates=20)
    plain.confirmation = confirm_result(m, plain, samples=SAMPLES, nonlinear_samples=0)
    with VerdictCounts(m, fast_dynamics(m)) as vc:
        own = vc.own()
        d = design_separation(m)
        fields = linear_physical_fields(m, samples=SAMPLES, seed=SEED, model=Model.from_mission(m, d))
        vc.give(own, SAMPLES, SEED, 0, fields)
        vc.start(own, SAMPLES, SEED, FRESH_FIRST_SAMPLE)
        fast = optimize_design(m, samples=SAMPLES, seed=SEED, candidates=20, verdict_counts=vc)
        fast.confirmation = confirm_result(m, fast, samples=SAMPLES, nonlinear_samples=0, verdict_counts=vc)
        taken = set(vc._jobs)
    return m, plain, fast, taken


def test_background_counts_give_the_plain_numbers(plain_and_background):
    m, plain, fast, taken = plain_and_background
    assert plain.best is not None and plain.baseline.verdict_rule
    assert _json(fast.to_dict()) == _json(plain.to_dict())
    # the baseline's own fields and both designs on the fresh draws were taken from the counter
    keys = {(k[0], k[2], k[-1]) for k in taken}  # (a de_F, k, first sample) of each count
    assert (plain.baseline.ade_m, plain.baseline.k, 0) in keys
    assert {(c.ade_m, c.k, FRESH_FIRST_SAMPLE) for c in (plain.best, plain.baseline)} <= keys


def test_the_given_fields_are_those_of_the_baseline_candidate(plain_and_background):
    """VerdictCounts.own() names the search's baseline candidate exactly (the key it is taken by)."""
    m, plain, _, _ = plain_and_background
    own = VerdictCounts(m, fast_dynamics(m)).own()
    b = plain.baseline
    assert (own.ade_m, own.adi_m, own.k, own.p_m_s, own.u1_deg) == (b.ade_m, b.adi_m, b.k, b.p_m_s, b.u1_deg)


def test_a_count_taken_equals_a_count_of_its_own():
    m = mission_small()
    ev = CrnEvaluator(m, 300, SEED, start=FRESH_FIRST_SAMPLE)
    c = ev.at(m.aim.ade_m - 10.0, m.aim.adi_m, m.aim.k, 0.06)
    assert c.k is not None and c.p_m_s == 0.06
    with VerdictCounts(m, ev.fast) as vc:
        vc.start(c, 300, SEED, FRESH_FIRST_SAMPLE)
        got = vc.take(ev, c)
        assert vc.take(CrnEvaluator(m, 300, SEED), c) is None  # other samples: not taken
        assert vc.take(CrnEvaluator(m.replace(errors={"sigma_f1": 0.2}), 300, SEED, start=FRESH_FIRST_SAMPLE),
                       c) is None  # another mission: not taken
    mission = ev.mission_for(c.ade_m, c.adi_m, c.k, c.u1_deg)
    assert got == physical_counts(mission, design_separation(mission), 300, SEED, c.p_m_s, FRESH_FIRST_SAMPLE,
                                  fast=ev.fast)


def test_own_fields_only_from_releases_already_propagated():
    s = Study.from_mission(samples=3, seed=SEED)
    assert _own_fields(s, 2) is None  # the truth runs not made: nothing propagated for the chart
    assert s.truth.propagated() == 0
    s.truth.result(2, workers=1)
    assert s.truth.propagated() == 2
    assert _own_fields(s, 3) is None  # more than propagated: none (the section would propagate them)
    got = _own_fields(s, 2)
    want = linear_physical_fields(s.mission, samples=2, seed=SEED, model=s.model)
    for k in PHYSICAL_FIELDS:
        assert np.array_equal(got[k], want[k], equal_nan=True), k
