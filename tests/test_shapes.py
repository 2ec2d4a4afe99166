"""Shape rule of safesep (components first, any trailing shape broadcasts): every public
array function of safesep.api takes a single state, a batch of 10^6 and a 2-D batch, and the
batch result of each sample is the single-state result."""

import functools
import importlib

import numpy as np
import pytest

import safesep.api as api
from safesep.dynamics.atmosphere import geodetic_from_gcrs, msis_density_at_gcrs
from safesep.physics.atmosphere import msis_density_kg_m3

MILLION = 1_000_000
N = 1.103173e-3
#: absolute round-off allowed between a batch and a single call (m, m/s or rad)
round_off = 1e-9


def kep(rng, shape):
    return np.stack([rng.uniform(6.7e6, 7.5e6, shape), rng.uniform(0.0, 0.009, shape),
                     rng.uniform(0.1, 3.0, shape), rng.uniform(0, 2 * np.pi, shape),
                     rng.uniform(0, 2 * np.pi, shape), rng.uniform(0, 2 * np.pi, shape)])


def aroe(rng, shape):
    scale = np.array([300.0, 10000.0, 600.0, 600.0, 800.0, 800.0]).reshape((6,) + (1,) * len(shape))
    return rng.uniform(-1, 1, (6,) + shape) * scale


def vec3(rng, shape, scale=1.0):
    return rng.normal(0.0, scale, (3,) + shape)


def leo_positions(rng, shape):
    """GCRS positions (3, *shape) [m] between 400 and 650 km altitude."""
    d = rng.normal(size=(3,) + shape)
    return d / np.linalg.norm(d, axis=0) * rng.uniform(6.778e6, 7.028e6, shape)


@functools.lru_cache(maxsize=1)
def _field():
    """An NRLMSIS-like field fitted to a smooth synthetic ln rho (day-night and altitude terms)."""
    from safesep.dynamics.msisfield import fit_field

    g = np.random.default_rng(26)
    r = leo_positions(g, (3000,))
    h = np.linalg.norm(r, axis=0) - 6378136.3
    rho = 4e-13 * np.exp(-(h - 515e3) / 60e3) * (1.0 + 0.5 * r[0] / np.linalg.norm(r, axis=0))
    return fit_field(r, rho, 515e3, 125e3)


def double_impulse_args(rng, shape):
    u1 = rng.uniform(0, 2 * np.pi, shape)
    u2 = u1 + rng.uniform(0.1, 2 * np.pi - 0.1, shape)
    return (rng.uniform(-300, 300, shape), rng.uniform(-1e4, 1e4, shape), rng.uniform(0, 800, shape),
            rng.uniform(-np.pi, np.pi, shape), u1, u2, N)


# name: (make (args, kwargs) for trailing shape S, expected output structure for S)
CASES = {
    "tai_minus_utc_s": (lambda g, s: ((g.uniform(-8.5e8, 8.5e8, s),), {}), lambda s: s),
    "field_density_kg_m3": (lambda g, s: ((_field(), leo_positions(g, s)), {}), lambda s: s),
    "model_density_kg_m3": (lambda g, s: ((api.ForceModel(drag=True, msis_field=_field()), leo_positions(g, s)), {}),
                            lambda s: s),
    "keplerian_to_cartesian": (lambda g, s: ((kep(g, s),), {}), lambda s: ((3,) + s, (3,) + s)),
    "cartesian_to_keplerian": (lambda g, s: (api.keplerian_to_cartesian(kep(g, s)), {}), lambda s: (6,) + s),
    "solve_kepler": (lambda g, s: ((g.uniform(0, 7, s), g.uniform(0, 0.5, s)), {}), lambda s: s),
    "wrap_pi": (lambda g, s: ((g.uniform(-20, 20, s),), {}), lambda s: s),
    "roe_from_keplerian": (lambda g, s: ((kep(g, s), kep(g, s)), {}), lambda s: (6,) + s),
    "roe_from_cartesian": (lambda g, s: (api.keplerian_to_cartesian(kep(g, s)) + api.keplerian_to_cartesian(kep(g, s)), {}),
                           lambda s: (6,) + s),
    "roe_to_rtn": (lambda g, s: ((aroe(g, s), g.uniform(0, 20, s), N), {}), lambda s: ((3,) + s, (3,) + s)),
    "rtn_to_roe": (lambda g, s: ((vec3(g, s, 1e3), vec3(g, s), g.uniform(0, 20, s), N), {}), lambda s: (6,) + s),
    "propagate_keplerian": (lambda g, s: ((aroe(g, s), 1.0, g.uniform(1, 20, s)), {}), lambda s: (6,) + s),
    "rtn_basis": (lambda g, s: (api.keplerian_to_cartesian(kep(g, s)), {}), lambda s: ((3,) + s,) * 3),
    "impulse_roe_change": (lambda g, s: ((vec3(g, s), g.uniform(0, 20, s), N), {}), lambda s: (6,) + s),
    "impulse_from_roe_change": (lambda g, s: ((aroe(g, s), g.uniform(0, 20, s), N), {}), lambda s: (3,) + s),
    "single_impulse_relations": (lambda g, s: ((vec3(g, s), g.uniform(0, 20, s), N), {}),
                                 lambda s: {k: s for k in ("ada_m", "adlambda_m", "ade_m", "xi_rad", "adi_m", "theta_rad")}),
    "double_impulse_chi": (lambda g, s: ((g.uniform(0.1, 6.0, s),), {}), lambda s: s),
    "double_impulse_general": (lambda g, s: (double_impulse_args(g, s), {}), lambda s: (4,) + s),
    "double_impulse_kpi": (lambda g, s: ((g.uniform(-1e4, 1e4, s), g.uniform(0, 800, s), N), {}), lambda s: (4,) + s),
    "plan_double_burn": (lambda g, s: ((aroe(g, s), g.uniform(0, 20, s), N), {"drag_scale_m": 0.7}),
                         lambda s: ((3,) + s, (3,) + s)),
    "ballistic_drag_coefficient": (lambda g, s: ((g.uniform(2, 2.5, s), g.uniform(0.01, 1, s), g.uniform(1, 200, s)), {}),
                                   lambda s: s),
    "drag_scale_m": (lambda g, s: ((g.uniform(0.01, 0.02, s), 1e-12, 7604.32, N), {}), lambda s: s),
    "drag_roe_m": (lambda g, s: ((g.uniform(0.5, 1.0, s), g.uniform(1.5, 12, s), 1.5), {}), lambda s: (2,) + s),
    "min_rn_distance": (lambda g, s: ((aroe(g, s),), {}), lambda s: s),
    "camera_fov_limits_m": (lambda g, s: ((g.uniform(-1e4, 1e4, s), np.radians(6.8), np.radians(9.15)), {}),
                            lambda s: (s, s)),
    "drag_rates_from_paper": (lambda g, s: ((g.uniform(0.01, 0.02, s), 1e-12, 7604.32), {}), lambda s: (3,) + s),
    # A list is shared by all samples (take() slices arrays only): one STM applied to a batch.
    "apply_stm": (lambda g, s: ((api.j2_stm(86400.0, 6893137.0, 0.0, 1.7).tolist(), aroe(g, s)), {}),
                  lambda s: (6,) + s),
    "reduced_tangential_m_s": (lambda g, s: ((g.uniform(-0.2, 0.2, s), g.uniform(0, 0.1, s)), {}), lambda s: s),
    "executed_impulse": (lambda g, s: ((g.uniform(0.7, 1.3, s), *g.normal(0, 1e-4, (3,) + s), *vec3(g, s)), {}),
                         lambda s: (s, s, s)),
    "mean_to_osculating": (lambda g, s: ((kep(g, s),), {}), lambda s: (6,) + s),
    "osculating_to_mean": (lambda g, s: ((kep(g, s),), {}), lambda s: (6,) + s),
    "cartesian_from_mean_elements": (lambda g, s: ((kep(g, s),), {}), lambda s: ((3,) + s, (3,) + s)),
    "j2_secular_rates": (lambda g, s: (tuple(kep(g, s)[:3]), {}), lambda s: (s, s, s)),
    # issue 15: closest approach (release to burn 2, burn 2 to E24) and the relative trajectory
    "closest_approach": (lambda g, s: ((aroe(g, s), aroe(g, s), 1.5, 1.5 + 3 * np.pi, 20.0, N),
                                       {"drag_scale_m": g.uniform(0.5, 1.0, s)}),
                         lambda s: {"d_min_m": (2,) + s, "t_s": (2,) + s, "overall_m": s, "status": s}),
    "relative_rtn": (lambda g, s: ((aroe(g, s), 1.5, g.uniform(1.5, 20, s), N), {"drag_scale_m": g.uniform(0.5, 1.0, s)}),
                     lambda s: ((3,) + s, (3,) + s)),
    # issue 21: the carrier's acceleration (the propagator's right-hand side) and the curvilinear RTN state
    "acceleration": (lambda g, s: ((api.ForceModel(drag=True, b_carrier_m2_kg=0.01), *api.keplerian_to_cartesian(kep(g, s))),
                                   {}), lambda s: (3,) + s),
    "curvilinear_state": (lambda g, s: (curvilinear_args(g, s), {}), lambda s: ((3,) + s, (3,) + s)),
    # issue 32: conjunctions (states (3, ...), covariances (6, 6, ...), a hard-body radius (...))
    "encounter": (lambda g, s: (conjunction_args(g, s), {}), lambda s: (s, s, (2,) + s, (2, 2) + s) + (s,) * 7),
    "pc2d": (lambda g, s: (conjunction_args(g, s), {}), lambda s: s),
    "pc2d_plane": (lambda g, s: ((vec3(g, s, 100.0)[:2], covariances(g, s)[:2, :2], g.uniform(1.0, 20.0, s)), {}),
                   lambda s: s),
    "covariance_to_inertial": (lambda g, s: ((covariances(g, s), *api.keplerian_to_cartesian(kep(g, s))), {}),
                               lambda s: (6, 6) + s),
    "covariance_to_rtn": (lambda g, s: ((covariances(g, s), *api.keplerian_to_cartesian(kep(g, s))), {}),
                          lambda s: (6, 6) + s),
    # issue 33: the guidance law of formation keeping and the drag it cancels
    "aim_ada_m": (lambda g, s: ((g.uniform(-1e4, 4e4, s), 5900.0, 8100.0, g.uniform(-1.0, 1.0, s),
                                 g.uniform(10.0, 300.0, s)), {}), lambda s: (s, s)),
    "drag_compensation_dv_m_s_per_day": (lambda g, s: ((g.uniform(0.0, 2.0, s), N), {}), lambda s: s),
}


def covariances(rng, shape):
    """Positive-definite 6x6 covariances (6, 6, *shape): sigmas of 10-100 m and 1-10 cm/s, correlated."""
    sig = np.concatenate([rng.uniform(10.0, 100.0, (3,) + shape), rng.uniform(0.01, 0.1, (3,) + shape)])
    a = sig[:, None] * (np.eye(6).reshape((6, 6) + (1,) * len(shape)) + 0.2 * rng.normal(size=(6, 6) + shape))
    return np.einsum("ik...,jk...->ij...", a, a)


def conjunction_args(rng, shape):
    """Two objects at TCA: a LEO primary, a secondary within ~100 m crossing at km/s, covariances, radius."""
    r1, v1 = api.keplerian_to_cartesian(kep(rng, shape))
    return (r1, v1, covariances(rng, shape), r1 + vec3(rng, shape, 100.0), v1 + vec3(rng, shape, 5e3),
            covariances(rng, shape), rng.uniform(1.0, 20.0, shape))


def curvilinear_args(rng, shape):
    """Carrier state and acceleration, deployed satellite within kilometres of the carrier."""
    r_c, v_c = api.keplerian_to_cartesian(kep(rng, shape))
    return (r_c, v_c, -api.MU_EARTH_M3_S2 * r_c / np.sum(r_c * r_c, axis=0) ** 1.5, r_c + vec3(rng, shape, 1e3),
            v_c + vec3(rng, shape))

#: Public names of safesep.api that are not array functions (scalars, missions, designs, types,
#: runs per mission), by the api's groups; where a name has arrays in or out, the test of its shapes.
NOT_ARRAY_FUNCTIONS = {
    "SafesepError", "InputError", "InfeasibleDesignError", "status",
    "MU_EARTH_M3_S2", "R_EARTH_M", "J2_EARTH", "DEG_RAD", "SECONDS_PER_DAY", "CarrierOrbit",
    # CCSDS epochs as text (tests/test_ccsds.py); the minimum of a trajectory (3, N, T) per sample
    # (tests/test_truth.py)
    "utc_iso_to_tai_s", "tai_s_to_utc_iso", "trajectory_minimum",
    # STMs (6, 6, ...) / (9, 9, ...) over a batch of times: shapes in test_stm.py (a million
    # 9x9 matrices would take 650 MB); the fast model's dynamics, one description per mission
    # (tests/test_fastdynamics.py)
    "keplerian_stm", "j2_stm", "j2_drag_stm", "FastDynamics", "fast_dynamics",
    # Compositions of cartesian_to_keplerian and osculating_to_mean (both above): their batch
    # shapes are tested in test_meanelements.py, without 10^6 samples each.
    "mean_elements_from_cartesian", "mean_roe_from_cartesian",
    # A mission, its carrier and its atmosphere (tests/test_tle.py, test_atmosphere_msis.py)
    "Mission", "default_mission", "load_mission", "mission_from_dict", "Event", "EVENT_TABLE",
    "carrier_from_opm", "carrier_from_tle", "carrier_from_omm", "space_weather_indices", "resolve_atmosphere",
    # The design, its horizon and the design search, per mission (tests/test_optimize*.py)
    "Design", "Check", "design_separation", "HorizonResult", "safety_horizon", "optimize_design", "OptimizeResult",
    "optimize_and_confirm", "run_trade", "TradeResult",
    # Monte Carlo runners and estimators (per-sample shapes are tested in test_montecarlo.py, test_rare.py)
    "run_montecarlo", "MonteCarloResult", "parse_p_grid", "Study", "run_all", "estimate", "collision_probability",
    # Numerical propagation: single, 1-D and 2-D batches are tested in test_propagation.py
    # (a million 33 h releases would take minutes); the truth model's runs per mission
    # (test_nonlinear.py, test_truth.py)
    "ForceModel", "force_model", "ReleaseStates", "propagate_release", "carrier_initial_state", "NonlinearModel",
    "PHYSICAL_FIELDS", "linear_physical_fields", "TruthResult", "run_truth", "Validation", "run_validation",
    # The verdict, per mission (tests/test_safety_case.py, test_envelope.py, test_solar_scenarios.py,
    # test_failuremodes.py, test_thirdburn.py)
    "safety_case", "run_safety_case", "run_envelope", "EnvelopeResult", "SolarStudy", "run_solar_scenarios",
    "run_failure_modes", "FailureModesResult", "release_recontact", "third_maneuver", "ThirdManeuverResult",
    "analyse_failure_modes",
    # Conjunctions (tests/test_conjunction.py): the Monte Carlo, the 3-D Nc and the assessment per
    # conjunction, the study per mission
    "CARA_PC_THRESHOLD", "McResult", "pc_monte_carlo", "Nc3D", "nc3d", "Assessment", "assess_conjunction",
    "assess_cdm", "ConjunctionStudy", "conjunction_study",
    # Campaigns, per campaign (tests/test_campaign.py, test_rideshare.py)
    "Campaign", "campaign_from_dict", "load_campaign", "pair_geometry", "run_campaign_mc", "CampaignMcResult",
    "design_campaign", "CampaignDesign", "Screening", "screen_pairs", "SequenceDesign", "design_sequence",
    "campaign_summary",
    # The operations plan and ground contacts, per mission (tests/test_operations.py, test_contacts.py)
    "Contact", "ground_contacts", "OperationsPlan", "operations_plan",
    # Files (tests/test_ccsds.py, test_tle.py, test_conjunction_cdm.py)
    "OpmState", "OpmError", "read_opm", "OmmError", "read_omm", "TleError", "ElementSet", "tle_elements", "Cdm",
    "CdmError", "read_cdm", "read_cdm_text", "cdm_text", "ReleasePlan", "release_plan", "write_ccsds",
}

#: Array functions of CASES that a user reaches by their module, not by safesep.api: name -> module.
INTERNAL = {
    "tai_minus_utc_s": "safesep.physics.timescales", "curvilinear_state": "safesep.physics.curvilinear",
    "field_density_kg_m3": "safesep.dynamics.msisfield", "model_density_kg_m3": "safesep.dynamics.forces",
    "drag_rates_from_paper": "safesep.dynamics.stm", "j2_secular_rates": "safesep.dynamics.stm",
    "acceleration": "safesep.dynamics.integrators", "plan_double_burn": "safesep.studies.failures.thirdburn",
    "pc2d_plane": "safesep.conjunction.pc2d", "covariance_to_rtn": "safesep.conjunction.encounter",
    "aim_ada_m": "safesep.operations.guidance", "drag_compensation_dv_m_s_per_day": "safesep.operations.guidance",
}


def array_function(name):
    """The array function ``name`` of CASES: from safesep.api, or from its module (:data:`INTERNAL`)."""
    return getattr(importlib.import_module(INTERNAL.get(name, "safesep.api")), name)


def shapes_of(out):
    if isinstance(out, dict):
        return {k: shapes_of(v) for k, v in out.items()}
    if isinstance(out, tuple):
        return tuple(shapes_of(v) for v in out)
    return np.shape(out)


def take(x, j):
    """Sample j of a 1-D batch (inputs and outputs); scalars are shared."""
    if isinstance(x, dict):
        return {k: take(v, j) for k, v in x.items()}
    if isinstance(x, tuple):
        return tuple(take(v, j) for v in x)
    return x[..., j] if isinstance(x, np.ndarray) and x.ndim >= 1 else x


def assert_same(batch_sample, single):
    if isinstance(single, dict):
        assert batch_sample.keys() == single.keys()
        for k in single:
            assert_same(batch_sample[k], single[k])
    elif isinstance(single, tuple):
        for b, s in zip(batch_sample, single):
            assert_same(b, s)
    else:
        np.testing.assert_allclose(np.asarray(batch_sample, dtype=float), np.asarray(single, dtype=float),
                                   rtol=1e-12, atol=round_off, equal_nan=True)


def test_every_public_name_is_classified():
    array_functions = set(CASES)
    assert array_functions.isdisjoint(NOT_ARRAY_FUNCTIONS)
    assert set(INTERNAL) <= array_functions and set(INTERNAL).isdisjoint(api.__all__)
    assert set(api.__all__) == (array_functions - set(INTERNAL)) | NOT_ARRAY_FUNCTIONS
    for name in array_functions:
        assert callable(array_function(name))


@pytest.mark.parametrize("name", sorted(CASES))
def test_single_state(name, rng):
    make, expected = CASES[name]
    args, kwargs = make(rng, ())
    out = array_function(name)(*args, **kwargs)
    assert shapes_of(out) == expected(())


@pytest.mark.parametrize("name", sorted(CASES))
def test_million_sample_batch_matches_single_states(name, rng):
    make, expected = CASES[name]
    args, kwargs = make(rng, (MILLION,))
    func = array_function(name)
    out = func(*args, **kwargs)
    assert shapes_of(out) == expected((MILLION,))
    for j in (0, 123_456, MILLION - 1):
        assert_same(take(out, j), func(*take(args, j), **take(kwargs, j)))


@pytest.mark.parametrize("name", sorted(CASES))
def test_two_dimensional_batch(name, rng):
    make, expected = CASES[name]
    args, kwargs = make(rng, (10, 20))
    out = array_function(name)(*args, **kwargs)
    assert shapes_of(out) == expected((10, 20))


# --- broadcasting across the trailing shape ---------------------------------------------------------

def test_roe_to_rtn_broadcasts_u_against_the_batch(rng):
    a = aroe(rng, (10, 20))
    u = rng.uniform(0, 2 * np.pi, 20)
    r, v = api.roe_to_rtn(a, u, N)
    assert r.shape == v.shape == (3, 10, 20)
    r_one, _ = api.roe_to_rtn(a[:, 3, 7], u[7], N)
    np.testing.assert_allclose(r[:, 3, 7], r_one, rtol=1e-14)
    # one state at many u
    r, v = api.roe_to_rtn(a[:, 0, 0], rng.uniform(0, 6, (10, 20)), N)
    assert r.shape == v.shape == (3, 10, 20)


def test_impulse_roe_change_broadcasts_u_columns(rng):
    dv = vec3(rng, (10, 20))
    u = rng.uniform(0, 2 * np.pi, (10, 1))
    d = api.impulse_roe_change(dv, u, N)
    assert d.shape == (6, 10, 20)
    np.testing.assert_allclose(d[:, 4, 9], api.impulse_roe_change(dv[:, 4, 9], u[4, 0], N), rtol=1e-14)
    assert api.impulse_roe_change(np.array([0.0, -0.16, 0.44]), rng.uniform(0, 6, (10, 20)), N).shape == (6, 10, 20)


def test_propagate_keplerian_broadcasts_one_state_over_a_grid_of_u(rng):
    a = aroe(rng, ())
    u = rng.uniform(0, 20, (10, 20))
    out = api.propagate_keplerian(a, 0.0, u)
    assert out.shape == (6, 10, 20)
    np.testing.assert_allclose(out[1], a[1] - 1.5 * u * a[0], rtol=1e-14)
    out = api.propagate_keplerian(aroe(rng, (20,)), 0.0, u)  # batch of 20 against (10, 20)
    assert out.shape == (6, 10, 20)
    out = api.propagate_keplerian(aroe(rng, (10, 20)), 0.0, u[0])  # (20,) against (10, 20)
    assert out.shape == (6, 10, 20)


def test_roe_from_keplerian_broadcasts_one_carrier(rng):
    carrier = kep(rng, ())
    out = api.roe_from_keplerian(kep(rng, (10, 20)), carrier)
    assert out.shape == (6, 10, 20)


def test_single_state_results_are_scalars_not_arrays():
    one = np.array([0.0, 8000.0, -500.0, 300.0, 300.0, 200.0])
    assert np.ndim(api.min_rn_distance(one)) == 0
    assert all(np.ndim(v) == 0 for v in api.camera_fov_limits_m(-8000.0, 0.1, 0.2))


# --- NRLMSIS (issue 26): shapes without a million samples -------------------------------------------
# pymsis takes about 12 s for 10^6 points, skyfield's geodetic rotation about 0.2 ms a point:
# their shapes are tested here on (), (10, 20) and broadcasts, without a million samples.

@pytest.mark.parametrize("shape", [(), (7,), (3, 4)])
def test_msis_functions_keep_the_sample_shape_and_each_sample_is_its_single_call(shape, rng):
    r = leo_positions(rng, shape)
    tai = 8.2e8 + rng.uniform(0.0, 86400.0, shape)
    lat, lon, alt = geodetic_from_gcrs(r, tai)
    rho = msis_density_at_gcrs(r, tai, 150.0, 150.0, 4.0)
    assert lat.shape == lon.shape == alt.shape == rho.shape == shape
    direct = msis_density_kg_m3(api.tai_s_to_utc_iso(float(np.ravel(tai)[0]), digits=6), np.ravel(lat)[0],
                                    np.ravel(lon)[0], np.ravel(alt)[0], 150.0, 150.0, 4.0)
    assert direct.shape == ()
    np.testing.assert_allclose(np.ravel(rho)[0], direct, rtol=1e-6)  # pymsis computes in float32
    one = msis_density_at_gcrs(r.reshape(3, -1)[:, -1], float(np.ravel(tai)[-1]), 150.0, 150.0, 4.0)
    np.testing.assert_allclose(np.ravel(rho)[-1], one, rtol=1e-6)


def test_msis_density_broadcasts_indices_against_positions(rng):
    lat = rng.uniform(-80, 80, (10, 20))
    rho = msis_density_kg_m3("2026-01-01T00:00:00", lat, 0.0, 515e3, np.array([70.0, 150.0, 250.0])[:, None, None],
                                 150.0, 4.0)
    assert rho.shape == (3, 10, 20)
    assert np.all(rho[0] < rho[2])  # more solar flux, denser thermosphere at 515 km
    one_geo = geodetic_from_gcrs(leo_positions(rng, ()), np.full((10, 20), 8.2e8))
    assert one_geo[0].shape == (10, 20)  # one position at many instants
