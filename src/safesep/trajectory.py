"""The nominal relative trajectory of a design (no drag, no errors), in RTN: numpy only, so
the design checks (:mod:`safesep.verdict`) use it without importing matplotlib."""

from __future__ import annotations

import math

import numpy as np

from .design import Design
from .impulses import impulse_roe_change
from .roe import propagate_keplerian, roe_to_rtn

__all__ = ["nominal_trajectory"]


def nominal_trajectory(design: Design, p_m_s=0.0, revolutions_after=2.0, points_per_rev=360):
    """The nominal relative trajectory (no drag, no errors) in RTN [m]: the separation
    impulse ``design.dv1_rtn_m_s`` at u1, Keplerian motion (Eq. 2) to u2, the second impulse
    ``design.dv2_relative_rtn_m_s`` with its tangential component reduced in magnitude by
    |p| (Eq. 19), then ``revolutions_after`` revolutions.

    Returns a dict: ``u_before``, ``r_before`` (3, N) and ``u_after``, ``r_after`` (3, M).

    >>> from safesep.design import design_separation
    >>> t = nominal_trajectory(design_separation())
    >>> [round(float(abs(x)), 6) for x in t["r_before"][:, 0]]   # released at the carrier
    [0.0, 0.0, 0.0]
    """
    n = design.n_rad_s
    u1, u2 = design.u1_rad, design.u2_rad
    d1 = impulse_roe_change(np.asarray(design.dv1_rtn_m_s), u1, n)
    nb = max(2, int(points_per_rev * (u2 - u1) / (2 * math.pi)) + 1)
    u_before = np.linspace(u1, u2, nb)
    r_before, _ = roe_to_rtn(propagate_keplerian(d1, u1, u_before), u_before, n)
    dv2 = np.array(design.dv2_relative_rtn_m_s, dtype=float)
    dv2[1] -= math.copysign(abs(p_m_s), dv2[1])
    d2 = propagate_keplerian(d1, u1, u2) + impulse_roe_change(dv2, u2, n)
    na = max(2, int(points_per_rev * revolutions_after) + 1)
    u_after = np.linspace(u2, u2 + 2 * math.pi * revolutions_after, na)
    r_after, _ = roe_to_rtn(propagate_keplerian(d2, u2, u_after), u_after, n)
    return {"u_before": u_before, "r_before": r_before, "u_after": u_after, "r_after": r_after}
