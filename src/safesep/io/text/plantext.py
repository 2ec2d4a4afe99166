"""``safesep plan``: the operations plan as text (issue 33): the timeline in the contacts, the
formation keeping's maneuvers and budget, its limits, per solar scenario, and the
differential-drag alternative. The JSON is :meth:`safesep.operations.plan.OperationsPlan.to_dict`.

>>> hours(5400.0), hours(None)
('1.50 h', '-')
"""

from __future__ import annotations

import textwrap

__all__ = ["plan_text", "plan_problems", "hours", "timeline_rows"]


def hours(s):
    """Seconds as hours with two decimals, or "-"."""
    return "-" if s is None else f"{s / 3600.0:.2f} h"


def _hm(text):
    """An ISO UTC text without its date and milliseconds ("-" for None)."""
    return "-" if text is None else text[11:19]


def _contact(c):
    return "-" if c is None else f"{c['station']} {_hm(c['start'])}-{_hm(c['end'])}"


def timeline_rows(d):
    """Rows (lists of text) of the timeline of ``safesep plan --json``'s dict ``d``."""
    rows = []
    for e in d["timeline"]:
        end = "" if e["end"] == e["start"] else e["end"][11:23]
        ok = {True: "in time", False: "TOO LATE", None: ""}[e["recoverable_in_time"]]
        deadline = (f"{hours(e['deadline_s'])} ({e['deadline_what']})" if e["deadline_s"] is not None else
                    ("pending (issue 30)" if e["deadline_what"].startswith("pending") else "-"))
        rows.append([e["event"], e["start"][:19], end[:8], _contact(e["contact"]), e["commanded"], _contact(e["uplink"]),
                     _hm(e["command_ready"]) if e["command_ready"] else "-", deadline,
                     f"{hours(e['reaction_time_s'])} {ok}".strip() if e["reaction_time_s"] is not None else "-",
                     "-" if e["dv_m_s"] is None else f"{e['dv_m_s']:.4f}"])
    return rows


#: Width of the plan's prose lines (its tables are as wide as their columns).
WIDTH = 110


def _wrap(text, indent=""):
    return textwrap.fill(text, WIDTH, initial_indent=indent, subsequent_indent=indent + "  ")


def _table(head, rows):
    width = [max(len(str(r[i])) for r in [head] + rows) for i in range(len(head))]
    return "\n".join("  ".join(str(x).ljust(w) for x, w in zip(r, width)).rstrip() for r in [head] + rows)


def _num(x, digits=4):
    return "-" if x is None else f"{x:.{digits}f}"


def _budget(fk):
    lines = [f"Δv: acquisition {fk['dv_acquisition_m_s']:.4f} m/s, formation keeping {fk['dv_formation_keeping_m_s']:.4f} m/s "
             f"over {fk['days']:g} d = {_num(fk['dv_per_day_m_s'])} m/s per day (total {fk['dv_total_m_s']:.4f} m/s)",
             f"why: differential drag takes {_num(fk['drag_decay_measured_m_per_rad'])} m of a da per radian on the truth "
             f"model (rho a^2 dB = {fk['drag_scale_m_per_rad']:.4f} m/rad, Eq. 25); giving it back costs 0.5 rho dB v^2 = "
             f"{fk['dv_per_day_closed_form_m_s']:.4f} m/s per day (closed form), {_num(fk['dv_per_day_drag_measured_m_s'])} "
             f"from the measured decay; a full bounce cycle of the plan spends {_num(fk['dv_per_day_cycle_m_s'])} m/s per day"]
    ok = {True: "inside", False: "OUTSIDE"}
    lines.append(f"limits over the formation phase: a dlambda {_num(fk['adlambda_min_m'], 0)}..{_num(fk['adlambda_max_m'], 0)} m "
                 f"(Table 2: {fk['table2_adlambda_m'][0]:g}..{fk['table2_adlambda_m'][1]:g} m, {ok[fk['inside_table2']]}); "
                 f"largest distance {_num(fk['max_distance_m'], 0)} m (camera range {fk['camera_range_m']:g} m, "
                 f"{ok[fk['inside_camera_range']]}); smallest R-N distance from burn 2 {fk['min_rn_distance_m']:.0f} m "
                 f"(limit {fk['min_rn_limit_m']:g} m, {'passively safe' if fk['passively_safe'] else 'NOT passively safe'})")
    return [_wrap(line, "  ") for line in lines]


def plan_problems(d):
    """What fails in the plan of ``d`` (one line each; empty when the plan holds)."""
    out = []
    fk = d["formation_keeping"]
    if not fk["holds"]:
        out.append("the formation leaves its limits on the truth model (formation_keeping.holds = false)")
    late = [e["event"] for e in d["timeline"] if e["recoverable_in_time"] is False]
    if late:
        out.append(f"a failure of {', '.join(late)} cannot be recovered before its deadline (on-board response needed)")
    return out


def plan_text(plan):
    """The text of ``safesep plan`` for an :class:`safesep.operations.plan.OperationsPlan`."""
    d = plan.to_dict()
    ops = plan.mission.operations
    fk = d["formation_keeping"]
    out = [_wrap(f"Operations plan of {d['mission']}: release {d['release']} UTC, formation keeping {d['days']:g} d "
                 f"from {fk['formation_start'] or '(the band is not reached)'} to {d['end']} UTC"),
           _wrap(f"command lead time {ops.command_lead_time_s:g} s ({ops.command_lead_source}); tracking by "
                 f"{ops.tracking_station.name}: {ops.od_passes} passes at least {ops.od_pass_spacing_s / 3600.0:g} h "
                 f"apart and {ops.od_processing_s / 3600.0:g} h of processing per orbit determination; third maneuver "
                 f"at {d['third_maneuver_time']}"),
           "", "Timeline (UTC; contact = the ground contact the event falls in; uplink = the contact its command goes up in)",
           _table(["event", "start", "end", "contact", "commanded", "uplink", "ready", "deadline after it", "reaction",
                   "Δv [m/s]"], timeline_rows(d))]
    out += [_wrap(f"{e['event']}: no recovery from the ground restores the limits for {'; '.join(e['no_recovery'])}: "
                  "an on-board response (safesep contingency)", "  ") for e in d["timeline"] if e["no_recovery"]]
    out += ["", _wrap(f"Formation keeping on the truth model (both bodies, J2, drag on each), the band "
                     f"{fk['maneuvers'][0]['target_band_m'][0]:.0f}..{fk['maneuvers'][0]['target_band_m'][1]:.0f} m of "
                     f"a dlambda (Table 2 and the camera's range, {ops.along_track_margin_m:g} m inside):")]
    rows = [[x["label"], x["start"][:19], f"{x['dv_m_s']:.4f}", f"{x['ada_before_m']:.1f} -> {x['ada_target_m']:.1f}",
             f"{x['adlambda_before_m']:.0f}", x["kind"], x["trigger"], x["phase"]] for x in fk["maneuvers"]]
    out += [_table(["maneuver", "first burn (UTC)", "Δv [m/s]", "a da [m]", "a dlambda [m]", "kind", "when",
                    "phase"], rows)] + _budget(fk)
    if d["solar_scenarios"]:
        out += ["", _wrap(f"Per solar scenario ({d['solar_scenarios_source']}; NRLMSIS 2.1 orbit average, the same "
                          "third maneuver time):")]
        rows = [[s["name"], f"{s['density_kg_m3']:.3g}", _num(s["dv_per_day_m_s"]), _num(s["dv_per_day_closed_form_m_s"]),
                 _num(s["dv_per_day_cycle_m_s"]), f"{s['dv_acquisition_m_s']:.4f}", str(len(s["maneuvers"]) - 1),
                 f"{_num(s['adlambda_min_m'], 0)}..{_num(s['adlambda_max_m'], 0)}", "yes" if s["holds"] else "NO"]
                for s in d["solar_scenarios"]]
        out.append(_table(["scenario", "rho [kg/m^3]", "Δv/day", "closed form", "full cycle", "acquisition Δv",
                           "later maneuvers", "a dlambda [m]", "holds"], rows))
    alt = d["differential_drag_alternative"]
    out += ["", _wrap("Differential drag by the carrier's attitude: " + (alt.get("statement") or
                                                                         f"not assessed ({alt.get('why')})"))]
    if alt.get("cheaper"):
        out.append(f"cheaper: {alt['cheaper']}")
    problems = plan_problems(d)
    on_board = any(e["no_recovery"] for e in d["timeline"])
    out += [""] + ([_wrap(f"PLAN FAILS: {p}") for p in problems] if problems else [
        _wrap("the plan holds: the formation stays inside its limits and every failure with a recovery from the ground "
              "has it in time" + (" (the cases above need an on-board response)" if on_board else ""))])
    return "\n".join(out)
