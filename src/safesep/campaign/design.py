"""Campaign design (issue 25): ejection times and directions, within the deployer's spacing
limits and the carrier's attitude cone ([campaign] axis_rtn, max_off_axis_deg), such that every
pair meets the constraints: the minimum 3-D distance (release guard as in
:mod:`safesep.physics.closest`) at least [campaign] min_distance_m, every pair radar separable at the
identification time, no satellite passing the carrier along track (no return toward it).

The search is that of :mod:`safesep.studies.design.optimize`: every candidate is evaluated on the same
samples (common random numbers: the draws depend only on the seed and the sample index,
:func:`safesep.campaign.montecarlo.draw_inputs`), first nominally, then the most promising by the
Monte Carlo probability that any pair violates a constraint
(:func:`safesep.campaign.montecarlo.any_violation`). Candidates are seeded quasi-randomly in the
cone (numpy's Generator of the seed) and with the ordered-drift family (earlier releases drift
faster, alternating sides, so that no later satellite catches an earlier one).

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]},
...     {"name": "B", "direction_rtn": [0, -1, 0], "release_time_s": 120.0}],
...     "campaign": {"design_candidates": 8, "design_samples": 200}})
>>> d = design_campaign(c, top=4)
>>> d.designed["any_violation"]["estimate"] <= d.naive["any_violation"]["estimate"]
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .montecarlo import any_violation, draw_inputs, pair_events
from .pairs import nominal_inputs, pair_list
from ..engine.stats import Probability

__all__ = ["cone_directions", "ordered_drift_directions", "nominal_margins", "design_campaign", "CampaignDesign",
           "SEARCH_MAX_SATS"]

#: The search evaluates every pair of every candidate: up to this many satellites; a larger
#: campaign gets the ladder of :func:`safesep.campaign.sequence.design_sequence` (``safesep campaign --design``).
SEARCH_MAX_SATS = 12


def _basis(axis):
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    return a, e1, np.cross(a, e1)


def cone_directions(axis, theta_rad, phi_rad):
    """Unit vectors (..., 3) at angle ``theta_rad`` from ``axis`` (RTN), azimuth ``phi_rad``."""
    a, e1, e2 = _basis(axis)
    t, p = np.asarray(theta_rad, dtype=float)[..., None], np.asarray(phi_rad, dtype=float)[..., None]
    return np.cos(t) * a + np.sin(t) * (np.cos(p) * e1 + np.sin(p) * e2)


def ordered_drift_directions(n_sats, axis, max_off_rad, phase_rad=0.0):
    """Directions (N, 3) of the ordered-drift family: the along-axis component (hence the
    drift rate) falls with the release order, so that no later satellite catches an earlier
    one; with a cone wider than 100 deg the satellites alternate between the two sides
    (along and against the axis); azimuths turn by a quarter revolution each (cross-track and
    radial components of alternating sign: separated e/i vectors)."""
    k = np.arange(n_sats)
    if max_off_rad > np.radians(100.0):
        levels = np.linspace(0.0, np.radians(75.0), (n_sats + 1) // 2)
        theta = np.where(k % 2 == 0, levels[k // 2], np.pi - levels[k // 2])
        theta = np.minimum(theta, max_off_rad)
    else:
        theta = np.linspace(0.0, max_off_rad, n_sats)
    return cone_directions(axis, theta, phase_rad + 0.5 * np.pi * k)


def nominal_margins(campaign):
    """Per pair, the smallest relative margin of the nominal schedule (negative: violated):
    min(d_3D / min_distance - 1, separation at identification / separability - 1, and -1 for
    a satellite passing the carrier along track)."""
    ev = pair_events(campaign, nominal_inputs(campaign))
    d_min, sep_min = campaign.min_distance_m(), campaign.separability_m()
    out = []
    for (e, d, sep), (i, _j) in zip(ev, pair_list(len(campaign.sats) + 1)):
        m = min(float(d[0]) / d_min - 1.0, float(sep[0]) / sep_min - 1.0)
        out.append(min(m, -1.0) if (i == 0 and bool(e["along_track_pass"][0])) else m)
    return np.array(out)


@dataclass
class CampaignDesign:
    """The designed schedule against the file's (naive) one, on the same samples."""

    release_t_s: list
    directions_rtn: list
    naive: dict  # "any_violation": Probability dict, "margins": per pair, "at_risk": pairs and why
    designed: dict
    binding_pairs: list
    candidates: int
    samples: int
    seed: int

    def to_dict(self):
        return {"release_t_s": self.release_t_s, "directions_rtn": self.directions_rtn, "naive": self.naive,
                "designed": self.designed, "binding_pairs": self.binding_pairs, "candidates": self.candidates,
                "samples": self.samples, "seed": self.seed,
                "method": "common random numbers (same samples for every candidate); nominal screen, then the "
                          "Monte Carlo probability that any pair violates a constraint"}


def _mc(campaign, seed, samples):
    ev = pair_events(campaign, draw_inputs(campaign, seed, 0, samples))
    return ev, int(np.count_nonzero(any_violation(ev)))


def _why(campaign, e, d, sep, i, samples):
    reasons = []
    n_close = int(np.count_nonzero(e["close_approach"]))
    if n_close:
        reasons.append(f"3-D distance below {campaign.min_distance_m():g} m in {n_close}/{samples} samples "
                       f"(smallest {np.nanmin(d):.0f} m)")
    n_sep = int(np.count_nonzero(e["separability_lost"]))
    if n_sep:
        reasons.append(f"along-track separation below {campaign.separability_m():g} m at identification in "
                       f"{n_sep}/{samples} samples (median {np.median(sep):.0f} m)")
    if i == 0:
        n_pass = int(np.count_nonzero(e["along_track_pass"]))
        if n_pass:
            reasons.append(f"returns toward the carrier (passes it along track) in {n_pass}/{samples} samples")
    else:
        n_low = int(np.count_nonzero(e["rn_below_min_at_pass"]))
        if n_low:
            reasons.append(f"the two pass each other along track with an Eq. (26) R-N distance below "
                           f"{campaign.min_distance_m():g} m in {n_low}/{samples} samples")
    return reasons


def _report(campaign, ev, count, samples):
    names = campaign.body_names
    margins = nominal_margins(campaign)
    at_risk = []
    for (e, d, sep), (i, j), m in zip(ev, pair_list(len(names)), margins):
        why = _why(campaign, e, d, sep, i, samples)
        if why:
            at_risk.append({"pair": [names[i], names[j]], "nominal_margin": float(m), "why": why})
    return {"any_violation": Probability.from_counts(count, samples).to_dict(),
            "margins": {f"{names[i]} - {names[j]}": float(m) for (i, j), m in zip(pair_list(len(names)), margins)},
            "at_risk": at_risk}


def _candidates(campaign, count, rng):
    s, n = campaign.settings, len(campaign.sats)
    max_off = np.radians(s.max_off_axis_deg)
    out = []
    for k in range(count):
        if k % 4 == 0:  # the ordered-drift family, spacing and phase varied
            dirs = ordered_drift_directions(n, s.axis_rtn, max_off * rng.uniform(0.5, 1.0), rng.uniform(0, 2 * np.pi))
        else:
            theta = max_off * np.sqrt(rng.uniform(0.0, 1.0, n))  # uniform over the cone's cap (small angles)
            dirs = cone_directions(s.axis_rtn, theta, rng.uniform(0.0, 2 * np.pi, n))
        gaps = rng.uniform(s.spacing_min_s, s.spacing_max_s, n - 1)
        out.append((np.concatenate([[0.0], np.cumsum(gaps)]), dirs))
    return out


def design_campaign(campaign, *, candidates=None, samples=None, seed=None, top=12) -> CampaignDesign:
    """Search ejection times and directions (:mod:`safesep.campaign.design`); ``top`` candidates
    of the nominal screen get the Monte Carlo on the common samples."""
    s = campaign.settings
    candidates = s.design_candidates if candidates is None else int(candidates)
    samples = s.design_samples if samples is None else int(samples)
    seed = campaign.mission.montecarlo.seed if seed is None else int(seed)
    rng = np.random.Generator(np.random.Philox(seed))
    screened = []
    for t, dirs in _candidates(campaign, candidates, rng):
        cand = campaign.with_schedule(t, dirs)
        screened.append((float(np.min(nominal_margins(cand))), t, dirs, cand))
    screened.sort(key=lambda x: -x[0])
    best = None
    for margin, t, dirs, cand in screened[:top]:
        ev, count = _mc(cand, seed, samples)
        key = (count, -margin)
        if best is None or key < best[0]:
            best = (key, t, dirs, cand, ev, count)
    _, t, dirs, cand, ev, count = best
    naive_ev, naive_count = _mc(campaign, seed, samples)
    designed = _report(cand, ev, count, samples)
    names = campaign.body_names
    margins = nominal_margins(cand)
    order = np.argsort(margins)[:3]
    pairs = pair_list(len(names))
    binding = [{"pair": [names[pairs[q][0]], names[pairs[q][1]]], "nominal_margin": float(margins[q])} for q in order]
    return CampaignDesign([float(x) for x in t], [[float(x) for x in d] for d in dirs],
                          _report(campaign, naive_ev, naive_count, samples), designed, binding, candidates, samples, seed)
