"""The release in a ground contact (issue 26): ``[deployer] u1_deg = "contact"`` resolved into
the release's mean argument of latitude u1 and the revolution of its crossing.

The first contact (:func:`safesep.dynamics.contacts.ground_contacts`, within ``[contact]
search_days`` of the epoch, any station) that fits gives the release: ``release_margin_s`` after
its start, and at least that long before its end; with ``burn2 = "inside"`` burn 2 (k pi of mean
argument of latitude later, at the secular rate) must also fall inside a contact, at least
``burn2_margin_s`` from its edges (the release then waits, inside its contact, until burn 2
fits). The earliest such time is the release. u1 is the carrier's mean argument of latitude at the release,
and ``[deployer] release_revolution`` counts the crossings of u1 before it, so that
:func:`safesep.dynamics.propagation.carrier_release_time_s` (hence every command) gives that
release time exactly. Resolved once for every command in
:func:`safesep.io.invocation.command_mission`.

>>> from safesep.mission.files import default_mission
>>> m = default_mission()
>>> resolve_contact_release(m) == (m, ())   # u1_deg = 88: nothing to resolve
True
"""

from __future__ import annotations

import math

from ..errors import InputError
from ..mission.stations import CONTACT
from .contacts import ground_contacts, mean_u_deg
from .propagation import carrier_mean_u_rate_rad_s, carrier_release_time_s, force_model

__all__ = ["resolve_contact_release", "release_contact", "release_time_intervals", "release_at_u1",
           "release_in"]

#: Spans searched in turn [d] (then ``[contact] search_days``).
_SPANS_D = (0.25, 1.0)


def release_time_intervals(mission, contacts, forces=None):
    """The release times the mission's ``[contact]`` margins allow: ``[(t_from, t_to, contact), ...]``
    [s after the epoch], by time. In a contact [start, end], start + release_margin_s <= t1 <=
    end - release_margin_s; with ``burn2 = "inside"`` burn 2, k pi of mean argument of latitude
    later (at the secular rate), must also be in a contact, burn2_margin_s from its edges."""
    cfg = mission.contact
    m1 = cfg.release_margin_s
    spans = [(c.start_s + m1, c.end_s - m1, c) for c in contacts if c.start_s + m1 <= c.end_s - m1]
    if cfg.burn2 == "inside":
        if mission.aim.k is None:
            raise InputError("contact.burn2", "inside", "-", "used with a given [aim] k (burn 2 is k pi after the "
                             "release)")
        dt2 = mission.aim.k * math.pi / carrier_mean_u_rate_rad_s(mission, forces)
        m2 = cfg.burn2_margin_s
        burn2 = [(d.start_s + m2 - dt2, d.end_s - m2 - dt2) for d in contacts if d.start_s + m2 <= d.end_s - m2]
        spans = [(max(a, b), min(e, f), c) for a, e, c in spans for b, f in burn2 if max(a, b) <= min(e, f)]
    return sorted(spans, key=lambda x: (x[0], x[2].station))


def release_contact(mission, contacts, forces=None):
    """``(contact, release time [s after the epoch])``: the earliest release time that
    :func:`release_time_intervals` allows (``release_margin_s`` after the start of the first
    contact that fits, unless burn 2 must wait), or None."""
    spans = release_time_intervals(mission, contacts, forces)
    return (spans[0][2], spans[0][0]) if spans else None


def release_at_u1(mission, contacts, u1_deg, forces=None):
    """``(contact, release time [s after the epoch])`` of the earliest allowed release
    (:func:`release_time_intervals`) where the carrier's mean argument of latitude is ``u1_deg``,
    or None: where a design search's u1 is released (:mod:`safesep.studies.design.contactwindows`)."""
    rate = carrier_mean_u_rate_rad_s(mission, forces)
    for t_from, t_to, c in release_time_intervals(mission, contacts, forces):
        t = t_from + math.radians((u1_deg - mean_u_deg(mission, t_from, forces)) % 360.0) / rate
        if t <= t_to + 1e-6:
            return c, min(t, t_to)
    return None


def release_in(mission, c, t1, forces=None):
    """The mission released at ``t1`` [s after the epoch] in contact ``c``, and its note."""
    u1_deg = mean_u_deg(mission, t1, forces)
    u1_deg = 0.0 if u1_deg >= 360.0 else u1_deg
    rate = carrier_mean_u_rate_rad_s(mission, forces)
    du0 = (math.radians(u1_deg) - math.radians(mission.carrier.u_epoch_deg)) % (2.0 * math.pi)
    revolution = max(0, round((rate * t1 - du0) / (2.0 * math.pi)))
    resolved = mission.replace(deployer={"u1_deg": u1_deg, "release_revolution": revolution})
    t_release = carrier_release_time_s(resolved, forces)
    note = (f"release in the contact with {c.station} {c.start} to {c.end} UTC (max elevation "
            f"{c.max_elevation_deg:.1f} deg): {t_release - c.start_s:.1f} s after its start, u1 = {u1_deg:.3f} deg "
            f"(mean), {t_release:.3f} s after the epoch (revolution {revolution})")
    return resolved, note


def resolve_contact_release(mission, contacts=None, forces=None):
    """``(mission, notes)``: with ``[deployer] u1_deg = "contact"``, the mission with u1 and
    ``release_revolution`` of the release in the first contact that fits (see the module's
    text) and a note naming the station and the contact; otherwise the mission unchanged and no
    notes. ``contacts``: the mission's contacts if already computed. A one-line
    :class:`InputError` when no contact fits within ``[contact] search_days``."""
    if mission.deployer.u1_deg != CONTACT:
        return mission, ()
    if not mission.ground_station:
        raise InputError("deployer.u1_deg", CONTACT, "-", "used with at least one [[ground_station]] entry")
    forces = force_model(mission) if forces is None else forces
    cfg = mission.contact
    if contacts is None:  # the first quarter day, then the first day, then all: a nearby contact is found quickly
        for days in sorted({min(d, cfg.search_days) for d in _SPANS_D} | {cfg.search_days}):
            contacts = ground_contacts(mission, days, forces=forces)
            found = release_contact(mission, contacts, forces)
            if found is not None:
                break
    else:
        found = release_contact(mission, contacts, forces)
    if found is None:
        burn2 = f", burn 2 inside a contact ({cfg.burn2_margin_s:g} s margin)" if cfg.burn2 == "inside" else ""
        raise InputError("deployer.u1_deg", CONTACT, "-", f"a contact of a ground station that fits within "
                         f"contact.search_days = {cfg.search_days:g} d of the epoch ({len(contacts)} contacts, none "
                         f"with the release contact.release_margin_s = {cfg.release_margin_s:g} s after its start "
                         f"and before its end{burn2})")
    resolved, note = release_in(mission, *found, forces)
    return resolved, (note,)
