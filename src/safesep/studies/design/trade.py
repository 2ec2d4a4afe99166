"""Trade studies: feasibility and the optimized risk (:func:`safesep.studies.design.optimize.optimize_design`)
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

from ...errors import InputError, SafesepError
from ...mission.schema import Mission
from ...mission.files import default_mission
from .optimize import optimize_design

__all__ = ["TRADE_FIELDS", "parse_vary", "run_trade", "TradeResult"]

#: Sections whose numeric fields a trade may vary (the aimed orbit is what is optimized).
_SECTIONS = ("carrier", "deployed", "deployer", "constraints", "errors", "drag")
#: Fields a trade may vary, as ``section.field``.
TRADE_FIELDS = tuple(f"{s}.{k}" for s in _SECTIONS for k, info in Mission.model_fields[s].annotation.model_fields.items()
                     if info.annotation is float or (s, k) == ("deployer", "u1_deg"))  # u1: or "contact"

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


def run_trade(mission: Mission | None, vary, *, samples=None, seed=None, objective=None,
              candidates=None) -> TradeResult:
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
    return result
