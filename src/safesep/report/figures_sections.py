"""The figures of the report's added sections (the safety horizon under J2, collision
probability and rare events, Fidelity, the design chart), drawn from their modules' results:
:mod:`safesep.studies.envelopes.horizon`, :mod:`safesep.studies.risk.rare`, :mod:`safesep.truth.fidelity`, :mod:`safesep.studies.design.designchart`.

matplotlib and :mod:`safesep.report.figures` (which imports it) are imported inside each function:
the computing modules and the API stay free of matplotlib until a figure is drawn.
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import SECONDS_PER_DAY
from ..studies.design.designchart import ChartData
from ..studies.envelopes.horizon import HorizonResult
from ..truth.fidelity import Validation, linear_nominal_series
from .figurestyle import FIG_WIDTH_IN, LABEL, LIMIT, VISIBILITY, WINDOW, _figure, wrapped_title

__all__ = ["figure_rn_distance_history", "figure_min_distance", "figure_fidelity_nominal", "figure_fidelity_scatter",
           "FIDELITY_FIGURES", "fidelity_figures", "figure_design_chart", "figure_trade"]


# --- The safety horizon under J2 ---------------------------------------------------------------

def figure_rn_distance_history(h: HorizonResult):
    """Minimum R-N distance (Eq. 26) against time after burn 2 under J2 over the horizon
    window: the nominal release, the 1-99 % band and the median over the samples, and the
    minimum R-N distance of the mission. Returns a :class:`matplotlib.figure.Figure`.

    >>> from safesep.studies.envelopes.horizon import safety_horizon
    >>> from safesep.mission.files import default_mission
    >>> fig = figure_rn_distance_history(safety_horizon(default_mission(), samples=200, seed=1))
    >>> fig.axes[0].get_xlabel()
    'time after the second maneuver [days]'
    """
    from matplotlib.figure import Figure  # lazy (each function): matplotlib loads only when drawing

    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.add_subplot()
    days = h.times_s / SECONDS_PER_DAY
    ax.fill_between(days, h.band_rn_m[0], h.band_rn_m[2], color="tab:blue", alpha=0.25,
                    label=f"samples, 1-99 % ({h.samples})")
    ax.plot(days, h.band_rn_m[1], color="tab:blue", lw=1.0, ls="--", label="samples, median")
    ax.plot(days, h.nominal_rn_m, color="k", lw=1.5, label="nominal release")
    ax.axhline(h.min_rn_distance_m, color="tab:red", lw=1.0, label=f"minimum {h.min_rn_distance_m:g} m")
    if math.isfinite(h.nominal_safety_s):
        ax.axvline(h.nominal_safety_s / SECONDS_PER_DAY, color="k", lw=0.8, ls=":")
    ax.set_xlim(0.0, days[-1])
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("time after the second maneuver [days]")
    ax.set_ylabel("minimum R-N distance, Eq. (26) [m]")
    ax.set_title(f"Safety horizon under J2 (|p| = {h.p_m_s:g} m/s)")
    ax.legend(loc="upper right")
    return fig


# --- Collision probability and rare events ----------------------------------------------------

def figure_min_distance(collision, path=None):
    """Figure: P(d_min < d) over d with its 95 % band and the combined hard-body radius.
    Returns the matplotlib figure (saved to ``path`` if given)."""
    from matplotlib.figure import Figure


    cur = collision["curve"]
    d = np.asarray(cur["d_m"])
    pr = np.asarray(cur["probability"])
    lo, hi = np.asarray(cur["ci95"]).T
    fig = Figure(figsize=(FIG_WIDTH_IN, 5.0), layout="constrained")  # the report's width
    ax = fig.add_subplot()
    seen = pr > 0  # the band and the axes only where the data are (no sample closer: nothing to show)
    ax.fill_between(d, lo, hi, where=seen, color="tab:blue", alpha=0.25, label="95 % interval (Wilson)")
    ax.step(d, np.where(pr > 0, pr, np.nan), where="post", color="tab:blue", label="P(d_min < d), plain Monte Carlo")
    rad = collision["radius_m"]["combined"]
    ax.axvline(rad, color="tab:red", ls="--", label=f"combined hard-body radius {rad:.3f} m")
    imp = collision.get("importance")
    floor = 1.0 / collision["samples"]  # the plain Monte Carlo's resolution: the axis ends a little below it
    check = collision.get("importance_check") or {}
    if imp and not check.get("valid", True):  # an estimate that fails its validity check is not shown as one
        ax.plot([], [], " ", label="importance sampling at the radius: not reported (fails its validity check)")
    elif imp and imp["estimate"] > 0:
        text = f"importance sampling at the radius: {imp['estimate']:.1e} [{imp['ci95'][0]:.1e}, {imp['ci95'][1]:.1e}]"
        if imp["estimate"] >= floor / 30.0:
            ax.errorbar([rad], [imp["estimate"]],
                        yerr=[[imp["estimate"] - imp["ci95"][0]], [imp["ci95"][1] - imp["estimate"]]],
                        fmt="o", color="tab:red", ms=4, label=text)
            floor = min(floor, imp["ci95"][0] if imp["ci95"][0] > 0 else floor)
        else:  # far below the plain run's resolution: in words, not as decades of empty axis
            ax.plot([], [], " ", label=text + " (below the axis)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(floor / 3, 2.0)
    if seen.any():  # from the hard-body radius or the first sample, whichever is nearer, to where all are
        first = float(d[np.argmax(seen)])
        full = d[pr >= 1.0]
        ax.set_xlim(min(rad, first) / 2.0, (float(full[0]) if full.size else float(d[-1])) * 1.5)
    ax.set_xlabel("d [m]")
    ax.set_ylabel("probability")
    ax.set_title(f"Minimum 3-D distance, release to E24 ({collision['samples']} samples)")
    ax.legend(loc="upper left", fontsize=8)
    if path is not None:
        fig.savefig(path)
    return fig


# --- Fidelity: the linear model against the numerical propagation -----------------------------

def figure_fidelity_nominal(v: Validation):
    """The nominal release's dimensional mean ROE [m] over time, release to E24, both models
    (six panels)."""
    from matplotlib.figure import Figure

    t = np.asarray(v.nominal["t_s"])
    non = np.asarray(v.nominal["nonlinear_series_m"])
    lin = linear_nominal_series(v.model, t)
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    labels = [LABEL["ada"], LABEL["adlambda"], r"$a\delta e_x$", r"$a\delta e_y$", r"$a\delta i_x$", r"$a\delta i_y$"]
    for j, ax in enumerate(axes.flat):
        ax.plot(t / 3600.0, lin[j], color="0.4", lw=1.2, ls="--",
                label="linear (J2 STM)" if v.model.linear.fast.j2 else "linear (paper's model)")
        ax.plot(t / 3600.0, non[j], color="#2471a3", lw=1.0, label=f"nonlinear, mean ROE ({v.forces})")
        ax.axvline(v.model.t2_s / 3600.0, color="#c0392b", lw=0.7, ls=":")
        ax.set_ylabel(labels[j] + " [m]")
    for ax in axes[-1]:
        ax.set_xlabel("time from release [h]")
    axes[0, 0].legend(loc="best")
    wrapped_title(fig, "Nominal release: mean ROE of both models, release to E24 (dotted: burn 2)")
    return fig


def figure_fidelity_scatter(v: Validation, epoch="e24"):
    """Nonlinear against linear dimensional mean ROE [m] of every sample at ``epoch`` (six
    panels, the identity line dashed)."""
    from matplotlib.figure import Figure

    lin, non = v.aroe_m("linear", epoch), v.aroe_m("nonlinear", epoch)
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    for j, ax in enumerate(fig.subplots(2, 3).flat):
        ax.plot(lin[j], non[j], ".", ms=2.5, alpha=0.6, color="#2471a3")
        ok = np.isfinite(lin[j]) & np.isfinite(non[j])
        if np.any(ok):
            lo, hi = min(lin[j][ok].min(), non[j][ok].min()), max(lin[j][ok].max(), non[j][ok].max())
            ax.plot([lo, hi], [lo, hi], "--", color="0.5", lw=0.8)
        ax.set_title(ROE_TITLES[j], fontsize=9)
        ax.set_xlabel("linear [m]")
        ax.set_ylabel("nonlinear [m]")
    wrapped_title(fig, f"{epoch.upper()}: nonlinear vs linear mean ROE, {v.samples} releases (points), {v.forces}")
    return fig


#: Panel titles of the ROE in words (mathtext), in the ROE order (da, dlambda, dex, dey, dix, diy).
ROE_TITLES = (r"relative semi-major axis $a\delta a$", r"relative mean longitude $a\delta\lambda$",
              r"relative eccentricity $a\delta e_x$", r"relative eccentricity $a\delta e_y$",
              r"relative inclination $a\delta i_x$", r"relative inclination $a\delta i_y$")

#: The Fidelity section's figures: stem -> title.
FIDELITY_FIGURES = {
    "fidelity_nominal": "Fidelity: nominal mean ROE of both models over time",
    "fidelity_scatter_e24": "Fidelity: nonlinear vs linear mean ROE at E24",
}


def fidelity_figures(v: Validation) -> dict:
    """The Fidelity figures as ``{stem: (Figure, caption)}``, like the report's other figures."""
    return {
        "fidelity_nominal": (figure_fidelity_nominal(v),
                             f"Dimensional mean ROE of the nominal release from the release to E24: the "
                             f"{'J2 STM' if v.model.linear.fast.j2 else 'paper' + chr(39) + 's'} linear model (dashed, "
                             f"its own time u = u1 + {'u' + chr(39) if v.model.linear.fast.j2 else 'n'} t) and the "
                             f"numerical propagation ({v.forces}, "
                             f"mean elements of both bodies; dotted line: burn 2 at the carrier's mean u2)."),
        "fidelity_scatter_e24": (figure_fidelity_scatter(v),
                                 f"Each of the {v.samples} dispersed releases at E24: nonlinear against linear "
                                 f"mean ROE; the dashed line is equality."),
    }


# --- The design chart -------------------------------------------------------------------------

def figure_design_chart(charts, title=""):
    """The design chart (matplotlib Figure) of one :func:`design_chart_data`, or of several
    side by side (e.g. one per k)."""
    charts = [charts] if isinstance(charts, ChartData) else list(charts)
    fig = _figure(max(3.6, 7.6 / len(charts)))  # the report's one width, panels side by side
    axes = fig.subplots(1, len(charts), squeeze=False)[0]
    for ax, c in zip(axes, charts):
        _panel(ax, c)
    if title:
        wrapped_title(fig, title, fontsize=9)
    return fig


def _panel(ax, c: ChartData):
    X, Y = np.meshgrid(c.ade_m, c.adi_m)
    ax.contourf(X, Y, c.feasible, levels=[0.5, 1.5], colors=["#abebc6"], alpha=0.6)
    finite = np.isfinite(c.risk)
    if finite.sum() >= 4 and np.nanmax(c.risk) > np.nanmin(c.risk):
        cs = ax.contour(X, Y, np.where(finite, 100 * c.risk, np.nan), levels=6, cmap="viridis", linewidths=1.0)
        ax.clabel(cs, fmt="%.3g %%", fontsize=7)
    for label, (kind, v) in c.lines.items():
        colour = VISIBILITY if label.startswith("visibility") else LIMIT
        (ax.axvline if kind == "v" else ax.axhline)(v, color=colour, lw=1.4, ls="--")
        if kind == "v":
            ax.text(v, c.adi_m[-1], f" {label}", rotation=90, va="top", ha="right", fontsize=7, color=colour)
        else:
            ax.text(c.ade_m[0], v, f" {label}", va="bottom", ha="left", fontsize=7, color=colour)
    _labelled(ax, X, Y, c.eq13_ok, [0.5], LIMIT, "Eq. (13): deployer dv")
    if np.isfinite(c.adlambda_f_m).any():
        _labelled(ax, X, Y, c.adlambda_f_m, [c.window_m[0]], WINDOW, f"safety 1 (Eq. 15, k = {c.k})")
        _labelled(ax, X, Y, c.adlambda_f_m, [c.window_m[1]], WINDOW, f"visibility 1 proxy (Eq. 15, k = {c.k})")
    for name, grid in c.margins.items():
        _labelled(ax, X, Y, grid, [0.0], LIMIT, name)
    bx, by = c.baseline
    ax.plot(bx, by, "s", color="k", ms=7, label="mission's design (paper)")
    if c.best is not None:
        own = c.fixed_p and (c.best[2] != c.k or c.best_p_m_s is None or abs(c.best_p_m_s - (c.p_m_s or 0.0)) > 1e-12)
        label = f"optimized design (k = {c.best[2]}" + (f", |p| = {c.best_p_m_s:.4f} m/s: feasible at its own k and p)"
                                                        if own else ")")
        ax.plot(c.best[0], c.best[1], "*", color="tab:orange", ms=14, mec="k", label=label)
    ax.set_xlabel(r"aimed $a\delta e_F$ [m]")
    ax.set_ylabel(r"aimed $a\delta i_F$ [m]")
    ax.set_xlim(c.ade_m[0], c.ade_m[-1])
    ax.set_ylim(c.adi_m[0], c.adi_m[-1])
    ax.legend(fontsize=7, loc="lower right")
    binding = ", ".join(c.binding) or "none"
    p_txt = "-" if c.p_m_s is None else f"{c.p_m_s:.4f}"
    which = (f"the mission's k = {c.k}, |p| = {p_txt} m/s" if c.fixed_p else
             f"k = {c.k}, best p" if c.fixed_k else "best k and p")
    ax.set_title(f"shaded: feasible ({which}); contours: risk [%] ({which}), {c.samples} common samples;\n"
                 f"k- and p-dependent checks at k = {c.k}, |p| = {p_txt} m/s; binding at the optimum: {binding}",
                 fontsize=7.5)


def _labelled(ax, X, Y, Z, levels, colour, label):
    Z = np.asarray(Z, dtype=float)
    fin = Z[np.isfinite(Z)]
    if fin.size == 0 or not (fin.min() < levels[0] < fin.max()):
        return
    cs = ax.contour(X, Y, Z, levels=levels, colors=[colour], linewidths=1.3)
    ax.clabel(cs, fmt={levels[0]: label}, fontsize=7)


def figure_trade(t):
    """Figure of a trade study: optimized risk (with 95 % interval) against the varied field, infeasible points
    shaded and labelled with their binding constraint; two fields: a feasibility map
    coloured by risk (``t``: a :class:`safesep.studies.design.trade.TradeResult`)."""

    if len(t.fields) == 1:
        fig = _figure(6.4)  # the report's one width (FIG_WIDTH_IN)
        ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
        x = np.array(t.axes[0])
        base = np.array([pt["baseline"]["risk"]["estimate"] if pt.get("baseline", {}).get("feasible") else np.nan
                         for pt in t.points], dtype=float)
        ax.plot(x, 100 * base, "s--", color="0.4", ms=4, label="the mission's aim, k and p")
        risk = np.array([pt["risk"]["estimate"] if pt["feasible"] else np.nan for pt in t.points])
        lo = np.array([pt["risk"]["ci95"][0] if pt["feasible"] else np.nan for pt in t.points])
        hi = np.array([pt["risk"]["ci95"][1] if pt["feasible"] else np.nan for pt in t.points])
        ax.fill_between(x, 100 * lo, 100 * hi, color="tab:blue", alpha=0.25, label="95 % interval")
        ax.plot(x, 100 * risk, "o-", color="tab:blue", label="optimized risk")
        half = 0.5 * (x[1] - x[0]) if x.size > 1 else 0.0
        labelled = set()
        for xi, pt in zip(x, t.points):
            if not pt["feasible"]:
                name = ", ".join(pt["binding"]) or "infeasible"
                ax.axvspan(xi - half, xi + half, color="tab:red", alpha=0.15, lw=0,
                           label=None if name in labelled else f"infeasible: {name}")
                labelled.add(name)
        ax.set_ylabel("risk [%]")
        ax.legend(fontsize=8)
        ax.set_title(f"trade of {t.fields[0]}, {t.samples} common samples per design\n"
                     f"risk optimized over a de_F, a di_F, k and p; shaded red: infeasible", fontsize=9)
        for key, colour, name in (("ade", "tab:red", "a de"), ("adi", "tab:green", "a di")):
            lo = np.array([pt["bounds_m"][key][0] if pt.get("bounds_m") else np.nan for pt in t.points])
            hi = np.array([pt["bounds_m"][key][1] if pt.get("bounds_m") else np.nan for pt in t.points])
            best = np.array([pt["best"][f"{key}_m"] if pt["feasible"] else np.nan for pt in t.points])
            ax2.fill_between(x, lo, hi, color=colour, alpha=0.15, label=f"Table 2 range of {name}_F")
            ax2.plot(x, best, "o", color=colour, ms=3, label=f"optimized {name}_F")
        for xi, pt in zip(x, t.points):
            if not pt["feasible"]:
                ax2.axvspan(xi - half, xi + half, color="tab:red", alpha=0.15, lw=0)
        ax2.set_xlabel(t.fields[0])
        ax2.set_ylabel("aimed orbit [m]")
        ax2.legend(fontsize=7, ncols=2)
    else:
        fig = _figure(4.2)  # the report's one width (FIG_WIDTH_IN)
        ax = fig.add_subplot()
        xs, ys = np.array(t.axes[0]), np.array(t.axes[1])
        z = np.array([pt["risk"]["estimate"] * 100 if pt["feasible"] else np.nan for pt in t.points]).reshape(xs.size, ys.size)
        mesh = ax.pcolormesh(xs, ys, z.T, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="optimized risk [%]")
        for pt in t.points:
            if not pt["feasible"]:
                v = list(pt["values"].values())
                ax.plot(v[0], v[1], "x", color="tab:red")
        ax.set_xlabel(t.fields[0])
        ax.set_ylabel(t.fields[1])
        ax.set_title("trade: risk where feasible, x where infeasible", fontsize=9)
    return fig
