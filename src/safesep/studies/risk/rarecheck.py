"""Whether an importance-sampling estimate means something (issue 23): its weights' effective
sample size and the spread of independent replicas, and otherwise the plain Monte Carlo bound
"below X at 95 %" with the samples behind it.

A mean shift far into the tail (the collision estimate's is about 10 sigma) can give an
estimate whose own standard error says 1 % while a few weights carry it all. The check:
Kish's effective sample size (sum w)^2 / sum w^2 at least :data:`MIN_KISH`, at least
:data:`MIN_HITS` samples in the event, and the relative error measured from
:data:`REPLICAS` independent replicas (other seeds, the same shift) within a factor
:data:`ERROR_FACTOR` of the estimator's own and below :data:`MAX_RELATIVE_ERROR`.

>>> c = verdict_text({"valid": False, "bound_95": 3.7e-5, "plain_samples": 100000, "plain_count": 0})
>>> c
'below 3.7e-05 at 95 % (plain Monte Carlo, 0 of 100000 samples)'
"""

from __future__ import annotations

import numpy as np

from .rare import importance_estimate

__all__ = ["check_importance", "verdict_text", "MIN_KISH", "MIN_HITS", "REPLICAS", "ERROR_FACTOR",
           "MAX_RELATIVE_ERROR"]

MIN_KISH = 100.0
MIN_HITS = 10
REPLICAS = 4
ERROR_FACTOR = 2.0
MAX_RELATIVE_ERROR = 0.3


def check_importance(mission, event, estimate: dict, plain: dict, seed, p_m_s=None, replica_samples=20_000,
                     model=None):
    """Validity of the importance estimate ``estimate`` (a :class:`safesep.studies.risk.rare.RareEstimate`
    dict with its ``shift``) of ``event``, with the plain Monte Carlo ``plain``
    (:class:`safesep.engine.stats.Probability` dict) as the fallback: a dict with ``valid``, the
    ``reasons`` it is not, the replicas and ``bound_95`` (the plain Wilson upper bound).
    ``model``: the mission's :class:`safesep.engine.model.Model`, if already made."""
    shift = estimate.get("shift")
    reps = [importance_estimate(mission, event, samples=replica_samples, seed=int(seed) + 1 + k, p_m_s=p_m_s,
                                shift=shift, model=model).to_dict() for k in range(REPLICAS)] if shift else []
    values = np.array([r["estimate"] for r in reps])
    mean = float(values.mean()) if reps else float("nan")
    # The replicas' spread, scaled to the main run's sample count.
    rep_rel = (float(values.std(ddof=1) / mean * np.sqrt(replica_samples / estimate["samples"]))
               if reps and mean > 0.0 else float("inf"))
    own = float(estimate["relative_error"])
    reasons = []
    if estimate.get("kish_effective_samples", 0.0) < MIN_KISH:
        reasons.append(f"effective sample size {estimate.get('kish_effective_samples', 0.0):.1f} < {MIN_KISH:g}")
    if (estimate.get("count") or 0) < MIN_HITS:
        reasons.append(f"{estimate.get('count') or 0} shifted samples in the event < {MIN_HITS}")
    if not (rep_rel <= MAX_RELATIVE_ERROR and rep_rel <= ERROR_FACTOR * own and own <= ERROR_FACTOR * rep_rel):
        reasons.append(f"relative error from {REPLICAS} replicas {rep_rel:.3g} against its own {own:.3g}")
    return {"valid": not reasons, "reasons": reasons, "replicas": [r["estimate"] for r in reps],
            "replica_samples": replica_samples, "replica_relative_error": rep_rel,
            "kish_effective_samples": estimate.get("kish_effective_samples"),
            "bound_95": float(plain["ci95"][1]), "plain_samples": int(plain["samples"]),
            "plain_count": int(plain["count"])}


def verdict_text(check):
    """What the report says of the collision probability."""
    if check["valid"]:
        return "importance sampling, validated (effective sample size and replicas)"
    return (f"below {check['bound_95']:.2g} at 95 % (plain Monte Carlo, {check['plain_count']} of "
            f"{check['plain_samples']} samples)")
