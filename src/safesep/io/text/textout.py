"""The text the command line prints: the design with its checks, a Monte Carlo run, the p
sweep. No float noise, no negative zero, "none" where there is nothing to cross and a dash
where JSON has null.
"""

from __future__ import annotations

import math

from ...mission.advice import camera_explanation, check_advice
from ...mission.design import Design
from ...errors import fmt_value

__all__ = ["design_text", "montecarlo_text", "sweep_text", "fmt_quantity", "DASH"]


def _fmt_vec(v, digits=6):
    return "(" + ", ".join(f"{x + 0.0:+.{digits}f}" for x in v) + ")"


#: Decimals of a check's numbers by unit (the resolution the design is stated to).
_DECIMALS = {"m": 1, "m/s": 4, "deg": 2}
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
    from ...studies.acceptance.verdict import checks_with_status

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
        f"  -dv2 carrier burn without p (Eq. 17)         {_fmt_vec(d.dv2_carrier_burn_without_p_rtn_m_s)}",
        f"  burn 2 commanded by the carrier (Eq. 19, |p| = {fmt_value(mission.montecarlo.p_m_s)} m/s)  "
        f"{_fmt_vec(d.carrier_burn_rtn_m_s(mission.montecarlo.p_m_s))}",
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
    for c in checks_with_status(d, mission):
        unit = "" if c["unit"] == "-" else f" {c['unit']}"
        lines.append(f"  {c['status']:<8} {c['identifier']:<18} {c['description']}: "
                     f"{fmt_quantity(c['value'], c['unit'])} vs {fmt_quantity(c['limit'], c['unit'])}{unit} "
                     f"(margin {_margin(c['margin'], c['unit'])})")
        if c["waiver"]:
            lines.append(f"           waived: {c['waiver']}")
        advice = check_advice(c["identifier"], mission) if c["status"] == "FAIL" else None
        if advice:
            lines.append(f"           to fix: {advice}")
    cam = camera_explanation(d, mission)
    lines += ["", "camera (visibility 1-3 along the nominal trajectory): " + cam["text"]]
    if cam["advice"]:
        lines.append("  " + cam["advice"])
    return "\n".join(lines)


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


def sweep_text(result) -> str:
    """The text of ``safesep sweep``: Table 3 over the grid and the p of the smallest risk."""
    sw = result.sweep
    lines = [f"mission: {result.mission_name}", f"samples: {result.samples}, seed: {result.seed}", "",
             "Table 3: probability of approach (E2) and of evaporation (E24), 95 % Wilson intervals;",
             "risk: their weighted sum (a sum of two probabilities, so no binomial interval)",
             f"{'|p| [m/s]':>10} {'approach':>24} {'evaporation':>24} {'risk':>9}"]
    for row in sw.rows():
        a, e = row["approach_e2"], row["evaporation_e24"]
        lines.append(f"{row['p_m_s'] + 0.0:>10.4f} {100 * a.estimate:>7.3f}% [{100 * a.ci95[0]:.3f},{100 * a.ci95[1]:.3f}]"
                     f" {100 * e.estimate:>7.3f}% [{100 * e.ci95[0]:.3f},{100 * e.ci95[1]:.3f}] {100 * row['risk']:>8.3f}%")
    best = sw.rows()[sw.best_index]
    w = float(getattr(sw, "evaporation_weight", 1.0))
    upper = best["approach_e2"].ci95[1] + w * best["evaporation_e24"].ci95[1]
    lines.append(f"\nminimum risk ({sw.to_dict()['risk_definition']}): {100 * sw.risk[sw.best_index]:.4f} % "
                 f"at |p| = {sw.best_p_m_s + 0.0:.4f} m/s, upper bound {100 * upper:.4f} % "
                 "(sum of the two 95 % upper bounds)")
    return "\n".join(lines)
