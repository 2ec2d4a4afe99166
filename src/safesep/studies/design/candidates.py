"""The candidates of the design search and its result: one evaluated design on the common
samples (:class:`Candidate`: its risk, advisory penalty, checks and margins, the binding
constraints) and :class:`OptimizeResult` with its Pareto fronts and plain-JSON form
(:func:`design_dict`), as :func:`safesep.studies.design.optimize.optimize_design` returns them.

>>> c = Candidate(590.0, 400.0, 3, 0.055, 88.0, True, 1000, counts={"approach_e2": 2}, weights={"approach_e2": 1.0})
>>> c.risk_estimate, c.binding()
(0.002, [])
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from ..acceptance.chance import binding_events
from ...dynamics.fastdynamics import KEPLERIAN, FastDynamics
from .pareto import COSTS, pareto_front

__all__ = ["ACTIVE_FRACTION", "Candidate", "OptimizeResult", "design_dict"]

#: A constraint is *active* when its margin is within this fraction of its limit (or value).
ACTIVE_FRACTION = 0.01


@dataclass
class Candidate:
    """One evaluated design on the common samples; lengths in metres, impulses in m/s."""

    ade_m: float
    adi_m: float
    k: int | None
    p_m_s: float | None
    u1_deg: float
    feasible: bool
    samples: int
    counts: dict = field(default_factory=dict)  # event -> samples with the event at p_m_s
    weights: dict = field(default_factory=dict)
    checks: list = field(default_factory=list)  # safesep.mission.design.Check at p_m_s
    carrier_dv_m_s: float | None = None  # |commanded carrier burn| of the second maneuver
    violation: float = 0.0  # normalised sum of violated margins (0 when feasible)
    reason: str | None = None  # why infeasible (an InfeasibleDesignError, failed checks, a hard event)
    acceptance: list = field(default_factory=list)  # safesep.studies.acceptance.chance.acceptance_status of the counted events
    penalty: float = 0.0  # advisory events' weighted exceedance of their thresholds [-]
    time_to_window_s: float | None = None  # release to the second maneuver, (u2 - u1) / n [s]
    robust_score: float | None = None  # --robust: the worst score over the scaled dispersions
    nominal: dict | None = None  # the nominal trajectory's minima and camera (mission.camera.nominal_events)
    minima_m: dict | None = None  # smallest R–N after burn 2 and 3-D distance over the samples (stage 2)
    verdict_rule: bool = False  # counted on the verdict's events along each trajectory (studies.design.searchrule)

    @property
    def risk_estimate(self):
        """Weighted risk sum_e w_e count_e / N [-] (also of an infeasible design, which keeps its
        numbers); NaN when nothing was counted (no design: Table 2 or Eqs. 13-15 failed)."""
        if not self.counts:
            return math.nan
        return sum(self.weights[e] * self.counts.get(e, 0) for e in self.weights) / self.samples

    @property
    def objective(self):
        """What the search minimises: the risk plus the advisory events' penalty [-]."""
        return self.risk_estimate + self.penalty

    def margins(self):
        """Constraint identifier -> the smallest margin of its checks (positive = satisfied), the
        paper's proxies included (their identifiers say so)."""
        out = {}
        for c in self.checks:
            out[c.identifier] = min(out.get(c.identifier, math.inf), c.margin)
        return out

    def binding(self):
        """Identifiers of the violated or active checks (margin within ACTIVE_FRACTION)."""
        out = []
        for c in self.checks:
            if c.waiver and not c.passed:  # broken on purpose (WAIVED); a proxy that is active limits the search
                continue
            scale = max(abs(c.limit), abs(c.value) if math.isfinite(c.value) else 0.0)
            if (not c.passed or c.margin <= ACTIVE_FRACTION * scale) and c.identifier not in out:
                out.append(c.identifier)
        if self.reason and not self.checks:
            out.append(self.reason.split(":")[0])
        return out + binding_events(self.acceptance)


@dataclass
class OptimizeResult:
    """Outcome of :func:`optimize_design`; ``best`` is None when nothing is feasible."""

    mission_name: str
    samples: int
    seed: int
    weights: dict
    advisory_penalty: float
    bounds_m: dict
    best: Candidate | None
    baseline: Candidate
    candidates: list
    evaluations: int
    paired: dict | None
    binding: list
    infeasible: str | None = None
    roles: dict = field(default_factory=dict)  # safesep.studies.acceptance.chance.event_roles of the mission
    fast: FastDynamics = KEPLERIAN  # the fast dynamics searched on (safesep.dynamics.fastdynamics)
    confirmation: dict | None = None  # safesep.studies.design.confirm.confirm_result: fresh draws, truth model, robustness
    robust: bool = False  # the search minimised the worst score over the scaled dispersions
    contact_release: dict | None = None  # [optimize] u1_in_contacts: studies.design.contactwindows.contact_release_dict

    @property
    def dynamics(self) -> str:
        """The fast model's name (``keplerian`` or ``j2``, the JSON's ``dynamics``)."""
        return self.fast.name

    def pareto(self, cost="carrier_dv_m_s"):
        """The front of risk against ``cost`` (:data:`safesep.studies.design.pareto.COSTS`) over every
        evaluated design and the baseline."""
        return pareto_front(self.candidates + [self.baseline], cost)

    def pareto_by_k(self):
        """k -> the front among the designs of that k (the mission's design with its k)."""
        ks = sorted({c.k for c in self.candidates if c.feasible})
        return {k: pareto_front([c for c in self.candidates + [self.baseline] if c.k == k]) for k in ks}

    def to_dict(self):
        front = self.pareto()
        d = {"mission": self.mission_name, "samples": self.samples, "seed": self.seed,
             "objective": {"weights": self.weights,
                           "definition": " + ".join(f"{w:g} P({e})" for e, w in self.weights.items() if w > 0)},
             "search_domain_m": self.bounds_m, "evaluations": self.evaluations,
             "candidate_designs": len(self.candidates),
             "best": None if self.best is None else design_dict(self.best),
             "baseline": design_dict(self.baseline),
             "pareto": [dict(design_dict(c), paper_design=c is self.baseline) for c in front],
             "baseline_on_pareto_front": any(c is self.baseline for c in front),
             "pareto_by_k": {str(k): [dict(design_dict(c), paper_design=c is self.baseline) for c in f]
                             for k, f in self.pareto_by_k().items()},
             "pareto_time_to_window": [dict(design_dict(c), paper_design=c is self.baseline)
                                       for c in self.pareto("time_to_window_s")],
             "pareto_costs": {k: {"label": v[0], "unit": v[1]} for k, v in COSTS.items()},
             "acceptance_rule": {"events": self.roles, "advisory_penalty": self.advisory_penalty,
                                 "rule": "every Table 1 check passes and the 95 % Wilson upper bound of each "
                                         "hard event's probability on the common samples is at most its "
                                         "threshold; advisory events add advisory_penalty x (upper bound - "
                                         "threshold) to the score where above"},
             "dynamics": self.fast.name, "robust": self.robust, "binding": self.binding, "paired_best_vs_baseline": self.paired,
             "active_fraction": ACTIVE_FRACTION, "infeasible": self.infeasible, "confirmation": self.confirmation}
        if self.contact_release is not None:
            d["contact_release"] = self.contact_release
        return d


def design_dict(c: Candidate, flags=None):
    """Plain-JSON dict of a candidate: the design, its risk with interval, its margins."""
    from .searchrule import KNIFE_EDGE_FRACTION, knife_edge, smallest_margins

    risk = c.risk_estimate
    d = {"ade_m": c.ade_m, "adi_m": c.adi_m, "k": c.k, "p_m_s": c.p_m_s, "u1_deg": c.u1_deg,
         "feasible": c.feasible, "carrier_dv_m_s": c.carrier_dv_m_s, "time_to_window_s": c.time_to_window_s,
         "risk": {"estimate": None if math.isnan(risk) else risk,
                  "ci95": getattr(c, "ci95", None), "interval": getattr(c, "interval", None),
                  "counts": c.counts, "samples": c.samples},
         "acceptance": c.acceptance, "advisory_penalty": c.penalty, "robust_score": c.robust_score,
         "margins": c.margins(), "binding": c.binding(), "verdict_rule": c.verdict_rule,
         "nominal": c.nominal, "sample_minima_m": c.minima_m,
         "smallest_margins": smallest_margins(c) if c.checks else [],
         "knife_edge": knife_edge(c) if c.checks else [], "knife_edge_fraction": KNIFE_EDGE_FRACTION}
    if c.reason:
        d["reason"] = c.reason
    return d
