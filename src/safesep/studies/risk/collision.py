"""Collision probability: the probability that the minimum 3-D distance from the release to
E24 falls below the combined hard-body radius (plain Monte Carlo and importance sampling of
:mod:`safesep.studies.risk.rare`), the curve P(d_min < d), and the numbers of the report's rare-event section.
"""

from __future__ import annotations

import numpy as np

from ...mission.schema import Mission
from ...mission.files import default_mission
from .rare import (ESTIMATOR_EVENTS, base_normals, estimate, hard_body_radii_m, importance_estimate, run_setup,
                   sample_blocks, sample_closest, sample_fields)
from ...engine.stats import Probability

__all__ = ["collision_probability", "report_numbers"]


def collision_probability(mission: Mission | None = None, samples=None, seed=None, p_m_s=None, d_grid_m=None,
                          model=None):
    """Probability that the minimum 3-D distance from release to E24 falls below the
    combined hard-body radius (plain Monte Carlo, Wilson interval), the importance-sampling
    estimate of it, and the curve P(d_min < d) over ``d_grid_m`` with pointwise 95 % Wilson
    intervals. Distances per segment: release to the second maneuver, and to E24.
    """
    mission, model, samples, seed, p = run_setup(mission, samples, seed, p_m_s, model)
    rc, rd, radius = hard_body_radii_m(mission)
    d_all = []
    t_all = []
    for b, e in sample_blocks(samples):
        x = base_normals(model, seed, b, e)
        fields = sample_fields(model, x, p)
        cl = sample_closest(model, x, fields)
        d_all.append(cl["d_min_m"])
        t_all.append(cl["t_s"])
    d = np.concatenate(d_all, axis=1)
    t = np.concatenate(t_all, axis=1)
    overall = np.fmin(d[0], d[1])
    grid = (np.geomspace(0.1, max(1.0, float(np.nanmax(overall))), 240) if d_grid_m is None
            else np.asarray(d_grid_m, dtype=float))
    srt = np.sort(overall[np.isfinite(overall)])
    counts = np.searchsorted(srt, grid, side="left")
    curve = [Probability.from_counts(int(c), samples) for c in counts]
    hits = int(np.count_nonzero(overall < radius))
    pr = Probability.from_counts(hits, samples)
    imp = importance_estimate(mission, "contact", samples=min(samples, 100_000), seed=seed, p_m_s=p, model=model)
    i_min = int(np.nanargmin(overall))
    return {
        "radius_m": {"carrier": rc, "deployed": rd, "combined": radius},
        "samples": samples, "seed": seed, "p_m_s": p,
        "probability": pr.to_dict(),
        "importance": imp.to_dict(),
        "segments": {name: {"d_min_m_min": float(np.nanmin(d[k])), "d_min_m_p50": float(np.nanmedian(d[k])),
                            "t_s_p50": float(np.nanmedian(t[k]))}
                     for k, name in enumerate(("release_to_burn2", "burn2_to_e24"))},
        "smallest": {"d_min_m": float(overall[i_min]), "sample": i_min,
                     "t_s": float(t[0, i_min] if d[0, i_min] <= d[1, i_min] else t[1, i_min])},
        "curve": {"d_m": [float(v) for v in grid], "probability": [c.estimate for c in curve],
                  "ci95": [list(c.ci95) for c in curve], "interval": "Wilson score, 95 %, pointwise"},
    }


def report_numbers(mission: Mission | None = None, samples=None, seed=None, p_m_s=None, rare_samples=100_000,
                   model=None):
    """The report's rare-event section: the collision probability with the minimum-distance
    curve, and each event's probability by the estimator that gave it with its relative error
    (conditional where it applies, else importance sampling)."""
    mission = default_mission() if mission is None else mission
    out = {"collision": collision_probability(mission, samples, seed, p_m_s, model=model), "events": {}}
    for ev in ESTIMATOR_EVENTS["importance"]:
        if ev == "contact":
            out["events"][ev] = out["collision"]["importance"]
            continue
        est = "conditional" if ev in ESTIMATOR_EVENTS["conditional"] else "importance"
        out["events"][ev] = estimate(mission, ev, est, rare_samples, seed, p_m_s, model=model).to_dict()
    return out
