"""Paired comparisons of two designs on the same samples, and the interval of a weighted risk,
from per-sample event flags.
"""

from __future__ import annotations

import numpy as np

from ...engine.stats import mcnemar_exact as _mcnemar_p, wilson_interval

__all__ = ["mcnemar_exact"]


def _risk_interval(weights, flags, samples):
    """95 % interval of the weighted risk from per-sample event flags: the Wilson interval of
    the samples with any weighted event, times the weight, when every positive weight is equal
    and no sample has two weighted events; else the weighted sum of the events' Wilson bounds."""
    pos = {e: w for e, w in weights.items() if w > 0.0}
    hit = np.zeros(samples, dtype=np.int64)
    for e in pos:
        hit += flags[e]
    ws = set(pos.values())
    if len(ws) == 1 and int(hit.max(initial=0)) <= 1:
        w = ws.pop()
        lo, hi = wilson_interval(int(np.count_nonzero(hit)), samples)
        return [w * lo, w * hi], "Wilson score, 95 %, of the samples with a weighted event"
    lo = sum(w * wilson_interval(int(flags[e].sum()), samples)[0] for e, w in pos.items())
    hi = sum(w * wilson_interval(int(flags[e].sum()), samples)[1] for e, w in pos.items())
    return [lo, hi], "weighted sum of the events' Wilson score 95 % bounds"


def mcnemar_exact(a, b):
    """Exact McNemar test of paired binary outcomes ``a``, ``b`` (bool arrays of the same
    samples): (only a, only b, two-sided p-value from the binomial on the discordant pairs).

    >>> mcnemar_exact(np.array([1, 1, 0, 0], bool), np.array([0, 0, 0, 1], bool))
    (2, 1, 1.0)
    """
    only_a = int(np.count_nonzero(a & ~b))
    only_b = int(np.count_nonzero(b & ~a))
    return only_a, only_b, _mcnemar_p(only_a, only_b)


def _any_event(weights, flags):
    out = np.zeros(next(iter(flags.values())).shape, dtype=bool)
    for e, w in weights.items():
        if w > 0.0:
            out |= flags[e]
    return out
