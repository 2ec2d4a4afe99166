"""Binomial intervals and the paired test against closed forms and textbook values."""

import math

import pytest
from scipy import stats as sps

from safesep.engine.stats import Probability, clopper_pearson_interval, mcnemar_exact, wilson_interval

#: Agreement of two evaluations of the same closed form in double precision.
float_rounding = 1e-12
Z95 = sps.norm.ppf(0.975)


def wilson_closed_form(k, n, z=Z95):
    """E. B. Wilson, J. Am. Stat. Assoc. 22 (1927) 209: the score interval, written out."""
    phat = k / n
    centre = (phat + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(phat * (1 - phat) / n + z * z / (4 * n * n))
    return [centre - half, centre + half]


@pytest.mark.parametrize("k, n", [(0, 100000), (1, 100000), (32, 100000), (3081, 100000), (50, 100), (100, 100)])
def test_wilson_is_the_score_interval(k, n):
    lo, hi = wilson_interval(k, n)
    want = wilson_closed_form(k, n)
    assert lo == pytest.approx(max(0.0, want[0]), abs=float_rounding)
    assert hi == pytest.approx(min(1.0, want[1]), abs=float_rounding)


@pytest.mark.parametrize("k, n", [(0, 100000), (1, 100000), (32, 100000), (3081, 100000), (41624, 100000),
                                  (50, 100), (100, 100), (3, 7)])
@pytest.mark.parametrize("level", [0.95, 0.99])
def test_wilson_agrees_with_scipy(k, n, level):
    """safesep's closed form against scipy.stats.binomtest's Wilson interval (independent code)."""
    ci = sps.binomtest(k, n).proportion_ci(confidence_level=level, method="wilson")
    assert wilson_interval(k, n, level) == pytest.approx([ci.low, ci.high], abs=float_rounding)


@pytest.mark.parametrize("k, n", [(0, 100000), (1, 100000), (32, 100000), (50, 100), (100, 100)])
def test_clopper_pearson_is_the_beta_quantile_interval(k, n):
    """Clopper and Pearson, Biometrika 26 (1934) 404: beta quantiles of k and n - k + 1."""
    lo, hi = clopper_pearson_interval(k, n)
    assert lo == (0.0 if k == 0 else pytest.approx(sps.beta.ppf(0.025, k, n - k + 1), rel=1e-9))
    assert hi == (1.0 if k == n else pytest.approx(sps.beta.ppf(0.975, k + 1, n - k), rel=1e-9))


def test_the_rule_of_three_at_zero_events():
    """At k = 0 the exact upper bound is 1 - 0.025^(1/n), about 3.69 / n; Wilson's is
    z^2 / (n + z^2), about 3.84 / n: Wilson is NOT inside the exact interval there."""
    n = 100000
    cp_hi = clopper_pearson_interval(0, n)[1]
    w_hi = wilson_interval(0, n)[1]
    assert cp_hi == pytest.approx(1 - 0.025 ** (1 / n), rel=1e-9)
    assert w_hi == pytest.approx(Z95 ** 2 / (n + Z95 ** 2), rel=1e-9)
    assert w_hi > cp_hi


def test_counts_outside_zero_to_n_give_nan_not_an_exception():
    """A count above the sample count (a sum of two events, say) has no binomial interval."""
    assert all(math.isnan(x) for x in wilson_interval(7, 5))
    assert all(math.isnan(x) for x in clopper_pearson_interval(1, 0))
    assert math.isnan(Probability.from_counts(0, 0).estimate)


def test_mcnemar_is_the_binomial_test_of_the_discordant_samples():
    # 18 discordant samples all one way: two-sided p = 2 * 0.5^18.
    assert mcnemar_exact(18, 0) == pytest.approx(2 * 0.5 ** 18, rel=1e-12)
    assert mcnemar_exact(0, 18) == mcnemar_exact(18, 0)
    # Agresti, Categorical Data Analysis: 5 against 1 gives p = 14 / 64.
    assert mcnemar_exact(5, 1) == pytest.approx(14 / 64, rel=1e-12)
    assert mcnemar_exact(0, 0) == 1.0


def test_grid_any_counts_from_the_samples_slopes():
    """Samples whose outcomes are affine in p: one evaluation with its slopes gives every p;
    counts that do not agree with the exact sweep give None (no interval claimed)."""
    import numpy as np

    from safesep.mission.design import design_separation
    from safesep.studies.acceptance.evidence import grid_any_counts
    from safesep.mission.files import default_mission
    from safesep.engine.model import Model

    m = default_mission().replace(constraints={"evaporation_m": 100.0})
    th = Model.from_mission(m, design_separation(m)).thresholds()
    rng = np.random.default_rng(1)
    alpha_a, beta_a = rng.normal(0, 10, 500), rng.normal(-100, 20, 500)  # a da(p) = alpha + beta p
    alpha_l, beta_l = rng.normal(90, 10, 500), rng.normal(200, 50, 500)  # a dlambda(p)
    p = 0.05
    rows = np.empty(500, dtype=[("ada_e2", float), ("adlambda_e24", float), ("slope_ada_e2", float),
                                ("slope_adlambda_e24", float)])
    rows["ada_e2"], rows["adlambda_e24"] = alpha_a + beta_a * p, alpha_l + beta_l * p
    rows["slope_ada_e2"], rows["slope_adlambda_e24"] = beta_a, beta_l

    class Run:
        p_m_s = p

    grid = np.linspace(0.0, 0.2, 21)
    app = np.array([(alpha_a + beta_a * g > 0).sum() for g in grid])
    eva = np.array([(alpha_l + beta_l * g > 100.0).sum() for g in grid])
    either = np.array([((alpha_a + beta_a * g > 0) | (alpha_l + beta_l * g > 100.0)).sum() for g in grid])
    got = grid_any_counts(rows, Run(), th, grid, {"approach_e2": app, "evaporation_e24": eva})
    assert got is not None and got["any"].tolist() == either.tolist()
    wrong = {"approach_e2": app + 1, "evaporation_e24": eva}
    assert grid_any_counts(rows, Run(), th, grid, wrong) is None
