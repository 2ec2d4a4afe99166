"""The results of ``safesep campaign`` (:func:`safesep.commands.cmd_campaign`): the pairwise
geometry and Monte Carlo of a release campaign as one summary dict (``--json``) or text (issue 25).

A campaign that today's single release can fly (one satellite on the paper's design, at most the
formation burn with it) is the single-satellite study, not a copy of it: its Monte Carlo is the
engine's run of that mission (:func:`safesep.engine.montecarlo.run_montecarlo` on its
:class:`safesep.studies.study.Case`: the draws, events and numbers of ``safesep montecarlo``),
under ``single_release``; the campaign adds the pair's nominal geometry.

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]}]})
>>> s = campaign_summary(c, samples=500, seed=3)
>>> sorted(s["pairs"][0])[:4], s["campaign"]["recontact"]["count"]
(['along_track_passes_s', 'bodies', 'cleared', 'drift_m_per_orbit'], 0)
"""

from __future__ import annotations

import math

from .collision import close_pair_order, collision_probability, conjunction_pc
from .montecarlo import run_campaign_mc
from .geometry import pair_geometry
from .nominal import nominal_pair_rows
from .pairs import pair_list
from .truth import nonlinear_pair_minimum

__all__ = ["campaign_summary", "campaign_text", "nonlinear_pairs"]


def _schedule(campaign):
    from ..io.export import release_epoch_tai_s
    from ..physics.timescales import tai_s_to_utc_iso

    p = campaign.plan
    radii = campaign.hard_body_radii_m()
    sats = [{"name": s.name, "object_id": s.object_id, "release_t_s": t, "release_du_deg": math.degrees(u - p.u0_rad),
             "dv_rtn_m_s": list(dv), "hard_body_radius_m": r}
            for s, t, u, dv, r in zip(campaign.sats, p.release_t_s, p.release_u_rad, p.dv_rtn_m_s, radii[1:])]
    burns = [{"t_s": t, "du_deg": math.degrees(u - p.u0_rad), "carrier_commanded_dv_rtn_m_s": list(dv),
              "relative_equivalent_dv_rtn_m_s": [-x + 0.0 for x in dv],
              "formation_with": b.formation_with} for b, t, u, dv in zip(campaign.burns, p.burn_t_s, p.burn_u_rad,
                                                                          p.burn_dv_rtn_m_s)]
    return {"first_release_u_deg": math.degrees(p.u0_rad),
            "first_release_epoch_utc": tai_s_to_utc_iso(release_epoch_tai_s(campaign.mission)),
            "release_revolution": campaign.mission.deployer.release_revolution,
            "satellites": sats, "carrier_burns": burns,
            "window_end_s": p.window_end_t_s, "identification_s": p.identification_t_s}


def _single_release(campaign, case, run):
    """The single-satellite study's Monte Carlo of a one-satellite campaign (``safesep montecarlo``'s numbers)."""
    from ..engine.montecarlo import run_montecarlo
    from ..studies.study import Case

    case = Case.from_mission(campaign.mission) if case is None else case
    return run_montecarlo(case.mission, design=case.design, model=case.model, **run).to_dict()


#: Up to this many pairs every pair gets its full nominal geometry (:func:`safesep.campaign.geometry.pair_geometry`);
#: above it (15 bodies and more) each pair gets the nominal rows of :func:`safesep.campaign.nominal.nominal_pair_rows`
#: and only the close pairs the full geometry.
GEOMETRY_ALL_PAIRS_MAX = 105


def campaign_summary(campaign, *, samples=None, seed=None, chunk_size=None, workers=None, scheduler=None,
                     executor="threads", progress=False, case=None, screening=True):
    """The summary dict: ``schedule``, ``pairs`` (nominal geometry and per-event probabilities,
    one per pair: the full geometry up to :data:`GEOMETRY_ALL_PAIRS_MAX` pairs, the nominal rows
    above), ``close_pairs`` (the ``[campaign] close_pairs`` closest, with their full geometry and
    collision probability, :mod:`safesep.campaign.collision`), ``screening`` (every pair cleared
    before the Monte Carlo with its proof, :mod:`safesep.campaign.screening`; ``screening=False``:
    none, every pair on every sample: the same numbers), ``campaign`` (whole-campaign
    probabilities), ``monte_carlo`` and ``settings``; for a single release
    (:attr:`safesep.campaign.plan.Campaign.single_release`) ``single_release`` (the engine's Monte
    Carlo of the mission; ``case``: its :class:`safesep.studies.study.Case`, if made) instead of the
    pairs' probabilities and ``campaign``."""
    run = dict(samples=samples, seed=seed, chunk_size=chunk_size, workers=workers, scheduler=scheduler,
               executor=executor, progress=progress)
    if campaign.single_release:
        single = _single_release(campaign, case, run)  # first: its settings are checked before any other work
        return {**_head(campaign), "pairs": pair_geometry(campaign), "single_release": single,
                "monte_carlo": {"samples": single["samples"], "seed": single["seed"],
                                "model": "the single-satellite study: one satellite on the paper's design is the "
                                         "mission of safesep montecarlo (its draws, events and numbers)",
                                "event_definitions": single["event_definitions"], "interval": "Wilson score, 95 %"}}
    result = run_campaign_mc(campaign, **run, screening=screening)
    mc, scr = result.to_dict(), result.screening
    names = campaign.body_names
    pairs = pair_list(len(names))
    rows = nominal_pair_rows(campaign)
    close = close_pair_order(rows["d3_min_m"], mc["pairs"], campaign.settings.close_pairs)
    full = len(pairs) <= GEOMETRY_ALL_PAIRS_MAX
    geometry = pair_geometry(campaign, pairs=None if full else [pairs[q] for q in close])
    by_pair = dict(zip(range(len(pairs)) if full else close, geometry))
    out = []
    for q, (m, (i, j)) in enumerate(zip(mc["pairs"], pairs)):
        g = by_pair[q] if full else {"pair": [names[i], names[j]], "bodies": [i, j],
                                     "min_distance_3d_m": float(rows["d3_min_m"][q]),
                                     "separation_at_identification_m": float(rows["sep_identification_m"][q]),
                                     "along_track_passes": int(rows["along_track_passes"][q])}
        out.append({**g, "probabilities": m["probabilities"], "min_distance_3d_mc_m": m["min_distance_3d_m"],
                    "cleared": None if scr is None else bool(scr.cleared[q])})
    radii = campaign.hard_body_radii_m()
    close_pairs = [{**by_pair[q], "probabilities": mc["pairs"][q]["probabilities"],
                    "min_distance_3d_mc_m": mc["pairs"][q]["min_distance_3d_m"],
                    "collision_probability": collision_probability(mc["pairs"][q], radii[i] + radii[j]),
                    "conjunction_pc": conjunction_pc(campaign, i, j, by_pair[q]["min_distance_3d_at_s"] or 0.0,
                                                     radii[i] + radii[j])}
                   for q, (i, j) in ((q, pairs[q]) for q in close)]
    return {**_head(campaign), "pairs": out, "close_pairs": close_pairs,
            "screening": None if scr is None else scr.to_dict(names), "campaign": mc["campaign"],
            "monte_carlo": {"samples": mc["samples"], "seed": mc["seed"], "event_definitions": mc["event_definitions"],
                            "interval": "Wilson score, 95 %", "resolve_distance_m": campaign.resolve_distance_m()}}


def _head(campaign):
    return {"mission": campaign.mission.name, "bodies": campaign.body_names, "schedule": _schedule(campaign),
            "settings": {"min_distance_m": campaign.min_distance_m(), "separability_m": campaign.separability_m(),
                         "resolve_distance_m": campaign.resolve_distance_m(),
                         "window_h": campaign.settings.window_h, "identification_h": campaign.settings.identification_h,
                         "model": "linear ROE: Eq. (3) impulses, Eq. (2) drift, Eqs. (24)-(25) drag of each body"}}


def _m(x):
    return "-" if x is None else f"{x:.0f}"


def campaign_text(summary) -> str:
    """A readable table of the summary: one line per pair (above :data:`GEOMETRY_ALL_PAIRS_MAX`
    pairs: per close pair, after the screening's counts), then the whole-campaign probabilities
    (a single release: the single-satellite Monte Carlo's events)."""
    single = summary.get("single_release")
    probs = "" if single else f"{'P close':>9}{'P recont':>9}{'P seplost':>10}"
    full = single or "min_rn_distance_m" in summary["pairs"][0]
    lines = [f"mission: {summary['mission']}", f"{len(summary['bodies'])} bodies, {len(summary['pairs'])} pairs; "
             f"{summary['monte_carlo']['samples']} samples, seed {summary['monte_carlo']['seed']}"]
    scr = summary.get("screening")
    if scr is not None:
        lines.append(f"screening ({scr['envelope']['sigma']:g} sigma envelope, {scr['distance_m']:g} m): "
                     f"{scr['cleared_count']} pairs cleared with a proof, {scr['distance_cleared_count'] - scr['cleared_count']}"
                     f" by distance (separation computed), {scr['open_count'] - scr['distance_cleared_count'] + scr['cleared_count']}"
                     f" in full (proofs: --json screening.cleared)")
    lines += ["" if full else f"the {len(summary['close_pairs'])} closest pairs:",
              f"{'pair':<34}{'min 3-D':>9}{'min R-N':>9}{'1st pass':>9}{'sep. at':>9}" + probs,
              f"{'':<34}{'[m]':>9}{'[m]':>9}{'[s]':>9}{'[s]':>9}"]
    for p in summary["pairs"] if full else summary["close_pairs"]:
        row = (f"{' - '.join(p['pair'])[:33]:<34}{_m(p['min_distance_3d_m']):>9}{_m(p['min_rn_distance_m']):>9}"
               f"{_m(p['first_along_track_pass_s']):>9}{_m(p['separability_at_s']):>9}")
        if not single:
            pr = p["probabilities"]
            row += (f"{100 * pr['close_approach']['estimate']:>8.2f}%{100 * pr['recontact']['estimate']:>8.3f}%"
                    f"{100 * pr['separability_lost']['estimate']:>9.2f}%")
        lines.append(row)
    lines.append("(min R-N: along the linear trajectory over the window; Eq. (26) of the final ROE in --json)")
    if single:
        lines += ["", "one satellite on the paper's design: the single-satellite study (safesep montecarlo), "
                      "95 % Wilson interval:"]
        for k, v in single["probabilities"].items():
            lines.append(f"  {k:<24}{100 * v['estimate']:>8.3f} %  [{100 * v['ci95'][0]:.3f}, {100 * v['ci95'][1]:.3f}]")
        return "\n".join(lines)
    lines += ["", "whole campaign (any pair), 95 % Wilson interval:"]
    for k, v in summary["campaign"].items():
        lines.append(f"  {k:<24}{100 * v['estimate']:>8.3f} %  [{100 * v['ci95'][0]:.3f}, {100 * v['ci95'][1]:.3f}]")
    return "\n".join(lines + _design_text(summary.get("design")) + _nonlinear_text(summary.get("nonlinear")))


def _design_text(design):
    """The naive and designed sequences side by side (``--design``)."""
    if not design:
        return []
    if "release_span_s" not in design.get("naive", {}):  # the search of up to 12 satellites
        return ["", f"design: any pair violates, naive {100 * design['naive']['any_violation']['estimate']:.3f} %, "
                    f"designed {100 * design['designed']['any_violation']['estimate']:.3f} % ({design['samples']} "
                    f"common samples; times and directions in --json)"]
    rows = [("violating pairs", "violating_pairs"), ("  close approach", "close_approach_pairs"),
            ("  recontact", "recontact_pairs"), ("  separability lost", "separability_lost_pairs"),
            ("  return to the carrier", "carrier_returns"), ("release span [s]", "release_span_s")]
    out = ["", "naive and designed sequences, nominal release (times, directions, speeds in --json):",
           f"  {'':<26}{'naive':>10}{'designed':>10}"]
    out += _side_by_side(design["naive"], design["designed"], [(label, k, ".0f") for label, k in rows])
    out.append(f"  naive: {design['naive']['schedule']}")
    sn, sd = design["naive"].get("separation"), design["designed"].get("separation")
    if sn and sd:
        out += [f"separability at the identification time under the dispersions (closed form; required "
                f"{sd['required_level']:.2f} sigma, P <= {sd['max_probability_per_pair']:g} per pair):"]
        out += _side_by_side(sn, sd, [("pairs below the level", "pairs_below_level", "d"),
                                      ("smallest level [sigma]", "smallest_level", ".2f"),
                                      ("largest P per pair", "largest_p_lost", ".3f"),
                                      ("expected pairs lost", "expected_pairs_lost", ".1f")])
    rn, rd = design["naive"].get("rn_separation"), design["designed"].get("rn_separation")
    if rn and rd:
        out += [f"R-N separation of the relative e/i vectors under the dispersions (closed form; required "
                f"{rd['required_level']:.2f} sigma):"]
        out += _side_by_side(rn, rd, [("pairs within " + format(rd["near_m"], "g") + " m", "pairs_near", "d"),
                                      ("  below the level", "pairs_below_level", "d"),
                                      ("not cleared, below it", "unproven_pairs", "d")])
    f = design.get("feasibility")
    if f:
        out.append(("design FEASIBLE: " if f["status"] == "feasible" else "design INFEASIBLE: ") + f["why"]
                   + ("" if f["status"] == "feasible" else " (the pairs: --json design.feasibility.pairs_below)"))
        out += _advice_text(f.get("advice"))
    return out


def _side_by_side(naive, designed, rows):
    """One line per (label, key, format) of ``rows``: the naive and the designed sequence's values."""
    return [f"  {label:<26}{format(naive[k], fmt):>10}{format(designed[k], fmt):>10}" for label, k, fmt in rows]


def _advice_text(a):
    """The lines of a design's feasibility advice (:func:`safesep.campaign.sequence.feasibility_advice`)."""
    if not a:
        return []
    k, n = a["required_level"], a["satellites"]
    hold = f"holds all {n} satellites at {k:.2f} sigma"
    speed, att = a["largest_speed_sigma_all_fit"], a["largest_attitude_sigma_arcsec_all_fit"]
    return [f"  to be feasible: " + (f"a spring-speed error of at most {speed:.4f}" if speed is not None else
                                     "no spring-speed error") +
            f" (1 sigma; now {a['speed_sigma_now']:g}, the attitude as now) {hold}"
            + ("" if speed is not None else ", not even none"),
            f"  to be feasible: " + (f"an attitude error of at most {att:.0f} arcsec" if att is not None else
                                     "no attitude error") +
            f" (1 sigma; now {a['attitude_sigma_arcsec_now']:g} arcsec, the spring speed as now) {hold}"
            + ("" if att is not None else ", not even none"),
            f"  as now: {a['satellites_fitting_now']} of the {n} satellites fit at {k:.2f} sigma"]


def _nonlinear_text(rows):
    """The truth model's minimum distance of each checked pair beside the linear one (``--nonlinear``)."""
    if not rows:
        return []
    out = ["", f"truth model ({rows[0]['forces']}), nominal and {rows[0]['samples']} draws: minimum 3-D distance [m]",
           f"  {'pair':<32}{'linear':>9}{'truth':>9}{'max |diff|':>11}{'close lin/truth':>16}"]
    for r in rows:
        out.append(f"  {' - '.join(r['pair'])[:31]:<32}{r['nominal_linear_m']:>9.0f}{r['nominal_nonlinear_m']:>9.0f}"
                   f"{r['max_abs_difference_m']:>11.1f}{r['close_approaches_linear']:>8d}/{r['close_approaches_nonlinear']}")
    return out


def nonlinear_pairs(campaign, samples, seed=None, pairs=None):
    """The nonlinear truth (:func:`safesep.campaign.truth.nonlinear_pair_minimum`) of every
    satellite pair (``pairs``: those (i, j), e.g. the close pairs) on the nominal release and the
    Monte Carlo's first ``samples`` draws: linear and nonlinear minimum 3-D distance and the close
    approaches in each model. Carrier pairs are left out (their linear minimum skips the release,
    the propagation's window a half revolution)."""
    import numpy as np

    out = []
    d_min = campaign.min_distance_m()
    n = len(campaign.sats)
    todo = [(i, j) for i in range(1, n + 1) for j in range(i + 1, n + 1)] if pairs is None else \
        [tuple(p) for p in pairs if p[0] > 0]
    for i, j in todo:
        r = nonlinear_pair_minimum(campaign, i, j, samples=samples, seed=seed)
        lin, non = r["linear_m"], r["nonlinear_m"]
        out.append({"pair": r["pair"], "forces": r["forces"], "samples": samples,
                    "nominal_linear_m": float(lin[0]), "nominal_nonlinear_m": float(non[0]),
                    "max_abs_difference_m": float(np.nanmax(np.abs(non - lin))),
                    "close_approaches_linear": int(np.count_nonzero(lin[1:] < d_min)),
                    "close_approaches_nonlinear": int(np.count_nonzero(non[1:] < d_min))})
    return out
