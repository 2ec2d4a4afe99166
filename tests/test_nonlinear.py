"""The truth engine as the fidelity budget runs it: same releases as the linear engine, linear
limit to second order, bit-identical across workers, trajectory minima of propagated states and
the nearest T-N crossing against brute force, the one rule of a failed sample, shapes."""

from dataclasses import replace

import numpy as np
import pytest

from safesep import status
from safesep.physics.impulses import impulse_roe_change
from safesep.io.jsonout import dumps
from safesep.engine.montecarlo import EVENTS, Model, run_chunk, simulate
from safesep.engine.outcomes import event_flag_dict
from safesep.truth.nonlinear import ROE_NAMES, NonlinearModel, executed_impulses
from safesep.truth.engine import run_nonlinear, simulate_nonlinear
from safesep.dynamics.forces import ForceModel
from safesep.dynamics.relative import curvilinear_path, distance_minima
from safesep.physics.pathcrossings import nearest_tn_crossing
from safesep.physics.roe import propagate_keplerian

#: Tolerances with physical names.
one_micrometre = 1e-6
one_millimetre = 1e-3
one_centimetre = 1e-2

SEED = 11


@pytest.fixture(scope="module")
def point_mass(request):
    from safesep.mission.files import default_mission
    return NonlinearModel.from_mission(default_mission(), "point-mass")


def test_same_draws_and_impulses_as_the_linear_engine(mission, design):
    """Sample i's factors are the linear engines' bit for bit (numpy transcription and compiled
    kernel), and its executed impulses reproduce the linear engine's ROE at E2 through Eq. (3)
    (Eq. 2 between the maneuvers): the same physical releases."""
    model = Model.from_mission(mission, design)
    start, stop, p = 70000, 70040, mission.montecarlo.p_m_s  # across a random-number block edge
    dv1, dv2, f1, f2, db = executed_impulses(model, SEED, start, stop, p)
    lin, _ = simulate(model, SEED, start, stop, p)
    _, compiled = run_chunk(model, SEED, start, stop, p, keep_samples=True)
    for name, mine in (("f1", f1), ("f2", f2), ("delta_b", db)):
        assert np.array_equal(mine, lin[name])
        assert np.array_equal(mine, compiled[name])
    u1, u2, n = model.u1_rad, model.u2_rad, model.n_rad_s
    aroe = propagate_keplerian(impulse_roe_change(dv1, u1, n), u1, u2) + impulse_roe_change(dv2, u2, n)
    for j, name in enumerate(("adex", "adey", "adix", "adiy")):
        assert np.max(np.abs(aroe[2 + j] - compiled[f"{name}_e2"])) < one_micrometre
    assert np.max(np.abs(aroe[0] - lin["ada_e2"] - model.drag_m_per_delta_b * db * (u2 - u1))) < one_micrometre
    # The f1 = 1 deployer impulse with no attitude error is the design's dv1 (SPEC numbers).
    nominal = replace(model, sigma_f1=0.0, sigma_f2=0.0, sigma_att_rad=0.0, delta_b_sigma=0.0)
    d1, d2, *_ = executed_impulses(nominal, SEED, 0, 1, 0.0)
    assert np.allclose(d1[:, 0], [-1.329250, -0.162718, 0.441269], atol=1e-6)
    assert np.allclose(d2[:, 0], [-1.329250, 0.162718, 0.0], atol=1e-6)


def test_point_mass_agrees_with_the_linear_model_to_second_order(point_mass):
    """Forces off: nonlinear minus linear mean ROE at E2 and E24 shrink 4x per halving of both
    impulses (the linear model is exact to first order in the separation)."""
    errors = []
    for scale in (1.0, 0.5, 0.25):
        lin = replace(point_mass.linear, dv1_rtn_m_s=tuple(scale * x for x in point_mass.linear.dv1_rtn_m_s),
                      dv2_rtn_m_s=tuple(scale * x for x in point_mass.linear.dv2_rtn_m_s))
        nm = replace(point_mass, linear=lin, p_m_s=scale * point_mass.p_m_s)
        out = simulate_nonlinear(nm, SEED, 0, 1, nominal=True)
        err = [abs(out[f"{k}_{ep}"][0] - out[f"linear_{k}_{ep}"][0])
               for ep in ("e2", "e24") for k in ("ada", "adlambda", "adey")]
        errors.append(np.array(err))
    # At the paper's impulses the linear model is already good to a few metres (a dlambda at E24).
    assert np.all(errors[0] < 10.0)
    for big, small in zip(errors[:-1], errors[1:]):
        ratio = big / small
        assert np.all((ratio > 3.6) & (ratio < 4.4)), ratio


def test_bit_identical_across_workers(mission):
    """Same numbers with 1 and 2 local worker processes (fixed chunking)."""
    kw = dict(samples=6, seed=SEED, forces="j2+drag", chunk_size=3)
    one = run_nonlinear(mission, workers=1, **kw)
    two = run_nonlinear(mission, workers=2, **kw)
    assert set(one.per_sample) == set(two.per_sample)
    for k in one.per_sample:
        assert np.array_equal(one.per_sample[k], two.per_sample[k], equal_nan=True), k
    assert dumps(one.to_dict()) == dumps(two.to_dict())


def test_same_result_whatever_the_chunk_size(mission):
    """Each sample is propagated on its own numbers: chunking does not change any of them."""
    a = run_nonlinear(mission, samples=7, seed=SEED, forces="j2+drag", chunk_size=7)
    for chunk in (2, 3):
        b = run_nonlinear(mission, samples=7, seed=SEED, forces="j2+drag", chunk_size=chunk)
        for k in a.per_sample:
            assert np.array_equal(a.per_sample[k], b.per_sample[k], equal_nan=True), (chunk, k)


def test_outputs_shapes_and_counts(mission, point_mass):
    """Per-sample arrays (N,), impulses (3, N); counts from the linear engine's definitions."""
    res = run_nonlinear(mission, samples=4, seed=SEED, forces="point-mass")
    per = res.per_sample
    for name in ROE_NAMES:
        assert per[f"{name}_e2"].shape == (4,) and per[f"{name}_e24"].shape == (4,)
    assert per["dv1_rtn_m_s"].shape == (3, 4)
    assert per["status"].dtype == np.uint8 and np.all(per["status"] == status.OK)
    flags = event_flag_dict(per, point_mass.linear.thresholds())
    for e in EVENTS:
        assert res.probabilities[e].count == int(np.count_nonzero(flags[e]))
    # Physical: the first revolution brings the deployed satellite back 2.8 km behind
    # (Figure 9, nominal 2780.3 m); dispersed releases stay above the paper's 1600 m.
    assert np.all(per["tn_crossing"] > 1600.0)
    assert np.all(per["min_distance_3d"] <= per["tn_crossing"] + one_centimetre)


def _circle(t, n, rad_m, offset_m):
    """A carrier on a circle and a deployed satellite ``offset_m(t)`` (3, T) away in RTN."""
    c, s = np.cos(n * t), np.sin(n * t)
    rc = rad_m * np.stack([c, s, 0 * t])
    vc = rad_m * n * np.stack([-s, c, 0 * t])
    er, et, en = rc / rad_m, vc / (rad_m * n), np.stack([0 * t, 0 * t, 1 + 0 * t])
    return rc, vc, er, et, en


def _curvilinear(rc, rd, en):
    """The curvilinear RTN coordinates by their definition (the linear ROE map's): radial = the
    difference of the radii, along-track = the carrier's radius times the in-plane angle,
    cross-track = the carrier's radius times the out-of-plane angle."""
    rcn, rdn = np.linalg.norm(rc, axis=0), np.linalg.norm(rd, axis=0)
    er = rc / rcn
    et = np.cross(en, er, axis=0)
    return np.stack([rdn - rcn, rcn * np.arctan2(np.sum(rd * et, axis=0), np.sum(rd * er, axis=0)),
                     rcn * np.arcsin(np.sum(rd * en, axis=0) / rdn)])


def test_trajectory_minima_against_brute_force():
    """Relative motion of kilometres sampled at 64 nodes per revolution: the minima of the one
    definition on propagated-like states (dynamics.relative, point-mass carrier) match a
    brute-force evaluation 1000x denser to a millimetre (3-D) and a centimetre (R-N,
    curvilinear), and so does the nearest T-N crossing."""
    n, rad = 1.1e-3, 6.9e6
    period = 2 * np.pi / n
    t_fine = np.linspace(0.0, 3 * period, 192 * 1000 + 1)
    t = t_fine[::1000]

    def rel(tt, k):  # RTN offset: an e/i-separated ellipse drifting along-track
        u = n * tt
        return np.stack([-300.0 * np.cos(u + k) + 20.0, 600.0 * np.sin(u + k) - 0.05 * tt + 800.0,
                         150.0 * np.sin(u + 0.3 * k)])

    def states(tt, k):
        rc, vc, er, et, en = _circle(tt, n, rad, None)
        h = 1e-3
        off = rel(tt, k)
        doff = (rel(tt + h, k) - rel(tt - h, k)) / (2 * h)
        # Inertial relative velocity: the RTN rate plus the rotation of the frame.
        rd = rc + er * off[0] + et * off[1] + en * off[2]
        vd = vc + er * doff[0] + et * doff[1] + en * doff[2] + n * et * off[0] - n * er * off[1]
        return rc, vc, rd, vd, en

    ks = [0.0, 1.0, 2.5]
    stack = lambda tt: [np.stack([states(tt, k)[i] for k in ks], axis=1) for i in range(5)]  # noqa: E731
    rc, vc, rd, vd, _ = stack(t)
    forces = ForceModel(zonal_degree=0)  # a central force: the circle's orbit normal does not turn
    m = distance_minima(t, (rc, vc, rd, vd), forces, 0.5 * period, 0.5 * period, 3 * period)
    path = curvilinear_path(forces, (rc, vc, rd, vd))
    tn, tn_t = nearest_tn_crossing(t, *path, 0.0, 3 * period)
    assert np.all(np.isfinite(tn))
    frc, _, frd, _, fen = stack(t_fine)
    curv = _curvilinear(frc, frd, fen)
    win = t_fine >= 0.5 * period
    for j in range(len(ks)):
        dist = np.sqrt(np.sum((frd - frc)[:, j, win] ** 2, axis=0))
        assert abs(m["d3_min_m"][j] - dist.min()) < one_millimetre
        assert abs(m["d3_min_t_s"][j] - t_fine[win][np.argmin(dist)]) < 0.1
        assert abs(m["rn_min_m"][j] - np.hypot(curv[0, j, win], curv[2, j, win]).min()) < one_centimetre
        cross = np.flatnonzero(np.sign(curv[0, j, 1:]) != np.sign(curv[0, j, :-1]))
        nearest = cross[np.argmin(np.hypot(curv[1, j, cross], curv[2, j, cross]))]
        assert abs(tn[j] - abs(curv[1, j, nearest])) < one_centimetre
        assert abs(tn_t[j] - t_fine[nearest]) < 0.1


def test_non_finite_states_give_nan_not_an_exception():
    t = np.linspace(0.0, 100.0, 11)
    rc = np.zeros((3, 2, 11))
    rc[0], rc[1] = 7e6, 7e3 * t
    vc = np.zeros((3, 2, 11))
    vc[1] = 7e3
    rd, vd = rc.copy(), vc.copy()
    rd[2] = 5.0
    rd[:, 1, 4] = np.nan
    m = distance_minima(t, (rc, vc, rd, vd), ForceModel(zonal_degree=0), 0.0, 0.0, 100.0)
    assert np.isnan(m["d3_min_m"][1]) and np.isnan(m["rn_min_m"][1]) and abs(m["d3_min_m"][0] - 5.0) < one_micrometre
    tn, _ = nearest_tn_crossing(t, *curvilinear_path(ForceModel(zonal_degree=0), (rc, vc, rd, vd)), 0.0, 100.0)
    assert np.all(np.isnan(tn))  # sample 0: r_R keeps its sign (no crossing, not a failure); sample 1: not finite


def test_bit_identical_on_a_dask_local_cluster(mission, local_cluster):
    kw = dict(samples=4, seed=SEED, forces="j2+drag", chunk_size=2)
    local = run_nonlinear(mission, **kw)
    with local_cluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        on_dask = run_nonlinear(mission, scheduler=cluster.scheduler_address, **kw)
    assert dumps(local.to_dict()) == dumps(on_dask.to_dict())
    for k in local.per_sample:
        assert np.array_equal(local.per_sample[k], on_dask.per_sample[k], equal_nan=True), k


def test_nominal_tn_crossing_is_figure_9s(point_mass, design):
    """Point mass: the nominal release returns to the T-N plane one revolution later at the
    design's 2780.3 m (Figure 9), within the model's second-order terms."""
    out = simulate_nonlinear(point_mass, SEED, 0, 1, nominal=True)
    assert out["status"][0] == status.OK
    assert abs(out["tn_crossing"][0] - design.nearest_tn_crossing_m) < 5.0
    assert abs(out["tn_crossing"][0] - out["linear_tn_crossing"][0]) < 5.0


def test_a_failed_propagation_gives_nan_and_its_status_not_an_exception(point_mass, monkeypatch):
    """A sample the propagator cannot integrate (NaN states and a status) leaves the others
    untouched and gets NaN outcomes and that status; its events do not count."""
    import safesep.truth.releases as engine  # the one call of the propagator

    good = simulate_nonlinear(point_mass, SEED, 0, 3)
    real = engine.propagate

    def failing(nm, dv1, dv2, b, t, settings):
        states, st = real(nm, dv1, dv2, b, t, settings)
        for x in states:
            x[:, 1] = np.nan
        st[1] = status.INTEGRATION_FAILED
        return states, st

    monkeypatch.setattr(engine, "propagate", failing)
    out = simulate_nonlinear(point_mass, SEED, 0, 3)
    assert out["status"].tolist() == [status.OK, status.INTEGRATION_FAILED, status.OK]
    for k in ("ada_e2", "adlambda_e24", "min_rn_e2", "tn_crossing", "min_distance_3d", "min_rn_trajectory",
              "rn_min_m", "d3_min_m"):
        assert np.isnan(out[k][1]) and np.array_equal(out[k][[0, 2]], good[k][[0, 2]]), k
    flags = event_flag_dict(out, point_mass.linear.thresholds())
    assert not any(f[1] for f in flags.values())


def test_a_k1_design_has_no_tn_crossing_before_burn_2_and_no_failed_sample(mission):
    """k = 1: burn 2 half a revolution after the release, before the return to the T-N plane
    (Figure 9's crossing is one revolution after the release). The crossing is NaN, as in the
    linear engine, and no sample has failed (issue 36: ``optimize --json`` counted all 1000
    truth-model releases of a k = 1 design as failed)."""
    k1 = mission.replace(aim={"k": 1})
    res = run_nonlinear(k1, samples=3, seed=SEED)
    assert np.all(np.isnan(res.per_sample["tn_crossing"])) and np.all(np.isnan(res.per_sample["linear_tn_crossing"]))
    assert np.all(res.per_sample["status"] == status.OK) and res.to_dict()["failed"] == 0
    assert np.all(np.isfinite(res.per_sample["ada_e2"]))


def test_negative_deployed_ballistic_coefficient_is_flagged_not_raised():
    """examples/smallsat_following.toml: dB_nom = -0.0231 m^2/kg against B_carrier = 0.0293;
    dispersed by 20 %, B_deployed = B_carrier + dB < 0 for about 9 % of the samples. Those get
    NaN and status NEGATIVE_B; the others are propagated as usual."""
    from pathlib import Path
    from safesep.mission.files import load_mission
    mission = load_mission(Path(__file__).parent.parent / "examples" / "smallsat_following.toml")
    res = run_nonlinear(mission, samples=30, seed=SEED, forces="j2+drag")
    per = res.per_sample
    negative = per["delta_b"] + res.model.b_carrier_m2_kg < 0.0
    assert 0 < np.count_nonzero(negative) < 30
    assert np.all(per["status"][negative] == status.NEGATIVE_B)
    assert np.all(np.isnan(per["ada_e2"][negative])) and np.all(np.isfinite(per["ada_e2"][~negative]))
    assert np.all(per["status"][~negative] == status.OK)
