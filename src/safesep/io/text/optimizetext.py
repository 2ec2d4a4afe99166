"""Plain-text output of the design search (``safesep optimize``)."""

from __future__ import annotations

import math

from ...studies.acceptance.chance import BINDING_FRACTION
from ...studies.design.candidates import ACTIVE_FRACTION
from ...studies.design.candidates import OptimizeResult
from ...studies.design.searchrule import KNIFE_EDGE_FRACTION, knife_edge, smallest_margins

__all__ = ["optimize_text"]


def optimize_text(r: OptimizeResult) -> str:
    """Plain-text summary of an :class:`OptimizeResult`."""
    def line(name, c):
        if c.k is None or c.p_m_s is None:  # no design at all (Table 2, Eqs. 13-15)
            return f"{name:<9} infeasible: {c.reason}"
        ci = getattr(c, "ci95", None) or [math.nan, math.nan]
        risk = "risk —" if math.isnan(c.risk_estimate) else f"risk {100 * c.risk_estimate:.4f} %"
        text = (f"{name:<9} a de_F {c.ade_m:7.1f} m  a di_F {c.adi_m:7.1f} m  k {c.k}  |p| {c.p_m_s:.4f} m/s  "
                f"u1 {c.u1_deg:6.2f} deg  {risk} [{100 * ci[0]:.4f}, {100 * ci[1]:.4f}]"
                f"  carrier dv {c.carrier_dv_m_s:.4f} m/s")
        if c.minima_m:
            text += (f"\n{'':<10}smallest over the samples (linear, along each trajectory): R–N separation after "
                     f"burn 2 {c.minima_m['rn_min_after_burn2_m']:.1f} m, 3-D distance {c.minima_m['d3_min_m']:.1f} m")
        return text + ("" if c.feasible else f"\n{'':<10}INFEASIBLE (it keeps its numbers): {c.reason}")

    def margins(name, c):
        rows = smallest_margins(c)
        edge = knife_edge(c)
        cells = [f"{m['identifier']} {m['margin']:+.4g} {'' if m['unit'] == '-' else m['unit']}".rstrip()
                 + (" (knife edge)" if m["knife_edge"] else " (broken)" if m["broken"] else "") for m in rows]
        return (f"smallest margins of the {name} design (knife edge: a hard margin within "
                f"{100 * KNIFE_EDGE_FRACTION:g} % of its limit or threshold): " + ", ".join(cells)
                + (f"; KNIFE EDGE at {', '.join(edge)}" if edge else "; no knife edge"))

    d = r.to_dict()
    roles = ", ".join(f"{e} ({'hard' if v['hard'] else 'advisory'})" for e, v in r.roles.items())
    out = [f"mission: {r.mission_name}", f"samples: {r.samples} (common to every design), seed: {r.seed}",
           f"risk: {d['objective']['definition']}", f"designs evaluated: {len(r.candidates)}",
           f"acceptance rule (the verdict's events and roles): {roles}", ""]
    if r.best is None:
        out.append(f"infeasible: {r.infeasible}")
        out.append(f"binding: {', '.join(r.binding)}")
        if r.baseline.counts:
            out += ["", line("baseline", r.baseline), margins("baseline", r.baseline)]
        return "\n".join(out)
    out += [line("best", r.best), line("baseline", r.baseline), ""]
    cr = r.contact_release
    if cr is not None:  # [optimize] u1_in_contacts (issue 26)
        arcs = ", ".join(f"{lo:.2f}-{hi:.2f}" for lo, hi in cr["arcs_deg"])
        where = ("in no contact" if cr["station"] is None else f"in the contact with {cr['station']} "
                 f"{cr['contact_start']} to {cr['contact_end']} UTC, {cr['release_s']:.3f} s after the epoch "
                 f"(revolution {cr['release_revolution']})")
        out += [f"u1 searched in the ground contacts (mean u {arcs} deg): the best u1 is released {where}", ""]
    out.append("margins of the best design: " + ", ".join(f"{k} {v:.4g}" for k, v in r.best.margins().items()))
    out.append(margins("best", r.best))
    out.append(margins("baseline", r.baseline))
    out.append(f"binding (checks violated or within {100 * ACTIVE_FRACTION:g} % of the limit; hard events within "
               f"{100 * BINDING_FRACTION:g} % of their threshold, advisory ones above it): {', '.join(r.binding) or 'none'}")
    for name, c in (("best", r.best), ("baseline", r.baseline)):
        out.append(f"acceptance of the {name} design on the search's samples (95 % upper bound, threshold): " + ", ".join(
            f"{a['event']} ({'hard' if a['hard'] else 'advisory'}) {100 * a['upper95']:.4f} % vs "
            f"{100 * a['threshold']:.4g} % {a['status']}" for a in c.acceptance))
    if r.paired:
        out.append(f"paired on the same samples: {r.paired['only_best']} samples fail only with the best design, "
                   f"{r.paired['only_baseline']} only with the baseline (exact McNemar p = {r.paired['p_value']:.3g})")
    out.append("(the fronts below: stage 1 of the search; an advisory camera's penalty there is the nominal trajectory's "
               "fraction of the window out of view, the designs above are counted on every sample)")
    fronts = [("every k", r.pareto())] + [(f"k = {k}", f) for k, f in r.pareto_by_k().items()]
    for name, front in fronts:
        out.append("")
        out.append(f"Pareto front, risk + advisory penalty vs carrier dv ({name}):")
        for c in front:
            mark = "  <- the mission's design" if c is r.baseline else ""
            out.append(f"  carrier dv {c.carrier_dv_m_s:.4f} m/s  risk {100 * c.risk_estimate:.4f} %  "
                       f"penalty {100 * c.penalty:.4f} %  a de_F {c.ade_m:.1f} m  a di_F {c.adi_m:.1f} m  k {c.k}  "
                       f"|p| {c.p_m_s:.4f} m/s{mark}")
    out += ["", "Pareto front, risk + advisory penalty vs the time from the release until inside the camera "
                "window (burn 2):"]
    for c in r.pareto("time_to_window_s"):
        mark = "  <- the mission's design" if c is r.baseline else ""
        out.append(f"  {c.time_to_window_s / 60.0:7.1f} min  risk {100 * c.risk_estimate:.4f} %  penalty "
                   f"{100 * c.penalty:.4f} %  a de_F {c.ade_m:.1f} m  a di_F {c.adi_m:.1f} m  k {c.k}  "
                   f"|p| {c.p_m_s:.4f} m/s{mark}")
    return "\n".join(out)
