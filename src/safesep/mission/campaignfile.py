"""The file format of release campaigns (issue 25): a mission file whose ``deployed`` is a list
of ``[[deployed]]`` entries, each its own body, deployer (Δv magnitude, ejection time and
direction) and error model, with optional ``[[carrier_burn]]`` entries (carrier maneuvers
between the releases) and a ``[campaign]`` table (window, identification time, constraints,
design limits); every other section is today's mission. A file with a single ``[[deployed]]``
entry is today's single-release mission (:func:`single_release_dict`, used by
:func:`safesep.mission.files.mission_from_dict`). The campaign built from it is
:mod:`safesep.campaign.plan`.

>>> single_release_dict({"deployed": [{"name": "A", "dv_m_s": 1.2}]})["deployer"]
{'dv_m_s': 1.2}
"""

# No `from __future__ import annotations`: pydantic would evaluate every field's annotation text at import.

import math
from typing import Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .fieldtext import bounds_text
from .hardbody import check_hard_body
from .inputs import is_campaign_dict
from .schema import Deployed, MissionError, _one_line

__all__ = ["CampaignSat", "CarrierBurn", "CampaignSettings", "Dispenser", "dispenser_of", "single_release_dict", "is_campaign_dict", "MAX_SATS",
           "MAX_BURNS", "campaign_entries", "campaign_parts", "is_single_release", "direction_norm",
           "DIRECTION_NORM_RANGE", "BODY_FIELDS"]

#: Largest number of deployed satellites (each takes three random streams: of 1..255 for the
#: first 60, wide streams from 256 for the others, :func:`safesep.engine.rng.campaign_streams`).
MAX_SATS = 250
#: Largest number of carrier burns of a campaign (two random streams each).
MAX_BURNS = 27


class _Entry(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


#: Norms [-] a direction (R, T, N) may have: it is normalised, its scale is free within these.
DIRECTION_NORM_RANGE = (1e-9, 1e9)


def direction_norm(values, field):
    """The norm of the direction ``values`` (R, T, N), or a ValueError naming ``field`` unless it
    is three finite numbers whose norm is in :data:`DIRECTION_NORM_RANGE` (a norm that overflows,
    [1e300, 1e300, 0], is refused, not taken for a zero push).

    >>> direction_norm([0.0, -3.0, 4.0], "direction_rtn")
    5.0
    """
    v = np.asarray(values, dtype=float)
    lo, hi = DIRECTION_NORM_RANGE
    with np.errstate(over="ignore", invalid="ignore"):
        norm = float(np.sqrt(np.sum(v * v))) if v.shape == (3,) else math.nan
    if not (np.all(np.isfinite(v)) and lo <= norm <= hi):
        raise ValueError(f"{field} = {list(values)}: must be three finite numbers (R, T, N) of norm in "
                         f"[{lo:g}, {hi:g}] (a direction, normalised)")
    return norm


class CampaignSat(_Entry):
    """One deployed satellite of a campaign: its body, its ejection and its error model."""

    name: str = Field("picosatellite", max_length=200, description="satellite name (unique)", json_schema_extra={"unit": "-"})
    mass_kg: float = Field(Deployed().mass_kg, ge=1e-3, le=1e4, json_schema_extra={"unit": "kg"})
    area_m2: float = Field(Deployed().area_m2, ge=1e-6, le=1e2, json_schema_extra={"unit": "m^2"})
    drag_coefficient: float = Field(Deployed().drag_coefficient, gt=0.0, le=10.0, json_schema_extra={"unit": "-"})
    object_id: str = Field("DEPLOYED", min_length=1, max_length=64, json_schema_extra={"unit": "-"})
    hard_body_m: Optional[float | list[float]] = Field(None, description="hard-body radius or box edges [m] "
                                                       "(else the file's [hard_body] deployed_m)",
                                                       json_schema_extra={"unit": "m"})
    dv_m_s: Optional[float] = Field(None, gt=0.0, le=20.0, description="ejection speed (default: [deployer] dv_m_s)",
                                    json_schema_extra={"unit": "m/s"})
    release_du_deg: Optional[float] = Field(None, ge=0.0, le=36000.0, description="carrier mean argument of "
                                            "latitude after the first release", json_schema_extra={"unit": "deg"})
    release_time_s: Optional[float] = Field(None, ge=0.0, le=1e7, description="time after the first release",
                                            json_schema_extra={"unit": "s"})
    direction_rtn: Optional[list[float]] = Field(None, description="ejection direction in the carrier's RTN frame "
                                                 "(normalised; default: the paper's designed first impulse)")
    sigma_f1: Optional[float] = Field(None, ge=0.0, le=1.0, description="deployer factor 1 sigma "
                                      "(default: [errors] sigma_f1)", json_schema_extra={"unit": "-"})
    attitude_sigma_arcsec: Optional[float] = Field(None, ge=0.0, le=36000.0, description="ejection attitude error "
                                                   "per axis (default: [errors])", json_schema_extra={"unit": "arcsec"})
    dispenser: Optional[str] = Field(None, max_length=200, description="name of its [[campaign.dispenser]] entry "
                                     "(the spring speeds the design may choose)", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _check(self):
        if self.release_du_deg is not None and self.release_time_s is not None:
            raise ValueError(f"deployed '{self.name}': give release_du_deg or release_time_s, not both")
        if self.direction_rtn is not None:
            direction_norm(self.direction_rtn, f"deployed '{self.name}' direction_rtn")
        if self.hard_body_m is not None:
            check_hard_body(f"deployed '{self.name}' hard_body_m", self.hard_body_m)
        return self


class CarrierBurn(_Entry):
    """A carrier maneuver between releases: a commanded impulse, or the paper's second maneuver
    (Eq. 17, reduced by |p| by Eq. 19) that puts the carrier in formation with one satellite."""

    du_deg: Optional[float] = Field(None, ge=0.0, le=36000.0, json_schema_extra={"unit": "deg"},
                                    description="carrier mean argument of latitude after the first release")
    time_s: Optional[float] = Field(None, ge=0.0, le=1e7, json_schema_extra={"unit": "s"},
                                    description="time after the first release")
    dv_rtn_m_s: Optional[list[float]] = Field(None, description="the carrier's commanded impulse (R, T, N) [m/s]")
    formation_with: Optional[str] = Field(None, description="name of the satellite the carrier keeps formation "
                                          "with: the design's second maneuver k pi after its release")

    @model_validator(mode="after")
    def _check(self):
        if (self.dv_rtn_m_s is None) == (self.formation_with is None):
            raise ValueError("carrier_burn: give exactly one of dv_rtn_m_s and formation_with")
        if self.dv_rtn_m_s is not None:
            if len(self.dv_rtn_m_s) != 3 or not all(math.isfinite(x) and abs(x) <= 20.0 for x in self.dv_rtn_m_s):
                raise ValueError(f"carrier_burn.dv_rtn_m_s = {self.dv_rtn_m_s}: must be three numbers in [-20, 20] m/s")
            if (self.du_deg is None) == (self.time_s is None):
                raise ValueError("carrier_burn: give exactly one of du_deg and time_s")
        elif self.du_deg is not None or self.time_s is not None:
            raise ValueError("carrier_burn: a formation_with burn is timed by the design (k pi after the release)")
        return self


class Dispenser(_Entry):
    """A ``[[campaign.dispenser]]`` entry (issue 34): a dispenser type, the range of spring
    (ejection) speeds it offers and where that range comes from; a ``[[deployed]]`` entry names
    its dispenser (``dispenser``), and the design chooses its speed within the range."""

    name: str = Field(..., min_length=1, max_length=200, json_schema_extra={"unit": "-"})
    dv_min_m_s: float = Field(..., gt=0.0, le=20.0, description="slowest spring speed it offers",
                              json_schema_extra={"unit": "m/s"})
    dv_max_m_s: float = Field(..., gt=0.0, le=20.0, description="fastest spring speed it offers",
                              json_schema_extra={"unit": "m/s"})
    source: str = Field("", max_length=2000, description="where the speeds come from", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _check(self):
        if self.dv_max_m_s < self.dv_min_m_s:
            raise ValueError(f"dispenser '{self.name}': dv_max_m_s = {self.dv_max_m_s:g} m/s: must be >= dv_min_m_s "
                             f"= {self.dv_min_m_s:g} m/s")
        return self


class CampaignSettings(_Entry):
    """The ``[campaign]`` table: window, identification time, pair constraints, design limits,
    the screening's dispersion envelope, the dispensers and the close pairs' reporting."""

    window_h: float = Field(24.0, gt=0.0, le=240.0, description="campaign window after the last release",
                            json_schema_extra={"unit": "h"})
    identification_h: float = Field(24.0, gt=0.0, le=240.0, description="time after the last release by which every "
                                    "pair must be radar separable", json_schema_extra={"unit": "h"})
    min_distance_m: Optional[float] = Field(None, gt=0.0, le=1e5, json_schema_extra={"unit": "m"},
                                            description="smallest 3-D distance of any pair (default: [constraints] "
                                            "min_rn_distance_m)")
    separability_m: Optional[float] = Field(None, gt=0.0, le=1e6, json_schema_extra={"unit": "m"},
                                            description="radar separability in mean along-track distance (default: "
                                            "[constraints] adlambda_min_m)")
    axis_rtn: list[float] = Field([0.0, -1.0, 0.0], description="deployer axis in the carrier's RTN frame (design)")
    max_off_axis_deg: float = Field(60.0, ge=0.0, le=180.0, json_schema_extra={"unit": "deg"},
                                    description="largest angle of a designed ejection from axis_rtn")
    spacing_min_s: float = Field(60.0, ge=0.0, le=1e6, description="shortest time between releases (design)",
                                 json_schema_extra={"unit": "s"})
    spacing_max_s: float = Field(1800.0, ge=0.0, le=1e6, description="longest time between releases (design)",
                                 json_schema_extra={"unit": "s"})
    design_candidates: int = Field(200, ge=4, le=100_000, json_schema_extra={"unit": "-"})
    design_samples: int = Field(2000, ge=10, le=10**7, json_schema_extra={"unit": "-"})
    resolve_distance_m: Optional[float] = Field(None, gt=0.0, le=1e6, json_schema_extra={"unit": "m"},
                                                description="minimum distances are resolved below this (default: "
                                                "10 times min_distance_m); the screening clears the pairs proven "
                                                "to stay beyond it")
    screening_sigma: float = Field(5.0, ge=0.5, le=10.0, json_schema_extra={"unit": "-"},
                                   description="the screening's dispersion envelope: every executed impulse within this "
                                   "many standard deviations of speed and attitude, every B within this many of its own")
    design_max_probability: float = Field(1e-3, gt=0.0, le=0.5, json_schema_extra={"unit": "-"},
                                          description="largest probability per pair that the designed sequence "
                                          "(--design, 13 satellites and more) may lose separability at the "
                                          "identification time: every pair's mean separation k = Phi^-1(1 - P) "
                                          "standard deviations beyond separability_m (default 1e-3: 3.09)")
    close_pairs: int = Field(10, ge=1, le=1000, json_schema_extra={"unit": "-"},
                             description="closest pairs reported in full (geometry, truth model, collision probability)")
    od_sigma_rtn_m: Optional[list[float]] = Field(None, description="orbit-determination 1-sigma position uncertainty "
                                                  "(R, T, N) of every body, for the close pairs' conjunction Pc",
                                                  json_schema_extra={"unit": "m"})
    dispenser: list[Dispenser] = Field([], max_length=100, description="[[campaign.dispenser]] entries")

    @model_validator(mode="after")
    def _check(self):
        direction_norm(self.axis_rtn, "campaign.axis_rtn")
        if self.od_sigma_rtn_m is not None and (len(self.od_sigma_rtn_m) != 3 or not all(
                math.isfinite(x) and 0.0 < x <= 1e6 for x in self.od_sigma_rtn_m)):
            raise ValueError(f"campaign.od_sigma_rtn_m = {self.od_sigma_rtn_m}: must be three numbers in (0, 1e6] m")
        names = [d.name for d in self.dispenser]
        if len(set(names)) != len(names):
            raise ValueError(f"campaign.dispenser names must be unique ({', '.join(names)})")
        if self.spacing_max_s < self.spacing_min_s:
            raise ValueError(f"campaign.spacing_max_s = {self.spacing_max_s:g} s: must be >= campaign.spacing_min_s "
                             f"= {self.spacing_min_s:g} s")
        return self


def _entry_line(exc, source, label, model):
    """One line naming the entry, the key, its unit and its allowed range."""
    err = exc.errors()[0]
    loc = [str(x) for x in err["loc"]]
    info = model.model_fields.get(loc[0]) if loc else None
    if info is not None and err["type"] in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        unit = (info.json_schema_extra or {}).get("unit", "-")
        unit_txt = "" if unit == "-" else f" {unit}"
        return f"{source}: {label}: {loc[0]} = {err['input']!r}{unit_txt}: must be {bounds_text(info)}{unit_txt}"
    return _one_line(exc, source).replace(f"{source}: ", f"{source}: {label}: ", 1)


def campaign_entries(data, source):
    """The validated ``[[deployed]]``, ``[[carrier_burn]]`` and ``[campaign]`` parts; a
    one-line error naming the entry otherwise."""
    out = ([], [], [])
    parts = [("deployed", CampaignSat, out[0], "[[deployed]] entry"),
             ("carrier_burn", CarrierBurn, out[1], "[[carrier_burn]] entry")]
    for key, model, into, label in parts:
        items = data.get(key, [])
        if not isinstance(items, list):
            raise MissionError(f"{source}: {key} must be a list of [[{key}]] tables")
        for i, item in enumerate(items):
            try:
                into.append(model.model_validate(item))
            except ValidationError as exc:
                raise MissionError(_entry_line(exc, source, f"{label} {i + 1}", model)) from None
    _check_dispenser_entries(data.get("campaign", {}), source)
    try:
        settings = CampaignSettings.model_validate(data.get("campaign", {}))
    except ValidationError as exc:
        raise MissionError(_entry_line(exc, source, "[campaign]", CampaignSettings)) from None
    return out[0], out[1], settings


def _check_dispenser_entries(campaign, source):
    """Each ``[[campaign.dispenser]]`` entry validated on its own, so that a key out of range is
    named with its entry, unit and range (validated inside ``[campaign]``, the error's first key
    is the list ``dispenser``: "dispenser = 0.0: must be None")."""
    items = campaign.get("dispenser") if isinstance(campaign, dict) else None
    for i, item in enumerate(items if isinstance(items, list) else []):
        try:
            Dispenser.model_validate(item)
        except ValidationError as exc:
            name = item.get("name") if isinstance(item, dict) else None
            label = f"[[campaign.dispenser]] entry {i + 1}" + (f" ({name})" if isinstance(name, str) else "")
            raise MissionError(_entry_line(exc, source, label, Dispenser)) from None


#: The body fields of a [[deployed]] entry that become today's [deployed] table.
BODY_FIELDS = ("name", "mass_kg", "area_m2", "drag_coefficient", "object_id")


def _given(entry, keys):
    """The fields of a validated entry that its table gave (a default is not given)."""
    return {k: getattr(entry, k) for k in keys if k in entry.model_fields_set}


def campaign_parts(data: dict, source: str = "mission"):
    """``(base, sats, burns, settings)`` of a mission dict: ``base`` the dict of the campaign's base
    mission (every section but the campaign's, ``[deployed]`` the first entry's body) and the
    validated entries. Today's file (``[deployed]`` a table), and a single entry on the paper's
    design (today's mission, :func:`single_release_dict`), is the campaign of its satellite flying
    the paper's design and the carrier's second maneuver ``formation_with`` it.

    >>> base, sats, burns, _ = campaign_parts({"deployed": [{"name": "A"}, {"name": "B"}]})
    >>> base["deployed"], [s.name for s in sats], burns
    ({'name': 'A'}, ['A', 'B'], [])
    """
    if not is_campaign_dict(data):
        sat = dict(data.get("deployed", {}))
        sat.setdefault("name", Deployed().name)
        data = {**data, "deployed": [sat], "carrier_burn": [{"formation_with": sat["name"]}]}
    sats, burns, settings = campaign_entries(data, source)
    if not 1 <= len(sats) <= MAX_SATS:
        raise MissionError(f"{source}: {len(sats)} [[deployed]] entries: must be 1 to {MAX_SATS}")
    if len(burns) > MAX_BURNS:
        raise MissionError(f"{source}: {len(burns)} [[carrier_burn]] entries: must be at most {MAX_BURNS}")
    names = [s.name for s in sats]
    if len(set(names)) != len(names):
        raise MissionError(f"{source}: [[deployed]] names must be unique ({', '.join(names)})")
    _check_dispensers(sats, settings, source)
    if is_single_release(sats, burns) and not burns:  # today's mission: it flies the paper's second maneuver
        burns = [CarrierBurn(formation_with=sats[0].name)]
    base = {k: v for k, v in data.items() if k not in ("deployed", "carrier_burn", "campaign")}
    base["deployed"] = _given(sats[0], BODY_FIELDS)
    return base, sats, burns, settings


def dispenser_of(sat, settings):
    """The :class:`Dispenser` a ``[[deployed]]`` entry names (None if it names none)."""
    return next((d for d in settings.dispenser if d.name == sat.dispenser), None) if sat.dispenser else None


def _check_dispensers(sats, settings, source):
    """Each entry's ``dispenser`` names a ``[[campaign.dispenser]]`` entry, and a speed it gives is
    one its dispenser offers."""
    known = [d.name for d in settings.dispenser]
    for i, s in enumerate(sats):
        if s.dispenser is None:
            continue
        d = dispenser_of(s, settings)
        if d is None:
            raise MissionError(f"{source}: [[deployed]] entry {i + 1} ({s.name}): dispenser = '{s.dispenser}': must "
                               f"name a [[campaign.dispenser]] entry ({', '.join(known) or 'none given'})")
        if s.dv_m_s is not None and not d.dv_min_m_s <= s.dv_m_s <= d.dv_max_m_s:
            raise MissionError(f"{source}: [[deployed]] entry {i + 1} ({s.name}): dv_m_s = {s.dv_m_s:g} m/s: must be "
                               f"in [{d.dv_min_m_s:g}, {d.dv_max_m_s:g}] m/s (what dispenser '{d.name}' offers)")


def is_single_release(sats, burns) -> bool:
    """True if the campaign is today's single release: one satellite flying the paper's design
    (no ``direction_rtn``, released at ``[deployer] u1_deg``), at most the formation burn with it."""
    if len(sats) != 1:
        return False
    s = sats[0]
    at_u1 = s.direction_rtn is None and (s.release_du_deg or 0.0) == 0.0 and (s.release_time_s or 0.0) == 0.0
    return at_u1 and len(burns) <= 1 and all(b.formation_with == s.name for b in burns)


def single_release_dict(data: dict, source: str = "mission") -> dict:
    """Today's mission dict from a campaign dict with one ``[[deployed]]`` entry: the entry's
    body goes to [deployed], its dv_m_s to [deployer], its error model to [errors], its hard body
    to [hard_body] (only the keys the entry gives: a file's completeness is checked on the result);
    a schedule that today's mission cannot fly (a later release, a direction, burns other than
    formation with it) is a one-line error."""
    sats, burns, _ = campaign_entries(data, source)
    if len(sats) != 1:
        raise MissionError(f"{source}: {len(sats)} [[deployed]] entries describe a campaign: run "
                           "`safesep campaign` on it (the other commands take one satellite)")
    s = sats[0]
    if s.direction_rtn is not None or (s.release_du_deg or 0.0) != 0.0 or (s.release_time_s or 0.0) != 0.0:
        raise MissionError(f"{source}: deployed '{s.name}': a single-satellite file flies the paper's design "
                           "(no direction_rtn, release at [deployer] u1_deg)")
    if not is_single_release(sats, burns):
        raise MissionError(f"{source}: a single-satellite file has at most one carrier_burn, formation_with = "
                           f"'{s.name}' (the paper's second maneuver)")
    out = {k: v for k, v in data.items() if k not in ("deployed", "carrier_burn", "campaign")}
    out["deployed"] = _given(s, BODY_FIELDS)
    for section, keys in (("deployer", {"dv_m_s": s.dv_m_s}),
                          ("errors", {"sigma_f1": s.sigma_f1, "attitude_sigma_arcsec": s.attitude_sigma_arcsec}),
                          ("hard_body", {"deployed_m": s.hard_body_m})):
        given = {k: v for k, v in keys.items() if v is not None}
        if given:
            out[section] = {**out.get(section, {}), **given}
    return out
