"""The objective of the design search: the weight of each Monte Carlo event in the risk
(the mission's ``[optimize]`` section, or ``--objective EVENT=W,...``).
"""

from __future__ import annotations

from ...errors import InputError
from ...mission.schema import Mission
from ...engine.outcomes import EVENTS

__all__ = ["WEIGHTED_EVENTS", "mission_weights", "parse_objective"]

#: Events that may carry a weight in the risk (the mission's [optimize] section).
WEIGHTED_EVENTS = tuple(EVENTS)


def mission_weights(mission: Mission, objective=None):
    """event -> weight [-] of the risk: the mission's ``[optimize]`` weights, overridden by
    ``objective`` (a mapping, or text ``EVENT=W,EVENT=W``, :func:`parse_objective`)."""
    opt = mission.optimize
    w = {e: float(getattr(opt, f"{e}_weight")) for e in WEIGHTED_EVENTS}
    if objective:
        w.update(parse_objective(objective) if isinstance(objective, str) else objective)
    if not any(v > 0.0 for v in w.values()):
        raise InputError("--objective", objective or "all zero", "-", "at least one positive weight")
    return w


def parse_objective(text):
    """``approach_e2=1,evaporation_e24=2`` -> {event: weight}; errors list the events.

    >>> parse_objective("approach_e2=1, overtaken_e24=0.5")
    {'approach_e2': 1.0, 'overtaken_e24': 0.5}
    >>> parse_objective("crash=1")
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: --objective = 'crash=1': must be EVENT=WEIGHT[,...] with EVENT one of approach_e2, evaporation_e24, radar_lost_e24, overtaken_e24, visibility_e2, rn_distance_below_min_e2, tn_crossing_below_min and WEIGHT in [0, 1e6]
    """
    out = {}
    allowed = f"EVENT=WEIGHT[,...] with EVENT one of {', '.join(WEIGHTED_EVENTS)} and WEIGHT in [0, 1e6]"
    for part in str(text).split(","):
        name, _, val = part.strip().partition("=")
        try:
            w = float(val)
        except ValueError:
            raise InputError("--objective", text, "-", allowed) from None
        if name not in WEIGHTED_EVENTS or not 0.0 <= w <= 1e6:
            raise InputError("--objective", text, "-", allowed)
        out[name] = w
    return out
