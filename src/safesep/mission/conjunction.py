"""The mission section ``[conjunction]`` (issue 32): the orbit-determination (OD) uncertainty of
both bodies at each predicted close approach of the nominal plan, with where it comes from, and
the settings of the collision-probability assessment of those approaches
(:mod:`safesep.studies.risk.conjunctions`).

Each body's uncertainty is a 1-sigma position and velocity in its own RTN frame (R radial, T
along-track, N normal; a CDM's covariance frame), uncorrelated; ``*_source`` names the orbit
determination it stands for (the carrier's onboard GNSS navigation, the deployed satellite's
first radar or optical tracks). The built-in values are assumptions of that kind, said so in
the report: a GNSS receiver's real-time solution of a few metres and centimetres per second; a
new object's first radar orbit, hundreds of metres along-track.

>>> c = ConjunctionSettings()
>>> float(c.covariance_rtn("deployed")[1, 1]), c.carrier_source
(250000.0, 'carrier onboard GNSS navigation solution (assumed)')
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from .base import Section

__all__ = ["ConjunctionSettings"]


def _sigmas(name, unit, default, hi):
    return Field(default, min_length=3, max_length=3, description=f"1-sigma {name} uncertainty (R, T, N) in the body's "
                 f"RTN frame", json_schema_extra={"unit": unit, "range": (0.0, hi)})


class ConjunctionSettings(Section):
    """``[conjunction]``: OD uncertainties of both bodies at the close approaches, their sources,
    and the Monte Carlo of the approaches where the 2-D method is not valid."""

    carrier_source: str = Field("carrier onboard GNSS navigation solution (assumed)", min_length=1, max_length=200,
                                description="where the carrier's OD uncertainty comes from", json_schema_extra={"unit": "-"})
    carrier_sigma_rtn_m: list[float] = _sigmas("position", "m", [3.0, 3.0, 3.0], 1e5)
    carrier_sigma_rtn_m_s: list[float] = _sigmas("velocity", "m/s", [0.01, 0.01, 0.01], 1e2)
    deployed_source: str = Field("first radar tracks of the deployed satellite (assumed)", min_length=1, max_length=200,
                                 description="where the deployed satellite's OD uncertainty comes from",
                                 json_schema_extra={"unit": "-"})
    deployed_sigma_rtn_m: list[float] = _sigmas("position", "m", [100.0, 500.0, 50.0], 1e5)
    deployed_sigma_rtn_m_s: list[float] = _sigmas("velocity", "m/s", [0.5, 0.1, 0.05], 1e2)
    method: Literal["auto", "2d", "mc", "3d", "all"] = Field(
        "auto", description="Pc methods: auto (the 2-D Pc, and the Monte Carlo and 3-D Nc where it is not valid), "
        "2d, mc, 3d or all", json_schema_extra={"unit": "-"})
    mc_samples: int = Field(1000, ge=10, le=10 ** 7, description="Monte Carlo samples per close approach",
                         json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _positive(self):
        for name in ("carrier_sigma_rtn_m", "carrier_sigma_rtn_m_s", "deployed_sigma_rtn_m", "deployed_sigma_rtn_m_s"):
            lo, hi = type(self).model_fields[name].json_schema_extra["range"]
            unit = type(self).model_fields[name].json_schema_extra["unit"]
            values = getattr(self, name)
            if not all(lo < v <= hi for v in values):
                shown = "[" + ", ".join(f"{v:g}" for v in values) + "]"
                raise ValueError(f"conjunction.{name} = {shown} {unit}: must be three sigmas in ({lo:g}, {hi:g}] {unit}")
        return self

    def covariance_rtn(self, body):
        """The 6x6 RTN covariance [m^2, m^2/s^2] of ``body`` ("carrier" or "deployed")."""
        pos, vel = getattr(self, f"{body}_sigma_rtn_m"), getattr(self, f"{body}_sigma_rtn_m_s")
        return np.diag(np.square(np.concatenate([pos, vel])))
