"""The report's sections added by other modules (issues 9, 10, 14, 15): Fidelity, the safety
horizon under J2, the collision probability and rare events, and the design chart. Each
section's numbers go into ``summary["sections"][ID]`` (plain JSON) and its body is
``templates/section_ID.html``; its figures are drawn at the report's one width
(:data:`safesep.report.figurestyle.FIG_WIDTH_IN`) and saved with the report's other figures.

>>> sorted(SECTION_FIGURES)[:2]
['conjunction_pc_scale', 'design_chart']
"""

from __future__ import annotations

import math

from .figurestyle import FIG_WIDTH_IN
from ..engine.beside import Beside
from ..engine.progress import current_times
from ..studies.risk.collision import report_numbers
from ..studies.design.confirm import FRESH_FIRST_SAMPLE, confirm_result
from ..studies.design.designchart import design_chart_data, design_chart_section
from ..studies.design.searchrule import VerdictCounts
from ..dynamics.fastdynamics import fast_dynamics
from ..studies.envelopes.horizon import safety_horizon
from ..studies.design.optimize import optimize_design
from ..studies.risk.rarecheck import check_importance, verdict_text
from ..truth.fidelity import fidelity_summary, run_validation
from .failuremodes import failure_modes_section
from .conjunctions import conjunction_section
from .figures_sections import fidelity_figures, figure_design_chart, figure_min_distance, figure_rn_distance_history

__all__ = ["build_sections", "section_samples", "section_sizes", "SECTION_FIGURES", "SECTION_SAMPLES_MAX"]

#: Figures of the added sections: file stem -> title.
SECTION_FIGURES = {
    "fidelity_nominal": "Fidelity: nominal mean ROE of both models over time",
    "fidelity_scatter_e24": "Fidelity: nonlinear against linear mean ROE at E24",
    "horizon_rn_distance": "Safety horizon: minimum R–N distance over 30 days under J2",
    "rare_min_distance": "Collision probability: minimum 3-D distance, release to E24",
    "design_chart": "Design chart: feasible aimed aδe and aδi, risk contours",
    "failure_modes_separation": "Failure modes: distance between the bodies against time per mode",
    "conjunction_pc_scale": "Conjunctions: Pc of the closest approach against covariance scale",
}

#: Each section's name in progress messages.
SECTION_NAMES = {"fidelity": "Fidelity: numerical propagation", "horizon": "safety horizon under J2",
                 "rare": "collision probability and rare events", "design_chart": "design chart and optimizer",
                 "failure_modes": "failure modes and recovery",
                 "conjunctions": "collision probability of the close approaches (CDMs)"}

#: Samples of each section at most (the demo's time budget): Fidelity propagates every sample
#: numerically, the horizon evaluates 30 days of each, the design chart 24 x 24 designs.
SECTION_SAMPLES_MAX = {"fidelity": 200, "horizon": 10_000, "rare": 100_000, "design_chart": 50_000,
                       "conjunctions": 1000}


def section_samples(n):
    """Samples of each section for a report of ``n`` samples (at most
    :data:`SECTION_SAMPLES_MAX`; the optimizer needs at least 100).

    >>> section_samples(2000)
    {'fidelity': 200, 'horizon': 2000, 'rare': 2000, 'design_chart': 2000, 'conjunctions': 1000, 'failure_modes': None}
    """
    out = {k: min(int(n), v) for k, v in SECTION_SAMPLES_MAX.items()}
    out["design_chart"] = max(100, out["design_chart"])
    out["failure_modes"] = None  # the mission's [failure_modes] samples, or sized by each mode's probability
    return out


def section_sizes(n, counts=None):
    """The samples of each section of a report of ``n`` samples: :func:`section_samples`, with
    ``counts`` (section ID -> samples, None: the default) in place of them.

    >>> section_sizes(2000, {"fidelity": 50, "rare": None})["fidelity"], section_sizes(2000)["rare"]
    (50, 2000)
    """
    return {**section_samples(n), **{k: int(v) for k, v in (counts or {}).items() if v is not None}}


def _at_width(fig):
    """``fig`` scaled to the report's width (same aspect ratio)."""
    w, h = fig.get_size_inches()
    fig.set_size_inches(FIG_WIDTH_IN, h * FIG_WIDTH_IN / w)
    return fig


def _fidelity(study, n):
    # the study's truth releases: the safety case's propagation of the same samples, not a second one
    v = run_validation(study.mission, samples=n, seed=study.seed, workers=1, truth_runs=study.truth)
    d = fidelity_summary(validation=v)
    d["title"] = "Fidelity: the linear model against a numerical propagation"
    figs = {stem: (fig, cap) for stem, (fig, cap) in fidelity_figures(v).items()}
    return d, figs


def _horizon(study, n):
    h = safety_horizon(study.mission, samples=n, seed=study.seed, design=study.design, fast=study.model.fast)
    d = h.to_dict()
    d["title"] = "Safety horizon under J2"  # its camera row: the verdict's camera (report.run adds it)
    cap = (f"Minimum R–N distance (Eq. 26) after the 2nd maneuver under J2 over {d['window_days']:g} days at "
           f"|p| = {h.p_m_s:g} m/s: the nominal release (black; dotted: where it first falls below the limit), the "
           f"median and the 1–99 % band of {h.samples} samples (blue) and the minimum R–N distance "
           f"{h.min_rn_distance_m:g} m (red).")
    return d, {"horizon_rn_distance": (_at_width(figure_rn_distance_history(h)), cap)}


def _rare(study, n):
    nums = report_numbers(study.mission, samples=n, seed=study.seed, rare_samples=n, model=study.model)
    col = nums["collision"]
    # Issue 23: the importance-sampling tail estimate stands only if it passes the validity check.
    col["importance_check"] = check_importance(study.mission, "contact", col["importance"], col["probability"],
                                               study.seed, replica_samples=min(int(n), 10_000), model=study.model)
    col["statement"] = verdict_text(col["importance_check"])
    events = dict(nums["events"])
    if not col["importance_check"].get("valid", True):  # no number the report calls meaningless (issue 35)
        events["contact"] = dict(events["contact"], estimate=None, ci95=[None, None], relative_error=None,
                                 not_reported="fails the importance-sampling validity check (above)")
    d = {"title": "Collision probability and rare events", "collision": col, "events": events, "samples": n}
    cap = (f"Probability that the minimum 3-D distance from the release to E24 is below d, {col['samples']} samples "
           f"(plain Monte Carlo, 95 % Wilson band), with the combined hard-body radius "
           f"{col['radius_m']['combined']:.3f} m and the importance-sampling estimate at it.")
    return d, {"rare_min_distance": (_at_width(figure_min_distance(col)), cap)}


def _own_fields(study, n):
    """The linear physical fields of the study's releases 0..n-1 (the mission's design at its p),
    if its truth runs (the safety case's) have them already; else None."""
    if "truth" not in study.__dict__ or study.truth.propagated() < n:
        return None
    return study.truth.result(n).linear_fields


def _design_chart(study, n):
    mission = study.mission
    # The verdict's events of the search's and the confirmation's designs, counted in a background
    # thread while the search's Python runs; the baseline's on the search's samples are the safety case's.
    with VerdictCounts(mission, fast_dynamics(mission), design=study.design) as vc:
        own, fields = vc.own(), _own_fields(study, n)
        if fields is not None:
            vc.give(own, n, study.seed, 0, fields)
        vc.start(own, n, study.seed, 0)  # (nothing when given)
        vc.start(own, n, study.seed, FRESH_FIRST_SAMPLE)
        opt = optimize_design(mission, samples=n, seed=study.seed, verdict_counts=vc)
        if opt.best is not None:
            vc.start(opt.best, n, study.seed, FRESH_FIRST_SAMPLE)
        k = mission.aim.k if mission.aim.k is not None else opt.baseline.k
        chart = design_chart_data(mission, opt, size=24, k=k, p_m_s=mission.montecarlo.p_m_s, fixed_p=True)
        # Fresh draws at the section's sample count; the truth model on as many releases as Fidelity.
        opt.confirmation = confirm_result(mission, opt, samples=n, nonlinear_samples=SECTION_SAMPLES_MAX["fidelity"],
                                          study=study, verdict_counts=vc)
    d = design_chart_section(opt, figure_name="figures/design_chart.png")
    d["title"] = "Design chart and optimizer margins"
    units = {}
    for c in (opt.baseline.checks + (opt.best.checks if opt.best else [])):
        units[c.identifier] = c.unit
    for r in d["rows"]:
        r["margins"] = {k: {"margin": v, "unit": units.get(k, "-")} for k, v in r["margins"].items()}
        r["risk"] = None if r["risk"] is None or not math.isfinite(r["risk"]) else r["risk"]
    d["chart_size"] = 24
    # The margin the optimizer found: of its binding check (margins of other checks are in other units).
    best = opt.best.checks if opt.best else []
    binding = [c for c in best if c.identifier in (opt.best.binding() if opt.best else [])]
    worst = min(binding or best, key=lambda c: c.margin, default=None)
    d["optimized_smallest_margin"] = None if worst is None else {
        "identifier": worst.identifier, "margin": worst.margin, "unit": worst.unit}
    # At the mission's own k and p: its square reads its own risk (the optimum's star, at its own
    # k and p, says so in the legend when those differ).
    cap = (f"Aimed aδe and aδi of the final relative orbit around the mission's design (square), at the mission's "
           f"k = {k} and |p| = {mission.montecarlo.p_m_s:g} m/s: shaded where every check passes, risk contours [%] "
           f"on {opt.samples} common samples (seed {opt.seed}), the limits of Table 1 and Eqs. (11)–(15); star: the "
           f"optimized design (at its own k and p).")
    fig = figure_design_chart(chart)
    return d, {"design_chart": (_at_width(fig), cap)}


def _failure_modes(study, n):
    d, figs = failure_modes_section(study.mission, n, study.seed, design=study.design, model=study.truth_model)
    return d, {stem: (_at_width(fig), cap) for stem, (fig, cap) in figs.items()}


def _conjunctions(study, n):
    """Issue 32: the conjunction-grade Pc of the nominal plan's close approaches, and their CDMs."""
    return conjunction_section(study, min(int(n), study.mission.conjunction.mc_samples), nm=study.truth_model)


#: The sections computed in order, and those of them computed beside the others in a second
#: process (:class:`safesep.engine.beside.Beside`): numpy on one core, while the design chart's
#: Python and the failure modes leave the second core half idle.
SECTION_ORDER = ("fidelity", "horizon", "rare", "design_chart", "failure_modes", "conjunctions")
SECTIONS_BESIDE = ("horizon", "rare", "conjunctions")
#: The order the parent takes the sections in when some are computed beside: each of those where it
#: is done by then (its figures then go to the figure worker while the next section computes).
ORDER_BESIDE = ("fidelity", "design_chart", "horizon", "rare", "failure_modes", "conjunctions")
_SECTION_FUNCTIONS = {"fidelity": _fidelity, "horizon": _horizon, "rare": _rare, "design_chart": _design_chart,
                      "failure_modes": _failure_modes, "conjunctions": _conjunctions}


def build_sections(bundle, counts=None, say=None, ready=None, beside=None):
    """The added sections of the report of ``bundle`` (:class:`safesep.studies.pipeline.RunBundle`;
    its study's design and model, never designed again): (``{ID: data}``,
    ``{stem: (Figure, caption)}``). ``counts`` (section ID -> samples) replaces the default
    sizes of :func:`section_samples`; ``say(text)`` is told each section as it starts;
    ``ready(figures)`` is given each section's figures (final) as it ends (the figure worker draws
    them while the next sections compute). The sample count and seed of each are in its data.
    :data:`SECTIONS_BESIDE` are computed in a second process while the others compute
    (``beside=False``, or one core: each in its turn), the same numbers; the figures are given to
    ``ready`` in :data:`ORDER_BESIDE`, their times are in the current
    :class:`safesep.engine.progress.SectionTimes` as sections computed beside."""
    study = bundle.study
    sizes = section_sizes(study.samples, counts)
    tasks = {key: (lambda fn=_SECTION_FUNCTIONS[key], n=sizes[key]: fn(study, n)) for key in SECTIONS_BESIDE}
    done = {}

    def label(key):
        return f"{SECTION_NAMES[key]} ({sizes[key] if sizes[key] is not None else 'the mission’s'} samples)"

    with Beside(tasks, enabled=beside) as side:
        order = ORDER_BESIDE if side.beside else SECTION_ORDER
        for key in order:
            if key in SECTIONS_BESIDE:
                if say is not None:
                    say(f"waiting for {label(key)}, computed beside" if side.beside else label(key))
                d, figs = side.result(key)
                times = current_times()
                if times is not None and side.beside:
                    times.add(label(key), **side.timing(key))
            else:
                if say is not None:
                    say(label(key))
                d, figs = _SECTION_FUNCTIONS[key](study, sizes[key])
            d["section_samples"] = sizes[key] if sizes[key] is not None else d.get("samples_per_case")
            d["seed"] = int(study.seed)
            d["report_samples"] = int(study.samples)
            done[key] = (d, figs)
            if ready is not None:
                ready(figs)
    sections, figures = {}, {}
    for key in SECTION_ORDER:
        sections[key] = done[key][0]
        figures.update(done[key][1])
    return sections, figures
