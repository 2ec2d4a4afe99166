"""The design search under the verdict's rule (issue 35): the events the verdict judges along
each sample's trajectory (the camera, the R–N separation after burn 2, the 3-D distance,
recontact: :data:`safesep.mission.events.EVENT_TABLE`, the same definitions, windows, thresholds
and roles) counted for the designs the search recommends, and the margins of a recommended
design against a stated tolerance.

The search (:func:`safesep.studies.design.optimize.optimize_design`) has two stages on the SAME common
samples:

1. *Search*: differential evolution over the aimed orbit (and u1), each aimed orbit at its
   best admissible k and p of the exact sweep of approach and evaporation (the linear
   engine's kernel), every Table 1 check and every check along the nominal trajectory
   (:func:`safesep.mission.design.trajectory_checks`: the verdict's windows and camera) hard
   where the verdict's event is hard. An advisory camera adds, in this stage, the penalty
   weight times the fraction of the camera window the *nominal* trajectory is out of view.
2. *The verdict's rule*: the baseline and the candidates in the order of stage 1 (distinct
   designs, until one is accepted, at most :data:`VERDICT_STAGE_MAX`) get the physical events
   counted on the common samples (:func:`safesep.truth.fields.linear_physical_fields`, the
   linear twin of the truth engine); a design is accepted only if the 95 % upper bound of every
   hard event is at most its threshold, and an advisory event's exceedance is its penalty. The
   recommendation is the accepted design (the first of stage 1's order, or the baseline) of the
   smallest risk plus penalty.

>>> KNIFE_EDGE_FRACTION
0.01
"""

from __future__ import annotations

import concurrent.futures as cf
import math

import numpy as np

from ...mission.events import EVENT_TABLE, evaluable, flag, physical_rows
from ..acceptance.chance import acceptance_status, advisory_penalty
from ..acceptance.chance import violation as acceptance_violation
from ..acceptance.safetycase import thresholds_of

__all__ = ["VERDICT_STAGE_MAX", "KNIFE_EDGE_FRACTION", "PHYSICAL_EVENTS", "physical_counts", "fields_counts",
           "VerdictCounts", "count_verdict_events", "apply_verdict_rule", "smallest_margins", "knife_edge"]

#: Designs of stage 1 (distinct aimed orbit, k and p, best first) counted on the verdict's events.
VERDICT_STAGE_MAX = 6

#: A margin is a knife edge when it is within this fraction of its limit (a design check) or of
#: its threshold (an event's 95 % upper bound): the tolerance the search states.
KNIFE_EDGE_FRACTION = 0.01

#: The verdict's judged events counted along each sample's trajectory (not by the engine's sweep).
PHYSICAL_EVENTS = tuple(e.name for e in EVENT_TABLE if e.acceptance and e.group == "physical")


def physical_counts(mission, design, samples, seed, p_m_s, start=0, workers=None, fast=None):
    """The verdict's physical events of ``design`` (of ``mission``) at |p| = ``p_m_s`` [m/s] on
    samples ``start`` .. ``start + samples - 1`` of run ``seed`` (the engine's draws, the linear
    model of the fast dynamics ``fast`` along each trajectory): ({event: count},
    {"rn_min_after_burn2_m", "d3_min_m": the smallest over the samples [m]})."""
    from ...engine.model import Model
    from ...truth.fields import linear_physical_fields

    fields = linear_physical_fields(mission, samples=int(samples), seed=int(seed), p_m_s=float(p_m_s),
                                    model=Model.from_mission(mission, design, fast), first_sample=int(start),
                                    workers=workers)
    return fields_counts(mission, design, fields)


def fields_counts(mission, design, fields):
    """:func:`physical_counts` of the linear physical fields ``fields`` already computed
    (:func:`safesep.truth.fields.linear_physical_fields`, e.g. the safety case's of the same releases)."""
    rows = physical_rows(fields)
    th = thresholds_of(mission, design.bounds_m["ade"][1], design.bounds_m["adi"][1])
    counts = {e.name: int(np.count_nonzero(flag(e, rows, th))) for e in EVENT_TABLE
              if e.name in PHYSICAL_EVENTS and evaluable(e, rows)}
    minima = {k: float(np.nanmin(fields[k])) if np.any(np.isfinite(fields[k])) else math.nan
              for k in ("rn_min_after_burn2_m", "d3_min_m")}
    return counts, minima


class VerdictCounts:
    """The verdict's physical events (:func:`physical_counts`) of designs of one ``mission`` on
    the fast dynamics ``fast``, counted in a background thread from the moment a design is known
    (:meth:`start`; the kernels release the GIL, so they run while the search's Python evaluates
    other designs), or given (:meth:`give`); :func:`count_verdict_events` of an evaluator of the
    same mission and dynamics takes them (:meth:`take`) instead of counting again. The numbers are
    those of :func:`physical_counts` (the bits depend on no thread). A context manager: on exit
    its thread ends (a count not taken is dropped)."""

    def __init__(self, mission, fast, workers=None, design=None):
        self.mission, self.fast, self.workers = mission, fast, workers
        self.design = design  # the mission's own design, made once per mission (None: designed here)
        self._pool = cf.ThreadPoolExecutor(max_workers=1, thread_name_prefix="safesep-verdict")
        self._jobs = {}
        self._designs = {}  # candidate (aimed orbit, k, u1) -> (mission, design): each designed once

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._pool.shutdown(wait=True, cancel_futures=True)

    @staticmethod
    def _key(c, samples, seed, start):
        return float(c.ade_m), float(c.adi_m), c.k, float(c.p_m_s), float(c.u1_deg), int(samples), int(seed), int(start)

    def _design(self, c):
        from ...mission.design import design_separation

        key = (float(c.ade_m), float(c.adi_m), c.k, float(c.u1_deg))
        if key not in self._designs:
            mission = self.mission.replace(aim={"ade_m": float(c.ade_m), "adi_m": float(c.adi_m), "k": c.k},
                                           deployer={"u1_deg": float(c.u1_deg)})  # CrnEvaluator.mission_for's
            self._designs[key] = mission, design_separation(mission, checks=False)
        return self._designs[key]

    def start(self, c, samples, seed, start=0):
        """Begin counting candidate ``c`` (its aimed orbit, k, p and u1) on samples ``start`` ..
        ``start + samples - 1`` of run ``seed`` (once; a candidate without a design: nothing)."""
        key = self._key(c, samples, seed, start) if c.k is not None and c.p_m_s is not None else None
        if key is not None and key not in self._jobs:
            mission, design = self._design(c)
            self._jobs[key] = self._pool.submit(physical_counts, mission, design, samples, seed, c.p_m_s, start,
                                                self.workers, self.fast)

    def give(self, c, samples, seed, start, fields):
        """Candidate ``c``'s counts from its linear physical ``fields`` of those samples, computed elsewhere."""
        fut = cf.Future()
        fut.set_result(fields_counts(*self._design(c), fields))
        self._jobs[self._key(c, samples, seed, start)] = fut

    def own(self):
        """The mission's own design at its own p as the search's baseline candidate has it
        (:meth:`safesep.studies.design.optimize.CrnEvaluator.at`): its aimed orbit, k, p and u1."""
        from types import SimpleNamespace
        from ...constants import DEG_RAD
        from ...mission.design import design_separation

        d = design_separation(self.mission, checks=False) if self.design is None else self.design
        c = SimpleNamespace(ade_m=d.ade_f_m, adi_m=d.adi_f_m, k=d.k, p_m_s=float(self.mission.montecarlo.p_m_s),
                            u1_deg=d.u1_rad / DEG_RAD)
        if self.design is not None:  # the mission's own design is this candidate's (not designed again)
            self._designs.setdefault((float(c.ade_m), float(c.adi_m), c.k, float(c.u1_deg)), (self.mission, d))
        return c

    def take(self, ev, c):
        """(counts, minima) of candidate ``c`` on the samples of evaluator ``ev`` if started or
        given for them (waits for it), else None."""
        if c.k is None or c.p_m_s is None or ev.fast != self.fast or ev.mission != self.mission:
            return None
        fut = self._jobs.get(self._key(c, ev.samples, ev.seed, ev.start))
        return None if fut is None else fut.result()


def _key(c):
    return (round(c.ade_m, 6), round(c.adi_m, 6), c.k, round(float(c.p_m_s), 9), round(c.u1_deg, 6))


def count_verdict_events(ev, c, workers=None):
    """Candidate ``c`` of the search ``ev`` (:class:`safesep.studies.design.optimize.CrnEvaluator`) with
    the verdict's physical events counted on ev's common samples: its counts, acceptance,
    penalty (the exact advisory exceedance, replacing stage 1's nominal estimate), feasibility
    and reason updated in place. A candidate without a design (k or p None) is left as it is."""
    from ...mission.design import design_separation

    if c.k is None or c.p_m_s is None:
        return c
    vc = getattr(ev, "verdict_counts", None)  # counted already, or being counted (VerdictCounts)
    got = None if vc is None else vc.take(ev, c)
    if got is None:
        mission = ev.mission_for(c.ade_m, c.adi_m, c.k, c.u1_deg)
        got = physical_counts(mission, design_separation(mission, checks=False), ev.samples, ev.seed, c.p_m_s,
                              ev.start, workers, ev.fast)
    counts, minima = got
    c.counts = {**c.counts, **counts}
    c.minima_m = minima
    c.acceptance = acceptance_status(c.counts, ev.samples, ev.roles)
    c.penalty = advisory_penalty(c.acceptance, ev.penalty_weight)
    c.verdict_rule = True
    bad = [ch for ch in c.checks if ch.fails]
    failed = [a for a in c.acceptance if a["status"] == "FAIL"]
    c.feasible = not bad and not failed
    c.violation = (sum(-ch.margin / max(abs(ch.limit), 1e-9) for ch in bad if math.isfinite(ch.margin))
                   + acceptance_violation(c.acceptance))
    c.reason = "; ".join(f"{ch.identifier}: {ch.description}" for ch in bad) or "; ".join(
        f"acceptance {a['event']}: 95 % upper bound {a['upper95']:.4g} above {a['threshold']:.4g} ({a['field']})"
        for a in failed) or None
    return c


def apply_verdict_rule(ev, candidates, baseline, score, workers=None):
    """Stage 2 (module docstring): the baseline, then the distinct feasible candidates of stage 1
    in the order of ``score`` (at most :data:`VERDICT_STAGE_MAX`), each counted on the verdict's
    events, until one is accepted. Returns (the accepted candidate of the smallest ``score``
    among those counted, the baseline included; or None; the candidates counted)."""
    count_verdict_events(ev, baseline, workers)
    seen, counted = {_key(baseline)} if baseline.k is not None else set(), []
    for c in sorted((c for c in candidates if c.feasible), key=score):
        if len(counted) >= VERDICT_STAGE_MAX:
            break
        if _key(c) in seen:
            continue
        seen.add(_key(c))
        counted.append(count_verdict_events(ev, c, workers))
        if c.feasible:
            break
    accepted = [c for c in counted + [baseline] if c.feasible]
    return (min(accepted, key=score) if accepted else None), counted


def smallest_margins(c, count=5):
    """The ``count`` smallest margins of candidate ``c``, relative to their limit: its hard and
    advisory design checks (value, limit, margin, unit) and its acceptance events (95 % upper
    bound against the threshold), each flagged ``broken`` (negative) or ``knife_edge`` (met,
    within :data:`KNIFE_EDGE_FRACTION` of its limit)."""
    rows = []
    for ch in c.checks:
        if ch.role == "proxy" or not math.isfinite(ch.margin) or (ch.waiver and not ch.passed):
            continue
        scale = abs(ch.limit) if ch.limit else 1.0
        rows.append({"kind": "check", "identifier": ch.identifier, "description": ch.description, "role": ch.role,
                     "value": ch.value, "limit": ch.limit, "margin": ch.margin, "unit": ch.unit,
                     "relative_margin": ch.margin / scale})
    for a in c.acceptance:
        rows.append({"kind": "event", "identifier": a["event"], "description": a["field"],
                     "role": "hard" if a["hard"] else "advisory", "value": a["upper95"], "limit": a["threshold"],
                     "margin": a["margin"], "unit": "-",
                     "relative_margin": a["margin"] / a["threshold"] if a["threshold"] else a["margin"]})
    rows.sort(key=lambda r: r["relative_margin"])
    for r in rows:
        r["broken"] = bool(r["relative_margin"] < 0.0)
        r["knife_edge"] = bool(0.0 <= r["relative_margin"] <= KNIFE_EDGE_FRACTION)
    return rows[:count]


def knife_edge(c):
    """The hard margins of ``c`` within :data:`KNIFE_EDGE_FRACTION` of their limits: identifiers."""
    return [r["identifier"] for r in smallest_margins(c, count=10 ** 6) if r["knife_edge"] and r["role"] == "hard"]
