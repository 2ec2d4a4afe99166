"""The design under J2 (issue 10, item 4): the deployer's u1 and the aimed e/i phase chosen
for the longest safety horizon under J2 (:mod:`safesep.studies.envelopes.horizon`), Table 1 kept.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math

import numpy as np

from ...constants import SECONDS_PER_DAY
from ...mission.design import Design, design_separation, release_tn_crossing_m
from ...errors import InfeasibleDesignError, InputError
from ...physics.impulses import kpi_release_impulse
from ...physics.execution import reduced_tangential_m_s
from ..envelopes.horizon import (GRID_STEP_S, HORIZON_DAYS, HorizonResult, first_time_below, j2_arc, oscillation_margin_m,
                      rn_distance_history, safety_horizon, sub_steps_for)
from ...mission.schema import Mission
from ...mission.files import default_mission
from ...physics.safety import min_rn_distance

__all__ = ["phased_design", "J2Design", "design_under_j2"]


def phased_design(design: Design, offset_rad, mission: Mission | None = None) -> Design:
    """``design`` with the aimed relative e vector turned by ``offset_rad`` from the paper's
    phase u1 + eta (Eq. 10), the same a de_F, a di_F, da_F = 0 and deployer magnitude.

    With du = k pi (k odd) Eq. (3) gives the final e vector (4 dv_T1 / n) along u1 plus
    ((dv_R1 - dv_R2) / n) along u1 - 90 deg (Eqs. 7-8 with chi = 0), so
    dv_T1 = -dv_T2 = (n a de_F / 4) cos(eta + offset), dv_R2 = dv_R1 + n a de_F sin(eta + offset),
    dv_N1 = n a di_F and dv_R1 from the deployer magnitude (Eq. 13). Offset 0 is the paper's.
    With ``mission`` the nearest T-N crossings (Figure 9, nominal and at the mission's sigma
    level of deployer under-performance) are those of the new release.

    >>> from safesep.mission.files import default_mission
    >>> d = design_separation(default_mission())
    >>> p = phased_design(d, 0.0)
    >>> bool(np.allclose(p.dv1_rtn_m_s, d.dv1_rtn_m_s) and np.allclose(p.dv2_relative_rtn_m_s, d.dv2_relative_rtn_m_s))
    True
    """
    n, ade, adi = design.n_rad_s, design.ade_f_m, design.adi_f_m
    phase = design.eta_rad + float(offset_rad)
    dv = math.sqrt(sum(x * x for x in design.dv1_rtn_m_s))
    dv1 = kpi_release_impulse(dv, ade, adi, n, phase, radial_sign=design.dv1_rtn_m_s[0],
                              normal_sign=design.dv1_rtn_m_s[2])
    if dv1 is None:
        raise InputError("horizon.phase_offset_deg", math.degrees(offset_rad), "deg",
                         "such that the deployer magnitude can reach a de_F, a di_F (Eq. 13)")
    dv_r1, dv_t1, _ = dv1
    dv2 = (dv_r1 + n * ade * math.sin(phase), -dv_t1, 0.0)
    crossings = {}
    if mission is not None:
        low = 1.0 - mission.errors.p_sigma_level * mission.errors.sigma_f1
        span = design.u2_rad - design.u1_rad
        crossings = {"nearest_tn_crossing_m": release_tn_crossing_m(dv1, n, span),
                     "nearest_tn_crossing_3sigma_m": release_tn_crossing_m(tuple(low * x for x in dv1), n, span)}
    return replace(design, dv1_rtn_m_s=dv1, dv2_relative_rtn_m_s=dv2,
                   dv2_carrier_burn_without_p_rtn_m_s=tuple(-x for x in dv2), **crossings)


def _nominal(mission, design, arc, p_m_s, grid):
    """Nominal E2 ROE [m], dB and the nominal safety horizon [s] of ``design`` on ``arc``."""
    drag_on = mission.drag.enabled and mission.drag.density_kg_m3 > 0.0
    db = design.delta_b_m2_kg if drag_on else 0.0
    dv2 = np.array(design.dv2_relative_rtn_m_s)
    dv2[1] = float(reduced_tangential_m_s(dv2[1], p_m_s))
    e2 = arc.roe_m(np.array(design.dv1_rtn_m_s), dv2, db)[0]
    step = float(grid[1] - grid[0]) if len(grid) > 1 else GRID_STEP_S
    t, _ = first_time_below(lambda t: rn_distance_history(arc, e2, t, db), grid,
                            mission.constraints.min_rn_distance_m, oscillation_margin_m(arc, db),
                            sub_steps_for(arc, step))
    return e2, float(t)


@dataclass(frozen=True)
class J2Design:
    """The separation chosen under J2 for the longest safety horizon (p01), against the
    paper's (u1 of the mission, phase offset 0). Horizons in seconds after burn 2."""

    u1_deg: float
    phase_offset_deg: float
    paper: HorizonResult
    best: HorizonResult
    searched: int

    @property
    def gain_s(self):
        """Nominal horizon gained [s] (inf - inf is reported as 0)."""
        a, b = self.best.nominal_safety_s, self.paper.nominal_safety_s
        return 0.0 if a == b else a - b

    def to_dict(self):
        p01 = self.best.safety_quantiles_s["p01"] - self.paper.safety_quantiles_s["p01"]
        return {"u1_deg": self.u1_deg, "phase_offset_deg": self.phase_offset_deg, "searched": self.searched,
                "paper": self.paper.to_dict(), "best": self.best.to_dict(),
                "gain_nominal_days": self.gain_s / SECONDS_PER_DAY if math.isfinite(self.gain_s) else None,
                "gain_p01_days": p01 / SECONDS_PER_DAY if math.isfinite(p01) else None}



def design_under_j2(mission: Mission | None = None, *, u1_step_deg=90.0, offsets_deg=None, samples=1000,
                    search_samples=1000, seed=None, p_m_s=None) -> J2Design:
    """Choose u1 (a grid of ``u1_step_deg``, and the mission's) and the aimed e/i phase offset
    (``offsets_deg``, default -40..40 deg by 4 deg) for the longest safety horizon under J2 at
    the 1 % level: the p01 of the horizon over ``search_samples`` Monte Carlo samples, the
    nominal horizon breaking ties. Kept are only designs whose Table 1 checks pass
    (:func:`design_separation` at that u1), whose nominal E2 keeps the minimum R-N distance and
    the along-track window, and whose release keeps the T-N crossing (Table 1, safety 4). The
    best and the paper's (mission u1, offset 0) are then evaluated over ``samples`` samples;
    with ``search_samples`` = ``samples`` (the default) the result is judged on the samples it
    was chosen on (p01 is an order statistic: a smaller search set can pick a phase whose 1 %
    tail already starts below the limit)."""
    mission = default_mission() if mission is None else mission
    p = mission.montecarlo.p_m_s if p_m_s is None else float(p_m_s)
    offsets = np.arange(-40.0, 40.5, 4.0) if offsets_deg is None else np.asarray(offsets_deg, dtype=float)
    grid = np.arange(0.0, HORIZON_DAYS * SECONDS_PER_DAY + 1.0, GRID_STEP_S)
    con = mission.constraints
    want = 1.0 if con.configuration == "leading" else -1.0
    u1s = sorted(set(np.arange(0.0, 360.0, float(u1_step_deg)).tolist()) | {mission.deployer.u1_deg})
    best = ((-1.0, -1.0), mission.deployer.u1_deg, 0.0)
    searched = 0
    for u1 in u1s:
        m = mission.replace(deployer={"u1_deg": float(u1)})
        try:
            d = design_separation(m)
        except InfeasibleDesignError:
            continue
        if any(c.fails for c in d.checks):
            continue
        arc = j2_arc(m, d)
        for off in offsets:
            try:
                dd = phased_design(d, math.radians(off), m)
            except InputError:
                continue
            e2, t = _nominal(m, dd, arc, p, grid)
            tn = dd.nearest_tn_crossing_3sigma_m
            if not (float(min_rn_distance(e2)) >= con.min_rn_distance_m
                    and con.adlambda_min_m <= want * e2[1] <= con.adlambda_max_m
                    and (tn is None or tn >= con.min_rn_distance_m)):  # Table 1, safety 4
                continue
            searched += 1
            h = safety_horizon(m, samples=search_samples, seed=seed, p_m_s=p, design=dd)
            score = (h.safety_quantiles_s["p01"], t)
            if score > best[0]:
                best = (score, float(u1), float(off))
    _, u1_best, off_best = best
    m_best = mission.replace(deployer={"u1_deg": u1_best})
    d_best = phased_design(design_separation(m_best), math.radians(off_best), m_best)
    return J2Design(u1_deg=u1_best, phase_offset_deg=off_best, searched=searched,
                    paper=safety_horizon(mission, samples=samples, seed=seed, p_m_s=p),
                    best=safety_horizon(m_best, samples=samples, seed=seed, p_m_s=p, design=d_best))
