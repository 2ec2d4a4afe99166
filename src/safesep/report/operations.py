"""The report's Operations section (issue 33): the timeline of the release in the ground
contacts (a Gantt-style figure of the contacts, the tracking passes, the burns and the
deadlines), the formation's mean a dlambda against time with Table 2's band, and the Δv budget
per solar scenario, from the mission's operations plan (:mod:`safesep.operations.plan`, the
same object the CCSDS files take). The data go into ``summary["sections"]["operations"]`` and
the body is ``templates/section_operations.html``.

>>> sorted(OPERATIONS_FIGURES)
['operations_adlambda', 'operations_gantt']
"""

from __future__ import annotations

import matplotlib
import matplotlib.patches
import numpy as np

from ..io.text.plantext import plan_problems
from .figurestyle import GREY, LABEL, LIMIT, STYLE, VISIBILITY, WINDOW, _figure

__all__ = ["operations_section", "figure_gantt", "figure_adlambda", "OPERATIONS_FIGURES", "OPERATIONS_TITLE",
           "not_planned_section"]

OPERATIONS_TITLE = "Operations: the timeline in the contacts and formation keeping"

#: Figures of the section: file stem -> title.
OPERATIONS_FIGURES = {"operations_gantt": "Operations: contacts, burns and deadlines",
                      "operations_adlambda": "Operations: the formation's aδλ against time and its band"}

#: Every how many nodes the series of a dlambda goes into the summary.
_SERIES_EVERY = 4
_H = 3600.0


def not_planned_section(why):
    """The section of a mission without an operations plan: why (the first value it lacks)."""
    return {"title": OPERATIONS_TITLE, "planned": False, "why": why}


def operations_section(plan):
    """(``summary["sections"]["operations"]`` data, ``{stem: (Figure, caption)}``) of the
    :class:`safesep.operations.plan.OperationsPlan` ``plan``."""
    d = plan.to_dict()
    run = plan.run
    k = slice(None, None, _SERIES_EVERY)
    t0 = plan.t_release_s
    d.update(title=OPERATIONS_TITLE, planned=True, problems=plan_problems(d),
             series={"t_h": [float(x) for x in (t0 + run.t_s[k]) / _H],
                     "adlambda_m": [float(x) for x in run.roe_m[1, k]],
                     "distance_m": [float(x) for x in run.distance_m[k]]},
             release_h=t0 / _H, formation_h=[None if run.t_in_s is None else (t0 + run.t_in_s) / _H,
                                             (t0 + run.t_end_s) / _H])
    d.pop("contacts")
    d.pop("tracking_passes")
    fk = d["formation_keeping"]
    cap_g = (f"Hours after the mission epoch {d['epoch']} UTC. Rows: the contacts of each ground station and the passes of "
             f"the tracking station {plan.mission.operations.tracking_station.name} (bars; framed: the first pass that "
             f"tells the bodies apart), the release and burn 2 "
             f"(markers), the orbit determination and each double burn (bars from the first to the second burn; filled: "
             f"commanded from the ground in a contact, hatched: time-tagged on board), and each event's failure deadline "
             f"(red tick, joined to its event); the command lead time is {plan.mission.operations.command_lead_time_s:g} s.")
    cap_a = (f"Mean aδλ of the deployed satellite (truth model: both bodies, J2, drag on each) from the release to the "
             f"plan's end; shaded green: Table 2's window {fk['table2_adlambda_m'][0]:g}–{fk['table2_adlambda_m'][1]:g} m; "
             f"dashed: the band formation keeping aims at (the camera's range and a margin of "
             f"{plan.mission.operations.along_track_margin_m:g} m); grey: the formation phase of {plan.days:g} d; "
             f"vertical lines: the maneuvers. Over the phase aδλ stays in {fk['adlambda_min_m']:.0f}–"
             f"{fk['adlambda_max_m']:.0f} m at {fk['dv_per_day_m_s']:.4f} m/s per day."
             if fk["adlambda_min_m"] is not None else "The formation does not reach the band within the plan.")
    return d, {"operations_gantt": (figure_gantt(d, plan), cap_g), "operations_adlambda": (figure_adlambda(d), cap_a)}


def _bars(ax, y, spans, **kw):
    ax.broken_barh([(a, max(b - a, 0.05)) for a, b in spans], (y - 0.3, 0.6), **kw)


def figure_gantt(d, plan):
    """Contacts, tracking passes, events and deadlines against hours after the epoch."""
    stations = sorted({c.station for c in plan.contacts})
    rows = stations + [f"{plan.mission.operations.tracking_station.name} (tracking)", "release, burn 2",
                       "orbit determination", "maneuvers"]
    with matplotlib.rc_context(STYLE):
        fig = _figure(3.6)
        ax = fig.subplots()
        for j, s in enumerate(stations):
            _bars(ax, j, [(c.start_s / _H, c.end_s / _H) for c in plan.contacts if c.station == s], color=VISIBILITY)
        _bars(ax, len(stations), [(c.start_s / _H, c.end_s / _H) for c in plan.passes], color=WINDOW)
        y_ev = {"release": len(stations) + 1, "burn": len(stations) + 1, "tracking": len(stations),
                "orbit determination": len(stations) + 2, "maneuver": len(stations) + 3}
        for e in d["timeline"]:
            y = y_ev[e["kind"]]
            a, b = e["start_s"] / _H, e["end_s"] / _H
            if e["kind"] in ("release", "burn"):
                ax.plot([a], [y], "D" if e["kind"] == "release" else "o", color="k", ms=5)
            elif e["kind"] == "tracking":  # the first pass that tells the bodies apart: framed
                ax.add_patch(matplotlib.patches.Rectangle((a - 0.4, y - 0.42), b - a + 0.8, 0.84, fill=False,
                                                          edgecolor="k", lw=1.0))
            else:
                _bars(ax, y, [(a, b)], facecolor="k" if e["commanded"] == "ground" else "white", edgecolor="k",
                      hatch=None if e["commanded"] == "ground" else "////")
            if e["deadline_s"] is not None:
                t_dl = a + e["deadline_s"] / _H
                ax.plot([a, t_dl], [y + 0.38] * 2, color=LIMIT, lw=0.8, ls=":")
                ax.plot([t_dl], [y + 0.38], "|", color=LIMIT, ms=9, mew=1.6)
        ax.set_yticks(range(len(rows)), rows)
        ax.set_ylim(-0.7, len(rows) - 0.3)
        ax.invert_yaxis()
        ax.set_xlim(0.0, (plan.t_release_s + plan.end_s) / _H + 1.0)
        ax.set_xlabel("hours after the mission epoch")
        ax.set_title("timeline: contacts, tracking, burns (filled: ground, hatched: time-tagged), deadlines (red)")
    return fig


def figure_adlambda(d):
    """The mean a dlambda of the plan against hours after the epoch, with the bands and the maneuvers."""
    fk = d["formation_keeping"]
    s = d["series"]
    lo, hi = fk["table2_adlambda_m"]
    sign = 1.0 if np.nanmedian(s["adlambda_m"]) >= 0.0 else -1.0
    with matplotlib.rc_context(STYLE):
        fig = _figure(3.4)
        ax = fig.subplots()
        ax.axhspan(sign * lo, sign * hi, color=WINDOW, alpha=0.15, lw=0, label="Table 2's window")
        band = fk["maneuvers"][0]["target_band_m"] if fk["maneuvers"] else None
        if band:
            for b in band:
                ax.axhline(b, color=WINDOW, ls="--", lw=0.9)
        f0, f1 = d["formation_h"]
        if f0 is not None:
            ax.axvspan(f0, f1, color=GREY, alpha=0.15, lw=0, label=f"formation keeping, {d['days']:g} d")
        ax.plot(s["t_h"], s["adlambda_m"], color="k", lw=1.0, label=f"mean {LABEL['adlambda']} (truth model)")
        for m in fk["maneuvers"]:
            ax.axvline(d["release_h"] + m["t_after_release_s"] / _H, color=LIMIT, lw=0.8, alpha=0.7)
        ax.set_ylim(0.0 if sign > 0 else None, None)
        ax.set_xlabel("hours after the mission epoch")
        ax.set_ylabel(f"{LABEL['adlambda']} [m]")
        ax.set_title("the formation's mean along-track separation; red: maneuvers")
        ax.legend(loc="upper right")
    return fig
