"""The engine's structure: one layout of the outcomes, the compiled kernel against its numpy
transcription sample by sample (drag scales from 0 to several metres, the following
configuration, degenerate geometry), the propagation hook, and statistics bit-identical
across chunk sizes, workers, threads and Dask."""

import inspect
import json

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from safesep import cli
from safesep.engine import kernel, reference
from safesep.physics.crossing import crossing, crossing_numpy, crossing_scan
from safesep.mission.files import default_mission
from safesep.engine.model import Model
from safesep.engine.outcomes import (ENGINE_FIELDS, EVENTS, LayoutError, SAMPLE_FIELDS, Thresholds, check_layout,
                              event_flags)
from safesep.engine.rng import Dispersions, draw_dispersions
from safesep.dynamics.transitions import EpochMaps, keplerian_epoch_maps

one_millimetre = 1e-3
one_micrometre = 1e-6
N_RAD_S = 1.103173e-3  # SPEC: mean motion at 515 km


def test_the_kernel_writes_the_layout_of_outcomes():
    assert tuple(inspect.signature(kernel._py_row).parameters) == ENGINE_FIELDS
    assert ENGINE_FIELDS[:len(SAMPLE_FIELDS)] == SAMPLE_FIELDS
    with pytest.raises(LayoutError, match=r"kernel: fields \('a', 'b'\) do not match \('b', 'a'\)"):
        check_layout(("a", "b"), ("b", "a"), "kernel")


def test_the_kernel_cache_is_dropped_when_a_compiled_module_changes(tmp_path):
    dep = tmp_path / "dep.py"
    dep.write_text("x = 1\n")
    cached = [tmp_path / "kernel.mc_kernel-45.py311.nbi", tmp_path / "kernel.mc_kernel-45.py311.1.nbc"]
    other = tmp_path / "crossing.crossing-1.py311.nbi"
    for f in cached + [other]:
        f.write_bytes(b"machine code")
    assert kernel.refresh_cache(tmp_path, [dep])  # no stamp yet: dropped
    assert not any(f.exists() for f in cached) and other.exists()
    cached[0].write_bytes(b"machine code")
    assert not kernel.refresh_cache(tmp_path, [dep]) and cached[0].exists()  # unchanged: kept
    dep.write_text("x = 2\n")
    assert kernel.refresh_cache(tmp_path, [dep]) and not cached[0].exists()  # changed: dropped


def test_each_event_is_the_one_its_name_says():
    th = Thresholds(want=1.0, adlambda_min_m=5000.0, evaporation_m=50000.0, ade_max_m=596.0, adi_max_m=805.0,
                    min_rn_m=150.0)
    calm = dict(ada_e2=-1.0, adlambda_e24=8000.0, ade_e2=590.0, adi_e2=400.0, min_rn_e2=300.0, tn_crossing=2000.0)
    triggers = {"approach_e2": {"ada_e2": 1.0}, "evaporation_e24": {"adlambda_e24": 60000.0},
                "radar_lost_e24": {"adlambda_e24": 4000.0}, "overtaken_e24": {"adlambda_e24": -1.0},
                "visibility_e2": {"adi_e2": 900.0}, "rn_distance_below_min_e2": {"min_rn_e2": 100.0},
                "tn_crossing_below_min": {"tn_crossing": 100.0}}
    assert list(triggers) == list(EVENTS)
    for name, change in triggers.items():
        rows = {k: np.array([v]) for k, v in {**calm, **change}.items()}
        fired = [e for e, f in zip(EVENTS, event_flags(rows, th)) if f[0]]
        expected = {name} | ({"radar_lost_e24"} if name == "overtaken_e24" else set())
        assert set(fired) == expected, name


def _releases(count, seed, c_max_m):
    """Dispersions of ``count`` releases far more varied than the paper's, with a drag scale
    c = drag_m_per_delta_b * dB uniform in [0, c_max_m] (the model's c is ~0.02 m)."""
    rng = np.random.default_rng(seed)
    model = Model.from_mission()
    wide = np.arange(count) % 2 == 0  # half with attitude errors of 0.3 rad, half near the paper's
    disp = Dispersions(rng.uniform(0.01, 1.8, count), rng.uniform(0.5, 1.5, count),
                       rng.normal(0.0, 1.0, (3, count)) * np.where(wide, 0.3, 3e-3),
                       rng.normal(0.0, 0.05, (3, count)),
                       rng.uniform(0.0, c_max_m, count) / model.drag_m_per_delta_b)
    return model, disp


@pytest.mark.parametrize("c_max_m", [0.0, 2.0, 6.0])
def test_kernel_equals_numpy_sample_by_sample_with_strong_drag(c_max_m):
    # The issue: the former numpy crossing (no scan fallback, a 0.3 rad root cut) was off by
    # 20.9 m with 17 NaN mismatches on 20 000 releases with drag scales of 0-2 m.
    model, disp = _releases(20_000, 8, c_max_m)
    fast = kernel.simulate_rows(model, disp, 0.055)
    ref = reference.simulate_rows(model, disp, 0.055)
    for k, f in enumerate(ENGINE_FIELDS):
        np.testing.assert_allclose(fast[k], ref[k], rtol=1e-12, atol=one_micrometre, equal_nan=True, err_msg=f)
    tn = fast[ENGINE_FIELDS.index("tn_crossing")]
    assert np.count_nonzero(~np.isnan(tn)) > 10_000
    assert (np.count_nonzero(np.isnan(tn)) > 0) == (c_max_m > 0)  # drag can lift returns off the plane
    # Against a brute-force scan of r_R for sign changes.
    n = model.n_rad_s
    r1 = disp.f1 * (model.dv1_rtn_m_s[0] + disp.eps1_rad[2] * model.dv1_rtn_m_s[1] - disp.eps1_rad[1] * model.dv1_rtn_m_s[2])
    t1 = disp.f1 * (model.dv1_rtn_m_s[1] - disp.eps1_rad[2] * model.dv1_rtn_m_s[0] + disp.eps1_rad[0] * model.dv1_rtn_m_s[2])
    n1 = disp.f1 * (model.dv1_rtn_m_s[2] + disp.eps1_rad[1] * model.dv1_rtn_m_s[0] - disp.eps1_rad[0] * model.dv1_rtn_m_s[1])
    c = model.drag_m_per_delta_b * disp.delta_b_m2_kg
    span = model.u2_rad - model.u1_rad
    scan = np.array([crossing_scan(r1[i] / n, 2 * t1[i] / n, c[i], n1[i] / n, span) for i in range(r1.size)])
    assert np.array_equal(np.isnan(scan), np.isnan(tn))
    np.testing.assert_allclose(tn, scan, atol=one_millimetre, equal_nan=True)


def test_numpy_crossing_is_a_transcription_of_the_compiled_one():
    rng = np.random.default_rng(11)
    count = 20_000
    b, da, nn = rng.normal(0, 1500, count), rng.normal(-300, 200, count), rng.normal(0, 400, count)
    c = rng.uniform(0.0, 4.0, count)
    for span in (np.pi, 3 * np.pi, 5 * np.pi):
        got = crossing_numpy(b, da, c, nn, span)
        want = np.array([crossing(b[i], da[i], c[i], nn[i], span) for i in range(count)])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=one_micrometre, equal_nan=True)
        assert np.array_equal(np.isnan(got), np.isnan(want))


def test_degenerate_geometry_gives_nan_in_both_engines_and_no_error():
    # No release and no second impulse: no relative e or i (Eq. 26 undefined) and no
    # crossing; under np.seterr(all="raise") neither engine may raise.
    base = Model.from_mission()
    from dataclasses import replace
    model = replace(base, dv1_rtn_m_s=(0.0, 0.0, 0.0), dv2_rtn_m_s=(0.0, 0.0, 0.0))
    disp = draw_dispersions(model, 3, 0, 500)
    fast = kernel.simulate_rows(model, disp, 0.0)
    ref = reference.simulate_rows(model, disp, 0.0)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=one_micrometre, equal_nan=True)
    for f in ("min_rn_e2", "tn_crossing"):
        assert np.all(np.isnan(fast[ENGINE_FIELDS.index(f)])), f


def test_following_configuration_in_both_engines():
    mission = default_mission().replace(constraints={"configuration": "following"}, aim={"k": 3})
    model = Model.from_mission(mission)
    assert model.want == -1.0
    disp = draw_dispersions(model, 5, 100, 20_100)
    fast = kernel.simulate_rows(model, disp, 0.04)
    ref = reference.simulate_rows(model, disp, 0.04)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=one_micrometre, equal_nan=True)


def test_draw_dispersions_gives_the_releases_the_engine_used():
    from safesep.engine.montecarlo import run_chunk

    model = Model.from_mission()
    _, rows = run_chunk(model, 4, 65_000, 66_000, 0.055, keep_samples=True)
    d = draw_dispersions(model, 4, 65_000, 66_000)
    assert np.array_equal(rows["f1"], d.f1) and np.array_equal(rows["delta_b"], d.delta_b_m2_kg)


def test_a_plugged_propagation_is_used_by_both_engines_and_the_sweep_stays_exact():
    from dataclasses import replace
    from safesep.engine.montecarlo import run_montecarlo, SWEEP_EVENTS

    base = Model.from_mission()
    kep = keplerian_epoch_maps(base.n_rad_s, base.u1_rad, base.u2_rad, base.ue_rad, base.drag_m_per_delta_b)
    rng = np.random.default_rng(2)
    # A stand-in for a J2 STM: the Keplerian maps perturbed by a few per mille.
    other = EpochMaps(*(m * (1.0 + 3e-3 * rng.standard_normal(np.shape(m))) for m in kep))
    model = replace(base, epoch_maps=other)
    disp = draw_dispersions(model, 6, 0, 5000)
    fast, ref = kernel.simulate_rows(model, disp, 0.05), reference.simulate_rows(model, disp, 0.05)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=one_micrometre, equal_nan=True)
    default = kernel.simulate_rows(base, disp, 0.05)
    assert not np.allclose(default[3], fast[3])
    grid = np.array([0.0, 0.03, 0.055, 0.09])
    swept = run_montecarlo(samples=30_000, seed=3, p_grid=grid, model=model).sweep
    for j, p in enumerate(grid):
        single = run_montecarlo(samples=30_000, seed=3, p_m_s=p, model=model)
        for ev in SWEEP_EVENTS:
            assert swept.counts[ev][j] == single.probabilities[ev].count, (ev, p)


def _short_rows(model, disp, p_m_s):
    return reference.simulate_rows(model, disp, p_m_s)[:-1]


def test_a_plugged_engine_is_run_and_its_layout_checked():
    from safesep.engine.montecarlo import run_montecarlo

    same = run_montecarlo(samples=5000, seed=2, engine=reference.simulate_rows)
    assert same.to_dict() == run_montecarlo(samples=5000, seed=2, engine="numpy").to_dict()
    with pytest.raises(LayoutError, match=r"rows of shape \(16, 5000\), not \(17, 5000\)"):
        run_montecarlo(samples=5000, seed=2, engine=_short_rows)


def _json(capsys, *args):
    assert cli.main(["montecarlo", "--samples", "150001", "--seed", "7", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_statistics_bit_identical_across_chunks_workers_threads_and_dask(capsys, local_cluster):
    ref = _json(capsys)
    assert ref["summaries_m"]["ada_e2"]["count"] == 150_001
    for args in (["--chunk-size", "1024"], ["--chunk-size", "77777"], ["--chunk-size", "65536", "--workers", "2"]):
        assert _json(capsys, *args) == ref, args
    from safesep.engine.montecarlo import run_montecarlo
    threads = run_montecarlo(samples=150_001, seed=7, workers=2, executor="threads", chunk_size=77777)
    assert json.loads(json.dumps(threads.to_dict())) == ref
    with local_cluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        assert _json(capsys, "--chunk-size", "77777", "--scheduler", cluster.scheduler_address) == ref


def test_block_moments_equal_numpy_over_the_per_sample_file(tmp_path):
    # Independent cross-check of the merged moments: numpy's mean and (population) std over
    # every sample of the per-sample file; the near-zero-a-da quantity over its band only.
    from safesep.engine.montecarlo import run_montecarlo

    path = tmp_path / "s.npy"
    r = run_montecarlo(samples=50_001, seed=12, chunk_size=7777, samples_path=path)
    rows = np.load(path)
    twelve_digits = 1e-12
    for q, fld in (("ada_e2", "ada_e2"), ("adlambda_e24", "adlambda_e24"), ("tn_crossing", "tn_crossing")):
        x = rows[fld][np.isfinite(rows[fld])]
        s = r.summaries[q]
        assert s["count"] == x.size and s["min"] == x.min() and s["max"] == x.max()
        assert s["mean"] == pytest.approx(np.mean(x), rel=twelve_digits)
        assert s["std"] == pytest.approx(np.std(x), rel=twelve_digits)
    near = rows["min_rn_e2"][np.abs(rows["ada_e2"]) <= 10.0]
    assert r.summaries["min_rn_e2_near_zero_ada"]["count"] == near.size


@settings(max_examples=15, deadline=None)
@given(samples=st.integers(1, 9000), chunk=st.integers(1024, 9000))
def test_any_chunking_gives_the_same_bits(samples, chunk):
    from safesep.engine.montecarlo import run_montecarlo

    one = run_montecarlo(samples=samples, seed=5, chunk_size=16384, p_grid=[0.0, 0.05, 0.1])
    other = run_montecarlo(samples=samples, seed=5, chunk_size=chunk, p_grid=[0.0, 0.05, 0.1])
    assert json.dumps(other.to_dict()) == json.dumps(one.to_dict())
