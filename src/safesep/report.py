"""The separation report: one self-contained HTML file (figures embedded as PNG data URIs,
inline CSS, no script, no network), the figures as PNG and SVG, and ``summary.json`` with
every number the report shows, from a :class:`safesep.pipeline.RunBundle`.

The HTML is rendered from the summary alone (:func:`build_summary`, then
:func:`render_html`), so that every number on the page is in ``summary.json``.

>>> fmt_num(0.0732231), fmt_num(8990.2049, 1), fmt_num(float("inf")), fmt_num(None)
('0.0732231', '8990.2', 'inf', '-')
"""

from __future__ import annotations

import base64
import html
import math
import os
import re
from pathlib import Path

from .errors import InputError

__all__ = ["write_report", "build_summary", "render_html", "write_samples_parquet", "require_parquet",
           "MissingExtraError", "FIGURES",
           "PAPER", "fmt_num", "fmt_pct", "fmt_ci", "REPORT_FORMAT"]

#: Version of the summary.json layout.
REPORT_FORMAT = 1

#: Figures of the report: file stem -> title.
FIGURES = {
    "fig3_trajectory": "Figure 3: nominal relative trajectory and camera field of view",
    "fig4_design_check": "Figure 4: a da against a dlambda, 3-sigma p, no drag",
    "fig5_no_reduction": "Figure 5: a da against a dlambda, p = 0, drag",
    "fig6_nominal": "Figure 6: a da against a dlambda, configured p, drag",
    "fig7_ade_adi": "Figure 7: a de against a di after the 2nd maneuver",
    "fig8_min_rn": "Figure 8: minimum R-N distance against a da",
    "fig9_tn_crossing": "Figure 9: nearest T-N crossing against f1",
    "table3_risk": "Table 3: risk against p",
}

#: The paper's statements (Wermuth, Gaias, D'Amico 2015) that the BIROS/AVANTI report
#: compares with: key -> (where, statement, value, unit, kind). ``kind`` says how a run
#: agrees: "none" (no sample in the paper's run: see :data:`PAPER_ZERO_UPPER`), "above"/"below" (estimate beyond/within the value), "about"
#: (within :data:`ABOUT_FRACTION` of it), "at_least" (the value or more, within
#: :data:`AT_LEAST_FRACTION`), "near" (within :data:`NEAR_P_M_S`), "known" (a known
#: difference, SPEC).
PAPER = {
    "design_check_approach": ("Figure 4", "no sample with a da > 0 (3-sigma p, no drag)", 0.0, "-", "none"),
    "no_reduction_approach": ("Figure 5", "more than 40 % of the samples with a da > 0 at E2", 0.40, "-", "above"),
    "no_reduction_radar_lost": ("Figure 5", "about 3.6 % with a dlambda < 5 km at E24", 0.036, "-", "about"),
    "no_reduction_overtaken": ("Figure 5", "about 0.3 % with a dlambda < 0 at E24", 0.003, "-", "about"),
    "nominal_approach": ("abstract, Table 3", "P(approach) below 0.1 % at p = 0.055 m/s", 0.001, "-", "below"),
    "nominal_evaporation": ("abstract, Table 3", "P(evaporation) below 0.1 % at p = 0.055 m/s", 0.001, "-", "below"),
    "nominal_visibility": ("Figure 7", "visibility limits violated in 0.02 % of the cases", 0.0002, "-", "known"),
    "nominal_min_ade_adi": ("Figure 7", "a de and a di never below 150 m", 150.0, "m", "above"),
    "nominal_min_rn_near_zero_ada": ("Figure 8", "minimum R-N distance about 150 m or more where a da is about 0",
                                     150.0, "m", "at_least"),
    "tn_crossing_3sigma": ("Figure 9", "nearest T-N crossing farther than 1600 m at f1 = 0.7", 1600.0, "m", "above"),
    "table3_best_p": ("Table 3", "minimum of the combined risk near p = 0.055 m/s", 0.055, "m/s", "near"),
}

#: Samples of the paper's Monte Carlo runs.
PAPER_SAMPLES = 100_000

#: A probability consistent with the paper seeing no event at all in its runs: 0 of
#: PAPER_SAMPLES bounds it below 3 / PAPER_SAMPLES (95 %, the "rule of three").
PAPER_ZERO_UPPER = 3.0 / PAPER_SAMPLES

#: Relative tolerance of the paper's "about" probabilities (SPEC: 3.6 % -> 3.0-4.0 %,
#: 0.3 % -> 0.2-0.4 %).
ABOUT_FRACTION = 1.0 / 3.0

#: Relative tolerance of "about 150 m or more" (Figure 8).
AT_LEAST_FRACTION = 0.1

#: How near the minimising p must be to the paper's 0.055 m/s to count as "near" [m/s].
NEAR_P_M_S = 0.01


def _agrees(kind, paper, model, ci95=None, count=None):
    """'yes', 'no' or 'known difference' for one of the paper's statements.

    >>> _agrees("about", 0.036, 0.0355, [0.033, 0.038]), _agrees("below", 0.001, 0.002)
    ('yes', 'no')
    >>> _agrees("none", 0.0, 1e-5, [1.8e-6, 5.7e-5]), _agrees("none", 0.0, 1e-3, [8e-4, 1.2e-3])
    ('yes', 'no')
    """
    if kind == "known":
        return "known difference"
    if model is None:
        return "no"
    if kind == "none":
        ok = count == 0 or (ci95 is not None and ci95[0] <= PAPER_ZERO_UPPER)
    elif kind == "above":
        ok = model > paper
    elif kind == "below":
        ok = model < paper
    elif kind == "about":
        lo, hi = paper * (1 - ABOUT_FRACTION), paper * (1 + ABOUT_FRACTION)
        ok = lo <= model <= hi if ci95 is None else (ci95[0] <= hi and ci95[1] >= lo)
    elif kind == "at_least":
        ok = model >= paper * (1 - AT_LEAST_FRACTION)
    elif kind == "near":
        ok = abs(model - paper) <= NEAR_P_M_S
    else:
        raise ValueError(kind)
    return "yes" if ok else "no"


#: Sections of a mission file, in report order.
SECTIONS = ("carrier", "deployed", "deployer", "constraints", "aim", "errors", "drag", "montecarlo")

#: Table 3 rows shown in the HTML (the whole grid is in summary.json).
TABLE3_SHOWN_ROWS = 13


# ---------------------------------------------------------------------------------------------
# Number formatting (one place, so the tests can find the page's numbers)


def fmt_num(x, digits=None):
    """A number as the report shows it: ``digits`` decimals, or 6 significant digits;
    ``inf``, ``-`` for None/NaN."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    x = float(x)
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if digits is None:
        return f"{x:.6g}"
    return f"{x:.{digits}f}"


def fmt_pct(x, samples, unit=True):
    """A probability in percent with the resolution of ``samples`` (at least 3 decimals).

    >>> fmt_pct(7 / 20000, 20000), fmt_pct(1 / 10**7, 10**7), fmt_pct(0.5, 100, unit=False)
    ('0.035 %', '0.00001 %', '50.000')
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    decimals = max(3, int(math.ceil(math.log10(max(samples, 1)))) - 2)
    return f"{100.0 * float(x):.{decimals}f}" + (" %" if unit else "")


def fmt_ci(pr):
    """A probability with its 95 % interval, e.g. '0.035 % [0.017, 0.072] %'.

    >>> fmt_ci({"estimate": 0.5, "ci95": [0.4, 0.6], "samples": 100})
    '50.000 % [40.000, 60.000] %'
    """
    n = pr["samples"]
    return (f"{fmt_pct(pr['estimate'], n)} [{fmt_pct(pr['ci95'][0], n, unit=False)}, "
            f"{fmt_pct(pr['ci95'][1], n, unit=False)}] %")


def _unit_of(description, key):
    if description:
        m = re.search(r"\[([^\]]+)\]", description)
        if m:
            return m.group(1)
    for suffix, unit in (("_m_s", "m/s"), ("_kg_m3", "kg/m^3"), ("_m2", "m^2"), ("_kg", "kg"), ("_deg", "deg"),
                         ("_arcsec", "arcsec"), ("_hours", "h"), ("_m", "m")):
        if key.endswith(suffix):
            return unit
    return "-"


def _prob(pr):
    return {"count": int(pr.count), "samples": int(pr.samples), "estimate": float(pr.estimate),
            "ci95": [float(pr.ci95[0]), float(pr.ci95[1])]}


def _prob_from_counts(count, samples):
    from .stats import wilson_interval

    count, samples = int(count), int(samples)
    return {"count": count, "samples": samples, "estimate": count / samples if samples else float("nan"),
            "ci95": [float(x) for x in wilson_interval(count, samples)]}


def _risk_entry(approach, evaporation, weight):
    """Risk = P(approach) + w P(evaporation) with its 95 % interval: for w = 1 the Wilson
    interval of the summed count (approach at E2 and evaporation at E24 exclude each other in
    practice: a sample drifting back towards the carrier does not pass the evaporation
    distance within a day); otherwise the sums of the bounds (conservative)."""
    from .stats import wilson_interval

    samples = approach["samples"]
    est = approach["estimate"] + weight * evaporation["estimate"]
    if weight == 1.0:
        ci = [float(x) for x in wilson_interval(approach["count"] + evaporation["count"], samples)]
        how = "Wilson interval of the summed count"
    else:
        ci = [approach["ci95"][0] + weight * evaporation["ci95"][0], approach["ci95"][1] + weight * evaporation["ci95"][1]]
        how = "sum of the weighted Wilson bounds"
    return {"estimate": float(est), "ci95": ci, "interval": how}


# ---------------------------------------------------------------------------------------------
# The summary


def _is_paper_case(mission):
    from .mission import default_mission

    ref = default_mission()
    keep = [s for s in SECTIONS if s != "montecarlo"]
    return mission.model_dump(include=set(keep)) == ref.model_dump(include=set(keep))


def _inputs(mission):
    rows = []
    data = mission.model_dump()
    rows.append({"section": "", "key": "name", "value": mission.name, "unit": "-", "description": "mission name"})
    for section in SECTIONS:
        model = type(getattr(mission, section))
        for key, info in model.model_fields.items():
            rows.append({"section": section, "key": key, "value": data[section][key],
                         "unit": _unit_of(info.description, key),
                         "description": re.sub(r"\s*\[[^\]]*\]", "", info.description or "") or
                         f"{section} {key.replace('_', ' ')}"})
    return rows


def build_summary(bundle) -> dict:
    """Every number of the report, as plain JSON data (NaN and inf survive as floats here;
    :func:`safesep.jsonout.dumps` turns them into null)."""
    from . import __version__
    from .pipeline import RUN_TITLES
    from .montecarlo import EVENTS, ADA_NEAR_ZERO_M

    mission, design, runs, sweep = bundle.mission, bundle.design, bundle.runs, bundle.sweep
    nominal = runs["nominal"]
    weight = float(getattr(sweep, "evaporation_weight", mission.montecarlo.evaporation_weight))
    sd = sweep.to_dict()

    run_out = {}
    for name in ("design_check", "no_reduction", "nominal"):
        r = runs[name]
        run_out[name] = {
            "title": RUN_TITLES.get(name, name),
            "p_m_s": float(r.p_m_s), "drag": name != "design_check" and bool(mission.drag.enabled),
            "samples": int(r.samples), "seed": int(r.seed),
            "subsample_stride": int(r.subsample_stride),
            "probabilities": {e: _prob(r.probabilities[e]) for e in EVENTS if e in r.probabilities},
            "summaries_m": r.summaries,
        }

    rows = []
    for j, p in enumerate(sd["grid_m_s"]):
        a = _prob_from_counts(sd["counts"]["approach_e2"][j], sd["samples"])
        e = _prob_from_counts(sd["counts"]["evaporation_e24"][j], sd["samples"])
        rows.append({"p_m_s": float(p), "approach": a, "evaporation": e, "risk": _risk_entry(a, e, weight)})
    best = sweep.best_index
    table3 = {"samples": int(sd["samples"]), "risk_definition": sd["risk_definition"],
              "evaporation_weight": weight, "rows": rows, "best_index": int(best),
              "best_p_m_s": float(sd["best_p_m_s"]), "best_risk": rows[best]["risk"]}

    pa = _prob(nominal.probabilities["approach_e2"])
    pe = _prob(nominal.probabilities["evaporation_e24"])
    configured = {"p_m_s": float(nominal.p_m_s), "approach": pa, "evaporation": pe, "risk": _risk_entry(pa, pe, weight)}
    grid = sd["grid_m_s"]
    in_grid = any(abs(g - nominal.p_m_s) <= 1e-12 * max(1.0, abs(g)) for g in grid)
    best_risk = rows[best]["risk"]
    overlap = (configured["risk"]["ci95"][0] <= best_risk["ci95"][1]
               and best_risk["ci95"][0] <= configured["risk"]["ci95"][1])
    # Grid values whose risk interval overlaps the minimum's: not distinguishable from it.
    alike = [r["p_m_s"] for r in rows if r["risk"]["ci95"][0] <= best_risk["ci95"][1]]
    choice = {
        "configured": configured,
        "best": {"p_m_s": table3["best_p_m_s"], "approach": rows[best]["approach"],
                 "evaporation": rows[best]["evaporation"], "risk": best_risk},
        "configured_in_grid": bool(in_grid),
        "grid_m_s": [float(grid[0]), float(grid[-1]), len(grid)],
        "p_3sigma_m_s": float(design.p_3sigma_m_s),
        "p_range_m_s": [float(x) for x in design.p_range_m_s],
        "configured_within_eq22": bool(nominal.p_m_s < design.p_range_m_s[1]),
        "intervals_overlap": bool(overlap),
        "indistinguishable_p_m_s": [float(min(alike)), float(max(alike))],
        "risk_definition": sd["risk_definition"],
    }
    # Eq. (19): the commanded 2nd impulse with its tangential component reduced by |p|.
    dv2 = list(design.dv2_relative_rtn_m_s)
    dv2[1] -= math.copysign(abs(nominal.p_m_s), dv2[1])
    choice["dv2_commanded_relative_rtn_m_s"] = [float(x) for x in dv2]
    choice["dv2_commanded_carrier_burn_rtn_m_s"] = [-float(x) + 0.0 for x in dv2]

    checks = [{"identifier": c.identifier, "description": c.description, "passed": bool(c.passed),
               "value": c.value, "limit": c.limit, "margin": c.margin, "unit": c.unit} for c in design.checks]

    vis = run_out["nominal"]["probabilities"]["visibility_e2"]
    known = {
        "visibility_fraction": {"paper": PAPER["nominal_visibility"][2], "model": vis,
                                "ade_max_m": design.bounds_m["ade"][1], "adi_max_m": design.bounds_m["adi"][1],
                                "ade_e2_std_m": nominal.summaries["ade_e2"]["std"]},
        "table3_values_lost": True,
        "table3_best_p_m_s": {"paper": PAPER["table3_best_p"][2], "model": table3["best_p_m_s"]},
        "agreement_tolerances": {"about_fraction": ABOUT_FRACTION, "at_least_fraction": AT_LEAST_FRACTION,
                                 "near_p_m_s": NEAR_P_M_S, "paper_samples": PAPER_SAMPLES,
                                 "paper_zero_upper": PAPER_ZERO_UPPER},
    }

    paper_case = _is_paper_case(mission)
    comparison = _paper_comparison(run_out, design, table3) if paper_case else []

    dd = design.to_dict()
    dd.pop("checks", None)
    return {
        "report_format": REPORT_FORMAT,
        "safesep_version": __version__,
        "mission": mission.model_dump(),
        "inputs": _inputs(mission),
        "design": dd,
        "checks": checks,
        "checks_passed": int(sum(c["passed"] for c in checks)),
        "checks_total": len(checks),
        "runs": run_out,
        "table3": table3,
        "choice": choice,
        "paper_case": bool(paper_case),
        "paper_comparison": comparison,
        "known_differences": known,
        "ada_near_zero_band_m": float(ADA_NEAR_ZERO_M),
        "figures": {},
    }


def _paper_comparison(runs, design, table3):
    """Rows (where, statement, paper value, model value, interval, unit) for the BIROS/AVANTI case."""
    def prob_row(key, run, event):
        where, text, paper, unit, kind = PAPER[key]
        pr = runs[run]["probabilities"][event]
        return {"key": key, "where": where, "statement": text, "paper": paper, "model": pr["estimate"],
                "count": pr["count"], "samples": pr["samples"], "ci95": pr["ci95"], "unit": "probability",
                "agrees": _agrees(kind, paper, pr["estimate"], pr["ci95"], pr["count"])}

    def value_row(key, model, what):
        where, text, paper, unit, kind = PAPER[key]
        return {"key": key, "where": where, "statement": text, "paper": paper, "model": model, "count": None,
                "samples": None, "ci95": None, "unit": unit, "model_is": what, "agrees": _agrees(kind, paper, model)}

    nom = runs["nominal"]["summaries_m"]
    tn_min = runs["nominal"]["summaries_m"]["tn_crossing"]["min"]
    return [
        prob_row("design_check_approach", "design_check", "approach_e2"),
        prob_row("no_reduction_approach", "no_reduction", "approach_e2"),
        prob_row("no_reduction_radar_lost", "no_reduction", "radar_lost_e24"),
        prob_row("no_reduction_overtaken", "no_reduction", "overtaken_e24"),
        prob_row("nominal_approach", "nominal", "approach_e2"),
        prob_row("nominal_evaporation", "nominal", "evaporation_e24"),
        prob_row("nominal_visibility", "nominal", "visibility_e2"),
        value_row("nominal_min_ade_adi", min(nom["ade_e2"]["min"], nom["adi_e2"]["min"]),
                  "smallest a de or a di of all samples"),
        value_row("nominal_min_rn_near_zero_ada", nom["min_rn_e2_near_zero_ada"]["min"],
                  "smallest minimum R-N distance where |a da| <= the band"),
        value_row("tn_crossing_3sigma", design.nearest_tn_crossing_3sigma_m,
                  f"design value at f1 = 0.7 (all samples: smallest {fmt_num(tn_min, 1)} m)"),
        value_row("table3_best_p", table3["best_p_m_s"], "p of the smallest risk on the grid"),
    ]


# ---------------------------------------------------------------------------------------------
# Figures


def make_figures(bundle, summary):
    """The report's figures: stem -> (Figure, caption)."""
    from . import figures as F

    m, d, runs = bundle.mission, bundle.design, bundle.runs
    t = summary["table3"]
    con = m.constraints
    out = {}
    out["fig3_trajectory"] = (F.figure_trajectory(d, m), (
        f"Nominal trajectory in RTN (carrier at the origin) with k = {d.k}, the configured |p| = "
        f"{fmt_num(m.montecarlo.p_m_s)} m/s, no drag and no errors: grey before the 2nd maneuver, black after it. "
        f"Thin blue lines: camera half fields of view {fmt_num(con.camera_half_fov_r_deg)} deg (R) and "
        f"{fmt_num(con.camera_half_fov_n_deg)} deg (N); in the R-N view at the smallest along-track separation, "
        f"{fmt_num(con.adlambda_min_m)} m (Eq. 12)."))
    for stem, run in (("fig4_design_check", "design_check"), ("fig5_no_reduction", "no_reduction"),
                      ("fig6_nominal", "nominal")):
        r = runs[run]
        s = summary["runs"][run]
        out[stem] = (F.figure_ada_adlambda(r, m, title=s["title"]), (
            f"{s['title']}. Residual a da against the mean along-track separation a dlambda at E2 (left) and "
            f"E24 (right); green lines: radar separability ({fmt_num(con.adlambda_min_m)} m) and camera "
            f"detectability ({fmt_num(con.adlambda_max_m)} m). {F.sample_caption(r, len(r.subsample.get('ada_e2', [])))}."))
    nom = runs["nominal"]
    shown = len(nom.subsample.get("ada_e2", []))
    out["fig7_ade_adi"] = (F.figure_ade_adi(nom, d, m), (
        f"a de against a di at E2, configured p. Red: safety limit {fmt_num(con.min_rn_distance_m)} m; blue: "
        f"visibility limits {fmt_num(d.bounds_m['ade'][1], 1)} m (R) and {fmt_num(d.bounds_m['adi'][1], 1)} m (N). "
        f"{F.sample_caption(nom, shown)}."))
    out["fig8_min_rn"] = (F.figure_min_rn(nom, m, summary["ada_near_zero_band_m"]), (
        f"Minimum R-N distance (Eq. 26, valid for a da = 0) against a da at E2, configured p; shaded: "
        f"|a da| <= {fmt_num(summary['ada_near_zero_band_m'])} m. {F.sample_caption(nom, shown)}."))
    out["fig9_tn_crossing"] = (F.figure_tn_crossing(nom, d, m), (
        f"Along-track distance at the nearest crossing of the T-N plane between the release and the 2nd "
        f"maneuver against the deployer factor f1 (with attitude errors and drag); markers: the design's values "
        f"at f1 = 1 and at {fmt_num(m.errors.p_sigma_level)} sigma. {F.sample_caption(nom, shown, method='points')}."))
    out["table3_risk"] = (F.figure_risk(t, m.montecarlo.p_m_s, d.p_3sigma_m_s, con.configuration), (
        f"P(approach), P(evaporation) and the risk {t['risk_definition']} against |p| over "
        f"{len(t['rows'])} grid values, {t['samples']} samples, with 95 % Wilson intervals; the configured "
        f"|p| = {fmt_num(m.montecarlo.p_m_s)} m/s and the minimum at |p| = {fmt_num(t['best_p_m_s'])} m/s."))
    return out


# ---------------------------------------------------------------------------------------------
# HTML

CSS = """
:root { --ink: #1b1f24; --muted: #5b6470; --rule: #d0d5db; --head: #eef1f4; --pass: #1e7b34;
        --fail: #b3261e; --accent: #1f4e79; }
* { box-sizing: border-box; }
body { margin: 0; background: #f6f7f9; color: var(--ink);
       font: 14px/1.5 "Liberation Sans", "DejaVu Sans", Arial, Helvetica, sans-serif; }
main { max-width: 1180px; margin: 0 auto; padding: 28px 40px 60px; background: #fff;
       box-shadow: 0 0 0 1px var(--rule); }
header { border-bottom: 3px solid var(--accent); padding-bottom: 10px; margin-bottom: 18px; }
header .kicker { text-transform: uppercase; letter-spacing: .08em; color: var(--muted); font-size: 12px; }
h1 { font-size: 24px; margin: 4px 0 6px; }
h2 { font-size: 19px; color: var(--accent); border-bottom: 1px solid var(--rule); padding-bottom: 4px;
     margin: 34px 0 12px; }
h3 { font-size: 15px; margin: 20px 0 8px; }
p { margin: 6px 0 10px; }
.meta { color: var(--muted); font-size: 13px; }
nav ol { columns: 2; margin: 6px 0 0; padding-left: 20px; }
nav a, a { color: var(--accent); }
table { border-collapse: collapse; width: 100%; margin: 8px 0 14px; font-size: 13px; }
th, td { border: 1px solid var(--rule); padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: var(--head); font-weight: 600; }
table.compact { width: auto; min-width: 70%; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
.ci { color: var(--muted); white-space: nowrap; }
.inputs { display: grid; grid-template-columns: 1fr 1fr; gap: 0 22px; align-items: start; }
.inputs table { margin: 4px 0 10px; font-size: 12.5px; }
.inputs caption { text-align: left; font-weight: 700; padding: 4px 0; }
tr.highlight td { background: #fff6dc; }
tr.section td { background: #f3f5f7; font-weight: 600; }
.badge { display: inline-block; min-width: 44px; text-align: center; padding: 1px 6px; border-radius: 3px;
         font-weight: 700; font-size: 12px; color: #fff; }
.pass { background: var(--pass); } .fail { background: var(--fail); }
.box { border: 1px solid var(--rule); border-left: 4px solid var(--accent); background: #f9fafb;
       padding: 10px 14px; margin: 10px 0 16px; }
.box.warn { border-left-color: #b7791f; }
.grid2 { display: grid; grid-template-columns: 1fr 1fr; gap: 18px; }
figure { margin: 14px 0 22px; }
figure img { width: 100%; height: auto; border: 1px solid var(--rule); }
figcaption { font-size: 12.5px; color: var(--muted); margin-top: 4px; }
figcaption b { color: var(--ink); }
code { font-family: "DejaVu Sans Mono", monospace; font-size: 12.5px; }
footer { margin-top: 40px; border-top: 1px solid var(--rule); padding-top: 8px; color: var(--muted);
         font-size: 12px; }
@media print { body { background: #fff; } main { box-shadow: none; max-width: none; }
               figure, table { break-inside: avoid; } }
"""


def _e(x):
    return html.escape(str(x), quote=True)


def _pct_ci(pr):
    n = pr["samples"]
    return (f"{fmt_pct(pr['estimate'], n)} <span class=\"ci\">[{fmt_pct(pr['ci95'][0], n, unit=False)}, "
            f"{fmt_pct(pr['ci95'][1], n, unit=False)}] %</span>")


def _vec(v, digits=6):
    return "(" + ", ".join(f"{x:+.{digits}f}" for x in v) + ")"


def _table(head, rows, num_cols=(), row_classes=None, caption=None, css=None):
    num = ' class="num"'
    out = [(f'<table class="{css}">' if css else "<table>") + (f"<caption>{_e(caption)}</caption>" if caption else "")
           + "<thead><tr>"]
    for i, h in enumerate(head):
        out.append(f"<th{num if i in num_cols else ''}>{h}</th>")
    out.append("</tr></thead><tbody>")
    for k, row in enumerate(rows):
        cls = (row_classes or {}).get(k)
        out.append(f'<tr class="{cls}">' if cls else "<tr>")
        for i, cell in enumerate(row):
            out.append(f"<td{num if i in num_cols else ''}>{cell}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _figure_html(stem, summary, images):
    info = summary["figures"][stem]
    data = base64.b64encode(images[stem]).decode("ascii")
    return (f'<figure id="{stem}"><img alt="{_e(FIGURES[stem])}" src="data:image/png;base64,{data}">'
            f"<figcaption><b>{_e(FIGURES[stem])}.</b> {_e(info['caption'])} "
            f"(<a href=\"{_e(info['svg'])}\">SVG</a>, <a href=\"{_e(info['png'])}\">PNG</a>)</figcaption></figure>")


def render_html(summary: dict, images: dict) -> str:
    """The report page from ``summary`` and ``images`` (stem -> PNG bytes)."""
    s = summary
    m, d = s["mission"], s["design"]
    con = m["constraints"]
    runs, t3, ch = s["runs"], s["table3"], s["choice"]
    nom = runs["nominal"]
    n_nom = nom["samples"]
    parts = []
    add = parts.append
    checks_ok = s["checks_passed"] == s["checks_total"]
    fail_badge = "" if checks_ok else ' <span class="badge fail">FAIL</span>'
    add(f"<header><div class=\"kicker\">Separation safety report &middot; safesep {_e(s['safesep_version'])}</div>"
        f"<h1>{_e(m['name'])}</h1>"
        f"<div class=\"meta\">Method: M. Wermuth, G. Gaias, S. D'Amico, &ldquo;Safe Picosatellite Release from a "
        f"Small Satellite Carrier&rdquo;, J. Spacecraft and Rockets 52(5), 2015. Carrier: {_e(m['carrier']['name'])}; "
        f"released: {_e(m['deployed']['name'])}; configuration: {_e(con['configuration'])}. Monte Carlo: "
        f"{n_nom} samples, seed {nom['seed']}.</div></header>")

    # Summary box
    cr = ch["configured"]["risk"]
    add("<section class=\"box\"><b>Result.</b> "
        f"Design: {s['checks_passed']} of {s['checks_total']} Table 1 checks pass"
        f"{fail_badge}. "
        f"At the configured |p| = {fmt_num(ch['configured']['p_m_s'])} m/s: P(approach) = "
        f"{_pct_ci(ch['configured']['approach'])}, P(evaporation) = {_pct_ci(ch['configured']['evaporation'])}, "
        f"risk = {_pct_ci(dict(cr, samples=n_nom))}. "
        f"The p sweep's minimum risk is {fmt_pct(ch['best']['risk']['estimate'], n_nom)} at |p| = "
        f"{fmt_num(ch['best']['p_m_s'])} m/s. Intervals are 95 % (Wilson).</section>")

    toc = [("read", "How to read this report"), ("inputs", "Inputs"), ("design", "Design"),
           ("checks", "Table 1 constraints"), ("trajectory", "Nominal trajectory"),
           ("montecarlo", "Monte Carlo results"), ("table3", "Table 3: choice of p"),
           ("differences", "Known differences from the paper")]
    add("<nav><b>Contents</b><ol>" + "".join(f"<li><a href=\"#{a}\">{_e(b)}</a></li>" for a, b in toc) + "</ol></nav>")

    add("<h2 id=\"read\">1. How to read this report</h2>"
        "<p>The report verifies a two-impulse release: the deployer's impulse at u1 and the carrier's drift-reduction "
        "burn k half revolutions later, designed in relative orbital elements (ROE) of the released satellite "
        "relative to the carrier. All lengths are dimensional ROE (a times the ROE) or RTN positions, in metres; "
        "R is radial, T along-track, N cross-track. Section 2 lists every input with its unit; section 3 the design "
        "(Table 2 bounds, the impulses, k, the range of p); section 4 each constraint of the paper's Table 1 as PASS "
        "or FAIL with its margin (positive margin: satisfied). Sections 6 and 7 give Monte Carlo probabilities as "
        "counts over the number of samples with their 95 % Wilson intervals: a count of 0 gives an estimate of 0 and "
        "only an upper bound. E2 is right after the 2nd maneuver, E24 a fixed time after it. <i>Approach</i>: the "
        "residual drift points back towards the carrier at E2; <i>evaporation</i>: the along-track separation exceeds "
        "the evaporation distance at E24. Scatter figures show the run's deterministic subsample (their titles say "
        "which samples) as density where there are many points. Every number on this page is also in "
        "<code>summary.json</code>.</p>")

    # Inputs
    add("<h2 id=\"inputs\">2. Inputs</h2><p>The mission file's values (defaults where the file is silent).</p>")
    add(f"<p>Mission name: <b>{_e(m['name'])}</b>.</p><div class=\"inputs\">")
    for section in SECTIONS:
        rows = []
        for r in s["inputs"]:
            if r["section"] != section:
                continue
            val = r["value"]
            shown = (fmt_num(val) if isinstance(val, (int, float)) and not isinstance(val, bool) else
                     "true" if val is True else "false" if val is False else val)
            rows.append([f"<code>{_e(r['key'])}</code>", _e(shown), _e(r["unit"]), _e(r["description"])])
        add(_table(["key", "value", "unit", "description"], rows, num_cols=(1,), caption=f"[{section}]"))
    add("</div>")
    if m["montecarlo"]["samples"] != n_nom or m["montecarlo"]["seed"] != nom["seed"]:
        add(f"<p class=\"box warn\">This run used {n_nom} samples and seed {nom['seed']} (the mission file says "
            f"{m['montecarlo']['samples']} and {m['montecarlo']['seed']}).</p>")

    # Design
    b = d["bounds_m"]
    add("<h2 id=\"design\">3. Design</h2>")
    add(_table(["quantity", "value", "unit", "source"], css="compact", rows=[
        ["carrier semi-major axis a", fmt_num(d["a_m"], 1), "m", "R_E + altitude"],
        ["mean motion n", f"{d['n_rad_s']:.6e}", "rad/s", ""],
        ["orbital velocity v", fmt_num(d["v_m_s"], 2), "m/s", ""],
        ["configuration", _e(d["configuration"]), "-",
         "anti-parallel e/i, eta = 180 deg" if d["configuration"] == "leading" else "parallel e/i, eta = 0 deg"],
        ["deployer design error e~", fmt_num(d["e_tilde_m_s"]), "m/s", "error fraction x dv"],
        ["a de_min", fmt_num(d["ade_min_m"], 2), "m", "Eq. (11)"],
        ["a di margin e~/n", fmt_num(d["adi_margin_m"], 2), "m", "safety #7"],
        ["aimed a de_F, a di_F", f"{fmt_num(d['ade_f_m'])}, {fmt_num(d['adi_f_m'])}", "m", "mission [aim]"],
        ["a dlambda*", fmt_num(d["adlambda_star_m"], 2), "m", "first of Eq. (10)"],
        ["a da1 after the release", fmt_num(d["ada1_m"], 2), "m", "Eq. (3)"],
        ["admissible k and a dlambda_F", _e(", ".join(f"k = {k}: {fmt_num(v, 1)} m" for k, v in d["adlambda_f_m"].items())),
         "m", "Eqs. (14)-(15)"],
        ["chosen k", str(d["k"]), "-", "mission [aim] or the largest admissible"],
        ["range of |p|", f"{fmt_num(d['p_range_m_s'][0])} &le; |p| &lt; {fmt_num(d['p_range_m_s'][1])}", "m/s", "Eq. (22)"],
        ["|p| for 3 sigma under-performance", fmt_num(d["p_3sigma_m_s"]), "m/s", "e1 + e2, Eq. (22)"],
        ["differential ballistic coefficient dB", fmt_num(d["delta_b_m2_kg"], 4), "m^2/kg", "B = c_D A / m"],
        ["drag scale dB rho v^2 / n^2", fmt_num(d["drag_scale_m"], 4), "m", "Eqs. (24)-(25)"],
        ["nearest T-N crossing, nominal and at 3 sigma",
         f"{fmt_num(d['nearest_tn_crossing_m'], 1)}, {fmt_num(d['nearest_tn_crossing_3sigma_m'], 1)}", "m", "Figure 9"],
    ], num_cols=(1,)))
    add("<h3>Table 2: admissible sizes of the final relative orbit</h3>")
    add(_table(["aimed ROE", "min [m]", "max [m]", "aimed [m]"], [
        ["a dlambda", fmt_num(b["adlambda"][0], 2), fmt_num(b["adlambda"][1], 2), fmt_num(d["adlambda_f_m"][str(d["k"])], 1)],
        ["a de", fmt_num(b["ade"][0], 2), fmt_num(b["ade"][1], 2), fmt_num(d["ade_f_m"])],
        ["a di", fmt_num(b["adi"][0], 2), fmt_num(b["adi"][1], 2), fmt_num(d["adi_f_m"])],
    ], num_cols=(1, 2, 3)))
    add("<h3>Impulses (RTN, m/s)</h3>")
    add(_table(["impulse", "where", "dv_R", "dv_T", "dv_N", "meaning"], [
        ["dv1, deployer", "u1", *(fmt_num(x) for x in d["dv1_rtn_m_s"]), "on the released satellite (Eq. 17)"],
        ["dv2, relative-equivalent", "u2 = u1 + k pi", *(fmt_num(x) for x in d["dv2_relative_rtn_m_s"]),
         "the paper's dv2 (Eq. 17): its effect on the relative state"],
        ["&minus;dv2, carrier burn", "u2 = u1 + k pi", *(fmt_num(x) for x in d["dv2_carrier_burn_rtn_m_s"]),
         "what the carrier actually commands (before the reduction by p)"],
    ], num_cols=(2, 3, 4)))
    add(_table(["impulse with the configured |p| (Eq. 19)", "dv_R", "dv_T", "dv_N"], [
        ["dv2, relative-equivalent, tangential component reduced by |p|",
         *(fmt_num(x) for x in ch["dv2_commanded_relative_rtn_m_s"])],
        ["&minus;dv2, the carrier burn commanded", *(fmt_num(x) for x in ch["dv2_commanded_carrier_burn_rtn_m_s"])],
    ], num_cols=(1, 2, 3), css="compact"))
    add(f"<p>The commanded tangential component of the 2nd impulse is reduced in magnitude by the configured "
        f"|p| = {fmt_num(ch['configured']['p_m_s'])} m/s (Eq. 19), so that a deployer under-performance does not "
        f"reverse the drift.</p>")

    # Checks
    add(f"<h2 id=\"checks\">4. Table 1 constraints (configured |p| = {fmt_num(ch['configured']['p_m_s'])} m/s)</h2>")
    rows = []
    for c in s["checks"]:
        badge = '<span class="badge pass">PASS</span>' if c["passed"] else '<span class="badge fail">FAIL</span>'
        rows.append([badge, _e(c["identifier"]), _e(c["description"]), fmt_num(c["value"]), fmt_num(c["limit"]),
                     fmt_num(c["margin"]), _e(c["unit"])])
    add(_table(["status", "constraint", "description", "value", "limit", "margin", "unit"], rows, num_cols=(3, 4, 5)))
    eta = "180 deg (anti-parallel e/i)" if d["configuration"] == "leading" else "0 deg (parallel e/i)"
    add(f"<p>Safety #2 (first crossing of the along-track axis: with dlambda_F and chi = 0 it fixes eta) holds by "
        f"construction: eta = {eta} for the {_e(d['configuration'])} configuration. A margin is value minus limit for "
        f"a lower limit and limit minus value for an upper one; inf where there is nothing to cross.</p>")

    # Trajectory
    add("<h2 id=\"trajectory\">5. Nominal trajectory</h2>")
    add(_figure_html("fig3_trajectory", s, images))

    # Monte Carlo
    add("<h2 id=\"montecarlo\">6. Monte Carlo results</h2>")
    add("<p>Three runs with the same dispersion samples (same seed): per sample the deployer factor f1, the thruster "
        "factor f2, attitude errors of both maneuvers and the differential ballistic coefficient are drawn "
        "(Eq. 23); counts are over all samples, intervals 95 % Wilson.</p>")
    from .montecarlo import EVENTS

    head = ["event"] + [f"{_e(runs[r]['title'])}<br>|p| = {fmt_num(runs[r]['p_m_s'])} m/s" for r in runs]
    rows = []
    for e in EVENTS:
        row = [f"<b>{_e(e)}</b><br><span class=\"meta\">{_e(EVENTS[e])}</span>"]
        for r in runs:
            pr = runs[r]["probabilities"].get(e)
            row.append("-" if pr is None else f"<b>{pr['count']}</b> of {pr['samples']}<br>{_pct_ci(pr)}")
        rows.append(row)
    add(_table(head, rows, num_cols=(1, 2, 3)))
    add("<h3>Outcomes of the configured run (all samples; percentiles from the subsample)</h3>")
    qrows = []
    for q, sm in nom["summaries_m"].items():
        qrows.append([_e(q), str(sm.get("count", "-")), fmt_num(sm.get("mean"), 2), fmt_num(sm.get("std"), 2),
                      fmt_num(sm.get("min"), 2), fmt_num(sm.get("p1"), 2), fmt_num(sm.get("p50"), 2),
                      fmt_num(sm.get("p99"), 2), fmt_num(sm.get("max"), 2)])
    add(_table(["outcome [m]", "samples", "mean", "std", "min", "1 %", "median", "99 %", "max"], qrows,
               num_cols=tuple(range(1, 9))))
    for stem in ("fig4_design_check", "fig5_no_reduction", "fig6_nominal", "fig7_ade_adi", "fig8_min_rn",
                 "fig9_tn_crossing"):
        add(_figure_html(stem, s, images))

    # Table 3
    add("<h2 id=\"table3\">7. Table 3: choice of p</h2>")
    add(f"<p>Risk definition: <b>{_e(ch['risk_definition'])}</b>, over a grid of {ch['grid_m_s'][2]} values of |p| from "
        f"{fmt_num(ch['grid_m_s'][0])} to {fmt_num(ch['grid_m_s'][1])} m/s, exact for each grid value and the drawn "
        f"samples ({t3['samples']}). Shown: every few grid values, the configured and the minimising p (highlighted); "
        f"the whole grid is in <code>summary.json</code>.</p>")
    stride = max(1, math.ceil(len(t3["rows"]) / TABLE3_SHOWN_ROWS))
    pick = set(range(0, len(t3["rows"]), stride)) | {t3["best_index"], len(t3["rows"]) - 1}
    conf_p = ch["configured"]["p_m_s"]
    near = min(range(len(t3["rows"])), key=lambda j: abs(t3["rows"][j]["p_m_s"] - conf_p))
    pick.add(near)
    rows, classes = [], {}
    for j in sorted(pick):
        r = t3["rows"][j]
        tag = []
        if j == t3["best_index"]:
            tag.append("minimum")
        if abs(r["p_m_s"] - conf_p) <= 1e-12 * max(1.0, conf_p):
            tag.append("configured")
        if tag:
            classes[len(rows)] = "highlight"
        rk = dict(r["risk"], samples=t3["samples"])
        rows.append([fmt_num(r["p_m_s"]), f"{r['approach']['count']}", _pct_ci(r["approach"]),
                     f"{r['evaporation']['count']}", _pct_ci(r["evaporation"]), _pct_ci(rk), ", ".join(tag)])
    add(_table(["|p| [m/s]", "approach count", "P(approach)", "evaporation count", "P(evaporation)", "risk", ""],
               rows, num_cols=(0, 1, 2, 3, 4, 5), row_classes=classes))
    add(_figure_html("table3_risk", s, images))
    best, conf = ch["best"], ch["configured"]
    why = [f"The configured |p| = {fmt_num(conf['p_m_s'])} m/s (mission <code>[montecarlo] p_m_s</code>) gives a risk of "
           f"{_pct_ci(dict(conf['risk'], samples=n_nom))} in the configured run; the sweep's minimum is "
           f"{_pct_ci(dict(best['risk'], samples=t3['samples']))} at |p| = {fmt_num(best['p_m_s'])} m/s."]
    if abs(conf["p_m_s"] - best["p_m_s"]) <= 1e-12:
        why.append("The configured p is the minimising p of the grid.")
    elif ch["intervals_overlap"]:
        why.append("Their 95 % intervals overlap: with this many samples the two values of p are not distinguishable, "
                   "and the configured p is kept.")
    else:
        why.append("Their 95 % intervals do not overlap: the minimising p is better with this many samples; consider "
                   "setting <code>p_m_s</code> to it.")
    why.append(f"Eq. (22) bounds |p| below by the 3-sigma value {fmt_num(ch['p_3sigma_m_s'])} m/s (no approach even at "
               f"3-sigma under-performance, without drag) and above by {fmt_num(ch['p_range_m_s'][1])} m/s "
               f"(some drift reduction is kept); with drag pushing the released satellite away, a smaller p trades a "
               f"small approach probability for a lower evaporation probability.")
    if not ch["configured_within_eq22"]:
        why.append("<b>The configured p is above the upper bound of Eq. (22).</b>")
    add("<div class=\"box\"><b>Chosen p.</b> " + " ".join(why) + "</div>")

    # Differences
    add("<h2 id=\"differences\">8. Known differences from the paper</h2>")
    kd = s["known_differences"]
    vis = kd["visibility_fraction"]
    add("<ul>"
        f"<li><b>Visibility fraction (Figure 7).</b> The paper reports, for BIROS/AVANTI, the visibility limits violated in "
        f"{fmt_pct(vis['paper'], 10000)} of the cases. This model gives {vis['model']['count']} of {vis['model']['samples']}, "
        f"{_pct_ci(vis['model'])} (limits a de &gt; {fmt_num(vis['ade_max_m'], 1)} m or a di &gt; "
        f"{fmt_num(vis['adi_max_m'], 1)} m at E2): the radial components of the two impulses, with independent "
        f"errors of sigma_f1 and sigma_f2, spread a de (standard deviation {fmt_num(vis['ade_e2_std_m'], 1)} m here), "
        f"which gives a larger fraction. The model is kept as the SPEC fixes it.</li>"
        "<li><b>Table 3's published values</b> did not survive in the manuscript text; only its conclusion does. "
        "Section 7 gives what the model computes, with intervals.</li>"
        f"<li><b>Minimising p.</b> The paper finds the minimum of the combined risk near p = "
        f"{fmt_num(kd['table3_best_p_m_s']['paper'])} m/s for BIROS/AVANTI; this run's grid minimum is at |p| = "
        f"{fmt_num(kd['table3_best_p_m_s']['model'])} m/s. Near its minimum the risk rests on few counts: every |p| "
        f"from {fmt_num(ch['indistinguishable_p_m_s'][0])} to {fmt_num(ch['indistinguishable_p_m_s'][1])} m/s has a "
        f"risk interval that overlaps the minimum's, so the minimum is located only to within that range with "
        f"{t3['samples']} samples.</li></ul>")
    if s["paper_case"]:
        add("<h3>The paper's statements against this run</h3>")
        rows = []
        for r in s["paper_comparison"]:
            if r["unit"] == "probability":
                model = f"{r['count']} of {r['samples']}<br>{_pct_ci({'estimate': r['model'], 'ci95': r['ci95'], 'samples': r['samples']})}"
                paper = fmt_pct(r["paper"], 10000)
            else:
                model = f"{fmt_num(r['model'], 4 if r['unit'] == 'm/s' else 1)} {_e(r['unit'])}<br><span class=\"meta\">{_e(r['model_is'])}</span>"
                paper = f"{fmt_num(r['paper'])} {_e(r['unit'])}"
            badge = {"yes": "pass", "no": "fail"}.get(r["agrees"])
            verdict = f'<span class="badge {badge}">{_e(r["agrees"])}</span>' if badge else _e(r["agrees"])
            rows.append([_e(r["where"]), _e(r["statement"]), paper, model, verdict])
        add(_table(["where", "paper's statement", "paper", "this run", "agrees"], rows, num_cols=(2, 3)))
        tol = kd["agreement_tolerances"]
        add(f"<p class=\"meta\">Agreement: &ldquo;no sample&rdquo; if this run's interval reaches below "
            f"{fmt_pct(tol['paper_zero_upper'], tol['paper_samples'])} (0 of the paper's {tol['paper_samples']} samples "
            f"bounds the probability below 3 / {tol['paper_samples']}), "
            f"&ldquo;about&rdquo; within {fmt_num(100 * tol['about_fraction'], 0)} % of the "
            f"paper's value (interval overlap), &ldquo;or more&rdquo; within {fmt_num(100 * tol['at_least_fraction'], 0)} %, "
            f"&ldquo;near&rdquo; within {fmt_num(tol['near_p_m_s'])} m/s; with few samples the rare-event statements are "
            f"weak tests.</p>")
    else:
        add("<p>This mission is not the paper's BIROS/AVANTI case, so the paper's numbers are not comparable with "
            "this run; the differences of the model above apply all the same.</p>")
    add(f"<footer>safesep {_e(s['safesep_version'])}, report format {s['report_format']}. Self-contained page: figures "
        f"are embedded; the PNG and SVG files are in <code>figures/</code>.</footer>")
    return ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>Separation report: {_e(m['name'])}</title><style>{CSS}</style></head><body><main>"
            + "\n".join(parts) + "</main></body></html>\n")


# ---------------------------------------------------------------------------------------------
# Files


class MissingExtraError(InputError):
    """An option that needs an optional dependency that is not installed (one-line message)."""

    def __init__(self, option, package, extra):
        Exception.__init__(self, f"{option} needs {package}, which is not installed: "
                                 f"pip install 'safesep[{extra}]'")
        self.field, self.value, self.unit, self.allowed = option, None, "-", f"the '{extra}' extra installed"


def require_parquet():
    """Raise :class:`MissingExtraError` unless pyarrow (the ``parquet`` extra) is importable."""
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise MissingExtraError("--parquet", "pyarrow", "parquet") from None


def write_samples_parquet(bundle, path, rows_per_group=1 << 20):
    """Every sample's outcomes of the configured run as Parquet at ``path``: a rerun of the
    same samples (same seed, p and design) writes a structured .npy next to it, which is
    converted in row groups of ``rows_per_group`` and deleted. Columns: ``sample`` (index)
    and :data:`safesep.montecarlo.SAMPLE_FIELDS` (metres, f1 and f2 [-], delta_b [m^2/kg],
    units in the field metadata). Needs pyarrow (the ``parquet`` extra)."""
    require_parquet()
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .montecarlo import SAMPLE_FIELDS, run_montecarlo

    nom = bundle.runs["nominal"]
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp.npy")
    try:
        run_montecarlo(bundle.mission, samples=nom.samples, seed=nom.seed, p_m_s=nom.p_m_s, design=bundle.design,
                       samples_path=str(tmp))
        arr = np.load(tmp, mmap_mode="r")
        units = {f: ("-" if f in ("f1", "f2") else "m^2/kg" if f == "delta_b" else "m") for f in SAMPLE_FIELDS}
        schema = pa.schema([pa.field("sample", pa.int64())] +
                           [pa.field(f, pa.float64(), metadata={"unit": units[f]}) for f in SAMPLE_FIELDS],
                           metadata={"mission": bundle.mission.name, "seed": str(nom.seed), "p_m_s": repr(nom.p_m_s),
                                     "samples": str(nom.samples)})
        with pq.ParquetWriter(str(path), schema) as writer:
            for a in range(0, arr.shape[0], rows_per_group):
                b = min(arr.shape[0], a + rows_per_group)
                cols = [pa.array(np.arange(a, b, dtype=np.int64))] + [pa.array(np.ascontiguousarray(arr[f][a:b]))
                                                                       for f in SAMPLE_FIELDS]
                writer.write_table(pa.Table.from_arrays(cols, schema=schema))
        del arr
    finally:
        if tmp.exists():
            os.remove(tmp)
    return path


def write_report(bundle, out_dir, parquet=False):
    """Write ``report.html``, ``figures/*.png``, ``figures/*.svg`` and ``summary.json`` (and
    ``samples.parquet`` if ``parquet``) into the existing folder ``out_dir``. Returns the
    summary dict."""
    from .figures import save_figure
    from .jsonout import dumps

    out = Path(out_dir)
    if parquet:  # fail before any drawing if pyarrow is missing
        require_parquet()
    summary = build_summary(bundle)
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    images = {}
    for stem, (fig, caption) in make_figures(bundle, summary).items():
        images[stem] = save_figure(fig, str(fig_dir / stem))
        summary["figures"][stem] = {"title": FIGURES[stem], "caption": caption, "png": f"figures/{stem}.png",
                                    "svg": f"figures/{stem}.svg"}
    if parquet:
        write_samples_parquet(bundle, out / "samples.parquet")
        summary["samples_parquet"] = "samples.parquet"
    (out / "summary.json").write_text(dumps(summary, indent=1) + "\n", encoding="utf-8")
    (out / "report.html").write_text(render_html(summary, images), encoding="utf-8")
    return summary
