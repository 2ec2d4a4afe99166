"""Rare-event estimators and the collision probability (issue 15)."""

import math

import numpy as np
import pytest
from scipy import stats

from missionfile import write_mission
from safesep.errors import InputError
from safesep.mission.files import default_mission, mission_from_dict
from safesep.engine.montecarlo import EVENTS, run_montecarlo, simulate
from safesep.engine.model import Model
from safesep.engine.outcomes import event_flags
from safesep.report.figures_sections import figure_min_distance
from safesep.studies.risk.collision import collision_probability
from safesep.studies.risk.rare import (ESTIMATOR_EVENTS, NORMAL_DIMS, NORMAL_ROWS, base_normals,
                          dispersions_from_normals,
                          conditional_estimate, design_point, estimate, event_margin,
                          hard_body_radii_m, importance_estimate, sample_fields)

one_millimetre = 1e-3
IS_EVENTS = [e for e in ESTIMATOR_EVENTS["importance"] if e != "contact"]


@pytest.fixture(scope="module")
def model():
    return Model.from_mission(default_mission())


def test_base_normals_are_the_engines_samples(model):
    """The estimators' normals give the engine's own samples (numpy transcription), field by field."""
    z = base_normals(model, 11, 70000, 70500)
    mine = sample_fields(model, z, 0.055)
    ref, _ = simulate(model, 11, 70000, 70500, 0.055)
    for k in ("f1", "f2", "delta_b", "ada_e2", "adlambda_e24", "min_rn_e2", "adex_e2", "adiy_e2"):
        np.testing.assert_allclose(mine[k], ref[k], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("p_m_s", [0.0, 0.055])
def test_zero_shift_is_plain_monte_carlo(mission, p_m_s):
    """Weights with the shift zero are 1: importance sampling counts exactly the samples the
    plain run counts, and its estimate is count / samples."""
    n = 70_000  # crosses a random-number block
    plain = run_montecarlo(mission, samples=n, seed=5, p_m_s=p_m_s)
    for ev in IS_EVENTS:
        r = importance_estimate(mission, ev, samples=n, seed=5, p_m_s=p_m_s, shift=np.zeros(NORMAL_DIMS))
        assert r.count == plain.probabilities[ev].count, ev
        assert r.estimate == plain.probabilities[ev].estimate
        if r.count:
            assert r.effective_samples == pytest.approx(n, rel=1e-9)  # p (1 - p) / se^2 of plain MC
        assert r.kish_effective_samples == pytest.approx(n, rel=1e-12)


def test_zero_shift_sample_for_sample(model):
    """Per sample, the events from the margins equal the engine's event definitions."""
    z = base_normals(model, 5, 0, 20000)
    f = sample_fields(model, z, 0.0)
    engine = dict(zip(EVENTS, event_flags(f, model.thresholds())))
    for ev, hit in engine.items():
        assert np.array_equal(event_margin(model, ev, f) > 0, hit), ev
    assert engine["radar_lost_e24"].any() and engine["approach_e2"].any()


def test_dispersions_from_normals_are_the_engines(model):
    """The normals -> dispersions map equals the engine's own (safesep.engine.rng.draw_dispersions)."""
    from safesep.engine.rng import draw_dispersions
    mine = dispersions_from_normals(model, base_normals(model, 13, 65000, 66000))
    ref = draw_dispersions(model, 13, 65000, 66000)
    for a, b in zip(mine, ref):
        assert np.array_equal(a, b)


def test_weights_are_exact_likelihood_ratios(mission):
    """With a shift mu, the estimate equals mean(1{event} phi(z) / phi(z - mu)) computed with
    scipy's normal density over the shifted samples."""
    mu = design_point(mission, "approach_e2", 0.055)
    r = importance_estimate(mission, "approach_e2", samples=3000, seed=9, p_m_s=0.055, shift=mu)
    m = Model.from_mission(mission)
    z = base_normals(m, 9, 0, 3000) + mu[:, None]
    active = np.zeros(NORMAL_DIMS, bool)
    for s in m.active_sources():
        active[NORMAL_ROWS[s]] = True
    logw = (stats.norm.logpdf(z[active]) - stats.norm.logpdf(z[active] - mu[active, None])).sum(axis=0)
    hit = event_margin(m, "approach_e2", sample_fields(m, z, 0.055)) > 0
    assert r.estimate == pytest.approx(np.mean(np.where(hit, np.exp(logw), 0.0)), rel=1e-10)


def _gauss_only(mission):
    """The mission without attitude errors: approach is then exactly a half-space in
    (z_f1, z_f2, z_dB)."""
    return mission.replace(errors={"attitude_sigma_arcsec": 0.0})


def test_conditional_exact_for_a_half_plane(mission, design):
    """Without attitude errors, P(approach) = Phi(mean / sd) of the Gaussian
    a da at E2 = (2/n)(f1 dv_T1 + f2 (dv_T2 - p)) - c (u2 - u1) (Eqs. 3, 23, 25), c with a
    20 % spread, written here independently; the conditional estimator gives it to
    rounding, the importance estimator within its interval."""
    m = _gauss_only(mission)
    p = 0.055
    e = m.errors
    n = design.n_rad_s
    t1, t2 = design.dv1_rtn_m_s[1], design.dv2_relative_rtn_m_s[1] - p
    mean = 2 / n * (t1 + t2) - design.drag_scale_m * (design.u2_rad - design.u1_rad)
    c_du = design.drag_scale_m * (design.u2_rad - design.u1_rad)
    sd = math.sqrt((2 / n * e.sigma_f1 * t1) ** 2 + (2 / n * e.sigma_f2 * t2) ** 2 + (e.delta_b_sigma_fraction * c_du) ** 2)
    exact = stats.norm.sf(-mean / sd)
    c = conditional_estimate(m, "approach_e2", samples=1000, seed=1, p_m_s=p)
    assert c.estimate == pytest.approx(exact, rel=1e-9)
    assert c.relative_error < 1e-6
    i = importance_estimate(m, "approach_e2", samples=4000, seed=1, p_m_s=p)
    assert i.ci95[0] <= exact <= i.ci95[1]
    assert i.relative_error < 0.05


@pytest.mark.parametrize("event", ESTIMATOR_EVENTS["conditional"])
def test_conditional_margins_are_affine_in_f1_f2_db(model, event):
    """The conditional estimator's premise: for fixed attitude draws the margin is affine in
    the standard normals of f1, f2 and dB (checked at an off-axis point)."""
    z = base_normals(model, 2, 0, 500)
    rows = [NORMAL_ROWS[s].start for s in ("f1", "f2", "delta_b")]

    def m(a, b, c):
        x = z.copy()
        x[rows[0]], x[rows[1]], x[rows[2]] = a, b, c
        return event_margin(model, event, sample_fields(model, x, 0.03))

    base = m(0.0, 0.0, 0.0)
    pred = base + 2.7 * (m(1.0, 0.0, 0.0) - base) - 1.9 * (m(0.0, 1.0, 0.0) - base) + 3.1 * (m(0.0, 0.0, 1.0) - base)
    np.testing.assert_allclose(m(2.7, -1.9, 3.1), pred, atol=one_millimetre, rtol=0)


@pytest.mark.parametrize("event,p_m_s", [("approach_e2", 0.055), ("evaporation_e24", 0.055),
                                          ("radar_lost_e24", 0.0), ("overtaken_e24", 0.0)])
def test_importance_agrees_with_conditional(mission, event, p_m_s):
    """Two independent estimators of the same probability agree within their intervals."""
    i = importance_estimate(mission, event, samples=20000, seed=3, p_m_s=p_m_s)
    c = conditional_estimate(mission, event, samples=20000, seed=4, p_m_s=p_m_s)
    se = math.hypot(i.estimate * i.relative_error, c.estimate * c.relative_error)
    assert abs(i.estimate - c.estimate) <= 4 * se
    assert i.relative_error < 0.05 and c.relative_error < 0.05


@pytest.mark.parametrize("p_m_s", [0.04, 0.055])
def test_importance_reaches_small_evaporation(mission, p_m_s):
    """Evaporation near 1e-6 (|p| = 0.04 m/s) and at the paper's p (about 1e-5): 10 %
    relative error from far fewer than 1e6 samples (here 20 000)."""
    i = importance_estimate(mission, "evaporation_e24", samples=20000, seed=8, p_m_s=p_m_s)
    assert i.relative_error <= 0.10
    assert 1e-7 < i.estimate < 1e-4
    assert i.effective_samples > 100 * i.samples


def test_same_seed_same_numbers(mission):
    a = importance_estimate(mission, "evaporation_e24", samples=5000, seed=8)
    b = importance_estimate(mission, "evaporation_e24", samples=5000, seed=8)
    assert a.to_dict() | {"seconds": 0} == b.to_dict() | {"seconds": 0}


def test_estimator_cannot_handle_event(mission):
    with pytest.raises(InputError) as exc:
        estimate(mission, "visibility_e2", "conditional", samples=100)
    msg = str(exc.value)
    assert msg.startswith("--event = 'visibility_e2': must be one of approach_e2") and "\n" not in msg
    assert "affine in f1, f2 and dB" in msg
    with pytest.raises(InputError, match="--event = 'tn_crossing_below_min'.*importance"):
        estimate(mission, "tn_crossing_below_min", "importance", samples=100)
    with pytest.raises(InputError, match="--estimator = 'bayes': must be one of plain, importance, conditional"):
        estimate(mission, "approach_e2", "bayes", samples=100)


@pytest.mark.parametrize("section,message", [
    ({"carrier_m": 0.0}, "hard_body.carrier_m = 0 m: must be a radius in (0, 1000] m or three box edges in (0, 1000] m"),
    ({"deployed_m": -0.1}, "hard_body.deployed_m = -0.1 m: must be a radius in (0, 1000] m or three box edges in (0, 1000] m"),
    ({"deployed_m": [0.1, 0.0, 0.1]},
     "hard_body.deployed_m = [0.1, 0, 0.1] m: must be a radius in (0, 1000] m or three box edges in (0, 1000] m"),
    ({"carrier_m": 151.0}, "hard_body.carrier_m: radius 151 m: must be <= constraints.min_rn_distance_m = 150 m"),
    ({"carrier_m": 100.0, "deployed_m": 60.0},
     "hard_body: combined radius 160 m (carrier 100 + deployed 60): must be <= constraints.min_rn_distance_m = 150 m"),
])
def test_bad_hard_body_radius(section, message):
    with pytest.raises(InputError) as exc:
        mission_from_dict({"hard_body": section})
    assert str(exc.value) == f"mission: {message}"


def test_hard_body_radius_from_box():
    """Half the box diagonal: BIROS 60 x 80 x 80 cm and the 10 cm picosatellite (paper)."""
    rc, rd, total = hard_body_radii_m(default_mission())
    assert rc == pytest.approx(0.5 * math.sqrt(0.36 + 0.64 + 0.64), rel=1e-12)
    assert rd == pytest.approx(0.5 * math.sqrt(0.03), rel=1e-12)
    assert total == pytest.approx(rc + rd)
    given = mission_from_dict({"hard_body": {"carrier_m": 1.5}})
    assert hard_body_radii_m(given)[0] == 1.5


def test_collision_probability_and_curve(mission, tmp_path):
    """The curve P(d_min < d) is non-decreasing, its band contains it, and at the combined
    radius it is the collision probability."""
    r = collision_probability(mission, samples=4000, seed=2, d_grid_m=[0.5, 0.7269149641217287, 1500.0, 2500.0, 1e5])
    cur = r["curve"]
    pr = np.array(cur["probability"])
    assert np.all(np.diff(pr) >= 0) and pr[-1] == 1.0
    lo, hi = np.array(cur["ci95"]).T
    assert np.all((lo <= pr) & (pr <= hi))
    assert r["probability"]["estimate"] == pr[1]
    assert r["probability"]["count"] == 0  # contact needs f1 near 0: about 10 sigma (below)
    assert 1000.0 < r["smallest"]["d_min_m"] < 2500.0
    assert r["segments"]["release_to_burn2"]["t_s_p50"] == pytest.approx(2 * math.pi / 1.103173e-3, rel=0.01)
    fig = figure_min_distance(r, tmp_path / "dmin.png")
    assert (tmp_path / "dmin.png").stat().st_size > 1000
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_contact_design_point_is_a_failed_push(mission):
    """The most likely contact is the deployer's push missing (f1 = 1 + 0.1 z near 0, z near
    -10): the Gaussian model then puts the contact probability far below 1e-20."""
    mu = design_point(mission, "contact")
    assert mu[NORMAL_ROWS["f1"]][0] == pytest.approx(-10.0, abs=0.1)
    r = importance_estimate(mission, "contact", samples=4000, seed=1, shift=mu)
    assert 0 < r.estimate < 1e-20


def _cli(capsys, *argv):
    from safesep.cli import main
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_estimators_json_shape(capsys):
    import json
    for est in ("importance", "conditional", "plain"):
        code, out, err = _cli(capsys, "montecarlo", "--estimator", est, "--event", "approach_e2",
                              "--samples", "3000", "--json")
        assert code == 0, err
        d = json.loads(out)["probabilities"]["approach_e2"]
        assert {"estimate", "ci95", "samples", "relative_error", "effective_samples"} <= set(d)
        assert d["samples"] == 3000 and d["estimator"] == est
    code, out, _ = _cli(capsys, "montecarlo", "--estimator", "plain", "--samples", "3000", "--json")
    probs = json.loads(out)["probabilities"]
    assert code == 0 and set(probs) == set(ESTIMATOR_EVENTS["plain"])
    plain = run_montecarlo(samples=3000)
    for ev in EVENTS:
        assert probs[ev]["count"] == plain.probabilities[ev].count
        assert {"estimate", "ci95", "samples", "relative_error", "effective_samples"} <= set(probs[ev])


def test_cli_estimator_errors(capsys):
    code, out, err = _cli(capsys, "montecarlo", "--estimator", "conditional", "--event", "rn_distance_below_min_e2")
    assert code == 2 and out == ""
    assert err == ("safesep: error: --event = 'rn_distance_below_min_e2': must be one of approach_e2, "
                   "evaporation_e24, radar_lost_e24, overtaken_e24 for the conditional estimator "
                   "(only events affine in f1, f2 and dB)\n")
    code, _, err = _cli(capsys, "montecarlo", "--estimator", "magic")
    assert code == 2 and err.count("\n") == 1 and "--estimator = 'magic'" in err


def test_cli_bad_hard_body_file(capsys, tmp_path):
    f = tmp_path / "m.toml"
    write_mission(f, "[hard_body]\ncarrier_m = -2.0\n")
    code, _, err = _cli(capsys, "montecarlo", str(f), "--estimator", "importance")
    assert code == 2
    assert err == f"safesep: error: {f}: hard_body.carrier_m = -2 m: must be a radius in (0, 1000] m or three box edges in (0, 1000] m\n"


def test_report_numbers(mission):
    """The report's numbers name, for each event, its estimator and relative error."""
    from safesep.studies.risk.collision import report_numbers
    from safesep.studies.risk.rare import hard_body_radii_m
    nums = report_numbers(mission, samples=3000, seed=4, rare_samples=3000)
    assert set(nums["events"]) == set(ESTIMATOR_EVENTS["importance"])
    assert nums["events"]["approach_e2"]["estimator"] == "conditional"
    assert nums["events"]["rn_distance_below_min_e2"]["estimator"] == "importance"
    assert nums["collision"]["radius_m"]["combined"] == hard_body_radii_m(mission)[2]


def test_huge_shift_underflows_quietly(mission):
    """A shift of 40 standard deviations gives weights below 1e-308 for some samples: they
    count as 0, the run does not raise (np.seterr(all="raise") is on in the tests)."""
    mu = np.zeros(NORMAL_DIMS)
    mu[NORMAL_ROWS["f1"]] = -40.0
    r = importance_estimate(mission, "approach_e2", samples=2000, seed=1, shift=mu)
    assert np.isfinite(r.estimate) and r.estimate >= 0.0


def test_no_event_sampled_gives_no_upper_bound(mission):
    """Importance sampling that samples no event says so: estimate 0, no upper bound (null
    in JSON), an unknown relative error (NaN, null; issue 20: never "inf") -- never a zero-width interval."""
    mu = np.zeros(NORMAL_DIMS)
    mu[NORMAL_ROWS["f1"]] = 5.0  # away from the approach region
    r = importance_estimate(mission, "approach_e2", samples=500, seed=1, shift=mu)
    assert r.count == 0 and r.estimate == 0.0
    assert r.ci95[0] == 0.0 and math.isnan(r.ci95[1]) and math.isnan(r.relative_error)
    from safesep.io.jsonout import dumps
    assert '"ci95": [0.0, null]' in dumps(r.to_dict())
