"""The text that ``safesep design --horizon/--j2-design``, ``safesep validate`` and
``safesep montecarlo --estimator`` print: the studies' results as readable lines (the design,
Monte Carlo and sweep text is :mod:`safesep.io.text.textout`).
"""

from __future__ import annotations

import math

from ...constants import SECONDS_PER_DAY
from ...truth.nonlinear import ROE_NAMES
from ...engine.outcomes import EVENTS
from ...truth.fidelity import EPOCHS

__all__ = ["horizon_text", "j2_design_text", "budget_text", "estimators_text", "trade_text"]


def horizon_text(h) -> str:
    """Lines of a :class:`safesep.studies.envelopes.horizon.HorizonResult` for ``safesep design --horizon``."""
    def days(x):
        return f"> {h.t_max_s / SECONDS_PER_DAY:.0f} d" if not math.isfinite(x) else f"{x / SECONDS_PER_DAY:.2f} d"
    q = h.safety_quantiles_s
    return "\n".join([
        f"Safety horizon under J2 (Koenig STM, drag as the mission; |p| = {h.p_m_s:g} m/s, "
        f"{h.samples} samples, seed {h.seed}):",
        f"  min R-N distance (Eq. 26) first below {h.min_rn_distance_m:g} m after burn 2: "
        f"nominal {days(h.nominal_safety_s)}; samples min {days(q['min'])}, p01 {days(q['p01'])}, "
        f"p50 {days(q['p50'])}",
        f"  nominal a dlambda drift {h.adlambda_drift_m_day:+.1f} m/day: "
        f"{h.adlambda_drift_from_ada_m_day:+.1f} from the residual a da, {h.adlambda_drift_from_drag_m_day:+.1f} "
        f"from drag (the camera: the design's visibility checks, along the nominal trajectory)",
        f"  relative e vector rotation: {h.e_vector_rotation_deg_day:+.3f} deg/day",
    ])


def j2_design_text(j) -> str:
    """Lines of a :class:`safesep.studies.design.j2design.J2Design` for ``safesep design --j2-design``."""
    def d(x):
        return "beyond the window" if not math.isfinite(x) else f"{x / SECONDS_PER_DAY:.2f} d"
    p, b = j.paper, j.best
    return "\n".join([
        f"Design under J2 (longest safety horizon at the 1 % level, Table 1 met; {j.searched} designs searched):",
        f"  u1 = {j.u1_deg:.1f} deg, aimed e vector turned by {j.phase_offset_deg:+.1f} deg from the "
        f"paper's phase",
        f"  nominal horizon {d(b.nominal_safety_s)} (paper's phase {d(p.nominal_safety_s)}); samples p01 "
        f"{d(b.safety_quantiles_s['p01'])} (paper's {d(p.safety_quantiles_s['p01'])})",
    ])


def budget_text(v) -> str:
    """The fidelity budget (a :class:`safesep.truth.fidelity.Validation`) as a readable text table."""
    d = v.to_dict()
    ep_txt = {"e2": "E2", "e24": "E24"}
    lines = [f"mission: {v.mission_name}",
             f"linear model ({v.model.linear.fast.label}) vs nonlinear propagation ({v.forces}); {v.samples} "
             f"releases, seed {v.seed}, "
             f"|p| = {v.model.p_m_s:g} m/s; burn 2 at {v.model.t2_s:.1f} s, E24 at {v.model.te24_s:.1f} s",
             "", "nominal release, dimensional mean ROE [m]",
             f"{'':<10}" + "".join(f"{ep_txt[e] + ' linear':>14}{ep_txt[e] + ' nonlin':>14}{'diff':>10}" for e in EPOCHS)]
    for j, name in enumerate(ROE_NAMES):
        row = f"{name:<10}"
        for e in EPOCHS:
            lin, non = d["nominal"][e]["linear_m"][j], d["nominal"][e]["nonlinear_m"][j]
            row += f"{lin:>14.2f}{non:>14.2f}{non - lin:>10.2f}"
        lines.append(row)
    lines += ["", "dispersed releases, nonlinear minus linear [m]: mean, std, max |.|",
              f"{'':<10}" + "".join(f"{ep_txt[e] + ' mean':>12}{'std':>10}{'max':>10}" for e in EPOCHS)]
    for name in ROE_NAMES:
        row = f"{name:<10}"
        for e in EPOCHS:
            s = d["difference_m"][e][name]
            row += f"{s['mean']:>12.2f}{s['std']:>10.2f}{s['max_abs']:>10.2f}"
        lines.append(row)
    lines += ["", f"{'event':<26}{'linear':>8}{'nonlin':>8}{'both':>7}{'lin only':>9}{'nl only':>8}"
                  f"   nonlinear probability, 95 % Wilson"]
    for e in EVENTS:
        a = d["agreement"][e]
        p = d["probabilities_nonlinear"][e]
        lines.append(f"{e:<26}{a['both'] + a['linear_only']:>8}{a['both'] + a['nonlinear_only']:>8}{a['both']:>7}"
                     f"{a['linear_only']:>9}{a['nonlinear_only']:>8}   {100 * p['estimate']:.3f} % "
                     f"[{100 * p['ci95'][0]:.3f}, {100 * p['ci95'][1]:.3f}]")
    m3, mrn = d["min_distance_3d_m"], d["min_rn_distance_trajectory_m"]
    lines += ["", f"minimum 3-D distance along the trajectories [m]: min {m3['min']:.1f}, 1 % {m3['p01']:.1f}, "
                  f"median {m3['p50']:.1f}",
              f"minimum R-N distance E2..E24 along the trajectories [m]: min {mrn['min']:.1f}, 1 % {mrn['p01']:.1f}, "
              f"median {mrn['p50']:.1f}"]
    if "density" in d:  # NRLMSIS (issue 26): the propagated density against pymsis on the nominal trajectory
        dn = d["density"]
        lines += ["", f"density ({dn['model']}, F10.7 {dn['f107_sfu']:g}, F10.7a {dn['f107a_sfu']:g}, Ap {dn['ap']:g}): "
                      f"at the release {dn['release_model_kg_m3']:.6e} kg/m^3, pymsis {dn['release_msis_kg_m3']:.6e} "
                      f"(rel. diff {dn['release_rel']:.1e})"]
        lines += [f"  model/pymsis - 1 along the {who} ({dn['nodes']} nodes): rms {100 * dn[who]['rms_rel']:.2f} %, "
                  f"max {100 * dn[who]['max_abs_rel']:.2f} %, mean {100 * dn[who]['mean_rel']:+.2f} %"
                  for who in ("carrier", "deployed")]
    if d["failed_samples"]:
        lines.append(f"samples left out (NaN; they count in no event): {d['failed_samples']}, "
                     + ", ".join(f"{n} {why}" for why, n in d["failed_by_status"].items()))
    return "\n".join(lines)


def _known(x, spec, unit=""):
    """``x`` formatted by ``spec`` followed by ``unit``, or "n/a" (right-aligned to the same width)
    where the samples do not determine it (NaN, infinite; issue 20).

    >>> _known(12.5, "6.1f", "%"), _known(math.nan, "6.1f", "%")
    ('  12.5%', '    n/a')
    """
    width = int(spec.split(".")[0] or 0) + len(unit)
    return f"{x:{spec}}{unit}" if math.isfinite(x) else f"{'n/a':>{width}}"


def estimators_text(res):
    """Text table of :func:`safesep.studies.risk.rare.run_estimators`'s result."""
    lines = [f"mission: {res['mission']}",
             f"samples: {res['samples']}, seed: {res['seed']}, |p| = {res['p_m_s']:g} m/s, "
             f"estimator: {res['estimator']}", "",
             f"{'event':<26} {'probability':>12}   {'95 % interval':<25} {'rel. error':>10} {'eff. samples':>12}"
             f" {'Kish ESS':>10}"]
    for ev, d in res["probabilities"].items():
        lo, hi = d["ci95"]
        lines.append(f"{ev:<26} {d['estimate']:>12.4e}   [{lo:.4e}, {_known(hi, '.4e')}] "
                     f"{_known(100 * d['relative_error'], '9.2f', '%')} {_known(d['effective_samples'], '12.4g')} "
                     f"{d['kish_effective_samples']:>10.4g}")
    lines.append("")
    lines.append("eff. samples: plain Monte Carlo samples with the same standard error, p (1 - p) / se^2;")
    lines.append("Kish ESS: (sum w)^2 / sum w^2 of the importance weights (small for a large shift, by design)")
    return "\n".join(lines)


def trade_text(t) -> str:
    """Text of a trade study (a :class:`safesep.studies.design.trade.TradeResult`): one line per grid point."""
    out = [f"mission: {t.mission_name}", f"samples per design: {t.samples}, seed: {t.seed}", ""]
    for pt in t.points:
        vals = "  ".join(f"{k} = {v:.6g}" for k, v in pt["values"].items())
        if pt["feasible"]:
            b, ci = pt["best"], pt["risk"]["ci95"]
            out.append(f"{vals}: risk {100 * b['risk']['estimate']:.4f} % [{100 * ci[0]:.4f}, {100 * ci[1]:.4f}] "
                       f"at a de_F {b['ade_m']:.1f} m, a di_F {b['adi_m']:.1f} m, k {b['k']}, |p| {b['p_m_s']:.4f} m/s"
                       f"; binding: {', '.join(pt['binding']) or 'none'}")
        else:
            out.append(f"{vals}: infeasible, binding {', '.join(pt['binding'])} ({pt.get('reason', '')})")
    return "\n".join(out)
