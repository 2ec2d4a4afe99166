"""The safesep command line: a thin dispatcher over :mod:`safesep.api`.

Every command takes an optional MISSION file (TOML; the built-in BIROS/AVANTI mission when
omitted). Bad input gives one line on stderr and exit status 2. The text each command prints
is in :mod:`safesep.textout`.

Start-up is kept light: this module imports only the standard library and
:mod:`safesep.errors` at the top (the package itself brings :mod:`safesep.api`: numpy and
pydantic, nothing heavier), and each subcommand's machinery (numba, matplotlib, scipy.stats,
Jinja2, the Monte Carlo engine) is imported only when that subcommand runs. To add a
command:

1. its handler ``f(args) -> exit status`` in the module that owns the machinery (or a
   ``cmd_NAME`` here), importing anything heavy inside the function or in its own module;
2. an entry ``"NAME": "module:function"`` in :data:`HANDLERS` (resolved with importlib only
   when NAME runs);
3. its parser in :func:`build_parser` (argparse puts the subcommand's name in
   ``args.command``, the key of :data:`HANDLERS`) and its examples in :data:`EXAMPLES`.

``tests/test_cli_startup.py`` checks that ``design``, ``schema``, ``--help`` and
``--version`` import none of numba, matplotlib, scipy.stats and the Monte Carlo modules.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import SafesepError, InputError, InfeasibleDesignError

__all__ = ["main", "HANDLERS"]

#: Subcommand -> "module:function" of its handler ``f(args) -> exit status``, imported only
#: when that subcommand runs.
HANDLERS = {
    "design": "safesep.cli:cmd_design",
    "montecarlo": "safesep.cli:cmd_montecarlo",
    "sweep": "safesep.cli:cmd_sweep",
    "run": "safesep.cli:cmd_run",
    "schema": "safesep.cli:cmd_schema",
}


def resolve_handler(command):
    """The handler function of ``command`` from :data:`HANDLERS` (imports its module)."""
    module, _, name = HANDLERS[command].partition(":")
    return getattr(importlib.import_module(module), name)


EXAMPLES = {
    "design": "examples:\n  safesep design\n  safesep design examples/cubesat_sso.toml --json",
    "montecarlo": "examples:\n  safesep montecarlo --samples 100000 --seed 2015 --p 0.055\n"
                  "  safesep montecarlo examples/cubesat_sso.toml --samples 1000000 --workers 2 --json\n"
                  "  safesep montecarlo --samples 100000000 --checkpoint ckpt/   # resumable\n"
                  "  safesep montecarlo --scheduler tcp://127.0.0.1:8786       # on a Dask cluster",
    "sweep": "examples:\n  safesep sweep --p-grid 0:0.12:121\n  safesep sweep examples/cubesat_sso.toml --json",
    "run": "examples:\n  safesep run                       # default mission into ./safesep-report\n"
           "  safesep run examples/cubesat_sso.toml -o cubesat-report --samples 200000",
    "schema": "examples:\n  safesep schema > mission.schema.json",
}


def _mission_parent():
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("mission", nargs="?", default=None, metavar="MISSION",
                   help="mission file (TOML); the built-in BIROS/AVANTI mission when omitted")
    return p


def _json_parent():
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--json", action="store_true", help="write one JSON object to stdout")
    return p


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2
        self.exit(2, f"safesep: error: {message}\n")


def build_parser():
    parser = _Parser(prog="safesep", description="Safe satellite release design and verification "
                     "in relative orbital elements (Wermuth, Gaias, D'Amico 2015).",
                     epilog="examples:\n  safesep run                      # the whole job on the built-in mission\n"
                            "  safesep design my_mission.toml\n  safesep montecarlo --samples 1000000 --json\n"
                            "  safesep <command> --help         # each command's options and examples\n"
                            "MISSION files are TOML; 'safesep schema' prints their JSON Schema.",
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    from . import __version__
    parser.add_argument("--version", action="version", version=f"safesep {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)  # HANDLERS[command] runs
    d = sub.add_parser("design", parents=[_mission_parent(), _json_parent()],
                       help="the separation design: bounds, impulses, k, p range, checks",
                       epilog=EXAMPLES["design"], formatter_class=argparse.RawDescriptionHelpFormatter)

    def executor_option(p):
        p.add_argument("--executor", choices=("threads", "processes"), default="threads",
                       help="what the local workers are (default: threads, which share the loaded kernel)")

    def runner_options(p, samples_default_text):
        p.add_argument("--samples", type=int, default=None, metavar="N",
                       help=f"number of samples (default: {samples_default_text})")
        p.add_argument("--seed", type=int, default=None, metavar="S", help="random seed (default: the mission's)")
        p.add_argument("--workers", type=int, default=None, metavar="W",
                       help="local workers (default: one per core, at most one per chunk)")
        p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address (needs the 'distributed' extra)")

    m = sub.add_parser("montecarlo", parents=[_mission_parent(), _json_parent()],
                       help="Monte Carlo dispersion run at one p: probabilities with 95 %% intervals",
                       epilog=EXAMPLES["montecarlo"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(m, "the mission's")
    executor_option(m)
    m.add_argument("--p", type=float, default=None, metavar="P", help="drift reduction |p| [m/s] (default: the mission's)")
    m.add_argument("--no-drag", action="store_true", help="switch differential drag off (as in the paper's Figure 4)")
    m.add_argument("--chunk-size", type=int, default=None, metavar="C", help="samples per chunk (default: the mission's)")
    m.add_argument("--checkpoint", default=None, metavar="DIR", help="keep finished chunks in DIR; a rerun resumes")
    m.add_argument("--samples-out", default=None, metavar="FILE.npy",
                   help="write every sample's outcomes to FILE.npy (structured array)")

    s = sub.add_parser("sweep", parents=[_mission_parent(), _json_parent()],
                       help="exact risk curves over a grid of p (Table 3) and the p minimising the risk",
                       epilog=EXAMPLES["sweep"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(s, "the mission's")
    executor_option(s)
    s.add_argument("--p-grid", default=None, metavar="START:STOP:COUNT", help="grid of |p| [m/s] (default: the mission's)")
    s.add_argument("--no-drag", action="store_true", help="switch differential drag off")

    r = sub.add_parser("run", parents=[_mission_parent()],
                       help="design, Monte Carlo, p sweep and the report (HTML + summary.json) in one go",
                       epilog=EXAMPLES["run"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(r, "the mission's")
    r.add_argument("-o", "--output", default="safesep-report", metavar="DIR",
                   help="report folder (default: ./safesep-report); must be new or empty")
    r.add_argument("--force", action="store_true", help="replace a non-empty report folder")
    r.add_argument("--parquet", action="store_true", help="also write every sample's outcomes as samples.parquet")

    sc = sub.add_parser("schema", help="print the JSON Schema of mission files", epilog=EXAMPLES["schema"],
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    return parser


def cmd_design(args):
    from .design import design_separation
    from .jsonout import dumps
    from .mission import load_mission
    from .textout import design_text

    mission = load_mission(args.mission)
    d = design_separation(mission)
    if args.json:
        from .verdict import design_checks

        # Every bound of Table 1 and Eq. (22) with its status (PASS, FAIL, WAIVED) and waiver.
        print(dumps({**d.to_dict(), "checks": design_checks(d, mission)}, indent=2))
    else:
        print(design_text(d, mission))
    return 0


#: Command-line options that override a mission field: option -> (section, key). Their limits
#: are the schema's (pydantic bounds), checked before any computation.
OVERRIDES = {"samples": ("montecarlo", "samples"), "seed": ("montecarlo", "seed"), "p": ("montecarlo", "p_m_s"),
             "chunk_size": ("montecarlo", "chunk_size")}


def _check_overrides(args, mission):
    """An :class:`InputError` naming the option when a value breaks its mission field's bounds."""
    from pydantic import ValidationError

    from .mission import bounds_text, field_info, unit_of

    for attr, (section, key) in OVERRIDES.items():
        value = getattr(args, attr, None)
        if value is None:
            continue
        model = type(getattr(mission, section))
        try:
            model.model_validate({**getattr(mission, section).model_dump(), key: value})
        except ValidationError as exc:
            info = field_info((section, key))
            allowed = bounds_text(info) or exc.errors()[0]["msg"].lower()
            raise InputError("--" + attr.replace("_", "-"), value, unit_of((section, key)),
                             f"{allowed} (as {section}.{key})") from None


def _mission_for_run(args):
    from .mission import load_mission

    mission = load_mission(args.mission)
    _check_overrides(args, mission)
    if getattr(args, "no_drag", False):
        mission = mission.replace(drag={"enabled": False})
    return mission


def cmd_montecarlo(args):
    from .jsonout import dumps
    from .montecarlo import run_montecarlo
    from .textout import montecarlo_text

    mission = _mission_for_run(args)
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, p_m_s=args.p,
                            chunk_size=args.chunk_size, workers=args.workers, executor=args.executor,
                            scheduler=args.scheduler,
                            checkpoint_dir=args.checkpoint, samples_path=_new_file(args.samples_out),
                            progress=True)
    if args.json:
        print(dumps(result.to_dict(), indent=2))
    else:
        print(montecarlo_text(result))
    return 0


def _new_file(path):
    """A path for a new output file, checked before any computation: not a file a user made
    (refusing to overwrite it), then the engine's one check of new files
    (:func:`safesep.samplesout.check_new_file`: a name, in an existing folder we may write)."""
    if path is None:
        return None
    import os

    from .samplesout import check_new_file

    if path and os.path.isfile(path):
        raise InputError("--samples-out", path, "-", "a file that does not exist yet (refusing to overwrite)")
    check_new_file("--samples-out", path)
    return path


def cmd_sweep(args):
    from .jsonout import dumps
    from .montecarlo import parse_p_grid, run_montecarlo
    from .sweep import mission_p_grid
    from .textout import sweep_text

    mission = _mission_for_run(args)
    grid = parse_p_grid(args.p_grid) if args.p_grid is not None else mission_p_grid(mission)
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, workers=args.workers,
                            executor=args.executor, scheduler=args.scheduler, p_grid=grid, progress=True)
    if args.json:
        print(dumps({"mission": result.mission_name, "samples": result.samples, "seed": result.seed,
                     **result.sweep.to_dict()}, indent=2))
        return 0
    print(sweep_text(result))
    return 0


def cmd_schema(args):
    from .jsonout import dumps
    from .mission import Mission

    print(dumps(Mission.model_json_schema(), indent=2))
    return 0


def _say(text):
    """A progress note on a terminal; silence off one (pipes, files, tests)."""
    if sys.stderr.isatty():
        print(f"safesep: {text}", file=sys.stderr, flush=True)


def cmd_run(args):
    from . import report
    from .design import design_separation
    from .mission import load_mission
    from .outdir import ReportFolder

    mission = load_mission(args.mission)
    _check_overrides(args, mission)
    if args.parquet:
        report.require_parquet()
    design_separation(mission)  # an infeasible design fails before any folder is made
    folder = ReportFolder(args.output, force=args.force)  # the path is checked here, before computing
    with folder:
        _say(f"running the design check, the p = 0 case and the mission's p with its sweep "
             f"({args.samples or mission.montecarlo.samples} samples each) ...")
        report.run_and_write(mission, folder.partial, samples=args.samples, seed=args.seed, workers=args.workers,
                             scheduler=args.scheduler, parquet=args.parquet, progress=True, say=_say)
        folder.commit()
    if folder.replaced:
        print(f"safesep: replaced the previous contents of {folder.out} (--force)", file=sys.stderr)
    out = folder.out
    print(f"report written to {out / 'report.html'} (numbers in {out / 'summary.json'})")
    return 0


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return resolve_handler(args.command)(args)
    except (InputError, SafesepError) as exc:
        where = getattr(args, "mission", None)
        prefix = f"{where}: " if isinstance(exc, InfeasibleDesignError) and where else ""
        print(f"safesep: error: {prefix}{exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a pager or head that closed early
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print("safesep: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
