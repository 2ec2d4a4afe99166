"""The safesep command line: a thin layer over :mod:`safesep.api`.

Every command takes an optional MISSION file (TOML; the built-in BIROS/AVANTI mission when
omitted). Bad input gives one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from .design import design_separation, Design
from .errors import SafesepError, InputError
from .mission import load_mission
from .jsonout import dumps

__all__ = ["main"]

EXAMPLES = {
    "design": "examples:\n  safesep design\n  safesep design examples/cubesat_iss.toml --json",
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
                     "in relative orbital elements (Wermuth, Gaias, D'Amico 2015).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    d = sub.add_parser("design", parents=[_mission_parent(), _json_parent()],
                       help="the separation design: bounds, impulses, k, p range, checks",
                       epilog=EXAMPLES["design"], formatter_class=argparse.RawDescriptionHelpFormatter)
    d.set_defaults(func=cmd_design)
    return parser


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


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, SafesepError) as exc:
        print(f"safesep: error: {exc}", file=sys.stderr)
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
