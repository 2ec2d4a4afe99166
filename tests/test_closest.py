"""Continuous-time closest approach (issue 15) against a dense brute-force scan of the
linear model's trajectory, and its physical invariants."""

import numpy as np
import pytest

from safesep import status
from safesep.physics.closest import closest_approach
from safesep.physics.drag import relative_rtn
from safesep.physics.impulses import impulse_roe_change
from safesep.physics.execution import executed_impulse
from safesep.engine.model import Model
from safesep.studies.risk.rare import base_normals, sample_closest, sample_fields

one_millimetre = 1e-3
one_micrometre = 1e-6


@pytest.fixture(scope="module")
def model():
    from safesep.mission.files import default_mission
    return Model.from_mission(default_mission())


def _brute(aroe_s, u_s, u_lo, u_hi, n, c, points, with_start=True):
    """Dense scan of |r| over ``points`` values of u in [u_lo, u_hi]: the smallest of its
    discrete local minima, the end and (``with_start``) the start, per sample."""
    u = np.linspace(u_lo, u_hi, points)
    r, _ = relative_rtn(aroe_s[:, :, None], u_s, u[None, :], n, c[:, None])
    d = np.sqrt(np.sum(r * r, axis=0))
    cand = np.full(d.shape, np.inf)
    local = (d[:, 1:-1] <= d[:, :-2]) & (d[:, 1:-1] <= d[:, 2:])
    cand[:, 1:-1] = np.where(local, d[:, 1:-1], np.inf)
    cand[:, -1] = d[:, -1]
    if with_start:
        cand[:, 0] = d[:, 0]
    k = np.argmin(cand, axis=1)
    return d[np.arange(d.shape[0]), k], u[k]


@pytest.mark.parametrize("p_m_s", [0.0, 0.055])
def test_against_dense_scan(model, p_m_s):
    """Root-found minima match a scan with a 0.3 s step (release to E24) within 1 mm, and
    are never above it: the scan can only overestimate a minimum."""
    z = base_normals(model, 7, 0, 12)
    fields = sample_fields(model, z, p_m_s)
    res = sample_closest(model, z, fields)
    dv1 = np.stack(np.broadcast_arrays(*executed_impulse(fields["f1"], *(model.sigma_att_rad * z[2:5]), *model.dv1_rtn_m_s)))
    a1 = impulse_roe_change(dv1, model.u1_rad, model.n_rad_s)
    a2 = np.stack([fields[k] for k in ("ada_e2", "adlambda_e2", "adex_e2", "adey_e2", "adix_e2", "adiy_e2")])
    c = model.drag_m_per_delta_b * fields["delta_b"]
    span1, span2 = model.u2_rad - model.u1_rad, model.ue_rad - model.u2_rad
    step = 0.3 * model.n_rad_s
    d1, u1 = _brute(a1, model.u1_rad, model.u1_rad + 1e-6, model.u2_rad, model.n_rad_s, c, int(span1 / step),
                    with_start=False)
    d2, u2 = _brute(a2, model.u2_rad, model.u2_rad, model.ue_rad, model.n_rad_s, c, int(span2 / step))
    assert np.all(res["d_min_m"][0] <= d1 + one_micrometre)
    assert np.all(res["d_min_m"][1] <= d2 + one_micrometre)
    np.testing.assert_allclose(res["d_min_m"][0], d1, atol=one_millimetre, rtol=0)
    np.testing.assert_allclose(res["d_min_m"][1], d2, atol=one_millimetre, rtol=0)
    np.testing.assert_allclose(res["t_s"][0], (u1 - model.u1_rad) / model.n_rad_s, atol=1.0)
    np.testing.assert_allclose(res["t_s"][1], (u2 - model.u1_rad) / model.n_rad_s, atol=1.0)


def test_position_continuous_at_second_maneuver(model):
    """The second impulse keeps the position: segment 1 ends where segment 2 starts."""
    z = base_normals(model, 3, 0, 50)
    fields = sample_fields(model, z, 0.055)
    dv1 = np.stack(np.broadcast_arrays(*executed_impulse(fields["f1"], *(model.sigma_att_rad * z[2:5]), *model.dv1_rtn_m_s)))
    a1 = impulse_roe_change(dv1, model.u1_rad, model.n_rad_s)
    a2 = np.stack([fields[k] for k in ("ada_e2", "adlambda_e2", "adex_e2", "adey_e2", "adix_e2", "adiy_e2")])
    c = model.drag_m_per_delta_b * fields["delta_b"]
    r_end, _ = relative_rtn(a1, model.u1_rad, model.u2_rad, model.n_rad_s, c)
    r_start, _ = relative_rtn(a2, model.u2_rad, model.u2_rad, model.n_rad_s, c)
    np.testing.assert_allclose(r_end, r_start, atol=one_micrometre * 100)


def test_first_minutes_metres_apart(design):
    """Right after the release the bodies move apart in a straight line at |dv1| (the
    impulse sets the relative velocity, Eq. 3); the closest approach is not the release."""
    dv1 = np.array(design.dv1_rtn_m_s)
    a1 = impulse_roe_change(dv1, design.u1_rad, design.n_rad_s)
    t = np.array([1.0, 10.0, 60.0, 180.0])
    r, v = relative_rtn(a1, design.u1_rad, design.u1_rad + design.n_rad_s * t, design.n_rad_s, 0.7)
    d = np.sqrt(np.sum(r * r, axis=0))
    # |r| = |dv1| t to first order; the curvature term is of order n |dv1| t^2.
    bound = 3 * design.n_rad_s * np.linalg.norm(dv1) * t * t + 1e-9
    assert np.all(np.abs(d - np.linalg.norm(dv1) * t) <= bound)
    np.testing.assert_allclose(relative_rtn(a1, design.u1_rad, design.u1_rad, design.n_rad_s)[1], dv1, atol=1e-12)
    res = closest_approach(a1, a1, design.u1_rad, design.u2_rad, design.u2_rad + 1.0, design.n_rad_s, 0.7)
    assert res["t_s"][0] > 3600.0 and res["d_min_m"][0] > 1000.0


def test_velocity_is_derivative_with_drag():
    """relative_rtn's velocity is the time derivative of its position, drag included."""
    aroe = np.array([-120.0, 800.0, 300.0, -200.0, 100.0, 250.0])
    n, c, u0 = 1.1e-3, 0.7, 0.3
    u = np.linspace(0.5, 20.0, 7)
    h = 1e-5
    rp, _ = relative_rtn(aroe, u0, u + h, n, c)
    rm, _ = relative_rtn(aroe, u0, u - h, n, c)
    _, v = relative_rtn(aroe, u0, u, n, c)
    np.testing.assert_allclose(v, n * (rp - rm) / (2 * h), atol=1e-9)


def test_radial_release_returns_after_one_orbit():
    """A purely radial release has no drift (Eq. 3: da = 0): the deployed satellite comes
    back to the carrier one orbit later; a small tangential part leaves 3 pi |a da| there."""
    n, u1 = 1.103173e-3, np.radians(88.0)
    a0 = impulse_roe_change(np.array([0.5, 0.0, 0.0]), u1, n)
    res = closest_approach(a0, a0, u1, u1 + 3 * np.pi, u1 + 4 * np.pi, n)
    assert res["d_min_m"][0] < one_micrometre
    np.testing.assert_allclose(res["t_s"][0], 2 * np.pi / n, rtol=1e-9)
    a1 = impulse_roe_change(np.array([0.5, 1e-4, 0.0]), u1, n)
    res = closest_approach(a1, a1, u1, u1 + 3 * np.pi, u1 + 4 * np.pi, n)
    d, _ = _brute(a1[:, None], u1, u1 + 5.0, u1 + 7.5, n, np.zeros(1), 400_000)
    assert 0.0 < res["d_min_m"][0] <= 3 * np.pi * abs(a1[0]) + one_micrometre
    np.testing.assert_allclose(res["d_min_m"][0], d[0], atol=one_micrometre)


def test_shapes_and_bad_samples():
    """Components first, any sample shape; a non-finite sample gives NaN and a status code."""
    rng = np.random.default_rng(5)
    a1 = rng.normal(0, 300, (6, 4, 3))
    a2 = rng.normal(0, 300, (6, 4, 3))
    a1[1, 2, 1] = np.nan
    res = closest_approach(a1, a2, 1.5, 1.5 + 3 * np.pi, 20.0, 1.1e-3, np.full((4, 3), 0.7))
    assert res["d_min_m"].shape == (2, 4, 3) and res["t_s"].shape == (2, 4, 3)
    assert res["overall_m"].shape == (4, 3) and res["status"].shape == (4, 3)
    assert np.isnan(res["d_min_m"][:, 2, 1]).all() and res["status"][2, 1] == status.NON_FINITE
    assert np.isfinite(np.delete(res["overall_m"].ravel(), 7)).all()
    single = closest_approach(a1[:, 0, 0], a2[:, 0, 0], 1.5, 1.5 + 3 * np.pi, 20.0, 1.1e-3, 0.7)
    np.testing.assert_allclose(single["d_min_m"], res["d_min_m"][:, 0, 0], rtol=1e-14)


def test_never_farther_than_the_nearest_tn_crossing(model):
    """Cross-check with safesep.physics.crossing (Figure 9): at that crossing the distance is
    hypot(r_T, r_N), so the minimum 3-D distance before the second maneuver is at most it."""
    from safesep.physics.crossing import crossing_tn_numpy
    z = base_normals(model, 21, 0, 400)
    fields = sample_fields(model, z, 0.055)
    res = sample_closest(model, z, fields)
    dv1 = np.stack(np.broadcast_arrays(*executed_impulse(fields["f1"], *(model.sigma_att_rad * z[2:5]), *model.dv1_rtn_m_s)))
    c = model.drag_m_per_delta_b * fields["delta_b"]
    n = model.n_rad_s
    _, dist = crossing_tn_numpy(dv1[0] / n, 2 * dv1[1] / n, c, dv1[2] / n, model.u2_rad - model.u1_rad)
    ok = np.isfinite(dist)
    assert ok.mean() > 0.9
    assert np.all(res["d_min_m"][0][ok] <= dist[ok] + one_micrometre)


def test_the_closed_form_is_the_one_minimum_definition_on_the_linear_trajectory(model):
    """The closed-form closest approach (both segments: from the release, the one release guard
    after it, to burn 2, and from burn 2 to E24) against the one definition of a minimum along a
    trajectory (:func:`safesep.physics.pathevents.trajectory_minimum`) on the same trajectory
    sampled at the truth engine's nodes (32 per revolution, Hermite cubics; the same release
    guard, :data:`safesep.constants.RELEASE_GUARD_RAD`): the same minima
    within a centimetre (the interpolation's error: 6 mm in 3-D, README "Truth model") and the
    same times within 0.1 s."""
    from safesep.physics.pathevents import event_nodes, guard_after_release_s, trajectory_minimum
    from safesep.truth.fields import NODES_PER_REV, linear_epochs_s, linear_trajectory
    from safesep.truth.nonlinear import executed_impulses, linear_epochs

    one_centimetre = 1e-2
    dv1, dv2, _, _, db = executed_impulses(model, 7, 0, 6, 0.055)
    x2, _ = linear_epochs(model, dv1, dv2, db)
    c = model.drag_m_per_delta_b * db
    res = closest_approach(impulse_roe_change(dv1, model.u1_rad, model.n_rad_s), x2, model.u1_rad, model.u2_rad,
                           model.ue_rad, model.n_rad_s, c)
    t2, te = linear_epochs_s(model)
    t = event_nodes(t2, te, 2 * np.pi / model.n_rad_s, NODES_PER_REV)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    before = trajectory_minimum(t, p, v, 0.0, t2 - 1e-3, "3d", release_guard_s=guard_after_release_s(model.n_rad_s))
    after = trajectory_minimum(t, p, v, t2, te, "3d")
    for seg, (d, tm) in enumerate((before, after)):
        np.testing.assert_allclose(d, res["d_min_m"][seg], rtol=0, atol=one_centimetre)
        np.testing.assert_allclose(tm, res["t_s"][seg], rtol=0, atol=0.1)
