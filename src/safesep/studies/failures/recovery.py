"""Failure modes in the verdict (issue 30): each mode's probability, its conditional and
combined risk, and for an unsafe mode the recovery that the physics calls for, with the latest
time after the failure at which it still restores the limits, against the time the ground needs
to react.

**Risk.** A mode's probability of occurrence q comes from the mission file with its source, or
it is "not assessed". Its dispersed truth-model Monte Carlo (:func:`safesep.studies.failures.failuremodes.propagate_case`)
is sized to resolve the threshold T divided by q (:func:`mode_samples`: zero events in
n >= 3.84 q / T give a 95 % upper bound at most T / q); the conditional risk P(unsafe | mode) and
P(recontact | mode) have Wilson intervals, the combined risk q P(.. | mode) is judged against the
nominal events' thresholds (``acceptance.passive_safety_max``, ``recontact_max``).

**Recovery** (the undispersed release of the failed case, on the truth model: both bodies
propagated with J2 and drag from the failed trajectory's state at each candidate time):

- *retry burn 2* (burn 2 missed, partial or in a wrong direction): the carrier fires what is
  missing of the commanded burn, commanded minus executed, at the burn-2 argument of latitude j
  revolutions later (the same impulse map, Eq. 3);
- *collision-avoidance burn* (the bodies come within the limit in 3-D): an along-track carrier
  burn of ``operations.cam_dv_m_s`` that drifts the released satellite away (Eq. 2);
- *early third maneuver* (any other loss of passive safety): the drift-removal double burn of
  :func:`safesep.studies.failures.thirdburn.plan_double_burn`, half a revolution apart, planned on the
  truth model's mean ROE at that time.

A recovery at time t restores the limits when, from the failure to t, the 3-D distance stays above
``early_phase.min_distance_m`` (only the along-track separation protects, as in the early phase)
and, for ``operations.recovery_horizon_h`` after it, the R-N distance (after the last recovery
burn; not for a collision-avoidance burn) and the 3-D distance stay above
``constraints.min_rn_distance_m`` and the formation holds (at the output nodes). The deadline is the
last candidate time of the first run of times that restore them. The reaction time is the time from
the failure to the start of the next ground contact ([[ground_station]]) plus
``operations.command_lead_time_s``; a mode whose deadline comes first needs an on-board response.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...dynamics.burntime import argument_of_latitude
from ...dynamics.freeflight import ArcMemo, propagate_states
from ...dynamics.propagation import propagate_release, rtn_to_inertial
from ...truth.nonlinear import mean_aroe_m
from .failuremodes import _carrier_at_release, _lanes, output_times_s, trajectory_metrics
from .thirdburn import plan_double_burn

__all__ = ["mode_samples", "failure_time_s", "recovery_action", "recovery", "reaction_time_s", "mode_risk",
           "ACTIONS", "Z95_ZERO", "RECOVERY_MEMO_LANES", "recovery_memo"]

#: Recovery actions by name.
ACTIONS = ("retry burn 2", "collision-avoidance burn", "early third maneuver")

#: Zero events in n samples give a 95 % Wilson upper bound of about Z95_ZERO / n.
Z95_ZERO = 3.8415

#: Most candidate recovery times tried per mode.
MAX_CANDIDATES = 48


#: Bodies a mission's recoveries keep for the next mode's (:class:`safesep.dynamics.freeflight.ArcMemo`): a
#: few modes' restoring arcs (the default mission's modes restore with at most 96 bodies each), some 25 MB.
RECOVERY_MEMO_LANES = 512


def recovery_memo():
    """The ``memo`` one mission's :func:`recovery` calls share (:data:`RECOVERY_MEMO_LANES` bodies)."""
    return ArcMemo(RECOVERY_MEMO_LANES)


def mode_samples(mission, probability):
    """Dispersed samples of a mode: ``failure_modes.samples`` when not assessed, else enough to
    resolve the smallest hard threshold divided by ``probability`` (at most ``max_samples``).

    >>> from safesep.mission.files import default_mission
    >>> m = default_mission()
    >>> mode_samples(m, None), mode_samples(m, 1e-2), mode_samples(m, 1.0)
    (16, 385, 4096)
    """
    fm, acc = mission.failure_modes, mission.acceptance
    if probability is None or probability <= 0.0:
        return int(fm.samples)
    small = min(acc.passive_safety_max, acc.recontact_max)
    return int(min(fm.max_samples, max(fm.samples, math.ceil(Z95_ZERO * probability / small))))


def failure_time_s(case, t2_s, t3_s):
    """When the failure happens [s from the release]: burn 2's planned (or early) time for a
    burn-2 mode, the release for a deployer or attitude mode, the third maneuver's planned time
    without it."""
    if case.mode == "nominal_no_third_maneuver":
        return float(t3_s)
    if case.mode.startswith("burn2"):
        return float(t2_s + min(0.0, case.t2_offset_s))
    return 0.0


def recovery_action(case, result, limit_m):
    """The action the physics calls for (:data:`ACTIONS`), or None for a mode that is not unsafe."""
    if result.status != "unsafe":
        return None
    if case.mode in ("burn2_missed", "burn2_partial", "burn2_direction"):
        return ACTIONS[0]
    if not result.min_distance_3d_m >= limit_m:
        return ACTIONS[1]
    return ACTIONS[2]


def reaction_time_s(contacts_s, t_fail_s, lead_s):
    """(reaction time [s after the failure], the contact's start [s from the release]): the next
    contact starting after the failure plus the command lead time; (None, None) without one."""
    nxt = [c for c in contacts_s if c >= t_fail_s]
    if not nxt:
        return None, None
    return float(nxt[0] - t_fail_s + lead_s), float(nxt[0])


def _candidates(action, nm, t_fail, t_end, t_close):
    if action == ACTIONS[0]:
        j0 = max(1, math.ceil((t_fail - nm.t2_s) / nm.period_s + 1e-9))
        out = nm.t2_s + nm.period_s * np.arange(j0, j0 + MAX_CANDIDATES)
    elif action == ACTIONS[1]:
        out = np.linspace(t_fail + 60.0, max(t_fail + 60.0, t_close - 60.0), MAX_CANDIDATES // 2)
    else:
        out = t_fail + 60.0 + 0.25 * nm.period_s * np.arange(MAX_CANDIDATES)
    return out[out < t_end]


def _impulses(action, nm, case, states, mission, dv2_plan, dv2_exec):
    """Carrier burns (first at the candidate time, second half a revolution later) ``(3, L)`` each."""
    r_c, v_c, r_d, v_d = states
    lanes = r_c.shape[1]
    zero = np.zeros((3, lanes))
    if action == ACTIONS[0]:
        return np.repeat((-(dv2_plan - dv2_exec))[:, None], lanes, 1), zero
    if action == ACTIONS[1]:
        burn = np.zeros((3, lanes))
        burn[1] = nm.linear.want * mission.operations.cam_dv_m_s
        return burn, zero
    x = mean_aroe_m(r_d, v_d, r_c, v_c, nm.zonal_degree, nm.mu_m3_s2)
    u = argument_of_latitude(r_c, v_c, "mean")
    c = nm.linear.drag_m_per_delta_b * nm.linear.delta_b_nom_m2_kg if nm.drag else 0.0
    a, b = plan_double_burn(x, u, nm.linear.n_rad_s, None, c)
    return -a, -b


def recovery(mission, nm, case, result, contacts_s, t3_s, memo=None):
    """The recovery of an unsafe mode (module docstring): {action, deadline_s (after the failure),
    earliest_s, reaction_time_s, next_contact_s, failure_s, in_time, on_board_response,
    candidates}; None for a mode that is not unsafe. ``memo``: a dict shared by the recoveries of one
    mission's modes: a restoring arc propagated for one mode is not propagated again for another
    (:func:`safesep.dynamics.freeflight.propagate_states`)."""
    con, ops = mission.constraints, mission.operations
    action = recovery_action(case, result, con.min_rn_distance_m)
    if action is None:
        return None
    fm = mission.failure_modes
    window = fm.window_days * 86400.0
    t_fail = failure_time_s(case, nm.t2_s, t3_s)
    horizon = ops.recovery_horizon_h * 3600.0
    t_close = result.t_min_distance_3d_s
    cands = _candidates(action, nm, t_fail, window - horizon - nm.period_s, t_close)
    reaction, contact = reaction_time_s(contacts_s, t_fail, ops.command_lead_time_s)
    out = {"action": action, "failure_s": t_fail, "deadline_s": None, "earliest_s": None,
           "reaction_time_s": reaction, "next_contact_s": contact, "lead_time_s": ops.command_lead_time_s,
           "lead_source": ops.command_lead_source, "in_time": False, "on_board_response": False,
           "candidates": int(cands.size), "horizon_s": horizon}
    if cands.size:
        ok = _restores(mission, nm, case, result, action, cands, t_fail, horizon, memo)
        good = np.flatnonzero(ok)
        if good.size:
            first = int(good[0])
            last = first
            while last + 1 < ok.size and ok[last + 1]:
                last += 1
            out["earliest_s"], out["deadline_s"] = float(cands[first] - t_fail), float(cands[last] - t_fail)
            out["deadline_at_search_end"] = bool(last == ok.size - 1)  # the deadline is at least this
    if out["deadline_s"] is not None:
        out["in_time"] = reaction is not None and reaction <= out["deadline_s"]
        out["on_board_response"] = not out["in_time"]
    return out


def _restores(mission, nm, case, result, action, cands, t_fail, horizon, memo=None):
    """Per candidate time, whether the action restores the limits (module docstring)."""
    con, p = mission.constraints, nm.p_m_s
    window = mission.failure_modes.window_days * 86400.0
    dv1, dv2, db = _lanes(nm, case, None, p)
    dv1, dv2, db = dv1[:, :1], dv2[:, :1], db[:1]
    worst = int(case.parameters.get("worst_azimuth_deg", 0.0) // 90.0)
    if len(case.dv1_matrices) > 1:  # the worst tip-off azimuth of the case
        dv1 = (case.dv1_matrices[worst] @ np.asarray(nm.linear.dv1_rtn_m_s))[:, None]
    t2 = nm.t2_s - case.release_delay_s + case.t2_offset_s
    t = np.union1d(output_times_s(window, t2, nm.period_s, mission.failure_modes.nodes_per_rev), cands)
    # the carrier at the release: the case's own propagation's start (propagated once, by propagate_case)
    r0, v0 = (_carrier_at_release(nm, case.release_delay_s) if result.carrier_at_release is None
              else result.carrier_at_release)
    b_c = case.carrier_area_factor * nm.b_carrier_m2_kg
    b_d = max(float(db[0]) + nm.b_carrier_m2_kg, 0.0) if nm.drag else b_c
    forces = nm.force_model(nm.b_carrier_m2_kg)
    res = propagate_release(r0[:, None], v0[:, None], dv1, np.array([t2 if 0.0 < t2 < window else window + 1e6]),
                            -dv2, t, forces, b_carrier_m2_kg=np.array([b_c]), b_deployed_m2_kg=np.array([b_d]))
    failed = tuple(np.asarray(x, dtype=float)[:, 0, :] for x in res[:4])
    d3_failed = np.linalg.norm(failed[2] - failed[0], axis=0)
    idx = np.searchsorted(t, cands)
    states = tuple(x[:, idx] for x in failed)
    plan = np.asarray(nm.linear.commanded_dv2_m_s(abs(float(p))))
    first, second = _impulses(action, nm, case, states, mission, plan, case.dv2_matrix @ plan)
    r_c, v_c, r_d, v_d = states
    v_c = v_c + rtn_to_inertial(first, r_c, v_c)
    step = nm.period_s / mission.failure_modes.nodes_per_rev
    t_rel = np.linspace(0.0, horizon, int(math.ceil(horizon / step)) + 1)
    half = 0.5 * nm.period_s
    two = action == ACTIONS[2]
    after = propagate_states(r_c, v_c, r_d, v_d, t_rel, forces, b_carrier_m2_kg=np.full(cands.size, b_c),
                             b_deployed_m2_kg=np.full(cands.size, b_d), burn_s=np.full(cands.size, half if two else
                                                                                         horizon + 1e6),
                             dv_carrier_rtn_m_s=second, memo=memo)
    lanes = trajectory_metrics(t_rel, tuple(np.asarray(x, float) for x in after[:4]), half if two else 0.0, horizon,
                               nm.period_s, con.min_rn_distance_m, con.evaporation_m, nm.linear.want,
                               replace(forces, b_carrier_m2_kg=b_c))
    early = mission.early_phase.min_distance_m
    ok = []
    for j, lane in enumerate(lanes):
        before = (t >= max(t_fail, half)) & (t <= cands[j])  # the release's departure excluded
        wait_ok = not before.any() or float(np.min(d3_failed[before])) >= early
        rn_from = t_rel >= (half if two else 0.0)
        rn_ok = action == ACTIONS[1] or float(np.min(lane["rn"][rn_from])) >= con.min_rn_distance_m
        d3_ok = float(np.min(lane["d3"][1:])) >= con.min_rn_distance_m
        ok.append(bool(lane["finite"] and wait_ok and rn_ok and d3_ok and lane["formation_lost"] is None))
    return np.array(ok, dtype=bool)


def mode_risk(mission, case, result):
    """Conditional and combined risks of a mode (module docstring): {probability_of_occurrence,
    probability_source, assessed, conditional: {passive_safety_lost, recontact}, combined: {...},
    status}."""
    q = case.probability
    src = getattr(getattr(mission.failure_modes, case.mode), "probability_source", None)
    d = result.dispersed
    acc = mission.acceptance
    out = {"probability_of_occurrence": q, "probability_source": src, "assessed": q is not None,
           "samples": int(d.get("samples", 0)), "conditional": {}, "combined": {}, "status": "not assessed"}
    fails = False
    for key, thr in (("passive_safety_lost", acc.passive_safety_max), ("recontact", acc.recontact_max)):
        if key not in d:
            continue
        pr = d[key]
        out["conditional"][key] = pr
        if q is not None:
            up = q * pr["ci95"][1]
            out["combined"][key] = {"estimate": q * pr["estimate"], "ci95": [q * pr["ci95"][0], up],
                                    "threshold": thr, "status": "PASS" if up <= thr else "FAIL"}
            fails |= up > thr
    if q is not None:
        out["status"] = "FAIL" if fails else "PASS"
    return out

