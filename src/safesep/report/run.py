"""The separation report: a run of the mission's three Monte Carlo cases and its sweep, then
one folder with ``report.html`` (self-contained: figures embedded, inline CSS, no script, no
network), ``figures/*.png|svg``, ``summary.json`` (every number of the page) and, if asked,
``samples.parquet`` (every sample of the SAME nominal run the report's statistics come from).

Modules: :mod:`safesep.report.summary` (the numbers), :mod:`safesep.report.htmlreport` (the page, Jinja2),
:mod:`safesep.io.samplesparquet` (Parquet), :mod:`safesep.studies.acceptance.evidence` (per-sample statistics). To add a
section, add its data to the summary and its block to ``templates/report.html``.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..io.formats.ccsds import ENABLE_TEXT, ndm_available
from ..io.document import document_control
from ..errors import InputError
from ..io.numfmt import fmt_ci, fmt_num, fmt_pct
from .sections import SECTION_FIGURES
from .solar import SKIPPED_NO_DRAG, SOLAR_FIGURES, solar_section
from .operations import OPERATIONS_FIGURES
from .summary import PAPER, REPORT_FORMAT, _prob, build_summary
from . import figures as F
from ..io.jsonout import dumps
from ..engine.progress import current_times, section
from ..studies.acceptance.evidence import any_event, grid_any_counts, paired_comparison
from ..studies.pipeline import run_all
from ..studies.acceptance.safetycase import run_safety_case
from ..studies.envelopes.envelope import run_envelope
from .envelope import ENVELOPE_FIGURES, apply_envelope, envelope_section
from .failuremodes import apply_failure_modes, passive_safety_horizon
from .figurefiles import FigureFiles
from .htmlreport import render_html as _render

__all__ = ["run_and_write", "write_report", "build_summary", "render_html", "require_parquet",
           "MissingExtraError", "FIGURES", "PAPER", "fmt_num", "fmt_pct", "fmt_ci", "REPORT_FORMAT",
           "PER_SAMPLE_MAX"]

#: Up to this many samples the report keeps every sample's outcomes of the nominal run with
#: their p slopes (a temporary file of 136 bytes per sample, 136 MB at the limit) for the
#: per-sample statistics: the risk's "either event" counts and the paired comparison of two p.
#: Above it they are left out (the report says so) unless ``--parquet`` asks for every sample.
PER_SAMPLE_MAX = 1_000_000

#: Figures of the report: file stem -> title.
FIGURES = {
    "fig3_trajectory": "Figure 3: nominal relative trajectory and camera field of view",
    "fig4_design_check": "Figure 4: aδa against aδλ, 3σ p, no drag",
    "fig5_no_reduction": "Figure 5: aδa against aδλ, p = 0, drag",
    "fig6_nominal": "Figure 6: aδa against aδλ, the mission's p, drag",
    "fig7_ade_adi": "Figure 7: aδe against aδi after the 2nd maneuver",
    "fig8_min_rn": "Figure 8: minimum R–N distance against aδa",
    "fig9_tn_crossing": "Figure 9: nearest T–N crossing against f1",
    "fig10_dispersed": "Figure 10: the dispersed release, trajectories and separation against time",
    "table3_risk": "Table 3: risk against p",
    **SECTION_FIGURES,
}


# Figures

def make_figures(bundle, summary):
    """The report's figures: stem -> (Figure, caption)."""

    m, d, runs = bundle.mission, bundle.design, bundle.runs
    t = summary["table3"]
    con = m.constraints
    out = {}
    cam = m.camera
    out["fig3_trajectory"] = (F.figure_trajectory(d, m), (
        f"The nominal trajectory of the design checks in RTN (carrier at the origin) with k = {d.k}, the mission's "
        f"|p| = {fmt_num(m.montecarlo.p_m_s)} m/s, the nominal drag and no errors: grey before the 2nd maneuver, black "
        f"after it, wide blue over the camera window ({fmt_num(cam.window_start_s)}–{fmt_num(cam.window_end_s)} s after "
        f"burn 2). Thin blue lines: camera half fields of view {fmt_num(con.camera_half_fov_r_deg)}° (R) and "
        f"{fmt_num(con.camera_half_fov_n_deg)}° (N), in the R–N view at the smallest along-track separation, "
        f"{fmt_num(con.adlambda_min_m)} m (Eq. 12); red dashed: the camera's detection range, "
        f"{fmt_num(cam.detection_range_m)} m; the cross: where the trajectory first leaves the camera's view."))
    for stem, run in (("fig4_design_check", "design_check"), ("fig5_no_reduction", "no_reduction"),
                      ("fig6_nominal", "nominal")):
        r = runs[run]
        s = summary["runs"][run]
        out[stem] = (F.figure_ada_adlambda(r, m, title=s["title"]), (
            f"{s['title']}. Residual aδa against the mean along-track separation aδλ at E2 (left) and "
            f"E24 (right); green lines: radar separability ({fmt_num(con.adlambda_min_m)} m) and camera "
            f"detectability ({fmt_num(con.adlambda_max_m)} m); on the E24 panel also evaporation "
            f"({fmt_num(con.evaporation_m)} m) and overtaken (aδλ = 0). {F.sample_caption(r, len(r.subsample.get('ada_e2', [])))}."))
    nom = runs["nominal"]
    shown = len(nom.subsample.get("ada_e2", []))
    out["fig7_ade_adi"] = (F.figure_ade_adi(nom, d, m), (
        f"aδe against aδi at E2, the mission's p. Red: safety limit {fmt_num(con.min_rn_distance_m)} m; blue: "
        f"visibility limits {fmt_num(d.bounds_m['ade'][1], 1)} m (R) and {fmt_num(d.bounds_m['adi'][1], 1)} m (N). "
        f"{F.sample_caption(nom, shown)}."))
    out["fig8_min_rn"] = (F.figure_min_rn(nom, m, summary["ada_near_zero_band_m"]), (
        f"Minimum R–N distance (Eq. 26, valid for aδa = 0) against aδa at E2, the mission's p; shaded: "
        f"|aδa| <= {fmt_num(summary['ada_near_zero_band_m'])} m. {F.sample_caption(nom, shown)}."))
    out["fig9_tn_crossing"] = (F.figure_tn_crossing(nom, d, m), (
        f"Along-track distance at the nearest crossing of the T–N plane between the release and the 2nd "
        f"maneuver against the deployer factor f1 (with attitude errors and drag); markers: the design's values "
        f"at f1 = 1 and at {fmt_num(m.errors.p_sigma_level)} σ. {F.sample_caption(nom, shown, method='points')}."))
    out["fig10_dispersed"] = (F.figure_dispersed(nom, d, m), (
        f"Not in the paper. Left: relative trajectories in the R–T plane of the nominal release and of a deployer "
        f"{fmt_num(m.errors.p_sigma_level)}σ below its impulse (no attitude errors, nominal drag), from the release to "
        f"one revolution after the 2nd maneuver, and of the run's worst samples after E2 (nearest to an approach, "
        f"smallest minimum R–N distance, smallest aδλ at E24, each with its own ΔB). Right: their separation |r| "
        f"against time from the release to E24, with the minimum 3-D distance ({fmt_num(con.min_distance_3d_m)} m, the "
        f"limit of this quantity; the R–N separation after burn 2 has its own, {fmt_num(con.min_rn_distance_m)} m) "
        f"and the evaporation distance ({fmt_num(con.evaporation_m)} m). Linear relative motion, Eqs. (2), (3), "
        f"(24)–(25)."))
    out["table3_risk"] = (F.figure_risk(t, m.montecarlo.p_m_s, d.p_3sigma_m_s, con.configuration, m.acceptance), (
        f"P(approach), P(evaporation) and the risk {t['risk_text']} against |p| over "
        f"{len(t['rows'])} grid values, {t['samples']} samples, with 95 % Wilson intervals (none for the risk, a sum); "
        f"the mission's "
        f"|p| = {fmt_num(m.montecarlo.p_m_s)} m/s and the minimum at |p| = {fmt_num(t['best_p_m_s'])} m/s."))
    return out



def render_html(summary, images):
    """The report page (see :func:`safesep.report.htmlreport.render_html`)."""

    return _render(summary, images)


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


def _evidence(bundle, rows):
    """Per-sample evidence of the nominal run (:mod:`safesep.studies.acceptance.evidence`) from its rows."""

    th, nom, sweep = bundle.study.model.thresholds(), bundle.nominal, bundle.sweep
    out = {"any_event": _prob(any_event(rows, th, nom))}
    if sweep.best_p_m_s != nom.p_m_s:
        out["paired"] = paired_comparison(rows, nom, sweep.best_p_m_s, th)
    counts = grid_any_counts(rows, nom, th, sweep.grid_m_s, sweep.counts)
    if counts is not None:
        out["grid_any_counts"] = [int(c) for c in counts["any"]]
    return out


def run_and_write(study, out_dir, *, workers=None, scheduler=None, parquet=False, progress=False, say=None,
                  context=None, section_counts=None, model="nonlinear", truth_samples=None, operations=None):
    """Run the three cases and the sweep of ``study`` (:class:`safesep.studies.study.Study`;
    :func:`safesep.studies.pipeline.run_all`), each once, the safety case of the nominal run's first
    ``truth_samples`` samples (default all) on ``model`` ("nonlinear": the truth model
    decides; "linear": the fast path), and write the report into the existing folder
    ``out_dir``. The per-sample evidence (the paired comparison with the sweep's best p and the
    any-event counts over the grid) comes from the nominal run's own rows and p slopes.
    ``context`` (:class:`safesep.io.document.RunContext`): the command line and the mission file,
    for the document control; ``section_counts``: samples of the added sections
    (:func:`safesep.report.sections.section_samples`); ``say(text)`` is told each step;
    ``operations``: the mission's operations plan (:mod:`safesep.operations.plan`, the one its CCSDS
    files hold) for the Operations section. Returns the summary dict."""

    say = say or (lambda text: None)
    out = Path(out_dir)
    keep = parquet or study.samples <= PER_SAMPLE_MAX
    nominal_file = out / ".nominal-samples.npy" if keep else None
    try:
        say("Monte Carlo: the 3σ design check, p = 0, the mission's p and its sweep")
        bundle = run_all(study, workers=workers, scheduler=scheduler, progress=progress,
                         samples_path=None if nominal_file is None else str(nominal_file))
        evidence = None
        if keep:
            from ..studies.acceptance.evidence import load_outcomes

            evidence = _evidence(bundle, load_outcomes(nominal_file))
        if model == "nonlinear":  # the Fidelity section's releases get its fields when the safety case propagates them
            from .sections import section_sizes

            bundle.study.truth.budget_samples = section_sizes(study.samples, section_counts)["fidelity"]
        case = _case(bundle, model, truth_samples, workers, scheduler, say)
        envelope, solar = None, None
        if bundle.mission.drag.enabled:  # issue 30: the solar envelope, each scenario on the same draws
            say("the solar envelope: each scenario on the truth model, |p| scheduled by the forecast")
            envelope = run_envelope(bundle.study, truth_samples=truth_samples, model=model, workers=workers,
                                    scheduler=scheduler, say=say)
            solar = envelope.solar_study() if bundle.mission.solar_scenarios.given else None
        elif bundle.mission.solar_scenarios.given:
            solar = SKIPPED_NO_DRAG
        return write_report(bundle, out, parquet=parquet, evidence=evidence, samples_file=nominal_file,
                            context=context, section_counts=section_counts, say=say, case=case, solar=solar,
                            envelope=envelope, operations=operations)
    finally:
        if nominal_file is not None and nominal_file.exists():
            os.remove(nominal_file)


def _case(bundle, model, truth_samples, workers, scheduler, say):
    """The safety case of the nominal run (:func:`safesep.studies.acceptance.safetycase.run_safety_case`)."""
    nom = bundle.nominal
    n = nom.samples if truth_samples is None else min(int(truth_samples), nom.samples)
    say(f"the safety case, {n} samples on the {model} model{' (truth propagation)' if model == 'nonlinear' else ''}")
    study = bundle.study
    same = nom.seed == study.seed and nom.p_m_s == study.mission.montecarlo.p_m_s  # the study's truth releases
    return run_safety_case(bundle.mission, bundle.design, samples=n, seed=nom.seed, p_m_s=nom.p_m_s, model=model,
                    workers=workers, scheduler=scheduler, linear_model=study.model,
                    engine_probabilities={e: _prob(p) for e, p in nom.probabilities.items()},
                    truth_runs=study.truth if model == "nonlinear" and same else None)


def write_report(bundle, out_dir, parquet=False, evidence=None, samples_file=None, sections=True, context=None,
                 section_counts=None, say=None, case=None, solar=None, envelope=None, operations=None):
    """Write ``report.html``, ``figures/*.png``, ``figures/*.svg`` and ``summary.json`` (and
    ``samples.parquet`` from ``samples_file``, the nominal run's per-sample outcomes, if
    ``parquet``) into the existing folder ``out_dir``, the verdict decided on the safety
    ``case`` (:func:`safesep.studies.acceptance.safetycase.run_safety_case`; None: the linear engine's counts alone); with ``sections`` also the sections of
    :mod:`safesep.report.sections` (Fidelity, safety horizon, rare events, design chart). A ``ccsds/``
    folder already in ``out_dir`` is linked; ``context`` and ``section_counts`` as in
    :func:`run_and_write`; ``say(text)`` is told each step; ``solar``
    (:class:`safesep.studies.envelopes.solar.SolarStudy`) adds the section of the solar scenarios, ``operations``
    (:class:`safesep.operations.plan.OperationsPlan`, or the one-line reason there is none) the
    Operations section. Returns the summary dict."""

    out = Path(out_dir)
    if parquet:  # fail before any drawing if pyarrow is missing
        require_parquet()
        if samples_file is None:
            raise ValueError("parquet needs the nominal run's per-sample outcomes (samples_file)")
    # the figures' second process starts now, its imports done while the sections compute
    with FigureFiles(out / "figures").start() as files:
        return _write_report(bundle, out, files, parquet, evidence, samples_file, sections, context, section_counts,
                             say or (lambda text: None), case, solar, envelope, operations)


def _write_report(bundle, out, files, parquet, evidence, samples_file, sections, context, section_counts, say, case,
                  solar, envelope, operations):
    """:func:`write_report`'s work, the figures written by ``files`` (:class:`FigureFiles`)."""
    summary = build_summary(bundle, evidence, context, case)
    say("the report's figures")
    drawn = make_figures(bundle, summary)
    files.submit({stem: fig for stem, (fig, _) in drawn.items()})  # drawn by the worker while the sections compute
    summary["sections"] = {}
    if case is not None:  # the per-sample safety case (without it the verdict is on the engine's counts alone)
        summary["sections"]["safety_case"] = {"title": "Safety case: every event on the truth and the linear model",
                                              "section_samples": case.get("samples")}
    if sections:
        from .conjunctions import write_cdms
        from .sections import build_sections

        more, extra = build_sections(bundle, counts=section_counts, say=say,
                                     ready=lambda figs: files.submit({stem: fig for stem, (fig, _) in figs.items()}))
        if "horizon" in more:  # the horizon's camera row: the one camera of the verdict's box, computed once
            cam = summary["verdict"]["camera"]
            more["horizon"]["camera"] = {k: cam[k] for k in ("in_view", "cause", "first_out_s", "window_s", "range_m",
                                                             "out_fraction")}
        summary["sections"].update(more)
        drawn.update(extra)
        if "failure_modes" in summary["sections"]:  # issue 23: also at the top level; issue 30: in the verdict
            fm = summary["failure_modes"] = summary["sections"]["failure_modes"]
            apply_failure_modes(summary, fm)
            hz = summary["verdict"]["passive_safety_horizon"] = passive_safety_horizon(
                fm, summary["sections"].get("horizon"))
            if "horizon" in summary["sections"]:
                summary["sections"]["horizon"]["truth_horizon"] = hz
        write_cdms(out, summary["sections"].get("conjunctions"))  # issue 32: one CDM per close approach
    if envelope is not None:  # issue 30: the envelope in the verdict, its section before the solar one
        with section("the envelope's section"):
            apply_envelope(summary, envelope, bundle.mission)
            summary["sections"]["envelope"], extra = envelope_section(envelope, bundle.mission)
        drawn.update(extra)
    if solar is not None:  # issue 26: the risks per solar-activity scenario
        with section("the solar scenarios' section"):
            summary["sections"]["solar"], extra = solar_section(bundle, solar)
        drawn.update(extra)
    if operations is not None:  # issue 33: the timeline and formation keeping
        from .operations import not_planned_section, operations_section

        if isinstance(operations, str):
            summary["sections"]["operations"] = not_planned_section(operations)
        else:
            modes = summary["sections"].get("failure_modes", {}).get("modes")
            if modes is not None and operations.recoveries is None:  # the deadlines from the section above, once
                operations = operations.with_recoveries([(r["mode"], r["recovery"], r["label"]) for r in modes])
            if envelope is not None and bundle.mission.solar_scenarios.given and not operations.scenarios:
                with section("the operations plan per solar scenario, at each one's scheduled |p|"):
                    operations = operations.with_envelope(envelope)  # one answer: the verdict's p per scenario
            with section("the operations section"):
                summary["sections"]["operations"], extra = operations_section(operations)
            drawn.update(extra)
    summary["document"] = document_control(summary, bundle.mission, context)
    ccsds = out / "ccsds"
    if envelope is not None and ccsds.is_dir():  # issue 30: each scenario's commanded burn 2 in the plan
        from ..io.export import write_scenario_burns

        write_scenario_burns([(s.scenario.name, s.case.mission, s.case.design, s.p_m_s, s.density_kg_m3)
                              for s in envelope.scenarios], ccsds, summary["document"].get("mission_sha256", ""))
    if ccsds.is_dir():
        summary["ccsds"] = sorted(f"ccsds/{p.name}" for p in ccsds.iterdir() if p.is_file())
    elif not ndm_available():
        summary["ccsds_skipped"] = f"The CCSDS release plan (ccsds/) was skipped: to write it, {ENABLE_TEXT}."
    say("writing report.html, figures/ and summary.json")
    images = files.write({stem: fig for stem, (fig, _) in drawn.items()})
    for stem, (_, caption) in drawn.items():
        summary["figures"][stem] = {"title": {**FIGURES, **SOLAR_FIGURES, **ENVELOPE_FIGURES, **OPERATIONS_FIGURES}[stem],
                                    "caption": caption, "png": f"figures/{stem}.png",
                                    "svg": f"figures/{stem}.svg"}
    if parquet:
        from ..io.samplesparquet import write_samples_parquet

        write_samples_parquet(samples_file, out / "samples.parquet", bundle)
        summary["samples_parquet"] = "samples.parquet"
    page = render_html(summary, images)
    times = current_times()  # the command's time per step (issue 31), to the writing of the two files
    if times is not None:
        summary["timing"] = times.to_dict()
    (out / "summary.json").write_text(dumps(summary, indent=1) + "\n", encoding="utf-8")
    (out / "report.html").write_text(page, encoding="utf-8")
    return summary
