"""The NRLMSIS density of the nonlinear model (issue 26): the fitted field against pymsis along the
orbit, the compiled right-hand side against the field's numpy twin, ``validate``'s density at the
release point equal to pymsis', and the nonlinear drag at the NRLMSIS orbit average against Orekit.

Orekit offers NRLMSISE-00, not NRLMSIS 2.1, and needs the Sun's position from JPL ephemerides
(orekit-data, not available offline: here CelestialBodyFactory.getSun() raises "no JPL ephemerides
binary files found"): the Orekit check is with a constant density at the same value
(the orbit average the linear model takes), and the field is checked against pymsis directly.
"""

from dataclasses import replace

import numpy as np
import pytest

from safesep.dynamics.atmosphere import (msis_density_at_gcrs, orbit_averaged_density_kg_m3,
                                         release_tai_s, with_msis_field)
from safesep.dynamics.forces import FIELD_PARS, HEYOKA_PARS, drag_acceleration, force_model, heyoka_pars, \
    model_density_kg_m3
from safesep.dynamics.integrators import acceleration
from safesep.dynamics.meanelements import cartesian_from_mean_elements
from safesep.dynamics.propagation import carrier_initial_state, carrier_mean_elements, carrier_release_time_s
from safesep.errors import InputError
from safesep.io.formats.spaceweather import resolve_atmosphere
from safesep.mission.files import default_mission

#: The fit's error along the BIROS orbit at F10.7 = F10.7a = 150 sfu, Ap = 4 over 30 h, measured:
#: rms 2.9 %, max 8.1 % here (the nominal orbit, every 5 min), rms 2.9 %, max 7.9 % by `safesep
#: validate` on the propagated trajectories (ECSS moderate activity, Ap 15: rms 3.9 %, max 11 %). Nearly
#: all of it is NRLMSIS's UT/longitude terms, which a field of the inertial position cannot hold
#: (benchmarks/bench_msis_field.py: with pymsis' switch all_ut_effects = 0 it is about 1 % rms, 3 % max).
fit_rms_bound = 0.04
fit_max_bound = 0.10
#: float64 round-off of exp(ln rho) at the anchor (a few ulp).
round_off = 1e-14
HORIZON_S = 30 * 3600.0


@pytest.fixture(scope="module")
def msis_mission():
    m = default_mission().replace(drag={"model": "nrlmsis", "f107_sfu": 150.0, "f107a_sfu": 150.0, "ap": 4.0})
    return resolve_atmosphere(m)[0]


@pytest.fixture(scope="module")
def field_forces(msis_mission):
    fm = force_model(msis_mission)
    r0, _ = carrier_initial_state(msis_mission, fm)
    return with_msis_field(msis_mission, fm, r0, HORIZON_S)


def _nominal_orbit(mission, step_s=300.0):
    t = np.arange(0.0, HORIZON_S, step_s)
    t_rel = carrier_release_time_s(mission)
    kep = np.stack([carrier_mean_elements(mission, t_rel + tk) for tk in t], axis=1)
    return cartesian_from_mean_elements(kep)[0], t


def test_field_against_pymsis_along_the_orbit(msis_mission, field_forces):
    r, t = _nominal_orbit(msis_mission)
    truth = msis_density_at_gcrs(r, release_tai_s(msis_mission) + t, 150.0, 150.0, 4.0)
    rel = model_density_kg_m3(field_forces, r) / truth - 1.0
    assert np.sqrt(np.mean(rel ** 2)) < fit_rms_bound and np.max(np.abs(rel)) < fit_max_bound
    # the day-night variation is there: the density along the orbit spans more than a factor 1.5
    assert truth.max() / truth.min() > 1.5 and model_density_kg_m3(field_forces, r).max() / \
        model_density_kg_m3(field_forces, r).min() > 1.5
    # its mean along the orbit is pymsis' (the anchor's bump, 7 deg about the release point, biases
    # it by 0.04 of its correction there at most; measured +0.2 to +0.4 % from solar minimum to maximum)
    one_percent = 0.01
    assert abs(np.mean(model_density_kg_m3(field_forces, r)) / np.mean(truth) - 1.0) < one_percent


def test_field_equals_pymsis_at_the_release_point(msis_mission, field_forces):
    r0, _ = carrier_initial_state(msis_mission, field_forces)
    at = float(msis_density_at_gcrs(r0, release_tai_s(msis_mission, field_forces), 150.0, 150.0, 4.0))
    assert float(model_density_kg_m3(field_forces, r0)) == pytest.approx(at, rel=round_off, abs=0.0)


def test_compiled_right_hand_side_is_the_field(field_forces):
    """heyoka's right-hand side (its cfunc, the propagator's equations) against the numpy twin:
    gravity of the drag-free model plus drag_acceleration with the field's density."""
    rng = np.random.default_rng(26)
    d = rng.normal(size=(3, 20))
    r = (6.87e6 + 3e4 * rng.uniform(-1, 1, 20)) * d / np.linalg.norm(d, axis=0)
    v = np.cross(np.array([0.0, 0.0, 1.0])[:, None], r, axis=0)
    v *= 7600.0 / np.linalg.norm(v, axis=0)
    b = np.full(20, 0.023)
    ours = acceleration(field_forces, r, v, b)
    gravity = acceleration(replace(field_forces, drag=False), r, v)
    drag = np.stack(drag_acceleration(r, v, b, model_density_kg_m3(field_forces, r)))
    # drag (1e-7 m/s^2) is read off beside gravity (8 m/s^2): double round-off of gravity, 1e-15 of
    # 8 m/s^2, is 1e-8 of the drag; a wrong density (or B, or wind) would differ by percents
    gravity_round_off = 1e-15 * np.abs(gravity).max()
    assert np.max(np.abs((ours - gravity) - drag)) < 10 * gravity_round_off
    assert np.max(np.abs(drag)) > 1e4 * gravity_round_off
    assert heyoka_pars(field_forces, 3).shape == (len(HEYOKA_PARS) + len(FIELD_PARS), 3)


def test_validate_density_at_release_is_pymsis(msis_mission):
    from safesep.io.text.textout_studies import budget_text
    from safesep.truth.fidelity import run_validation

    v = run_validation(msis_mission, samples=1, forces="j2+drag")
    dn = v.to_dict()["density"]
    assert abs(dn["release_rel"]) < round_off
    assert dn["release_msis_kg_m3"] == float(msis_density_at_gcrs(np.asarray(v.model.r0_m), release_tai_s(
        msis_mission, v.model.forces), 150.0, 150.0, 4.0))
    for body in ("carrier", "deployed"):  # the fit's error where the bodies actually flew
        assert dn[body]["rms_rel"] < fit_rms_bound and dn[body]["max_abs_rel"] < fit_max_bound
    assert "density (nrlmsis field, F10.7 150, F10.7a 150, Ap 4): at the release" in budget_text(v)
    # the linear model took the orbit average: its drag scale rho v^2 / n^2 (Eq. 25) is the paper's
    # case's (same orbit, rho = 1e-12 kg/m^3) scaled by the density
    from safesep.engine.model import Model
    from safesep.mission.design import design_separation

    paper = Model.from_mission(default_mission(), design_separation(default_mission()))
    rho = orbit_averaged_density_kg_m3(msis_mission)
    assert v.model.linear.drag_m_per_delta_b == pytest.approx(paper.drag_m_per_delta_b * rho / 1e-12, rel=1e-12)


def test_nrlmsis_refuses_the_exponential_model(msis_mission):
    # the mission's own check (issue 36: design accepted what validate refused), before any field
    with pytest.raises(InputError, match=r"^mission: dynamics.density_model = 'exponential': must be 'constant' "
                                         r"with drag.model = 'nrlmsis'"):
        msis_mission.replace(dynamics={"density_model": "exponential"})


def test_fit_records_its_inputs_and_its_error_on_the_samples(field_forces):
    f = field_forces.msis_field
    assert (f.f107_sfu, f.f107a_sfu, f.ap) == (150.0, 150.0, 4.0)
    assert f.fit_rms_rel < fit_rms_bound  # over the whole sphere and band, not only the orbit


def test_nonlinear_drag_at_the_orbit_average_against_orekit(msis_mission):
    """The nonlinear propagation of the NRLMSIS mission with the constant density it resolves to
    (the orbit average) against Orekit's DragForce with the same constant density: as
    tests/test_orekit_oracle.py's end-to-end check, relative position within 1 cm, each body 1 m."""
    from orekit_oracle import agreement, forces_like, orekit_propagate_release
    from safesep.dynamics import propagation
    from safesep.mission.design import design_separation

    one_centimetre, one_metre = 1e-2, 1.0
    design = design_separation(msis_mission)
    forces = propagation.force_model(msis_mission)
    assert forces.drag and forces.rho_ref_kg_m3 == msis_mission.drag.density_kg_m3 != 1e-12
    r0, v0 = propagation.carrier_initial_state(msis_mission, forces)
    dv2 = -np.array(design.dv2_relative_rtn_m_s)
    t2, _ = propagation.find_time_of_argument_of_latitude(r0, v0, design.k * np.pi, forces)
    t_out = np.array([0.0, 0.5 * t2, t2, t2 + 12 * 3600.0, t2 + 86400.0])
    ours = propagation.propagate_release(r0, v0, np.array(design.dv1_rtn_m_s), float(t2), dv2, t_out, forces)
    fields = {name: getattr(forces, name) for name in ("zonal_degree", "drag", "rho_ref_kg_m3", "h_ref_m",
                                                       "scale_height_m", "rotating_atmosphere",
                                                       "b_carrier_m2_kg", "b_deployed_m2_kg")}
    theirs = orekit_propagate_release(r0, v0, np.array(design.dv1_rtn_m_s), float(t2), dv2, t_out,
                                      forces_like(**fields))
    a = agreement(ours[:4], theirs)
    assert a["relative_m"] <= one_centimetre and max(a["carrier_m"], a["deployed_m"]) <= one_metre, a


def test_fit_made_once_per_mission(msis_mission, field_forces):
    from safesep.dynamics.atmosphere import fit_msis_field

    r0, _ = carrier_initial_state(msis_mission, field_forces)
    assert fit_msis_field(msis_mission, HORIZON_S, r0) is field_forces.msis_field  # the fixture's, not again
    high = msis_mission.replace(drag={"f107_sfu": 250.0, "f107a_sfu": 250.0})
    assert fit_msis_field(high, HORIZON_S, r0).f107_sfu == 250.0
