"""The truth-model engine (safesep.truth.fields) and the events along trajectories (safesep.physics.pathevents):
refined minima against a dense scan of the linear model's closed form, camera fractions against
a brute-force evaluation, the curvilinear rates against finite differences of a propagation,
the linear and truth fields within the fidelity budget, and the same bits whatever the
chunking, the workers or a Dask cluster."""

import json
from dataclasses import replace
import math

import numpy as np
import pytest

from safesep import status
from safesep.physics.curvilinear import curvilinear_state
from safesep.errors import InputError
from safesep.mission.files import default_mission
from safesep.engine.model import Model
from safesep.engine.montecarlo import run_montecarlo
from safesep.truth.nonlinear import NonlinearModel, executed_impulses, linear_epochs
from safesep.physics.pathevents import event_nodes, guard_after_release_s, trajectory_minimum, window_fractions
from safesep.dynamics.propagation import acceleration, propagate_release
from safesep.truth.fields import (NODES_PER_REV, PHYSICAL_FIELDS, CameraSetup, camera_setup, linear_epochs_s,
                                  linear_physical_fields, linear_trajectory)
from safesep.truth.engine import run_truth

SEED = 2015
one_millimetre = 1e-3
one_centimetre = 1e-2
one_micrometre_per_second = 1e-6


@pytest.fixture(scope="module")
def model():
    return Model.from_mission()


@pytest.fixture(scope="module")
def nm():
    return NonlinearModel.from_mission(default_mission(), forces="j2+drag")


def _linear_releases(model, start, stop):
    dv1, dv2, _, _, db = executed_impulses(model, SEED, start, stop, 0.055)
    x2, _ = linear_epochs(model, dv1, dv2, db)
    return dv1, x2, db


def _closed_form(model, dv1, x2, db, t):
    """The linear closed form at times t (T,) for ONE sample: positions (3, T)."""
    p, _ = linear_trajectory(model, dv1[:, :1], x2[:, :1], db[:1], t)
    return p[:, 0]


def test_refined_minima_match_a_dense_scan_of_the_closed_form(model):
    """The R-N and 3-D minima from release to E24 (the truth engine's nodes, 178 s apart, Hermite +
    Newton on the derivative) against a 1 s scan of the closed form refined on a 0.1 ms grid:
    within a millimetre (R-N) and a centimetre (3-D), and 0.1 s. The R-N minimum one revolution
    after the release (R and N vanish almost together, a few metres) is the hard case that 30 s
    node sampling put at 0 m."""
    dv1, x2, db = _linear_releases(model, 0, 3)
    t2, te = linear_epochs_s(model)
    t = event_nodes(t2, te, 2 * math.pi / model.n_rad_s, NODES_PER_REV)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    for comps, name in (((0, 2), "rn"), ((0, 1, 2), "3d")):
        d, tm = trajectory_minimum(t, p, v, 0.0, te, name, release_guard_s=guard_after_release_s(model.n_rad_s))
        for i in range(3):
            args = (dv1[:, i:i + 1], x2[:, i:i + 1], db[i:i + 1])
            grid = np.arange(1.0, te, 1.0)
            dist = np.sqrt(np.sum(_closed_form(model, *args, grid)[list(comps)] ** 2, axis=0))
            local = np.flatnonzero((dist[1:-1] < dist[:-2]) & (dist[1:-1] <= dist[2:])) + 1
            k = local[np.argmin(dist[local])]
            fine = np.arange(grid[k] - 1.0, grid[k] + 1.0, 1e-4)
            dfine = np.sqrt(np.sum(_closed_form(model, *args, fine)[list(comps)] ** 2, axis=0))
            j = int(np.argmin(dfine))
            assert abs(d[i] - dfine[j]) < (one_millimetre if name == "rn" else one_centimetre), (name, i, d[i], dfine[j])
            assert abs(tm[i] - fine[j]) < 0.1, (name, i, tm[i], fine[j])
            if name == "rn":
                assert 0.5 < d[i] < 10.0  # the few-metre R-N return one revolution after the release


def test_camera_fractions_match_a_brute_force_evaluation(model):
    """Fractions of E2..E24 outside narrowed half fields of view (2 deg, 3 deg: crossings every
    revolution), beyond 20 km, and either, against the closed form at 0.1 s midpoints (its own
    resolution: at most 0.05 s per crossing, 1.2e-5 of the window for the 21 crossings here)."""
    dv1, x2, db = _linear_releases(model, 0, 3)
    t2, te = linear_epochs_s(model)
    t = event_nodes(t2, te, 2 * math.pi / model.n_rad_s, NODES_PER_REV)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    fov_r, fov_n = math.radians(2.0), math.radians(3.0)
    frac = window_fractions(t, p, v, t2, te, fov_r, fov_n, 20e3)
    mid = t2 + 0.05 + np.arange(0.0, te - t2, 0.1)
    for i in range(3):
        r = _closed_form(model, dv1[:, i:i + 1], x2[:, i:i + 1], db[i:i + 1], mid)
        fov = (np.abs(np.arctan2(r[0], r[1])) > fov_r) | (np.abs(np.arctan2(r[2], r[1])) > fov_n)
        rng = np.sqrt(np.sum(r * r, axis=0)) > 20e3
        brute = [np.mean(fov), np.mean(rng), np.mean(fov | rng)]
        assert 0.05 < brute[0] < 0.95 and 0.05 < brute[1] < 0.95  # the test has crossings of both kinds
        np.testing.assert_allclose(frac[:, i], brute, rtol=0, atol=2e-5)  # found: 1.4e-6


def test_minimum_and_fractions_give_nan_for_a_sample_that_is_not_finite():
    t = np.linspace(0.0, 100.0, 5)
    p, v = np.ones((3, 2, 5)), np.zeros((3, 2, 5))
    p[1] = 5000.0
    p[0, 1, 2] = np.nan
    d, tm = trajectory_minimum(t, p, v, 0.0, 100.0, "3d")
    f = window_fractions(t, p, v, 0.0, 100.0, 0.1, 0.1, 1e4)
    assert np.isnan(d[1]) and np.isnan(tm[1]) and np.all(np.isnan(f[:, 1])) and np.isfinite(d[0])


def test_curvilinear_rates_are_the_derivatives_of_the_propagated_coordinates(nm):
    """The rates of curvilinear_state (with the carrier's acceleration from the propagator's
    right-hand side) against central differences (+-0.5 s) of the coordinates along a J2 + drag
    propagation: within 1 um/s (found 1e-7 m/s; without the acceleration's turn of the orbit
    plane the cross-track rate is 1.4 cm/s off)."""
    dv1, dv2, _, _, db = executed_impulses(nm.linear, SEED, 0, 2, 0.055)
    t_mid = np.array([1000.0, 20000.0, 60000.0])
    t = np.sort(np.concatenate([t_mid - 0.5, t_mid, t_mid + 0.5]))
    forces = nm.force_model(nm.b_carrier_m2_kg)
    res = propagate_release(np.asarray(nm.r0_m)[:, None], np.asarray(nm.v0_m_s)[:, None], dv1, np.full(2, 1e9),
                            -dv2, t, forces, b_deployed_m2_kg=db + nm.b_carrier_m2_kg)
    rc, vc, rd, vd = res
    p, v = curvilinear_state(rc, vc, acceleration(forces, rc, vc), rd, vd)
    fd = (p[..., 2::3] - p[..., 0::3]) / 1.0
    e_n = np.cross(rc, vc, axis=0)
    e_n /= np.linalg.norm(e_n, axis=0)
    rcn, rdn = np.linalg.norm(rc, axis=0), np.linalg.norm(rd, axis=0)  # the coordinates by their definition
    e_r = rc / rcn
    e_t = np.cross(e_n, e_r, axis=0)
    direct = np.stack([rdn - rcn, rcn * np.arctan2(np.sum(rd * e_t, axis=0), np.sum(rd * e_r, axis=0)),
                       rcn * np.arcsin(np.sum(rd * e_n, axis=0) / rdn)])
    np.testing.assert_allclose(p, direct, rtol=0, atol=1e-7)
    assert np.max(np.abs(v[..., 1::3] - fd)) < one_micrometre_per_second
    assert np.max(np.abs(v[..., 1::3])) > 0.1  # the rates are not trivially small


def test_fields_shapes_and_linear_fields_are_the_truth_runs_linear_fields(nm):
    lin = linear_physical_fields(samples=3, seed=SEED, p_m_s=nm.p_m_s)
    assert set(lin) == set(PHYSICAL_FIELDS)
    assert all(lin[k].shape == (3,) for k in PHYSICAL_FIELDS)
    assert lin["status"].dtype == np.uint8 and np.all(lin["status"] == status.OK)
    res = run_truth(samples=3, seed=SEED, model=nm)
    assert set(res.fields) == set(PHYSICAL_FIELDS) and all(res.fields[k].shape == (3,) for k in PHYSICAL_FIELDS)
    for k in PHYSICAL_FIELDS:
        assert np.array_equal(lin[k], res.linear_fields[k], equal_nan=True), k
    assert set(res.difference_bound) == set(PHYSICAL_FIELDS) - {"status"}
    assert res.timing["wall_s"] > 0.0 and res.tol == 1e-8
    given = run_truth(samples=3, seed=SEED, model=nm, linear_fields=lin)  # the caller's linear run, not redone
    assert given.linear_fields is lin and given.difference_bound == res.difference_bound
    summary = json.loads(json.dumps(res.to_dict()))
    assert summary["samples"] == 3 and summary["failed"] == 0 and summary["camera"]["range_m"] == 10000.0


#: nonlinear minus linear within the fidelity budget (README "Fidelity", 1000 releases, max |.|):
#: a da 0.42 m at E2, a dlambda 192 m at E24, a de 10.4 m and a di 4.6 m at E2; the trajectory
#: minima move with them (3-D: the along-track offset, R-N: the e/i vectors), the camera
#: fractions by the time the drift takes to carry a dlambda's 192 m (minutes of a day).
BUDGET = {"ada_e2_m": 0.5, "adlambda_e24_m": 200.0, "ade_e2_m": 11.0, "adi_e2_m": 5.0, "rn_min_m": 11.0,
          "d3_min_m": 25.0, "rn_min_t_s": 30.0, "d3_min_t_s": 30.0, "cam_fov_out_frac": 0.01,
          "cam_range_out_frac": 0.01, "cam_out_frac": 0.01}


def test_linear_and_truth_fields_agree_within_the_fidelity_budget(nm):
    res = run_truth(samples=4, seed=SEED, model=nm, camera_window_s=(0.0, 86400.0))  # the budget's window: E2 to E24
    assert np.all(res.fields["status"] == status.OK)
    for k, limit in BUDGET.items():
        diff = np.abs(res.fields[k] - res.linear_fields[k])
        assert np.max(diff) < limit, (k, diff)
        assert res.difference_bound[k]["max_abs"] == np.max(diff)
    assert np.max(np.abs(res.fields["ade_e2_m"] - res.linear_fields["ade_e2_m"])) > 1.0  # J2 is in the truth


def test_same_bits_whatever_the_chunking_the_workers_or_dask(nm, local_cluster):
    distributed = pytest.importorskip("distributed")
    base = run_truth(samples=4, seed=SEED, model=nm, chunk_size=4)
    runs = [run_truth(samples=4, seed=SEED, model=nm, chunk_size=1),
            run_truth(samples=4, seed=SEED, model=nm, chunk_size=3, workers=2)]
    with local_cluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        runs.append(run_truth(samples=4, seed=SEED, model=nm, chunk_size=2, scheduler=client))
    for other in runs:
        for k in PHYSICAL_FIELDS:
            assert np.array_equal(base.fields[k], other.fields[k], equal_nan=True), k
            assert np.array_equal(base.linear_fields[k], other.linear_fields[k], equal_nan=True), k


def test_camera_arguments_are_checked_up_front(mission):
    with pytest.raises(InputError, match=r"^camera_window_s = 5 s: must be an end after the start"):
        camera_setup(mission, (10.0, 5.0))
    with pytest.raises(InputError, match=r"^camera_range_m = -1 m: must be > 0"):
        camera_setup(mission, None, -1.0)
    cam = camera_setup(mission)  # the mission's one camera: [camera]'s window and range
    assert cam == CameraSetup((0.0, 3600.0), 10000.0, math.radians(6.8), math.radians(9.15), 1.0)
    following = mission.replace(constraints={"configuration": "following"})
    assert camera_setup(following).boresight == -1.0


def test_a_camera_looking_backwards_sees_a_following_satellite():
    """The same trajectory mirrored in T: out of view for a forward camera, in view backwards."""
    t = np.array([0.0, 50.0, 100.0])
    p, v = np.zeros((3, 1, 3)), np.zeros((3, 1, 3))
    p[1, 0], p[0, 0] = -6000.0, 100.0
    fwd = window_fractions(t, p, v, 0.0, 100.0, 0.1, 0.1, 1e4)
    back = window_fractions(t, p, v, 0.0, 100.0, 0.1, 0.1, 1e4, boresight=-1.0)
    assert fwd[0, 0] == 1.0 and back[0, 0] == 0.0 and back[1, 0] == 0.0


def test_a_sample_that_cannot_be_propagated_is_nan_with_its_status_not_an_exception(nm):
    """dB dispersed around -B_carrier: about half the deployed satellites get a negative B."""
    bad = replace(nm, linear=replace(nm.linear, delta_b_nom_m2_kg=-nm.b_carrier_m2_kg))
    res = run_truth(samples=8, seed=SEED, model=bad)
    neg = res.fields["status"] == status.NEGATIVE_B
    assert 0 < np.count_nonzero(neg) < 8
    for k in PHYSICAL_FIELDS[:-1]:
        assert np.all(np.isnan(res.fields[k][neg])) and np.all(np.isfinite(res.fields[k][~neg])), k


def test_sample_i_is_the_release_i_of_the_reports_monte_carlo(tmp_path):
    """The drift fields of linear_physical_fields are run_montecarlo's per-sample outputs for the
    same seed, sample by sample (so paired comparisons with the truth model are valid)."""
    path = tmp_path / "samples.npy"
    run_montecarlo(samples=64, seed=SEED, p_m_s=0.055, samples_path=path, workers=1)
    rows = np.load(path)
    lin = linear_physical_fields(samples=64, seed=SEED, p_m_s=0.055)
    for mc_name, name in (("ada_e2", "ada_e2_m"), ("adlambda_e24", "adlambda_e24_m"), ("ade_e2", "ade_e2_m"),
                          ("adi_e2", "adi_e2_m")):
        np.testing.assert_allclose(lin[name], rows[mc_name], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("t_from", [0.0, 250.0])  # the window opens at a node, between two
def test_a_minimum_at_the_windows_edge_is_the_edge_value(t_from):
    """Issue 36: two straight lines 28 m apart at the window's start and opening at 1 cm/s: the
    minimum is 28 m, at the start (the parabola fitted across the edge gave 0.0009 m, outside the
    window); closing at 1 cm/s to the window's end, the end's value. A window that opens at the
    release leaves out the start (distance 0 there)."""
    t = np.linspace(-1000.0, 2000.0, 31)
    p, v = np.zeros((3, 2, 31)), np.zeros((3, 2, 31))
    p[2, 0], v[2, 0] = 28.0 + 0.01 * (t - t_from), 0.01     # opening from the start
    p[2, 1], v[2, 1] = 28.0 - 0.01 * (t - 1000.0), -0.01   # closing to the end (1000 s)
    d, tm = trajectory_minimum(t, p, v, t_from, 1000.0, "3d")
    assert abs(d[0] - 28.0) < 1e-9 and tm[0] == t_from
    assert abs(d[1] - 28.0) < 1e-9 and tm[1] == 1000.0
    rn, trn = trajectory_minimum(t, p, v, t_from, 1000.0, "rn")
    np.testing.assert_allclose(rn, d, rtol=0, atol=1e-9) and np.testing.assert_array_equal(trn, tm)
    release = np.zeros((3, 1, 31)), np.zeros((3, 1, 31))
    release[0][1, 0], release[1][1, 0] = 1.5 * (t - t_from), 1.5      # 1.5 m/s from the release
    d, tm = trajectory_minimum(t, *release, t_from, 1000.0, "3d", release_guard_s=guard_after_release_s(1.1e-3))
    assert abs(d[0] - 1.5 * (1000.0 - t_from)) < 1e-6 and tm[0] == 1000.0


def test_the_windows_of_one_pass_are_the_windows_one_at_a_time(model):
    """Issue 31: :func:`safesep.physics.pathevents.window_events` forms each interval's cubics once
    for every window; each window's minima and times (and the camera fractions) are the very bits
    of :func:`trajectory_events` on that window alone: on the linear model's trajectories at the
    truth engine's nodes (the three windows of the physical fields, release guard and all), on
    windows that open and close between nodes, and on straight lines (ties everywhere: a constant
    R-N distance)."""
    from safesep.physics.pathevents import MinimumWindow, trajectory_events, window_events
    dv1, x2, db = _linear_releases(model, 0, 40)
    t2, te = linear_epochs_s(model)
    t = event_nodes(t2, te, 2 * math.pi / model.n_rad_s, NODES_PER_REV)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    g = guard_after_release_s(model.n_rad_s)
    line_t = np.linspace(0.0, 1000.0, 11)
    line_p, line_v = np.zeros((3, 2, 11)), np.zeros((3, 2, 11))
    line_p[0], line_p[1], line_v[1] = 5.0, 2.0 * (line_t - 420.0), 2.0   # 5 m radial, along-track 2 m/s
    cases = [(t, p, v, [MinimumWindow(0.0, te, g), MinimumWindow(t2, te, None, ("rn",)), MinimumWindow(0.0, t2, g)],
              (t2, t2 + 3600.0)),
             (t, p, v, [MinimumWindow(1234.5, te - 77.0), MinimumWindow(100.0, t2 + 50.0, g, ("3d",))], None),
             (line_t, line_p, line_v, [MinimumWindow(0.0, 1000.0), MinimumWindow(50.0, 950.0, 10.0)], (0.0, 500.0))]
    for tt, pp, vv, windows, cam in cases:
        mins, fracs = window_events(tt, pp, vv, windows, cam, 0.1, 0.05, 8000.0)
        for w, got in zip(windows, mins):
            alone = trajectory_events(tt, pp, vv, (w.t_from_s, w.t_to_s), cam, 0.1, 0.05, 8000.0,
                                      release_guard_s=w.release_guard_s)
            assert set(got) == {k for k in alone if {"rn": "rn", "d3": "3d"}.get(k.split("_")[0]) in w.components}
            for k in got:
                np.testing.assert_array_equal(got[k], alone[k])
            for k in fracs:
                np.testing.assert_array_equal(fracs[k], alone[k])


def test_first_below_and_the_nearest_tn_crossing_are_roots_on_the_trajectory(model):
    """On the linear model's trajectory at the truth engine's nodes (178 s apart): the first time
    after burn 2 the R-N distance falls below its minimum plus 5 m (a grazing approach: the
    hardest case for the time) against a 1 s scan of the closed form, which is above the limit
    until then and within the interpolation's 2 mm of it there; the nearest crossing of the T-N plane before
    burn 2 (Figure 9) against a 0.1 s scan of the closed form and the linear engine's own
    closed-form crossing of the same releases, within a millimetre."""
    from safesep.physics.pathcrossings import first_below, nearest_tn_crossing
    dv1, x2, db = _linear_releases(model, 0, 3)
    t2, te = linear_epochs_s(model)
    t = event_nodes(t2, te, 2 * math.pi / model.n_rad_s, NODES_PER_REV)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    rn_min, t_min = trajectory_minimum(t, p, v, t2, te, "rn")
    tb, pos = first_below(t, p, v, t2, te, rn_min + 5.0)
    tn, tc = nearest_tn_crossing(t, p, v, 0.0, t2, guard_after_release_s(model.n_rad_s))
    from safesep.engine.montecarlo import simulate
    engine_rows, _ = simulate(model, SEED, 0, 3, 0.055)  # the linear engine's closed-form crossing
    for i in range(3):
        args = (dv1[:, i:i + 1], x2[:, i:i + 1], db[i:i + 1])
        limit = rn_min[i] + 5.0
        assert t2 < tb[i] < t_min[i]
        before = np.append(np.arange(t2, tb[i] - 0.5, 1.0), tb[i] - 0.5)
        assert np.all(np.hypot(*_closed_form(model, *args, before)[[0, 2]]) > limit)  # no earlier crossing
        at = _closed_form(model, *args, np.array([tb[i]]))[:, 0]
        two_millimetres = 2e-3  # the Hermite interpolant between nodes 178 s apart (1.4 mm found)
        assert abs(np.hypot(at[0], at[2]) - limit) < two_millimetres
        assert abs(np.hypot(pos[0, i], pos[2, i]) - limit) < 1e-9 and abs(pos[1, i] - at[1]) < one_centimetre  # 26 km
        scan = np.arange(1.0, t2, 1e-1)
        rr = _closed_form(model, *args, scan)
        cross = np.flatnonzero(np.sign(rr[0, 1:]) != np.sign(rr[0, :-1]))
        w = rr[0, cross] / (rr[0, cross] - rr[0, cross + 1])  # linear between the scan's two points
        at = rr[:, cross] + w * (rr[:, cross + 1] - rr[:, cross])
        near = int(np.argmin(np.hypot(at[1], at[2])))
        assert abs(tn[i] - abs(at[1, near])) < one_millimetre and abs(tc[i] - scan[cross[near]]) < 0.1
        assert abs(tn[i] - engine_rows["tn_crossing"][i]) < one_millimetre


def test_a_studys_truth_runs_propagate_each_release_once_and_extend_exactly(nm, monkeypatch):
    """``TruthRuns`` (``Study.truth``): samples 0..4 read after 0..2 were propagated are one run's
    bits (only 3..4 are propagated); the budget's trajectory fields exist for the samples below
    ``budget_samples`` only, and asking for more propagates those again (and nothing else)."""
    import safesep.truth.engine as engine
    from safesep.truth.engine import BUDGET_TRAJECTORY, TruthRuns

    mission = default_mission()
    whole = engine.run_truth(mission, samples=5, seed=SEED, camera_window_s=(0.0, 3600.0), camera_range_m=1e4,
                             model=nm, workers=1, budget=2)  # one run, the reference
    propagated = []
    real = engine.truth_chunk

    def counted(nm_, seed, start, stop, *args, **kwargs):
        propagated.extend((i, kwargs.get("budget")) for i in range(start, stop))  # (sample, with the budget's)
        return real(nm_, seed, start, stop, *args, **kwargs)

    monkeypatch.setattr(engine, "truth_chunk", counted)
    runs = TruthRuns(mission, nm, SEED, (0.0, 3600.0), 1e4, budget_samples=2)
    first = runs.result(3, workers=1)
    assert sorted(propagated) == [(0, True), (1, True), (2, False)]
    assert np.all(np.isfinite(first.rows["min_distance_3d"][:2])) and np.isnan(first.rows["min_distance_3d"][2])
    both = runs.result(5, workers=1)
    assert sorted(propagated[3:]) == [(3, False), (4, False)]
    for k in whole.rows:
        assert np.array_equal(both.rows[k], whole.rows[k], equal_nan=True), k
    for k in PHYSICAL_FIELDS:
        assert np.array_equal(both.linear_fields[k], whole.linear_fields[k], equal_nan=True), k
    assert runs.result(4, workers=1).samples == 4 and len(propagated) == 5  # read, not propagated
    more = runs.result(4, budget=4, workers=1)  # the budget's fields of samples 2..3: propagated again
    assert sorted(propagated[5:]) == [(2, True), (3, True)]
    assert all(np.all(np.isfinite(more.rows[k][:4])) for k in ("min_distance_3d", "min_rn_trajectory_from_release"))
    for k in set(more.rows) - set(BUDGET_TRAJECTORY):
        assert np.array_equal(more.rows[k], whole.rows[k][..., :4], equal_nan=True), k
