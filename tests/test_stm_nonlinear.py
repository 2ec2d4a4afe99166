"""The J2 fast model against its judge, the numerical propagator (safesep.dynamics.propagation, mean
ROE from safesep.dynamics.meanelements), on the nominal BIROS/AVANTI release and two example missions,
at E2, E24 and 7 days after burn 2; and the J2 model inside the Monte Carlo engines.

Burn 2 of the propagator is at the carrier's mean u = u2 (SPEC); the fast models put it
there too (the J2 model at t2 = k pi / (dw/dt + dM/dt)). The Keplerian model is the paper's
(Eq. 3 impulses, Eq. 2, Eqs. 24-25); the J2 model is Koenig's STM with the mean-element
impulse map (safesep.dynamics.releasearc.mean_impulse_matrix).

What a linear model cannot remove: the impulses change a at second order (vis-viva: about
a^2 |dv|^2 / mu = 0.24 m of a da for 1.41 m/s), which drifts a dlambda by metres per day in
both models alike. It is measured here by a point-mass propagation against the Keplerian
model (the "floor"), and the a dlambda criterion is applied to the part of the error that
J2 causes (the error minus the floor); the raw errors are printed and checked as well.
"""

import numpy as np
import pytest

from safesep.constants import J2_EARTH, SECONDS_PER_DAY
from safesep.mission.design import design_separation
from safesep.dynamics.meanelements import mean_roe_from_cartesian
from safesep.mission.files import default_mission, load_mission
from safesep.dynamics.propagation import (carrier_initial_state, find_time_of_argument_of_latitude, force_model,
                                 propagate_release)
from safesep.dynamics.releasearc import mission_arc

from test_mission_files import EXAMPLES

AFTER_BURN2_S = np.array([0.0, SECONDS_PER_DAY, 7 * SECONDS_PER_DAY])  # E2, E24, 7 days
EPOCHS = ("E2", "E24", "7 d")
MISSIONS = {"biros_avanti": None, "cubesat_sso": "cubesat_sso.toml", "smallsat_following": "smallsat_following.toml"}


def _mission(key, drag):
    m = default_mission() if MISSIONS[key] is None else load_mission(EXAMPLES / MISSIONS[key])
    return m.replace(drag={"enabled": drag})


def nonlinear_mean_aroe(mission, design, zonal_degree):
    """Mean dimensional ROE [m] ``(6, 3)`` of the propagator at E2, E24 and 7 days."""
    forces = force_model(mission, zonal_degree=zonal_degree)
    r0, v0 = carrier_initial_state(mission, forces)
    t2, st = find_time_of_argument_of_latitude(r0, v0, design.u2_rad - design.u1_rad, forces)
    assert int(st) == 0
    rc, vc, rd, vd = propagate_release(r0[:, None], v0[:, None], np.array(design.dv1_rtn_m_s)[:, None],
                                       np.array([float(t2)]), np.array(design.dv2_carrier_burn_without_p_rtn_m_s)[:, None],
                                       float(t2) + AFTER_BURN2_S, forces)
    j2 = J2_EARTH if zonal_degree >= 2 else 0.0
    return mean_roe_from_cartesian(rd[:, 0], vd[:, 0], rc[:, 0], vc[:, 0], j2=j2) * design.a_m


def fast_aroe(mission, design, dynamics):
    """The fast model's dimensional ROE [m] ``(6, 3)`` at the same epochs (nominal release)."""
    arc = mission_arc(mission.replace(dynamics={"fast_model": dynamics}), design)
    db = design.delta_b_m2_kg
    e2 = arc.roe_m(np.array(design.dv1_rtn_m_s), np.array(design.dv2_relative_rtn_m_s), db)[0]
    return arc.propagate_after_e2(e2, AFTER_BURN2_S, db)


def _errors(truth, model):
    """|error| [m] of a dlambda, of the a de vector and of the a di vector, per epoch."""
    d = truth - model
    return np.abs(d[1]), np.hypot(d[2], d[3]), np.hypot(d[4], d[5])


def _table(key, label, kep, j2, floor=None):
    lines = [f"\n{key}, {label}: |nonlinear - fast model| [m], Keplerian vs J2"]
    for j, ep in enumerate(EPOCHS):
        row = (f"  {ep:>4}: a dlambda {kep[0][j]:8.1f} vs {j2[0][j]:6.1f}   a de {kep[1][j]:6.2f} vs {j2[1][j]:5.2f}"
               f"   a di {kep[2][j]:6.2f} vs {j2[2][j]:5.2f}")
        if floor is not None:
            row += f"   (second-order floor of a dlambda {floor[j]:.1f})"
        lines.append(row)
    print("\n".join(lines))


@pytest.mark.parametrize("key", list(MISSIONS))
def test_j2_stm_removes_the_keplerian_models_j2_error(key):
    mission = _mission(key, drag=False)
    d = design_separation(mission)
    truth = nonlinear_mean_aroe(mission, d, 2)
    kep_model = fast_aroe(mission, d, "keplerian")
    kep, j2 = _errors(truth, kep_model), _errors(truth, fast_aroe(mission, d, "j2"))
    floor = nonlinear_mean_aroe(mission, d, 0)[1] - kep_model[1]  # point mass vs the Keplerian model
    _table(key, "J2 only", kep, j2, np.abs(floor))
    e24 = 1
    assert j2[1][e24] <= 0.1 * kep[1][e24]  # a de: at least 90 % removed
    assert j2[2][e24] <= 0.1 * kep[2][e24]  # a di
    # a dlambda: at least 80 % of the error that J2 causes removed ...
    kep_j2_part = np.abs((truth - kep_model)[1] - floor)
    j2_j2_part = np.abs((truth - fast_aroe(mission, d, "j2"))[1] - floor)
    assert j2_j2_part[e24] <= 0.2 * kep_j2_part[e24]
    # ... and of the raw error at least 70 % (BIROS/AVANTI: 76 %, the rest is the floor).
    assert j2[0][e24] <= 0.3 * kep[0][e24]
    # After 7 days the J2 model is better in each component, by far in e and i.
    assert j2[0][2] < kep[0][2] and j2[1][2] < 0.01 * kep[1][2] and j2[2][2] < 0.05 * kep[2][2]


@pytest.mark.parametrize("key", list(MISSIONS))
def test_j2_drag_stm_against_the_propagator_with_drag(key):
    """J2 + drag (the paper's constant density on each body's B): the J2+drag model against
    the Keplerian model with Eqs. (24)-(25)."""
    mission = _mission(key, drag=True)
    d = design_separation(mission)
    truth = nonlinear_mean_aroe(mission, d, 2)
    kep, j2 = _errors(truth, fast_aroe(mission, d, "keplerian")), _errors(truth, fast_aroe(mission, d, "j2"))
    _table(key, "J2 + drag", kep, j2)
    e24 = 1
    assert j2[1][e24] <= 0.1 * kep[1][e24] and j2[2][e24] <= 0.1 * kep[2][e24]
    assert j2[0][e24] <= 0.3 * kep[0][e24]
    # The drag's short-period e-vector change over the 1.5 revolutions to burn 2 (about 1.4 m
    # for BIROS/AVANTI, stm.drag_e_vector_m) is modelled: centimetres remain at E2.
    assert j2[1][0] < 0.1
    assert all(j2[c][2] < kep[c][2] for c in range(3))


def test_the_j2_model_in_both_engines_and_the_exact_sweep():
    """[dynamics] fast_model = j2 reaches the compiled kernel through the engine's
    EpochMaps hook; kernel = numpy sample by sample, and the p sweep stays exact."""
    from safesep.engine import kernel, reference
    from safesep.engine.model import Model
    from safesep.engine.montecarlo import SWEEP_EVENTS, run_montecarlo
    from safesep.engine.rng import draw_dispersions

    mission = default_mission().replace(dynamics={"fast_model": "j2"})
    model = Model.from_mission(mission)
    arc = mission_arc(mission)
    np.testing.assert_array_equal(model.transitions().e2_to_e24, arc.phi_2e)
    disp = draw_dispersions(model, 6, 0, 4000)
    fast, ref = kernel.simulate_rows(model, disp, 0.05), reference.simulate_rows(model, disp, 0.05)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-6, equal_nan=True)
    kep_rows = kernel.simulate_rows(Model.from_mission(default_mission()), disp, 0.05)
    assert np.abs(fast[3:9] - kep_rows[3:9]).max() > 1.0  # J2 changes the ROE by metres
    grid = np.array([0.0, 0.04, 0.055, 0.09])
    swept = run_montecarlo(samples=20_000, seed=3, p_grid=grid, model=model).sweep
    for j, p in enumerate(grid):
        single = run_montecarlo(samples=20_000, seed=3, p_m_s=p, model=model)
        for ev in SWEEP_EVENTS:
            assert swept.counts[ev][j] == single.probabilities[ev].count, (ev, p)
