"""The report's section on solar activity (issue 26): for each scenario of ``[solar_scenarios]``
(:mod:`safesep.studies.envelopes.solar`) its indices, its orbit-averaged density and the Monte Carlo's
probabilities of the acceptance events with their 95 % intervals, the risk at the mission's p
and the p of the smallest risk, next to the mission's own run; the data go into
``summary["sections"]["solar"]`` and the body is ``templates/section_solar.html``.

>>> sorted(SOLAR_FIGURES)
['solar_risk']
"""

from __future__ import annotations

import matplotlib
import numpy as np

from ..io.numfmt import fmt_num
from ..studies.envelopes.solar import run_row
from .figurestyle import LIMIT, STYLE, _figure

__all__ = ["solar_section", "figure_solar", "SOLAR_FIGURES", "SOLAR_TITLE", "SKIPPED_NO_DRAG"]

#: Figures of the section: file stem -> title.
SOLAR_FIGURES = {"solar_risk": "Solar activity: event probabilities and risk per scenario"}

SOLAR_TITLE = "Solar activity: the risks per scenario"

#: In place of the runs when the mission's drag is off (``--no-drag``): no density to vary.
SKIPPED_NO_DRAG = ("The solar-activity scenarios were not run: differential drag is off ([drag] enabled = false or "
                   "--no-drag), so the density they vary does not enter the runs.")

#: The events of the section's table, in its order (each with its interval).
SHOWN_EVENTS = ("approach_e2", "evaporation_e24", "radar_lost_e24", "overtaken_e24", "visibility_e2",
                "rn_distance_below_min_e2")


def _indices(mission):
    """The mission's own indices where its ``[drag]`` section has them (NRLMSIS), else None each."""
    d = mission.drag
    return {k: (float(getattr(d, k)) if getattr(d, k, None) is not None else None) for k in ("f107_sfu", "f107a_sfu", "ap")}


def solar_section(bundle, solar):
    """(``summary["sections"]["solar"]`` data, ``{stem: (Figure, caption)}``) of the paired
    scenario runs ``solar`` (:class:`safesep.studies.envelopes.solar.SolarStudy`) of ``bundle``'s
    mission (:class:`safesep.studies.pipeline.RunBundle`; its nominal run is the reference), or
    the section that says why they were not run when ``solar`` is that reason (a string)."""
    m = bundle.mission
    if isinstance(solar, str):
        return {"title": SOLAR_TITLE, "skipped": solar}, {}
    grid = [float(x) for x in bundle.sweep.grid_m_s]
    reference = {"name": "the mission's", "kind": "mission", "weight": 1.0, **_indices(m),
                 **run_row(m, bundle.nominal, m.drag.density_kg_m3)}
    rows = []
    for r in solar.runs:
        s = r.scenario
        rows.append({"name": s.name, "kind": s.kind, "weight": s.weight, "f107_sfu": s.f107_sfu,
                     "f107a_sfu": s.f107a_sfu, "ap": s.ap, **run_row(r.case.mission, r.run, r.density_kg_m3)})
    dist = m.solar_scenarios.f107_lognormal
    data = {"title": SOLAR_TITLE, "samples": solar.samples, "seed": solar.seed, "p_m_s": float(m.montecarlo.p_m_s),
            "p_grid_m_s": grid, "evaporation_weight": float(m.montecarlo.evaporation_weight),
            "events": list(SHOWN_EVENTS), "reference": reference, "scenarios": rows, "skipped": None,
            "density_source": "NRLMSIS 2.1 (pymsis), averaged over one revolution of the carrier at the release",
            "presets_source": "ECSS-E-ST-10-04C (2008), Table 6-3: long-term low, moderate (mean) and high activity",
            "lognormal": None if dist is None else {**dist.model_dump(), "probabilities": solar.mixture()}}
    cap = (f"Left: P(approach) at E2 and P(evaporation) at E24 at the mission's |p| = {fmt_num(m.montecarlo.p_m_s)} "
           f"m/s per scenario (first the mission's own run), 95 % Wilson intervals, zero estimates on the lower edge; "
           f"right: the risk P(approach) + {fmt_num(m.montecarlo.evaporation_weight)} P(evaporation) "
           f"against |p| per scenario, its minimum marked. {solar.samples} paired samples (seed {solar.seed}): the "
           f"same draws in every scenario, so the differences are the density's alone.")
    return data, {"solar_risk": (figure_solar(data), cap)}


def figure_solar(data):
    """The section's figure from its data: the two acceptance events' probabilities per
    scenario (log scale, zero estimates on the lower edge), and each scenario's risk over the
    p grid."""
    rows = [data["reference"]] + data["scenarios"]
    samples = int(data["samples"])
    floor = 0.3 / samples
    with matplotlib.rc_context(STYLE):
        fig = _figure(4.8)
        ax_ev, ax_p = fig.subplots(1, 2)
        x = np.arange(len(rows), dtype=float)
        for event, color, label, dx in (("approach_e2", "#2471a3", "P(approach), E2", -0.12),
                                        ("evaporation_e24", "#ca6f1e", "P(evaporation), E24", 0.12)):
            est = np.array([r["probabilities"][event]["estimate"] for r in rows])
            lo = np.array([r["probabilities"][event]["ci95"][0] for r in rows])
            hi = np.array([r["probabilities"][event]["ci95"][1] for r in rows])
            y = np.maximum(est, floor)
            ax_ev.errorbar(x + dx, y, yerr=[y - np.maximum(lo, floor), np.maximum(hi, floor) - y], fmt="o",
                           color=color, ms=4, capsize=3, label=label)
        ax_ev.set_xticks(x, [f"{r['name']}, ρ = {r['density_kg_m3']:.2e}" for r in rows], fontsize=7, rotation=25,
                         ha="right", rotation_mode="anchor")
        ax_ev.set_xlim(-0.5, len(rows) - 0.5)
        ax_ev.set_yscale("log")
        ax_ev.set_ylim(floor, 1.0)
        ax_ev.set_xlabel("scenario and its orbit-averaged density ρ [kg/m³]")
        ax_ev.set_ylabel("probability [-]")
        ax_ev.set_title("at the mission's |p|")
        ax_ev.legend(loc="upper left")
        grid = np.asarray(data["p_grid_m_s"])
        for j, r in enumerate(rows):
            if "sweep_risk" not in r:
                continue
            risk = np.maximum(np.asarray(r["sweep_risk"]), floor)
            line, = ax_p.plot(grid, risk, lw=1.3, color="k" if j == 0 else None, ls="--" if j == 0 else "-",
                              zorder=3 if j == 0 else 2, label=f"{r['name']} (ρ = {r['density_kg_m3']:.2e})")
            ax_p.plot([r["best_p_m_s"]], [max(r["best_risk"], floor)], "v", color=line.get_color(), ms=6)
        ax_p.axvline(data["p_m_s"], color=LIMIT, ls="--", lw=1.0, label=f"the mission's |p| = {data['p_m_s']:g} m/s")
        ax_p.set_yscale("log")
        ax_p.set_ylim(floor, 1.0)
        ax_p.set_xlabel("drift reduction |p| [m/s]")
        ax_p.set_title("risk against |p| (▼ its minimum)")
        ax_p.legend(loc="upper right", fontsize=7)
    return fig
