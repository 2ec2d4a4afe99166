"""The safesep command line: a thin dispatcher over :mod:`safesep.api`.

Every command takes an optional MISSION file (TOML; the built-in BIROS/AVANTI mission when
omitted). Bad input gives one line on stderr and exit status 2; a failing check (``design``) or
verdict (``run``) gives exit status 1 with the output still written, like a linter. The text each command prints
is in :mod:`safesep.io.text.textout`.

Start-up is kept light: this module imports only the standard library,
:mod:`safesep.errors` and :mod:`safesep.io.stdout` at the top (the package itself brings :mod:`safesep.api`: numpy and
pydantic, nothing heavier), and each subcommand's machinery (numba, matplotlib, scipy.stats,
Jinja2, the Monte Carlo engine) is imported only when that subcommand runs; of the parsers,
only the running subcommand's is built (:func:`command_of`). To add a command:

1. its handler ``f(args) -> exit status`` in the module that owns the machinery (or a
   ``cmd_NAME`` in :mod:`safesep.commands`), importing anything heavy inside the function or
   in its own module;
2. an entry ``"NAME": "module:function"`` in :data:`HANDLERS` (resolved with importlib only
   when NAME runs);
3. its parser in :func:`build_parser` (argparse puts the subcommand's name in
   ``args.command``, the key of :data:`HANDLERS`) and its examples in :data:`safesep.cliparsers.EXAMPLES` (the larger parsers are there too).

``tests/test_cli_startup.py`` checks that ``design``, ``schema``, ``--help`` and
``--version`` import none of numba, matplotlib, scipy.stats and the Monte Carlo modules.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from .errors import SafesepError, InputError, InfeasibleDesignError
from .io.stdout import StdoutError, StdoutWatch
from .cliparsers import (EXAMPLES, add_campaign_parsers, add_conjunction_parser, add_optimize_parsers,
                         add_validate_parser, dynamics_parent, executor_option, json_parent, mission_parent,
                         runner_options)

__all__ = ["main", "HANDLERS"]

#: Subcommand -> "module:function" of its handler ``f(args) -> exit status``, imported only
#: when that subcommand runs.
HANDLERS = {
    "design": "safesep.commands:cmd_design",
    "montecarlo": "safesep.commands:cmd_montecarlo",
    "sweep": "safesep.commands:cmd_sweep",
    "run": "safesep.commands:cmd_run",
    "schema": "safesep.commands:cmd_schema",
    "validate": "safesep.commands:cmd_validate",
    "export": "safesep.commands:cmd_export",
    "optimize": "safesep.commands:cmd_optimize",
    "trade": "safesep.commands:cmd_trade",
    "campaign": "safesep.commands:cmd_campaign",
    "contingency": "safesep.commands:cmd_contingency",
    "windows": "safesep.commands:cmd_windows",
    "conjunction": "safesep.commands:cmd_conjunction",
    "plan": "safesep.commands:cmd_plan",
}


def resolve_handler(command):
    """The handler function of ``command`` from :data:`HANDLERS` (imports its module)."""
    module, _, name = HANDLERS[command].partition(":")
    return getattr(importlib.import_module(module), name)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2
        self.exit(2, f"safesep: error: {message}\n")


class _Version(argparse.Action):
    """``--version``: the installed version (:data:`safesep.__version__`), read only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show program's version number and exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from . import __version__

        print(f"safesep {__version__}")
        parser.exit()


class _Unbuilt:
    """Stands for the parser of a subcommand that does not run: takes its options, keeps none."""

    _actions = ()

    def __getattr__(self, name):  # add_argument, set_defaults, ...
        return lambda *args, **kwargs: self


class _OneSubcommand:
    """The subparsers of :func:`build_parser` when only ``command`` runs: the parsers of the
    others are not built (argparse's parsers of every subcommand were a third of what ``safesep
    design`` computes after its imports). Its help and errors are the same."""

    def __init__(self, sub, command):
        self._sub, self._command = sub, command

    def add_parser(self, name, **kwargs):
        return self._sub.add_parser(name, **kwargs) if name == self._command else _Unbuilt()


def command_of(argv):
    """The subcommand ``argv`` runs when its first word names one, else None (``--help``,
    ``--version``, an error: every parser is needed).

    >>> command_of(["design", "--json"]), command_of(["--help"])
    ('design', None)
    """
    return argv[0] if argv and argv[0] in HANDLERS else None


def build_parser(command=None):
    """The parser of every subcommand, or only of ``command`` (:func:`command_of`)."""
    parser = _Parser(prog="safesep", description="Safe satellite release design and verification "
                     "in relative orbital elements (Wermuth, Gaias, D'Amico 2015).",
                     epilog="examples:\n  safesep run                      # the whole job on the built-in mission\n"
                            "  safesep design my_mission.toml\n  safesep montecarlo --samples 1000000 --json\n"
                            "  safesep <command> --help         # each command's options and examples\n"
                            "MISSION files are TOML; 'safesep schema' prints their JSON Schema.",
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    if command is not None:
        sub = _OneSubcommand(sub, command)
    d = sub.add_parser("design", parents=[mission_parent(), json_parent(), dynamics_parent()],
                       help="the separation design: bounds, impulses, k, p range, checks",
                       epilog=EXAMPLES["design"], formatter_class=argparse.RawDescriptionHelpFormatter)
    d.add_argument("--horizon", action="store_true",
                   help="also the safety horizon under J2: time until the minimum R-N distance falls below its "
                        "minimum, nominal and over samples (loads the compiled engine)")
    d.add_argument("--j2-design", action="store_true",
                   help="also search u1 and the e/i phase for the longest safety horizon under J2 (slow)")

    m = sub.add_parser("montecarlo", parents=[mission_parent(), json_parent(), dynamics_parent()],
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
    m.add_argument("--estimator", default=None, metavar="E",
                   help="plain, importance (design-point mean shift) or conditional (exact over f1, f2, dB): "
                        "the estimates with relative_error and effective_samples (one process)")
    m.add_argument("--event", action="append", default=None, metavar="EVENT",
                   help="event to estimate (repeatable; default: every event the estimator handles)")

    s = sub.add_parser("sweep", parents=[mission_parent(), json_parent(), dynamics_parent()],
                       help="exact risk curves over a grid of p (Table 3) and the p minimising the risk",
                       epilog=EXAMPLES["sweep"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(s, "the mission's")
    executor_option(s)
    s.add_argument("--p-grid", default=None, metavar="START:STOP:COUNT", help="grid of |p| [m/s] (default: the mission's)")
    s.add_argument("--no-drag", action="store_true", help="switch differential drag off")

    r = sub.add_parser("run", parents=[mission_parent(), dynamics_parent()],
                       help="design, Monte Carlo, p sweep and the report (HTML + summary.json) in one go",
                       epilog=EXAMPLES["run"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(r, "the mission's")
    r.add_argument("-o", "--output", default="safesep-report", metavar="DIR",
                   help="report folder (default: ./safesep-report); must be new or empty")
    r.add_argument("--force", action="store_true", help="replace a non-empty report folder")
    r.add_argument("--parquet", action="store_true", help="also write every sample's outcomes as samples.parquet")
    r.add_argument("--model", choices=("nonlinear", "linear"), default="nonlinear",
                   help="model the verdict is decided on: 'nonlinear' (default: every sample propagated with the "
                        "truth model) or 'linear' (the fast path; the report says so)")
    r.add_argument("--truth-samples", type=int, default=None, metavar="N",
                   help="samples of the safety case (default: all the report's samples), 1 to the report's count")
    r.add_argument("--fidelity-samples", type=int, default=None, metavar="N",
                   help="samples of the Fidelity section, each propagated numerically (default: the report's, at most 200)")
    r.add_argument("--horizon-samples", type=int, default=None, metavar="N",
                   help="samples of the safety-horizon section, 30 days each (default: the report's, at most 10000)")
    r.add_argument("--failure-samples", type=int, default=None, metavar="N",
                   help="dispersed releases per failure-mode case (default: [failure_modes] samples, or sized by the "
                        "mode's probability)")

    add_validate_parser(sub, runner_options)
    x = sub.add_parser("export", parents=[mission_parent()],
                       help="CCSDS files of the release plan: carrier.opm, deployed.opm, nominal.oem",
                       epilog=EXAMPLES["export"], formatter_class=argparse.RawDescriptionHelpFormatter)
    x.add_argument("-o", "--output", required=True, metavar="DIR", help="folder of the files (made if missing)")
    x.add_argument("--xml", action="store_true", help="also write the XML versions (*.opm.xml, *.oem.xml)")
    x.add_argument("--force", action="store_true", help="replace files of the same names")
    add_optimize_parsers(sub, mission_parent(), json_parent())
    add_campaign_parsers(sub)
    w = sub.add_parser("windows", parents=[mission_parent(), json_parent()],
                       help="ground contacts of the carrier ([[ground_station]]): start, end, max elevation, mean u",
                       epilog=EXAMPLES["windows"], formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("--days", type=float, default=1.0, metavar="D",
                   help="days searched after the mission epoch, in (0, 30] (default: 1)")
    add_conjunction_parser(sub)
    pl = sub.add_parser("plan", parents=[mission_parent(), json_parent()],
                        help="operations plan: the timeline in the contacts and formation keeping's Δv budget",
                        epilog=EXAMPLES["plan"], formatter_class=argparse.RawDescriptionHelpFormatter)
    pl.add_argument("--days", type=float, default=None, metavar="D",
                    help="days of formation keeping once the formation is in the band, in (0, 20] "
                         "(default: the mission's operations.formation_days)")
    sub.add_parser("schema", help="print the JSON Schema of mission files", epilog=EXAMPLES["schema"],
                   formatter_class=argparse.RawDescriptionHelpFormatter)
    return parser


#: The cyclic collector's first threshold while the program runs (Python's default: 700). A
#: command's start-up allocates some 10^6 objects that live to its end (numpy's, pydantic's and the
#: mission schema's classes and functions): at 700 the collector walks them again and again, a
#: thirtieth of ``safesep design`` (benchmarks/bench_speed.py --instructions). Cycles left as garbage
#: are still freed, after this many allocations rather than 700.
PROGRAM_GC_THRESHOLD = 100_000


#: The BLAS libraries' thread counts the program sets unless the environment gives them: one
#: thread each. The program's own threads and processes are its parallelism (a BLAS pool beside
#: them spins on the same cores), and OpenBLAS's threaded reductions change a result's last digits
#: with the number of cores: with one thread the same seed gives the same bits on any machine.
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def main(argv=None):
    if argv is None:  # the program (in tests, main(argv) leaves the collector as it is)
        import gc
        import os

        gc.set_threshold(PROGRAM_GC_THRESHOLD, *gc.get_threshold()[1:])
        for name, value in BLAS_THREADS.items():  # read when numpy loads its BLAS: before any import of it
            os.environ.setdefault(name, value)
    argv_list = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(command_of(argv_list)).parse_args(argv_list)
    args.argv = argv_list  # the document control's command line
    try:
        # Warnings (numpy's among them) are held back: after the result on success, never before an error.
        with warnings.catch_warnings(record=True) as held:
            warnings.simplefilter("default")
            with StdoutWatch():  # a full disk under stdout is this command's error, one line (exit 2)
                code = resolve_handler(args.command)(args)
        for note in getattr(args, "notes", ()):
            print(f"safesep: note: {note}", file=sys.stderr)
        for w in held:
            print(f"safesep: warning: {' '.join(str(w.message).split())} ({w.category.__name__})", file=sys.stderr)
        if argv is None:  # the program ends here: a late Ctrl-C no longer turns a finished command into a kill
            import signal

            signal.signal(signal.SIGINT, signal.SIG_IGN)
        return code
    except (InputError, SafesepError) as exc:
        where = getattr(args, "mission", None)
        prefix = f"{where}: " if isinstance(exc, InfeasibleDesignError) and where else ""
        print(f"safesep: error: {prefix}{' '.join(str(exc).splitlines())}", file=sys.stderr)  # one line
        return 2
    except BrokenPipeError:  # output piped into a pager or head that closed early
        _drop_stdout()
        return 1
    except StdoutError as exc:
        if argv is None:  # the program ends here: what is left in the buffer must not fail the exit again
            _drop_stdout()
        print(f"safesep: error: stdout: {exc.reason}: the output was not written in full", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("safesep: interrupted", file=sys.stderr)
        if argv is None:  # the program ends here
            _exit_unless_stuck(130)
        return 130
    finally:
        if argv is None:  # the program ends here: what is left is frozen, so that Python's exit does not
            # walk it all again with the cyclic collector (a tenth of a short command's time); atexit
            # handlers, finalizers and freeing by reference count run as before.
            import gc

            gc.freeze()


def _drop_stdout():
    """Point stdout at /dev/null, so that the interpreter's last flush of its buffer cannot fail."""
    import os

    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _exit_unless_stuck(code):
    """After Ctrl-C, end the program at once if a thread is left that Python's exit would join.

    Python's normal exit joins every non-daemon thread, such as the manager thread of an
    interrupted process pool, which can wait for ever on a pipe that a terminated worker left
    half-written. Every ``finally`` has run, the workers are gone (terminated, and tied to this
    process by PR_SET_PDEATHSIG) and every output file is written atomically, so nothing is left
    to clean up but the output streams, flushed here. With no such thread, the exit is normal.
    """
    import os
    import threading

    stuck = [t for t in threading.enumerate()
             if t is not threading.main_thread() and not t.daemon and t.is_alive()]
    if not stuck:
        return
    try:  # the finalizers that cannot block (queues' pipes, semaphores); the thread joins are left out
        from multiprocessing import util

        util._run_finalizers(0)
    except Exception:  # pragma: no cover - a private helper of the standard library
        pass
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


if __name__ == "__main__":
    sys.exit(main())
