"""Pareto fronts of the design search: the search's objective (the risk plus the advisory
events' penalty, :attr:`safesep.studies.design.candidates.Candidate.objective`) against a cost of the design
(the carrier's commanded dv of the second maneuver [m/s], or the time from the release until
the deployed satellite is inside the camera window [s], :data:`COSTS`).

>>> from types import SimpleNamespace as C
>>> pts = [C(feasible=True, objective=r, carrier_dv_m_s=dv) for r, dv in ((0.3, 1.0), (0.1, 2.0), (0.2, 3.0))]
>>> [(c.objective, c.carrier_dv_m_s) for c in pareto_front(pts, "carrier_dv_m_s")]
[(0.3, 1.0), (0.1, 2.0)]
"""

from __future__ import annotations

import math

__all__ = ["COSTS", "pareto_front"]

#: Costs a front is drawn against: attribute of a candidate -> (label, unit).
COSTS = {
    "carrier_dv_m_s": ("carrier's commanded dv of the second maneuver", "m/s"),
    "time_to_window_s": ("time from the release until the deployed satellite is inside the camera window "
                         "(the second maneuver, u2 - u1 = k pi: from then on the aimed a de_F, a di_F and a "
                         "dlambda_F of Eq. 14 hold)", "s"),
}


def pareto_front(cands, cost="carrier_dv_m_s"):
    """The feasible candidates not dominated in (objective, ``cost``), sorted by the cost:
    each has a lower objective than every candidate of smaller or equal cost before it."""
    pts = sorted((c for c in cands if c.feasible), key=lambda c: (getattr(c, cost), c.objective))
    front, best = [], math.inf
    for c in pts:
        if c.objective < best:
            front.append(c)
            best = c.objective
    return front
