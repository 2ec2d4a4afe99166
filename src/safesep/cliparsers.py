"""The subcommands' parsers of the command line (:mod:`safesep.cli`): the examples of each
command, the parent parsers shared by them and the parsers of the larger subcommands. Imports
only the standard library (the command line's start-up, :mod:`safesep.cli`).
"""

from __future__ import annotations

import argparse
import functools

__all__ = ["EXAMPLES", "mission_parent", "dynamics_parent", "json_parent", "executor_option", "runner_options",
           "add_campaign_parsers", "add_optimize_parsers", "add_conjunction_parser", "add_validate_parser"]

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
    "export": "examples:\n  safesep export -o plan/                      # carrier.opm, deployed.opm, nominal.oem\n"
              "  safesep export examples/cubesat_sso.toml -o plan/ --xml --force\n"
              "  safesep export -o plan/ --carrier-opm carrier_state.opm",
    "optimize": "examples:\n  safesep optimize --samples 100000 --json\n"
                "  safesep optimize examples/cubesat_sso.toml --objective approach_e2=1,overtaken_e24=10",
    "contingency": "examples:\n  safesep contingency --json\n  safesep contingency examples/cubesat_sso.toml --samples 64",
    "trade": "examples:\n  safesep trade --vary deployer.dv_m_s=0.3:2.0:18\n"
             "  safesep trade --vary deployer.dv_m_s=0.8:1.6:5 --vary constraints.camera_half_fov_r_deg=5:9:5 --json",
    "windows": "examples:\n  safesep windows --days 1\n  safesep windows examples/biros_avanti.toml --days 3 --json",
    "conjunction": "examples:\n  safesep conjunction AlfanoTestCase01.cdm --window-s 21600\n"
                   "  safesep conjunction approach.cdm --hbr-m 1.2 --method mc --samples 20000 --json",
    "plan": "examples:\n  safesep plan --days 3\n  safesep plan examples/biros_avanti.toml --days 5 --json",
    "campaign": "examples:\n  safesep campaign examples/campaigns/otv_4x3u.toml --json\n"
                "  safesep campaign examples/campaigns/rideshare_120.toml --report rideshare.html\n"
                "  safesep campaign examples/campaigns/snet.toml --samples 100000 --oem snet.oem\n"
                "  safesep campaign examples/campaigns/otv_4x3u.toml --design --json",
}


# The parent parsers below are made once and shared by the subparsers that take them, as in
# argparse's own example of ``parents``: a subparser copies a parent's options by reference and
# none of them changes one (tests/test_cli_startup.py compares each subparser alone and within
# the whole parser).


@functools.cache
def mission_parent():
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("mission", nargs="?", default=None, metavar="MISSION",
                   help="mission file (TOML); the built-in BIROS/AVANTI mission when omitted")
    p.add_argument("--carrier-opm", default=None, metavar="FILE",
                   help="CCSDS OPM (KVN or XML) of the carrier's state; replaces the mission's carrier elements "
                        "and epoch (and its carrier_opm key)")
    p.add_argument("--carrier-tle", default=None, metavar="FILE",
                   help="TLE of the carrier (two lines, or three with a title line), propagated with SGP4 to the "
                        "mission epoch; replaces the carrier's elements (and the mission's carrier_tle key)")
    p.add_argument("--carrier-omm", default=None, metavar="FILE",
                   help="CCSDS OMM (KVN or XML) of the carrier's SGP4 elements, propagated to the mission epoch; "
                        "replaces the carrier's elements (and the mission's carrier_omm key)")
    return p


@functools.cache
def dynamics_parent():
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--dynamics", choices=("keplerian", "j2"), default=None,
                   help="gravity of the fast (linear) model: the paper's keplerian Eq. (2) or the j2 STM of Koenig "
                        "et al. 2017; replaces the mission's [dynamics] fast_model (default keplerian). Its drag term "
                        "follows [drag] (and --no-drag where a command has it); the truth model's forces: validate "
                        "--forces")
    return p


@functools.cache
def json_parent():
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--json", action="store_true", help="write one JSON object to stdout")
    return p


def executor_option(p):
    p.add_argument("--executor", choices=("threads", "processes"), default=None,
                   help="what the local workers are (default: threads, which share the loaded kernel)")

def runner_options(p, samples_default_text):
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help=f"number of samples (default: {samples_default_text})")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="random seed (default: the mission's)")
    p.add_argument("--workers", type=int, default=None, metavar="W",
                   help="local workers (default: one per core, at most one per chunk)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (needs the 'distributed' extra)")
    p.add_argument("--rng", choices=("counter", "numpy-blocks"), default=None,
                   help="random streams (default: the mission's, counter; numpy-blocks gives the numbers "
                        "of safesep 0.1 for the same seed)")


def add_campaign_parsers(sub):
    """The ``campaign`` and ``contingency`` subcommands (:func:`safesep.commands.cmd_campaign`, :func:`safesep.commands.cmd_contingency`)."""
    cp = sub.add_parser("campaign", parents=[mission_parent(), json_parent()],
                        help="release campaign ([[deployed]] entries): every pair's geometry and risks",
                        epilog=EXAMPLES["campaign"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(cp, "the mission's")
    executor_option(cp)
    cp.add_argument("--chunk-size", type=int, default=None, metavar="C", help="samples per chunk (default: the mission's)")
    cp.add_argument("--oem", default=None, metavar="FILE.oem", help="also write a CCSDS OEM of every body (a new file)")
    cp.add_argument("--design", action="store_true", help="also design ejection times and directions (up to 12 "
                    "satellites a search on common samples; more: the ladder sequence, naive one beside it)")
    cp.add_argument("--no-screen", action="store_true", help="every pair on every sample (no screening before the "
                    "Monte Carlo: the same numbers, slower)")
    cp.add_argument("--report", default=None, metavar="FILE.html",
                    help="also write the campaign's report page (pairwise matrix, timeline, R-N at the passes; a new file)")
    cp.add_argument("--force", action="store_true", help="replace the --oem and --report files if they exist")
    cp.add_argument("--nonlinear", type=int, default=None, metavar="N",
                    help="also propagate every satellite pair numerically on the first N draws (nonlinear truth)")
    c = sub.add_parser("contingency", parents=[mission_parent(), json_parent()],
                       help="failure modes of the release, recontact at release and the third maneuver (numerical)",
                       epilog=EXAMPLES["contingency"], formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("--samples", type=int, default=None, metavar="N",
                   help="dispersed releases per failure-mode case (default: the mission's failure_modes.samples)")
    c.add_argument("--seed", type=int, default=None, metavar="S", help="random seed (default: the mission's)")


def add_optimize_parsers(sub, mission_parent, json_parent):
    """The ``optimize`` and ``trade`` subcommands (:mod:`safesep.studies.design.optimize`, :mod:`safesep.studies.design.trade`)."""
    for name, help_text in (("optimize", "search the safest aimed orbit, k, p (and u1 if free) on common samples"),
                            ("trade", "feasibility and optimized risk over a grid of one or two mission fields")):
        parents = [mission_parent, json_parent] + ([dynamics_parent()] if name == "optimize" else [])
        p = sub.add_parser(name, parents=parents, help=help_text, epilog=EXAMPLES[name],
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("--samples", type=int, default=None, metavar="N",
                       help="common samples per design (default: the mission's; trade: 20000)")
        p.add_argument("--seed", type=int, default=None, metavar="S", help="random seed (default: the mission's)")
        p.add_argument("--objective", default=None, metavar="EVENT=W[,...]",
                       help="event weights of the risk (default: the mission's [optimize] section)")
        p.add_argument("--candidates", type=int, default=None, metavar="C",
                       help="aimed orbits evaluated per optimization (default: the mission's; trade: 60)")
        if name == "optimize":
            p.add_argument("--confirm-samples", type=int, default=None, metavar="N",
                           help="fresh samples of the confirmation of the best design and the mission's "
                                "(default: the mission's sample count)")
            p.add_argument("--robust", action="store_true",
                           help="minimise the worst risk over each dispersion sigma 1.5x and 2x (9x the cost)")
            p.add_argument("--nonlinear-samples", type=int, default=None, metavar="N",
                           help="fresh releases of each design on the truth (nonlinear) model (default: 1000; 0: none)")
        if name == "trade":
            p.add_argument("--vary", action="append", required=True, metavar="FIELD=START:STOP:COUNT",
                           help="mission field and its grid (once or twice)")
            p.add_argument("--figure", default=None, metavar="FILE.png", help="also save the trade figure")


def add_conjunction_parser(sub):
    """The ``conjunction`` subcommand (issue 32): a CDM's collision probability."""
    c = sub.add_parser("conjunction", parents=[json_parent()],
                       help="collision probability of a CCSDS CDM: 2-D Pc and its validity, Monte Carlo, 3-D Nc",
                       epilog=EXAMPLES["conjunction"], formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("cdm", metavar="CDM", help="CCSDS conjunction data message (KVN or XML)")
    c.add_argument("--method", choices=("auto", "2d", "mc", "3d", "all"), default="auto",
                   help="auto (default): the 2-D Pc, and the Monte Carlo and the 3-D Nc where it is not valid; "
                        "2d, mc, 3d: that method (the 2-D Pc always); all: every method")
    c.add_argument("--window-s", type=float, default=None, metavar="S",
                   help="window TCA - S to TCA + S [s] (default: the pass, half the shorter orbital period)")
    c.add_argument("--hbr-m", type=float, default=None, metavar="R",
                   help="combined hard-body radius [m] (default: the CDM's COMMENT HBR)")
    c.add_argument("--samples", type=int, default=10_000, metavar="N", help="Monte Carlo samples (default: 10000)")
    c.add_argument("--seed", type=int, default=2015, metavar="S", help="Monte Carlo seed (default: 2015)")
    c.add_argument("--forces", choices=("auto", "two-body", "j2"), default="auto",
                   help="dynamics inside the window: two-body, j2, or auto (default: two-body, j2 for a window "
                        "longer than an orbit)")


def add_validate_parser(sub, runner_options):
    v = sub.add_parser("validate", parents=[mission_parent(), json_parent(), dynamics_parent()],
                       help="fidelity budget: the linear model against the nonlinear propagation (J2, drag)",
                       epilog="examples:\n  safesep validate --samples 200\n"
                              "  safesep validate --forces j2 --samples 1000 --workers 2 --json",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(v, "100")
    for action in v._actions:
        if action.dest == "workers":
            action.help = "local worker processes (default: 1)"
    v.add_argument("--forces", default="j2+drag", metavar="MODEL",
                   help="forces of the truth (nonlinear) model: j2 (J2 alone, and drag off in the fast model too: "
                        "like is compared with like) or j2+drag (default; [drag]'s drag); the fast model's gravity: "
                        "--dynamics")
    v.set_defaults(samples=100)


