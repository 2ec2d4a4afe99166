"""The mission section ``[operations]``: how fast the ground reacts and what the operations plan
needs that the release does not.

- The command lead time (``command_lead_time_s`` with ``command_lead_source``): a command is ready
  that long after the data it is made from (a failure seen at a ground contact: issue 30's
  recovery, :mod:`safesep.studies.failures.recovery`; an orbit determination: issue 33's plan). Its default,
  1800 s, says in its source that it is assumed; the reports print both.
- Issue 30's recovery: the contacts searched (``contact_days``), the collision-avoidance burn
  (``cam_dv_m_s``), the time a recovery must restore the limits (``recovery_horizon_h``).
- Issue 33's plan (``safesep plan``): the radar that tracks the deployed satellite and the orbit
  determination the third maneuver waits for, the along-track margin of formation keeping, the
  time allowed to bring the formation back into Table 2's band, and the largest drag area the
  carrier's attitude can present (the differential-drag alternative). Each is given by the
  mission file with its source (``NAME_source``, free text): none is filled in silently; without
  them the mission is "not planned" and ``safesep plan`` names the first it needs
  (:func:`check_plan_inputs`).
``formation_days`` (the days of formation keeping that ``safesep run`` and ``safesep export``
plan; ``safesep plan --days`` overrides it) is a setting of the plan, not of the mission.

>>> Operations().planned
False
>>> try:
...     Operations.model_validate({"od_passes": 2})
... except ValueError as exc:
...     print(exc.errors()[0]["ctx"]["error"])
operations.od_source: must be given with operations.od_passes (where the value comes from)
"""

from __future__ import annotations

from typing import Optional

from pydantic import Field, model_validator

from ..errors import InputError
from .base import Section
from .stations import GroundStation

__all__ = ["Operations", "PLAN_INPUTS", "check_plan_inputs", "MAX_FORMATION_DAYS"]

#: The longest formation keeping a plan covers [d] (the contacts are searched over the whole plan).
MAX_FORMATION_DAYS = 20.0

#: Values the plan needs, in the order it asks for them: field -> what it is (its ``_source`` is needed too).
PLAN_INPUTS = {
    "tracking_station": "the radar that tracks the deployed satellite ([operations.tracking_station])",
    "od_passes": "the tracking passes an orbit determination of the deployed satellite needs [-]",
    "od_pass_spacing_s": "the shortest time between the starts of two passes of one orbit determination [s]",
    "od_processing_s": "the time from the last of those passes to the orbit determination's result [s]",
    "along_track_margin_m": "the margin of formation keeping inside the along-track band [m]",
    "acquisition_days": "the time allowed to bring the formation back into the along-track band [d]",
}

#: The fields whose source is asked for, with the name of that source field.
_SOURCED = {"tracking_station": "tracking_source",
            "od_passes": "od_source", "od_pass_spacing_s": "od_source", "od_processing_s": "od_source",
            "along_track_margin_m": "along_track_margin_source", "acquisition_days": "acquisition_source",
            "carrier_area_max_m2": "carrier_area_max_source"}


def _source():
    return Field(None, min_length=1, max_length=400, description="where the value comes from (free text)",
                 json_schema_extra={"unit": "-"})


class Operations(Section):
    """``[operations]``: the inputs of the operations plan (see the module's text)."""

    command_lead_time_s: float = Field(1800.0, ge=0.0, le=30 * 86400.0, description="time from the data a "
                                       "command is made from (a failure detected at a ground contact, an orbit "
                                       "determination) to the command ready for upload",
                                       json_schema_extra={"unit": "s"})
    command_lead_source: str = Field("assumed: no operations plan of the carrier is available", min_length=1,
                                     max_length=500, description="where command_lead_time_s comes from",
                                     json_schema_extra={"unit": "-"})
    contact_days: float = Field(3.0, gt=0.0, le=30.0, description="ground contacts searched after the release for "
                                "the reaction times", json_schema_extra={"unit": "day"})
    cam_dv_m_s: float = Field(0.05, gt=0.0, le=10.0, description="along-track collision-avoidance burn of the "
                              "carrier (away from the released satellite)", json_schema_extra={"unit": "m/s"})
    recovery_horizon_h: float = Field(24.0, gt=0.0, le=240.0, description="time after a recovery burn over which "
                                      "it must restore the limits (passive safety, formation)",
                                      json_schema_extra={"unit": "h"})
    tracking_station: Optional[GroundStation] = Field(None, description="the radar that tracks the deployed "
                                                      "satellite (e.g. TIRA); its passes give the orbit determination")
    tracking_source: Optional[str] = _source()
    od_passes: Optional[int] = Field(None, ge=1, le=50, description="tracking passes an orbit determination of "
                                     "the deployed satellite needs", json_schema_extra={"unit": "-"})
    od_pass_spacing_s: Optional[float] = Field(None, ge=0.0, le=7 * 86400.0, description="shortest time between "
                                               "the starts of two passes of one orbit determination",
                                               json_schema_extra={"unit": "s"})
    od_processing_s: Optional[float] = Field(None, ge=0.0, le=7 * 86400.0, description="time from the end of the "
                                             "last pass to the orbit determination's result",
                                             json_schema_extra={"unit": "s"})
    od_source: Optional[str] = _source()
    along_track_margin_m: Optional[float] = Field(None, ge=0.0, le=1e5, description="margin of formation keeping "
                                                  "inside the along-track band, at each edge",
                                                  json_schema_extra={"unit": "m"})
    along_track_margin_source: Optional[str] = _source()
    acquisition_days: Optional[float] = Field(None, gt=0.0, le=MAX_FORMATION_DAYS, description="time allowed from "
                                              "the third maneuver to the formation back in the along-track band",
                                              json_schema_extra={"unit": "d"})
    acquisition_source: Optional[str] = _source()
    carrier_area_max_m2: Optional[float] = Field(None, gt=0.0, le=1e3, description="largest drag area the "
                                                 "carrier's attitude can present (differential-drag control; "
                                                 "omitted: not assessed)", json_schema_extra={"unit": "m^2"})
    carrier_area_max_source: Optional[str] = _source()
    formation_days: float = Field(3.0, gt=0.0, le=MAX_FORMATION_DAYS, description="days of formation keeping "
                                  "planned by safesep run and export (safesep plan --days)",
                                  json_schema_extra={"unit": "d"})
    nodes_per_rev: int = Field(32, ge=8, le=256, description="output nodes per revolution of the plan's "
                               "propagation", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _sources(self):
        for name, source in _SOURCED.items():
            if getattr(self, name) is not None and getattr(self, source) is None:
                raise ValueError(f"operations.{source}: must be given with operations.{name} (where the value "
                                 "comes from)")
        return self

    @property
    def planned(self):
        """True when every value of :data:`PLAN_INPUTS` is given."""
        return all(getattr(self, name) is not None for name in PLAN_INPUTS)


def check_plan_inputs(mission):
    """An :class:`InputError` naming the first value of :data:`PLAN_INPUTS` the mission's
    ``[operations]`` lacks (a plan states every one, with its source), else None.

    >>> from safesep.mission.files import default_mission
    >>> check_plan_inputs(default_mission().replace(operations={"tracking_station": None}))
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: operations.tracking_station = None: must be given in the mission file with operations.tracking_source: the radar that tracks the deployed satellite ([operations.tracking_station])
    """
    ops = mission.operations
    for name, what in PLAN_INPUTS.items():
        if getattr(ops, name) is None:
            unit = {"od_processing_s": "s", "od_pass_spacing_s": "s", "along_track_margin_m": "m",
                    "acquisition_days": "d"}.get(name, "-")
            raise InputError(f"operations.{name}", None, unit, f"given in the mission file with operations."
                             f"{_SOURCED[name]}: {what}")
    return None
