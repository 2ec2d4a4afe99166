"""Design search a board can trust (issue 24): the acceptance rule as chance constraints, the
confirmation on fresh disjoint draws and on the truth model, the J2 search, the fronts."""

import json

import numpy as np
import pytest

from safesep.studies.acceptance.chance import acceptance_status, event_roles, max_count, min_samples
from safesep.cli import main
from safesep.studies.design.confirm import FRESH_FIRST_SAMPLE, confirm_result
from safesep.mission.files import default_mission
from safesep.studies.design.optimize import CrnEvaluator, optimize_design
from safesep.engine.rng import SOURCES, draw_normals
from safesep.engine.stats import wilson_interval

SAMPLES = 5000  # above the 3838 below which no design can show a 0.1 % upper bound

#: The built-in mission with the recontact threshold at 1e-3, which these sample sizes resolve (its
#: 1e-4 needs 38 411 samples: test_too_few_samples_for_the_chance_constraints_is_said_up_front).
RECONTACT_1E3 = {"recontact_max": 0.001}


def mission_small():
    return default_mission().replace(acceptance=RECONTACT_1E3)


def _upper(c, event):
    return next(a["upper95"] for a in c.acceptance if a["event"] == event)


def test_constrained_search_does_not_return_the_unconstrained_optimum():
    # Twice the deployer's error and only approach in the objective: the search pushes |p| up
    # until evaporation (P > 0.4 %) appears. With evaporation_max = 0.4 % it must not return that design.
    m = default_mission().replace(errors={"sigma_f1": 0.2}, optimize={"advisory_penalty": 0.0},
                                  acceptance={"passive_safety_max": 1.0, "distance_3d_max": 1.0, "recontact_max": 1.0})
    free = m.replace(acceptance={"approach_max": 1.0, "evaporation_max": 1.0})
    held = m.replace(acceptance={"approach_max": 1.0, "evaporation_max": 0.004})
    u = optimize_design(free, samples=SAMPLES, seed=3, candidates=20, objective="approach_e2=1").best
    c = optimize_design(held, samples=SAMPLES, seed=3, candidates=20, objective="approach_e2=1")
    assert _upper(u, "evaporation_e24") > 0.004  # the unconstrained optimum breaks the event
    assert _upper(c.best, "evaporation_e24") <= 0.004
    assert (c.best.ade_m, c.best.adi_m, c.best.k, c.best.p_m_s) != (u.ade_m, u.adi_m, u.k, u.p_m_s)
    assert "evaporation_e24" in c.binding  # the binding event is named
    for cand in c.candidates:  # no design that breaks it is called feasible
        if cand.feasible:
            assert _upper(cand, "evaporation_e24") <= 0.004
    assert c.best.risk_estimate >= u.risk_estimate  # the constraint costs approach risk


def test_chance_constraint_as_a_count_limit():
    for thr, n in ((0.001, 100_000), (0.01, 5000), (0.05, 300)):
        k = max_count(thr, n)
        assert wilson_interval(k, n)[1] <= thr < wilson_interval(k + 1, n)[1]
    n = min_samples(0.001)
    assert wilson_interval(0, n)[1] <= 0.001 < wilson_interval(0, n - 1)[1]
    roles = event_roles(default_mission())  # the verdict's judged events and roles
    assert [e for e, r in roles.items() if r["hard"]] == ["approach_e2", "evaporation_e24", "rn_below_min",
                                                          "early_phase_d3_below_min", "d3_below_min", "recontact"]
    st = acceptance_status({"approach_e2": 0, "camera_out": 900}, 1000, roles)
    assert [s["status"] for s in st] == ["FAIL", "ADVISORY"]  # 0 of 1000: upper bound 0.38 % > 0.1 %


def test_too_few_samples_for_the_chance_constraints_is_said_up_front():
    hard = ["approach_e2", "evaporation_e24", "rn_below_min", "early_phase_d3_below_min", "d3_below_min", "recontact"]
    r = optimize_design(mission_small(), samples=3000, candidates=10)
    assert r.best is None and r.candidates == []
    assert "at least 3838 samples needed" in r.infeasible and r.binding == hard
    r = optimize_design(default_mission(), samples=5000, candidates=10)  # the built-in recontact threshold, 1e-4
    assert r.best is None and "at least 38411 samples needed" in r.infeasible and r.binding == ["recontact"]


@pytest.fixture(scope="module")
def confirmed():
    m = mission_small()
    r = optimize_design(m, samples=SAMPLES, seed=11, candidates=20)
    r.confirmation = confirm_result(m, r, samples=SAMPLES, nonlinear_samples=20)
    return m, r


def test_fresh_draws_are_disjoint_from_the_search(confirmed):
    m, r = confirmed
    c = r.confirmation
    assert c["first_sample"] == FRESH_FIRST_SAMPLE >= 10_000_000 and FRESH_FIRST_SAMPLE % 2 == 0
    search = CrnEvaluator(m, SAMPLES, 11)
    fresh = CrnEvaluator(m, SAMPLES, 11, start=FRESH_FIRST_SAMPLE)
    search.at(590.0, 400.0, 3, 0.055)
    fresh.at(590.0, 400.0, 3, 0.055)
    assert not np.intersect1d(search.disp.f1, fresh.disp.f1).size  # no draw shared
    for source in SOURCES:  # the fresh draws are those of the sample indices from FRESH_FIRST_SAMPLE on
        z = draw_normals(11, source, FRESH_FIRST_SAMPLE, FRESH_FIRST_SAMPLE + 3)
        assert not np.array_equal(z, draw_normals(11, source, 0, 3))
    np.testing.assert_array_equal(fresh.disp.f1[:3], 1.0 + m.errors.sigma_f1 * draw_normals(11, "f1", FRESH_FIRST_SAMPLE,
                                                                                           FRESH_FIRST_SAMPLE + 3)[0])
    # The fresh baseline counts are a run of its own, not the search's.
    base = c["baseline"]
    assert base["counts"]["visibility_e2"] != r.baseline.counts["visibility_e2"]
    assert base["optimizer_bias"] == pytest.approx(base["in_sample_risk"] - base["risk"])


def test_confirmation_keys_and_ranking(confirmed):
    _, r = confirmed
    d = json.loads(json.dumps(r.to_dict()))
    for a in d["best"]["acceptance"]:
        if a["hard"]:
            assert a["upper95"] <= a["threshold"]
    c = d["confirmation"]
    for name in ("best", "baseline"):
        lo, hi = c[name]["ci95"]
        assert lo - 1e-15 <= c[name]["risk"] <= hi and c[name]["acceptance"]  # Wilson lo of 0 counts: 5e-20
    assert set(c["mcnemar"]) >= {"only_best", "only_baseline", "p_value"}
    assert c["recommendation"] in ("best", "baseline", None)
    nl = c["nonlinear"]
    assert nl["samples"] == 20 and nl["first_sample"] == FRESH_FIRST_SAMPLE
    # issue 36: no truth-model release failed, whatever the design's k (a k = 1 design has no T-N
    # crossing before burn 2: NaN, not a failed sample; before, all of them counted as failed)
    assert nl["best"]["failed_samples"] == 0 and nl["baseline"]["failed_samples"] == 0
    assert nl["reverses_ranking"] == ((c["best"]["risk"] <= c["baseline"]["risk"])
                                      != (nl["best"]["risk"] <= nl["baseline"]["risk"]))
    rob = c["robustness"]["by_source"]
    assert sorted(rob) == ["attitude", "delta_b", "f1", "f2"] and sorted(rob["f1"]["factors"]) == ["1.5", "2"]
    # Doubling the deployer's error cannot lower the risk of the best design on the same normals.
    assert rob["f1"]["factors"]["2"]["best"]["risk"] >= c["best"]["risk"]
    for front in ("pareto", "pareto_time_to_window"):
        assert d[front] and all(p["feasible"] for p in d[front])
    t = [p["time_to_window_s"] for p in d["pareto_time_to_window"]]
    assert t == sorted(t)
    k = d["best"]["k"]  # burn 2 after k half revolutions
    assert d["best"]["time_to_window_s"] == pytest.approx(k * np.pi / 1.103173e-3, rel=1e-6)


def test_j2_search_runs_on_the_j2_stm(capsys):
    m = mission_small()
    r = optimize_design(m, samples=4000, seed=2, candidates=10, dynamics="j2")
    k = optimize_design(m, samples=4000, seed=2, candidates=10)
    assert r.dynamics == "j2" and k.dynamics == "keplerian" and r.best is not None
    assert r.baseline.counts != k.baseline.counts  # same draws, other dynamics
    with pytest.raises(SystemExit) as exc:  # the option's choices, as for the other commands
        main(["optimize", "--dynamics", "hill", "--samples", "4000"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--dynamics" in err


def test_bad_confirmation_sample_counts_are_one_line_exit_2(capsys):
    assert main(["optimize", "--nonlinear-samples", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--nonlinear-samples" in err
    assert main(["optimize", "--confirm-samples", "10"]) == 2
    assert "--confirm-samples" in capsys.readouterr().err


def test_report_section_shows_the_confirmation_and_both_fronts(confirmed):
    from safesep.studies.design.designchart import design_chart_section
    from safesep.report.htmlreport import environment

    _, r = confirmed
    sec = design_chart_section(r)
    units = {c.identifier: c.unit for c in r.baseline.checks + r.best.checks}
    for row in sec["rows"]:
        row["margins"] = {k: {"margin": v, "unit": units.get(k, "-")} for k, v in row["margins"].items()}
    sec["report_samples"] = SAMPLES
    html = environment().get_template("section_design_chart.html").render(sec=sec, s={}, figure=lambda stem: "")
    assert "Confirmation on 5000 fresh samples" in html and "Truth model (j2+drag, 20" in html
    assert "Pareto front: risk plus the advisory penalty against the carrier" in html
    assert "time to the camera window [s]" in html
    assert html.count("advisory</td>") == len(sec["rows"])


def test_robust_search_minimises_the_worst_over_the_scaled_dispersions():
    m = mission_small()
    r = optimize_design(m, samples=4000, seed=2, candidates=10, robust=True)
    assert r.robust and r.best.robust_score is not None
    scored = [c for c in r.candidates if c.robust_score is not None]
    assert scored and r.best.robust_score <= min(c.robust_score for c in scored)
    # The worst over the scaled dispersions is at least the nominal score.
    assert all(c.robust_score >= c.risk_estimate + c.penalty for c in scored)


def test_non_sweep_events_from_two_p_equal_a_run_at_each_p():
    """The ROE are affine in |p|: visibility and Eq. (26) counted from the rows at two p equal a
    kernel run at each p of the grid (the search's shortcut)."""
    from safesep.engine.affine import rows_at_p
    from safesep.mission.design import design_separation
    from safesep.engine.outcomes import EVENTS, event_flags

    m = default_mission()
    ev = CrnEvaluator(m, 4000, 5)
    for aim in ({"ade_m": 590.0, "adi_m": 400.0, "k": 3}, {"ade_m": 520.0, "adi_m": 790.0, "k": 1}):
        mm = m.replace(aim=aim)
        d = design_separation(mm)
        model, r0 = ev._rows(d, mm, 0.0, crossing=False)
        _, r1 = ev._rows(d, mm, 0.12, crossing=False)
        for p in (0.03, 0.055, 0.071, 0.1):
            got = dict(zip(EVENTS, event_flags(rows_at_p(r0, 0.0, r1, 0.12, p), model.thresholds())))
            want = ev.flags(d, mm, p, crossing=False)
            for e in ("visibility_e2", "rn_distance_below_min_e2", "approach_e2", "evaporation_e24"):
                assert np.array_equal(got[e], want[e]), (aim, p, e)


def test_visibility_counted_over_the_whole_grid_equals_a_run_at_each_p():
    """The search counts visibility at every p of the grid from two runs (the in-view |p|
    interval of each sample's e and i vectors); a kernel run at each p gives the same counts."""
    from safesep.engine.affine import visibility_counts
    from safesep.mission.design import design_separation
    from safesep.engine.sweep import mission_p_grid

    m = default_mission()
    ev = CrnEvaluator(m, 4000, 5)
    grid = mission_p_grid(m)
    for aim in ({"ade_m": 590.0, "adi_m": 400.0, "k": 3}, {"ade_m": 512.5, "adi_m": 800.0, "k": 1}):
        mm = m.replace(aim=aim)
        d = design_separation(mm)
        model, r0 = ev._rows(d, mm, grid[0], crossing=False)
        _, r1 = ev._rows(d, mm, grid[-1], crossing=False)
        th = model.thresholds()
        got = visibility_counts(r0, grid[0], r1, grid[-1], grid, th.ade_max_m, th.adi_max_m)
        assert got.shape == grid.shape and got[0] > got[-1] > 0  # a larger p shrinks a de at E2
        for j in range(0, grid.size, 15):
            assert got[j] == ev.flags(d, mm, grid[j], crossing=False)["visibility_e2"].sum(), (aim, grid[j])
