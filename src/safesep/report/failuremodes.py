"""``safesep contingency``: the failure modes, the recontact at release and the third
maneuver of a mission (issue 23) as one JSON object, a text table, and the report's
"Failure modes" section (``summary["sections"]["failure_modes"]``, the same numbers in
``summary["failure_modes"]``, ``templates/section_failure_modes.html``).

>>> row = {"mode": "burn2_missed", "label": "burn 2 missed", "min_distance_3d_m": 2789.6, "min_rn_distance_m": 5.9,
...        "first_below_limit_s": 11268.0, "status": "unsafe"}
>>> print(table_text([row], 150.0).splitlines()[-1])
burn 2 missed                                           2789.6         5.9        3.13 h  unsafe
"""

from __future__ import annotations

import numpy as np

from ..studies.failures.failuremodes import FailureModesResult, mode_cases, propagate_case
from ..studies.failures.recovery import mode_risk, mode_samples, recovery, recovery_memo
from ..mission.schema import Mission
from ..mission.files import default_mission
from ..truth.nonlinear import NonlinearModel
from ..studies.failures.recontact import release_recontact
from ..studies.failures.thirdburn import third_maneuver

__all__ = ["analyse_failure_modes", "table_text", "failure_modes_text", "failure_modes_section", "figure_separation"]


def _rows(fm_result, e24_s):
    rows = []
    for c in fm_result.cases:
        below = c.first_below_limit_s
        rows.append({"mode": c.case.mode, "label": c.case.label, "parameters": c.case.parameters,
                     "probability_of_occurrence": c.case.probability,
                     "min_distance_3d_m": c.min_distance_3d_m, "t_min_distance_3d_s": c.t_min_distance_3d_s,
                     "min_rn_distance_m": c.min_rn_distance_m, "t_min_rn_distance_s": c.t_min_rn_distance_s,
                     "first_below_limit_s": below, "formation_lost": c.formation_lost,
                     "t_formation_lost_s": c.t_formation_lost_s, "status": c.status, "reason": c.reason,
                     "along_track_at_first_below_m": c.along_track_at_below_m,
                     "passively_safe_for_s": fm_result.window_days * 86400.0 if below is None else below,
                     "passively_safe_until_e24": below is None or below > e24_s,
                     "dispersed": c.dispersed,
                     # P(mode) x the 95 % upper bound of P(recontact | mode), where the mission gives P(mode).
                     "recontact_risk_upper_95": (c.case.probability * c.dispersed["recontact"]["ci95"][1]
                                                 if c.case.probability is not None and "recontact" in c.dispersed
                                                 else None)})
    return rows


def _contacts_s(mission):
    """Starts of the ground contacts [s from the release] over ``operations.contact_days``."""
    if not mission.ground_station:
        return []
    from ..dynamics.contacts import ground_contacts
    from ..dynamics.propagation import carrier_release_time_s

    t_rel = carrier_release_time_s(mission)
    days = min(30.0, mission.operations.contact_days + t_rel / 86400.0)
    return [c.start_s - t_rel for c in ground_contacts(mission, days) if c.start_s >= t_rel]


def _mode_status(row):
    """safe, or for an unsafe mode: recoverable in time, needs an on-board response, no recovery."""
    rec = row["recovery"]
    if rec is None:
        return "safe" if row["status"] != "unsafe" else "no recovery"
    if rec["deadline_s"] is None:
        return "no recovery"
    return "recoverable in time" if rec["in_time"] else "needs an on-board response"


#: Threads that propagate and judge the failure-mode cases side by side: the propagation's kernels
#: and the events' (numba, nogil) release the GIL, each case is independent of the others (the same
#: numbers in any order).
CASE_THREADS = 2


def _propagate_cases(mission, nm, samples, seed):
    """Every case of :func:`safesep.studies.failures.failuremodes.mode_cases`, propagated
    (:func:`propagate_case`) in :data:`CASE_THREADS` threads, in order."""
    from concurrent.futures import ThreadPoolExecutor

    def one(c):
        return propagate_case(mission, nm, c, mode_samples(mission, c.probability) if samples is None else int(samples),
                              seed, nm.p_m_s)

    cases = mode_cases(mission, nm)
    with ThreadPoolExecutor(max_workers=max(1, min(CASE_THREADS, len(cases))),
                            thread_name_prefix="safesep-failure-modes") as ex:
        return list(ex.map(one, cases))


def analyse_failure_modes(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None, design=None, model=None):
    """The whole analysis as plain JSON data, and the results of the failure modes (for the
    figure) and of the third maneuver; ``design``: the mission's, if already made; ``model``: the
    mission's truth model (:attr:`safesep.studies.study.Study.truth_model`), if already made. Each mode's
    dispersed samples: ``samples`` if given, else sized by its probability
    (:func:`safesep.studies.failures.recovery.mode_samples`)."""
    mission = default_mission() if mission is None else mission
    nm = NonlinearModel.from_mission(mission, "j2+drag", p_m_s, design=design) if model is None else model
    fmc = mission.failure_modes
    cases = _propagate_cases(mission, nm, samples, seed)
    fm = FailureModesResult(mission.name, fmc.window_days, mission.constraints.min_rn_distance_m, nm.p_m_s, nm.t2_s,
                            nm.period_s, cases)
    n = fmc.samples if samples is None else int(samples)
    tm = third_maneuver(mission, seed=seed, model=nm)
    rows = _rows(fm, nm.te24_s)
    contacts = _contacts_s(mission)
    t3 = tm.to_dict()["time_after_release_s"]
    memo = recovery_memo()  # the restoring arcs neighbouring modes' recoveries share
    for row, c in zip(rows, fm.cases):
        row["recovery"] = recovery(mission, nm, c.case, c, contacts, t3, memo)
        row["risk"] = mode_risk(mission, c.case, c)
        row["mode_status"] = _mode_status(row)
        row["worst_release"] = _worst(c)
    data = {
        "mission": mission.name, "window_days": fm.window_days, "limit_m": fm.limit_m, "p_m_s": fm.p_m_s,
        "burn2_s": nm.t2_s, "e24_s": nm.te24_s, "period_s": nm.period_s, "forces": "j2+drag",
        "samples_per_case": n,
        "definitions": {
            "min_distance_3d_m": "smallest 3-D distance from half a revolution after the release to the window's end",
            "min_rn_distance_m": "smallest curvilinear R-N distance from the planned burn 2 to the window's end",
            "first_below_limit_s": "first time [s from release] the R-N distance is below limit_m after the planned "
                                   "burn 2 (null if never): the end of passive safety",
            "status": "unsafe: 3-D distance below limit_m, or passive safety lost before the formation; "
                      "formation-lost: evaporation or overtaking first; safe: neither within the window "
                      "(no case has the third maneuver)",
            "dispersed": "over samples_per_case releases dispersed as the Monte Carlo's: recontact = minimum "
                         "3-D distance below the combined hard-body radius, Wilson 95 % interval"},
        "modes": rows,
        "unsafe_modes": sorted({r["mode"] for r in rows if r["status"] == "unsafe"}),
        "unrecovered": [r["label"] for r in rows if r["mode_status"] in ("no recovery", "needs an on-board response")],
        "not_assessed": [r["label"] for r in rows if not r["risk"]["assessed"]],
        "contacts_s": contacts[:40], "stations": [g.name for g in mission.ground_station],
        "passively_safe_modes": sorted({r["mode"] for r in rows if r["first_below_limit_s"] is None}),
        "recontact_at_release": release_recontact(mission, nm, n, seed),
        "third_maneuver": {k: v for k, v in tm.to_dict().items() if k != "series"},
    }
    return data, fm, tm


def _worst(c):
    """The worst dispersed release of a case: its smallest 3-D distance [m]."""
    d = c.dispersed
    return {"min_distance_3d_m": d.get("min_distance_3d_m_smallest"), "samples": d.get("samples", 0)}


def _hours(t_s):
    return "never" if t_s is None else f"{t_s / 3600.0:.2f} h"


def table_text(rows, limit_m):
    """The failure-mode table as text (min 3-D, min R-N [m], first time below the limit, verdict)."""
    head = f"{'mode':48s} {'min 3-D [m]':>13s} {'min R-N [m]':>11s} {'below ' + format(limit_m, 'g') + ' m':>13s}  verdict"
    lines = [head]
    for r in rows:
        lines.append(f"{r['label'][:48]:48s} {r['min_distance_3d_m']:13.1f} {r['min_rn_distance_m']:11.1f} "
                     f"{_hours(r['first_below_limit_s']):>13s}  {r['status']}")
    return "\n".join(lines)


def failure_modes_text(data):
    """The text of ``safesep contingency``: the table of the modes, the recontact at release and the
    third maneuver of :func:`analyse_failure_modes`'s ``data``."""
    tm, rc = data["third_maneuver"], data["recontact_at_release"]
    lines = [f"Failure modes of {data['mission']}: {data['window_days']:g} days, J2 + drag, "
             f"|p| = {data['p_m_s']:g} m/s, {data['samples_per_case']} dispersed samples per case",
             table_text(data["modes"], data["limit_m"]), "",
             f"unsafe: {', '.join(data['unsafe_modes']) or 'none'}",
             *[f"  {r['label']}: {r['reason']}" for r in data["modes"] if r["status"] != "safe"],
             f"recontact at release (offset {rc['offset_rtn_m']} m): nominal near field "
             f"{rc['nominal']['near_field_min_m']:.3f} m, return {rc['nominal']['min_distance_m']:.1f} m; "
             f"{rc['recontacts']} of {rc['samples']} dispersed releases within {rc['hard_body_radius_m']:.3f} m",
             f"third maneuver at {tm['time_after_release_s'] / 3600:.2f} h: dv {tm['dv_total_m_s']:.4f} m/s, drift "
             f"{tm['drift_before_m_rev']:.1f} -> {tm['drift_after_m_rev']:.1f} m/orbit; passive safety ends "
             f"{_hours(tm['without']['first_below_limit_s'])} without, {_hours(tm['with']['first_below_limit_s'])} with"]
    return "\n".join(lines)


#: The distance axis of :func:`figure_separation` [m] (log scale; the distances are drawn at least its floor).
SEPARATION_YLIM_M = (1e-1, 2e5)


#: The margins and gaps of :func:`figure_separation` [in]: left, right, bottom, top, between columns,
#: between rows (what ``tight_layout`` found for its 6-point labels and titles, set without its pass).
SEPARATION_LAYOUT_IN = (0.701, 0.150, 0.584, 0.303, 0.199, 0.363)


def _fixed_layout(fig, rows, cols):
    """The subplot parameters of :data:`SEPARATION_LAYOUT_IN` for a figure of ``rows`` x ``cols`` panels."""
    left, right, bottom, top, wgap, hgap = SEPARATION_LAYOUT_IN
    w_in, h_in = fig.get_size_inches()
    ax_w = (w_in - left - right - (cols - 1) * wgap) / cols
    ax_h = (h_in - bottom - top - (rows - 1) * hgap) / rows
    fig.subplots_adjust(left=left / w_in, right=1.0 - right / w_in, bottom=bottom / h_in, top=1.0 - top / h_in,
                        wspace=wgap / ax_w, hspace=hgap / ax_h)


def figure_separation(fm_result, path=None):
    """Figure: small multiples, one panel per case: 3-D (black) and R-N (blue) distance of the
    undispersed release against time, log scale, with the limit (red). Every panel has the same
    limits, set on each (axes shared by 26 panels cost matplotlib a pass over all of them per
    axis and tick: a second per save); the time labels on the lowest panel of each column, the
    distance labels on the first column; margins fixed in inches (:data:`SEPARATION_LAYOUT_IN`)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    cases = fm_result.cases
    cols = 4
    rows = max(1, -(-len(cases) // cols))
    fig = Figure(figsize=(8.0, 1.35 * rows + 0.6))
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    lo, hi = SEPARATION_YLIM_M
    t_day = [np.asarray(c.series["t_day"][1:], dtype=float) for c in cases]
    x0 = min((float(t[0]) for t in t_day if t.size), default=0.0)
    x1 = max((float(t[-1]) for t in t_day if t.size), default=1.0)
    pad = 0.05 * (x1 - x0)  # matplotlib's default margin of the data's range
    for k, (ax, c, t) in enumerate(zip(axes, cases, t_day)):
        s = c.series
        ax.semilogy(t, np.maximum(s["d3_m"][1:], lo), lw=0.7, color="k")
        ax.semilogy(t, np.maximum(s["rn_m"][1:], lo), lw=0.7, color="#2471a3")
        ax.axhline(fm_result.limit_m, color="red", lw=0.8, ls="--")
        ax.set_title(f"{c.case.label[:34]}: {c.status}", fontsize=6)
        ax.tick_params(labelsize=6, labelleft=k % cols == 0, labelbottom=k + cols >= len(cases))
        ax.grid(True, which="major", alpha=0.3)
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(lo, hi)
    for ax in axes[len(cases):]:
        ax.set_visible(False)
    fig.supxlabel("time from the release [day]", fontsize=7)
    fig.supylabel("distance [m]: 3-D (black), R–N (blue)", fontsize=7)
    _fixed_layout(fig, rows, cols)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def failure_modes_section(mission, samples, seed, design=None, model=None):
    """The report's section: (data, {stem: (Figure, caption)}); ``model`` the mission's truth model."""
    data, fm, _ = analyse_failure_modes(mission, samples=samples, seed=seed, design=design, model=model)
    data["title"] = "Failure modes and recovery"
    cap = (f"Distance between the bodies against time, one panel per failure-mode case (undispersed release, J2 and "
           f"drag, {data['window_days']:g} days, no third maneuver, no recovery): 3-D (black) and R–N (blue), with the "
           f"limit {data['limit_m']:g} m (red).")
    return data, {"failure_modes_separation": (figure_separation(fm), cap)}


def apply_failure_modes(summary, data):
    """The verdict of ``summary`` with the failure modes ``data`` (:func:`analyse_failure_modes`):
    ``verdict["failure_modes"]`` (per mode: its probability or null with "not assessed", the
    conditional and combined risk with intervals, the recovery with its deadline and the reaction
    time, its status), a reason per mode whose combined risk fails without a recovery in time,
    and the status line's note on the modes not assessed and those needing an on-board response."""
    v = summary["verdict"]
    out = []
    for r in data["modes"]:
        risk, rec = r["risk"], r["recovery"]
        out.append({"mode": r["mode"], "label": r["label"], "probability_of_occurrence": risk["probability_of_occurrence"],
                    "probability_source": risk["probability_source"],
                    "assessment": "assessed" if risk["assessed"] else "not assessed", "samples": risk["samples"],
                    "conditional": risk["conditional"], "combined": risk["combined"], "risk_status": risk["status"],
                    "recovery": None if rec is None else {k: rec.get(k) for k in (
                        "action", "deadline_s", "earliest_s", "reaction_time_s", "next_contact_s", "failure_s",
                        "in_time", "on_board_response", "deadline_at_search_end")},
                    "status": r["mode_status"], "undispersed_status": r["status"],
                    "min_distance_3d_m": r["min_distance_3d_m"], "worst_release": r["worst_release"]})
        if risk["status"] == "FAIL" and r["mode_status"] != "recoverable in time":
            v["reasons"].append(f"failure mode '{r['label']}': combined risk P(mode) x P(unsafe | mode) above the "
                                f"threshold and {r['mode_status']}")
    v["failure_modes"] = out
    na = [m for m in out if m["assessment"] == "not assessed"]
    onboard = [m for m in out if m["status"] in ("needs an on-board response", "no recovery")]
    notes = []
    if na:
        notes.append(f"{len(na)} of {len(out)} failure modes not assessed (no probability of occurrence in the "
                     "mission file)")
    if onboard:
        notes.append(f"{len(onboard)} unsafe without a recovery the ground can command in time")
    v["status_note"] = "; ".join(notes) or None
    if v["reasons"]:
        v["status"] = "FAIL"
    return summary


def passive_safety_horizon(data, horizon_section):
    """ONE passive-safety horizon (issue 30): the truth model's, the nominal release's R-N distance
    first below the limit after burn 2 without the third maneuver; Eq. (26)'s (the paper's linear
    figure, J2 STM) beside it with the difference [s after burn 2]."""
    nominal = next((r for r in data["modes"] if r["mode"] == "nominal_no_third_maneuver"), None)
    below = None if nominal is None else nominal["first_below_limit_s"]
    truth = None if below is None else below - data["burn2_s"]
    eq26 = None if horizon_section is None or horizon_section.get("nominal_safety_days") is None else \
        86400.0 * horizon_section["nominal_safety_days"]
    return {"truth_s_after_burn2": truth, "truth_from_release_s": below, "model": "nonlinear",
            "eq26_s_after_burn2": eq26, "difference_s": None if truth is None or eq26 is None else eq26 - truth,
            "definition": "the nominal release's R-N distance along the truth trajectory (J2, drag on both bodies) "
                          "first below constraints.min_rn_distance_m after burn 2, without the third maneuver"}
