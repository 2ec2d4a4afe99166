"""The timeline of the release (issue 33): every planned event from the mission epoch through
the formation's first days, in the ground contacts, with its command lead time and the
deadline by which its failure must be handled.

Times are seconds after the mission epoch; contacts are those of
:func:`safesep.dynamics.contacts.ground_contacts` (the carrier's nominal track; the deployed
satellite, at most tens of kilometres away, passes within seconds of it).

- **commanded**: ``"ground"`` when every burn (or the event) falls inside a contact of a ground
  station, so that the operators command and see it live; ``"time-tagged"`` (stored on board)
  otherwise, uplinked in the last contact before it that opens after its command is ready.
  Tracking passes and the orbit determination are ground activities (``"ground"``).
- **command lead time** (``[operations] command_lead_time_s``): a command is ready that long after
  the data it is made from is known: the release seen in its contact (burn 2), the orbit
  determination (the third and each formation-keeping maneuver), a failure seen in telemetry at
  the first contact after it (the reaction).
- **first tracking**: the first pass of ``[operations.tracking_station]`` after the release at which
  the bodies are at least ``constraints.adlambda_min_m`` apart (the paper: TIRA tells the two
  apart from 5 km on). The **orbit determination** takes ``od_passes`` passes at least
  ``od_pass_spacing_s`` apart and is known ``od_processing_s`` after the last.
- **deadline**: the third and the formation-keeping maneuvers' from the truth model (the time after
  the maneuver at which, without it, the formation leaves its limits:
  :func:`safesep.operations.formation.missed_maneuver_limits`); the release's and burn 2's from the
  failure modes' recovery deadlines (issue 30) through :func:`failure_recovery_deadline`, None
  (said so) while that result does not exist. The **reaction time** of a maneuver: from its first
  burn to the uplink of a recovery command (the failure seen at the next contact, plus the lead
  time, then the next contact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..physics.timescales import tai_s_to_utc_iso

__all__ = ["Entry", "in_contact", "first_uplink", "last_uplink", "od_passes", "failure_recovery_deadline",
           "FAILURE_MODES_OF_EVENT", "DEADLINE_PENDING", "build_timeline"]

#: The failure modes (``[failure_modes]``, issue 30) whose recovery deadline applies to each event.
FAILURE_MODES_OF_EVENT = {"release": ("deployer_weak", "deployer_late", "deployer_tipoff"),
                          "burn 2": ("burn2_missed", "burn2_timing", "burn2_direction", "burn2_partial")}

#: What the timeline says of a deadline that the failure modes do not give yet.
DEADLINE_PENDING = "pending: the failure modes' recovery deadlines (issue 30) are not computed yet"


def failure_recovery_deadline(event, recoveries=None):
    """``(deadline_s, source, no_recovery)``: the shortest recovery deadline [s after the event's failure] of the
    failure modes of ``event`` (:data:`FAILURE_MODES_OF_EVENT`) in ``recoveries``, ``{mode: recovery}``
    or ``[(mode, recovery[, label]), ...]`` (one per case): the ``recovery`` of a mode's case
    (:func:`safesep.studies.failures.recovery.recovery`, issue 30: ``deadline_s`` after the failure, the release
    for a deployer mode, burn 2's planned time for a burn-2 mode; None for a case that needs none); the
    source names its case; ``no_recovery`` the cases whose recovery restores the limits at no time
    (an on-board response). ``(None, DEADLINE_PENDING, [])`` without recoveries. The one place the
    failure modes' deadlines enter the timeline.

    >>> failure_recovery_deadline("burn 2")[0] is None
    True
    >>> failure_recovery_deadline("burn 2", [("burn2_missed", {"deadline_s": 2700.0}, "burn 2 missed"),
    ...                                      ("burn2_partial", None), ("deployer_weak", {"deadline_s": 10.0}),
    ...                                      ("burn2_timing", {"deadline_s": None}, "burn 2 late")])
    (2700.0, 'failure modes: burn 2 missed', ['burn 2 late'])
    """
    items = [(k, v) for k, v in recoveries.items()] if isinstance(recoveries, dict) else list(recoveries or ())
    if not items:
        return None, DEADLINE_PENDING, []
    mine = [(t[0], t[1], t[2] if len(t) > 2 else t[0]) for t in items if t[0] in FAILURE_MODES_OF_EVENT.get(event, ())]
    found = [(float(r["deadline_s"]), label) for _, r, label in mine if r and r.get("deadline_s") is not None]
    none = [label for _, r, label in mine if r and r.get("deadline_s") is None]
    text = f"failure modes: {min(found)[1]}" if found else "failure modes: none needs a recovery"
    return (min(found)[0] if found else None), text, none


def in_contact(t_s, contacts):
    """The contact holding ``t_s`` [s after the epoch], or None."""
    return next((c for c in contacts if c.start_s <= t_s <= c.end_s), None)


def first_uplink(t_ready_s, contacts):
    """``(contact, time)``: the first instant at or after ``t_ready_s`` inside a contact (None, None)."""
    for c in contacts:
        if c.end_s >= t_ready_s:
            return c, max(c.start_s, t_ready_s)
    return None, None


def last_uplink(t_ready_s, t_exec_s, contacts):
    """The latest contact that opens before ``t_exec_s`` and closes after ``t_ready_s`` (the last
    chance to uplink a command ready at ``t_ready_s`` for execution at ``t_exec_s``), or None."""
    fits = [c for c in contacts if c.start_s <= t_exec_s and c.end_s >= t_ready_s]
    return fits[-1] if fits else None


def od_passes(passes, after_s, count, spacing_s):
    """The tracking passes of the first orbit determination after ``after_s``: the first pass
    starting after it, then each next pass starting at least ``spacing_s`` after the previous
    one, ``count`` in all (fewer if the list runs out)."""
    out = []
    for p in passes:
        if p.start_s >= after_s and (not out or p.start_s >= out[-1].start_s + spacing_s):
            out.append(p)
            if len(out) == count:
                break
    return out


@dataclass(frozen=True)
class Entry:
    """One event of the timeline (see the module's text); times [s after the mission epoch]."""

    event: str
    kind: str
    start_s: float
    end_s: float
    contact: object | None
    commanded: str
    uplink: object | None = None
    data_s: float | None = None
    ready_s: float | None = None
    deadline_s: float | None = None
    deadline_what: str = ""
    no_recovery: tuple = ()
    reaction_s: float | None = None
    dv_m_s: float | None = None
    note: str = ""

    def to_dict(self, epoch_tai_s, lead_s):
        def utc(s):
            return None if s is None else tai_s_to_utc_iso(epoch_tai_s + s, 3)

        def contact(c):
            return None if c is None else {"station": c.station, "start": c.start, "end": c.end}

        return {"event": self.event, "kind": self.kind, "start": utc(self.start_s), "end": utc(self.end_s),
                "start_s": self.start_s, "end_s": self.end_s, "contact": contact(self.contact),
                "commanded": self.commanded, "command_lead_time_s": lead_s, "uplink": contact(self.uplink),
                "data_known": utc(self.data_s), "command_ready": utc(self.ready_s),
                "deadline_s": self.deadline_s,
                "deadline": None if self.deadline_s is None else utc(self.start_s + self.deadline_s),
                "deadline_what": self.deadline_what, "no_recovery": list(self.no_recovery),
                "reaction_time_s": self.reaction_s,
                "recoverable_in_time": (None if self.deadline_s is None or self.reaction_s is None
                                        else bool(self.reaction_s < self.deadline_s)),
                "dv_m_s": self.dv_m_s, "note": self.note}


def _reaction_s(t_fail_s, contacts, lead_s):
    """From a failure at ``t_fail_s`` to the uplink of its recovery: seen at the first contact
    after it, ready ``lead_s`` later, uplinked at the first contact after that (None: no contact)."""
    c, seen = first_uplink(t_fail_s, contacts)
    if c is None:
        return None
    c2, up = first_uplink(seen + lead_s, contacts)
    return None if c2 is None else up - t_fail_s


def _commanded(times_s, contacts):
    return "ground" if all(in_contact(t, contacts) is not None for t in times_s) else "time-tagged"


def _release_and_burn2(t_r, t_b2, contacts, lead, recoveries):
    c_r = in_contact(t_r, contacts)
    d_r, what_r, none_r = failure_recovery_deadline("release", recoveries)
    release = Entry("release", "release", t_r, t_r, c_r, _commanded([t_r], contacts),
                    uplink=c_r if c_r is not None else last_uplink(-math.inf, t_r, contacts),
                    deadline_s=d_r, deadline_what=what_r, no_recovery=tuple(none_r), reaction_s=_reaction_s(t_r, contacts, lead) if d_r else None,
                    note="the deployer's command is prepared before the release contact")
    seen_c, seen = first_uplink(t_r, contacts)
    ready = None if seen is None else seen + lead
    cmd = _commanded([t_b2], contacts)
    up = in_contact(t_b2, contacts) if cmd == "ground" else last_uplink(ready, t_b2, contacts)
    note = "commanded from the release seen in telemetry"
    if up is None or (cmd == "ground" and ready > t_b2):
        up, note = None, ("uplinked before the release, with the release's commands: the lead time is longer than the "
                          "time from the release to the last contact before burn 2")
    d_2, what_2, none_2 = failure_recovery_deadline("burn 2", recoveries)
    burn2 = Entry("burn 2", "burn", t_b2, t_b2, in_contact(t_b2, contacts), cmd, uplink=up, data_s=seen,
                  ready_s=ready, deadline_s=d_2, deadline_what=what_2, no_recovery=tuple(none_2),
                  reaction_s=_reaction_s(t_b2, contacts, lead) if d_2 else None, note=note)
    return [release, burn2]


def build_timeline(t_release_s, t2_s, run, contacts, passes, limits, ops, first_track, od, recoveries=None):
    """The timeline's entries, by start (see the module's text). ``t_release_s``: the release [s
    after the epoch]; ``t2_s``: burn 2 [s after the release]; ``run``: the
    :class:`safesep.operations.formation.FormationRun`; ``contacts``, ``passes``: the ground
    stations' and the tracking station's contacts; ``limits``: the maneuvers' failure deadlines
    (:func:`safesep.operations.formation.missed_maneuver_limits`); ``ops``: ``[operations]``;
    ``first_track`` and ``od``: the first tracking pass and the passes of the first orbit
    determination; ``recoveries``: :func:`failure_recovery_deadline`'s."""
    lead = ops.command_lead_time_s
    out = _release_and_burn2(t_release_s, t_release_s + t2_s, contacts, lead, recoveries)
    m3_deadline = None
    if run.maneuvers and limits and limits[0][0] is not None:
        m3_deadline = run.maneuvers[0].t_a_s + t_release_s + limits[0][0]
    what_m3 = "the third maneuver's deadline"
    if first_track is not None:
        out.append(Entry("first tracking", "tracking", first_track.start_s, first_track.end_s, first_track, "ground",
                         deadline_s=None if m3_deadline is None else m3_deadline - first_track.start_s,
                         deadline_what=what_m3, note=f"first {first_track.station} pass with the bodies at least "
                         "the radar's separation apart"))
    od_ready = None
    if od:
        od_ready = od[-1].end_s + ops.od_processing_s
        out.append(Entry("orbit determination", "orbit determination", od[-1].end_s, od_ready, None, "ground",
                         data_s=od[0].start_s, deadline_s=None if m3_deadline is None else m3_deadline - od[-1].end_s,
                         deadline_what=what_m3, note=f"{len(od)} passes of {od[0].station}, from "
                         f"{od[0].start} UTC; the third maneuver waits for it"))
    done = od_ready
    for j, man in enumerate(run.maneuvers):
        t_a, t_b = t_release_s + man.t_a_s, t_release_s + man.t_b_s
        cmd = _commanded([t_a, t_b], contacts)
        if j == 0:
            data = od_ready
        else:  # the latest orbit determination whose command is ready for the last uplink before the burn
            prev_b = t_release_s + run.maneuvers[j - 1].t_b_s
            up0 = last_uplink(-math.inf, t_a, contacts)
            cut = -math.inf if up0 is None else min(up0.end_s, t_a) - lead - ops.od_processing_s
            usable = [p for p in passes if prev_b <= p.start_s and p.end_s <= cut]
            data = usable[-1].end_s + ops.od_processing_s if usable else done
        ready = None if data is None else data + lead
        up = in_contact(t_a, contacts) if cmd == "ground" else last_uplink(ready if ready is not None else -math.inf,
                                                                            t_a, contacts)
        deadline, what = limits[j] if j < len(limits) else (None, None)
        out.append(Entry(man.label, "maneuver", t_a, t_b, in_contact(t_a, contacts), cmd, uplink=up, data_s=data,
                         ready_s=ready, deadline_s=deadline, deadline_what=what or "holds over the window checked",
                         reaction_s=_reaction_s(t_a, contacts, lead), dv_m_s=man.dv_m_s,
                         note=f"{man.kind}: a da {man.roe_before_m[0]:.1f} -> {man.ada_target_m:.1f} m at "
                         f"a dlambda {man.roe_before_m[1]:.0f} m"))
    return sorted(out, key=lambda e: (e.start_s, e.end_s))

