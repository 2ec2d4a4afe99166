"""The judgement of a campaign's release schedule (issue 34): on the nominal release its violating
pairs and smallest margin, under the dispersions the separability of every pair at the
identification time (:mod:`safesep.campaign.separation`) and the R-N separation of the pairs that
come near (:mod:`safesep.campaign.rnseparation`), each at the level that ``[campaign]
design_max_probability`` requires; the sequence design (:mod:`safesep.campaign.sequence`) is
judged by it, and so is the naive sequence beside it.

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]},
...     {"name": "B", "direction_rtn": [0, 1, 0], "release_time_s": 600.0}], "campaign": {"window_h": 6.0}})
>>> j = judge(c)
>>> j["violating_pairs"], j["rn_separation"]["pairs_near"], round(j["separation"]["required_level"], 2)
(0, 1, 3.09)
"""

from __future__ import annotations

import numpy as np

from .nominal import nominal_pair_events, nominal_pair_rows, violating_pairs
from .pairs import pair_list
from .rnseparation import pair_rn_separation
from .screening import screen_pairs
from .separation import pair_separation, required_level

__all__ = ["judge"]


def judge(campaign, max_probability=None):
    """The judgement of a schedule: on the nominal release the violating pairs (total and by event),
    the smallest margin of the satellite pairs (3-D distance over min_distance_m and separation at
    the identification time over separability_m, less one) and the release span [s]; under the
    dispersions (:func:`safesep.campaign.separation.pair_separation`, every pair) ``separation``:
    the required level (``max_probability`` per pair, default ``[campaign] design_max_probability``),
    the smallest level, the pairs below the required one, the largest probability of a pair losing
    separability and its pair, and the expected number of pairs losing it; ``rn_separation``: of the
    pairs whose nominal 3-D distance comes below resolve_distance_m, the R-N level of their relative
    e/i vectors (:func:`safesep.campaign.rnseparation.pair_rn_separation`): those below the required
    level, the smallest and its pair, the largest probability of an R-N distance below min_distance_m,
    and ``unproven_pairs``: those that the screening does not clear (:func:`safesep.campaign.screening.screen_pairs`)
    with an R-N level below the required one, apart neither by proof nor in R-N (the Monte Carlo's to measure)."""
    rows = nominal_pair_rows(campaign, campaign.resolve_distance_m())
    ev = nominal_pair_events(campaign, rows)
    bad = violating_pairs(campaign, rows)
    pairs = pair_list(len(campaign.sats) + 1)
    sats = np.array([i > 0 for i, _ in pairs])
    margin = np.minimum(rows["d3_min_m"] / campaign.min_distance_m(), rows["sep_identification_m"] / campaign.separability_m())
    carrier_pass = ev["along_track_pass"] & ~sats
    p_max = campaign.settings.design_max_probability if max_probability is None else float(max_probability)
    k_req = required_level(p_max)
    sep = pair_separation(campaign)
    worst = int(np.argmax(sep["p_lost"]))
    names = campaign.body_names
    rn_all = pair_rn_separation(campaign)
    near = np.nonzero(rows["d3_min_m"] < campaign.resolve_distance_m())[0]  # the pairs that come near nominally
    rn = {k: v[near] for k, v in rn_all.items()}
    rn_worst = int(np.argmin(rn["level"])) if near.size else None
    unproven = ~screen_pairs(campaign).distance_cleared & (rn_all["level"] < k_req)  # left to the Monte Carlo
    return {"violating_pairs": int(np.count_nonzero(bad)),
            "close_approach_pairs": int(np.count_nonzero(ev["close_approach"])),
            "separability_lost_pairs": int(np.count_nonzero(ev["separability_lost"])),
            "carrier_returns": int(np.count_nonzero(carrier_pass)),
            "recontact_pairs": int(np.count_nonzero(ev["recontact"])),
            "smallest_margin": float(np.min(margin[sats]) - 1.0) if sats.any() else None,
            "release_span_s": float(max(campaign.plan.release_t_s) - min(campaign.plan.release_t_s)),
            "separation": {"max_probability_per_pair": p_max, "required_level": k_req,
                           "smallest_level": float(np.min(sep["level"])),
                           "pairs_below_level": int(np.count_nonzero(sep["level"] < k_req)),
                           "largest_p_lost": float(sep["p_lost"][worst]),
                           "largest_p_lost_pair": [names[pairs[worst][0]], names[pairs[worst][1]]],
                           "expected_pairs_lost": float(np.sum(sep["p_lost"]))},
            "rn_separation": {"required_level": k_req, "pairs_near": int(near.size),
                              "near_m": campaign.resolve_distance_m(),
                              "pairs_below_level": int(np.count_nonzero(rn["level"] < k_req)),
                              "smallest_level": None if rn_worst is None else float(rn["level"][rn_worst]),
                              "smallest_level_pair": None if rn_worst is None else
                              [names[pairs[near[rn_worst]][0]], names[pairs[near[rn_worst]][1]]],
                              "largest_p_below": float(np.max(rn["p_below"])) if near.size else 0.0,
                              "unproven_pairs": int(np.count_nonzero(unproven))}}
