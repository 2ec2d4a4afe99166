"""The handlers of the command line's subcommands (:mod:`safesep.cli` parses and dispatches):
each ``cmd_NAME(args) -> exit status`` sees the mission of :func:`safesep.io.invocation.command_mission`
and imports its machinery (numba, matplotlib, the Monte Carlo engine) only when it runs.
"""

from __future__ import annotations

import sys

from .errors import InputError

__all__ = ["cmd_design", "cmd_montecarlo", "cmd_sweep", "cmd_run", "cmd_schema", "cmd_validate", "cmd_export",
           "cmd_optimize", "cmd_trade", "cmd_windows", "cmd_campaign", "cmd_conjunction", "cmd_plan", "cmd_contingency",
           "REPORT_STEPS"]


def _mission(args):
    """The mission the command sees (:func:`safesep.io.invocation.command_mission`); its notes are
    kept in ``args`` for :func:`main` to print once the command has succeeded."""
    from .io.invocation import command_mission

    mission, notes = command_mission(args)
    args.notes = notes
    return mission


def cmd_optimize(args):
    from .io.jsonout import dumps
    from .studies.design.confirm import check_confirm_options, confirmation_text, optimize_and_confirm
    from .io.text.optimizetext import optimize_text

    mission = _mission(args)
    nl = check_confirm_options(mission, args.confirm_samples, args.nonlinear_samples)
    r = optimize_and_confirm(mission, samples=args.samples, seed=args.seed, objective=args.objective,
                             candidates=args.candidates, robust=args.robust,
                             confirm_samples=args.confirm_samples, nonlinear_samples=nl)
    print(dumps(r.to_dict(), indent=2) if args.json else optimize_text(r) + "\n\n" + confirmation_text(r.confirmation))
    return 0


def cmd_trade(args):
    from .io.jsonout import dumps
    from .io.text.textout_studies import trade_text
    from .studies.design.trade import run_trade

    figure = _figure_file(args.figure)
    t = run_trade(_mission(args), args.vary, samples=args.samples, seed=args.seed,
                  objective=args.objective, candidates=args.candidates)
    if figure is not None:
        from .report.figures_sections import figure_trade

        figure_trade(t).savefig(figure, dpi=130, metadata={"Software": None})
    print(dumps(t.to_dict(), indent=2) if args.json else trade_text(t))
    return 0


def _figure_file(path):
    """``--figure``: a new file whose suffix matplotlib can write, checked before any computation."""
    from .engine.samplesout import new_file_or_none
    from .io.invocation import check_figure_suffix

    if path is not None:
        check_figure_suffix("--figure", path)
    return new_file_or_none(path, "--figure")


def cmd_export(args):
    from .io.formats.ccsds import require_ndm
    from .io.export import mission_sha256, write_ccsds

    require_ndm("safesep export")
    mission = _mission(args)
    paths, plan = write_ccsds(mission, args.output, xml=args.xml, force=args.force,
                              sha256=mission_sha256(args.mission), notes=args.notes)
    print(f"release {plan.release_epoch_utc} UTC, burn 2 {plan.burn2_epoch_utc} UTC, E24 {plan.e24_epoch_utc} UTC")
    print("\n".join(f"written {p}" for p in paths))
    if plan.maneuvers:  # the operations plan (issue 33): its burns in carrier.opm, the OEM to its end
        from .physics.timescales import tai_s_to_utc_iso

        print(f"operations plan: {len(plan.maneuvers)} carrier burns after burn 2 in carrier.opm, the OEM to "
              f"{tai_s_to_utc_iso(plan.release_tai_s + plan.t_last_s)} UTC")
    return 0


def cmd_design(args):
    from .mission.design import design_separation

    mission = _mission(args)
    d = design_separation(mission)
    h = j2d = None
    if args.horizon or args.j2_design:  # the J2 safety horizon (issue 10): numba and the J2 arc, on request
        from .studies.envelopes.horizon import DESIGN_SAMPLES, safety_horizon

        h = safety_horizon(mission, samples=DESIGN_SAMPLES, design=d)
    if args.j2_design:
        from .studies.design.j2design import design_under_j2

        j2d = design_under_j2(mission)
    from .mission.advice import check_advice
    from .studies.acceptance.verdict import checks_with_status

    checks = checks_with_status(d, mission)
    for c in checks:  # what to change, for a failing check (one sentence)
        c["advice"] = check_advice(c["identifier"], mission) if c["status"] == "FAIL" else None
    if args.json:
        from .io.jsonout import dumps

        # Every bound of Table 1 and Eq. (22) with its status (PASS, FAIL, WAIVED) and waiver.
        extra = {"safety_horizon": h.to_dict()} if h is not None else {}
        extra.update({"design_under_j2": j2d.to_dict()} if j2d is not None else {})
        p = mission.montecarlo.p_m_s  # Eq. (19): the burn commanded, with |p| (carrier.opm's MAN_DV)
        from .mission.advice import camera_explanation

        print(dumps({**d.to_dict(), "p_m_s": p, "dv2_commanded_carrier_burn_rtn_m_s": list(d.carrier_burn_rtn_m_s(p)),
                     "checks": checks, "camera": camera_explanation(d, mission), "dynamics": mission.dynamics.fast_model,
                     **extra}, indent=2))
    else:
        from .io.text.textout import design_text

        text = design_text(d, mission) + f"\n\nrelative dynamics of the fast models: {mission.dynamics.fast_model}\n"
        if h is None:
            text += "safety horizon under J2: safesep design --horizon (and the report)"
        else:  # the studies' text imports the studies (numba): only when they ran
            from .io.text.textout_studies import horizon_text, j2_design_text

            text += horizon_text(h) + ("\n" + j2_design_text(j2d) if j2d is not None else "")
        print(text)
    failed = [c["identifier"] for c in checks if c["status"] == "FAIL"]
    if failed:  # exit status 1, like a linter: the output is complete, a check failed
        print(f"safesep: {len(failed)} check(s) FAIL: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def cmd_montecarlo(args):
    from .io.jsonout import dumps
    from .io.text.textout import montecarlo_text
    from .engine.montecarlo import run_montecarlo
    from .engine.samplesout import new_file_or_none

    mission = _mission(args)
    if args.estimator is not None or args.event:  # rare-event estimators (issue 15)
        from .studies.risk.rare import run_estimators
        from .io.text.textout_studies import estimators_text
        res = run_estimators(mission, args.estimator, args.event, samples=args.samples, seed=args.seed, p_m_s=args.p)
        print(dumps(res, indent=2) if args.json else estimators_text(res))
        return 0
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, p_m_s=args.p,
                            chunk_size=args.chunk_size, workers=args.workers, executor=args.executor or "threads",
                            scheduler=args.scheduler,
                            checkpoint_dir=args.checkpoint, samples_path=new_file_or_none(args.samples_out),
                            progress=True)
    if args.json:
        print(dumps(result.to_dict(), indent=2))
    else:
        print(montecarlo_text(result))
    return 0


def cmd_sweep(args):
    from .io.jsonout import dumps
    from .io.text.textout import sweep_text
    from .engine.montecarlo import parse_p_grid, run_montecarlo
    from .engine.sweep import mission_p_grid

    mission = _mission(args)
    grid = parse_p_grid(args.p_grid) if args.p_grid is not None else mission_p_grid(mission)
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, workers=args.workers,
                            executor=args.executor or "threads", scheduler=args.scheduler, p_grid=grid, progress=True)
    if args.json:
        print(dumps({"mission": result.mission_name, "samples": result.samples, "seed": result.seed,
                     **result.sweep.to_dict()}, indent=2))
        return 0
    print(sweep_text(result))
    return 0


def cmd_validate(args):
    from .io.jsonout import dumps
    from .io.text.textout_studies import budget_text
    from .truth.fidelity import run_validation

    v = run_validation(_mission(args), samples=args.samples, seed=args.seed, forces=args.forces,
                       workers=1 if args.workers is None else args.workers, scheduler=args.scheduler)
    print(dumps(v.to_dict(), indent=2) if args.json else budget_text(v))
    return 0


def cmd_windows(args):
    from .dynamics.contacts import check_days, ground_contacts
    from .io.jsonout import dumps
    from .io.text.windowstext import windows_dict, windows_text

    days = check_days(args.days)  # before the mission's own contact search, if any
    mission = _mission(args)
    contacts = ground_contacts(mission, days)
    print(dumps(windows_dict(mission, days, contacts), indent=2) if args.json
          else windows_text(mission.carrier.name, mission.epoch, days, contacts))
    return 0


def cmd_conjunction(args):
    """``safesep conjunction CDM``: the CDM's conjunction assessed (issue 32)."""
    from .conjunction.assess import assess_cdm, check_conjunction_options
    from .io.formats.cdm import read_cdm
    from .io.text.conjunctiontext import cdm_summary, conjunction_text
    from .io.jsonout import dumps

    check_conjunction_options(args.samples, args.window_s, args.hbr_m)
    cdm = read_cdm(args.cdm)
    hbr, hbr_source = (args.hbr_m, "option --hbr-m") if args.hbr_m is not None else (cdm.hbr_m, "COMMENT HBR of the CDM")
    if hbr is None:
        raise InputError("--hbr-m", None, "m", f"given: {args.cdm} has no COMMENT HBR line")
    d = assess_cdm(cdm, hbr, window_s=args.window_s, method=args.method, samples=args.samples, seed=args.seed,
                   forces=args.forces).to_dict()
    d = {"cdm": cdm_summary(cdm, args.cdm, hbr_source), **d}
    print(dumps(d, indent=2) if args.json else conjunction_text(d))
    return 0


def cmd_contingency(args):
    """``safesep contingency [MISSION] [--samples N] [--seed S] [--json]``: the failure modes
    (:func:`safesep.report.failuremodes.analyse_failure_modes`), the options checked first."""
    from .io.jsonout import dumps
    from .report.failuremodes import analyse_failure_modes, failure_modes_text

    for name, value, hi in (("--samples", args.samples, 100_000), ("--seed", args.seed, 2 ** 63 - 1)):
        if value is not None and not 0 <= value <= hi:
            raise InputError(name, value, "-", f"a whole number in [0, {hi if hi < 2 ** 62 else '2**63 - 1'}]")
    data, _, _ = analyse_failure_modes(_mission(args), samples=args.samples, seed=args.seed)
    print(dumps(data, indent=2) if args.json else failure_modes_text(data))
    if data["unrecovered"]:  # issue 30: a mode unsafe without a recovery in time
        print(f"safesep: {len(data['unrecovered'])} failure mode(s) unsafe without a recovery in time: "
              f"{'; '.join(data['unrecovered'])}", file=sys.stderr)
        return 1
    return 0


def cmd_plan(args):
    from .io.jsonout import dumps
    from .io.text.plantext import plan_problems, plan_text
    from .operations.plan import check_days, operations_plan

    days = None if args.days is None else check_days(args.days)  # before the mission's own work
    plan = operations_plan(_mission(args), days)
    print(dumps(plan.to_dict(), indent=2) if args.json else plan_text(plan))
    problems = plan_problems(plan.to_dict())
    if problems:  # exit status 1, like a linter: the plan is printed, it fails
        print(f"safesep: the plan fails: {'; '.join(problems)}", file=sys.stderr)
        return 1
    return 0


def _campaign_options(args):
    """The campaign's own options, checked before any computation; its output files (``--oem``,
    ``--report``: new files unless ``--force``, two different ones, the OEM with the ccsds extra)."""
    from .io.outdir import check_distinct_outputs, check_output_file

    if args.nonlinear is not None and not 1 <= args.nonlinear <= 10000:
        raise InputError("--nonlinear", args.nonlinear, "-", "in [1, 10000]")
    outputs = {"--oem": args.oem, "--report": args.report}
    files = {k: check_output_file(k, v, args.force) for k, v in outputs.items()}
    check_distinct_outputs(outputs)
    if files["--oem"] is not None:
        from .io.formats.ccsds import require_ndm

        require_ndm("campaign --oem")  # the optional GPL-3.0 extra: refused now, not after the Monte Carlo
    return files


def _single_release_options(args):
    """A one-satellite campaign is the single-satellite study: the options of its satellite pairs do not apply."""
    for attr, why in (("design", "the single-satellite design is `safesep design`, its search `safesep optimize`"),
                      ("nonlinear", "it has no satellite pair; `safesep validate` checks the single release on the "
                                    "truth model")):
        if getattr(args, attr):
            raise InputError(f"--{attr}", getattr(args, attr), "-", f"left out for a campaign of one satellite on the "
                             f"paper's design ({why})")


def _check_run(mission, args):
    """The Monte Carlo's options (samples, seed, chunk size, workers, executor, scheduler), checked
    before any computation by the rule of every run (:func:`safesep.engine.montecarlo.run_settings`)."""
    from .engine.executors import check_scheduler
    from .engine.montecarlo import run_settings

    run_settings(mission, samples=args.samples, seed=args.seed, chunk_size=args.chunk_size, workers=args.workers,
                 executor=args.executor or "threads")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)


def cmd_campaign(args):
    """``safesep campaign``: the pairwise geometry and Monte Carlo of a release campaign
    (:mod:`safesep.campaign`), its mission made as every command's (:func:`safesep.io.invocation.command_campaign`),
    and optionally its design search, nonlinear pair check, OEM and report page."""
    from .campaign.plan import campaign_of
    from .campaign.summary import campaign_summary, campaign_text, nonlinear_pairs
    from .io.invocation import command_campaign
    from .io.jsonout import dumps
    from .mission.campaignfile import is_single_release

    files = _campaign_options(args)
    mission, (sats, burns, settings), args.notes = command_campaign(args)
    _check_run(mission, args)
    case = None
    if is_single_release(sats, burns):  # the single-satellite study: its design and model, made once
        from .studies.study import Case

        _single_release_options(args)
        case = Case.from_mission(mission)
    elif getattr(args, "rng", None) == "numpy-blocks":
        raise InputError("--rng", args.rng, "-", "counter (a campaign of several satellites draws the counter "
                         "streams only)")
    campaign = campaign_of(mission, sats, burns, settings, design=case and case.design, model=case and case.model,
                           source=args.mission or "mission")
    summary = campaign_summary(campaign, samples=args.samples, seed=args.seed, chunk_size=args.chunk_size,
                               workers=args.workers, scheduler=args.scheduler, executor=args.executor or "threads",
                               progress=True, case=case, screening=not getattr(args, "no_screen", False))
    if args.nonlinear:
        full = "min_rn_distance_m" in summary["pairs"][0]  # every pair's geometry: every satellite pair, else the close ones
        summary["nonlinear"] = nonlinear_pairs(campaign, args.nonlinear, seed=summary["monte_carlo"]["seed"],
                                               pairs=None if full else [p["bodies"] for p in summary["close_pairs"]])
    if args.design:
        from .campaign.design import SEARCH_MAX_SATS, design_campaign
        from .campaign.sequence import design_sequence

        summary["design"] = (design_campaign(campaign) if len(campaign.sats) <= SEARCH_MAX_SATS
                             else design_sequence(campaign)).to_dict()
    if files["--oem"] is not None:
        from .campaign.oem import write_campaign_oem

        summary["oem"] = str(write_campaign_oem(campaign, files["--oem"], force=args.force))
    if files["--report"] is not None:
        from .io.outdir import write_output_file
        from .report.campaign import campaign_report_html

        summary["report"] = str(write_output_file("--report", files["--report"], campaign_report_html(campaign, summary),
                                                  args.force))
    print(dumps(summary, indent=2) if args.json else campaign_text(summary))  # a full disk: cli.main's one line
    return 0


def cmd_schema(args):
    from .campaign.plan import mission_json_schema
    from .io.jsonout import dumps

    print(dumps(mission_json_schema(), indent=2))
    return 0


#: Steps of ``safesep run`` in its progress bar: the CCSDS plan, the Monte Carlo runs, the
#: safety case, the four added sections, the figures and the writing (and the solar scenarios).
REPORT_STEPS = 9


def _section_counts(args):
    """Samples of the report's added sections from --fidelity-samples, --horizon-samples and
    --failure-samples (issue 36: the failure modes default to the mission's, not a cap)."""
    counts = {"fidelity": args.fidelity_samples, "horizon": args.horizon_samples,
              "failure_modes": getattr(args, "failure_samples", None)}
    for key, value in counts.items():
        hi = 100_000 if key == "failure_modes" else 10**7
        if value is not None and not 1 <= value <= hi:
            raise InputError(f"--{key.replace('_modes', '')}-samples", value, "-", f"in [1, {hi}]")
    return counts


def _write_plan(mission, folder, args, steps, design, operations):
    """The CCSDS files of the release plan (issue 11) and of the operations plan (issue 33) into
    ``folder``; skipped, with a note, without the optional GPL-3.0 extra (the report says so too)."""
    from .io.formats.ccsds import ENABLE_TEXT, ndm_available

    if not ndm_available():  # said once the report is written (main prints the notes): never before an error
        args.notes = tuple(args.notes) + (f"the CCSDS release plan (ccsds/) is skipped: to write it, {ENABLE_TEXT}",)
        return
    from .io.export import mission_sha256, write_ccsds

    steps("the CCSDS files of the release plan (ccsds/)")
    write_ccsds(mission, folder, sha256=mission_sha256(args.mission), notes=args.notes, design=design,
                operations=operations if not isinstance(operations, str) else False)


def _operations(mission, steps, nm=None):
    """The mission's operations plan (issue 33), once for the CCSDS files and the report; where the
    mission gives no ``[operations]`` plan, the one line that says what it lacks."""
    from .mission.operations import check_plan_inputs

    try:
        check_plan_inputs(mission)
    except InputError as exc:
        return str(exc)
    from .operations.plan import operations_plan

    steps("the operations plan: the timeline in the contacts and formation keeping (truth model)")
    # per solar scenario the report's envelope flies them, each at its scheduled |p| (write_report:
    # with_envelope; safesep plan shows them at the mission's p); the release's and burn 2's deadlines
    # from the report's own Failure modes section (write_report: with_recoveries)
    return operations_plan(mission, scenarios=False, recoveries=False, nm=nm)


def cmd_run(args):
    from .studies.study import Study
    from .report import run as report
    from .io.outdir import ReportFolder
    from .io.document import run_context_of
    from .engine.progress import SectionTimes, Steps

    times = SectionTimes()  # each step's wall and CPU time, in summary.json's "timing" (issue 31)
    times.start("the mission and its study: design, model, truth model")
    mission = _mission(args)
    if args.truth_samples is not None and args.truth_samples < 1:
        raise InputError("--truth-samples", args.truth_samples, "-", "a whole number of at least 1")
    counts = _section_counts(args)
    if args.parquet:
        report.require_parquet()
    # The study (design, model, grid) is made once, here: an infeasible design fails before any
    # folder is made, and every part of the report takes it.
    samples = mission.montecarlo.samples if args.samples is None else args.samples
    if args.truth_samples is not None and args.truth_samples > samples:  # never capped unseen
        raise InputError("--truth-samples", args.truth_samples, "-", f"at most the report's samples, {samples} "
                         "(--samples or montecarlo.samples): the safety case takes its samples from the report's")
    study = Study.from_mission(mission, samples=args.samples, seed=args.seed)
    folder = ReportFolder(args.output, force=args.force)  # the path is checked here, before computing
    from .studies.envelopes.envelope import envelope_scenarios

    envelope_steps = 1 + len(envelope_scenarios(mission)) if mission.drag.enabled else 0
    steps = Steps(REPORT_STEPS + envelope_steps + mission.operations.planned,
                  desc=f"safesep run ({study.samples} samples)", times=times)
    try:
        with folder, times:
            # the study's truth model (the mission is designed and its truth model built once)
            operations = _operations(mission, steps, study.truth_model if mission.operations.planned else None)
            _write_plan(mission, folder.partial / "ccsds", args, steps, study.design, operations)  # the report links it
            summary = report.run_and_write(study, folder.partial, workers=args.workers, scheduler=args.scheduler,
                                           parquet=args.parquet, progress=True, say=steps,
                                           context=run_context_of(args), section_counts=counts,
                                           model=args.model, truth_samples=args.truth_samples, operations=operations)
            folder.commit()
    finally:
        steps.close()
    if folder.replaced:
        print(f"safesep: replaced the previous contents of {folder.out} (--force)", file=sys.stderr)
    out = folder.out
    print(f"report written to {out / 'report.html'} (numbers in {out / 'summary.json'})")
    # The verdict of the summary (a stand-in of run_and_write in tests may return none).
    status = (summary.get("verdict") or {}).get("status") if isinstance(summary, dict) else None
    if status == "FAIL":  # exit status 1: the report is written, the verdict fails (2 is bad input)
        print("safesep: verdict FAIL (see the report's verdict box)", file=sys.stderr)
        return 1
    return 0
