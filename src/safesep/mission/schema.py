"""The mission description: carrier, bodies, deployer, constraints, aimed orbit, error levels
and Monte Carlo settings, validated with pydantic. Units are in the key names.

The built-in default is the paper's BIROS/AVANTI case (Wermuth, Gaias, D'Amico 2015).

Files are read by :mod:`safesep.mission.files`.

>>> from safesep.mission.files import default_mission
>>> m = default_mission()
>>> m.deployer.dv_m_s, m.deployer.u1_deg, m.aim.ade_m, m.aim.adi_m
(1.41, 88.0, 590.0, 400.0)
"""

# No `from __future__ import annotations`: pydantic would evaluate every field's annotation text at import.

import math
from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, Field, ValidationError, model_validator

from .acceptance import Acceptance, Camera, Document, check_waiver_authority
from .failuremodes import FailureModes, ThirdManeuver
from .conjunction import ConjunctionSettings
from ..errors import InputError
from .solar import SolarScenarios
from .envelope import EarlyPhase, Envelope
from .operations import Operations
from .fieldtext import field_info_at, one_line, unit_at
from .forcesettings import Drag, Dynamics, fast_model_moved
from .base import Section as _Section
from .hardbody import HardBody
from .stations import ContactRelease, GroundStation, U1Deg
from .optimizesection import Optimize

__all__ = ["Mission", "MissionError", "unit_of", "field_info", "SECTIONS"]

#: Sections of a mission file, in the order reports show them.
SECTIONS = ("carrier", "deployed", "deployer", "constraints", "aim", "errors", "drag", "hard_body", "montecarlo",
            "acceptance", "camera", "dynamics", "contact", "document", "conjunction")


def _ordered(section_obj, section, low, high):
    """``section_obj`` if its field ``high`` exceeds ``low``, else a ValueError naming both
    fields with their unit (a window of two fields, e.g. the along-track window)."""
    lo, hi = getattr(section_obj, low), getattr(section_obj, high)
    if hi <= lo:
        unit = type(section_obj).model_fields[high].json_schema_extra["unit"]
        raise ValueError(f"{section}.{high} = {hi:g} {unit}: must be greater than {section}.{low} = {lo:g} {unit}")
    return section_obj


class Carrier(_Section):
    """The maneuvering carrier and its near-circular orbit."""

    name: str = Field("BIROS", max_length=200, description="carrier name", json_schema_extra={"unit": "-"})
    altitude_m: float = Field(515e3, ge=150e3, le=40000e3, description="altitude above R_E", json_schema_extra={"unit": "m"})
    inclination_deg: float = Field(97.4, ge=0.0, le=180.0, description="inclination", json_schema_extra={"unit": "deg"})
    eccentricity: float = Field(0.0, ge=0.0, lt=0.01, description="eccentricity (near-circular model)", json_schema_extra={"unit": "-"})
    raan_deg: float = Field(0.0, ge=0.0, lt=360.0, description="right ascension of the ascending node", json_schema_extra={"unit": "deg"})
    mass_kg: float = Field(140.0, ge=1e-3, le=1e6, description="mass", json_schema_extra={"unit": "kg"})
    area_m2: float = Field(0.48, ge=1e-6, le=1e3, description="drag cross-section", json_schema_extra={"unit": "m^2"})
    drag_coefficient: float = Field(2.3, gt=0.0, le=10.0, description="drag coefficient c_D", json_schema_extra={"unit": "-"})
    # CCSDS exchange (issue 11): the carrier's place on its orbit at the mission epoch, its ID, its engine.
    argp_deg: float = Field(0.0, ge=0.0, lt=360.0, description="argument of perigee (mean)", json_schema_extra={"unit": "deg"})
    u_epoch_deg: float = Field(0.0, ge=0.0, lt=360.0, description="mean argument of latitude at the mission epoch",
                               json_schema_extra={"unit": "deg"})
    object_id: str = Field("CARRIER", min_length=1, max_length=64, description="CCSDS OBJECT_ID "
                           "(e.g. the international designator)", json_schema_extra={"unit": "-"})
    isp_s: Optional[float] = Field(None, gt=0.0, le=1e5, description="specific impulse of the carrier's "
                                   "thruster (gives MAN_DELTA_MASS); omit if unknown", json_schema_extra={"unit": "s"})


class Deployed(_Section):
    """The released satellite (no orbit control)."""

    name: str = Field("picosatellite", max_length=200, description="released satellite name",
                      json_schema_extra={"unit": "-"})
    mass_kg: float = Field(1.0, ge=1e-3, le=1e4, description="mass", json_schema_extra={"unit": "kg"})
    area_m2: float = Field(0.01, ge=1e-6, le=1e2, description="drag cross-section", json_schema_extra={"unit": "m^2"})
    drag_coefficient: float = Field(2.3, gt=0.0, le=10.0, description="drag coefficient c_D", json_schema_extra={"unit": "-"})
    object_id: str = Field("DEPLOYED", min_length=1, max_length=64, description="CCSDS OBJECT_ID "
                           "(e.g. the international designator)", json_schema_extra={"unit": "-"})


def _offset(v):
    """Three finite components in [-1000, 1000] m (the hard-body sizes' range), or a ValueError."""
    if len(v) != 3 or not all(math.isfinite(x) and abs(x) <= 1e3 for x in v):
        shown = "[" + ", ".join(f"{x:g}" for x in v) + "]"
        raise ValueError(f"deployer.offset_rtn_m = {shown} m: must be three numbers in [-1000, 1000] m")
    return v


_Offset = Annotated[list[float], AfterValidator(_offset)]


class Deployer(_Section):
    """The spring deployer (POD): first impulse, magnitude fixed, direction free."""

    dv_m_s: float = Field(1.41, gt=0.0, le=20.0, description="impulse magnitude δv", json_schema_extra={"unit": "m/s"})
    error_fraction: float = Field(0.1, gt=0.0, lt=1.0,
                                  description="design error ẽ as a fraction of δv (Eq. 11)", json_schema_extra={"unit": "-"})
    u1_deg: U1Deg = Field(88.0, description="separation mean argument of latitude u1, or \"contact\" (the first "
                          "ground contact that fits, the contact section)", json_schema_extra={"unit": "deg"})
    release_revolution: int = Field(0, ge=0, le=100_000, description="crossings of u1 after the epoch before the "
                                    "release (set by u1_deg = \"contact\")", json_schema_extra={"unit": "-"})
    offset_rtn_m: _Offset = Field([-0.30, -0.04, 0.10], min_length=3, max_length=3, description="the deployer's "
                                  "exit point from the carrier's centre of mass, carrier RTN axes at the release "
                                  "(recontact at release, issue 23)", json_schema_extra={"unit": "m"})

    @model_validator(mode="after")
    def _revolution(self):  # the contact search gives the revolution: a given one would be replaced silently
        if self.u1_deg == "contact" and self.release_revolution != 0:
            raise ValueError(f"deployer.release_revolution = {self.release_revolution}: must be 0 (or left out) with "
                             "deployer.u1_deg = \"contact\" (the contact search gives the release's revolution)")
        return self


class Constraints(_Section):
    """Operative constraints of Table 1."""

    configuration: Literal["leading", "following"] = Field(
        "leading", description="deployed satellite leading (anti-parallel e/i) or following (parallel)", json_schema_extra={"unit": "-"})
    adlambda_min_m: float = Field(5000.0, gt=0.0, le=1e6, description="radar separability: smallest aδλ_F", json_schema_extra={"unit": "m"})
    adlambda_max_m: float = Field(10000.0, gt=0.0, le=1e6, description="camera detectability: largest aδλ_F", json_schema_extra={"unit": "m"})
    camera_half_fov_r_deg: float = Field(6.8, gt=0.0, lt=90.0, description="camera half FOV, radial", json_schema_extra={"unit": "deg"})
    camera_half_fov_n_deg: float = Field(9.15, gt=0.0, lt=90.0, description="camera half FOV, normal", json_schema_extra={"unit": "deg"})
    min_rn_distance_m: float = Field(150.0, gt=0.0, le=1e5, description="minimum R–N separation after burn 2 "
                                     "(passive safety)", json_schema_extra={"unit": "m"})
    min_distance_3d_m: float = Field(150.0, gt=0.0, le=1e5, description="minimum 3-D distance between the bodies "
                                     "from the release to E24", json_schema_extra={"unit": "m"})
    evaporation_m: float = Field(50000.0, gt=0.0, le=1e8, description="evaporation distance in aδλ", json_schema_extra={"unit": "m"})

    @model_validator(mode="after")
    def _window(self):
        return _ordered(self, "constraints", "adlambda_min_m", "adlambda_max_m")


class Aim(_Section):
    """Aimed final relative orbit (Eq. 16) and the maneuver spacing k (Eq. 15)."""

    ade_m: float = Field(590.0, gt=0.0, le=1e6, description="aimed aδe_F", json_schema_extra={"unit": "m"})
    adi_m: float = Field(400.0, gt=0.0, le=1e6, description="aimed aδi_F", json_schema_extra={"unit": "m"})
    k: Optional[int] = Field(3, ge=1, le=999, description="half revolutions between the maneuvers, odd "
                             "(Eq. 15)", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _odd(self):
        if self.k is not None and self.k % 2 == 0:
            raise ValueError(f"aim.k = {self.k}: must be an odd whole number (Eq. 10 holds for du = k pi, k odd)")
        return self


class Errors(_Section):
    """Dispersions of the Monte Carlo (Eq. 23) and the design's error level."""

    sigma_f1: float = Field(0.1, ge=0.0, le=1.0, description="deployer performance factor f1 standard deviation", json_schema_extra={"unit": "-"})
    sigma_f2: float = Field(0.05, ge=0.0, le=1.0, description="thruster performance factor f2 standard deviation", json_schema_extra={"unit": "-"})
    attitude_sigma_arcsec: float = Field(30.0, ge=0.0, le=36000.0, description="attitude error standard deviation per axis", json_schema_extra={"unit": "arcsec"})
    delta_b_sigma_fraction: float = Field(0.2, ge=0.0, le=2.0, description="relative standard deviation of ΔB", json_schema_extra={"unit": "-"})
    p_sigma_level: float = Field(3.0, gt=0.0, le=10.0, description="nσ under-performance the lower bound of p is sized for (Eqs. 21–22)", json_schema_extra={"unit": "-"})


class MonteCarlo(_Section):
    """Monte Carlo settings."""

    samples: int = Field(100_000, ge=1, le=10**10, description="number of samples", json_schema_extra={"unit": "-"})
    seed: int = Field(2015, ge=0, lt=2**63, description="random seed", json_schema_extra={"unit": "-"})
    p_m_s: float = Field(0.055, ge=0.0, le=10.0, description="drift-reduction parameter |p|", json_schema_extra={"unit": "m/s"})
    e24_hours: float = Field(24.0, gt=0.0, le=1000.0, description="E24 epoch after the second maneuver", json_schema_extra={"unit": "h"})
    chunk_size: int = Field(65536, ge=1024, le=2**24, description="samples per chunk", json_schema_extra={"unit": "-"})
    p_grid_start_m_s: float = Field(0.0, ge=0.0, le=10.0, description="p sweep start", json_schema_extra={"unit": "m/s"})
    p_grid_stop_m_s: float = Field(0.12, ge=0.0, le=10.0, description="p sweep stop", json_schema_extra={"unit": "m/s"})
    p_grid_count: int = Field(121, ge=2, le=100_000, description="p sweep values", json_schema_extra={"unit": "-"})
    evaporation_weight: float = Field(1.0, ge=0.0, le=1e6, description="weight of evaporation in the risk sum", json_schema_extra={"unit": "-"})
    rng: Literal["counter", "numpy-blocks"] = Field(
        "counter", description="random streams: counter (Philox4x32-10 by sample index, drawn in the compiled "
        "kernel; the default since safesep 0.2) or numpy-blocks (numpy's Philox per block of 65536 samples: the "
        "seed -> numbers mapping of safesep 0.1)", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _grid(self):
        return _ordered(self, "montecarlo", "p_grid_start_m_s", "p_grid_stop_m_s")




class Ccsds(_Section):
    """CCSDS exchange files (OPM, OEM; CCSDS 502.0-B-3)."""

    originator: str = Field("SAFESEP", min_length=1, max_length=64, description="CCSDS ORIGINATOR",
                            json_schema_extra={"unit": "-"})
    oem_step_s: float = Field(60.0, gt=0.0, le=600.0, description="OEM step (interpolation error "
                              "below 1 cm at 60 s in LEO)", json_schema_extra={"unit": "s"})


def _check_epoch(text):
    from ..physics.timescales import utc_iso_to_tai_s

    utc_iso_to_tai_s(text)  # InputError (a ValueError) with a one-line message
    return text


class Mission(_Section):
    """A whole mission description. A user's file gives every physical parameter
    (:data:`safesep.mission.inputs.REQUIRED`); the defaults here are the built-in BIROS/AVANTI values,
    used only for numerical settings and by :func:`default_mission`."""

    name: str = Field("BIROS/AVANTI picosatellite release (Wermuth, Gaias, D'Amico 2015)", max_length=200,
                      description="mission name", json_schema_extra={"unit": "-"})
    carrier: Carrier = Carrier()
    deployed: Deployed = Deployed()
    deployer: Deployer = Deployer()
    constraints: Constraints = Constraints()
    aim: Aim = Aim()
    errors: Errors = Errors()
    drag: Drag = Drag()
    montecarlo: MonteCarlo = MonteCarlo()
    dynamics: Dynamics = Dynamics()
    acceptance: Acceptance = Acceptance()
    camera: Camera = Camera()
    hard_body: HardBody = HardBody()
    epoch: str = Field("2026-01-01T00:00:00.000", description="mission epoch, UTC, ISO 8601",
                       json_schema_extra={"unit": "UTC"})
    carrier_opm: Optional[str] = Field(None, description="CCSDS OPM (KVN or XML) of the carrier's state, "
                                       "replacing the carrier's elements and the epoch",
                                       json_schema_extra={"unit": "-"})
    carrier_tle: Optional[list[str]] = Field(None, min_length=2, max_length=2, description="two-line element set "
                                             "of the carrier, [line1, line2], propagated with SGP4 to the epoch, "
                                             "replacing the carrier's elements", json_schema_extra={"unit": "-"})
    carrier_omm: Optional[str] = Field(None, description="CCSDS OMM (KVN or XML) of the carrier's SGP4 elements, "
                                       "propagated to the epoch, replacing the carrier's elements",
                                       json_schema_extra={"unit": "-"})
    ccsds: Ccsds = Ccsds()
    document: Document = Document()
    ground_station: list[GroundStation] = Field([], max_length=100, description="ground stations (issue 26)")
    contact: ContactRelease = ContactRelease()
    optimize: Optimize = Optimize()
    failure_modes: FailureModes = FailureModes()
    third_maneuver: ThirdManeuver = ThirdManeuver()
    solar_scenarios: SolarScenarios = SolarScenarios()  # issue 26: mission.solar
    envelope: Envelope = Envelope()  # issue 30: mission.envelope (the envelope verdict)
    early_phase: EarlyPhase = EarlyPhase()
    operations: Operations = Operations()  # issues 30 and 33: the recovery's reaction and the operations plan
    conjunction: ConjunctionSettings = ConjunctionSettings()  # issue 32: mission.conjunction

    @model_validator(mode="before")
    @classmethod
    def _fast_model_moved(cls, data):
        return fast_model_moved(data)

    @model_validator(mode="after")
    def _hard_body_below_min_rn(self):
        lim = self.constraints.min_rn_distance_m
        rc, rd, total = self.hard_body.radii_m()
        for name, r in (("carrier", rc), ("deployed", rd)):
            if r > lim:
                raise ValueError(f"hard_body.{name}_m: radius {r:g} m: must be <= constraints.min_rn_distance_m "
                                 f"= {lim:g} m")
        if total > lim:
            raise ValueError(f"hard_body: combined radius {total:g} m (carrier {rc:g} + deployed {rd:g}): must be "
                             f"<= constraints.min_rn_distance_m = {lim:g} m")
        if total > self.constraints.min_distance_3d_m:
            raise ValueError(f"hard_body: combined radius {total:g} m (carrier {rc:g} + deployed {rd:g}): must be "
                             f"<= constraints.min_distance_3d_m = {self.constraints.min_distance_3d_m:g} m")
        return self

    @model_validator(mode="after")
    def _waiver_authority(self):
        check_waiver_authority(self.acceptance, self.document)
        return self

    @model_validator(mode="after")
    def _camera_before_e24(self):
        e24_s = 3600.0 * self.montecarlo.e24_hours
        if self.camera.window_end_s > e24_s:
            raise ValueError(f"camera.window_end_s = {self.camera.window_end_s:g} s: must be at most E24, "
                             f"montecarlo.e24_hours = {self.montecarlo.e24_hours:g} h = {e24_s:g} s after burn 2")
        return self

    @model_validator(mode="after")
    def _nrlmsis_alone(self):  # the nonlinear model takes the NRLMSIS field: no second density model
        if self.drag.model == "nrlmsis" and self.dynamics.density_model != "constant":
            raise ValueError(f"dynamics.density_model = {self.dynamics.density_model!r}: must be 'constant' with "
                             "drag.model = 'nrlmsis' (the nonlinear model takes the NRLMSIS field)")
        return self

    @model_validator(mode="after")
    def _one_carrier_source(self):
        given = [k for k in ("carrier_opm", "carrier_tle", "carrier_omm") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"{given[0]} and {given[1]}: give at most one of them (each gives the carrier's orbit)")
        return self

    @model_validator(mode="after")
    def _epoch_utc(self):
        _check_epoch(self.epoch)
        return self

    def replace(self, **sections):
        """Copy with some values changed: ``m.replace(montecarlo={"p_m_s": 0.0})``."""
        data = self.model_dump()
        for key, value in sections.items():
            if isinstance(value, dict):
                data.setdefault(key, {}).update(value)  # an unknown section: the validation names it
            else:
                data[key] = value
        try:
            return Mission.model_validate(data)
        except ValidationError as exc:
            raise MissionError(_one_line(exc, "mission")) from None


def field_info(loc):
    """The pydantic ``FieldInfo`` of the mission field at ``loc`` (keys), or None."""
    return field_info_at(Mission, loc)


def unit_of(loc):
    """Unit of the mission field at ``loc``, from its ``json_schema_extra`` ("-" if none).

    >>> unit_of(("deployer", "dv_m_s")), unit_of(("aim", "k")), unit_of(("nowhere",))
    ('m/s', '-', '-')
    """
    return unit_at(Mission, loc)


def _one_line(exc: ValidationError, source: str) -> str:
    """The first error of ``exc`` as one line (:func:`safesep.mission.fieldtext.one_line` of the mission)."""
    return one_line(exc, source, Mission)


class MissionError(InputError):
    """A mission file that does not validate; the message is one line."""

    def __init__(self, message):
        Exception.__init__(self, message)
        self.field = None
