"""The close pairs of a campaign and the collision probability of each (issue 34).

The close pairs are the ``[campaign] close_pairs`` pairs that come closest: by the Monte Carlo's
smallest minimum distance where it resolved one (below its resolution), else by the nominal
release's (:func:`safesep.campaign.nominal.nominal_pair_rows`). A pair's collision probability
under the release dispersions is the campaign Monte Carlo's own: the fraction of samples whose
minimum 3-D distance falls within the two hard-body radii (the pair's recontact event of
:data:`safesep.mission.events.PAIR_TABLE`, with its 95 % Wilson interval).

The probability of collision of a conjunction as operators assess it (Foster's 2-D Pc with the
orbit-determination covariances of both objects, ``[campaign] od_sigma_rtn_m``, and its validity
test) is :func:`conjunction_pc`, from the conjunction library (:mod:`safesep.conjunction`, issue 32).

>>> from safesep.engine.stats import Probability
>>> collision_probability({"probabilities": {"recontact": Probability.from_counts(0, 10000)}}, 0.6)["ci95"][1] < 4e-4
True
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["close_pair_order", "collision_probability", "conjunction_pc"]


def close_pair_order(nominal_d3_m, mc_pairs, count):
    """Indices of the ``count`` closest pairs, closest first: the Monte Carlo's smallest minimum
    distance [m] where resolved (``mc_pairs[q]["min_distance_3d_m"]["min"]`` not None), else the
    nominal minimum ``nominal_d3_m`` (P,); ties in pair order."""
    key = np.array([p["min_distance_3d_m"]["min"] if p["min_distance_3d_m"]["min"] is not None else np.inf
                    for p in mc_pairs], dtype=float)
    resolved = np.isfinite(key)
    order = np.lexsort((np.arange(key.size), np.where(resolved, key, np.asarray(nominal_d3_m, dtype=float)),
                        ~resolved))
    return [int(q) for q in order[:count]]


def collision_probability(mc_pair, hard_body_sum_m):
    """The pair's collision probability under the release dispersions: the Monte Carlo's recontact
    probability (within the two hard-body radii, ``hard_body_sum_m`` [m]) and its 95 % Wilson interval."""
    p = mc_pair["probabilities"]["recontact"]
    d = p.to_dict() if hasattr(p, "to_dict") else dict(p)
    return {"method": "campaign Monte Carlo: samples whose minimum 3-D distance is within the two hard bodies "
                      "(release dispersions, linear model), 95 % Wilson interval",
            "hard_body_sum_m": float(hard_body_sum_m), **d}


def _states(campaign, i, j, t_s):
    """Inertial (two-body reference) position [m] and velocity [m/s] (3,) of bodies i and j at ``t_s``."""
    from ..physics.kepler import keplerian_to_cartesian
    from .geometry import kepler_at, kepler_histories

    hist = kepler_histories(campaign)
    out = []
    for b in (i, j):
        r, v = keplerian_to_cartesian(kepler_at([e for e in hist[b] if e[0] <= t_s][-1], t_s))
        out += [np.asarray(r, dtype=float), np.asarray(v, dtype=float)]
    return out


def _rtn_covariance(campaign):
    """Every body's 6 x 6 RTN covariance [m^2, m^2/s^2]: ``[campaign] od_sigma_rtn_m`` in position,
    the deployed satellite's ``[conjunction] deployed_sigma_rtn_m_s`` in velocity (None without the former)."""
    sigma = campaign.settings.od_sigma_rtn_m
    if sigma is None:
        return None
    vel = campaign.mission.conjunction.deployed_sigma_rtn_m_s
    return np.diag(np.square(np.concatenate([np.asarray(sigma, dtype=float), np.asarray(vel, dtype=float)])))


def conjunction_pc(campaign, i, j, tca_s, hard_body_sum_m):
    """The conjunction-grade Pc of pair (i, j) at its nominal closest approach ``tca_s`` [s after the
    first release] (issue 32's library, :func:`safesep.conjunction.assess.assess_conjunction`): both
    bodies' orbit-determination covariances (:func:`_rtn_covariance`, in each body's RTN frame,
    rotated into the inertial one), the combined hard-body radius, Foster's 2-D Pc with its validity
    test (Coppola's bounds in the window and the offset-time variation; two bodies released from one
    stage meet slowly, and the test says when the short-encounter 2-D method does not hold), Alfano's
    largest Pc over covariance scale and the recommendation against NASA CARA's 1e-4; a dict saying
    why not without ``od_sigma_rtn_m``."""
    cov = _rtn_covariance(campaign)
    if cov is None:
        return {"available": False, "why": "no [campaign] od_sigma_rtn_m (orbit-determination covariances)"}
    from ..conjunction.assess import assess_conjunction
    from ..conjunction.encounter import covariance_to_inertial

    r1, v1, r2, v2 = _states(campaign, i, j, tca_s)
    a = assess_conjunction(r1, v1, covariance_to_inertial(cov, r1, v1), r2, v2, covariance_to_inertial(cov, r2, v2),
                           hard_body_sum_m, method="2d")
    d = a.to_dict()

    def num(x):
        return None if x is None or not math.isfinite(x) else float(x)

    return {"available": True, "method": "Foster 2-D Pc at the nominal closest approach with its validity test "
                                         "(safesep.conjunction.assess, method 2d)",
            "pc": num(a.pc_2d), "pc_2d_valid": bool(a.validity.valid), "pc_2d_invalid_because": list(a.validity.reasons),
            "max_pc_over_covariance_scale": num(a.max_pc), "miss_distance_m": num(a.miss_distance_m),
            "relative_speed_m_s": num(a.relative_speed_m_s), "recommendation": d["recommendation"],
            "tca_s": float(tca_s), "od_sigma_rtn_m": list(campaign.settings.od_sigma_rtn_m),
            "od_sigma_rtn_m_s": list(campaign.mission.conjunction.deployed_sigma_rtn_m_s)}
