"""The acceptance rule of the report as chance constraints of the design search (issues 24, 35).

Each judged event of the verdict (:data:`safesep.studies.acceptance.verdict.ACCEPTED_EVENTS`: approach,
evaporation, the camera, the R–N separation after burn 2, the 3-D distance, recontact) is
either *hard* or *advisory* (:func:`event_roles`, the one place that decides, from the
mission's ``[acceptance] PREFIX_advisory`` as the verdict reads it). A design is acceptable
when the 95 % Wilson upper bound of every hard event's probability, on the search's common
samples, is at most its threshold: a chance constraint. An advisory event does not make a design
infeasible; its exceedance of the threshold (upper bound minus threshold, when positive) is
added to the search's score times ``optimize.advisory_penalty``, and its margin is reported.

The paper handles visibility constraints 2 and 3 "as *soft* constraints, since they become
less critical when the separation increases" (section "Separation preliminary design"), so
the built-in mission's camera event is advisory and the others are hard.

>>> from safesep.mission.files import default_mission
>>> roles = event_roles(default_mission())
>>> [(e, r["hard"]) for e, r in roles.items()]
[('approach_e2', True), ('evaporation_e24', True), ('camera_out', False), ('rn_below_min', True), ('early_phase_d3_below_min', True), ('d3_below_min', True), ('recontact', True)]
>>> a = acceptance_status({"approach_e2": 0, "evaporation_e24": 30, "camera_out": 5}, 10000, roles)
>>> [(r["event"], r["status"]) for r in a], round(violation(a), 3)
([('approach_e2', 'PASS'), ('evaporation_e24', 'FAIL'), ('camera_out', 'ADVISORY')], 3.279)
"""

from __future__ import annotations

import numpy as np

from ...engine.stats import wilson_interval
from .verdict import ACCEPTED_EVENTS

__all__ = ["ADVISORY_EVENTS", "event_roles", "acceptance_status", "violation", "advisory_penalty",
           "binding_events", "BINDING_FRACTION", "max_count", "min_samples", "grid_penalty"]

#: Acceptance events that are advisory until the mission states otherwise: the paper's soft
#: visibility constraints (section "Separation preliminary design", remarks on the baseline).
ADVISORY_EVENTS = ("camera_out",)

#: A hard event binds when its 95 % upper bound is within this fraction of its threshold
#: (or above it).
BINDING_FRACTION = 0.1


def event_roles(mission) -> dict:
    """event -> {"threshold" [-], "hard" (bool), "field", "words", "source"} of every
    acceptance event of ``mission`` (thresholds from ``[acceptance]``). The one switch of
    hard against advisory: the mission's ``[acceptance] PREFIX_advisory`` where the schema
    has it, else :data:`ADVISORY_EVENTS`."""
    out = {}
    for event, (fld, words) in ACCEPTED_EVENTS.items():
        # The mission's own flag (``[acceptance] PREFIX_advisory``) where its schema has one.
        flag = fld.replace("_max", "_advisory")
        hard = not getattr(mission.acceptance, flag, event in ADVISORY_EVENTS)
        out[event] = {"threshold": float(getattr(mission.acceptance, fld)), "hard": hard,
                      "field": f"acceptance.{fld}", "words": words,
                      "source": f"{'hard' if hard else 'advisory'}: the verdict's rule (acceptance.{flag} = "
                                f"{'false' if hard else 'true'})"}
    return out


def acceptance_status(counts, samples, roles) -> list:
    """Per acceptance event of ``roles`` with a count in ``counts`` (event -> samples with the
    event, of ``samples``): a dict with its count, estimate, 95 % Wilson upper bound, threshold,
    margin = threshold - upper bound [-], hard, and status PASS / FAIL (hard) or
    PASS / ADVISORY (advisory, above its threshold)."""
    out = []
    for event, r in roles.items():
        if event not in counts:
            continue
        n = int(counts[event])
        upper = float(wilson_interval(n, samples)[1])
        ok = upper <= r["threshold"]
        out.append({"event": event, "count": n, "samples": int(samples), "estimate": n / samples,
                    "upper95": upper, "threshold": r["threshold"], "margin": r["threshold"] - upper,
                    "hard": r["hard"], "field": r["field"],
                    "status": "PASS" if ok else ("FAIL" if r["hard"] else "ADVISORY")})
    return out


def violation(status) -> float:
    """Sum over the failed hard events of (upper bound - threshold) / threshold [-] (0 when
    every hard event passes; thresholds of 0 count 1 per unit of probability)."""
    return sum((s["upper95"] - s["threshold"]) / (s["threshold"] or 1.0)
               for s in status if s["hard"] and s["status"] == "FAIL")


def advisory_penalty(status, weight) -> float:
    """``weight`` x the sum of the advisory events' exceedances max(0, upper - threshold) [-]."""
    return float(weight) * sum(max(0.0, s["upper95"] - s["threshold"]) for s in status if not s["hard"])


def binding_events(status) -> list:
    """Events whose upper bound is above, or within :data:`BINDING_FRACTION` of, the
    threshold (hard), or above it (advisory)."""
    return [s["event"] for s in status
            if (s["hard"] and s["upper95"] >= (1.0 - BINDING_FRACTION) * s["threshold"])
            or (not s["hard"] and s["upper95"] > s["threshold"])]


def max_count(threshold, samples) -> int:
    """The largest count of ``samples`` whose 95 % Wilson upper bound is at most
    ``threshold`` [-] (-1 when even 0 exceeds it): the chance constraint as a count limit
    (the upper bound grows with the count).

    >>> max_count(0.001, 100000), max_count(0.001, 1000)
    (80, -1)
    """
    lo, hi = -1, int(samples)  # invariant: upper(lo) <= threshold (lo = -1: none), upper(hi + 1) > threshold
    if wilson_interval(hi, samples)[1] <= threshold:
        return hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if wilson_interval(mid, samples)[1] <= threshold:
            lo = mid
        else:
            hi = mid
    return lo


def min_samples(threshold) -> int:
    """The fewest samples on which no event at all has a 95 % Wilson upper bound at or below
    ``threshold`` [-] (z^2 / (n + z^2) <= threshold).

    >>> min_samples(0.001)
    3838
    """
    n = max(1, int(3.8414588206941236 * (1.0 - threshold) / max(threshold, 1e-12)) - 2)
    while wilson_interval(0, n)[1] > threshold:
        n += 1
    return n


def grid_penalty(counts, samples, roles, weight):
    """:func:`advisory_penalty` at every p of a grid: ``counts`` event -> counts (G,) of the
    advisory events among ``roles`` (others ignored); (G,) [-].

    >>> from safesep.mission.files import default_mission
    >>> grid_penalty({"camera_out": [0, 5, 50]}, 10000, event_roles(default_mission()), 1.0).round(5).tolist()
    [0.0, 0.00017, 0.00559]
    """
    out = 0.0
    for e, c in counts.items():
        r = roles.get(e)
        if r is None or r["hard"]:
            continue
        values, index = np.unique(np.asarray(c), return_inverse=True)
        upper = np.array([wilson_interval(int(k), samples)[1] for k in values])[index]
        out = out + float(weight) * np.maximum(0.0, upper - r["threshold"])
    return np.asarray(out, dtype=float)
