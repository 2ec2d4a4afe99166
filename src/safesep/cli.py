"""The safesep command line: a thin layer over :mod:`safesep.api`.

Every command takes an optional MISSION file (TOML; the built-in BIROS/AVANTI mission when
omitted). Bad input gives one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys

from .design import design_separation, Design
from .errors import SafesepError, InputError, InfeasibleDesignError
from .mission import load_mission
from .jsonout import dumps

__all__ = ["main"]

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
    "optimize": "examples:\n  safesep optimize --samples 100000 --json\n"
                "  safesep optimize examples/cubesat_sso.toml --objective approach_e2=1,overtaken_e24=10",
    "trade": "examples:\n  safesep trade --vary deployer.dv_m_s=0.3:2.0:18\n"
             "  safesep trade --vary deployer.dv_m_s=0.8:1.6:5 --vary constraints.camera_half_fov_r_deg=5:9:5 --json",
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
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    d = sub.add_parser("design", parents=[_mission_parent(), _json_parent()],
                       help="the separation design: bounds, impulses, k, p range, checks",
                       epilog=EXAMPLES["design"], formatter_class=argparse.RawDescriptionHelpFormatter)
    d.set_defaults(func=cmd_design)

    def runner_options(p, samples_default_text):
        p.add_argument("--samples", type=int, default=None, metavar="N",
                       help=f"number of samples (default: {samples_default_text})")
        p.add_argument("--seed", type=int, default=None, metavar="S", help="random seed (default: the mission's)")
        p.add_argument("--workers", type=int, default=None, metavar="W",
                       help="local worker processes (default: one per core from 2e6 samples on, else 1)")
        p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address (needs the 'distributed' extra)")

    m = sub.add_parser("montecarlo", parents=[_mission_parent(), _json_parent()],
                       help="Monte Carlo dispersion run at one p: probabilities with 95 %% intervals",
                       epilog=EXAMPLES["montecarlo"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(m, "the mission's")
    m.add_argument("--p", type=float, default=None, metavar="P", help="drift reduction |p| [m/s] (default: the mission's)")
    m.add_argument("--no-drag", action="store_true", help="switch differential drag off (as in the paper's Figure 4)")
    m.add_argument("--chunk-size", type=int, default=None, metavar="C", help="samples per chunk (default: the mission's)")
    m.add_argument("--checkpoint", default=None, metavar="DIR", help="keep finished chunks in DIR; a rerun resumes")
    m.add_argument("--samples-out", default=None, metavar="FILE.npy",
                   help="write every sample's outcomes to FILE.npy (structured array)")
    m.set_defaults(func=cmd_montecarlo)

    s = sub.add_parser("sweep", parents=[_mission_parent(), _json_parent()],
                       help="exact risk curves over a grid of p (Table 3) and the p minimising the risk",
                       epilog=EXAMPLES["sweep"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(s, "the mission's")
    s.add_argument("--p-grid", default=None, metavar="START:STOP:COUNT", help="grid of |p| [m/s] (default: the mission's)")
    s.add_argument("--no-drag", action="store_true", help="switch differential drag off")
    s.set_defaults(func=cmd_sweep)

    r = sub.add_parser("run", parents=[_mission_parent()],
                       help="design, Monte Carlo, p sweep and the report (HTML + summary.json) in one go",
                       epilog=EXAMPLES["run"], formatter_class=argparse.RawDescriptionHelpFormatter)
    runner_options(r, "the mission's")
    r.add_argument("-o", "--output", default="safesep-report", metavar="DIR",
                   help="report folder (default: ./safesep-report); must be new or empty")
    r.add_argument("--force", action="store_true", help="replace a non-empty report folder")
    r.add_argument("--parquet", action="store_true", help="also write every sample's outcomes as samples.parquet")
    r.set_defaults(func=cmd_run)

    add_optimize_parsers(sub, _mission_parent(), _json_parent())

    sc = sub.add_parser("schema", help="print the JSON Schema of mission files", epilog=EXAMPLES["schema"],
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    sc.set_defaults(func=cmd_schema)
    return parser


def add_optimize_parsers(sub, mission_parent, json_parent):
    """The ``optimize`` and ``trade`` subcommands (:mod:`safesep.optimize`, :mod:`safesep.trade`)."""
    for name, help_text in (("optimize", "search the safest aimed orbit, k, p (and u1 if free) on common samples"),
                            ("trade", "feasibility and optimized risk over a grid of one or two mission fields")):
        p = sub.add_parser(name, parents=[mission_parent, json_parent], help=help_text, epilog=EXAMPLES[name],
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("--samples", type=int, default=None, metavar="N",
                       help="common samples per design (default: the mission's; trade: 20000)")
        p.add_argument("--seed", type=int, default=None, metavar="S", help="random seed (default: the mission's)")
        p.add_argument("--objective", default=None, metavar="EVENT=W[,...]",
                       help="event weights of the risk (default: the mission's [optimize] section)")
        p.add_argument("--candidates", type=int, default=None, metavar="C",
                       help="aimed orbits evaluated per optimization (default: the mission's; trade: 60)")
        if name == "trade":
            p.add_argument("--vary", action="append", required=True, metavar="FIELD=START:STOP:COUNT",
                           help="mission field and its grid (once or twice)")
            p.add_argument("--figure", default=None, metavar="FILE.png", help="also save the trade figure")
        p.set_defaults(func=cmd_optimize if name == "optimize" else cmd_trade)


def cmd_optimize(args):
    from .optimize import optimize_design, optimize_text

    r = optimize_design(load_mission(args.mission), samples=args.samples, seed=args.seed,
                        objective=args.objective, candidates=args.candidates)
    print(dumps(r.to_dict(), indent=2) if args.json else optimize_text(r))
    return 0


def cmd_trade(args):
    from .trade import run_trade, trade_text

    t = run_trade(load_mission(args.mission), args.vary, samples=args.samples, seed=args.seed,
                  objective=args.objective, candidates=args.candidates, figure_path=_new_file(args.figure, "--figure"))
    print(dumps(t.to_dict(), indent=2) if args.json else trade_text(t))
    return 0


def _fmt_vec(v, digits=6):
    return "(" + ", ".join(f"{x:+.{digits}f}" for x in v) + ")"


def _crossing_line(d):
    if d.nearest_tn_crossing_m is None:
        return "nearest T-N crossing (Figure 9): none before the second maneuver"
    return (f"nearest T-N crossing (Figure 9): {d.nearest_tn_crossing_m:.1f} m nominal, "
            f"{d.nearest_tn_crossing_3sigma_m:.1f} m at 3 sigma under-performance")


def design_text(d: Design, mission) -> str:
    b = d.bounds_m
    lines = [
        f"mission: {mission.name}",
        f"carrier orbit: a = {d.a_m:.1f} m, n = {d.n_rad_s:.6e} rad/s, v = {d.v_m_s:.2f} m/s",
        f"configuration: {d.configuration} ({'anti-parallel' if d.configuration == 'leading' else 'parallel'} e/i, "
        f"eta = {math.degrees(d.eta_rad):.0f} deg), u1 = {math.degrees(d.u1_rad):.2f} deg",
        "",
        "Table 2 bounds of the aimed relative orbit [m]:",
        f"  a dlambda  {b['adlambda'][0]:10.2f} .. {b['adlambda'][1]:10.2f}",
        f"  a de       {b['ade'][0]:10.2f} .. {b['ade'][1]:10.2f}   (Eq. 11: a de_min = {d.ade_min_m:.2f} m)",
        f"  a di       {b['adi'][0]:10.2f} .. {b['adi'][1]:10.2f}   (margin e~/n = {d.adi_margin_m:.2f} m)",
        f"aimed: a de_F = {d.ade_f_m:g} m, a di_F = {d.adi_f_m:g} m",
        "",
        "Impulses, RTN [m/s] (Eq. 17):",
        f"  dv1  deployer (on the deployed satellite)   {_fmt_vec(d.dv1_rtn_m_s)}",
        f"  dv2  relative-equivalent second impulse     {_fmt_vec(d.dv2_relative_rtn_m_s)}",
        f"  -dv2 carrier burn actually commanded         {_fmt_vec(d.dv2_carrier_burn_rtn_m_s)}",
        f"a dlambda* = {d.adlambda_star_m:.2f} m, a da1 = {d.ada1_m:.2f} m",
        "admissible k (Eq. 15) and a dlambda_F (Eq. 14): "
        + ", ".join(f"k = {k}: {v:.1f} m" for k, v in d.adlambda_f_m.items()) + f"; chosen k = {d.k}",
        f"p range (Eq. 22): {d.p_range_m_s[0]:.7f} <= |p| < {d.p_range_m_s[1]:.7f} m/s; "
        f"3 sigma p = {d.p_3sigma_m_s:.7f} m/s",
        f"dB = {d.delta_b_m2_kg:.4f} m^2/kg, drag scale dB rho v^2/n^2 = {d.drag_scale_m:.4f} m",
        _crossing_line(d),
        "",
        "Table 1 checks (p = {:g} m/s):".format(mission.montecarlo.p_m_s),
    ]
    for c in d.checks:
        lines.append(f"  {'PASS' if c.passed else 'FAIL'}  {c.identifier:<13} {c.description}: "
                     f"{c.value:.6g} vs {c.limit:.6g} {c.unit} (margin {c.margin:+.6g})")
    return "\n".join(lines)


def cmd_design(args):
    mission = load_mission(args.mission)
    d = design_separation(mission)
    if args.json:
        print(dumps(d.to_dict(), indent=2))
    else:
        print(design_text(d, mission))
    return 0


def _mission_for_run(args):
    mission = load_mission(args.mission)
    if getattr(args, "no_drag", False):
        mission = mission.replace(drag={"enabled": False})
    return mission


def cmd_montecarlo(args):
    from .montecarlo import run_montecarlo

    mission = _mission_for_run(args)
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, p_m_s=args.p,
                            chunk_size=args.chunk_size, workers=args.workers, scheduler=args.scheduler,
                            checkpoint_dir=args.checkpoint, samples_path=_new_file(args.samples_out),
                            progress=True)
    if args.json:
        print(dumps(result.to_dict(), indent=2))
    else:
        print(montecarlo_text(result))
    return 0


def _new_file(path, option="--samples-out"):
    """A path for a new output file: refuses to overwrite what a user produced."""
    if path is None:
        return None
    import os
    if os.path.exists(path):
        raise InputError(option, path, "-", "a file that does not exist yet (refusing to overwrite)")
    return path


def montecarlo_text(r) -> str:
    lines = [f"mission: {r.mission_name}",
             f"samples: {r.samples}, seed: {r.seed}, |p| = {r.p_m_s:g} m/s", "",
             f"{'event':<26} {'count':>9} {'probability':>12}   95 % interval (Wilson)"]
    for name, pr in r.probabilities.items():
        lines.append(f"{name:<26} {pr.count:>9d} {100 * pr.estimate:>11.4f}%   "
                     f"[{100 * pr.ci95[0]:.4f}, {100 * pr.ci95[1]:.4f}] %")
    lines += ["", f"{'outcome [m]':<26} {'mean':>10} {'std':>10} {'min':>10} {'p50':>10} {'max':>10}"]
    for q, s in r.summaries.items():
        lines.append(f"{q:<26} {s['mean']:>10.2f} {s['std']:>10.2f} {s['min']:>10.2f} "
                     f"{s.get('p50', float('nan')):>10.2f} {s['max']:>10.2f}")
    return "\n".join(lines)


def cmd_sweep(args):
    from .montecarlo import parse_p_grid, run_montecarlo
    from .sweep import mission_p_grid

    mission = _mission_for_run(args)
    grid = parse_p_grid(args.p_grid) if args.p_grid else mission_p_grid(mission)
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, workers=args.workers,
                            scheduler=args.scheduler, p_grid=grid, progress=True)
    sw = result.sweep
    if args.json:
        print(dumps({"mission": result.mission_name, "samples": result.samples, "seed": result.seed,
                     **sw.to_dict()}, indent=2))
        return 0
    lines = [f"mission: {result.mission_name}", f"samples: {result.samples}, seed: {result.seed}", "",
             "Table 3: probability of approach (E2) and of evaporation (E24), 95 % Wilson intervals",
             f"{'|p| [m/s]':>10} {'approach':>24} {'evaporation':>24} {'risk':>9}"]
    for row in sw.rows():
        a, e = row["approach_e2"], row["evaporation_e24"]
        lines.append(f"{row['p_m_s']:>10.4f} {100 * a.estimate:>7.3f}% [{100 * a.ci95[0]:.3f},{100 * a.ci95[1]:.3f}]"
                     f" {100 * e.estimate:>7.3f}% [{100 * e.ci95[0]:.3f},{100 * e.ci95[1]:.3f}] {100 * row['risk']:>8.3f}%")
    lines.append(f"\nminimum risk ({sw.to_dict()['risk_definition']}): {100 * sw.risk[sw.best_index]:.4f} % "
                 f"at |p| = {sw.best_p_m_s:.4f} m/s")
    print("\n".join(lines))
    return 0


def cmd_schema(args):
    from .mission import Mission

    print(dumps(Mission.model_json_schema(), indent=2))
    return 0


def cmd_run(args):
    import os
    import shutil
    import tempfile
    from pathlib import Path

    from .pipeline import run_all
    from .report import require_parquet, write_report

    if args.parquet:
        require_parquet()
    mission = load_mission(args.mission)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise InputError("--output", str(out), "-", "a folder (a file of that name exists)")
    if out.is_dir() and any(out.iterdir()) and not args.force:
        raise InputError("--output", str(out), "-", "a new or empty folder (use --force to replace it)")
    design_separation(mission)  # an infeasible design fails before any folder is made
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=out.parent))
    try:
        bundle = run_all(mission, samples=args.samples, seed=args.seed, workers=args.workers,
                         scheduler=args.scheduler, progress=True)
        write_report(bundle, tmp, parquet=args.parquet)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old)
            if args.force:
                print(f"safesep: replaced the previous contents of {out} (--force)", file=sys.stderr)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"report written to {out / 'report.html'} (numbers in {out / 'summary.json'})")
    return 0


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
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
