"""The R-N separation of a campaign's pairs under the dispersions (issue 34,
:mod:`safesep.campaign.rnseparation`): the closed form of the minimum R-N distance of parallel
relative e/i vectors and its standard deviation against the Monte Carlo's Eq. (26) per sample, and
the designed 120-satellite sequence whose every pair that comes near nominally is apart in R-N at
the required level, with the slow separation-ring satellites' close-approach probability per pair
within ``[campaign] design_max_probability`` in the Monte Carlo (the old design's worst pair,
micro-001 - micro-002, had 14.7 %)."""

from pathlib import Path

import numpy as np
import pytest

from safesep.campaign.montecarlo import draw_inputs, run_campaign_mc
from safesep.campaign.pairs import body_events, roe_at
from safesep.campaign.plan import campaign_from_dict, load_campaign
from safesep.campaign.rnseparation import pair_rn_separation, parallel_rn_sigma, rn_sigma
from safesep.campaign.judgement import judge
from safesep.physics.safety import min_rn_distance

RIDESHARE = Path(__file__).resolve().parents[1] / "examples" / "campaigns" / "rideshare_120.toml"
SAMPLES = 20000
SEED = 11
#: Standard errors of a Monte Carlo mean and standard deviation allowed (4 sigma) and the
#: first-order model's own error (the perpendicular error enters at second order): a tenth of sigma.
four_standard_errors = 4.0
second_order_fraction = 0.1


#: The second satellite's direction: the first's (relative e/i vectors anti-parallel), and two
#: that turn them (to 148 and 109 deg: Eq. 26 at 79 % and 26 % of min(de, di)).
PARALLEL = (0.0, -0.3, 0.953939)
TURNED = {"parallel": PARALLEL, "148 deg": (0.0, -0.12, 0.992774), "109 deg": (0.0, -0.85, 0.526783)}


def two_parallel(min_distance_m=100.0, direction=PARALLEL, first=None):
    """Two satellites at 0.66 and 0.5 m/s, 900 s apart, with the example's dispersions: B ejected
    along ``direction``, A along ``first`` (default the same: dv_N / dv_T equal, relative e/i
    vectors anti-parallel)."""
    return campaign_from_dict({"deployed": [
        {"name": "A", "direction_rtn": list(direction if first is None else first), "dv_m_s": 0.66},
        {"name": "B", "direction_rtn": list(direction), "dv_m_s": 0.5, "release_time_s": 900.0}],
        "errors": {"sigma_f1": 0.02, "attitude_sigma_arcsec": 1800.0},
        "campaign": {"min_distance_m": min_distance_m}})


def mc_rn(c):
    """Per sample the Eq. (26) R-N distance [m] of pair (A, B) at the window's end."""
    inputs = draw_inputs(c, SEED, 0, SAMPLES)
    hist = body_events(c.plan, inputs)
    u = c.plan.u_of_t(c.plan.window_end_t_s)
    return min_rn_distance(roe_at(hist, inputs, 2, u) - roe_at(hist, inputs, 1, u))


def test_parallel_sigma_is_the_projection_of_the_smaller_vector():
    v = np.array([0.0, 300.0, 0.0, -600.0])  # a de along y (the smaller), a di anti-parallel
    cov = np.array([[4.0, 1.0, 0, 0], [1.0, 9.0, 0, 0], [0, 0, 16.0, 0], [0, 0, 0, 25.0]])
    assert float(parallel_rn_sigma(v, cov)) == pytest.approx(3.0, rel=1e-12)
    v2 = np.array([0.0, 900.0, 0.0, -600.0])  # now a di is the smaller
    assert float(parallel_rn_sigma(v2, cov)) == pytest.approx(5.0, rel=1e-12)


def test_the_general_sigma_is_the_parallel_closed_form_for_parallel_vectors():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(2, 50))
    u /= np.hypot(u[0], u[1])
    de, di = rng.uniform(50, 900, 50), rng.uniform(50, 900, 50) * rng.choice([-1.0, 1.0], 50)
    v = np.stack([de * u[0], de * u[1], di * u[0], di * u[1]])
    a = rng.normal(size=(4, 4, 50)) * 5.0
    cov = np.einsum("ikp,jkp->ijp", a, a)
    keep = np.abs(de - np.abs(di)) > 10.0  # away from de = di, where min(de, di) has a kink
    assert np.allclose(rn_sigma(v, cov)[keep], parallel_rn_sigma(v, cov)[keep], rtol=1e-5)


@pytest.mark.parametrize("which", list(TURNED))
def test_rn_distance_in_closed_form_is_the_monte_carlos(which):
    c = two_parallel(direction=TURNED[which], first=PARALLEL)
    r = pair_rn_separation(c, [(1, 2)])
    if which == "parallel":  # anti-parallel: Eq. (26) is min(de, di)
        assert abs(abs(float(r["angle_deg"][0])) - 180.0) < 1e-9
        assert float(r["rn_m"][0]) == pytest.approx(min(float(r["de_m"][0]), float(r["di_m"][0])), rel=1e-12)
    else:
        assert 100.0 < abs(float(r["angle_deg"][0])) < 150.0
        assert float(r["rn_m"][0]) < 0.95 * min(float(r["de_m"][0]), float(r["di_m"][0]))
    d = mc_rn(c)
    mu, sigma = float(r["rn_m"][0]), float(r["sigma_m"][0])
    assert sigma > 5.0  # the dispersions move it by metres: a test that can fail
    assert abs(d.mean() - mu) < four_standard_errors * sigma / np.sqrt(SAMPLES) + second_order_fraction * sigma
    assert abs(d.std() - sigma) < four_standard_errors * sigma / np.sqrt(2 * SAMPLES) + second_order_fraction * sigma


def test_rn_probability_below_the_minimum_is_the_monte_carlos():
    """min_distance_m two sigma below the mean R-N distance: Phi(-2) = 2.3 % of the samples below it."""
    base = pair_rn_separation(two_parallel(), [(1, 2)])
    limit = float(base["rn_m"][0] - 2.0 * base["sigma_m"][0])
    c = two_parallel(min_distance_m=limit)
    r = pair_rn_separation(c, [(1, 2)])
    assert float(r["level"][0]) == pytest.approx(2.0, rel=1e-9)
    p = float(np.mean(mc_rn(c) < limit))
    se = np.sqrt(p * (1 - p) / SAMPLES)
    assert abs(p - float(r["p_below"][0])) < four_standard_errors * se + 0.005


@pytest.fixture(scope="module")
def designed():
    return load_campaign(RIDESHARE)


def test_every_near_pair_of_the_design_is_apart_in_rn_at_the_required_level(designed):
    rn = judge(designed)["rn_separation"]
    assert rn["pairs_near"] > 100  # 173 pairs come within 500 m nominally
    assert rn["pairs_below_level"] == 0 and rn["smallest_level"] >= rn["required_level"]


def ring_file(dst):
    """rideshare_120.toml with its six separation-ring microsatellites only (header, dispensers and
    settings unchanged): a pair's events depend on its two bodies alone (no stage burn here)."""
    head, *entries = RIDESHARE.read_text(encoding="utf-8").split("\n[[deployed]]\n")
    ring = [e for e in entries if e.startswith('name = "micro')]
    assert len(ring) == 6
    dst.write_text(head + "".join("\n[[deployed]]\n" + e for e in ring), encoding="utf-8")
    return dst


def test_ring_satellites_close_approach_probability_per_pair_within_the_limit(designed, tmp_path):
    """The six separation-ring microsatellites (the slowest springs, 0.3-1.0 m/s) and the stage: in
    the old design 14.7 % of the samples brought micro-001 and micro-002 within 100 m (the
    ejections' cross-track signs of one side only, e/i vectors of the two sides perpendicular), and
    2.7 % micro-002 and micro-004 (relative e vector 90 m)."""
    ring = load_campaign(ring_file(tmp_path / "ring.toml"))
    r = run_campaign_mc(ring, samples=4000, seed=SEED)
    limit = designed.settings.design_max_probability
    counts = {tuple(q["pair"]): q["probabilities"]["close_approach"].count for q in r.pairs}
    assert len(counts) == 21 and max(counts.values()) <= limit * 4000, counts


@pytest.mark.parametrize("f", [rn_sigma, parallel_rn_sigma])
def test_rn_sigmas_broadcast_over_any_sample_shape(f):
    """Components first, (4, ...) and (4, 4, ...): a 2-D batch is the single states' results."""
    rng = np.random.default_rng(8)
    v = rng.uniform(-600.0, 600.0, (4, 2, 3))
    a = rng.normal(size=(4, 4, 2, 3))
    cov = np.einsum("ik...,jk...->ij...", a, a)
    batch = f(v, cov)
    assert batch.shape == (2, 3)
    single = np.array([[float(f(v[:, p, q], cov[:, :, p, q])) for q in range(3)] for p in range(2)])
    assert np.allclose(batch, single, rtol=1e-12, atol=0.0)
