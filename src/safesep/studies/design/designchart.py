"""The design chart: the (a de_F, a di_F) plane with every Table 1 constraint as a labelled
boundary, the feasible region shaded, the optimized risk (common random numbers) as
contours, and the mission's and the optimized design marked.

Boundaries: the Table 2 bounds (Eqs. 11-12, safety 5 and 7) as lines; Eq. (13) (the
deployer's dv must cover the tangential and normal components) and the along-track window
of Eq. (15) for the optimized k (safety 1, visibility 1, from :func:`safesep.mission.design.final_adlambda_m`)
as curves; the checks that depend on k and p (safety 3, 4, 5 (along the nominal trajectory, burn 2 to E24),
Eq. 22) as the zero contour of their margin (:func:`safesep.mission.design.design_checks`) at the
optimized k and p. The shading and the risk are those of the best k and p at each aimed orbit
(stage 1 of the search: every hard check, the nominal trajectory's included, and the chance
constraints of approach and evaporation); the events along each sample's trajectory are counted
for the designs of the section's table (stage 2, :mod:`safesep.studies.design.searchrule`).

>>> from safesep.mission.files import default_mission
>>> from safesep.studies.design.optimize import optimize_design
>>> r = optimize_design(default_mission(), samples=500, candidates=10)
>>> c = design_chart_data(default_mission(), r, size=4)
>>> c.risk.shape, sorted(c.lines)[:2]
((4, 4), ['safety 6 (Eq. 11)', 'safety 7'])
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from ...mission.camera import nominal_events_of
from ...mission.design import baseline_impulses, design_checks, design_separation, final_adlambda_m
from ...errors import InfeasibleDesignError
from ...mission.schema import Mission
from .candidates import ACTIVE_FRACTION
from .optimize import CrnEvaluator
from .candidates import OptimizeResult
from .pareto import COSTS
from .searchrule import KNIFE_EDGE_FRACTION, knife_edge, smallest_margins

__all__ = ["ChartData", "design_chart_data", "design_chart_section",
           "SWEPT_CHECKS"]

#: Checks drawn as the zero contour of their margin at the optimized k and p.
SWEPT_CHECKS = ("safety 3", "safety 4", "safety 5", "Eq. (22)")


@dataclass
class ChartData:
    """Grids of the design chart; ``ade_m`` along x, ``adi_m`` along y, arrays (y, x)."""

    ade_m: np.ndarray
    adi_m: np.ndarray
    lines: dict  # label -> ("v" | "h", value [m]) of the Table 2 bounds
    eq13_ok: np.ndarray  # 1 where Eq. (13) holds
    adlambda_f_m: np.ndarray  # want * a dlambda_F of the optimized k (Eq. 14) [m]
    window_m: tuple
    margins: dict  # check identifier -> margin grid at the optimized k, p (NaN where undefined)
    feasible: np.ndarray  # 1 where some admissible k and p pass every check
    risk: np.ndarray  # optimized risk (NaN where infeasible)
    k: int | None
    p_m_s: float | None
    best: tuple | None  # (a de_F, a di_F, k) of the optimized design
    baseline: tuple
    binding: list = field(default_factory=list)
    samples: int = 0
    fixed_k: bool = False
    fixed_p: bool = False  # feasibility and risk at the chart's k and p (the mission's), not the best p
    best_p_m_s: float | None = None


def design_chart_data(mission: Mission, result: OptimizeResult, size=30, samples=None, k=None, p_m_s=None,
                      fixed_p=False) -> ChartData:
    """Evaluate the chart of ``mission`` on a ``size`` x ``size`` grid around Table 2 with the
    samples of ``result`` (same seed; ``samples`` default: ``result.samples``). With ``k``
    (and ``p_m_s`` [m/s] for the p-dependent checks) the chart is that of one k: feasibility
    and risk at that k (best p; with ``fixed_p``, at ``p_m_s`` itself, so that the mission's
    own design reads its own risk); default: the optimized k and p, risk over every k."""
    # Feasibility (Table 1 and the hard events' chance constraints) and the risk at each aimed
    # orbit; the advisory events' penalty (a kernel run more per orbit) is left out of the chart.
    ev = CrnEvaluator(mission.replace(optimize={"advisory_penalty": 0.0}), result.samples if samples is None else samples,
                      result.seed, result.weights)
    b = result.bounds_m or ev.bounds()
    lo_e, hi_e = b["ade"]
    lo_i, hi_i = b["adi"]
    pad_e, pad_i = 0.3 * (hi_e - lo_e) + 10.0, 0.2 * (hi_i - lo_i) + 10.0
    ade = np.linspace(max(1.0, lo_e - pad_e), hi_e + pad_e, size)
    adi = np.linspace(max(1.0, lo_i - pad_i), hi_i + pad_i, size)
    best = result.best
    fixed_k = k
    if k is None:
        k, p = (best.k, best.p_m_s) if best is not None else (mission.aim.k, mission.montecarlo.p_m_s)
    else:
        p = mission.montecarlo.p_m_s if p_m_s is None else float(p_m_s)
    want = 1.0 if mission.constraints.configuration == "leading" else -1.0
    eq13 = np.zeros((size, size))
    adl = np.full((size, size), np.nan)
    margins = {c: np.full((size, size), np.nan) for c in SWEPT_CHECKS}
    feas = np.zeros((size, size))
    risk = np.full((size, size), np.nan)
    made = _designs(ev, ade, adi, k)
    if fixed_p:  # the nominal events of every design at the chart's k and p at once (the same bits)
        nominal_events_of([d for _, d, _ in made.values() if d is not None], mission, p)
    for iy, y in enumerate(adi):
        for ix, x in enumerate(ade):
            m, d, impulses = made.get((iy, ix), (None, None, None))
            if m is None:  # Eq. (13) fails: no impulses
                continue
            _, _, adl_star, ada1 = impulses
            eq13[iy, ix] = 1.0
            adl[iy, ix] = want * final_adlambda_m(k, ada1, adl_star)
            cand = (ev.at(x, y, k, p, designed=(m, d) if d is not None else None) if fixed_p else
                    ev.evaluate(x, y, k=fixed_k))
            if d is not None:  # the margins at the chart's k and p (the candidate's own where it is at them)
                checks = cand.checks if fixed_p and cand.checks else design_checks(d, m, p)
                for c in checks:
                    if c.identifier in margins and math.isfinite(c.margin) and c.role != "proxy" and not c.waiver:
                        cur = margins[c.identifier][iy, ix]
                        margins[c.identifier][iy, ix] = c.margin if not cur <= c.margin else cur
            if cand.feasible:
                feas[iy, ix] = 1.0
                risk[iy, ix] = cand.risk_estimate
    ade_lo_label = "safety 6 (Eq. 11)" if ev.n_rad_s and lo_e > mission.constraints.min_rn_distance_m else "safety 5"
    lines = {ade_lo_label: ("v", lo_e), "visibility 2 proxy (Eq. 12)": ("v", hi_e),
             "safety 7": ("h", lo_i), "visibility 3 proxy (Eq. 12)": ("h", hi_i)}
    con = mission.constraints
    return ChartData(ade, adi, lines, eq13, adl, (con.adlambda_min_m, con.adlambda_max_m), margins, feas, risk, k, p,
                     None if best is None else (best.ade_m, best.adi_m, best.k),
                     (result.baseline.ade_m, result.baseline.adi_m), list(result.binding), ev.samples,
                     fixed_k is not None, bool(fixed_p), None if best is None else best.p_m_s)


def _designs(ev, ade, adi, k):
    """{(iy, ix): (mission, design or None, its :func:`baseline_impulses`)} of the chart's aimed
    orbits at ``k`` where Eq. (13) holds; the design None where the design itself is infeasible."""
    out = {}
    for iy, y in enumerate(adi):
        for ix, x in enumerate(ade):
            m = ev.mission_for(x, y, k, ev.mission.deployer.u1_deg)
            try:
                impulses = baseline_impulses(m, ev.n_rad_s)
            except InfeasibleDesignError:
                continue
            try:
                out[(iy, ix)] = (m, design_separation(m, checks=False), impulses)
            except InfeasibleDesignError:
                out[(iy, ix)] = (m, None, impulses)
    return out


def design_chart_section(result: OptimizeResult, figure_name="design_chart.png"):
    """The report's section (plain data for a template): the optimized and the mission's
    design with their margins and the binding constraints, and the chart's file name."""
    def row(name, c):
        risk = c.risk_estimate
        return {"design": name, "ade_m": c.ade_m, "adi_m": c.adi_m, "k": c.k, "p_m_s": c.p_m_s,
                "risk": None if math.isnan(risk) else risk, "ci95": getattr(c, "ci95", None),
                "feasible": c.feasible, "reason": c.reason, "verdict_rule": c.verdict_rule,
                "margins": c.margins(), "binding": c.binding(), "sample_minima_m": c.minima_m, "nominal": c.nominal,
                "smallest_margins": smallest_margins(c) if c.checks else [],
                "knife_edge": knife_edge(c) if c.checks else []}

    def point(c):
        return {"risk": c.risk_estimate, "advisory_penalty": c.penalty, "carrier_dv_m_s": c.carrier_dv_m_s,
                "time_to_window_s": c.time_to_window_s, "ade_m": c.ade_m, "adi_m": c.adi_m, "k": c.k, "p_m_s": c.p_m_s, "paper_design": c is result.baseline}

    rows = [row("mission", result.baseline)] + ([row("optimized", result.best)] if result.best else [])
    for r, c in zip(rows, [result.baseline] + ([result.best] if result.best else [])):
        r["acceptance"] = c.acceptance
    return {"title": "Design chart and optimizer margins", "figure": figure_name, "rows": rows,
            "binding": result.binding, "active_fraction": ACTIVE_FRACTION, "infeasible": result.infeasible,
            "knife_edge_fraction": KNIFE_EDGE_FRACTION,
            "samples": result.samples, "seed": result.seed, "paired": result.paired,
            "pareto": {cost: {"label": label, "unit": unit, "front": [point(c) for c in result.pareto(cost)]}
                       for cost, (label, unit) in COSTS.items()},
            "confirmation": result.confirmation}
