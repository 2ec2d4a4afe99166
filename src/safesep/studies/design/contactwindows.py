"""The u1 a design search may take when the release must be in a ground contact (issue 26,
``[optimize] u1_in_contacts = true``): the carrier's mean argument of latitude over every
release time that the mission's ``[contact]`` margins allow, in the contacts of
:func:`safesep.dynamics.contacts.ground_contacts` within ``[contact] search_days``.

The allowed release times are those of
:func:`safesep.dynamics.contactrelease.release_time_intervals` (the margins, burn 2 inside a
contact where the mission says so), the rule of ``u1_deg = "contact"``. They map to arcs of mean u (the secular
rate); their union, within ``[optimize] u1_min_deg``..``u1_max_deg``, is the search's u1 set,
which the optimizer's continuous variable walks through end to end (:meth:`U1Windows.u1_deg`).

>>> w = U1Windows(((80.0, 90.0), (100.0, 105.0)))
>>> w.total_deg, w.u1_deg(0.0), w.u1_deg(12.0), w.position(101.0)
(15.0, 80.0, 102.0, 11.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...dynamics.contactrelease import release_at_u1, release_in, release_time_intervals
from ...dynamics.contacts import ground_contacts, mean_u_deg
from ...dynamics.propagation import carrier_mean_u_rate_rad_s, carrier_release_time_s, force_model
from ...errors import InputError

__all__ = ["U1Windows", "contact_u1_windows", "contact_release_dict"]


@dataclass(frozen=True)
class U1Windows:
    """Disjoint arcs ``(lo, hi)`` [deg] of u1, sorted, within [0, 360]."""

    arcs: tuple
    contacts: tuple = ()  # the contacts they come from (safesep.dynamics.contacts.Contact)

    @property
    def total_deg(self):
        return float(sum(hi - lo for lo, hi in self.arcs))

    def u1_deg(self, x):
        """The u1 [deg] ``x`` degrees along the arcs laid end to end (x in [0, total_deg])."""
        for lo, hi in self.arcs:
            if x <= hi - lo:
                return lo + max(float(x), 0.0)
            x -= hi - lo
        return self.arcs[-1][1]

    def position(self, u1_deg):
        """Inverse of :meth:`u1_deg`: the place of ``u1_deg`` (the nearest arc's end if outside)."""
        before = 0.0
        best = (math.inf, 0.0)
        for lo, hi in self.arcs:
            near = min(max(u1_deg, lo), hi)
            best = min(best, (abs(near - u1_deg), before + near - lo))
            before += hi - lo
        return best[1]


def _merged(arcs):
    out = []
    for lo, hi in sorted(arcs):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def contact_u1_windows(mission, contacts=None, forces=None):
    """:class:`U1Windows` of the mission (see the module's text); an :class:`InputError` naming
    ``optimize.u1_in_contacts`` when no u1 is left."""
    forces = force_model(mission) if forces is None else forces
    if contacts is None:
        contacts = ground_contacts(mission, mission.contact.search_days, forces=forces) if mission.ground_station else []
    arcs = []
    for t_from, t_to, _ in release_time_intervals(mission, contacts, forces):
        lo = mean_u_deg(mission, t_from, forces)
        hi = lo + math.degrees(carrier_mean_u_rate_rad_s(mission, forces) * (t_to - t_from))
        arcs += [(lo, min(hi, 360.0))] + ([(0.0, hi - 360.0)] if hi > 360.0 else [])  # an arc over 0 deg: two
    opt = mission.optimize
    arcs = [(max(lo, opt.u1_min_deg), min(hi, opt.u1_max_deg)) for lo, hi in _merged(arcs)]
    arcs = tuple((lo, hi) for lo, hi in arcs if lo < hi)
    if not arcs:
        raise InputError("optimize.u1_in_contacts", True, "-", f"used with contacts that hold a release "
                         f"({len(contacts)} contacts of {len(mission.ground_station)} stations within contact."
                         f"search_days = {mission.contact.search_days:g} d, none with the [contact] margins inside "
                         f"optimize.u1_min_deg..u1_max_deg)")
    return U1Windows(arcs, tuple(contacts))


def contact_release_dict(mission, windows, u1_deg, forces=None):
    """Where a search's ``u1_deg`` is released (:func:`safesep.dynamics.contactrelease.release_at_u1`):
    {arcs_deg, u1_deg, station, contact_start, contact_end, release_s, release_revolution}, the
    keys of ``safesep optimize --json``'s ``contact_release`` (None values if it fits nowhere)."""
    found = release_at_u1(mission, windows.contacts, u1_deg, forces)
    out = {"arcs_deg": [list(a) for a in windows.arcs], "u1_deg": float(u1_deg), "station": None,
           "contact_start": None, "contact_end": None, "release_s": None, "release_revolution": None}
    if found is not None:
        resolved, _ = release_in(mission, *found, forces)
        c = found[0]
        out.update(station=c.station, contact_start=c.start, contact_end=c.end,
                   release_s=carrier_release_time_s(resolved, forces),
                   release_revolution=resolved.deployer.release_revolution)
    return out
