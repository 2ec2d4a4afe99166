"""The truth model by expansion (issue 31, safesep.truth.expansion): the releases of the safety
case carried by a cubic polynomial of their dispersions, fitted once per model to releases
propagated in full; every release it does not hold for propagated in full; its error bound
measured in every run; the same bits whatever the chunking."""

from dataclasses import replace

import numpy as np
import pytest

from safesep.mission.files import default_mission
from safesep.truth.engine import run_truth, truth_fields_of_samples
from safesep.truth.expansion import BLOCK, VALID_RADIUS, parameters, whitening
from safesep.truth.fields import PHYSICAL_FIELDS, camera_setup
from safesep.truth.nonlinear import SAFETY_CASE, NonlinearModel, executed_impulses
from safesep.truth.releases import CONTRACT, expansion_of

one_millimetre = 1e-3
FULL = replace(SAFETY_CASE, expansion=0)


@pytest.fixture(scope="module")
def mission():
    return default_mission()


@pytest.fixture(scope="module")
def nm(mission):
    return NonlinearModel.from_mission(mission, "j2+drag")


def test_the_whitened_coordinates_of_the_draws_are_standard_normal(nm, mission):
    """z = W (q - q0) of the Monte Carlo's releases: mean 0 and unit covariance (the draws are
    N(0, 1) in the SPEC's nine normals; Eq. 23 is linear in each at the undispersed release)."""
    dv1, dv2, _, _, db = executed_impulses(nm.linear, mission.montecarlo.seed, 0, 20000, nm.p_m_s)
    exp = expansion_of(nm, SAFETY_CASE)
    z, inside = exp.coordinates(parameters(dv1, dv2, db))
    assert z.shape == (7, 20000) and np.all(inside)
    assert np.allclose(z.mean(axis=1), 0.0, atol=0.05) and np.allclose(np.cov(z), np.eye(7), atol=0.05)
    q0, w, back = whitening(nm.linear, nm.p_m_s)
    assert np.allclose(w @ back, np.eye(7))


def test_the_fit_meets_its_validation_releases_within_a_millimetre(nm):
    exp = expansion_of(nm, SAFETY_CASE)
    assert exp is not None and exp.terms == 120
    assert exp.validation_m <= one_millimetre and exp.fit_residual <= one_millimetre
    assert expansion_of(nm, SAFETY_CASE) is exp  # fitted once per model
    assert expansion_of(nm, FULL) is None


def test_the_expanded_fields_are_the_propagated_ones_within_the_contract(nm, mission):
    """Every physical field of 300 releases (the first 256 and the 44 farthest from the centre of
    the first 20 000) by the expansion against the same releases propagated in full: within a
    millimetre and a millisecond, a tenth of the contract, with the same status."""
    seed = mission.montecarlo.seed
    dv1, dv2, _, _, db = executed_impulses(nm.linear, seed, 0, 20000, nm.p_m_s)
    z, _ = expansion_of(nm, SAFETY_CASE).coordinates(parameters(dv1, dv2, db))
    far = np.argsort(-np.sum(z * z, axis=0))[:44]
    idx = np.concatenate([np.arange(256), far])
    camera = camera_setup(mission)
    a = truth_fields_of_samples(nm, camera, seed, idx, nm.p_m_s)
    b = truth_fields_of_samples(nm, camera, seed, idx, nm.p_m_s, settings=FULL)
    assert np.array_equal(a["status"], b["status"])
    window = camera.window_s[1] - camera.window_s[0]
    for k in PHYSICAL_FIELDS[:-1]:
        d = np.nanmax(np.abs(a[k] - b[k])) * (window if k.endswith("_frac") else 1.0)
        assert d <= (1e-3 if k.endswith("_t_s") or k.endswith("_frac") else one_millimetre), k
        assert np.array_equal(np.isnan(a[k]), np.isnan(b[k])), k


def test_one_expansion_over_a_span_of_p_carries_every_p_of_it_within_the_contract(nm, mission):
    """The envelope's p band (issue 31): one expansion over |p| in [0, 0.12] m/s (the built-in
    grid) instead of one per grid value. At the span's two ends and its middle, 120 releases (the
    first 100 and the 20 farthest from the span's centre) against the same releases propagated in
    full at that p: within a millimetre and a millisecond, the same status; every one of them
    carried (none left to full propagation), and the fit met its validation releases at the
    span's radius."""
    from safesep.truth.expansion import SPAN_RADIUS

    seed, camera = mission.montecarlo.seed, camera_setup(mission)
    span = (0.0, 0.12)
    exp = expansion_of(nm, SAFETY_CASE, p_span_m_s=span, workers=2)
    assert exp is not None and exp.radius == SPAN_RADIUS and exp.validation_m <= one_millimetre
    window = camera.window_s[1] - camera.window_s[0]
    for p in (0.0, 0.06, 0.12):
        dv1, dv2, _, _, db = executed_impulses(nm.linear, seed, 0, 5000, p)
        z, inside = exp.coordinates(parameters(dv1, dv2, db))
        assert np.all(inside)
        idx = np.concatenate([np.arange(100), np.argsort(-np.sum(z * z, axis=0))[:20]])
        a = truth_fields_of_samples(nm, camera, seed, idx, p, p_span_m_s=span)
        b = truth_fields_of_samples(nm, camera, seed, idx, p, settings=FULL)
        assert np.array_equal(a["status"], b["status"])
        for k in PHYSICAL_FIELDS[:-1]:
            d = np.nanmax(np.abs(a[k] - b[k])) * (window if k.endswith("_frac") else 1.0)
            assert d <= (1e-3 if k.endswith("_t_s") or k.endswith("_frac") else one_millimetre), (p, k)


def test_the_band_measures_its_span_expansions_error_on_releases_it_propagated_again(nm, mission, monkeypatch):
    """check_span_expansion (issue 31): of the releases given at several p (as the p band's walk
    gives them), up to 64 checked in full at their own p (half the farthest from the span's centre),
    within the contract and the same status; a contract of zero is missed."""
    import safesep.truth.releases as releases

    seed, camera, span = mission.montecarlo.seed, camera_setup(mission), (0.0, 0.12)
    evaluated = [(np.arange(40) + 40 * k, p, truth_fields_of_samples(nm, camera, seed, np.arange(40) + 40 * k, p,
                                                                     p_span_m_s=span)) for k, p in enumerate((0.03, 0.09))]
    rec = releases.check_span_expansion(nm, camera, seed, evaluated, span)
    assert (rec["evaluated"], rec["expanded"]) == (80, 80) and 32 <= rec["checked"] <= 64  # the two halves may meet
    assert rec["within_contract"] and rec["same_status"]
    assert rec["largest"]["distance_m"] <= CONTRACT["distance_m"] / 10
    monkeypatch.setattr(releases, "CONTRACT", {k: 0.0 for k in CONTRACT})
    assert not releases.check_span_expansion(nm, camera, seed, evaluated, span)["within_contract"]


def test_the_releases_from_draws_made_once_are_the_releases_drawn_each_time(nm, mission):
    """truth_fields_of_samples(draws=): the band's releases taken from the dispersions drawn once
    for its run (not drawn again per call): the same bits, any order of the indices."""
    from safesep.engine.rng import draw_dispersions

    seed, camera, span = mission.montecarlo.seed, camera_setup(mission), (0.0, 0.12)
    draws = draw_dispersions(nm.linear, seed, 0, 3000)
    idx = np.array([2999, 5, 1700, 6, 42, 2048])
    a = truth_fields_of_samples(nm, camera, seed, idx, 0.07, p_span_m_s=span, draws=draws)
    b = truth_fields_of_samples(nm, camera, seed, idx, 0.07, p_span_m_s=span)
    for k in PHYSICAL_FIELDS:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


def test_a_band_whose_check_fails_is_judged_again_in_full(monkeypatch):
    """The envelope's p band: where the span expansion misses the contract in the run, the band is
    judged again with every release propagated in full, and the record says so."""
    import safesep.studies.envelopes.envelope as envelope
    from safesep.studies.study import Study

    calls = []
    real = envelope.truth_fields_of_samples

    def spy(*args, **kwargs):
        calls.append(kwargs.get("settings"))
        return real(*args, **kwargs)

    real_check = envelope.check_span_expansion

    def failing(*args, **kwargs):
        return dict(real_check(*args, **kwargs), within_contract=False)

    monkeypatch.setattr(envelope, "truth_fields_of_samples", spy)
    monkeypatch.setattr(envelope, "check_span_expansion", failing)
    loose = {f"{e}_max": 0.05 for e in ("approach", "evaporation", "passive_safety", "early_phase", "distance_3d",
                                        "recontact")}  # thresholds 600 samples resolve: the band propagates again
    m = default_mission().replace(solar_scenarios={"names": ["mean"]}, acceptance=loose)
    env = envelope.run_envelope(Study.from_mission(m, samples=600, seed=3), workers=1)
    (s,) = env.scenarios
    assert s.truth["band_expansion"]["fell_back"]
    assert calls and calls[-1] is not None and calls[-1].expansion == 0  # the band's last releases: in full


def test_a_release_outside_the_expansion_is_propagated_in_full(nm, mission):
    """Burn 2 at a p far from the model's: dv2 outside the design, every release propagated in full
    (the same bits as with no expansion), unless the expansion about that p is asked for."""
    seed, camera = mission.montecarlo.seed, camera_setup(mission)
    exp = expansion_of(nm, SAFETY_CASE)
    dv1, dv2, _, _, db = executed_impulses(nm.linear, seed, 0, 4, nm.p_m_s + 0.05)
    z, inside = exp.coordinates(parameters(dv1, dv2, db))
    assert not np.any(inside) and np.all(np.sqrt(np.sum(z * z, axis=0)) > VALID_RADIUS)
    from safesep.truth.releases import _expanded, _propagated

    _, _, _, (p, _), st = _expanded(nm, exp, dv1, dv2, db, SAFETY_CASE)
    t, i2, states, st_full, finite = _propagated(nm, dv1, dv2, db, FULL)
    from safesep.truth.releases import _trajectory

    assert np.array_equal(p, _trajectory(nm, t, i2, states, finite)[2][0]) and np.array_equal(st, st_full)


def test_a_run_measures_the_expansions_error_and_falls_back_when_it_misses(nm, mission):
    """run_truth's record: every release counted, CHECK_SAMPLES of them propagated in full and
    within the contract; a first-degree expansion misses (metres at 3 sigma): caught by its own
    validation, so the run propagates every release (the same bits as with no expansion)."""
    res = run_truth(mission, samples=300, model=nm, workers=1)
    rec = res.expansion
    assert rec["expanded"] + rec["propagated"] == 300 and 32 <= rec["checked"] <= 64 and rec["within_contract"]
    assert rec["largest"]["distance_m"] <= CONTRACT["distance_m"] / 10
    linear = replace(SAFETY_CASE, expansion=1)
    assert expansion_of(nm, linear) is None  # its validation error is metres
    one = run_truth(mission, samples=8, model=nm, workers=1, settings=linear)
    full = run_truth(mission, samples=8, model=nm, workers=1, settings=FULL)
    assert one.expansion is None
    for k in PHYSICAL_FIELDS:
        assert np.array_equal(one.fields[k], full.fields[k], equal_nan=True), k


def test_a_failed_check_propagates_the_run_again_in_full(nm, mission, monkeypatch):
    import safesep.truth.engine as engine

    real = engine.check_expansion

    def failing(*args, **kwargs):
        return dict(real(*args, **kwargs), within_contract=False)

    monkeypatch.setattr(engine, "check_expansion", failing)
    res = run_truth(mission, samples=6, model=nm, workers=1)
    full = run_truth(mission, samples=6, model=nm, workers=1, settings=FULL)
    assert res.expansion["fell_back"]
    for k in PHYSICAL_FIELDS:
        assert np.array_equal(res.fields[k], full.fields[k], equal_nan=True), k


def test_evaluate_shapes_and_blocks(nm):
    """Outputs (3, N, T), (3, N, T), (6, N), (6, N) for N across a block edge; a release's
    outputs do not depend on the others evaluated with it."""
    exp = expansion_of(nm, SAFETY_CASE)
    z = np.random.default_rng(0).standard_normal((7, BLOCK + 3))
    p, v, a2, a24 = exp.evaluate(z)
    assert p.shape == v.shape == (3, BLOCK + 3, exp.nodes) and a2.shape == a24.shape == (6, BLOCK + 3)
    one = exp.evaluate(z[:, BLOCK + 1:BLOCK + 2])
    assert np.array_equal(one[0][:, 0], p[:, BLOCK + 1]) and np.array_equal(one[3][:, 0], a24[:, BLOCK + 1])


def test_the_verdict_says_how_the_truth_model_carried_its_releases(nm, mission):
    from safesep.report.summary import truth_expansion_text

    rec = run_truth(mission, samples=40, model=nm, workers=1).expansion
    text = truth_expansion_text(rec)
    assert text.startswith("40 of 40 releases carried by the truth model's cubic expansion")
    assert "within the accuracy contract (1 cm, 1 s)" in text
    assert "every release was propagated in full" in truth_expansion_text(dict(rec, fell_back=True))
    assert truth_expansion_text(None) is None
