"""Design search (issue 14): the optimizer on common random numbers, against the mission's
own design on the same samples and against independent Monte Carlo runs."""

import json
import math

import numpy as np
import pytest

from safesep.cli import main
from safesep.mission.design import design_separation
from safesep.errors import InputError
from safesep.mission.files import default_mission
from safesep.engine.montecarlo import run_montecarlo
from safesep.studies.design.optimize import CrnEvaluator, mcnemar_exact, optimize_design, pareto_front, parse_objective
from missionfile import write_mission

SAMPLES = 8000  # small: every test here runs in a few seconds
CANDIDATES = 40

#: A test mission whose every hard threshold these sample sizes resolve: the built-in mission with
#: the recontact threshold at 1e-3 (the built-in 1e-4 needs 38 411 samples at least, which
#: test_too_few_samples_for_the_verdicts_thresholds_is_said checks).
RECONTACT_1E3 = {"recontact_max": 0.001}


def mission_small():
    return default_mission().replace(acceptance=RECONTACT_1E3)


@pytest.fixture(scope="module")
def result():
    return optimize_design(mission_small(), samples=SAMPLES, seed=2015, candidates=CANDIDATES)


def _overlap(a, b):
    return a[0] <= b[1] and b[0] <= a[1]


def test_best_is_no_riskier_than_the_papers_design_on_the_same_samples(result):
    best, base = result.best, result.baseline
    assert (base.ade_m, base.adi_m, base.k, base.p_m_s) == (590.0, 400.0, 3, 0.055)  # the paper's design
    # The verdict's rule on both (stage 2): the camera along each trajectory, exact.
    assert best.verdict_rule and base.verdict_rule
    assert best.objective <= base.objective  # the risk plus the camera's advisory penalty
    assert best.ci95[0] <= best.risk_estimate <= best.ci95[1]
    assert best.ci95[0] <= base.ci95[1]
    p = result.paired
    # The search finds a better design than the paper's, not the paper's itself: on these
    # samples the paper's design has events that the optimized one does not.
    assert (best.ade_m, best.adi_m, best.k) != (base.ade_m, base.adi_m, base.k)
    assert p["only_best"] <= p["only_baseline"]
    assert 0.0 <= p["p_value"] <= 1.0


def test_crn_risks_equal_independent_monte_carlo_runs(result):
    """The CRN re-evaluation gives exactly the counts of a plain run of that design (same seed)."""
    for c in (result.best, result.baseline):
        mission = mission_small().replace(aim={"ade_m": c.ade_m, "adi_m": c.adi_m, "k": c.k})
        r = run_montecarlo(mission, samples=SAMPLES, seed=2015, p_m_s=c.p_m_s, workers=1)
        engine = {e: n for e, n in c.counts.items() if e in r.probabilities}
        assert set(c.counts) - set(engine) == {"camera_out", "rn_below_min", "early_phase_d3_below_min", "d3_below_min",
                                                   "recontact"}
        for event, count in engine.items():
            assert r.probabilities[event].count == count, event


def test_best_satisfies_every_constraint_inside_table_2(result):
    best = result.best
    mission = mission_small().replace(aim={"ade_m": best.ade_m, "adi_m": best.adi_m, "k": best.k})
    d = design_separation(mission)
    assert best.k in d.k_admissible and best.k % 2 == 1
    assert d.bounds_m["ade"][0] <= best.ade_m <= d.bounds_m["ade"][1]
    assert d.bounds_m["adi"][0] <= best.adi_m <= d.bounds_m["adi"][1]
    assert not any(c.fails for c in best.checks)
    assert min(c.margin for c in best.checks if c.role == "hard" and not c.waiver) >= 0.0
    assert best.p_m_s <= d.p_range_m_s[1]
    # every hard event of the verdict on the search's samples
    assert all(a["status"] == "PASS" for a in best.acceptance if a["hard"])
    assert {a["event"] for a in best.acceptance} == {"approach_e2", "evaporation_e24", "camera_out", "rn_below_min",
                                                     "early_phase_d3_below_min", "d3_below_min", "recontact"}


def test_optimum_is_stable_to_the_seed(result):
    other = optimize_design(mission_small(), samples=SAMPLES, seed=7, candidates=CANDIDATES)
    assert other.best.feasible
    assert _overlap(result.best.ci95, other.best.ci95)


def test_json_has_the_documented_keys(tmp_path, capsys):
    path = write_mission(tmp_path / "m.toml", "[acceptance]\nrecontact_max = 0.001\n")
    code = main(["optimize", str(path), "--samples", "5000", "--candidates", "20", "--confirm-samples", "5000",
                 "--nonlinear-samples", "20", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("best", "baseline"):
        for k in ("ade_m", "adi_m", "k", "p_m_s", "u1_deg", "risk", "margins"):
            assert k in d[key], (key, k)
        assert set(d[key]["risk"]) >= {"estimate", "ci95"}
    assert d["pareto"] and all("carrier_dv_m_s" in c for c in d["pareto"])
    dvs = [c["carrier_dv_m_s"] for c in d["pareto"]]
    assert dvs == sorted(dvs)
    assert isinstance(d["binding"], list)
    assert "p_value" in d["paired_best_vs_baseline"]


def test_infeasible_mission_names_the_binding_constraint(capsys):
    # Camera half FOV 4 deg: tan(4 deg) 5 km = 350 m < a de_min = 511 m (Eq. 11): Table 2 is empty.
    m = default_mission().replace(constraints={"camera_half_fov_r_deg": 4.0})
    r = optimize_design(m, samples=1000, candidates=10)
    assert r.best is None
    assert r.binding == ["Table 2 (a de)"]
    assert "exceeds the camera limit" in r.infeasible


def test_active_constraint_is_named():
    # Camera half FOV R 5.88 deg: a de_F limited to [511.25, 514.97] m, so the optimum sits
    # within 1 % of both the camera limit (visibility 2) and Eq. (11) (safety 6).
    m = mission_small().replace(constraints={"camera_half_fov_r_deg": 5.88})
    r = optimize_design(m, samples=4000, candidates=20)  # 3838 samples at least: the 0.1 % chance constraints
    assert r.best is not None
    assert {"visibility 2 proxy", "safety 6"} <= set(r.binding)
    margins = r.best.margins()
    assert 0.0 <= margins["visibility 2 proxy"] <= 0.01 * 515.0


def test_free_u1_is_searched():
    m = mission_small().replace(optimize={"u1_free": True, "u1_min_deg": 40.0, "u1_max_deg": 140.0})
    r = optimize_design(m, samples=4000, candidates=30)
    u1s = {round(c.u1_deg, 6) for c in r.candidates}
    assert len(u1s) > 5 and min(u1s) >= 40.0 and max(u1s) <= 140.0
    assert r.best.feasible


def test_weighted_non_sweep_event_counted_at_its_p():
    m = default_mission()
    ev = CrnEvaluator(m, 4000, 3, {"approach_e2": 1.0, "evaporation_e24": 1.0, "visibility_e2": 1.0})
    c = ev.evaluate(590.0, 400.0)
    mission = m.replace(aim={"ade_m": 590.0, "adi_m": 400.0, "k": c.k})
    flags = ev.flags(design_separation(mission), mission, c.p_m_s)
    assert "visibility_e2" in c.counts  # a weighted and an acceptance event, counted although not swept
    assert c.counts == {e: int(flags[e].sum()) for e in c.counts}
    assert c.counts["visibility_e2"] > 0  # SPEC: the model violates visibility more than the paper says


def test_mcnemar_matches_the_binomial_test():
    from scipy.stats import binomtest
    rng = np.random.default_rng(1)
    a, b = rng.random(500) < 0.1, rng.random(500) < 0.05
    only_a, only_b, p = mcnemar_exact(a, b)
    assert only_a == int(np.sum(a & ~b)) and only_b == int(np.sum(b & ~a))
    assert math.isclose(p, binomtest(only_a, only_a + only_b, 0.5).pvalue)


def test_pareto_front_is_non_dominated(result):
    front = pareto_front(result.candidates)
    feas = [c for c in result.candidates if c.feasible]
    for c in front:
        assert not any(o.objective < c.objective and o.carrier_dv_m_s <= c.carrier_dv_m_s for o in feas)


def test_bad_objective_is_one_line_exit_2(capsys):
    with pytest.raises(InputError, match="--objective = 'crash=1': must be EVENT=WEIGHT"):
        parse_objective("crash=1")
    assert main(["optimize", "--objective", "approach_e2=-1", "--samples", "1000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--objective" in err


def test_design_chart_marks_the_active_constraint_and_the_designs():
    from safesep.studies.design.designchart import design_chart_data, design_chart_section
    from safesep.report.figures_sections import figure_design_chart
    m = mission_small().replace(constraints={"camera_half_fov_r_deg": 5.88})
    r = optimize_design(m, samples=4000, candidates=10)
    c = design_chart_data(m, r, size=6)
    assert c.risk.shape == c.feasible.shape == c.eq13_ok.shape == (6, 6)
    assert {"visibility 2 proxy", "safety 6"} <= set(c.binding)
    assert c.lines["visibility 2 proxy (Eq. 12)"] == ("v", r.bounds_m["ade"][1])
    assert c.best[:2] == (r.best.ade_m, r.best.adi_m) and c.baseline == (590.0, 400.0)
    # Feasible grid points lie inside Table 2 (the shading is the optimizer's own feasibility).
    xs, ys = np.meshgrid(c.ade_m, c.adi_m)
    inside = ((xs >= r.bounds_m["ade"][0]) & (xs <= r.bounds_m["ade"][1])
              & (ys >= r.bounds_m["adi"][0]) & (ys <= r.bounds_m["adi"][1]))
    assert not np.any((c.feasible > 0) & ~inside)
    fig = figure_design_chart(c)
    assert "visibility 2 proxy" in fig.axes[0].get_title()
    sec = design_chart_section(r)
    assert sec["binding"] == r.binding and sec["rows"][1]["design"] == "optimized"


def test_final_adlambda_is_eq_14_and_broadcasts(design):
    from safesep.mission.design import final_adlambda_m
    for k, value in design.adlambda_f_m.items():
        assert final_adlambda_m(k, design.ada1_m, design.adlambda_star_m) == value
    # a da1 = -295 m, a dlambda* = 4819.73 m (README's design output): k = 3 -> 8990.2 m
    assert abs(final_adlambda_m(3, -295.0, 4819.73) - 8990.2) < 0.1
    assert final_adlambda_m(np.array([1, 3, 5]), np.full((2, 1), -295.0), 4819.73).shape == (2, 3)


def test_same_seed_same_numbers(capsys):
    args = ["optimize", "--samples", "4000", "--candidates", "10", "--seed", "5", "--confirm-samples", "4000",
            "--nonlinear-samples", "10", "--json"]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert main(args) == 0
    assert capsys.readouterr().out == first


def test_text_output_of_an_infeasible_mission_names_the_constraint(tmp_path, capsys):
    path = tmp_path / "narrow.toml"
    write_mission(path, "[constraints]\ncamera_half_fov_r_deg = 4.0\n")
    assert main(["optimize", str(path), "--samples", "500", "--candidates", "10", "--nonlinear-samples", "0"]) == 0
    out = capsys.readouterr().out
    assert "infeasible: infeasible design, Table 2 (a de)" in out and "binding: Table 2 (a de)" in out


def test_the_population_on_two_threads_is_the_search_on_one(result, monkeypatch):
    """The differential evolution's members evaluated on SEARCH_THREADS threads (the kernels
    release the GIL; ``updating="deferred"``): the same candidates in the same order, the same
    best design, as one thread gives."""
    import safesep.studies.design.optimize as optimize

    monkeypatch.setattr(optimize, "SEARCH_THREADS", 1)
    one = optimize_design(mission_small(), samples=SAMPLES, seed=2015, candidates=CANDIDATES)
    assert optimize.SEARCH_THREADS == 1 and [(c.ade_m, c.adi_m, c.k, c.p_m_s, c.risk_estimate) for c in one.candidates] == [
        (c.ade_m, c.adi_m, c.k, c.p_m_s, c.risk_estimate) for c in result.candidates]
    assert (one.best.ade_m, one.best.adi_m, one.best.k, one.best.p_m_s) == (
        result.best.ade_m, result.best.adi_m, result.best.k, result.best.p_m_s)
