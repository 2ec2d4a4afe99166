"""Acceptance: every bound of Table 1 and of Eqs. (21)-(22) as its own check with a status
(PASS, FAIL or WAIVED with the mission's reason), and the verdict of a run: those checks and
the judged events of the safety case (:mod:`safesep.studies.acceptance.safetycase`) against ``[acceptance]``.

>>> from safesep.mission.files import default_mission
>>> from safesep.mission.design import design_separation
>>> m = default_mission()
>>> [(c["identifier"], c["status"]) for c in checks_with_status(design_separation(m), m)][-2:]
[('Eq. (22)', 'PASS'), ('Eq. (22)', 'WAIVED')]
"""

from __future__ import annotations

import html
import math
import re


from ...mission.events import EVENT, EVENT_TABLE

__all__ = ["checks_with_status", "verdict", "smallest_margins", "STATUSES", "ACCEPTED_EVENTS"]

#: Statuses of a check: PASS, FAIL (a hard check broken), WAIVED (broken, for the mission's
#: reason), ADVISORY (an advisory check broken: shown, not failing) and PROXY (the paper's linear
#: stand-in for a check made along the trajectory: shown with its margin, never judged).
STATUSES = ("PASS", "FAIL", "WAIVED", "ADVISORY", "PROXY")

#: The verdict's judged events, for the design search's chance constraints
#: (:mod:`safesep.studies.acceptance.chance`): event name -> ([acceptance] field, words), from the table of
#: events, in its order: the same events, with the same thresholds and roles, as the verdict.
ACCEPTED_EVENTS = {e.name: (f"{e.acceptance}_max", f"probability of {e.figure_label} ({e.window})")
                   for e in EVENT_TABLE if e.acceptance}


#: The report's notation for the plain-text names of the design's check descriptions.
_NOTATION = ((r"\ba dlambda", "aδλ"), (r"\ba da(?![a-z])", "aδa"), (r"\ba de(?![a-z])", "aδe"), (r"\ba di(?![a-z])", "aδi"),
             (r"\be~", "ẽ"), (r"\bdv_T1\b", "δv<sub>T1</sub>"), (r"\bdB\b", "ΔB"), (r"\bR-N\b", "R–N"),
             (r"\bT-N\b", "T–N"), (" &gt;= ", " ≥ "), (" &lt;= ", " ≤ "), (r"\bFOV_R\b", "FOV<sub>R</sub>"),
             (r"\bFOV_N\b", "FOV<sub>N</sub>"), (r"_F\*", "<sub>F</sub>*"), (r"_F\b", "<sub>F</sub>"),
             (" x ", " × "), (r"(\d)-sigma\b", r"\1σ"), (r" sigma\b", "σ"))


def notation(text):
    """A check's description in the report's notation (δa, δλ, δe, δi, ẽ, ΔB); the result is
    HTML (subscripts).

    >>> notation("camera detectability: |a dlambda_F| <= max")
    'camera detectability: |aδλ<sub>F</sub>| ≤ max'
    """
    text = html.escape(text, quote=False)
    for a, b in _NOTATION:
        text = re.sub(a, b, text)
    return text


def _entry(identifier, description, value, limit, margin, unit, passed, waiver=None, bound="lower", role="hard",
           event=None):
    if role == "proxy":
        status = "PROXY"
    else:
        status = "PASS" if passed else ("ADVISORY" if role == "advisory" else "WAIVED" if waiver else "FAIL")
    if identifier == "safety 3":
        html = "differential drag widens the gap: sign of ΔB × drift direction (+1 leading, −1 following) ≥ 0"
    else:
        html = notation(description)
    return {"identifier": identifier, "description": description, "html": html, "value": value, "limit": limit,
            "margin": margin, "unit": unit, "bound": bound, "passed": bool(passed), "status": status,
            "waiver": waiver if status == "WAIVED" else None, "role": role, "event": event,
            "window": EVENT[event].window if event else None}


def checks_with_status(design, mission) -> list:
    """The design's Table 1 checks and the bounds of Eq. (22) (the lower one: |p| at least the
    n-sigma value of Eq. 21), each a dict with ``status`` and ``waiver`` (the report's and the CLI's
    form of the bare :class:`safesep.mission.design.Check` records of
    :func:`safesep.mission.design.design_checks`); a bound that is broken is
    FAIL unless the mission file gives the reason it is accepted (WAIVED)."""
    out = []
    for c in design.checks:
        upper = "<=" in c.description or "upper bound" in c.description
        out.append(_entry(c.identifier, c.description, c.value, c.limit, c.margin, c.unit, c.passed, waiver=c.waiver,
                          bound="upper" if upper else "lower", role=c.role, event=c.event))
    return out


def smallest_margins(checks, count=3):
    """The ``count`` judged checks (not the paper's proxies) with the smallest finite margin
    relative to their limit."""
    def rel(c):
        m, lim = c["margin"], c["limit"]
        if m is None or not math.isfinite(m):
            return math.inf
        return m / abs(lim) if lim else m
    ranked = sorted((c for c in checks if math.isfinite(rel(c)) and c.get("status") != "PROXY"), key=rel)
    return [dict(c, relative_margin=rel(c)) for c in ranked[:count]]


def verdict(checks, verdict_events, model="nonlinear") -> dict:
    """PASS when no check FAILs and the 95 % upper bound of each judged event's probability
    (``verdict_events``: :func:`safesep.studies.acceptance.safetycase.safety_case`'s, decided on ``model``) is at
    most its threshold; an advisory event above its threshold is listed, not failing; an
    event that was not computed fails (nothing unjudged passes). FAIL otherwise, with one
    reason per failure."""
    reasons, advisories = [], []
    for c in checks:
        if c["status"] == "FAIL":
            reasons.append(f"{c['identifier']}: {c['description']} is not met")
    for ev in verdict_events:
        where = f"{ev['acceptance_field']}"
        if ev["status"] == "NOT COMPUTED":
            reasons.append(f"{ev['event']}: not computed on the {model} model ({where})")
            continue
        if ev["status"] == "PASS":
            continue
        text = (f"{ev['label']}: 95 % upper bound {100 * ev['upper95']:.4g} % > threshold "
                f"{100 * ev['threshold']:.4g} % ({where}, {ev['source']}{'; linear model' if model == 'linear' else ''})")
        (advisories if ev["status"] == "ADVISORY" else reasons).append(text)
    return {"status": "FAIL" if reasons else "PASS", "model": model, "reasons": reasons, "advisories": advisories,
            "events": list(verdict_events),
            "rule": f"every check PASS or WAIVED, and each judged event's 95 % upper bound on the "
                    f"{'truth (nonlinear)' if model == 'nonlinear' else 'linear'} model at most its threshold "
                    f"(advisory ones shown, not failing)"}
