"""The design search's section of a mission file (``[optimize]``, :mod:`safesep.studies.design.optimize`):
the weight of each Monte Carlo event in the risk (one field per engine event of the table of
events), whether u1 is free and where it is searched, and the search budget.

>>> Optimize().u1_free, Optimize(u1_free=True, u1_in_contacts=True).u1_in_contacts
(False, True)
>>> try:
...     Optimize(u1_in_contacts=True)
... except ValueError as exc:
...     print(exc.errors()[0]["ctx"]["error"])
optimize.u1_in_contacts = true: must be used with optimize.u1_free = true (it restricts the search of a free u1 to the ground contacts; with u1_free = false u1 is the mission's)
"""

# No `from __future__ import annotations`: pydantic would evaluate every field's annotation text at import.

from pydantic import Field, model_validator

from .base import BUILT, fields_base
from .events import engine_events

__all__ = ["Optimize"]

_EventWeights = fields_base("_EventWeights", **{
    f"{e.key}_weight": (float, Field(e.optimize_weight, ge=0.0, le=1e6,
                                     description=f"weight of {e.figure_label} ({e.window}) [-]"))
    for e in engine_events()})


class Optimize(_EventWeights):
    """Design search (``safesep optimize``, :mod:`safesep.studies.design.optimize`): the weight of each
    Monte Carlo event in the risk (one field per engine event of the table of events),
    whether u1 is free, and the search budget."""

    model_config = BUILT

    u1_free: bool = False
    u1_in_contacts: bool = Field(False, description="u1 searched only where a release fits in a ground contact [-]")
    u1_min_deg: float = Field(0.0, ge=0.0, le=360.0, description="lowest u1 searched when free [deg]")
    u1_max_deg: float = Field(360.0, ge=0.0, le=360.0, description="highest u1 searched when free [deg]")
    candidates: int = Field(240, ge=10, le=100_000, description="aimed orbits the optimizer evaluates [-]")
    advisory_penalty: float = Field(1.0, ge=0.0, le=1e6, description="weight of an advisory acceptance event's "
                                    "exceedance (95 % upper bound minus threshold) in the search's score [-]")

    @model_validator(mode="after")
    def _u1_in_contacts_needs_u1_free(self):
        if self.u1_in_contacts and not self.u1_free:
            raise ValueError("optimize.u1_in_contacts = true: must be used with optimize.u1_free = true (it restricts "
                             "the search of a free u1 to the ground contacts; with u1_free = false u1 is the mission's)")
        return self

    @model_validator(mode="after")
    def _u1_range(self):
        if self.u1_max_deg <= self.u1_min_deg:
            raise ValueError(f"optimize.u1_max_deg = {self.u1_max_deg:g} deg: must be greater than "
                             f"optimize.u1_min_deg = {self.u1_min_deg:g} deg")
        return self
