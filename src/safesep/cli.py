"""The safesep command line: a thin layer over :mod:`safesep.api`.

Every command takes an optional MISSION file (TOML; the built-in BIROS/AVANTI mission when
omitted). Bad input gives one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys

from .design import design_separation, Design
from .errors import SafesepError, InputError, InfeasibleDesignError, fmt_value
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

    sc = sub.add_parser("schema", help="print the JSON Schema of mission files", epilog=EXAMPLES["schema"],
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    sc.set_defaults(func=cmd_schema)
    return parser


def _fmt_vec(v, digits=6):
    return "(" + ", ".join(f"{x + 0.0:+.{digits}f}" for x in v) + ")"


#: Decimals of a check's numbers by unit (the resolution the design is stated to).
_DECIMALS = {"m": 1, "m/s": 4}
DASH = "\u2014"  # where JSON has null


def fmt_quantity(x, unit="-"):
    """A number for the text output: no float noise, no negative zero, "none" for infinity
    (nothing to cross) and a dash for a missing value.

    >>> fmt_quantity(0.0792001, "m/s"), fmt_quantity(-0.0), fmt_quantity(float("inf"), "m"), fmt_quantity(None)
    ('0.0792', '0', 'none', '—')
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return DASH
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if math.isinf(x):
        return "none"
    d = _DECIMALS.get(unit)
    text = f"{x:.{d}f}" if d is not None else f"{x:.6g}"
    return "0" if float(text) == 0.0 else text


def _margin(x, unit):
    text = fmt_quantity(x, unit)
    return text if text in ("none", DASH, "0") or text.startswith("-") else "+" + text


def _crossing_line(d, mission):
    level = f"{mission.errors.p_sigma_level:g} sigma"
    if d.nearest_tn_crossing_m is None:
        return "nearest T-N crossing (Figure 9): none before the second maneuver"
    at = (f"{d.nearest_tn_crossing_3sigma_m:.1f} m at {level} under-performance"
          if d.nearest_tn_crossing_3sigma_m is not None else f"none at {level} under-performance")
    return f"nearest T-N crossing (Figure 9): {d.nearest_tn_crossing_m:.1f} m nominal, {at}"


def design_text(d: Design, mission) -> str:
    from .verdict import design_checks

    b = d.bounds_m
    lines = [
        f"mission: {mission.name}",
        f"carrier orbit: a = {d.a_m:.1f} m, n = {d.n_rad_s:.6e} rad/s, v = {d.v_m_s:.2f} m/s",
        f"configuration: {d.configuration} ({'anti-parallel' if d.configuration == 'leading' else 'parallel'} e/i, "
        f"eta = {math.degrees(d.eta_rad) + 0.0:.0f} deg), u1 = {math.degrees(d.u1_rad) + 0.0:.2f} deg",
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
        f"{mission.errors.p_sigma_level:g} sigma p = {d.p_3sigma_m_s:.7f} m/s",
        f"dB = {d.delta_b_m2_kg:.4f} m^2/kg, drag scale dB rho v^2/n^2 = {d.drag_scale_m:.4f} m",
        _crossing_line(d, mission),
        "",
        f"Table 1 and Eq. (22) checks (p = {fmt_value(mission.montecarlo.p_m_s)} m/s):",
    ]
    for c in design_checks(d, mission):
        unit = "" if c["unit"] == "-" else f" {c['unit']}"
        lines.append(f"  {c['status']:<6} {c['identifier']:<13} {c['description']}: "
                     f"{fmt_quantity(c['value'], c['unit'])} vs {fmt_quantity(c['limit'], c['unit'])}{unit} "
                     f"(margin {_margin(c['margin'], c['unit'])})")
        if c["waiver"]:
            lines.append(f"         waived: {c['waiver']}")
    return "\n".join(lines)


def cmd_design(args):
    mission = load_mission(args.mission)
    d = design_separation(mission)
    if args.json:
        print(dumps(d.to_dict(), indent=2))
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
    mission = load_mission(args.mission)
    _check_overrides(args, mission)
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


def _new_file(path):
    """A path for a new output file: refuses to overwrite what a user produced."""
    if path is None:
        return None
    import os
    if os.path.exists(path):
        raise InputError("--samples-out", path, "-", "a file that does not exist yet (refusing to overwrite)")
    return path


def _cell(x, width, decimals=2):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return f"{DASH:>{width}}"
    return f"{x + 0.0:>{width}.{decimals}f}"


def montecarlo_text(r) -> str:
    lines = [f"mission: {r.mission_name}",
             f"samples: {r.samples}, seed: {r.seed}, |p| = {fmt_value(r.p_m_s)} m/s", "",
             f"{'event':<26} {'count':>9} {'probability':>12}   95 % interval (Wilson)"]
    for name, pr in r.probabilities.items():
        lines.append(f"{name:<26} {pr.count:>9d} {100 * pr.estimate:>11.4f}%   "
                     f"[{100 * pr.ci95[0]:.4f}, {100 * pr.ci95[1]:.4f}] %")
    lines += ["", f"{'outcome [m]':<26} {'mean':>10} {'std':>10} {'min':>10} {'p50':>10} {'max':>10}"]
    for q, s in r.summaries.items():
        lines.append(f"{q:<26} " + " ".join(_cell(s.get(k), 10) for k in ("mean", "std", "min", "p50", "max")))
    return "\n".join(lines)


def _mission_grid(mission):
    from .montecarlo import parse_p_grid

    mc = mission.montecarlo  # start < stop is the schema's (the mission file is to blame, not --p-grid)
    return parse_p_grid(f"{mc.p_grid_start_m_s!r}:{mc.p_grid_stop_m_s!r}:{mc.p_grid_count}")


def cmd_sweep(args):
    from .montecarlo import parse_p_grid, run_montecarlo

    mission = _mission_for_run(args)
    grid = parse_p_grid(args.p_grid) if args.p_grid is not None else _mission_grid(mission)
    result = run_montecarlo(mission, samples=args.samples, seed=args.seed, workers=args.workers,
                            scheduler=args.scheduler, p_grid=grid, progress=True)
    sw = result.sweep
    if args.json:
        print(dumps({"mission": result.mission_name, "samples": result.samples, "seed": result.seed,
                     **sw.to_dict()}, indent=2))
        return 0
    lines = [f"mission: {result.mission_name}", f"samples: {result.samples}, seed: {result.seed}", "",
             "Table 3: probability of approach (E2) and of evaporation (E24), 95 % Wilson intervals;",
             "risk: their weighted sum (a sum of two probabilities, so no binomial interval)",
             f"{'|p| [m/s]':>10} {'approach':>24} {'evaporation':>24} {'risk':>9}"]
    for row in sw.rows():
        a, e = row["approach_e2"], row["evaporation_e24"]
        lines.append(f"{row['p_m_s'] + 0.0:>10.4f} {100 * a.estimate:>7.3f}% [{100 * a.ci95[0]:.3f},{100 * a.ci95[1]:.3f}]"
                     f" {100 * e.estimate:>7.3f}% [{100 * e.ci95[0]:.3f},{100 * e.ci95[1]:.3f}] {100 * row['risk']:>8.3f}%")
    lines.append(f"\nminimum risk ({sw.to_dict()['risk_definition']}): {100 * sw.risk[sw.best_index]:.4f} % "
                 f"at |p| = {sw.best_p_m_s + 0.0:.4f} m/s")
    print("\n".join(lines))
    return 0


def cmd_schema(args):
    from .mission import Mission

    print(dumps(Mission.model_json_schema(), indent=2))
    return 0


def _say(text):
    """A progress note on a terminal; silence off one (pipes, files, tests)."""
    if sys.stderr.isatty():
        print(f"safesep: {text}", file=sys.stderr, flush=True)


def cmd_run(args):
    from . import report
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
