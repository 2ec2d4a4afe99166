"""The report's numbers: one dict (``summary.json``) built from a run bundle and its
per-sample evidence, reusing the intervals the results already carry. The HTML is rendered
from this dict alone (:mod:`safesep.report.htmlreport`).
"""

from __future__ import annotations


from ..mission.advice import camera_explanation
from ..mission.events import EVENT_TABLE
from ..mission.inputs import ORIGIN_API, derived_origins, input_rows
from ..mission.schema import SECTIONS
from ..mission.files import default_mission, mission_file_keys, mission_file_u1_contact
from .agreement import DIFFERS, RULES, agreement
from ..io.numfmt import fmt_num, fmt_pct
from ..studies.acceptance.safetycase import engine_case
from ..studies.acceptance.verdict import checks_with_status, smallest_margins, verdict
from .. import __version__
from ..engine.montecarlo import ADA_NEAR_ZERO_M, EVENTS
from ..engine.stats import Probability
from ..studies.pipeline import RUN_TITLES

__all__ = ["build_summary", "PAPER", "REPORT_FORMAT", "EVENT_TEXT", "differences_text"]

#: Version of the summary.json layout.
REPORT_FORMAT = 2

#: The paper's statements (Wermuth, Gaias, D'Amico 2015) that the BIROS/AVANTI report
#: compares with: key -> (where, statement, value, unit, kind). ``kind`` names the rule of
#: :data:`safesep.report.agreement.RULES`: "none", "about" (the value inside the run's interval),
#: "above"/"below" (a bound), "at_least" (within :data:`AT_LEAST_FRACTION`), "near" (within
#: :data:`NEAR_P_M_S`).
PAPER = {
    "design_check_approach": ("Figure 4", "no sample with aδa > 0 (3σ p, no drag)", 0.0, "-", "none"),
    "no_reduction_approach": ("Figure 5", "more than 40 % of the samples with aδa > 0 at E2", 0.40, "-", "above"),
    "no_reduction_radar_lost": ("Figure 5", "about 3.6 % with aδλ < 5 km at E24", 0.036, "-", "about"),
    "no_reduction_overtaken": ("Figure 5", "about 0.3 % with aδλ < 0 at E24", 0.003, "-", "about"),
    "nominal_approach": ("abstract, Table 3", "P(approach) below 0.1 % at p = 0.055 m/s", 0.001, "-", "below"),
    "nominal_evaporation": ("abstract, Table 3", "P(evaporation) below 0.1 % at p = 0.055 m/s", 0.001, "-", "below"),
    "nominal_visibility": ("Figure 7", "visibility limits violated in 0.02 % of the cases", 0.0002, "-", "about"),
    "nominal_min_ade_adi": ("Figure 7", "aδe and aδi never below 150 m", 150.0, "m", "above"),
    "nominal_min_rn_near_zero_ada": ("Figure 8", "minimum R–N distance about 150 m or more where aδa is about 0",
                                     150.0, "m", "at_least"),
    "tn_crossing_3sigma": ("Figure 9", "nearest T–N crossing farther than 1600 m at f1 = 0.7", 1600.0, "m", "above"),
    "table3_best_p": ("Table 3", "minimum of the combined risk near p = 0.055 m/s", 0.055, "m/s", "near"),
}

#: Relative tolerance of "about 150 m or more" (Figure 8).
AT_LEAST_FRACTION = 0.1

#: How near the minimising p must be to the paper's 0.055 m/s to count as "near" [m/s].
NEAR_P_M_S = 0.01


#: Statements the model is known to differ from (SPEC.md, "Known difference"), explained in the report.
KNOWN_DIFFERENCES = {"nominal_visibility"}


def _tolerance(key, paper):
    """The stated tolerance of a deterministic statement (absolute, in its unit), or None."""
    kind = PAPER[key][4]
    if kind == "at_least":
        return AT_LEAST_FRACTION * paper
    if kind == "near":
        return NEAR_P_M_S
    return None


#: Table 3 rows shown in the HTML (the whole grid is in summary.json).
TABLE3_SHOWN_ROWS = 13

#: What each event means and why it matters, by the linear engine's name of the event
#: (identifiers stay in summary.json): the label and meaning of its entry in the one table.
EVENT_TEXT = {e.key: (e.label, e.meaning) for e in EVENT_TABLE}


#: Names of the summarised outcomes as the report shows them (metres).
OUTCOME_TEXT = {
    "ada_e2": "aδa at E2", "adlambda_e2": "aδλ at E2", "ade_e2": "aδe at E2", "adi_e2": "aδi at E2",
    "ada_e24": "aδa at E24", "adlambda_e24": "aδλ at E24", "min_rn_e2": "minimum R–N distance at E2 (Eq. 26)",
    "tn_crossing": "along-track distance at the nearest T–N crossing",
    "min_rn_e2_near_zero_ada": "minimum R–N distance at E2 where aδa is near 0",
}


def _prob(pr):
    """A :class:`safesep.engine.stats.Probability` as plain data, with the interval it already has."""
    return {"count": int(pr.count), "samples": int(pr.samples), "estimate": float(pr.estimate),
            "ci95": [float(pr.ci95[0]), float(pr.ci95[1])]}


def _risk_entry(approach, evaporation, weight, any_event=None):
    """Risk = P(approach) + w P(evaporation). A sum of two probabilities has no binomial
    interval of its own; where the samples with ANY of the two events were counted
    (``any_event``), their probability and Wilson interval are given beside it."""
    est = approach["estimate"] + weight * evaporation["estimate"]
    # An upper bound of the sum: the sum of the two 95 % upper bounds (holds with at least 90 %).
    upper = approach["ci95"][1] + weight * evaporation["ci95"][1]
    entry = {"estimate": float(est), "ci95": None, "interval": "none (a sum of two probabilities)",
             "upper_bound": float(upper), "upper_bound_rule": "sum of the two 95 % upper bounds (at least 90 %)"}
    if any_event is not None:
        entry["any_event"] = any_event
        if weight == 1.0:
            entry["interval"] = "see any_event: samples with approach or evaporation, Wilson 95 %"
    return entry


def _is_paper_case(mission):
    ref = default_mission()
    keep = {s for s in SECTIONS if s not in ("montecarlo", "acceptance", "document")}
    return mission.model_dump(include=keep) == ref.model_dump(include=keep)


def _inputs(mission, context, paper_case):
    """Every input with its origin (:func:`safesep.mission.inputs.input_rows`)."""
    if context is None:  # a library call: the built-in mission, or values set in code
        rows = input_rows(mission)
        if not paper_case:
            for r in rows:
                r["origin"] = ORIGIN_API
        return rows
    given = mission_file_keys(context.mission_path)
    derived = derived_origins(mission, given, context.command_line_values,
                              u1_contact=mission_file_u1_contact(context.mission_path))
    return input_rows(mission, given, context.command_line_values, derived)


def _runs(bundle):
    out = {}
    for name in ("design_check", "no_reduction", "nominal"):
        r = bundle.runs[name]
        out[name] = {
            "title": RUN_TITLES.get(name, name).replace("3-sigma", "3σ"),
            "p_m_s": float(r.p_m_s), "drag": name != "design_check" and bool(bundle.mission.drag.enabled),
            "samples": int(r.samples), "seed": int(r.seed),
            "subsample_stride": int(r.subsample_stride),
            "probabilities": {e: _prob(r.probabilities[e]) for e in EVENTS if e in r.probabilities},
            "summaries_m": r.summaries,
        }
    return out


def _risk_text(weight):
    """The risk in words: 'P(approach) + P(evaporation)' (with the weight when not 1)."""
    w = "" if weight == 1.0 else f"{weight:g} × "
    return f"P(approach) + {w}P(evaporation)"


def _table3(sweep, weight, any_counts=None):
    """Table 3 from the sweep; ``any_counts`` (per grid value, samples with approach or
    evaporation, from :func:`safesep.studies.acceptance.evidence.grid_any_counts`) adds their Wilson interval."""

    sd = sweep.to_dict()  # counts and intervals as the sweep gives them
    n = int(sd["samples"])
    rows = []
    for j, p in enumerate(sd["grid_m_s"]):
        a = {"count": sd["counts"]["approach_e2"][j], "samples": n, "estimate": sd["probabilities"]["approach_e2"][j],
             "ci95": list(sd["ci95"]["approach_e2"][j])}
        e = {"count": sd["counts"]["evaporation_e24"][j], "samples": n,
             "estimate": sd["probabilities"]["evaporation_e24"][j], "ci95": list(sd["ci95"]["evaporation_e24"][j])}
        any_event = None if any_counts is None else _prob(Probability.from_counts(any_counts[j], n))
        rows.append({"p_m_s": float(p), "approach": a, "evaporation": e, "risk": _risk_entry(a, e, weight, any_event)})
    best = sweep.best_index
    return {"samples": n, "risk_definition": sd["risk_definition"], "risk_text": _risk_text(weight),
            "evaporation_weight": weight, "rows": rows,
            "best_index": int(best), "best_p_m_s": float(sd["best_p_m_s"]), "best_risk": rows[best]["risk"]}


def _choice(bundle, table3, evidence):
    design, nominal = bundle.design, bundle.nominal
    weight = table3["evaporation_weight"]
    pa = _prob(nominal.probabilities["approach_e2"])
    pe = _prob(nominal.probabilities["evaporation_e24"])
    conf_any = evidence.get("any_event") if evidence else None
    configured = {"p_m_s": float(nominal.p_m_s), "approach": pa, "evaporation": pe,
                  "risk": _risk_entry(pa, pe, weight, conf_any)}
    grid = [r["p_m_s"] for r in table3["rows"]]
    best = table3["rows"][table3["best_index"]]
    lo, hi = (float(x) for x in design.p_range_m_s)
    p = float(nominal.p_m_s)
    # Eq. (19): the commanded 2nd impulse with its tangential component reduced by |p|.
    burn = design.carrier_burn_rtn_m_s(p)
    return {
        "configured": configured,
        "best": {"p_m_s": table3["best_p_m_s"], "approach": best["approach"], "evaporation": best["evaporation"],
                 "risk": best["risk"]},
        "configured_in_grid": any(abs(g - p) <= 1e-12 * max(1.0, abs(g)) for g in grid),
        "grid_m_s": [float(grid[0]), float(grid[-1]), len(grid)],
        "p_3sigma_m_s": float(design.p_3sigma_m_s),
        "p_range_m_s": [lo, hi],
        "configured_within_eq22": bool(lo <= p < hi),
        "configured_below_eq22_lower_bound": bool(p < lo),
        "paired": evidence.get("paired") if evidence else None,
        "risk_definition": table3["risk_definition"],
        "risk_text": table3["risk_text"],
        "dv2_commanded_relative_rtn_m_s": [-x + 0.0 for x in burn],
        "dv2_commanded_carrier_burn_rtn_m_s": list(burn),
    }


def _known(bundle, table3, paper_case, comparison):
    design, nominal = bundle.design, bundle.nominal
    vis = _prob(nominal.probabilities["visibility_e2"])
    known = {
        "visibility_fraction": {"paper": PAPER["nominal_visibility"][2], "model": vis,
                                "ade_max_m": design.bounds_m["ade"][1], "adi_max_m": design.bounds_m["adi"][1],
                                "ade_e2_std_m": nominal.summaries["ade_e2"]["std"]},
        "table3_values_lost": True,
        "table3_best_p_m_s": {"paper": PAPER["table3_best_p"][2], "model": table3["best_p_m_s"]},
        "agreement_tolerances": {"at_least_fraction": AT_LEAST_FRACTION, "near_p_m_s": NEAR_P_M_S},
        "agreement_rules": dict(RULES),
    }
    open_items = differences_text(comparison) if paper_case else []
    known["open"] = open_items
    return known


def build_summary(bundle, evidence=None, context=None, case=None) -> dict:
    """Every number of the report, as plain JSON data (NaN and inf survive as floats here;
    :func:`safesep.io.jsonout.dumps` turns them into null). ``evidence`` (optional) holds the
    per-sample results of :mod:`safesep.studies.acceptance.evidence`: ``any_event`` and ``paired``; ``context`` (a
    :class:`safesep.io.document.RunContext`) says where the inputs came from; ``case`` the safety
    case (:func:`safesep.studies.acceptance.safetycase.run_safety_case`) the verdict is decided on; without it, the
    linear engine's counts alone (:func:`safesep.studies.acceptance.safetycase.engine_case`)."""

    mission, design, sweep = bundle.mission, bundle.design, bundle.sweep
    weight = float(getattr(sweep, "evaporation_weight", mission.montecarlo.evaporation_weight))
    run_out = _runs(bundle)
    table3 = _table3(sweep, weight, (evidence or {}).get("grid_any_counts"))
    choice = _choice(bundle, table3, evidence)
    checks = checks_with_status(design, mission)
    paper_case = _is_paper_case(mission)
    comparison = _paper_comparison(run_out, design, table3, choice.get("paired")) if paper_case else []
    known = _known(bundle, table3, paper_case, comparison)
    if case is None:
        case = engine_case(run_out["nominal"]["probabilities"], mission.acceptance)
    v = verdict(checks, case["verdict_events"], case["model"])
    v["smallest_margins"] = [{"identifier": c["identifier"], "description": c["description"], "html": c["html"],
                              "margin": c["margin"], "status": c["status"],
                              "unit": c["unit"], "relative_margin": c["relative_margin"]}
                             for c in smallest_margins(checks)]
    v["open_differences"] = known["open"]
    v["truth_expansion"] = truth_expansion_text((case.get("truth_run") or {}).get("expansion"))
    v.update(status_note=None, envelope=[], envelope_source=None, envelope_schedule=None, failure_modes=[],
             passive_safety_horizon=None)  # issue 30: filled by the run's envelope and failure modes
    ep = mission.early_phase
    v["early_phase"] = {"limit_m": float(ep.min_distance_m), "source": ep.source, "event": "early_phase_d3_below_min",
                        "nominal_tn_crossing_m": float(design.nearest_tn_crossing_m),
                        "tn_crossing_3sigma_m": float(design.nearest_tn_crossing_3sigma_m),
                        "text": "from the release to burn 2 the relative orbit has no e/i separation: the R–N distance "
                                "returns to zero one revolution after the release, and only the along-track "
                                "separation at each R–N crossing keeps the bodies apart (the R–N criterion is not "
                                "judged there)"}
    v["camera"] = _camera_verdict(design, mission, case)
    v["smallest_distances"] = _smallest_distances(mission, case)
    dd = design.to_dict()
    dd.pop("checks", None)
    return {
        "report_format": REPORT_FORMAT,
        "safesep_version": __version__,
        "mission": mission.model_dump(),
        "inputs": _inputs(mission, context, paper_case),
        "design": dd,
        "verdict": v,
        "checks": checks,
        "checks_passed": int(sum(c["status"] == "PASS" for c in checks)),
        "checks_total": int(sum(c["status"] != "PROXY" for c in checks)),
        "checks_proxies": int(sum(c["status"] == "PROXY" for c in checks)),
        "runs": run_out,
        "table3": table3,
        "choice": choice,
        "paper_case": bool(paper_case),
        "paper_comparison": comparison,
        "known_differences": known,
        "event_definitions": {e: {"name": n, "definition": t} for e, (n, t) in EVENT_TEXT.items()},
        "outcome_names": dict(OUTCOME_TEXT),
        "ada_near_zero_band_m": float(ADA_NEAR_ZERO_M),
        "events": case["events"],
        "safety_case": {k: case[k] for k in case if k not in ("events", "verdict_events")},
        "figures": {},
    }


def _camera_verdict(design, mission, case):
    """The camera in the verdict box: how many samples leave the camera's view (the judged
    event, on the deciding model) and why, from the nominal trajectory
    (:func:`safesep.mission.advice.camera_explanation`), with what would keep it in view."""
    out = camera_explanation(design, mission)
    model = case["model"]
    key = "truth" if model == "nonlinear" else "linear"
    ev = case["events"]
    pr = {k: (ev.get(k) or {}).get(key) for k in ("camera_out", "camera_range_out", "camera_fov_out")}
    if pr["camera_out"] is None:
        out["samples_text"] = None
        return out
    n, k = pr["camera_out"]["samples"], pr["camera_out"]["count"]
    parts = []
    for name, words in (("camera_range_out", "beyond the range"), ("camera_fov_out", "outside the field of view")):
        if pr[name] is not None:
            parts.append(f"{pr[name]['count']} {words}")
    where = "truth model" if model == "nonlinear" else "linear model"
    out["samples_text"] = (f"{k} of {n} samples ({fmt_pct(k / n, n)}, {where}) leave the camera's view in its window"
                           + (f": {', '.join(parts)}" if parts else "") + ".")
    return out


def _smallest_distances(mission, case):
    """The smallest R–N separation after burn 2 and 3-D distance over the verdict's samples, on
    each model, with their limits (``summary["verdict"]["smallest_distances"]``)."""
    con = mission.constraints
    limits = {"rn_min_after_burn2_m": con.min_rn_distance_m, "d3_min_m": con.min_distance_3d_m}
    minima = case.get("minima") or {}
    out = []
    for key, limit in limits.items():
        row = {"field": key, "limit_m": float(limit), "truth": None, "linear": None}
        for model in ("truth", "linear"):
            m = (minima.get(model) or {}).get(key)
            if m is not None:
                row[model] = {"min_m": m["min_m"], "sample": m["sample"], "below_limit": bool(m["min_m"] < limit)}
                row["words"] = m["words"]
        if row["truth"] is not None or row["linear"] is not None:
            out.append(row)
    return out


def _paper_comparison(runs, design, table3, paired=None):
    """Rows (where, statement, paper value, model value, interval, unit, agreement by the rule of
    :func:`safesep.report.agreement.agreement`) for the BIROS/AVANTI case. An agreement on the wrong
    side of a limit, or one that section 7's paired comparison contradicts (``paired``: the choice
    of p's McNemar test), carries a ``caveat``."""
    def prob_row(key, run, event):
        where, text, paper, unit, kind = PAPER[key]
        pr = runs[run]["probabilities"][event]
        return {"key": key, "where": where, "statement": text, "paper": paper, "model": pr["estimate"],
                "count": pr["count"], "samples": pr["samples"], "ci95": pr["ci95"], "unit": "probability",
                "known_difference": key in KNOWN_DIFFERENCES,
                **agreement(kind, paper, pr["estimate"], pr["ci95"], pr["count"])}

    def value_row(key, model, what):
        where, text, paper, unit, kind = PAPER[key]
        return {"key": key, "where": where, "statement": text, "paper": paper, "model": model, "count": None,
                "samples": None, "ci95": None, "unit": unit, "model_is": what, "known_difference": False,
                **agreement(kind, paper, model, tolerance=_tolerance(key, paper))}

    nom = runs["nominal"]["summaries_m"]
    tn_min = nom["tn_crossing"]["min"]
    best_p = value_row("table3_best_p", table3["best_p_m_s"], "p of the smallest risk on the grid")
    pv = ((paired or {}).get("events") or {}).get("any", {}).get("p_value")
    if best_p["agrees"] == "agrees" and pv is not None and pv < 0.05 and best_p["model"] != PAPER["table3_best_p"][2]:
        best_p["caveat"] = (f"agrees only within the stated tolerance: section 7's paired comparison of the same samples "
                            f"finds the risk at the paper's p and at the minimising p significantly different "
                            f"(exact McNemar p = {pv:.3g})")
    tn = value_row("tn_crossing_3sigma", design.nearest_tn_crossing_3sigma_m,
                   f"the design's value at f1 = 0.7 (the paper's case); the smallest over all samples, every f1, "
                   f"is {fmt_num(tn_min, 1)} m")
    return [
        prob_row("design_check_approach", "design_check", "approach_e2"),
        prob_row("no_reduction_approach", "no_reduction", "approach_e2"),
        prob_row("no_reduction_radar_lost", "no_reduction", "radar_lost_e24"),
        prob_row("no_reduction_overtaken", "no_reduction", "overtaken_e24"),
        prob_row("nominal_approach", "nominal", "approach_e2"),
        prob_row("nominal_evaporation", "nominal", "evaporation_e24"),
        prob_row("nominal_visibility", "nominal", "visibility_e2"),
        value_row("nominal_min_ade_adi", min(nom["ade_e2"]["min"], nom["adi_e2"]["min"]),
                  "smallest aδe or aδi of all samples"),
        value_row("nominal_min_rn_near_zero_ada", nom["min_rn_e2_near_zero_ada"]["min"],
                  "smallest minimum R–N distance where |aδa| is within the band"),
        tn,
        best_p,
    ]


def _value_text(row, x):
    if row["unit"] == "probability":
        return fmt_pct(x, row["samples"])
    return f"{fmt_num(x, 4 if row['unit'] == 'm/s' else 1)} {row['unit']}"


def differences_text(rows):
    """One line per statement that differs, or agrees only with a caveat (the verdict box's list
    and the comparison's)."""
    out = []
    for r in rows:
        if r["agrees"] != DIFFERS:
            if r.get("caveat"):
                out.append(f"{r['where']}: the paper says {r['statement']}; this run {r['caveat']}")
            continue
        model = _value_text(r, r["model"]) if r["model"] is not None else "no value"
        if r["ci95"] is not None:
            model += f" [{fmt_pct(r['ci95'][0], r['samples'], unit=False)}, {fmt_pct(r['ci95'][1], r['samples'])}]"
        by = "" if r["difference"] is None else f", differs by {'+' if r['difference'] > 0 else ''}" + (
            f"{100 * r['difference']:.3f} percentage points" if r["unit"] == "probability"
            else _value_text(r, r["difference"]))
        known = " (a known difference of the model, section Known differences)" if r["known_difference"] else ""
        out.append(f"{r['where']}: the paper says {r['statement']}; this run gives {model}{by}{known}")
    return out


def truth_expansion_text(rec):
    """The verdict's line on how the truth model carried its releases (issue 31: the expansion's
    counts and its error bound measured in the run), or None (every release propagated in full)."""
    if not rec:
        return None
    lg = rec["largest"]
    how = (f"{rec['expanded']} of {rec['expanded'] + rec['propagated']} releases carried by the truth model's "
           f"cubic expansion about the undispersed release ({rec['terms']} terms fitted to {rec['design_releases']} "
           f"releases propagated in full), the others propagated in full")
    if not rec["checked"]:
        return how + ("; every release of this run is also one of the fidelity budget's, propagated in full, and "
                      "none was left to bound the expansion's error on in this run.")
    bound = (f"its error on {rec['checked']} of them propagated in full in this run: at most {lg['distance_m'] * 1e3:.3g} "
             f"mm ({lg['distance_m_field']}) and {lg['time_s']:.2g} s ({lg['time_s_field']})")
    from ..truth.releases import CONTRACT  # here: the truth package loads with a nonlinear run only

    contract = f"the accuracy contract ({CONTRACT['distance_m'] * 100:g} cm, {CONTRACT['time_s']:g} s)"
    if rec.get("fell_back"):
        return how + f"; {bound}, outside {contract}: every release was propagated in full."
    return how + f"; {bound}, within {contract}."
