"""The nominal schedule of every pair at once (issue 34): for N = 100+ satellites the per-pair
loop of :mod:`safesep.campaign.geometry` (each pair's full geometry) is left to the closest pairs,
and every pair gets the quantities its events read (:data:`safesep.mission.events.PAIR_TABLE`) on
the nominal release, the same as :func:`safesep.campaign.montecarlo.pair_rows` on
:func:`safesep.campaign.pairs.nominal_inputs` (tested): satellite pairs released at different
times (one linear segment from the later release) as arrays over the pairs, the minimum 3-D
distance by the search of :func:`safesep.campaign.pairs.min_distance` (its kernel, each pair its
own segment); carrier pairs and satellites released together through ``pair_rows``.

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]},
...     {"name": "B", "direction_rtn": [0, 1, 0], "release_time_s": 600.0}], "campaign": {"window_h": 6.0}})
>>> rows = nominal_pair_rows(c)
>>> [round(float(x)) for x in rows["d3_min_m"]], [int(x) for x in rows["along_track_passes"]]
([23517, 23464, 810], [0, 0, 0])
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..mission.events import PAIR_TABLE, flag
from ..physics.closest import STEPS_PER_REV
from ..physics.safety import min_rn_distance
from .pairs import _capped_minimum, body_events, nominal_inputs, pair_list, pass_offsets, propagate_roe

__all__ = ["nominal_pair_rows", "nominal_pair_events", "violating_pairs", "release_roe", "sat_pair_rows", "ROW_FIELDS"]

#: The per-pair fields of :func:`nominal_pair_rows` (those of :func:`safesep.campaign.montecarlo.pair_rows`).
ROW_FIELDS = ("d3_min_m", "sep_identification_m", "along_track_passes", "rn_eq26_at_pass_m")


@njit(cache=True, nogil=True)
def _segment_minima(roe, c, u_s, span, steps, cap, d_out, u_out):
    """Minimum 3-D distance [m] of each pair k's one segment [u_s, u_s + span] (its start included)."""
    for k in range(roe.shape[1]):
        d, w = _capped_minimum(roe[:, k], c[k], u_s[k], 0.0, span[k], steps, True, cap)
        d_out[k], u_out[k] = d, u_s[k] + w


def release_roe(campaign, dv_rtn_m_s=None):
    """Each satellite's ROE [m] (6, N) just after its release: the carrier's there (its burns,
    :func:`safesep.campaign.pairs.body_events`) plus Eq. (3) of its ejection (``dv_rtn_m_s`` (N, 3),
    default the plan's)."""
    plan = campaign.plan
    nom = nominal_inputs(campaign)
    if dv_rtn_m_s is not None:
        nom = nom._replace(dv_sats_m_s=np.asarray(dv_rtn_m_s, dtype=float).reshape(-1, 3)[:, :, None])
    hist = body_events(plan, nom)
    return np.stack([hist[b][0][1][:, 0] for b in range(1, len(campaign.sats) + 1)], axis=1)


def sat_pair_rows(campaign, first, later, cap, x=None, u=None, c_m=None):
    """The rows (arrays over the pairs) of satellite pairs (``first``, ``later``: satellite indices,
    released in that order at different times), from the satellites' ROE after release ``x``
    (default :func:`release_roe`) at their release u [rad] ``u`` (default the plan's) and the
    bodies' drag scales ``c_m`` [m] (default the plan's; the carrier first)."""
    plan = campaign.plan
    x = release_roe(campaign) if x is None else x
    c = nominal_inputs(campaign).drag_scale_m[:, 0] if c_m is None else np.asarray(c_m, dtype=float)
    u = np.asarray(plan.release_u_rad if u is None else u, dtype=float)
    u_end, u_id = plan.u_of_t(plan.window_end_t_s), plan.u_of_t(plan.identification_t_s)
    roe = x[:, later] - propagate_roe(x[:, first], u[first], u[later], c[first + 1])
    dc = c[later + 1] - c[first + 1]
    d, at = np.empty(first.size), np.empty(first.size)
    _segment_minima(np.ascontiguousarray(roe), np.ascontiguousarray(dc), np.ascontiguousarray(u[later]),
                    np.ascontiguousarray(u_end - u[later]), STEPS_PER_REV, float(cap), d, at)
    span = u_end - u[later]
    passes = np.count_nonzero(np.isfinite(pass_offsets(roe[1], roe[0], dc, 0.0, span)), axis=0).astype(float)
    sep = propagate_roe(roe, u[later], u_id, dc)[1]
    return {"d3_min_m": d, "sep_identification_m": np.abs(sep), "along_track_passes": passes,
            "rn_eq26_at_pass_m": np.where(passes > 0, min_rn_distance(roe), np.inf), "d3_min_u_rad": at}


def nominal_pair_rows(campaign, cap_m=np.inf):
    """Per-pair rows (arrays (P,) in :func:`safesep.campaign.pairs.pair_list` order) of the nominal
    release: :data:`ROW_FIELDS` (``d3_min_m`` resolved below ``cap_m``, default everywhere) and
    ``d3_min_u_rad`` where the minimum is (NaN for the pairs of ``pair_rows``)."""
    from .montecarlo import pair_rows  # the per-pair path of carrier pairs and common releases

    plan = campaign.plan
    pairs = pair_list(len(campaign.sats) + 1)
    u = np.asarray(plan.release_u_rad, dtype=float)
    out = {k: np.empty(len(pairs)) for k in ROW_FIELDS + ("d3_min_u_rad",)}
    single, other = [], []
    for q, (i, j) in enumerate(pairs):
        (single if i > 0 and u[i - 1] != u[j - 1] else other).append(q)
    if single:
        single = np.array(single)
        a = np.array([pairs[q][0] - 1 for q in single])
        b = np.array([pairs[q][1] - 1 for q in single])
        swap = u[a] > u[b]
        first, later = np.where(swap, b, a), np.where(swap, a, b)
        rows = sat_pair_rows(campaign, first, later, cap_m)
        for k in out:
            out[k][single] = rows[k]
    if other:
        rows = pair_rows(campaign, nominal_inputs(campaign), [pairs[q] for q in other], cap_m=cap_m)
        for q, r in zip(other, rows):
            for k in ROW_FIELDS:
                out[k][q] = r[k][0]
            out["d3_min_u_rad"][q] = np.nan
    return out


def nominal_pair_events(campaign, rows=None):
    """Per event of :data:`safesep.mission.events.PAIR_TABLE` (campaign names) a bool array (P,)
    of the nominal release, from :func:`nominal_pair_rows` (made here unless given)."""
    from .montecarlo import pair_thresholds

    rows = nominal_pair_rows(campaign) if rows is None else rows
    ths = pair_thresholds(campaign)
    th = ths[0]._replace(contact_radius_m=np.array([t.contact_radius_m for t in ths]))
    return {e.key: flag(e, rows, th) for e in PAIR_TABLE}


def violating_pairs(campaign, rows=None):
    """Pairs (P,) bool that violate a constraint on the nominal release: a close approach, lost
    separability, or a satellite passing the carrier along track (as
    :func:`safesep.campaign.montecarlo.any_violation` per sample)."""
    ev = nominal_pair_events(campaign, rows)
    carrier = np.array([i == 0 for i, _ in pair_list(len(campaign.sats) + 1)])
    return ev["close_approach"] | ev["separability_lost"] | (carrier & ev["along_track_pass"])
