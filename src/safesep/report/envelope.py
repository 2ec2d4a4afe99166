"""The envelope in the report (issue 30): each scenario's verdict at its scheduled |p| in the
verdict box (``summary["verdict"]["envelope"]``), and the section "Solar envelope and the p
schedule" (``summary["sections"]["envelope"]``, ``templates/section_envelope.html``) with the
schedule's table and the figure of the admissible band against the activity.

>>> sorted(ENVELOPE_FIGURES)
['envelope_schedule']
"""

from __future__ import annotations

import matplotlib

from ..mission.events import EVENT
from .figurestyle import LIMIT, STYLE, _figure

__all__ = ["apply_envelope", "band_expansion_text", "envelope_section", "figure_schedule", "ENVELOPE_FIGURES", "ENVELOPE_TITLE"]

ENVELOPE_FIGURES = {"envelope_schedule": "Solar envelope: the admissible |p| band against the activity, and the schedule"}
ENVELOPE_TITLE = "Solar envelope and the p schedule"


def _entry(s):
    d = s.to_dict()
    return {k: d[k] for k in ("name", "kind", "density_kg_m3", "p_m_s", "status", "model", "admissible_band_m_s",
                              "linear_band_m_s", "events", "samples", "p_ref_m_s", "advice", "f107_sfu", "f107a_sfu",
                              "ap", "sigma_delta_b", "truth_run", "repropagated_at_p")}


def apply_envelope(summary, env, mission):
    """The verdict of ``summary`` with the envelope ``env`` (:class:`safesep.studies.envelopes.envelope.EnvelopeResult`):
    ``verdict["envelope"]`` (one entry per scenario: name, density, scheduled ``p_m_s``, status,
    model), and a reason naming each scenario that fails."""
    v = summary["verdict"]
    v["envelope"] = [_entry(s) for s in env.scenarios]
    source = ("[solar_scenarios]" if mission.solar_scenarios.given else
              f"the constant density {mission.drag.density_kg_m3:g} kg/m^3 ({mission.envelope.density_source})")
    v["envelope_source"] = source
    v["envelope_schedule"] = env.schedule
    for e in v["envelope"]:
        if e["status"] == "PASS":
            continue
        band = e["admissible_band_m_s"]
        bad = [f"{EVENT[k].figure_label} {c['count']} of {e['samples']}" for k, c in e["events"].items()
               if c["upper95"] > c["threshold"]]
        v["reasons"].append(
            f"solar envelope, scenario '{e['name']}' (rho = {e['density_kg_m3']:.3g} kg/m^3, {e['model']} model): "
            + ("no |p| is admissible at this activity: the release is not allowed there, or the design must change"
               if not band else f"|p| = {e['p_m_s']:g} m/s outside the admissible band")
            + (f"; at the scheduled |p| = {e['p_m_s']:g} m/s: {', '.join(bad)} above the threshold" if bad else ""))
    v["envelope_expansion"] = band_expansion_text([s.truth.get("band_expansion") for s in env.scenarios],
                                                  [s.scenario.name for s in env.scenarios])
    if v["reasons"]:
        v["status"] = "FAIL"
    return summary


def band_expansion_text(checks, names):
    """The verdict's line on the p bands' releases propagated again (issue 31: each scenario's one
    expansion over its span of |p|, its error bound measured in the run), or None (none expanded)."""
    recs = [(c, n) for c, n in zip(checks, names) if c]
    if not recs or not any(c["expanded"] for c, _ in recs):
        return None
    from ..truth.releases import CONTRACT  # here: the truth package loads with a nonlinear run only

    worst = {k: max((c for c, _ in recs), key=lambda c: c["largest"][k])["largest"] for k in ("distance_m", "time_s")}
    how = (f"the p bands propagated {sum(c['evaluated'] for c, _ in recs)} releases again at other |p|, "
           f"{sum(c['expanded'] for c, _ in recs)} of them by each scenario's cubic expansion over its span of |p|; "
           f"its error on {sum(c['checked'] for c, _ in recs)} of those propagated in full in this run: at most "
           f"{worst['distance_m']['distance_m'] * 1e3:.3g} mm ({worst['distance_m']['distance_m_field']}) and "
           f"{worst['time_s']['time_s']:.2g} s ({worst['time_s']['time_s_field']})")
    contract = f"the accuracy contract ({CONTRACT['distance_m'] * 100:g} cm, {CONTRACT['time_s']:g} s)"
    back = [n for c, n in recs if c.get("fell_back")]
    if back:
        return how + f", outside {contract} in {', '.join(back)}: that band was judged again in full."
    return how + f", within {contract}."


def envelope_section(env, mission):
    """(section data, {stem: (Figure, caption)}) of the envelope."""
    rows = sorted((_entry(s) for s in env.scenarios), key=lambda e: e["density_kg_m3"])
    data = {"title": ENVELOPE_TITLE, "samples": env.samples, "seed": env.seed, "model": env.model,
            "forecast_sigma": env.forecast_sigma, "forecast_source": mission.envelope.forecast_source,
            "schedule": env.schedule, "scenarios": rows, "p_mission_m_s": float(mission.montecarlo.p_m_s),
            "density_source": (mission.envelope.density_source if not mission.solar_scenarios.given else
                               "NRLMSIS 2.1 (pymsis), averaged over one revolution of the carrier at the release; "
                               "presets: ECSS-E-ST-10-04C (2008) Table 6-3"),
            "timing": env.timing,
            "grids": {s.scenario.name: s.to_dict()["grid"] for s in env.scenarios},
            "common_p": _common(env)}
    cap = (f"Admissible |p| on the {'truth' if env.model == 'nonlinear' else 'linear'} model (bars: every hard event's "
           f"95 % upper bound at most its threshold, {env.samples} samples each, the same draws) and on the linear "
           f"engine's exact sweep (thin bars), against each scenario's orbit-averaged density; dots: the scheduled |p|, "
           f"red when the scenario fails; dashed: the mission's |p|. The forecast's error "
           f"({100 * env.forecast_sigma:g} % 1σ) is part of every release's differential drag.")
    return data, {"envelope_schedule": (figure_schedule(data), cap)}


def _common(env):
    """A |p| admissible in every scenario (the smallest largest ratio), or None."""
    sets = [{p for p, g in s.grid.items() if g["admissible"] and g.get("minima", True)} for s in env.scenarios]
    common = set.intersection(*sets) if sets else set()
    if not common:
        return None
    return min(common, key=lambda p: max(s.grid[p]["ratio"] for s in env.scenarios))


def figure_schedule(data):
    """The band of each scenario against its density (log), with the scheduled |p|."""
    rows = data["scenarios"]
    with matplotlib.rc_context(STYLE):
        fig = _figure(4.2)
        ax = fig.subplots(1, 1)
        for r in rows:
            x = r["density_kg_m3"]
            for lo, hi in r["linear_band_m_s"]:
                ax.plot([x * 1.06] * 2, [lo, hi], color="#999999", lw=2.0, solid_capstyle="butt")
            for lo, hi in r["admissible_band_m_s"]:
                ax.plot([x] * 2, [lo, hi], color="#2471a3", lw=6.0, solid_capstyle="butt", alpha=0.8)
            ax.plot([x], [r["p_m_s"]], "o", color="#1e8449" if r["status"] == "PASS" else LIMIT, ms=7, zorder=5)
            ax.annotate(f"{r['name']}: {r['status']}", (x, r["p_m_s"]), textcoords="offset points", xytext=(8, -3),
                        fontsize=8)
        ax.axhline(data["p_mission_m_s"], color="k", ls="--", lw=0.8)
        ax.set_xscale("log")
        xs = [r["density_kg_m3"] for r in rows]
        ax.set_xlim(min(xs) / 2.0, max(xs) * 2.5)
        ps = [p for r in rows for b in r["admissible_band_m_s"] + r["linear_band_m_s"] for p in b] + [
            r["p_m_s"] for r in rows]
        ax.set_ylim(max(0.0, min(ps) - 0.01), max(ps) + 0.01)
        ax.set_xlabel("orbit-averaged density of the forecast ρ [kg/m³]")
        ax.set_ylabel("drift reduction |p| [m/s]")
        ax.set_title("admissible |p| (thick: truth model, thin: linear engine) and the scheduled |p|")
        ax.grid(True, which="both", alpha=0.3)
    return fig
