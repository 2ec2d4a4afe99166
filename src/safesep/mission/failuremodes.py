"""Mission sections of the failure-mode analysis (issue 23): ``[failure_modes]`` (the window,
each mode's parameters and its optional probability of occurrence) and ``[third_maneuver]``
(the drift-removal burn planned on ground after orbit determination). Units are in the key
names; :class:`safesep.mission.schema.Mission` holds them as ``failure_modes`` and ``third_maneuver``.

>>> fm = FailureModes()
>>> fm.window_days, fm.burn2_timing.offsets_orbits
(7.0, [-1.0, -0.5, -0.25, 0.25, 0.5, 1.0])
>>> try:
...     FailureModes.model_validate({"burn2_partial": {"f2": [1.5]}})
... except ValueError as exc:
...     print(exc.errors()[0]["ctx"]["error"])
failure_modes.burn2_partial.f2 = 1.5: must be in [0, 1) (a fraction of the planned burn)
"""

# No `from __future__ import annotations`: pydantic would evaluate every field's annotation text at import.

from typing import Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["FailureModes", "ThirdManeuver", "MODE_NAMES"]

#: The failure modes, in the order of the report's table.
MODE_NAMES = ("nominal_no_third_maneuver", "burn2_missed", "burn2_timing", "burn2_direction", "burn2_partial",
              "deployer_weak", "deployer_late", "deployer_tipoff", "carrier_drag_area")


class _Sub(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _probability():
    return Field(None, ge=0.0, le=1.0, description="probability of occurrence of the mode (omit if unknown)",
                 json_schema_extra={"unit": "-"})


def _grid_in(obj, mode, name, lo, hi, what, lo_open=False, hi_open=False):
    """``obj`` if every value of the list ``name`` is in the range, else a one-line ValueError."""
    for v in getattr(obj, name):
        if not ((v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)):
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
            raise ValueError(f"failure_modes.{mode}.{name} = {v:g}: must be in {rng} ({what})")
    return obj


class Mode(_Sub):
    """A failure mode without parameters; its probability of occurrence needs its source
    (an FMECA, a heritage figure: issue 30), else the mode is "not assessed"."""

    enabled: bool = Field(True, description="analyse this mode")
    probability: Optional[float] = _probability()
    probability_source: Optional[str] = Field(None, min_length=1, max_length=500, description="where probability "
                                              "comes from (an FMECA, a heritage figure)", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _source(self):
        if self.probability is not None and self.probability_source is None:
            raise ValueError(f"failure_modes: probability = {self.probability:g} needs its probability_source "
                             "(an FMECA, a heritage figure)")
        return self


class Burn2Timing(Mode):
    """Burn 2 late (> 0) or early (< 0) by a grid of carrier revolutions."""

    offsets_orbits: list[float] = Field([-1.0, -0.5, -0.25, 0.25, 0.5, 1.0], min_length=1, max_length=50,
                                        description="burn 2 time offsets [orbits]", json_schema_extra={"unit": "orbit"})

    @model_validator(mode="after")
    def _grid(self):
        return _grid_in(self, "burn2_timing", "offsets_orbits", -1.0, 1.0, "at most one orbit early or late")


class Burn2Direction(Mode):
    """Burn 2 reversed, or with two of its RTN axes swapped."""

    cases: list[Literal["reversed", "swap_rt", "swap_tn", "swap_rn"]] = Field(
        ["reversed", "swap_rt", "swap_tn"], min_length=1, description="wrong directions analysed")


class Burn2Partial(Mode):
    """Burn 2 delivers only a fraction f2 of its planned impulse."""

    f2: list[float] = Field([0.25, 0.5, 0.75], min_length=1, max_length=50, description="delivered fractions [-]",
                            json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _grid(self):
        return _grid_in(self, "burn2_partial", "f2", 0.0, 1.0, "a fraction of the planned burn", hi_open=True)


class DeployerWeak(Mode):
    """The deployer's spring delivers a fraction f1 of its impulse."""

    f1: list[float] = Field([0.3, 0.5, 0.7], min_length=1, max_length=50, description="delivered fractions [-]",
                            json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _grid(self):
        return _grid_in(self, "deployer_weak", "f1", 0.0, 1.0, "a fraction of the nominal push", lo_open=True,
                        hi_open=True)


class DeployerLate(Mode):
    """The deployer sticks and releases late; the carrier still burns at the planned time."""

    delays_orbits: list[float] = Field([0.125, 0.25, 0.5], min_length=1, max_length=50,
                                       description="release delays [orbits]", json_schema_extra={"unit": "orbit"})
    f1: float = Field(0.5, gt=0.0, le=1.0, description="fraction of the push delivered by the late release [-]",
                      json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _grid(self):
        return _grid_in(self, "deployer_late", "delays_orbits", 0.0, 1.0, "at most one orbit late", lo_open=True)


class DeployerTipoff(Mode):
    """The push leaves at a tip-off angle from its planned direction (worst of four azimuths)."""

    angles_deg: list[float] = Field([5.0, 15.0, 30.0], min_length=1, max_length=50,
                                    description="tip-off angles [deg]", json_schema_extra={"unit": "deg"})

    @model_validator(mode="after")
    def _grid(self):
        return _grid_in(self, "deployer_tipoff", "angles_deg", 0.0, 90.0, "a cone half angle", lo_open=True)


class CarrierDragArea(Mode):
    """The carrier's drag area scaled after the release (safe-mode attitude): dB shrinks or
    changes sign."""

    area_factors: list[float] = Field([0.5, 2.0, 4.0], min_length=1, max_length=50,
                                      description="carrier drag area / nominal [-]", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _grid(self):
        return _grid_in(self, "carrier_drag_area", "area_factors", 0.0, 100.0, "a positive scale", lo_open=True)


class FailureModes(_Sub):
    """Failure modes of the release (``safesep contingency``): each propagated with the
    nonlinear model (both bodies, J2, drag) over ``window_days``."""

    window_days: float = Field(7.0, gt=0.0, le=60.0, description="propagation window after the release",
                               json_schema_extra={"unit": "day"})
    samples: int = Field(16, ge=0, le=100_000, description="dispersed samples per mode case (probability of "
                         "recontact)", json_schema_extra={"unit": "-"})
    max_samples: int = Field(4096, ge=1, le=100_000, description="most dispersed samples of a mode whose "
                             "probability sizes its Monte Carlo (threshold / probability resolved)",
                             json_schema_extra={"unit": "-"})
    nodes_per_rev: int = Field(64, ge=16, le=1024, description="output nodes per revolution",
                               json_schema_extra={"unit": "-"})
    nominal_no_third_maneuver: Mode = Mode()
    burn2_missed: Mode = Mode()
    burn2_timing: Burn2Timing = Burn2Timing()
    burn2_direction: Burn2Direction = Burn2Direction()
    burn2_partial: Burn2Partial = Burn2Partial()
    deployer_weak: DeployerWeak = DeployerWeak()
    deployer_late: DeployerLate = DeployerLate()
    deployer_tipoff: DeployerTipoff = DeployerTipoff()
    carrier_drag_area: CarrierDragArea = CarrierDragArea()


class ThirdManeuver(_Sub):
    """The drift-removal maneuver of the paper's mission: a carrier double burn half a
    revolution apart (Eq. 7 with du = pi), planned on the deployed satellite's mean ROE as
    orbit determination knows them."""

    time_after_release_s: Optional[float] = Field(None, gt=0.0, le=60 * 86400.0, description="first burn "
                                                  "(omit: E24)", json_schema_extra={"unit": "s"})
    target_adlambda_m: Optional[float] = Field(None, ge=-1e6, le=1e6, description="aimed along-track separation "
                                               "a dlambda (omit: keep the estimated one)", json_schema_extra={"unit": "m"})
    od_sigma_roe_m: list[float] = Field([2.0, 300.0, 10.0, 10.0, 10.0, 10.0], min_length=6, max_length=6,
                                        description="orbit-determination 1-sigma errors of the dimensional mean ROE "
                                        "(a da, a dlambda, a dex, a dey, a dix, a diy; radar tracking)",
                                        json_schema_extra={"unit": "m"})
    samples: int = Field(32, ge=1, le=100_000, description="orbit-determination and execution error samples",
                         json_schema_extra={"unit": "-"})
    drift_limit_m_rev: float = Field(30.0, gt=0.0, le=1e6, description="largest acceptable along-track drift "
                                     "after the maneuver", json_schema_extra={"unit": "m/orbit"})

    @model_validator(mode="after")
    def _sigmas(self):
        for v in self.od_sigma_roe_m:
            if not 0.0 <= v <= 1e5:
                raise ValueError(f"third_maneuver.od_sigma_roe_m = {v:g} m: must be in [0, 1e+05] m")
        return self
