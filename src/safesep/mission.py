"""The mission description: carrier, bodies, deployer, constraints, aimed orbit, error levels
and Monte Carlo settings, validated with pydantic. Units are in the key names.

The built-in default is the paper's BIROS/AVANTI case (Wermuth, Gaias, D'Amico 2015).

>>> m = default_mission()
>>> m.deployer.dv_m_s, m.deployer.u1_deg, m.aim.ade_m, m.aim.adi_m
(1.41, 88.0, 590.0, 400.0)
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import InputError

__all__ = ["Mission", "default_mission", "load_mission", "mission_from_dict", "DEFAULT_MISSION_TOML"]

DEFAULT_MISSION_TOML = "biros_avanti.toml"


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Carrier(_Section):
    """The maneuvering carrier and its near-circular orbit."""

    name: str = "BIROS"
    altitude_m: float = Field(515e3, ge=150e3, le=40000e3, description="altitude above R_E [m]")
    inclination_deg: float = Field(97.4, ge=0.0, le=180.0, description="inclination [deg]")
    eccentricity: float = Field(0.0, ge=0.0, lt=0.01, description="eccentricity [-] (near-circular model)")
    raan_deg: float = Field(0.0, ge=0.0, lt=360.0, description="right ascension of the ascending node [deg]")
    mass_kg: float = Field(140.0, ge=1e-3, le=1e6, description="mass [kg]")
    area_m2: float = Field(0.48, ge=1e-6, le=1e3, description="drag cross-section [m^2] (0.8 m x 0.6 m)")
    drag_coefficient: float = Field(2.3, gt=0.0, le=10.0, description="drag coefficient c_D [-]")


class Deployed(_Section):
    """The released satellite (no orbit control)."""

    name: str = "picosatellite"
    mass_kg: float = Field(1.0, ge=1e-3, le=1e4, description="mass [kg]")
    area_m2: float = Field(0.01, ge=1e-6, le=1e2, description="drag cross-section [m^2] (0.1 m x 0.1 m)")
    drag_coefficient: float = Field(2.3, gt=0.0, le=10.0, description="drag coefficient c_D [-]")


class Deployer(_Section):
    """The spring deployer (POD): first impulse, magnitude fixed, direction free."""

    dv_m_s: float = Field(1.41, gt=0.0, le=20.0, description="impulse magnitude delta-v [m/s]")
    error_fraction: float = Field(0.1, gt=0.0, lt=1.0,
                                  description="design error e~ as a fraction of dv [-] (Eq. 11)")
    u1_deg: float = Field(88.0, ge=0.0, lt=360.0, description="separation mean argument of latitude u1 [deg]")


class Constraints(_Section):
    """Operative constraints of Table 1."""

    configuration: Literal["leading", "following"] = Field(
        "leading", description="deployed satellite leading (anti-parallel e/i) or following (parallel)")
    adlambda_min_m: float = Field(5000.0, gt=0.0, le=1e6, description="radar separability, min a dlambda_F [m]")
    adlambda_max_m: float = Field(10000.0, gt=0.0, le=1e6, description="camera detectability, max a dlambda_F [m]")
    camera_half_fov_r_deg: float = Field(6.8, gt=0.0, lt=90.0, description="camera half FOV, radial [deg]")
    camera_half_fov_n_deg: float = Field(9.15, gt=0.0, lt=90.0, description="camera half FOV, normal [deg]")
    min_rn_distance_m: float = Field(150.0, gt=0.0, le=1e5, description="minimum R-N distance [m]")
    evaporation_m: float = Field(50000.0, gt=0.0, le=1e8, description="evaporation distance, a dlambda [m]")

    @model_validator(mode="after")
    def _window(self):
        if self.adlambda_max_m <= self.adlambda_min_m:
            raise ValueError(f"constraints.adlambda_max_m = {self.adlambda_max_m:g} m: must be greater than "
                             f"constraints.adlambda_min_m = {self.adlambda_min_m:g} m")
        return self


class Aim(_Section):
    """Aimed final relative orbit (Eq. 16) and the maneuver spacing k (Eq. 15)."""

    ade_m: float = Field(590.0, gt=0.0, le=1e6, description="aimed a de_F [m]")
    adi_m: float = Field(400.0, gt=0.0, le=1e6, description="aimed a di_F [m]")
    k: Optional[int] = Field(3, ge=1, le=999, description="half revolutions between the maneuvers, odd; "
                             "omit for the largest admissible")

    @model_validator(mode="after")
    def _odd(self):
        if self.k is not None and self.k % 2 == 0:
            raise ValueError(f"aim.k = {self.k}: must be an odd whole number (Eq. 10 holds for du = k pi, k odd)")
        return self


class Errors(_Section):
    """Dispersions of the Monte Carlo (Eq. 23) and the design's error level."""

    sigma_f1: float = Field(0.1, ge=0.0, le=1.0, description="deployer performance factor f1 standard deviation [-]")
    sigma_f2: float = Field(0.05, ge=0.0, le=1.0, description="thruster performance factor f2 standard deviation [-]")
    attitude_sigma_arcsec: float = Field(30.0, ge=0.0, le=36000.0, description="attitude error standard deviation per axis [arcsec]")
    delta_b_sigma_fraction: float = Field(0.2, ge=0.0, le=2.0, description="relative standard deviation of dB [-]")
    p_sigma_level: float = Field(3.0, gt=0.0, le=10.0, description="n-sigma under-performance for p (Eqs. 21-22) [-]")


class Drag(_Section):
    """Differential drag, Eqs. (24)-(25)."""

    enabled: bool = True
    density_kg_m3: float = Field(1e-12, ge=0.0, le=1e-6, description="atmospheric density rho [kg/m^3]")


class Dynamics(_Section):
    """Forces of the nonlinear (numerical) propagation, :mod:`safesep.propagation`. The paper's
    setting is the default: J2, constant density ([drag] density_kg_m3), atmosphere at rest.
    Drag acts when [drag] enabled is true, on each body with its own B = c_D A / m."""

    zonal_degree: int = Field(2, ge=0, le=6, json_schema_extra={"unit": "-"},
                              description="gravity field: 0 point mass, 2 J2, up to 6 (J2..J6) [-]")
    density_model: Literal["constant", "exponential"] = Field(
        "constant", description="'constant' ([drag] density_kg_m3, the paper's) or 'exponential' "
        "(rho_ref_kg_m3 at h_ref_m, scale_height_m)")
    # The exponential model's values (Vallado, Fundamentals of Astrodynamics, Table 8-4, 500-600 km);
    # a file that chooses "exponential" must give all three.
    rho_ref_kg_m3: float = Field(6.967e-13, gt=0.0, le=1e-3, json_schema_extra={"unit": "kg/m^3"},
                                 description="exponential model: density at h_ref_m [kg/m^3]")
    h_ref_m: float = Field(500e3, ge=0.0, le=2e6, json_schema_extra={"unit": "m"},
                           description="exponential model: reference altitude above R_E [m]")
    scale_height_m: float = Field(63822.0, gt=0.0, le=1e6, json_schema_extra={"unit": "m"},
                                  description="exponential model: density scale height [m]")
    rotating_atmosphere: bool = Field(False, description="atmosphere co-rotating with the Earth (omega_E about z)")

    @model_validator(mode="after")
    def _complete(self):
        if self.zonal_degree == 1:
            raise ValueError("dynamics.zonal_degree = 1: must be 0 (point mass) or 2..6 (J2..J6)")
        if self.density_model == "exponential":
            for name, unit in (("rho_ref_kg_m3", "kg/m^3"), ("h_ref_m", "m"), ("scale_height_m", "m")):
                if name not in self.model_fields_set:
                    raise ValueError(f"dynamics.{name} is missing: dynamics.density_model = 'exponential' "
                                     f"needs rho_ref_kg_m3, h_ref_m and scale_height_m ({name} in {unit})")
        return self


class MonteCarlo(_Section):
    """Monte Carlo settings."""

    samples: int = Field(100_000, ge=1, le=10**10, description="number of samples [-]")
    seed: int = Field(2015, ge=0, lt=2**63, description="random seed [-]")
    p_m_s: float = Field(0.055, ge=0.0, le=10.0, description="drift-reduction parameter |p| [m/s]")
    e24_hours: float = Field(24.0, gt=0.0, le=1000.0, description="E24 epoch after the second maneuver [h]")
    chunk_size: int = Field(65536, ge=1024, le=2**24, description="samples per chunk [-]")
    p_grid_start_m_s: float = Field(0.0, ge=0.0, le=10.0, description="p sweep start [m/s]")
    p_grid_stop_m_s: float = Field(0.12, ge=0.0, le=10.0, description="p sweep stop [m/s]")
    p_grid_count: int = Field(121, ge=2, le=100_000, description="p sweep values [-]")
    evaporation_weight: float = Field(1.0, ge=0.0, le=1e6, description="weight of evaporation in the risk sum [-]")


class Mission(_Section):
    """A whole mission description (all sections optional: defaults are BIROS/AVANTI)."""

    name: str = "BIROS/AVANTI picosatellite release (Wermuth, Gaias, D'Amico 2015)"
    carrier: Carrier = Carrier()
    deployed: Deployed = Deployed()
    deployer: Deployer = Deployer()
    constraints: Constraints = Constraints()
    aim: Aim = Aim()
    errors: Errors = Errors()
    drag: Drag = Drag()
    montecarlo: MonteCarlo = MonteCarlo()
    dynamics: Dynamics = Dynamics()

    def replace(self, **sections):
        """Copy with some values changed: ``m.replace(montecarlo={"p_m_s": 0.0})``."""
        data = self.model_dump()
        for key, value in sections.items():
            if isinstance(value, dict):
                data[key].update(value)
            else:
                data[key] = value
        return mission_from_dict(data)


def _units_of(loc):
    field = loc[-1] if loc else ""
    for suffix, unit in (("_m_s", "m/s"), ("_m2_kg", "m^2/kg"), ("_kg_m3", "kg/m^3"), ("_m2", "m^2"),
                         ("_kg", "kg"), ("_deg", "deg"), ("_arcsec", "arcsec"), ("_hours", "h"), ("_m", "m")):
        if str(field).endswith(suffix):
            return unit
    return "-"


#: What a wrong-typed value must be, by pydantic error type.
_TYPE_TEXT = {"float_type": "a number", "float_parsing": "a number", "int_type": "a whole number",
              "int_parsing": "a whole number", "int_from_float": "a whole number", "bool_type": "true or false",
              "bool_parsing": "true or false", "string_type": "a string (in quotes)"}


def _show(value, limit=60):
    """Short one-line repr of an offending value."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _model_at(loc):
    """The section model at ``loc`` (a tuple of keys), or None."""
    model = Mission
    for part in loc:
        try:
            model = model.model_fields[part].annotation
        except (KeyError, AttributeError):
            return None
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def _one_line(exc: ValidationError, source: str) -> str:
    err = exc.errors()[0]
    loc = tuple(str(p) for p in err["loc"])
    field = ".".join(loc) if loc else "mission"
    kind = err["type"]
    ctx = err.get("ctx") or {}
    unit = _units_of(loc)
    unit_txt = "" if unit == "-" else f" {unit}"
    value = _show(err.get("input"))
    if kind == "extra_forbidden":
        parent = _model_at(loc[:-1])
        where = "at the top level" if len(loc) == 1 else f"in [{'.'.join(loc[:-1])}]"
        allowed = f" (allowed {where}: {', '.join(parent.model_fields)})" if parent is not None else ""
        return f"{source}: unknown key {field}{allowed}"
    if kind == "missing":
        return f"{source}: missing key {field}"
    if kind == "value_error":
        return f"{source}: {str(ctx.get('error', err['msg']))}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return f"{source}: {field} = {value}: must be a table (a [{field}] section)"
    bounds = {"greater_than": "> {gt}", "greater_than_equal": ">= {ge}", "less_than": "< {lt}",
              "less_than_equal": "<= {le}"}
    if kind in bounds:
        allowed = bounds[kind].format(**ctx)
        lim = _bounds_of(loc)
        if lim:
            allowed = lim
        return f"{source}: {field} = {value}{unit_txt}: must be {allowed}{unit_txt}"
    if kind == "literal_error":
        return f"{source}: {field} = {value}: must be one of {ctx.get('expected')}"
    if kind in _TYPE_TEXT:
        lim = _bounds_of(loc)
        return f"{source}: {field} = {value}: must be {_TYPE_TEXT[kind]}" + (f" {lim}{unit_txt}" if lim else unit_txt)
    return f"{source}: {field} = {value}: {err['msg'].lower()}" + (f" (unit {unit})" if unit != "-" else "")


def _bounds_of(loc):
    """Text of the whole allowed range of a field, e.g. 'in [150000, 4e+07]'."""
    model = Mission
    try:
        for part in loc[:-1]:
            model = model.model_fields[part].annotation
        info = model.model_fields[loc[-1]]
    except (KeyError, AttributeError):
        return None
    lo = hi = None
    lo_open = hi_open = False
    for meta in info.metadata:
        for name in ("gt", "ge", "lt", "le"):
            val = getattr(meta, name, None)
            if val is None:
                continue
            if name in ("gt", "ge"):
                lo, lo_open = val, name == "gt"
            else:
                hi, hi_open = val, name == "lt"
    if lo is None or hi is None:
        return None
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def mission_from_dict(data: dict, source: str = "mission") -> Mission:
    """Validated mission from a dict; raises :class:`InputError` with a one-line message."""
    try:
        mission = Mission.model_validate(data)
    except ValidationError as exc:
        raise MissionError(_one_line(exc, source)) from None
    return mission


class MissionError(InputError):
    """A mission file that does not validate; the message is one line."""

    def __init__(self, message):
        Exception.__init__(self, message)
        self.field = None


def load_mission(path=None) -> Mission:
    """Load and validate a TOML mission file; ``None`` gives the built-in default."""
    if path is None:
        return default_mission()
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionError(f"{path}: no such mission file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise MissionError(f"{path}: cannot read the mission file ({type(exc).__name__})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MissionError(f"{path}: not valid TOML ({exc})") from None
    return mission_from_dict(data, source=str(path))


def default_mission() -> Mission:
    """The built-in BIROS/AVANTI mission (the paper's values)."""
    text = resources.files("safesep").joinpath("data", DEFAULT_MISSION_TOML).read_text(encoding="utf-8")
    return mission_from_dict(tomllib.loads(text), source=DEFAULT_MISSION_TOML)
