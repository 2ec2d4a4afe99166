"""Trade studies: feasibility and the optimized risk (:func:`safesep.optimize.optimize_design`)
over a grid of one or two mission fields; where a grid point is infeasible, the binding
constraint instead of a design.

>>> parse_vary("deployer.dv_m_s=0.3:2.0:3")
('deployer.dv_m_s', [0.3, 1.15, 2.0])
>>> parse_vary("aim.k=1:3:2")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
safesep.errors.InputError: --vary = 'aim.k=1:3:2': must be FIELD=START:STOP:COUNT (COUNT in [2, 200]) with FIELD one of carrier.altitude_m, ..., drag.density_kg_m3
"""

from __future__ import annotations

from dataclasses import dataclass
import itertools
import math

import numpy as np

from .errors import InputError, SafesepError
from .mission import Mission, default_mission
from .optimize import optimize_design

__all__ = ["TRADE_FIELDS", "parse_vary", "run_trade", "TradeResult", "trade_text", "figure_trade"]

#: Sections whose numeric fields a trade may vary (the aimed orbit is what is optimized).
_SECTIONS = ("carrier", "deployed", "deployer", "constraints", "errors", "drag")
#: Fields a trade may vary, as ``section.field``.
TRADE_FIELDS = tuple(f"{s}.{k}" for s in _SECTIONS for k, info in Mission.model_fields[s].annotation.model_fields.items()
                     if info.annotation is float)

#: Default common samples and aimed orbits per grid point of a trade.
TRADE_SAMPLES = 20_000
TRADE_CANDIDATES = 60


def parse_vary(text):
    """``section.field=START:STOP:COUNT`` -> (field, grid values)."""
    allowed = f"FIELD=START:STOP:COUNT (COUNT in [2, 200]) with FIELD one of {', '.join(TRADE_FIELDS)}"
    name, _, spec = str(text).partition("=")
    parts = spec.split(":")
    try:
        if name not in TRADE_FIELDS or len(parts) != 3:
            raise ValueError
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        if not (math.isfinite(start) and math.isfinite(stop) and 2 <= count <= 200 and start != stop):
            raise ValueError
    except ValueError:
        raise InputError("--vary", text, "-", allowed) from None
    return name, [float(x) for x in np.linspace(start, stop, count)]


@dataclass
class TradeResult:
    """The grid of a trade: per point the field values, feasibility, the optimized risk
    with its interval and design, or the binding constraint."""

    mission_name: str
    fields: list
    axes: list
    points: list
    samples: int
    seed: int

    def to_dict(self):
        return {"mission": self.mission_name, "fields": self.fields, "axes": self.axes, "samples": self.samples,
                "seed": self.seed, "points": self.points}


def _mission_at(mission, values):
    data = {}
    for name, v in values.items():
        sec, key = name.split(".")
        data.setdefault(sec, {})[key] = float(v)
    return mission.replace(**data)


def run_trade(mission: Mission | None, vary, *, samples=None, seed=None, objective=None, candidates=None,
              figure_path=None) -> TradeResult:
    """Optimize ``mission`` at every point of the grid ``vary`` (one or two ``FIELD=START:STOP:COUNT``).
    Every grid point is validated before any computation (errors name the field)."""
    mission = default_mission() if mission is None else mission
    vary = [vary] if isinstance(vary, str) else list(vary)
    if not 1 <= len(vary) <= 2:
        raise InputError("--vary", len(vary), "-", "given once or twice")
    parsed = [parse_vary(v) for v in vary]
    names = [p[0] for p in parsed]
    if len(set(names)) != len(names):
        raise InputError("--vary", names[0], "-", "two different fields")
    combos = [dict(zip(names, vals)) for vals in itertools.product(*(p[1] for p in parsed))]
    missions = [_mission_at(mission, c) for c in combos]  # raises a one-line MissionError if out of range
    samples = TRADE_SAMPLES if samples is None else int(samples)
    cand = TRADE_CANDIDATES if candidates is None else int(candidates)
    points = []
    for values, m in zip(combos, missions):
        pt = {"values": values}
        try:
            r = optimize_design(m, samples=samples, seed=seed, objective=objective, candidates=cand)
        except InputError:
            raise
        except SafesepError as exc:  # the mission itself cannot be designed
            r, pt["feasible"], pt["binding"], pt["reason"] = None, False, [getattr(exc, "constraint", "")], str(exc)
        if r is not None:
            d = r.to_dict()
            pt["feasible"] = r.best is not None
            pt["binding"] = r.binding
            pt["bounds_m"] = r.bounds_m
            pt["baseline"] = d["baseline"]
            if r.best is None:
                pt["reason"] = r.infeasible
            else:
                pt["best"] = d["best"]
                pt["risk"] = d["best"]["risk"]
        points.append(pt)
    result = TradeResult(mission.name, names, [p[1] for p in parsed], points, samples,
                         mission.montecarlo.seed if seed is None else int(seed))
    if figure_path is not None:
        figure_trade(result).savefig(figure_path, dpi=130, metadata={"Software": None})
    return result


def trade_text(t: TradeResult) -> str:
    """One line per grid point."""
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


def figure_trade(t: TradeResult):
    """Optimized risk (with 95 % interval) against the varied field, infeasible points
    shaded and labelled with their binding constraint; two fields: a feasibility map
    coloured by risk."""
    from .figures import _figure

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
