"""The operations plan (issue 33, ``safesep plan``): the timeline from the mission epoch through
the formation's first days (:mod:`safesep.operations.timeline`) and the formation keeping's Δv
budget on the truth model (:mod:`safesep.operations.formation`), per solar-activity scenario,
with the alternative of differential-drag control by the carrier's attitude.

The plan is made once per mission (:func:`operations_plan`): the truth model's nominal release
(:class:`safesep.truth.nonlinear.NonlinearModel`), the ground stations' and the tracking
station's contacts over the whole plan, the first tracking pass at which the radar tells the
bodies apart, the orbit determination, the third maneuver at the mission's time
(``[third_maneuver] time_after_release_s``, E24 by default) or, if the orbit determination and the
command lead time do not allow it, at the first uplink after them; then formation keeping for
``days`` from the formation's entry into the band. The CCSDS plan (:mod:`safesep.io.export`) and
the report's Operations section take this same object.

Per solar scenario (the mission's ``[solar_scenarios]``, else ECSS-E-ST-10-04C's low, mean and
high activity, said so) the release and formation keeping are flown again at the scenario's
NRLMSIS 2.1 density averaged over the carrier's orbit
(:func:`safesep.dynamics.atmosphere.orbit_averaged_density_kg_m3`), the third maneuver at the same
time. The differential-drag alternative flies the formation with the carrier at its largest
area (``[operations] carrier_area_max_m2``) from the third maneuver on; drag alone can hold the
formation only where the carrier's B can exceed the deployed satellite's (dB changes sign).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..dynamics.contacts import MAX_DAYS, ground_contacts
from ..dynamics.propagation import carrier_release_time_s, force_model
from ..errors import InputError
from ..mission.operations import MAX_FORMATION_DAYS, check_plan_inputs
from ..mission.solar import PRESETS, Scenario
from ..physics.drag import ballistic_drag_coefficient
from ..physics.timescales import tai_s_to_utc_iso, utc_iso_to_tai_s
from ..truth.nonlinear import NonlinearModel
from .formation import TRIGGERS, fly_formation, measured_drag_m_per_rad, missed_maneuver_limits, release_distance_m
from .guidance import drag_compensation_dv_m_s_per_day
from .timeline import build_timeline, first_uplink, od_passes

__all__ = ["OperationsPlan", "operations_plan", "failure_recoveries", "check_days", "formation_dict", "LIMITS_WINDOW_S"]

#: How long a missed maneuver's consequences are propagated [s] (three days).
LIMITS_WINDOW_S = 3 * 86400.0
_DAY_S = 86400.0


def check_days(days):
    """``days`` [d] of formation keeping as a float; an :class:`InputError` naming ``--days``
    unless in (0, :data:`safesep.mission.operations.MAX_FORMATION_DAYS`].

    >>> check_days(0.0)
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: --days = 0 d: must be in (0, 20] d (days of formation keeping)
    """
    value = float(days)
    if not (math.isfinite(value) and 0.0 < value <= MAX_FORMATION_DAYS):
        raise InputError("--days", value, "d", f"in (0, {MAX_FORMATION_DAYS:g}] d (days of formation keeping)")
    return value


@dataclass
class OperationsPlan:
    """The plan of a mission (see the module's text); ``to_dict`` gives ``safesep plan --json``."""

    mission: object
    days: float
    epoch_tai_s: float
    t_release_s: float
    nm: NonlinearModel
    run: object
    timeline: list
    contacts: list
    passes: list
    t3_note: str
    scenarios: list = field(default_factory=list)
    scenarios_source: str = ""
    drag_alternative: dict = field(default_factory=dict)
    limits: list = field(default_factory=list)
    first_track: object = None
    od: list = field(default_factory=list)
    recoveries: list | None = None
    t3_s: float = math.nan  # the third maneuver [s after the release], where formation keeping starts

    def with_recoveries(self, recoveries):
        """The plan with its timeline's release and burn-2 deadlines from the failure modes' recoveries
        ``[(mode, recovery, label), ...]`` (:func:`safesep.operations.timeline.failure_recovery_deadline`;
        a report passes its Failure modes section's, computed once)."""
        timeline = build_timeline(self.t_release_s, self.nm.t2_s, self.run, self.contacts, self.passes, self.limits,
                                  self.mission.operations, self.first_track, self.od, recoveries)
        return replace(self, timeline=timeline, recoveries=list(recoveries))

    def with_envelope(self, envelope):
        """The plan with its budget per solar scenario flown as the envelope
        (:class:`safesep.studies.envelopes.envelope.EnvelopeResult`) schedules it: each scenario's
        formation on that scenario's truth model at its scheduled |p| (the verdict's; the
        envelope's own model where it is at that p), instead of the mission's p."""
        flights = []
        for sv in envelope.scenarios:
            nm = getattr(sv, "truth_model", None)
            if nm is None or nm.p_m_s != sv.p_m_s:
                nm = NonlinearModel.from_mission(sv.case.mission, "j2+drag", sv.p_m_s, design=sv.case.design)
            flights.append((sv.scenario, float(sv.density_kg_m3), sv.case.mission, nm))
        rows = [_scenario_row(self, *f) for f in flights]
        return replace(self, scenarios=rows, scenarios_source="the solar envelope's scenarios, each at its scheduled |p| "
                       "(the verdict's)")

    def utc(self, s_after_release):
        """UTC text of a time [s after the release]."""
        return tai_s_to_utc_iso(self.epoch_tai_s + self.t_release_s + s_after_release, 3)

    @property
    def end_s(self):
        """The plan's end [s after the release]: the end of formation keeping."""
        return float(self.run.t_end_s)

    def carrier_burns(self):
        """Every planned carrier burn after burn 2: ``[(t_s after the release, dv (3,) RTN [m/s], label), ...]``."""
        return [(t, dv, f"{m.label}, burn {i + 1} of 2") for m in self.run.maneuvers
                for i, (t, dv) in enumerate(m.burns())]

    def to_dict(self):
        m, ops = self.mission, self.mission.operations
        lead = ops.command_lead_time_s
        return {
            "mission": m.name, "epoch": m.epoch, "days": self.days,
            "release": self.utc(0.0), "end": self.utc(self.end_s),
            "inputs": {k: getattr(ops, k) for k in type(ops).model_fields if k != "tracking_station"} |
                      {"tracking_station": ops.tracking_station.model_dump()},
            "third_maneuver_time": self.t3_note,
            "timeline": [e.to_dict(self.epoch_tai_s, lead) for e in self.timeline],
            "contacts": [c.to_dict() for c in self.contacts],
            "tracking_passes": [c.to_dict() for c in self.passes],
            "formation_keeping": formation_dict(self, self.run, self.nm),
            "solar_scenarios": self.scenarios, "solar_scenarios_source": self.scenarios_source,
            "differential_drag_alternative": self.drag_alternative,
        }


def _formation_maneuvers(run):
    """The maneuvers of the formation phase: from its start (the band entered) to its end, but the
    brake that ends the third maneuver's return drift at the band's edge (part of the acquisition)."""
    t0 = math.inf if run.t_in_s is None else run.t_in_s
    ms = run.maneuvers
    return [x for j, x in enumerate(ms) if j and t0 <= x.t_a_s <= run.t_end_s
            and not (x.trigger == TRIGGERS[2] and j == 1)]


def _cycle_dv_per_day(run):
    """Δv per day over the plan's full bounce cycles (a maneuver at the band's drag-side exit to the
    next): each cycle's closing maneuver gives back what drag took over it; None without one."""
    ms = run.maneuvers
    pairs = [(a, b) for a, b in zip(ms[1:], ms[2:]) if a.trigger == b.trigger == TRIGGERS[0]]
    if not pairs:
        return None
    return sum(b.dv_m_s for _, b in pairs) / (sum(b.t_a_s - a.t_a_s for a, b in pairs) / _DAY_S)


def formation_dict(plan, run, nm, density_kg_m3=None):
    """The budget and limits of one truth-model plan ``run`` (plain JSON): every maneuver, the Δv,
    the Δv per day of the formation phase against the closed form, a dlambda's range, the largest
    distance and the smallest R-N distance against their limits."""
    m = plan.mission
    con = m.constraints
    n = nm.linear.n_rad_s
    ph = run.phase()
    rho = m.drag.density_kg_m3 if density_kg_m3 is None else density_kg_m3
    fk = _formation_maneuvers(run)
    mans = [{"label": x.label, "kind": x.kind, "start": plan.utc(x.t_a_s), "end": plan.utc(x.t_b_s),
             "t_after_release_s": x.t_a_s,
             "burns": [{"epoch": plan.utc(t), "dv_carrier_rtn_m_s": [float(v) for v in dv]} for t, dv in x.burns()],
             "dv_m_s": x.dv_m_s, "ada_before_m": float(x.roe_before_m[0]), "adlambda_before_m": float(x.roe_before_m[1]),
             "ada_target_m": x.ada_target_m, "target_band_m": [float(b) for b in x.band_m], "trigger": x.trigger,
             "phase": "formation keeping" if x in fk else "acquisition"} for x in run.maneuvers]
    decay = measured_drag_m_per_rad(run, n, nm.period_s)
    inside = ph.any()
    lam = np.abs(run.roe_m[1, ph]) if inside else np.array([np.nan])
    out = {
        "density_kg_m3": float(rho), "drag_scale_m_per_rad": run.c_m,
        "drag_decay_measured_m_per_rad": decay,
        "maneuvers": mans, "dv_total_m_s": float(sum(x.dv_m_s for x in run.maneuvers)),
        "dv_third_maneuver_m_s": run.maneuvers[0].dv_m_s if run.maneuvers else 0.0,
        "formation_start": None if run.t_in_s is None else plan.utc(run.t_in_s),
        "formation_end": plan.utc(run.t_end_s),
        "acquisition_h": None if run.t_in_s is None or not run.maneuvers else
        (run.t_in_s - run.maneuvers[0].t_a_s) / 3600.0,
        "days": plan.days,
        "dv_acquisition_m_s": float(sum(x.dv_m_s for x in run.maneuvers if x not in fk)),
        "dv_formation_keeping_m_s": float(sum(x.dv_m_s for x in fk)),
        "dv_per_day_m_s": float(sum(x.dv_m_s for x in fk)) / plan.days if inside else None,
        "dv_per_day_cycle_m_s": _cycle_dv_per_day(run),
        "dv_per_day_drag_measured_m_s": None if decay is None else float(drag_compensation_dv_m_s_per_day(decay, n)),
        "dv_per_day_closed_form_m_s": float(drag_compensation_dv_m_s_per_day(run.c_m, n)),
        "adlambda_min_m": float(np.min(lam)) if inside else None, "adlambda_max_m": float(np.max(lam)) if inside else None,
        "table2_adlambda_m": [con.adlambda_min_m, con.adlambda_max_m],
        "inside_table2": bool(inside and con.adlambda_min_m <= np.min(lam) and np.max(lam) <= con.adlambda_max_m),
        "max_distance_m": float(np.max(run.distance_m[ph])) if inside else None,
        "camera_range_m": m.camera.detection_range_m,
        "inside_camera_range": bool(inside and np.max(run.distance_m[ph]) <= m.camera.detection_range_m),
        "min_rn_distance_m": run.min_rn_m, "min_rn_limit_m": con.min_rn_distance_m,
        "passively_safe": bool(run.min_rn_m >= con.min_rn_distance_m),
    }
    out["holds"] = bool(out["inside_table2"] and out["inside_camera_range"] and out["passively_safe"])
    return out


def _resolve_t3(mission, nm, t_release, contacts, passes):
    """(third maneuver [s after the release], note, first tracking pass, the orbit determination's passes)."""
    ops, tm = mission.operations, mission.third_maneuver
    t_mission = nm.te24_s if tm.time_after_release_s is None else float(tm.time_after_release_s)
    after = [p for p in passes if p.start_s >= t_release]
    first = None
    if after:
        d = release_distance_m(nm, np.array([p.start_s - t_release for p in after]))
        ok = np.flatnonzero(d >= mission.constraints.adlambda_min_m)
        first = after[int(ok[0])] if ok.size else None
    od = od_passes(passes, first.start_s, ops.od_passes, ops.od_pass_spacing_s) if first is not None else []
    if len(od) < ops.od_passes:
        raise InputError("operations.tracking_station", ops.tracking_station.name, "-",
                         f"a station with {ops.od_passes} passes for the orbit determination before the plan's end "
                         f"({len(od)} found)")
    ready = od[-1].end_s + ops.od_processing_s + ops.command_lead_time_s
    c, up = first_uplink(ready, contacts)
    if c is None:
        raise InputError("ground_station", len(mission.ground_station), "-",
                         "stations with a contact after the orbit determination (none to uplink the third maneuver)")
    earliest = up - t_release
    if earliest <= t_mission:
        return t_mission, f"the mission's time ({t_mission / 3600.0:.2f} h after the release)", first, od
    return earliest, (f"the first uplink after the orbit determination and the command lead time ({earliest / 3600.0:.2f} h "
                      f"after the release; the mission's {t_mission / 3600.0:.2f} h is too early)"), first, od


#: Contacts computed in this process: (the carrier's orbit and forces, epoch, stations) -> (span [d],
#: contacts, passes); a shorter span takes the first ones (missions that differ in the release only, as a
#: test suite's, share them).
_CONTACTS = {}


def _contacts(mission, span_days, forces):
    """(the ground stations' contacts, the tracking station's passes) over ``span_days`` from the epoch."""
    if span_days > MAX_DAYS:
        raise InputError("--days", mission.operations.formation_days, "d", f"short enough for the plan to end "
                         f"within {MAX_DAYS:g} d of the epoch (the contacts' span; {span_days:.1f} d needed)")
    key = (mission.carrier.model_dump_json(), mission.epoch, repr(replace(forces, b_deployed_m2_kg=0.0)),
           mission.contact.step_s, tuple(g.model_dump_json() for g in mission.ground_station),
           mission.operations.tracking_station.model_dump_json())
    if key not in _CONTACTS or _CONTACTS[key][0] < span_days:
        # the tracking station as a [[ground_station]] entry; both searched on one propagated carrier track
        tracking = mission.replace(ground_station=[mission.operations.tracking_station.model_dump()]).ground_station
        stations, passes = ground_contacts(mission, span_days, forces=forces,
                                           station_groups=(mission.ground_station, tracking))
        _CONTACTS.clear() if len(_CONTACTS) >= 8 else None
        _CONTACTS[key] = (span_days, stations, passes)
    _, stations, passes = _CONTACTS[key]
    end = span_days * _DAY_S
    return [c for c in stations if c.end_s <= end], [p for p in passes if p.end_s <= end]


#: Plans made in this process (a run makes the plan once for its CCSDS files and its report; an
#: export made twice in one process, as the tests do, plans once): key -> OperationsPlan.
_PLANS = {}


def operations_plan(mission, days=None, *, scenarios=True, recoveries=None, nm=None):
    """The :class:`OperationsPlan` of ``mission`` for ``days`` [d] of formation keeping (default
    ``[operations] formation_days``); ``scenarios``: also the budget per solar scenario;
    ``recoveries``: the failure modes' recoveries that give the release's and burn 2's deadlines
    (:func:`safesep.operations.timeline.failure_recovery_deadline`): None to compute them here
    (:func:`failure_recoveries`), False to leave them pending (a report fills them from its
    Failure modes section, :meth:`OperationsPlan.with_recoveries`); ``nm``: the truth model of the
    mission if already made. One-line :class:`InputError` s for what the plan cannot do."""
    check_plan_inputs(mission)
    days = check_days(mission.operations.formation_days if days is None else days)
    key = (mission.model_dump_json(), days, bool(scenarios), recoveries is False)
    cached = recoveries is None or recoveries is False
    if cached and nm is None and key in _PLANS:
        return _PLANS[key]
    plan = _make_plan(mission, days, scenarios, recoveries, nm)
    if cached and nm is None:
        _PLANS.clear() if len(_PLANS) >= 4 else None
        _PLANS[key] = plan
    return plan


def failure_recoveries(mission, nm, contacts, t_release_s, t3_s):
    """``[(mode, recovery, label), ...]``: the recovery of each case of the failure modes of the release
    and of burn 2 (:data:`safesep.operations.timeline.FAILURE_MODES_OF_EVENT`) on the undispersed
    release (issue 30: :func:`safesep.studies.failures.failuremodes.propagate_case`, :func:`safesep.studies.failures.recovery.recovery`,
    the contacts' starts after the release), the same function and cases as ``safesep contingency``'s."""
    from ..studies.failures.failuremodes import mode_cases, propagate_case
    from ..studies.failures.recovery import recovery, recovery_memo
    from .timeline import FAILURE_MODES_OF_EVENT

    modes = {m for ms in FAILURE_MODES_OF_EVENT.values() for m in ms}
    starts = [c.start_s - t_release_s for c in contacts if c.start_s >= t_release_s]
    out, memo = [], recovery_memo()  # the restoring arcs neighbouring cases' recoveries share
    for case in mode_cases(mission, nm):
        if case.mode in modes:
            result = propagate_case(mission, nm, case, 0, mission.montecarlo.seed, nm.p_m_s)
            # result.case, not case: it carries the worst variant found (the tip-off azimuth), which the
            # recovery propagates from, as safesep contingency's does
            out.append((case.mode, recovery(mission, nm, result.case, result, starts, t3_s, memo), case.label))
    return out


def _make_plan(mission, days, scenarios, recoveries, nm):
    ops = mission.operations
    fm = force_model(mission)
    nm = NonlinearModel.from_mission(mission, "j2+drag") if nm is None else nm
    t_release = carrier_release_time_s(mission, fm)
    t_mission = nm.te24_s if mission.third_maneuver.time_after_release_s is None else \
        mission.third_maneuver.time_after_release_s
    # The plan ends at most acquisition_days + days after the third maneuver (the band entered by then)
    span = (t_release + t_mission) / _DAY_S + ops.acquisition_days + days + 0.5
    nm = _plan_model(mission, nm, span * _DAY_S)
    contacts, passes = _contacts(mission, span, fm)
    t3, note, first, od = _resolve_t3(mission, nm, t_release, contacts, passes)
    memo = {}  # the arcs the plan's runs share (the drag alternative's release and first arcs are the plan's)
    run = fly_formation(nm, mission, t3, days, memo=memo)
    if t_release + run.t_end_s > span * _DAY_S - 0.25 * _DAY_S:  # a late third maneuver or entry: contacts to the end
        contacts, passes = _contacts(mission, (t_release + run.t_end_s) / _DAY_S + 0.5, fm)
    limits = missed_maneuver_limits(run, nm, mission, LIMITS_WINDOW_S)
    if recoveries is None:
        recoveries = failure_recoveries(mission, nm, contacts, t_release, t3)
    recoveries = None if recoveries is False else list(recoveries)
    end = t_release + run.t_end_s + 0.5 * _DAY_S  # and the contacts of the reactions after the last maneuver
    contacts, passes = [c for c in contacts if c.start_s <= end], [p for p in passes if p.start_s <= end]
    timeline = build_timeline(t_release, nm.t2_s, run, contacts, passes, limits, ops, first, od, recoveries)
    plan = OperationsPlan(mission, days, utc_iso_to_tai_s(mission.epoch), t_release, nm, run, timeline, contacts,
                          passes, note, limits=limits, first_track=first, od=od, recoveries=recoveries, t3_s=float(t3))
    plan.drag_alternative = _drag_alternative(plan, memo)
    if scenarios and mission.drag.enabled:
        plan.scenarios, plan.scenarios_source = _scenarios(plan)
    return plan


def _plan_model(mission, nm, horizon_s):
    """``nm`` with its NRLMSIS field fitted over the whole plan (the truth model's own covers the release to E24)."""
    if not nm.forces.field:
        return nm
    from ..dynamics.atmosphere import with_msis_field

    return replace(nm, forces=with_msis_field(mission, replace(nm.forces, msis_field=None), np.asarray(nm.r0_m),
                                              horizon_s))


def _drag_alternative(plan, memo=None):
    """Differential drag by the carrier's attitude (see the module's text), plain JSON (``memo``: the arcs
    the plan's run propagated, :func:`safesep.operations.formation.fly_formation`)."""
    m, ops, nm = plan.mission, plan.mission.operations, plan.nm
    if ops.carrier_area_max_m2 is None or not nm.drag:
        return {"assessed": False, "why": "the mission gives no operations.carrier_area_max_m2" if nm.drag else "no drag"}
    c = m.carrier
    b_c, b_d = nm.b_carrier_m2_kg, nm.b_carrier_m2_kg + nm.linear.delta_b_nom_m2_kg
    b_max = ballistic_drag_coefficient(c.drag_coefficient, ops.carrier_area_max_m2, c.mass_kg)
    db_min = b_d - b_max
    out = {"assessed": True, "carrier_area_m2": [c.area_m2, ops.carrier_area_max_m2], "b_carrier_m2_kg": [b_c, b_max],
           "b_deployed_m2_kg": b_d, "delta_b_m2_kg": [b_d - b_c, db_min],
           "drag_only_feasible": bool((b_d - b_c) * db_min <= 0.0),
           "carrier_area_for_delta_b_zero_m2": b_d * c.mass_kg / c.drag_coefficient, "source": ops.carrier_area_max_source}
    base = formation_dict(plan, plan.run, nm)
    if b_max > b_c and db_min * (b_d - b_c) > 0.0:  # the largest area shrinks dB without changing its sign
        c_alt = nm.linear.drag_m_per_delta_b * db_min
        run = fly_formation(nm, m, plan.run.maneuvers[0].t_a_s, plan.days, b_carrier_m2_kg=b_max, c_m=c_alt,
                            memo=memo)
        alt = formation_dict(plan, run, nm)
        keys = ("dv_per_day_m_s", "dv_per_day_cycle_m_s", "dv_per_day_drag_measured_m_s", "dv_per_day_closed_form_m_s",
                "dv_formation_keeping_m_s", "dv_acquisition_m_s", "adlambda_min_m", "adlambda_max_m", "holds")
        out["hybrid"] = {k: alt[k] for k in keys} | {"maneuvers": alt["maneuvers"]}
        out["thrust_only"] = {k: base[k] for k in keys}
        cheaper = alt["dv_per_day_drag_measured_m_s"] < base["dv_per_day_drag_measured_m_s"]
        out["cheaper"] = "hybrid: thrust with the carrier at its largest area" if cheaper else "thrust alone"
    out["statement"] = _drag_statement(out, base)
    return out


def _drag_statement(out, base):
    if out["drag_only_feasible"]:
        return ("differential drag alone can hold the formation (dB changes sign between the carrier's attitudes); not "
                "flown here: the plan flies tangential double burns")
    text = (f"differential drag alone cannot hold the formation: dB = B_deployed - B_carrier stays "
            f"{'positive' if out['delta_b_m2_kg'][0] > 0 else 'negative'} over the carrier's attitudes "
            f"({out['delta_b_m2_kg'][0]:.4g} to {out['delta_b_m2_kg'][1]:.4g} m^2/kg; dB = 0 needs a carrier area of "
            f"{out['carrier_area_for_delta_b_zero_m2']:.2f} m^2)")
    h = out.get("hybrid")
    if h:
        text += (f"; with the carrier at its largest area between burns the Δv that cancels drag falls from "
                 f"{base['dv_per_day_drag_measured_m_s']:.4f} to {h['dv_per_day_drag_measured_m_s']:.4f} m/s per day "
                 f"(truth model; closed form {base['dv_per_day_closed_form_m_s']:.4f} to "
                 f"{h['dv_per_day_closed_form_m_s']:.4f}): the hybrid is cheaper in propellant, at the cost of holding "
                 "the carrier's attitude (and its camera's pointing) between burns")
    return text


def _scenarios(plan):
    """The budget per solar scenario, and where the scenarios come from."""
    from ..dynamics.atmosphere import orbit_averaged_density_kg_m3  # here: skyfield and pymsis only for scenarios
    from ..studies.envelopes.solar import scenario_mission

    m = plan.mission
    given = m.solar_scenarios.scenarios()
    scen = given or [Scenario(name=k, f107_sfu=v[0], f107a_sfu=v[1], ap=v[2], kind="preset") for k, v in PRESETS.items()]
    source = ("the mission's [solar_scenarios]" if given else
              "ECSS-E-ST-10-04C Table 6-3 low, mean and high activity (the mission's [solar_scenarios] names none)")
    out = []
    for s in scen:
        rho = float(orbit_averaged_density_kg_m3(m, s.f107_sfu, s.f107a_sfu, s.ap))
        ms = scenario_mission(m, s, rho)
        out.append(_scenario_row(plan, s, rho, ms, NonlinearModel.from_mission(ms, "j2+drag")))
    return out, source


def _scenario_row(plan, s, rho, ms, nm_s):
    """The budget of scenario ``s`` (density ``rho`` [kg/m^3], its mission ``ms`` and truth model
    ``nm_s``, burn 2 at that model's p): the plan's formation flown again from its third maneuver."""
    run = fly_formation(nm_s, ms, plan.t3_s, plan.days)
    row = formation_dict(plan, run, nm_s, rho)
    return {"name": s.name, "f107_sfu": s.f107_sfu, "f107a_sfu": s.f107a_sfu, "ap": s.ap, "p_m_s": float(nm_s.p_m_s),
            **row}
