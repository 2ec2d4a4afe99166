"""The verdict's acceptance thresholds (``[acceptance]``), each with its source and whether it
is advisory, the camera of the visibility events (``[camera]``), and the document control
(``[document]``: the report's identifier and who may grant a waiver).

Each judged event of :data:`safesep.mission.events.EVENT_TABLE` names its threshold by a prefix of
:data:`THRESHOLDS`; the mission file gives ``PREFIX_max`` (largest acceptable probability),
``PREFIX_source`` (``paper``, ``mission`` or ``standard``) and ``PREFIX_advisory`` (shown,
not failing the verdict); :data:`THRESHOLDS` says where each built-in number comes from.

>>> a = Acceptance()
>>> a.approach_max, a.approach_source, a.visibility_advisory, a.recontact_source
(0.001, 'paper', True, 'standard')
>>> Camera().window_end_s, Camera().detection_range_m
(3600.0, 10000.0)
"""

# No `from __future__ import annotations`: pydantic would evaluate every field's annotation text at import.

import datetime
from typing import Literal, Optional

from pydantic import Field, model_validator

from .base import BUILT, Section, fields_base

__all__ = ["Acceptance", "Camera", "Document", "THRESHOLDS", "SOURCES", "check_waiver_authority"]

#: Where a threshold comes from.
SOURCES = ("paper", "mission", "standard")

#: prefix -> (default largest probability, source, advisory, reference).
THRESHOLDS = {
    "approach": (0.001, "paper", False, "the paper's 0.1 % for approach (abstract, Table 3)"),
    "evaporation": (0.001, "paper", False, "the paper's 0.1 % for evaporation (abstract, Table 3)"),
    "visibility": (0.001, "mission", True, "the paper calls the visibility constraints soft and gives no "
                   "probability for them (section 'Baseline identification'): the drift events' 0.1 %, advisory"),
    "passive_safety": (0.001, "mission", False, "the paper's passive-safety minimum R-N distance (Table 1, "
                       "safety #2, 150 m) with the paper's 0.1 % level of its hard constraints"),
    "early_phase": (0.001, "mission", False, "the early phase (release to burn 2: 3-D distance below "
                    "[early_phase] min_distance_m) at the paper's 0.1 % level of its hard constraints"),
    "distance_3d": (0.001, "mission", False, "the paper's passive-safety distance (150 m) as the smallest 3-D "
                    "distance from the release to E24, at the paper's 0.1 % level of its hard constraints"),
    "recontact": (1e-4, "standard", False, "1e-4, the collision probability above which NASA's conjunction "
                  "assessment calls for a maneuver (NASA Spacecraft Conjunction Assessment and Collision "
                  "Avoidance Best Practices Handbook, 2020)"),
}


def _fields():
    out = {}
    for key, (value, source, advisory, reference) in THRESHOLDS.items():
        words = key.replace("_", " ")
        out[f"{key}_max"] = (float, Field(value, ge=0.0, le=1.0, json_schema_extra={"unit": "-"},
                                          description=f"largest acceptable probability of the {words} event"))
        out[f"{key}_source"] = (Literal["paper", "mission", "standard"], Field(
            source, description=f"source of {key}_max: paper, mission or standard", json_schema_extra={"unit": "-"}))
        out[f"{key}_advisory"] = (bool, Field(advisory, description=f"{key}_max shown but not failing the verdict",
                                              json_schema_extra={"unit": "-"}))
    return out


_Thresholds = fields_base("_Thresholds", **_fields())


class Acceptance(_Thresholds):
    """Acceptance thresholds of the report's verdict, each with its source and advisory flag
    (:data:`THRESHOLDS`), and the waivers a mission may state."""

    model_config = BUILT

    eq22_lower_bound_waiver: Optional[str] = Field(
        None, min_length=1, max_length=500, description="why |p| may lie below the lower bound of Eq. (22); "
        "without a reason that check fails", json_schema_extra={"unit": "-"})
    eq22_lower_bound_waiver_owner: Optional[str] = Field(
        None, min_length=1, max_length=200, description="who grants the Eq. (22) waiver (name, role)",
        json_schema_extra={"unit": "-"})
    eq22_lower_bound_waiver_date: Optional[str] = Field(
        None, pattern=r"^\d{4}-\d{2}-\d{2}$", description="date the Eq. (22) waiver was granted (YYYY-MM-DD)",
        json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _waiver_in_words(self):
        """A waiver's reason and owner in words (not blank), its date a date of the calendar."""
        for key in ("eq22_lower_bound_waiver", "eq22_lower_bound_waiver_owner"):
            value = getattr(self, key)
            if value is not None and not value.strip():
                what = "a reason in words" if key.endswith("waiver") else "a name or role in words"
                raise ValueError(f"acceptance.{key} = {value!r}: must be {what}, not blank")
        day = self.eq22_lower_bound_waiver_date
        if day is not None:
            try:
                datetime.date.fromisoformat(day)
            except ValueError:
                raise ValueError(f"acceptance.eq22_lower_bound_waiver_date = {day!r}: must be a date of the "
                                 "calendar, YYYY-MM-DD (month 01-12, a day of that month)") from None
        return self

    def threshold(self, key):
        """(largest probability, source, advisory, reference) of the threshold ``key``; the
        reference is the built-in one (:data:`THRESHOLDS`) where the mission keeps the built-in
        value and source, else the mission file's own value."""
        value, source = getattr(self, f"{key}_max"), getattr(self, f"{key}_source")
        default = THRESHOLDS[key]
        same = (value, source) == default[:2]
        reference = default[3] if same else f"the mission file's value ({source})"
        return value, source, getattr(self, f"{key}_advisory"), reference


class Camera(Section):
    """The carrier's camera for the visibility events: the window (seconds after burn 2) over
    which it must see the released satellite and its detection range. Defaults: the paper
    asks for "the visibility of the picosatellite at the start of the AVANTI experiment",
    which starts after the second maneuver, with the camera detecting up to 10 km (section
    "Mission scenario"); the window is the first hour after burn 2 (two thirds of a
    revolution), before the nominal drift takes the satellite beyond 10 km (about 1.5 h)."""

    window_start_s: float = Field(0.0, ge=0.0, le=864_000.0, json_schema_extra={"unit": "s"},
                                  description="start of the camera window, after burn 2")
    window_end_s: float = Field(3600.0, gt=0.0, le=864_000.0, json_schema_extra={"unit": "s"},
                                description="end of the camera window, after burn 2 (at most E24)")
    detection_range_m: float = Field(10_000.0, gt=0.0, le=1e7, json_schema_extra={"unit": "m"},
                                     description="largest distance at which the camera detects the satellite "
                                                 "(paper: 10 km)")

    @model_validator(mode="after")
    def _window(self):
        if self.window_end_s <= self.window_start_s:
            raise ValueError(f"camera.window_end_s = {self.window_end_s:g} s: must be greater than "
                             f"camera.window_start_s = {self.window_start_s:g} s")
        return self


class Document(Section):
    """Document control of the report (issue 35): its identifier, printed on every page, and who
    may grant a waiver ([acceptance] eq22_lower_bound_waiver_owner must be one of them)."""

    identifier: Optional[str] = Field(None, min_length=1, max_length=100, pattern=r"^\S(.*\S)?$",
                                      description="document identifier, printed on every page (omitted: derived "
                                      "from the mission file's SHA-256)", json_schema_extra={"unit": "-"})
    waiver_authority: list[str] = Field([], max_length=20, description="who may grant a waiver (name, role), one "
                                        "entry each", json_schema_extra={"unit": "-"})

    @model_validator(mode="after")
    def _names(self):
        for i, name in enumerate(self.waiver_authority):
            if not name.strip() or len(name) > 200:
                raise ValueError(f"document.waiver_authority[{i}] = {name!r}: must be a name or role of 1 to 200 "
                                 "characters, not blank")
        return self


def check_waiver_authority(acceptance: Acceptance, document: Document):
    """A ValueError unless every waiver of ``acceptance`` has an owner who holds the authority
    ``document`` names (``[document] waiver_authority``); one line naming the field.

    >>> check_waiver_authority(Acceptance(eq22_lower_bound_waiver="why", eq22_lower_bound_waiver_owner="X"),
    ...                        Document(waiver_authority=["Y"]))
    Traceback (most recent call last):
    ...
    ValueError: acceptance.eq22_lower_bound_waiver_owner = 'X': must be one of [document] waiver_authority ('Y'), who may grant a waiver
    """
    names = [n.strip() for n in document.waiver_authority]
    if acceptance.eq22_lower_bound_waiver is None:
        return
    owner = (acceptance.eq22_lower_bound_waiver_owner or "").strip()
    if not names:
        raise ValueError("acceptance.eq22_lower_bound_waiver: a waiver needs an authority, and [document] "
                         "waiver_authority names none (who may grant a waiver)")
    if owner not in names:
        raise ValueError(f"acceptance.eq22_lower_bound_waiver_owner = {owner!r}: must be one of [document] "
                         f"waiver_authority ({'; '.join(repr(n) for n in names)}), who may grant a waiver")
