"""Confirmation of a design search (issue 24): the best design and the mission's own re-run on
fresh draws, on the truth (nonlinear) model, and with inflated dispersions.

**Fresh draws.** The search uses samples 0 .. N-1 of run ``seed``; the confirmation uses
samples :data:`FRESH_FIRST_SAMPLE` .. :data:`FRESH_FIRST_SAMPLE` + M - 1 of the same run.
With the counter streams (:mod:`safesep.engine.philox`) sample i's normals come from Philox4x32-10
calls at counters 8 (i >> 1) + d (first words) and (8 i + d, j >> 1, 1) (rejection words)
under the source's key; the two index ranges are disjoint and start on even indices, so no
counter is used by both, and Philox being a bijection of the counter under a key, not one
random word is shared (numpy-blocks streams: the draws of different sample indices are
different positions of the block streams). The search is capped at 10^7 samples, far below
2^40. The minimum of the search over its candidates is biased low on its own samples (the
optimizer's curse); in-sample minus fresh risk estimates that bias, and the recommendation
rests on the fresh numbers.

**Truth model.** The same fresh releases (sample indices) propagated numerically
(:func:`safesep.truth.engine.run_truth`, J2 and drag) for both designs and judged by the
verdict's events (:func:`safesep.studies.acceptance.safetycase.safety_case`, the roles of the search); a
failed sample is one whose propagation failed (:func:`safesep.status.failed`).

**Robustness.** The fresh risk of both designs with each dispersion sigma (f1, f2, attitude,
dB) 1.5 and 2 times the mission's, one at a time, on the same standard normals.

>>> from safesep.mission.files import default_mission
>>> from safesep.studies.design.optimize import optimize_design
>>> m0 = default_mission().replace(acceptance={"recontact_max": 0.001})  # 1e-4 needs 38 411 samples
>>> r = optimize_design(m0.replace(optimize={"candidates": 10}), samples=4000, seed=1)
>>> c = confirm_result(m0, r, samples=4000, nonlinear_samples=0, robustness=False)
>>> c["first_sample"] == FRESH_FIRST_SAMPLE, sorted(c["best"])[:3]
(True, ['acceptance', 'accepted', 'advisory_penalty'])
"""

from __future__ import annotations

import numpy as np

from ..acceptance.chance import acceptance_status, advisory_penalty, max_count, min_samples
from ...mission.design import design_separation
from ...mission.events import EVENT_TABLE, evaluable, flag, physical_rows
from ...errors import InputError
from ...status import failed
from ...truth.nonlinear import NonlinearModel
from ...truth.engine import run_truth
from ..acceptance.safetycase import safety_case, thresholds_of
from .searchrule import count_verdict_events
from . import optimize as _optimize
from .optimize import CrnEvaluator, _any_event, _attach_interval, mcnemar_exact
from .candidates import OptimizeResult
from .robust import SIGMA_FACTORS, SIGMA_FIELDS, scaled_missions
from ...engine.stats import wilson_interval

__all__ = ["FRESH_FIRST_SAMPLE", "confirm_result", "optimize_and_confirm",
           "confirmation_text", "NONLINEAR_SAMPLES", "check_confirm_options"]

#: First sample index of the confirmation draws (even; the search uses 0 .. N-1, N <= 1e7).
FRESH_FIRST_SAMPLE = 2 ** 40
#: Default samples of the truth-model confirmation per design (about 3 ms each).
NONLINEAR_SAMPLES = 1000


def _risk(weights, counts, samples):
    """Weighted risk sum_e w_e count_e / N [-] of event counts."""
    return sum(w * counts.get(e, 0) for e, w in weights.items()) / samples


def _design_numbers(ev: CrnEvaluator, c):
    """Design ``c`` of the search on ``ev``'s fresh draws, counted on the verdict's events
    (:func:`safesep.studies.design.searchrule.count_verdict_events`): its numbers and per-sample flags."""
    f = ev.at(c.ade_m, c.adi_m, c.k, c.p_m_s, c.u1_deg)
    count_verdict_events(ev, f)
    fl = _attach_interval(ev, f)
    risk = _risk(ev.weights, f.counts, ev.samples)
    insample = _risk(ev.weights, c.counts, c.samples) if c.counts else None
    d = {"risk": risk, "ci95": f.ci95, "counts": f.counts, "acceptance": f.acceptance, "advisory_penalty": f.penalty,
         "accepted": all(a["status"] != "FAIL" for a in f.acceptance) and not any(ch.fails for ch in f.checks),
         "in_sample_risk": insample, "optimizer_bias": None if insample is None else insample - risk,
         "sample_minima_m": f.minima_m}
    return d, fl


def _recommend(best, base):
    """"best" or "baseline" on the fresh numbers: an accepted design with the smaller risk plus
    advisory penalty (the best design when tied)."""
    score = lambda d: d["risk"] + d["advisory_penalty"]  # noqa: E731
    if best["accepted"] and (not base["accepted"] or score(best) <= score(base)):
        return "best", "accepted on the fresh draws with a risk plus advisory penalty no larger than the baseline's"
    if base["accepted"]:
        return "baseline", ("the best design is not accepted on the fresh draws" if not best["accepted"] else
                            "the baseline has the smaller risk plus advisory penalty on the fresh draws")
    return None, "neither design is accepted on the fresh draws"


def _nonlinear(mission, result, n, seed, forces, study=None):
    """Both designs on the truth model (:func:`safesep.truth.engine.run_truth`, fresh sample
    indices), judged by the verdict's events (:func:`safesep.studies.acceptance.safetycase.safety_case`): the
    risk, the acceptance of each judged event, the smallest distances, McNemar. A design that is
    the study's own (same design and p) takes the study's truth model."""
    out, flags = {}, {}
    for name, c in (("best", result.best), ("baseline", result.baseline)):
        m = mission.replace(aim={"ade_m": c.ade_m, "adi_m": c.adi_m, "k": c.k}, deployer={"u1_deg": c.u1_deg})
        design = design_separation(m)
        own = (study is not None and forces == "j2+drag" and design == study.design
               and c.p_m_s == study.mission.montecarlo.p_m_s)
        nm = study.truth_model if own else NonlinearModel.from_mission(m, forces, c.p_m_s, design=design)
        res = run_truth(m, samples=n, seed=seed, p_m_s=c.p_m_s, model=nm, start=FRESH_FIRST_SAMPLE)
        case = safety_case(res.linear_fields, res.fields, m.acceptance,
                           thresholds_of(m, design.bounds_m["ade"][1], design.bounds_m["adi"][1]))
        counts = {e: v["truth"]["count"] for e, v in case["events"].items() if v["truth"] is not None}
        risk = _risk(result.weights, counts, n)
        rows = physical_rows(res.fields)
        th = thresholds_of(m, design.bounds_m["ade"][1], design.bounds_m["adi"][1])
        hit = np.zeros(n, dtype=bool)
        for e in EVENT_TABLE:
            if result.weights.get(e.key, 0.0) > 0.0 and evaluable(e, rows):
                hit |= flag(e, rows, th)
        acc = acceptance_status(counts, n, result.roles)
        ok = res.fields["status"] == 0
        minima = {k: float(np.min(res.fields[k][ok])) if ok.any() else None
                  for k in ("rn_min_after_burn2_m", "d3_min_m")}
        out[name] = {"risk": risk, "ci95": wilson_interval(int(hit.sum()), n), "counts": counts, "acceptance": acc,
                     "advisory_penalty": advisory_penalty(acc, result.advisory_penalty),
                     "accepted": all(a["status"] != "FAIL" for a in acc), "smallest_m": minima,
                     "failed_samples": int(np.count_nonzero(failed(res.fields["status"])))}
        flags[name] = hit
    only_best, only_base, pval = mcnemar_exact(flags["best"], flags["baseline"])
    unresolved = [e for e, r in result.roles.items() if r["hard"] and max_count(r["threshold"], n) < 0]
    out.update({"samples": n, "forces": forces, "first_sample": FRESH_FIRST_SAMPLE, "events": "the verdict's",
                "unresolved": unresolved, "samples_needed": (min_samples(min(result.roles[e]["threshold"]
                                                                              for e in unresolved))
                                                             if unresolved else None),
                "mcnemar": {"only_best": only_best, "only_baseline": only_base, "p_value": pval}})
    return out


def _robustness(mission, result, n, seed):
    """Fresh risk of both designs with each dispersion sigma scaled by SIGMA_FACTORS."""
    out = {src: {"field": f"errors.{fld}", "nominal": float(getattr(mission.errors, fld)), "factors": {}}
           for src, fld in SIGMA_FIELDS.items()}
    for src, k, m in scaled_missions(mission):
        ev = CrnEvaluator(m, n, seed, result.weights, FRESH_FIRST_SAMPLE, fast=result.fast)
        row = {}
        for name, c in (("best", result.best), ("baseline", result.baseline)):
            f = ev.at(c.ade_m, c.adi_m, c.k, c.p_m_s, c.u1_deg)
            row[name] = {"risk": _risk(ev.weights, f.counts, n),
                         "accepted": all(a["status"] != "FAIL" for a in f.acceptance)}
        out[src]["factors"][f"{k:g}"] = row
    src, k = max(((s, k) for s in out for k in out[s]["factors"]), key=lambda sk: out[sk[0]]["factors"][sk[1]]["best"]["risk"])
    return {"by_source": out, "factors": list(SIGMA_FACTORS),
            "worst_for_best": {"source": src, "factor": float(k), "risk": out[src]["factors"][k]["best"]["risk"]}}


def confirm_result(mission, result: OptimizeResult, *, samples=None, nonlinear_samples=NONLINEAR_SAMPLES,
                   forces="j2+drag", robustness=True, study=None, verdict_counts=None) -> dict:
    """The confirmation of ``result`` (a search of ``mission``): fresh-draw numbers of the best
    design and the baseline (``samples``, default the mission's, the report's sample size),
    their exact McNemar test, the optimizer's bias, the recommendation; the truth model on
    ``nonlinear_samples`` of the same fresh releases (0: skipped; ``study``: the mission's
    :class:`safesep.studies.study.Study`, whose truth model a design equal to its own takes); the
    dispersion robustness. Plain JSON. ``verdict_counts``
    (:class:`safesep.studies.design.searchrule.VerdictCounts`): both designs' events on the fresh draws
    counted there, beside the truth model and the robustness runs (the same numbers)."""
    if result.best is None:
        return None
    n = int(mission.montecarlo.samples if samples is None else samples)
    seed = result.seed
    ev = CrnEvaluator(mission, n, seed, result.weights, FRESH_FIRST_SAMPLE, fast=result.fast)
    if verdict_counts is not None:
        ev.verdict_counts = verdict_counts
        for c in (result.best, result.baseline):
            verdict_counts.start(c, n, seed, FRESH_FIRST_SAMPLE)
    # the truth model and the robustness first: the fresh draws' counts run meanwhile
    nl = _nonlinear(mission, result, int(nonlinear_samples), seed, forces, study) if nonlinear_samples else None
    rb = _robustness(mission, result, n, seed) if robustness else None
    best, fb = _design_numbers(ev, result.best)
    base, fa = _design_numbers(ev, result.baseline)
    only_best, only_base, pval = mcnemar_exact(_any_event(ev.weights, fb), _any_event(ev.weights, fa))
    rec, why = _recommend(best, base)
    out = {"samples": n, "seed": seed, "first_sample": FRESH_FIRST_SAMPLE,
           "disjointness": f"samples {FRESH_FIRST_SAMPLE} .. {FRESH_FIRST_SAMPLE + n - 1} of seed {seed}: Philox "
                           f"counters disjoint from the search's samples 0 .. {result.samples - 1}",
           "best": best, "baseline": base,
           "mcnemar": {"test": "exact McNemar on the fresh samples where exactly one design has a weighted event",
                       "only_best": only_best, "only_baseline": only_base, "p_value": pval},
           "optimizer_bias": best["optimizer_bias"], "recommendation": rec, "recommendation_reason": why}
    if nl is not None:
        linear_order = best["risk"] <= base["risk"]
        nl["reverses_ranking"] = bool(linear_order != (nl["best"]["risk"] <= nl["baseline"]["risk"]))
        out["nonlinear"] = nl
    if rb is not None:
        out["robustness"] = rb
    return out


def check_confirm_options(mission, confirm_samples, nonlinear_samples):
    """Check the confirmation's sample counts up front (one-line InputError); returns the
    truth-model sample count (default :data:`NONLINEAR_SAMPLES`)."""
    if confirm_samples is not None and not 100 <= int(confirm_samples) <= 10_000_000:
        raise InputError("--confirm-samples", confirm_samples, "-", "in [100, 1e+07]")
    nl = NONLINEAR_SAMPLES if nonlinear_samples is None else int(nonlinear_samples)
    if not 0 <= nl <= 100_000:
        raise InputError("--nonlinear-samples", nonlinear_samples, "-", "in [0, 100000] (0: no truth-model run)")
    return nl


def optimize_and_confirm(mission, *, confirm_samples=None, nonlinear_samples=NONLINEAR_SAMPLES, **kwargs):
    """:func:`safesep.studies.design.optimize.optimize_design` (``kwargs``), then :func:`confirm_result`
    into ``result.confirmation``."""
    r = _optimize.optimize_design(mission, **kwargs)  # looked up at the call: the CLI tests stub it
    r.confirmation = confirm_result(mission, r, samples=confirm_samples, nonlinear_samples=nonlinear_samples)
    return r


def _m(x):
    return "—" if x is None else f"{x:.1f} m"


def confirmation_text(c) -> str:
    """Plain-text lines of a :func:`confirm_result` dict."""
    if not c:
        return "confirmation: none (no feasible design)"
    pct = lambda x: f"{100 * x:.4f} %"  # noqa: E731
    out = [f"confirmation on fresh draws ({c['disjointness']}):"]
    for name in ("best", "baseline"):
        d = c[name]
        acc = ", ".join(f"{a['event']} {pct(a['upper95'])} <= {pct(a['threshold'])}" if a["status"] == "PASS" else
                        f"{a['event']} {pct(a['upper95'])} {a['status']}" for a in d["acceptance"])
        bias = ("" if d["in_sample_risk"] is None else
                f"  in-sample {pct(d['in_sample_risk'])}  bias {pct(d['optimizer_bias'])}")
        out.append(f"  {name:<9} risk {pct(d['risk'])} [{100 * d['ci95'][0]:.4f}, {100 * d['ci95'][1]:.4f}]"
                   f"{bias}; 95 % upper: {acc}")
    m = c["mcnemar"]
    out.append(f"  paired: {m['only_best']} fresh samples fail only with the best design, {m['only_baseline']} only "
               f"with the baseline (exact McNemar p = {m['p_value']:.3g})")
    out.append(f"  recommendation: {c['recommendation'] or 'none'} ({c['recommendation_reason']})")
    nl = c.get("nonlinear")
    if nl:
        out.append(f"  truth model ({nl['forces']}, {nl['samples']} of the fresh releases, the verdict's events): "
                   f"best {pct(nl['best']['risk'])}, baseline {pct(nl['baseline']['risk'])}; out of the camera's view "
                   f"best {pct(nl['best']['counts'].get('camera_out', 0) / nl['samples'])}, baseline "
                   f"{pct(nl['baseline']['counts'].get('camera_out', 0) / nl['samples'])}"
                   + ("; THE TRUTH MODEL REVERSES THE RANKING" if nl["reverses_ranking"] else "; same ranking"))
        for name in ("best", "baseline"):
            d = nl[name]
            sm = d["smallest_m"]
            out.append(f"    {name:<9} smallest R–N separation after burn 2 {_m(sm['rn_min_after_burn2_m'])}, "
                       f"3-D distance {_m(sm['d3_min_m'])}; " + ", ".join(
                           f"{a['event']} {a['count']} ({a['status']})" for a in d["acceptance"]))
        if nl["unresolved"]:
            out.append(f"    {nl['samples']} truth-model samples cannot resolve the threshold of "
                       f"{', '.join(nl['unresolved'])} (at least {nl['samples_needed']} needed): FAIL there is the "
                       "sample size, not the design")
    rb = c.get("robustness")
    if rb:
        cells = [f"{s} x{k}: {pct(v['best']['risk'])} ({pct(v['baseline']['risk'])})"
                 for s, r in rb["by_source"].items() for k, v in r["factors"].items()]
        out.append("  robustness, risk of best (baseline) with one sigma scaled: " + ", ".join(cells))
    return "\n".join(out)
