"""``safesep windows``: the ground contacts of the carrier as a table and as JSON (issue 26).

>>> from safesep.dynamics.contacts import Contact
>>> c = Contact("Svalbard", 1367.1, 1690.8, 1529.0, 6.3, 86.3, 106.7, "2026-01-01T00:22:47.062",
...             "2026-01-01T00:28:10.839", "2026-01-01T00:25:29.000")
>>> print(windows_text("BIROS", "2026-01-01T00:00:00.000", 1.0, [c]).splitlines()[-1])
Svalbard  2026-01-01T00:22:47.062  2026-01-01T00:28:10.839     323.7      6.3    86.30   106.70
"""

from __future__ import annotations

__all__ = ["windows_text", "windows_dict"]


def windows_dict(mission, days, contacts):
    """The JSON object of ``safesep windows --json``: the mission's stations and every contact
    (:meth:`safesep.dynamics.contacts.Contact.to_dict`)."""
    return {"mission": mission.name, "carrier": mission.carrier.name, "epoch": mission.epoch, "days": float(days),
            "stations": [gs.model_dump() for gs in mission.ground_station],
            "contacts": [c.to_dict() for c in contacts]}


def windows_text(carrier, epoch, days, contacts):
    """The table of ``safesep windows``: one row per contact, by start."""
    width = max([len("station")] + [len(c.station) for c in contacts])
    head = (f"Ground contacts of {carrier} in the {days:g} d after {epoch} UTC: {len(contacts)}\n"
            f"(times UTC; u = the carrier's mean argument of latitude)\n"
            f"{'station':<{width}}  {'start':<23}  {'end':<23}  {'dur [s]':>8}  {'max el':>7}  {'u start':>7}  "
            f"{'u end':>7}")
    rows = [f"{c.station:<{width}}  {c.start:<23}  {c.end:<23}  {c.duration_s:8.1f}  {c.max_elevation_deg:7.1f}  "
            f"{c.u_start_deg:7.2f}  {c.u_end_deg:7.2f}" for c in contacts]
    return "\n".join([head] + rows) if rows else head + "\n(no contact: add [[ground_station]] entries or more --days)"
