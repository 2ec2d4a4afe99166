"""Design search: the aimed a de_F, a di_F (inside Table 2), the admissible odd k, p and,
when the mission frees it, u1 that minimise the weighted Monte Carlo risk under every
Table 1 constraint.

Common random numbers: the dispersions are drawn once (:func:`safesep.engine.rng.draw_dispersions`)
and every candidate design re-evaluates the compiled per-sample model
(:func:`safesep.engine.kernel.simulate_rows`) on the *same* draws, so differences between designs
are not sampling noise. For each aimed orbit and k the exact p sweep
(:func:`safesep.engine.sweep.sweep_counts`) gives the risk at every p of the mission's grid at
once; events outside the sweep (:data:`NON_SWEEP`), when weighted, are evaluated exactly at
the :data:`P_CANDIDATES` best p of the sweep part (the per-sample T-N crossing search, whose
cost grows with k, runs only when its event is weighted, and for the reported designs). The continuous part (a de_F, a di_F[, u1])
is searched by :func:`scipy.optimize.differential_evolution` (seeded, deterministic); an
infeasible candidate scores 1 + its normalised violation, so the search moves towards the
feasible region.

>>> from safesep.mission.files import default_mission
>>> m0 = default_mission().replace(acceptance={"recontact_max": 0.001})  # 1e-4 needs 38 411 samples
>>> r = optimize_design(m0.replace(optimize={"candidates": 12}), samples=4000, seed=1)
>>> b, m = r.best, r.baseline
>>> b.feasible, all(a["upper95"] <= a["threshold"] for a in b.acceptance if a["hard"])
(True, True)
>>> b.penalty < m.penalty  # fewer samples out of the camera's view than the paper's design
True
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy import optimize as _sopt

from ...engine.affine import GRID_EVENTS, rows_at_p, visibility_counts
from ..acceptance.chance import acceptance_status, advisory_penalty, event_roles, grid_penalty, max_count
from ..acceptance.chance import min_samples
from ..acceptance.chance import violation as acceptance_violation
from .candidates import ACTIVE_FRACTION, Candidate, OptimizeResult
from .contactwindows import contact_release_dict, contact_u1_windows
from ...constants import DEG_RAD
from ...mission.camera import nominal_events
from ...mission.design import design_checks, design_separation, table2_bounds, carrier_orbit
from ...errors import InfeasibleDesignError, InputError
from ...engine.kernel import N_FIELDS, mc_kernel, simulate_rows
from ...mission.schema import Mission
from ...mission.files import default_mission
from .objective import WEIGHTED_EVENTS, mission_weights, parse_objective
from ...engine.model import Model
from ...dynamics.fastdynamics import FastDynamics, fast_dynamics
from ...engine.outcomes import EVENTS, SWEEP_EVENTS, event_flags
from ...engine.reference import rows_dict
from .robust import scaled_missions
from ...engine.rng import draw_dispersions
from .paired import _any_event, _risk_interval, mcnemar_exact
from .pareto import pareto_front
from .searchrule import apply_verdict_rule, count_verdict_events
from ...engine.sweep import mission_p_grid, sweep_counts

__all__ = ["OptimizeResult", "Candidate", "CrnEvaluator", "optimize_design", "mission_weights", "parse_objective",
           "mcnemar_exact", "pareto_front", "ACTIVE_FRACTION", "NON_SWEEP", "P_CANDIDATES", "WEIGHTED_EVENTS"]

#: Events whose probability is not affine-swept in p (evaluated at a few p only).
NON_SWEEP = tuple(e for e in EVENTS if e not in SWEEP_EVENTS)
#: Threads of the search's population (:meth:`CrnEvaluator.map`), each candidate's kernel run without the GIL.
SEARCH_THREADS = 2
_THREAD = threading.local()
_DRAW_LOCK = threading.Lock()
#: p values (best of the sweep part) at which weighted non-sweep events are evaluated.
P_CANDIDATES = 8
#: Score of an infeasible design, plus its violation: above every feasible score (a risk plus an
#: advisory penalty of at most ``optimize.advisory_penalty`` <= 1e6 per event).
INFEASIBLE_SCORE = 1e7
#: The nominal trajectory's numbers a candidate keeps (:func:`safesep.mission.camera.nominal_events`).
NOMINAL_SHOWN = ("rn_min_after_burn2_m", "d3_min_m", "cam_out_frac", "first_out_s", "range_max_m")


class CrnEvaluator:
    """Risk of any design of ``mission`` on one fixed set of drawn samples (common random
    numbers: samples ``start`` .. ``start + samples - 1`` of run ``seed``) under the chance
    constraints of the acceptance events (:mod:`safesep.studies.acceptance.chance`); every evaluated design is
    kept in :attr:`history`. Every design's model has the fast dynamics ``fast`` (default: the
    mission's, :func:`safesep.dynamics.fastdynamics.fast_dynamics`)."""

    def __init__(self, mission: Mission, samples, seed, weights=None, start=0, fast: FastDynamics | None = None):
        self.mission = mission
        self.fast = fast_dynamics(mission) if fast is None else fast
        self.samples = int(samples)
        self.seed = int(seed)
        self.start = int(start)
        self.weights = mission_weights(mission) if weights is None else dict(weights)
        self.disp = None  # drawn with the first model built: the draws do not depend on the design
        self.grid = mission_p_grid(mission)
        self.n_rad_s = carrier_orbit(mission).n_rad_s
        self.history = []
        #: :class:`safesep.studies.design.searchrule.VerdictCounts` whose counts this evaluator takes (None: none).
        self.verdict_counts = None
        self.roles = event_roles(mission)
        self.penalty_weight = float(mission.optimize.advisory_penalty)
        #: Hard sweep events -> the largest count whose upper bound meets the threshold.
        self.max_counts = {e: max_count(r["threshold"], self.samples) for e, r in self.roles.items()
                           if r["hard"] and (e in SWEEP_EVENTS or e in GRID_EVENTS)}
        accepted = [e for e, r in self.roles.items() if r["hard"] or self.penalty_weight > 0.0]
        self._non_sweep = [e for e in NON_SWEEP if self.weights.get(e, 0.0) > 0.0 or e in accepted]
        self._tn = self.weights.get("tn_crossing_below_min", 0.0) > 0.0
        #: The non-sweep events are counted at every p of the grid at once (affine.visibility_counts).
        self._grid = bool(self._non_sweep) and set(self._non_sweep) <= set(GRID_EVENTS) and not self._tn

    def _log(self):
        """Where :meth:`evaluate` records its candidates: the history, or the list of the one
        evaluation a thread of :meth:`map` runs (put in the history in the population's order)."""
        own = getattr(_THREAD, "history", None)
        return self.history if own is None else own

    def map(self, fn, xs):
        """``[fn(x) for x in xs]`` on :data:`SEARCH_THREADS` threads (the kernels release the GIL):
        the differential evolution's population (``updating="deferred"``: each generation's members
        evaluated before any is used, so the search is the same in any order); the history in the
        members' order, the same as evaluated one by one."""
        xs = list(xs)
        logs, out = [None] * len(xs), [None] * len(xs)

        def one(i):
            _THREAD.history = []
            try:
                out[i] = fn(xs[i])
            finally:
                logs[i], _THREAD.history = _THREAD.history, None

        with ThreadPoolExecutor(SEARCH_THREADS) as pool:
            list(pool.map(one, range(len(xs))))
        for log in logs:
            self.history.extend(log)
        return out

    def bounds(self):
        """Table 2 bounds {"ade": [lo, hi], "adi": [lo, hi]} [m] (raises if empty)."""
        return table2_bounds(self.mission, self.n_rad_s, check_aim=False)[3]

    def mission_for(self, ade_m, adi_m, k=None, u1_deg=None):
        dep = {} if u1_deg is None else {"u1_deg": float(u1_deg)}
        return self.mission.replace(aim={"ade_m": float(ade_m), "adi_m": float(adi_m), "k": k}, deployer=dep)

    def designed(self, ade_m, adi_m, k, u1_deg=None):
        """(mission, design) of one aimed orbit at ``k`` (:meth:`at`'s; raises
        :class:`InfeasibleDesignError`)."""
        u1 = self.mission.deployer.u1_deg if u1_deg is None else float(u1_deg)
        mission = self.mission_for(ade_m, adi_m, k, u1)
        return mission, design_separation(mission, checks=False)

    def _rows(self, design, mission, p, crossing=True):
        """The kernel's rows on the common draws; ``crossing=False`` skips each sample's T-N
        crossing search (its row is NaN: no event), whose cost grows with k."""
        model = Model.from_mission(mission, design, self.fast)
        if self.disp is None:
            with _DRAW_LOCK:  # drawn once, by the first thread that needs them
                if self.disp is None:
                    self.disp = draw_dispersions(model, self.seed, self.start, self.start + self.samples)
        if crossing:
            return model, rows_dict(simulate_rows(model, self.disp, p))
        prm = model.kernel_params(abs(float(p)))._replace(span_rad=0.0)
        out = np.empty((N_FIELDS, self.samples))
        d = self.disp
        mc_kernel(d.f1, d.f2, d.eps1_rad, d.eps2_rad, d.delta_b_m2_kg, prm, out)
        return model, rows_dict(out)

    def flags(self, design, mission, p, crossing=True):
        """event -> per-sample bool flags of ``design`` at |p| = ``p`` [m/s] (every event;
        ``crossing=False``: no T-N crossing event)."""
        model, rows = self._rows(design, mission, p, crossing)
        return dict(zip(EVENTS, event_flags(rows, model.thresholds())))

    def at(self, ade_m, adi_m, k, p_m_s, u1_deg=None, crossing=True, designed=None):
        """The candidate of one fixed design (k and p given), e.g. the mission's own
        (``crossing=False``: the T-N crossing event not counted); ``designed``: its (mission,
        design) of :meth:`designed`, made already (a design chart's, their nominal events together)."""
        u1 = self.mission.deployer.u1_deg if u1_deg is None else float(u1_deg)
        try:
            mission, design = self.designed(ade_m, adi_m, k, u1) if designed is None else designed
        except InfeasibleDesignError as exc:
            return self._infeasible(ade_m, adi_m, u1, exc)
        fl = self.flags(design, mission, p_m_s, crossing)
        return self._candidate(design, mission, p_m_s, {e: int(v.sum()) for e, v in fl.items()
                                                        if crossing or e != "tn_crossing_below_min"})

    def evaluate(self, ade_m, adi_m, u1_deg=None, k=None):
        """The best candidate over the admissible k (or the given ``k``) and the p grid of
        one aimed orbit."""
        u1 = self.mission.deployer.u1_deg if u1_deg is None else float(u1_deg)
        try:
            ks = design_separation(self.mission_for(ade_m, adi_m, None, u1), checks=False).k_admissible
            if k is not None:
                ks = [k] if k in ks else design_separation(self.mission_for(ade_m, adi_m, k, u1), checks=False).k_admissible
        except InfeasibleDesignError as exc:
            c = self._infeasible(ade_m, adi_m, u1, exc)
            self._log().append(c)
            return c
        best = None
        for k in ks:
            mission = self.mission_for(ade_m, adi_m, k, u1)
            c = self._best_p(design_separation(mission, checks=False), mission)
            self._log().append(c)
            if best is None or _score(c) < _score(best):
                best = c
        return best

    def _best_p(self, design, mission):
        p0 = float(self.grid[0])
        model, rows = self._rows(design, mission, p0, crossing=self._tn)
        th = model.thresholds()
        sw = sweep_counts(rows, p0, th, self.grid)
        affine = None  # (a second p, its rows): the non-sweep events at any p without a kernel run per p
        if self._non_sweep and not self._tn:
            p1 = float(self.grid[-1]) if self.grid[-1] != p0 else p0 + 1.0
            affine = (p1, self._rows(design, mission, p1, crossing=False)[1])
        if self._grid:
            sw = dict(sw, visibility_e2=visibility_counts(rows, p0, affine[1], affine[0], self.grid, th.ade_max_m,
                                                          th.adi_max_m))
        part = sum(self.weights.get(e, 0.0) * np.asarray(sw[e]) for e in sw) / self.samples
        if self._grid:
            part = part + grid_penalty(sw, self.samples, self.roles, self.penalty_weight)
        # The p that meet the hard events' chance constraints first, each group by risk (+ penalty).
        meets = np.ones(self.grid.size, dtype=bool)
        for e, cmax in self.max_counts.items():
            if e in sw:
                meets &= np.asarray(sw[e]) <= cmax
        order = np.lexsort((part, ~meets))
        tried, least = 0, None
        best = None
        prefilter = None  # the p whose nominal trajectory meets the hard minima, once the first p failed
        for j in order:
            p = float(self.grid[j])
            if prefilter is not None and not prefilter[j]:
                continue
            nominal = nominal_events(design, mission, p)
            checks = design_checks(design, mission, p, events=nominal)
            if any(c.fails for c in checks):
                if least is None:
                    least = (p, checks, nominal)
                if prefilter is None:
                    prefilter = self._minima_ok(design, mission)
                continue
            counts = {e: int(sw[e][j]) for e in sw}
            if self._non_sweep and self._tn:
                fl = self.flags(design, mission, p)
                counts.update({e: int(fl[e].sum()) for e in NON_SWEEP})
            elif self._non_sweep and not self._grid:
                rn = "rn_distance_below_min_e2" in self._non_sweep
                fl = dict(zip(EVENTS, event_flags(rows_at_p(rows, p0, affine[1], affine[0], p, rn), model.thresholds())))
                counts.update({e: int(fl[e].sum()) for e in self._non_sweep})
            c = self._candidate(design, mission, p, counts, checks, nominal)
            if best is None or _score(c) < _score(best):
                best = c
            tried += 1
            if not self._non_sweep or self._grid or tried >= P_CANDIDATES:
                break
        if best is not None:
            return best
        p, checks, nominal = least
        j = int(np.argmin(np.abs(self.grid - p)))
        return self._candidate(design, mission, p, {e: int(sw[e][j]) for e in sw}, checks, nominal)

    def _minima_ok(self, design, mission):
        """(G,) bool over the p grid: the nominal trajectory's R–N separation after burn 2 and 3-D
        distance meet their limits where those checks are hard (one vectorised evaluation)."""
        ev = nominal_events(design, mission, self.grid, camera_events=False)
        con, ok = mission.constraints, np.ones(self.grid.size, dtype=bool)
        for prefix, key, limit in (("passive_safety", "rn_min_after_burn2_m", con.min_rn_distance_m),
                                   ("distance_3d", "d3_min_m", con.min_distance_3d_m)):
            if not getattr(mission.acceptance, f"{prefix}_advisory"):
                ok &= np.asarray(ev[key]) >= limit
        return ok

    def _candidate(self, design, mission, p, counts, checks=None, nominal=None):
        """One design at |p| = ``p``: its counts (kept also when a check fails: an infeasible
        design keeps its numbers and says why), acceptance, stage-1 penalty and feasibility."""
        if checks is None:
            nominal = nominal_events(design, mission, p)
            checks = design_checks(design, mission, p, events=nominal)
        model = Model.from_mission(mission, design, self.fast)
        dv2 = float(np.linalg.norm(model.commanded_dv2_m_s(p)))
        bad = [c for c in checks if c.fails]
        violation = sum(-c.margin / max(abs(c.limit), 1e-9) for c in bad if math.isfinite(c.margin))
        acc = acceptance_status(counts, self.samples, self.roles)
        failed = [a for a in acc if a["status"] == "FAIL"]
        reason = "; ".join(f"{c.identifier}: {c.description}" for c in bad) or "; ".join(
            f"acceptance {a['event']}: 95 % upper bound {a['upper95']:.4g} above {a['threshold']:.4g} ({a['field']})"
            for a in failed) or None
        penalty = advisory_penalty(acc, self.penalty_weight)
        cam = self.roles.get("camera_out")
        if cam is not None and not cam["hard"] and nominal is not None and "camera_out" not in counts:
            penalty += self.penalty_weight * float(nominal["cam_out_frac"])  # stage 1's estimate (searchrule)
        nom = None if nominal is None else {k: float(nominal[k]) for k in NOMINAL_SHOWN}
        return Candidate(design.ade_f_m, design.adi_f_m, design.k, p, design.u1_rad / DEG_RAD, not bad and not failed,
                         self.samples, counts, self.weights, checks, dv2,
                         violation + acceptance_violation(acc), reason, acc,
                         penalty, (design.u2_rad - design.u1_rad) / design.n_rad_s, nominal=nom)

    def _infeasible(self, ade_m, adi_m, u1, exc):
        short = exc.shortfall if exc.shortfall is not None else 1.0
        scale = self.mission.deployer.dv_m_s if exc.unit == "m/s" else self.mission.constraints.adlambda_min_m
        return Candidate(float(ade_m), float(adi_m), None, None, float(u1), False, self.samples,
                         weights=self.weights, violation=1.0 + min(1.0, abs(short) / scale),
                         reason=f"{exc.constraint}: {exc}")


def _score(c: Candidate):
    """Search objective: the risk plus the advisory events' penalty, ties broken by a smaller
    carrier dv (below one sample's worth of risk); :data:`INFEASIBLE_SCORE` + violation when
    infeasible (a hard check or a hard acceptance event), above any feasible score."""
    if not c.feasible:
        return INFEASIBLE_SCORE + c.violation
    return c.risk_estimate + c.penalty + 0.1 / c.samples * min(1.0, c.carrier_dv_m_s / 10.0)


def _attach_interval(ev: CrnEvaluator, c: Candidate):
    """Per-sample flags of a feasible candidate, with its risk interval attached."""
    mission = ev.mission_for(c.ade_m, c.adi_m, c.k, c.u1_deg)
    fl = ev.flags(design_separation(mission, checks=False), mission, c.p_m_s)
    c.ci95, c.interval = _risk_interval(ev.weights, fl, ev.samples)
    c.counts = {**c.counts, **{e: int(v.sum()) for e, v in fl.items()}}  # every event (the weighted ones unchanged)
    c.acceptance = acceptance_status(c.counts, ev.samples, ev.roles)
    if c.verdict_rule:  # the exact advisory exceedance (stage 2); else stage 1's penalty stands
        c.penalty = advisory_penalty(c.acceptance, ev.penalty_weight)
    return fl


def _paired(ev: CrnEvaluator, best: Candidate, baseline: Candidate):
    """The risk intervals of the best design and the baseline, and their exact McNemar test on
    the common samples (None when the baseline has no design)."""
    fb = _attach_interval(ev, best)
    if baseline.k is None:
        return None
    fa = _attach_interval(ev, baseline) if baseline is not best else fb  # feasible or not (it says why when not)
    only_best, only_base, pval = mcnemar_exact(_any_event(ev.weights, fb), _any_event(ev.weights, fa))
    return {"test": "exact McNemar on the samples where exactly one design has a weighted event",
            "only_best": only_best, "only_baseline": only_base, "p_value": pval,
            "risk_difference": best.risk_estimate - baseline.risk_estimate,
            "baseline_feasible": bool(baseline.feasible)}


def optimize_design(mission: Mission | None = None, *, samples=None, seed=None, objective=None,
                    candidates=None, dynamics=None, robust=False, verdict_counts=None) -> OptimizeResult:
    """Search the safest design of ``mission`` on ``samples`` common draws of run ``seed``
    (defaults: the mission's) under the chance constraints of its acceptance events
    (:mod:`safesep.studies.acceptance.chance`); ``objective`` overrides the weights; ``candidates`` the
    number of aimed orbits evaluated (default: the mission's ``optimize.candidates``);
    ``dynamics`` the fast model's name (:data:`safesep.dynamics.fastdynamics.FAST_MODELS`, default the
    mission's ``[dynamics] fast_model``; every design's model takes the one :class:`FastDynamics`);
    ``robust``: minimise the worst score over the missions of :func:`safesep.studies.design.robust.scaled_missions`
    (each dispersion sigma 1.5 and 2 times, one at a time, on the same samples; 9 times the cost);
    ``verdict_counts`` (:class:`safesep.studies.design.searchrule.VerdictCounts` of the same mission and
    dynamics): the verdict's events of the baseline counted there while the search runs (the same numbers)."""
    mission = default_mission() if mission is None else mission
    if dynamics is not None:
        mission = mission.replace(dynamics={"fast_model": FastDynamics.named(dynamics, field="--dynamics").name})
    fast = fast_dynamics(mission)
    mc, opt = mission.montecarlo, mission.optimize
    samples = int(mc.samples if samples is None else samples)
    seed = int(mc.seed if seed is None else seed)
    if not 100 <= samples <= 10_000_000:
        raise InputError("--samples", samples, "-", "in [100, 1e+07] for optimize (all drawn at once)")
    if seed < 0:
        raise InputError("--seed", seed, "-", ">= 0")
    budget = int(opt.candidates if candidates is None else candidates)
    if not 10 <= budget <= 100_000:
        raise InputError("--candidates", budget, "-", "in [10, 100000]")
    ev = CrnEvaluator(mission, samples, seed, mission_weights(mission, objective), fast=fast)
    baseline = ev.at(mission.aim.ade_m, mission.aim.adi_m, mission.aim.k, mc.p_m_s)
    if verdict_counts is not None:  # stage 2 counts the baseline first: begun now, beside the search
        ev.verdict_counts = verdict_counts
        verdict_counts.start(baseline, samples, seed)
    extra = {"roles": ev.roles, "fast": fast, "robust": bool(robust)}
    try:
        bounds = ev.bounds()
    except InfeasibleDesignError as exc:
        return OptimizeResult(mission.name, samples, seed, ev.weights, ev.penalty_weight, {}, None, baseline, [], 0, None,
                              [exc.constraint], infeasible=str(exc), **extra)
    short = [e for e, r in ev.roles.items() if r["hard"] and max_count(r["threshold"], samples) < 0]
    if short:  # no design can meet these chance constraints on so few samples (the verdict's hard events)
        need = min_samples(min(ev.roles[e]["threshold"] for e in short))
        return OptimizeResult(mission.name, samples, seed, ev.weights, ev.penalty_weight, bounds, None, baseline, [], 0,
                              None, short, infeasible=f"with {samples} samples even no event has a 95 % upper bound "
                              f"at or below the threshold of {', '.join(short)}: at least {need} samples needed",
                              **extra)
    box = [tuple(bounds["ade"]), tuple(bounds["adi"])]
    u1_default = mission.deployer.u1_deg
    u1_free, u1_of, u1_start = opt.u1_free or opt.u1_in_contacts, float, u1_default
    if opt.u1_in_contacts:  # u1 walks along the arcs of mean u where a release fits in a contact
        windows = contact_u1_windows(mission)
        box.append((0.0, windows.total_deg))
        u1_of, u1_start = windows.u1_deg, windows.position(u1_default)
    elif opt.u1_free:
        box.append((opt.u1_min_deg, opt.u1_max_deg))
    box = [(lo, hi if hi > lo else lo + 1e-9) for lo, hi in box]

    scaled = [CrnEvaluator(m, samples, seed, ev.weights, fast=fast) for _, _, m in scaled_missions(mission)] if robust else []

    def score(c):
        if not robust or not c.feasible:
            return _score(c)
        if c.robust_score is None:  # the worst over the scaled dispersions, the nominal one included
            c.robust_score = max([_score(c)] + [_score(e.at(c.ade_m, c.adi_m, c.k, c.p_m_s, c.u1_deg, e._tn))
                                                for e in scaled])
        return c.robust_score

    def f(x):
        return score(ev.evaluate(x[0], x[1], u1_of(x[2]) if u1_free else u1_default))

    dims = len(box)
    popsize = 10
    maxiter = max(0, budget // (popsize * dims) - 1)
    x0 = [lo + (hi - lo) * min(max((v - lo) / (hi - lo), 0.0), 1.0 - 1e-12)  # the mission's aim, inside the box
          for v, (lo, hi) in zip((mission.aim.ade_m, mission.aim.adi_m, u1_start), box)]
    _sopt.differential_evolution(f, box, seed=seed, popsize=popsize, maxiter=maxiter, tol=0.0, polish=False,
                                 init="latinhypercube", x0=x0, updating="deferred", workers=ev.map)
    cands = list(ev.history)
    feas = [c for c in cands if c.feasible]
    paired = None
    if not feas:
        count_verdict_events(ev, baseline)  # the baseline keeps its numbers on the verdict's events
        least = min(cands, key=lambda c: c.violation)
        return OptimizeResult(mission.name, samples, seed, ev.weights, ev.penalty_weight, bounds, None, baseline, cands, len(cands),
                              None, least.binding(), infeasible=f"no feasible design found; closest: {least.reason}",
                              **extra)
    if robust:  # only the designs the search scored robustly (each aimed orbit's best k and p)
        feas = [c for c in feas if c.robust_score is not None] or feas
    # Stage 2 (studies.design.searchrule): the verdict's events along each trajectory, on the same samples.
    best, counted = apply_verdict_rule(ev, feas + ([baseline] if baseline.feasible else []), baseline, score)
    if best is None:
        least = min(counted + [baseline], key=lambda c: c.violation)
        return OptimizeResult(mission.name, samples, seed, ev.weights, ev.penalty_weight, bounds, None, baseline, cands,
                              len(cands), None, least.binding(), infeasible="no design of the search passes the "
                              f"verdict's hard events on its samples; closest: {least.reason}", **extra)
    paired = _paired(ev, best, baseline)
    if opt.u1_in_contacts:  # where the best u1 is released: its contact, time and revolution
        extra["contact_release"] = contact_release_dict(mission, windows, best.u1_deg)
    return OptimizeResult(mission.name, samples, seed, ev.weights, ev.penalty_weight, bounds, best, baseline, cands, len(cands),
                          paired, best.binding(), **extra)
