"""Statistics merged from chunks: binomial probabilities with confidence intervals, and
mergeable summaries (count, mean, standard deviation, extremes) of continuous outcomes, so
that memory stays bounded for any sample count.

>>> p = Probability.from_counts(36, 1000)
>>> p.estimate, [round(x, 4) for x in p.ci95]
(0.036, [0.0261, 0.0494])
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from statistics import NormalDist

import numpy as np

__all__ = ["Probability", "wilson_interval", "clopper_pearson_interval", "mcnemar_exact", "Summary", "PERCENTILES"]


def _interval(count, samples, level, method):
    from scipy import stats as _sps  # here, not at import: scipy.stats alone takes ~0.5 s to import

    count, samples = int(count), int(samples)
    if samples <= 0 or not 0 <= count <= samples:
        return [float("nan"), float("nan")]
    with np.errstate(under="ignore"):  # scipy's p-value of a far tail underflows to 0: harmless
        ci = _sps.binomtest(count, samples).proportion_ci(confidence_level=level, method=method)
    return [float(ci.low), float(ci.high)]


def wilson_interval(count, samples, level=0.95):
    """Wilson score interval [lo, hi] of a binomial proportion (default 95 %; E. B. Wilson,
    J. Am. Stat. Assoc. 22 (1927) 209), clipped to [0, 1]; NaN where ``count`` is not in
    [0, samples]. The closed form, with z from :class:`statistics.NormalDist`, so that a Monte
    Carlo run does not import scipy.stats; tests/test_stats.py checks it against
    ``scipy.stats.binomtest(...).proportion_ci(method="wilson")``.

    >>> [round(x, 5) for x in wilson_interval(0, 100000)]
    [0.0, 4e-05]
    """
    count, samples = int(count), int(samples)
    if samples <= 0 or not 0 <= count <= samples:
        return [float("nan"), float("nan")]
    z = NormalDist().inv_cdf(0.5 + 0.5 * level)
    phat = count / samples
    zz_n = z * z / samples
    centre = (phat + 0.5 * zz_n) / (1.0 + zz_n)
    half = z / (1.0 + zz_n) * math.sqrt(phat * (1.0 - phat) / samples + zz_n / (4.0 * samples))
    return [max(0.0, centre - half), min(1.0, centre + half)]


def clopper_pearson_interval(count, samples, level=0.95):
    """Exact (Clopper-Pearson) interval [lo, hi] of a binomial proportion, by
    ``scipy.stats.binomtest(...).proportion_ci(method="exact")``.

    >>> [round(x, 6) for x in clopper_pearson_interval(0, 100000)]
    [0.0, 3.7e-05]
    """
    return _interval(count, samples, level, "exact")


def mcnemar_exact(only_a, only_b):
    """Exact McNemar test of two paired proportions on the same samples: the two-sided
    binomial test of the discordant counts (``only_a`` samples with the event under A but not
    B, ``only_b`` the reverse) against 1/2. Returns the p-value (1 without discordant samples).

    >>> round(mcnemar_exact(18, 0), 6), mcnemar_exact(3, 3), mcnemar_exact(0, 0)
    (8e-06, 1.0, 1.0)
    """
    from scipy import stats as _sps

    only_a, only_b = int(only_a), int(only_b)
    if only_a + only_b == 0:
        return 1.0
    with np.errstate(under="ignore"):  # a far tail underflows to 0: harmless
        return float(_sps.binomtest(only_a, only_a + only_b, 0.5).pvalue)


@dataclass(frozen=True)
class Probability:
    """A probability estimated as count / samples, with its 95 % Wilson interval."""

    count: int
    samples: int
    estimate: float
    ci95: list

    @classmethod
    def from_counts(cls, count, samples):
        count, samples = int(count), int(samples)
        return cls(count, samples, count / samples if samples else float("nan"),
                   wilson_interval(count, samples))

    def to_dict(self):
        return {"estimate": self.estimate, "count": self.count, "samples": self.samples,
                "ci95": list(self.ci95), "interval": "Wilson score, 95 %"}


PERCENTILES = (0.001, 0.01, 0.05, 0.5, 0.95, 0.99, 0.999)


class Summary:
    """Mergeable summary of one continuous outcome: count, NaN count, sum, sum of squares,
    min and max over all samples. Percentiles come from a subsample (see :meth:`to_dict`).

    >>> s = Summary.of(np.array([1.0, 2.0, np.nan])).merge(Summary.of(np.array([3.0])))
    >>> s.n, s.nan, s.min, s.max, s.to_dict()["mean"]
    (3, 1, 1.0, 3.0, 2.0)
    """

    def __init__(self):
        self.n = 0
        self.nan = 0
        self.total = 0.0
        self.total_sq = 0.0
        self.min = math.inf
        self.max = -math.inf

    @classmethod
    def of(cls, x):
        s = cls()
        x = np.asarray(x, dtype=np.float64)
        xf = x[np.isfinite(x)]
        s.n = int(xf.size)
        s.nan = int(x.size - xf.size)
        if s.n:
            s.total = float(np.sum(xf))
            s.total_sq = float(np.dot(xf, xf))
            s.min = float(xf.min())
            s.max = float(xf.max())
        return s

    def merge(self, other):
        self.n += other.n
        self.nan += other.nan
        self.total += other.total
        self.total_sq += other.total_sq
        self.min = min(self.min, other.min)
        self.max = max(self.max, other.max)
        return self

    def state(self):
        """(n, nan, sum, sum of squares, min, max) as a float array."""
        return np.array([self.n, self.nan, self.total, self.total_sq, self.min, self.max], dtype=float)

    @classmethod
    def from_state(cls, head):
        s = cls()
        s.n, s.nan = int(head[0]), int(head[1])
        s.total, s.total_sq, s.min, s.max = (float(v) for v in head[2:6])
        return s

    def to_dict(self, subsample=None):
        """Mean, standard deviation, extremes over all samples; percentiles of ``subsample``
        (the run's deterministic subsample of this outcome) when given."""
        mean = self.total / self.n if self.n else float("nan")
        var = max(0.0, self.total_sq / self.n - mean * mean) if self.n else float("nan")
        d = {"count": self.n, "nan_count": self.nan, "mean": mean, "std": math.sqrt(var),
             "min": self.min if self.n else float("nan"), "max": self.max if self.n else float("nan")}
        if subsample is not None:
            x = np.asarray(subsample, dtype=float)
            x = x[np.isfinite(x)]
            values = np.percentile(x, [q * 100 for q in PERCENTILES]) if x.size else [float("nan")] * len(PERCENTILES)
            for q, v in zip(PERCENTILES, values):
                d[f"p{q * 100:g}"] = float(v)
            d["percentile_samples"] = int(x.size)
        return d
