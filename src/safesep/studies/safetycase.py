"""The verdict as a safety case (issue 21): every event of the table of events
(:mod:`safesep.mission.events`) counted on the truth model and on the linear model over the SAME
samples (sample i is the same release in both), with Wilson intervals, the paired
agreement table and an exact McNemar test per event, the co-occurrence of the judged
events, the paper's proxies beside the physical events they stand in for, and the
acceptance of each judged event against its threshold (with its source; advisory ones
shown, not failing).

>>> import numpy as np
>>> from safesep.mission.files import default_mission
>>> m = default_mission()
>>> th = thresholds_of(m, 596.0, 805.0)
>>> f = {"ada_e2_m": np.array([-5.0, 2.0]), "adlambda_e24_m": np.array([9e3, 9e3]),
...      "ade_e2_m": np.array([590.0, 590.0]), "adi_e2_m": np.array([400.0, 400.0]),
...      "rn_min_after_burn2_m": np.array([160.0, 140.0]), "d3_min_m": np.array([900.0, 800.0]),
...      "cam_fov_out_frac": np.zeros(2), "cam_range_out_frac": np.zeros(2), "cam_out_frac": np.zeros(2)}
>>> case = safety_case(f, f, m.acceptance, th)
>>> case["model"], case["events"]["approach_and_rn_below_min"]["truth"]["count"]
('nonlinear', 1)
>>> [(v["event"], v["count"], v["status"]) for v in case["verdict_events"][:3]]
[('approach_e2', 1, 'FAIL'), ('evaporation_e24', 0, 'FAIL'), ('camera_out', 0, 'ADVISORY')]
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..mission.events import EVENT_TABLE, GROUPS, Thresholds, evaluable, flag, physical_rows
from ..engine.stats import Probability, mcnemar_exact, wilson_interval

__all__ = ["safety_case", "run_case", "engine_case", "thresholds_of", "camera_window_s", "MODELS", "paired_table", "co_occurrence",
           "MINIMA"]

#: The models the verdict can be decided on.
MODELS = ("nonlinear", "linear")


def thresholds_of(mission, ade_max_m, adi_max_m) -> Thresholds:
    """The events' thresholds of ``mission`` with Table 2's visibility bounds ``ade_max_m``,
    ``adi_max_m`` [m] (the design's), the combined hard-body radius of [hard_body] and the 3-D
    distance's minimum."""
    con = mission.constraints
    return Thresholds(1.0 if con.configuration == "leading" else -1.0, con.adlambda_min_m, con.evaporation_m,
                      float(ade_max_m), float(adi_max_m), con.min_rn_distance_m, mission.hard_body.radii_m()[2],
                      mission.early_phase.min_distance_m, con.min_distance_3d_m)


def _prob(flags):
    pr = Probability.from_counts(int(np.count_nonzero(flags)), int(np.size(flags)))
    return {"count": pr.count, "samples": pr.samples, "estimate": pr.estimate, "ci95": list(pr.ci95)}


def paired_table(a, b):
    """Agreement of two per-sample flags on the same samples: both, only a, only b, neither,
    the exact McNemar p-value and the 95 % Wilson upper bound of the discordant fraction (a
    bound on |P(a) - P(b)|).

    >>> t = paired_table(np.array([1, 1, 0, 0], bool), np.array([1, 0, 0, 0], bool))
    >>> t["both"], t["a_only"], t["b_only"], t["neither"], t["p_value"]
    (1, 1, 0, 2, 1.0)
    """
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    only_a, only_b = int(np.count_nonzero(a & ~b)), int(np.count_nonzero(~a & b))
    n = int(a.size)
    return {"both": int(np.count_nonzero(a & b)), "a_only": only_a, "b_only": only_b,
            "neither": int(np.count_nonzero(~a & ~b)), "p_value": mcnemar_exact(only_a, only_b),
            "difference_upper95": wilson_interval(only_a + only_b, n)[1] if n else float("nan")}


def co_occurrence(flags: dict):
    """Samples where each pair of events occurs together: {"events": names, "counts": [[int]]}
    (the diagonal: each event alone).

    >>> co_occurrence({"a": np.array([1, 1, 0], bool), "b": np.array([0, 1, 1], bool)})["counts"]
    [[2, 1], [1, 2]]
    """
    names = list(flags)
    m = np.stack([np.asarray(flags[k], bool) for k in names]).astype(np.int64) if names else np.zeros((0, 0))
    counts = m @ m.T if names else m
    return {"events": names, "counts": [[int(x) for x in row] for row in counts]}


def _fraction(rows, field):
    x = np.asarray(rows[field], dtype=float)
    ok = np.isfinite(x)
    if not ok.any():
        return None
    return {"mean": float(np.mean(x[ok])), "max": float(np.max(x[ok]))}


def _estimator(count, samples, model):
    where = "truth model (nonlinear propagation)" if model == "nonlinear" else "linear model"
    text = f"plain Monte Carlo on the {where}, Wilson 95 %"
    if count == 0:
        text += f"; no event in {samples} samples: below resolution, the stated bound is the 95 % upper bound"
    return text


def _event_entry(e, acceptance, engine_probabilities):
    entry = {"label": e.label, "figure_label": e.figure_label, "definition": e.definition, "meaning": e.meaning, "window": e.window,
             "group": e.group, "group_text": GROUPS[e.group], "engine_key": e.key, "proxy_for": e.proxy_for,
             "parts": list(e.parts), "acceptance_field": None, "source": None, "reference": None,
             "threshold": None, "advisory": None, "judged": e.acceptance is not None, "not_judged": e.not_judged,
             "linear": None, "truth": None, "paired": None, "linear_engine": None, "fraction": None}
    if e.acceptance is not None:
        value, source, advisory, reference = acceptance.threshold(e.acceptance)
        entry.update(acceptance_field=f"acceptance.{e.acceptance}_max", threshold=float(value), source=source,
                     advisory=bool(advisory), reference=reference)
    if engine_probabilities is not None and e.key in engine_probabilities:
        entry["linear_engine"] = engine_probabilities[e.key]
    return entry


def safety_case(linear_fields, truth_fields, acceptance, th: Thresholds, *, engine_probabilities=None,
                table=EVENT_TABLE) -> dict:
    """Every event of ``table`` on the linear model's per-sample ``linear_fields`` and, unless
    None, the truth model's ``truth_fields`` (same samples, the physical fields of
    :mod:`safesep.truth.fields`), judged with ``acceptance`` ([acceptance]) and thresholds ``th``.
    The deciding model is the truth model when given (``"nonlinear"``), else ``"linear"``.
    ``engine_probabilities`` (event key -> count/samples/estimate/ci95) adds the linear
    engine's full run for the events only it computes (the Eq. 26 proxy). Returns
    ``{"model", "samples", "events", "verdict_events", "minima", "co_occurrence", "proxies"}``
    (``minima``: the smallest distances of :data:`MINIMA` over the samples, per model)."""
    lin = physical_rows(linear_fields)
    tru = None if truth_fields is None else physical_rows(truth_fields)
    model = "linear" if tru is None else "nonlinear"
    decide = lin if tru is None else tru
    events, flags_decide, flags_lin = {}, {}, {}
    for e in table:
        entry = _event_entry(e, acceptance, engine_probabilities)
        fl = flag(e, lin, th) if evaluable(e, lin) else None
        ft = flag(e, tru, th) if tru is not None and evaluable(e, tru) else None
        if fl is not None:
            entry["linear"] = _prob(fl)
            flags_lin[e.name] = fl
        if ft is not None:
            entry["truth"] = _prob(ft)
        if fl is not None and ft is not None:
            t = paired_table(ft, fl)
            entry["paired"] = {"both": t["both"], "truth_only": t["a_only"], "linear_only": t["b_only"],
                               "neither": t["neither"], "mcnemar_p_value": t["p_value"],
                               "difference_upper95": t["difference_upper95"]}
        if e.fraction_field is not None and e.fraction_field in decide:
            entry["fraction"] = {"linear": _fraction(lin, e.fraction_field),
                                 "truth": None if tru is None else _fraction(tru, e.fraction_field)}
        d = ft if tru is not None else fl
        if d is not None:
            flags_decide[e.name] = d
            entry["decided_on"] = model
            entry["estimator"] = _estimator(entry["truth" if tru is not None else "linear"]["count"], d.size, model)
        events[e.name] = entry
    return {"model": model, "samples": int(next(iter(flags_decide.values())).size) if flags_decide else 0,
            "events": events, "verdict_events": _judged(events, table, model),
            "minima": {"linear": _minima(lin), "truth": None if tru is None else _minima(tru)},
            "co_occurrence": co_occurrence({e.name: flags_decide[e.name] for e in table
                                            if e.name in flags_decide and (e.acceptance or e.parts)}),
            "proxies": _proxies(events, table, flags_lin)}


#: The distances whose smallest value over the samples the report prints: field -> words.
MINIMA = {"rn_min_after_burn2_m": "R–N separation after burn 2 (burn 2 to E24)",
          "d3_min_m": "3-D distance (release to E24)"}


def _minima(rows):
    """The smallest of each :data:`MINIMA` field over the samples that computed it [m], with
    the sample's index (None where no sample has the field)."""
    out = {}
    for key in MINIMA:
        x = np.asarray(rows[key], dtype=float) if key in rows else np.zeros(0)
        ok = np.isfinite(x)
        if not ok.any():
            out[key] = None
            continue
        i = int(np.flatnonzero(ok)[np.argmin(x[ok])])
        out[key] = {"min_m": float(x[i]), "sample": i, "words": MINIMA[key]}
    return out


def _judged(events, table, model):
    out = []
    for e in table:
        entry = events[e.name]
        if e.acceptance is None:
            continue
        pr = entry["truth"] if model == "nonlinear" else entry["linear"]
        if pr is None:
            out.append({"event": e.name, "status": "NOT COMPUTED", "threshold": entry["threshold"],
                        "advisory": entry["advisory"], "acceptance_field": entry["acceptance_field"]})
            continue
        upper = pr["ci95"][1]
        ok = upper is not None and math.isfinite(upper) and upper <= entry["threshold"]
        status = "PASS" if ok else ("ADVISORY" if entry["advisory"] else "FAIL")
        out.append({"event": e.name, "label": e.label, "threshold": entry["threshold"], "estimate": pr["estimate"],
                    "upper95": upper, "count": pr["count"], "samples": pr["samples"], "status": status,
                    "advisory": entry["advisory"], "source": entry["source"], "model": model,
                    "acceptance_field": entry["acceptance_field"], "linear": entry["linear"]})
    return out


def _proxies(events, table, flags_lin):
    """Each proxy beside the physical event it stands in for: their counts on the linear
    model (and the paired table where both are computed on the same samples)."""
    out = {}
    for e in table:
        if e.proxy_for is None or e.proxy_for not in events:
            continue
        p, q = events[e.name], events[e.proxy_for]
        proxy = p["linear"] or p["linear_engine"]
        out[e.name] = {"physical": e.proxy_for, "proxy": proxy, "physical_linear": q["linear"],
                       "physical_truth": q["truth"], "paired_linear": None}
        if e.name in flags_lin and e.proxy_for in flags_lin:
            t = paired_table(flags_lin[e.name], flags_lin[e.proxy_for])
            out[e.name]["paired_linear"] = {"both": t["both"], "proxy_only": t["a_only"],
                                            "physical_only": t["b_only"], "neither": t["neither"]}
    return out


def camera_window_s(mission):
    """The camera window (start, end) [s after burn 2] of [camera]."""
    return (float(mission.camera.window_start_s), float(mission.camera.window_end_s))


def run_case(mission, design, *, samples, seed, p_m_s, model="nonlinear", workers=None, scheduler=None,
             engine_probabilities=None, table=EVENT_TABLE, linear_model=None, truth_runs=None) -> dict:
    """The safety case of ``mission`` (designed as ``design``; ``linear_model`` its Monte Carlo
    model, if already made) on ``samples`` releases of ``seed`` at drift reduction ``p_m_s``
    [m/s]: the linear model's physical fields and, with ``model="nonlinear"``, the truth
    model's (:func:`safesep.truth.engine.run_truth`, the same draws as the report's linear Monte
    Carlo; ``truth_runs``: the study's :class:`safesep.truth.engine.TruthRuns`, whose model and
    propagated releases are used, not made again), then :func:`safety_case`."""
    if model not in MODELS:
        raise ValueError(f"model {model!r}: one of {MODELS}")
    from ..truth import fields  # here, not at import: the truth engine loads the propagator (heyoka)

    workers = (os.cpu_count() or 1) if workers is None else int(workers)  # one per core, as the linear runs
    common = dict(samples=int(samples), seed=int(seed), p_m_s=float(p_m_s), camera_window_s=camera_window_s(mission),
                  camera_range_m=float(mission.camera.detection_range_m), workers=workers)
    extra = {}
    if model == "nonlinear":  # the truth run gives the linear model's fields of the same draws too
        from ..truth import engine

        if truth_runs is not None:
            nm = truth_runs.model
            if truth_runs.seed != int(seed) or nm.p_m_s != float(p_m_s) or nm.linear.u1_rad != design.u1_rad:
                raise ValueError("run_case: truth_runs of another seed, p or design")
            res = truth_runs.result(int(samples), workers=workers, scheduler=scheduler)
        else:
            from ..truth.nonlinear import NonlinearModel

            nm = NonlinearModel.from_mission(mission, "j2+drag", p_m_s, design=design)  # the design, not again
            res = engine.run_truth(mission, scheduler=scheduler, model=nm, **common)
        linear, nonlinear = res.linear_fields, res.fields
        extra = {"tol": float(res.tol), "timing": dict(res.timing), "difference_bound": dict(res.difference_bound),
                 "expansion": getattr(res, "expansion", None)}
    else:
        linear, nonlinear = fields.linear_physical_fields(mission, model=linear_model, **common), None
    th = thresholds_of(mission, design.bounds_m["ade"][1], design.bounds_m["adi"][1])
    case = safety_case(linear, nonlinear, mission.acceptance, th, engine_probabilities=engine_probabilities,
                       table=table)
    case.update(p_m_s=float(p_m_s), seed=int(seed), camera_window_s=list(common["camera_window_s"]),
                camera_range_m=common["camera_range_m"], truth_run=extra or None)
    return case


def engine_case(engine_probabilities, acceptance, table=EVENT_TABLE) -> dict:
    """The safety case of the linear engine's counts alone (no per-sample physical fields):
    its events as counted, every physical event "not computed" (a verdict on it fails)."""
    events = {}
    for e in table:
        entry = _event_entry(e, acceptance, engine_probabilities)
        entry["linear"] = entry["linear_engine"]
        if entry["linear"] is not None:
            entry["decided_on"] = "linear"
            entry["estimator"] = _estimator(entry["linear"]["count"], entry["linear"]["samples"], "linear")
        events[e.name] = entry
    return {"model": "linear", "samples": 0, "events": events, "verdict_events": _judged(events, table, "linear"),
            "minima": {"linear": None, "truth": None}, "co_occurrence": co_occurrence({}),
            "proxies": _proxies(events, table, {})}
