"""Safety metrics: minimum R-N distance Eq. (26), the nearest T-N crossing (Figure 9), the
camera FOV (Eq. 12) and radar separability (Table 1), against brute-force geometry."""

import numpy as np
import pytest

from safesep import status
from safesep.drag import drag_roe_m
from safesep.impulses import impulse_roe_change
from safesep.roe import propagate_keplerian, roe_to_rtn
from safesep.safety import min_rn_distance, nearest_tn_crossing, radar_separable, within_camera_fov

N = 1.103173e-3
U1 = np.radians(88.0)

one_micrometre = 1e-6
one_nanometre = 1e-9
one_nanoradian = 1e-9
one_degree = 1.0
half_a_hectometre = 50.0
one_millimetre = 1e-3
half_a_decimetre = 0.05


def ei_vectors(ade, phi_e, adi, phi_i, ada=0.0, adl=8000.0):
    return np.array([ada, adl, ade * np.cos(phi_e), ade * np.sin(phi_e), adi * np.cos(phi_i), adi * np.sin(phi_i)])


# --- Eq. (26) -------------------------------------------------------------------------------------

@pytest.mark.parametrize("ade, adi", [(590.0, 400.0), (150.0, 805.0), (300.0, 300.0)])
@pytest.mark.parametrize("phase", [0.0, 1.0, -2.5])
def test_min_rn_distance_of_parallel_and_antiparallel_vectors(ade, adi, phase):
    # Eq. (26): (anti-)parallel e/i vectors give min(a de, a di)
    for eta in (0.0, np.pi):
        d = min_rn_distance(ei_vectors(ade, phase + eta, adi, phase))
        assert d == pytest.approx(min(ade, adi), abs=one_micrometre)


@pytest.mark.parametrize("phase", [0.0, 0.3, 2.0])
def test_min_rn_distance_of_perpendicular_vectors_is_zero(phase):
    # Text after Eq. (6): perpendicular e/i vectors, minimum R-N separation null
    assert min_rn_distance(ei_vectors(590.0, phase + np.pi / 2, 400.0, phase)) == pytest.approx(0.0, abs=one_micrometre)


def test_min_rn_distance_is_nan_without_exception_for_null_vectors():
    assert np.isnan(min_rn_distance(np.zeros(6)))
    batch = np.stack([np.zeros(6), ei_vectors(590.0, np.pi, 400.0, 0.0)], axis=1)
    out = min_rn_distance(batch)
    assert np.isnan(out[0]) and out[1] == pytest.approx(400.0)


def test_min_rn_distance_propagates_nan_samples():
    batch = np.stack([ei_vectors(590.0, np.pi, 400.0, 0.0)] * 3, axis=1)
    batch[2, 1] = np.nan
    out = min_rn_distance(batch)
    assert np.isnan(out[1]) and np.allclose(out[[0, 2]], 400.0)


def test_min_rn_distance_against_brute_force(rng):
    # Eq. (26) is the minimum of sqrt(r_R^2 + r_N^2) over one revolution for a da = 0
    u = np.linspace(0.0, 2 * np.pi, 400_001)[:, None]
    size = 40
    aroe = np.zeros((6, size))
    aroe[1] = rng.uniform(-1e4, 1e4, size)
    aroe[2:] = rng.uniform(-800, 800, (4, size))
    aroe[2:4, 0] = 0.0  # one with de = 0: r_R = 0 always, distance 0
    r, _ = roe_to_rtn(aroe, u, N)
    brute = np.min(np.hypot(r[0], r[2]), axis=0)
    # grid step 1.6e-5 rad: the minimum of a smooth function is missed by ~(step * 800 m)^2 / d
    np.testing.assert_allclose(min_rn_distance(aroe), brute, rtol=0, atol=one_millimetre)
    assert min_rn_distance(aroe[:, 0]) == pytest.approx(0.0, abs=one_micrometre)


def test_min_rn_distance_is_homogeneous_and_rotation_invariant(rng):
    aroe = rng.uniform(-800, 800, (6, 100))
    base = min_rn_distance(aroe)
    np.testing.assert_allclose(min_rn_distance(3.0 * aroe), 3.0 * base, rtol=1e-12)
    turn = rng.uniform(0, 2 * np.pi)
    c, s = np.cos(turn), np.sin(turn)
    rotated = aroe.copy()
    rotated[2], rotated[3] = c * aroe[2] - s * aroe[3], s * aroe[2] + c * aroe[3]
    rotated[4], rotated[5] = c * aroe[4] - s * aroe[5], s * aroe[4] + c * aroe[5]
    np.testing.assert_allclose(min_rn_distance(rotated), base, rtol=1e-10, atol=one_nanometre)


def test_min_rn_distance_of_the_design_final_orbit(design):
    # Eqs. (16)-(17): anti-parallel a de_F = 590 m, a di_F = 400 m, so min = 400 m
    assert min_rn_distance(design.aroe_final_m(0.0)) == pytest.approx(400.0, abs=one_micrometre)


# --- nearest T-N crossing (Figure 9) ------------------------------------------------------------

def after_release(dv=(-1.329250, -0.162718, 0.441269), f1=1.0, u1=U1):
    return impulse_roe_change(np.array(dv) * f1, u1, N)


def brute_force_crossing(aroe1, u1, u2, drag=0.0, samples=600_001):
    """|r_T| at the nearest (in T-N) sign change of r_R on a fine grid of (u1, u2]."""
    u = np.linspace(u1, u2, samples)[1:]
    aroe = propagate_keplerian(aroe1, u1, u)
    da_drag, dl_drag = drag_roe_m(drag, u, u1)
    aroe[0] += da_drag
    aroe[1] += dl_drag
    r, _ = roe_to_rtn(aroe, u, N)
    idx = np.nonzero(np.sign(r[0][1:]) != np.sign(r[0][:-1]))[0]
    if idx.size == 0:
        return np.nan
    d = np.hypot(r[1][idx], r[2][idx])
    return abs(r[1][idx[np.argmin(d)]])


def test_nearest_crossing_nominal_is_minus_3_pi_ada1(design):
    # Figure 9 / SPEC: nominal 2780.3 m, the return one revolution after the release,
    # r_T = -3 pi a da1 with r_R = r_N = 0 there
    out = nearest_tn_crossing(after_release(), U1, U1 + 3 * np.pi)  # printed dv1 of Eq. (17)
    assert out["status"] == status.OK
    assert out["rt_m"] == pytest.approx(2780.3, abs=half_a_decimetre)
    exact = nearest_tn_crossing(design.aroe_after_first_m(), design.u1_rad, design.u2_rad)
    assert exact["rt_m"] == pytest.approx(-3 * np.pi * design.ada1_m, rel=1e-12)
    assert out["u_rad"] == pytest.approx(U1 + 2 * np.pi, abs=one_nanoradian)
    assert out["rn_m"] == pytest.approx(0.0, abs=one_micrometre)


def test_nearest_crossing_at_3_sigma_under_performance():
    # Figure 9 / SPEC: 1946.2 m at f1 = 0.7, and "almost linear" in f1 (exactly, without drag)
    out = nearest_tn_crossing(after_release(f1=0.7), U1, U1 + 3 * np.pi)
    assert out["rt_m"] == pytest.approx(1946.2, abs=half_a_decimetre)
    f1 = np.linspace(0.7, 1.3, 7)
    many = nearest_tn_crossing(after_release(f1=1.0)[:, None] * f1, U1, U1 + 3 * np.pi)
    np.testing.assert_allclose(many["rt_m"], f1 * out["rt_m"] / 0.7, rtol=1e-12)


def test_position_at_the_returned_crossing(rng):
    # r_R = 0 at u_rad, |r_T| = rt_m and r_N = rn_m there, by the linear map and Eq. (2)
    dv = np.stack([rng.uniform(-1.5, 1.5, 300), rng.uniform(-0.3, 0.3, 300), rng.uniform(-0.5, 0.5, 300)])
    aroe1 = impulse_roe_change(dv, U1, N)
    out = nearest_tn_crossing(aroe1, U1, U1 + 3 * np.pi)
    ok = out["status"] == status.OK
    assert ok.sum() > 100
    r, _ = roe_to_rtn(propagate_keplerian(aroe1[:, ok], U1, out["u_rad"][ok]), out["u_rad"][ok], N)
    np.testing.assert_allclose(r[0], 0.0, atol=one_micrometre)
    np.testing.assert_allclose(np.abs(r[1]), out["rt_m"][ok], rtol=0, atol=one_micrometre)
    np.testing.assert_allclose(r[2], out["rn_m"][ok], rtol=0, atol=one_micrometre)
    assert np.all((out["u_rad"][ok] > U1) & (out["u_rad"][ok] <= U1 + 3 * np.pi))
    assert np.all(np.isnan(out["rt_m"][~ok])) and np.all(out["status"][~ok] == status.NO_CROSSING)


def test_nearest_crossing_against_brute_force(rng):
    found = 0
    for _ in range(8):
        dv = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)])
        aroe1 = impulse_roe_change(dv, U1, N)
        got = nearest_tn_crossing(aroe1, U1, U1 + 3 * np.pi)["rt_m"]
        want = brute_force_crossing(aroe1, U1, U1 + 3 * np.pi)
        if np.isnan(want):
            assert np.isnan(got)
        else:
            found += 1
            assert got == pytest.approx(want, abs=grid_tolerance(aroe1))
    assert found >= 4


def grid_tolerance(aroe1):
    """Tolerance of the grid search: one grid step (3 pi / 6e5 rad) times the r_T rate."""
    return 3 * np.pi / 6e5 * (1.5 * abs(aroe1[0]) + 2 * np.hypot(aroe1[2], aroe1[3])) + one_millimetre


def test_first_crossing_is_about_207_degrees_and_6_4_km_after_release():
    # SPEC, Monte Carlo: the first crossing (about 207 deg after the release, 6.4 km away) is
    # not the nearest; it is the only one when u2 comes before the return one revolution later
    out = nearest_tn_crossing(after_release(), U1, U1 + np.radians(300.0))
    assert out["status"] == status.OK
    assert np.degrees(out["u_rad"] - U1) == pytest.approx(207.0, abs=one_degree)
    assert out["rt_m"] == pytest.approx(6400.0, abs=half_a_hectometre)  # "6.4 km"


def test_no_crossing_for_k_1():
    # u2 = u1 + pi (k = 1): the first crossing comes ~207 deg after the release, later than
    # the second maneuver, so there is none: status NO_CROSSING and NaN, no exception
    out = nearest_tn_crossing(after_release(), U1, U1 + np.pi)
    assert out["status"] == status.NO_CROSSING
    assert status.describe(out["status"]) == "no crossing of the T-N plane before the second maneuver"
    assert np.isnan(out["rt_m"]) and np.isnan(out["rn_m"]) and np.isnan(out["u_rad"])


def test_no_crossing_when_the_orbit_never_reaches_r_r_0():
    # |a da| > a de: r_R keeps its sign (the release point itself is not a crossing)
    aroe = np.array([-295.0, 0.0, 100.0, 0.0, 50.0, 0.0])
    out = nearest_tn_crossing(aroe, 0.0, 3 * np.pi)
    assert out["status"] == status.NO_CROSSING and np.isnan(out["rt_m"])
    assert nearest_tn_crossing(np.zeros(6), 0.0, 3 * np.pi)["status"] == status.NO_CROSSING


def test_nearest_crossing_with_drag_is_on_the_t_n_plane(design):
    # Eqs. (24)-(25) from u0 = u1, drag scale ~0.718 m: r_R = 0 at the returned u with the
    # drag-modified a da and a dlambda
    c = design.drag_scale_m
    assert c == pytest.approx(0.718, abs=one_millimetre)
    f1 = np.array([0.7, 0.85, 1.0, 1.15])
    aroe1 = design.aroe_after_first_m(f1)
    out = nearest_tn_crossing(aroe1, design.u1_rad, design.u2_rad, drag_scale_m=c)
    assert np.all(out["status"] == status.OK)
    u = out["u_rad"]
    aroe = propagate_keplerian(aroe1, design.u1_rad, u)
    da_drag, dl_drag = drag_roe_m(c, u, design.u1_rad)
    aroe[0] += da_drag
    aroe[1] += dl_drag
    r, _ = roe_to_rtn(aroe, u, N)
    np.testing.assert_allclose(r[0], 0.0, atol=one_micrometre)
    np.testing.assert_allclose(np.abs(r[1]), out["rt_m"], rtol=0, atol=one_micrometre)
    np.testing.assert_allclose(r[2], out["rn_m"], rtol=0, atol=one_micrometre)
    # drag lowers the leading picosatellite: it is farther along-track than without drag
    no_drag = nearest_tn_crossing(aroe1, design.u1_rad, design.u2_rad)
    assert np.all(out["rt_m"] > no_drag["rt_m"])
    for j in (0, 2):
        want = brute_force_crossing(aroe1[:, j], design.u1_rad, design.u2_rad, drag=c)
        assert out["rt_m"][j] == pytest.approx(want, abs=grid_tolerance(aroe1[:, j]))


def test_nearest_crossing_batch_of_drag_scales():
    aroe1 = after_release()
    c = np.array([0.0, 0.5, 0.718, 1.0])
    out = nearest_tn_crossing(aroe1, U1, U1 + 3 * np.pi, drag_scale_m=c)
    assert out["rt_m"].shape == (4,)
    assert out["rt_m"][0] == pytest.approx(nearest_tn_crossing(aroe1, U1, U1 + 3 * np.pi)["rt_m"], rel=1e-12)
    assert np.all(np.diff(out["rt_m"]) > 0)


def test_non_finite_samples_are_flagged_not_raised():
    # safesep.status: a batched function never raises on one bad sample
    aroe = np.repeat(after_release()[:, None], 5, axis=1)
    aroe[2, 1] = np.nan
    aroe[3, 2] = np.inf
    aroe[0, 3] = -np.inf
    c = np.array([0.718, 0.718, 0.718, 0.718, np.inf])
    out = nearest_tn_crossing(aroe, U1, U1 + 3 * np.pi, drag_scale_m=c)
    np.testing.assert_array_equal(out["status"], [status.OK] + [status.NON_FINITE] * 4)
    assert np.all(np.isnan(out["rt_m"][1:])) and np.all(np.isnan(out["u_rad"][1:]))
    good = nearest_tn_crossing(aroe[:, 0], U1, U1 + 3 * np.pi, drag_scale_m=0.718)
    assert out["rt_m"][0] == good["rt_m"]
    assert status.describe(status.NON_FINITE) == "non-finite input"


# --- Table 1 camera and radar checks --------------------------------------------------------------

def test_within_camera_fov_eq_12():
    # Eq. (12): de_F < tan(6.8 deg)|dl_F|, di_F < tan(9.15 deg)|dl_F|; at 5000 m, 596.21/805.35 m
    fov_r, fov_n = np.radians(6.8), np.radians(9.15)
    lim_e, lim_i = np.tan(fov_r) * 5000.0, np.tan(fov_n) * 5000.0
    cases = np.stack([
        ei_vectors(lim_e - 0.01, 1.0, lim_i - 0.01, 2.0, adl=5000.0),
        ei_vectors(lim_e + 0.01, 1.0, 400.0, 2.0, adl=5000.0),
        ei_vectors(590.0, 1.0, lim_i + 0.01, 2.0, adl=-5000.0),
        ei_vectors(700.0, 1.0, 900.0, 2.0, adl=-9000.0),
    ], axis=1)
    np.testing.assert_array_equal(within_camera_fov(cases, fov_r, fov_n), [True, False, False, True])
    # with the worst-case reference (Table 2's minimum a dlambda) instead of each sample's own
    np.testing.assert_array_equal(within_camera_fov(cases, fov_r, fov_n, adlambda_ref_m=5000.0),
                                  [True, False, False, False])


def test_within_camera_fov_design(design):
    final = design.aroe_final_m(0.055)
    assert within_camera_fov(final, np.radians(6.8), np.radians(9.15), adlambda_ref_m=5000.0)


def test_radar_separable_table_1_safety_1():
    # Table 1, safety #1: |a dlambda_F| >= 5000 m
    aroe = np.zeros((6, 5))
    aroe[1] = [4999.0, 5000.0, 9000.0, -5000.0, -4000.0]
    np.testing.assert_array_equal(radar_separable(aroe, 5000.0), [False, True, True, True, False])


def test_min_rn_distance_flags_non_finite_samples_without_raising():
    # Batched code never raises mid-batch: an inf or NaN sample gives NaN, the others stay.
    aroe = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [590.0, np.inf, np.nan],
                     [0.0, 0.0, 0.0], [400.0, 400.0, 400.0], [0.0, 0.0, 0.0]])
    d = min_rn_distance(aroe)
    assert d[0] == pytest.approx(400.0) and np.isnan(d[1]) and np.isnan(d[2])
