"""Formation keeping on the truth model (issue 33): both bodies propagated numerically (J2, drag
on each body with its own ballistic coefficient, :mod:`safesep.dynamics.propagation`) from the
release, through burn 2, the third maneuver and every formation-keeping maneuver, for the days
planned.

The release arc is the truth model's nominal release (:class:`safesep.truth.nonlinear.NonlinearModel`:
the deployer impulse at t = 0, burn 2 at the carrier's mean u2). From the third maneuver on,
each maneuver is a carrier double burn half a revolution apart (Eq. 7 with du = pi,
:func:`safesep.studies.failures.thirdburn.plan_double_burn`: two tangential halves, e and i unchanged),
planned on the deployed satellite's mean ROE at its first burn
(:func:`safesep.truth.nonlinear.mean_aroe_m`) and aimed by the guidance law of
:mod:`safesep.operations.guidance`: the third maneuver stops the outward drift and sets the drift
that brings the formation back into the band (within ``[operations] acquisition_days``); each
later one is a bounce. The arcs between burns are one propagation each
(:func:`safesep.dynamics.freeflight.propagate_burns`); the next maneuver comes where the
propagated mean a dlambda leaves the band (its first burn half a revolution before) or, after a
return drift, enters it. Maneuver times are rounded to the microsecond (the CCSDS files' resolution).

The formation phase starts when the mean a dlambda first enters the band after the third
maneuver and lasts ``days``; over it the module reports the mean a dlambda's range (against
Table 2's window), the largest 3-D distance (against the camera's range, sampled at the nodes)
and, from burn 2 on, the minimum R-N distance (refined between nodes,
:func:`safesep.dynamics.relative.distance_minima`, the one minimum).

A maneuver's failure deadline (:func:`missed_maneuver_limits`): the time after it at which,
without it and the rest of the plan, the formation first leaves its limits (the third
maneuver: the formation lost, beyond the evaporation distance or overtaken, or passive safety
lost; a formation-keeping maneuver: Table 2's window, the camera's range or passive safety).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.burntime import argument_of_latitude
from ..dynamics.freeflight import propagate_burns, propagate_states
from ..dynamics.propagation import propagate_release
from ..dynamics.relative import curvilinear_path, distance_minima
from ..studies.failures.thirdburn import plan_double_burn
from ..truth.nonlinear import NonlinearModel, mean_aroe_m
from .guidance import AIM_KINDS, aim_ada_m, along_track_targets_m

__all__ = ["TRIGGERS", "PlannedManeuver", "FormationRun", "fly_formation", "missed_maneuver_limits", "measured_drag_m_per_rad",
           "release_distance_m", "round_us"]

#: Why a formation-keeping maneuver comes when it does: the mean a dlambda leaves the band on the
#: side drag pushes it to, or on the far side (past the drag turn's vertex), or enters it after a return.
TRIGGERS = ("band exit, drag side", "band exit, far side", "band entry")

#: Propagation span of one arc before the next maneuver is looked for [s] (three days).
_ARC_S = 3 * 86400.0
_DAY_S = 86400.0


def round_us(t_s):
    """``t_s`` [s] rounded to the microsecond (the CCSDS files' epochs)."""
    return round(float(t_s) * 1e6) / 1e6


@dataclass(frozen=True, eq=False)
class PlannedManeuver:
    """A carrier double burn: first and second burn times [s after the release], the carrier's
    commanded impulses ``(3,)`` each [m/s, its RTN], the kind of its aim (:data:`AIM_KINDS`), the mean ROE before it (6,) [m], its aimed a da [m] and the band (lo, hi) [m]."""

    index: int
    label: str
    kind: str
    t_a_s: float
    t_b_s: float
    dv_a_m_s: np.ndarray
    dv_b_m_s: np.ndarray
    roe_before_m: np.ndarray
    ada_target_m: float
    band_m: tuple
    trigger: str = "planned time"  # or one of TRIGGERS

    @property
    def dv_m_s(self):
        return float(np.linalg.norm(self.dv_a_m_s) + np.linalg.norm(self.dv_b_m_s))

    def burns(self):
        """``[(t_s, carrier dv (3,)), ...]`` of its two burns."""
        return [(self.t_a_s, self.dv_a_m_s), (self.t_b_s, self.dv_b_m_s)]


@dataclass
class FormationRun:
    """The truth-model plan: maneuvers, nodes ``t_s`` (T,) [s after the release], mean ROE
    ``roe_m`` (6, T), 3-D and R-N distances (T,) [m], the states before each maneuver, the start
    and end of the formation phase [s after the release] (``t_in_s`` None: the band was not
    reached) and the drag scale ``c_m`` [m/rad] the guidance used."""

    maneuvers: list
    t_s: np.ndarray
    roe_m: np.ndarray
    distance_m: np.ndarray
    rn_m: np.ndarray
    t2_s: float
    t_in_s: float | None
    t_end_s: float
    c_m: float
    min_rn_m: float
    states_before: list = field(default_factory=list)
    b_carrier_m2_kg: float = 0.0

    def phase(self):
        """Mask (T,) of the nodes of the formation phase."""
        if self.t_in_s is None:
            return np.zeros(self.t_s.shape, dtype=bool)
        return (self.t_s >= self.t_in_s) & (self.t_s <= self.t_end_s)


def _nodes(t0, t1, step, burns=()):
    """Output nodes from t0 to t1 every ``step`` with each burn time and a node 1 ms before it, on
    the microsecond grid of the maneuver times."""
    t = np.append(np.arange(t0, t1, step), t1)
    extra = [x for tb, _ in burns if t0 < tb <= t1 for x in (tb - 1e-3, tb)]
    return np.unique(np.round(np.union1d(t, extra) * 1e6) / 1e6)


def _metrics(t, states, forces):
    """Mean ROE (6, T), 3-D distance (T,), curvilinear R-N distance (T,) and the curvilinear path
    (position, rate; each (3, 1, T)) of one lane's states (3, 1, T); ``forces`` the carrier's (its
    acceleration in the curvilinear frame, :func:`safesep.dynamics.relative.curvilinear_path`)."""
    states = tuple(np.asarray(x) for x in states)
    r_c, v_c, r_d, v_d = (x[:, 0] for x in states)
    roe = mean_aroe_m(r_d, v_d, r_c, v_c)
    rho = r_d - r_c
    path = curvilinear_path(forces, states)
    cur = path[0][:, 0]
    return roe, np.sqrt(np.sum(rho * rho, axis=0)), np.hypot(cur[0], cur[2]), path


def _b_deployed(nm):
    """The deployed satellite's ballistic drag coefficient [m^2/kg]: the carrier's plus the nominal dB."""
    return nm.b_carrier_m2_kg + nm.linear.delta_b_nom_m2_kg if nm.drag else nm.b_carrier_m2_kg


def _release_arc(nm, t_s, memo=None):
    """The truth model's nominal release (deployer impulse, burn 2 at the carrier's mean u2) at the
    nodes ``t_s`` (T,) [s after the release]: :class:`safesep.dynamics.propagation.ReleaseStates` of one lane
    (``memo``: a dict of the arcs already propagated, by their inputs, filled and reused)."""
    lin = nm.linear
    args = (np.asarray(nm.r0_m, dtype=float)[:, None], np.asarray(nm.v0_m_s, dtype=float)[:, None],
            np.asarray(lin.dv1_rtn_m_s, dtype=float)[:, None], np.array([nm.t2_s], dtype=float),
            -np.asarray(lin.commanded_dv2_m_s(nm.p_m_s), dtype=float)[:, None], np.asarray(t_s, dtype=float))
    forces = nm.force_model(_b_deployed(nm))
    if memo is None:
        return propagate_release(*args, forces)
    key = ("release arc", repr(forces), *(a.tobytes() for a in args))
    if key not in memo:
        memo[key] = propagate_release(*args, forces)
    return memo[key]


def release_distance_m(nm: NonlinearModel, t_s):
    """Distance [m] between the bodies (T,) on the nominal release without a third maneuver at
    ``t_s`` (T,) [s after the release, increasing]."""
    r_c, _, r_d, _ = (np.asarray(x)[:, 0] for x in _release_arc(nm, np.asarray(t_s, dtype=float))[:4])
    return np.sqrt(np.sum((r_d - r_c) ** 2, axis=0))


def _plan(nm, mission, state, t_s, c_m, w_allowed_rad, index, label, trigger):
    """The double burn at ``t_s`` from ``state`` (four (3,) arrays): a :class:`PlannedManeuver`."""
    r_c, v_c, r_d, v_d = state
    x = mean_aroe_m(r_d, v_d, r_c, v_c)
    u = float(argument_of_latitude(r_c, v_c, "mean"))
    lo, hi = along_track_targets_m(mission, math.hypot(x[2], x[3]), math.hypot(x[4], x[5]))
    half = 0.5 * nm.period_s
    target = 0.0
    for _ in range(3):  # aim at the a dlambda of the second burn: the drift over the half revolution moves it
        lam_b = x[1] - 1.5 * math.pi * 0.5 * (x[0] + target)
        a, kind = aim_ada_m(lam_b, lo, hi, c_m, max(w_allowed_rad - math.pi, 2.0 * math.pi))
        target = float(a)
    dv_a, dv_b = plan_double_burn(x, u, nm.linear.n_rad_s, None, c_m, ada_target_m=target)
    t_a = round_us(t_s)
    return PlannedManeuver(index, label, AIM_KINDS[int(kind)], t_a,
                           round_us(t_a + half), -np.asarray(dv_a, dtype=float), -np.asarray(dv_b, dtype=float),
                           x, target, (lo, hi), trigger)


def _next_trigger(t, roe, man, c_m, after_s, slack_m):
    """The node index of the next maneuver after ``man`` on the arc's nodes ``t`` (mean ROE ``roe``)
    and why (:data:`TRIGGERS`), or (None, None): where the mean a dlambda leaves the band outward
    (the node nearest half a revolution before, its first burn; past the far edge, where the drag
    turn has its vertex, only by more than ``slack_m``), or, after a return drift, where it enters."""
    s = 1.0 if c_m >= 0.0 else -1.0
    y, a = s * roe[1], s * roe[0]
    lo, hi = sorted((s * man.band_m[0], s * man.band_m[1]))
    ok = t >= after_s
    leaving = np.flatnonzero(ok & (((y > hi) & (a < 0.0)) | ((y < lo - slack_m) & (a > 0.0))))
    entering = np.flatnonzero(ok & (y >= lo) & (y <= hi)) if man.kind == "return" else np.array([], dtype=int)
    first = int(np.argmax(ok)) if np.any(ok) else None
    found = []
    if leaving.size:
        half = man.t_b_s - man.t_a_s
        side = TRIGGERS[0] if y[leaving[0]] > hi else TRIGGERS[1]
        found.append((max(int(np.argmin(np.abs(t - (t[leaving[0]] - half)))), first), side))
    if entering.size:
        found.append((int(entering[0]), TRIGGERS[2]))
    return min(found) if found else (None, None)


def fly_formation(nm: NonlinearModel, mission, t3_s, days, *, nodes_per_rev=None, b_carrier_m2_kg=None,
                  c_m=None, memo=None):
    """The truth-model plan (see the module's text) with the third maneuver at ``t3_s`` [s after the
    release] and ``days`` [d] of formation keeping once the formation is in the band: a
    :class:`FormationRun`. ``b_carrier_m2_kg``: the carrier's ballistic drag coefficient from the
    third maneuver on (default its own; the differential-drag alternative raises it), with the
    drag scale ``c_m`` [m/rad] the guidance takes (default Eq. 25 with the nominal dB). ``memo``: a dict
    shared by runs of one plan: the arcs (the release, a body's free flight) one run propagated with the
    same inputs are not propagated again by the next (:func:`safesep.dynamics.freeflight.propagate_states`)."""
    lin = nm.linear
    ops = mission.operations
    step = nm.period_s / (ops.nodes_per_rev if nodes_per_rev is None else int(nodes_per_rev))
    c = lin.drag_m_per_delta_b * lin.delta_b_nom_m2_kg if c_m is None else float(c_m)
    b_c = nm.b_carrier_m2_kg if b_carrier_m2_kg is None else float(b_carrier_m2_kg)
    forces = nm.force_model(_b_deployed(nm))
    t = _nodes(0.0, round_us(t3_s), step, [(nm.t2_s, None)])
    res = _release_arc(nm, t, memo)
    f_c0, f_c = nm.force_model(nm.b_carrier_m2_kg), nm.force_model(b_c)  # the carrier's, before and after
    *first, path = _metrics(t, res[:4], f_c0)
    arcs = [(t, *first)]
    rn_min = [_rn_min(t, res[:4], nm.t2_s, t[-1], f_c0, path)]
    state = tuple(np.asarray(x)[:, :, -1] for x in res[:4])
    t_now, t_in, t_end = round_us(t3_s), None, math.inf
    t_acq = t3_s + ops.acquisition_days * _DAY_S
    t_cap = t3_s + (ops.acquisition_days + days + 1.0) * _DAY_S  # no entry by then: the band is not reached
    maneuvers, before, pending, why = [], [], True, "planned time"
    while t_now < min(t_end, t_cap) - 1e-6:
        burns = []
        if pending:
            w = lin.n_rad_s * (t_acq - t_now)
            label = "third maneuver" if not maneuvers else f"formation keeping {len(maneuvers)}"
            man = _plan(nm, mission, tuple(x[:, 0] for x in state), t_now, c, w, len(maneuvers), label, why)
            maneuvers.append(man)
            before.append(tuple(x[:, 0].copy() for x in state))
            burns = man.burns()
        t_h = min(t_now + _ARC_S, t_end, t_cap)
        tt = _nodes(t_now, t_h, step, burns)
        out = propagate_burns(*state, t_now, burns, tt, forces, b_carrier_m2_kg=np.array([b_c]), memo=memo)
        roe, d3, rn, path = _metrics(tt, out[:4], f_c)
        man = maneuvers[-1]
        if t_in is None:
            lo, hi = sorted(man.band_m)
            k = np.flatnonzero((tt > man.t_b_s) & (roe[1] >= lo) & (roe[1] <= hi))
            if k.size:
                t_in = float(tt[k[0]])
                t_end = t_in + days * _DAY_S
        k_f, why = _next_trigger(tt, roe, man, c, man.t_b_s + nm.period_s, 0.5 * ops.along_track_margin_m)
        pending = k_f is not None and tt[k_f] < min(t_end, t_cap) - nm.period_s
        t_stop = float(tt[k_f]) if pending else min(t_h, t_end, t_cap)
        keep = tt <= t_stop
        arcs.append((tt[keep], roe[:, keep], d3[keep], rn[keep]))
        rn_min.append(_rn_min(tt[keep], tuple(x[..., keep] for x in out[:4]), t_now, t_stop, f_c,
                              tuple(x[..., keep] for x in path)))
        state = tuple(np.asarray(x)[:, :, np.flatnonzero(keep)[-1]] for x in out[:4])
        t_now = float(t_stop)
    return _assemble(arcs, maneuvers, before, nm, t_in, min(t_end, t_cap), c, b_c, min(rn_min))


def _rn_min(t, states, t_from, t_to, forces, path):
    """The R-N distance's minimum [m] over ``t_from``..``t_to`` of one lane's states (3, 1, T) at the
    nodes ``t``, refined between them (:func:`safesep.dynamics.relative.distance_minima`, the one
    minimum; ``forces`` the carrier's, ``path`` the states' curvilinear path from :func:`_metrics`)."""
    states = tuple(np.asarray(x) for x in states)
    return float(distance_minima(np.asarray(t), states, forces, t[0], t_from, t_to, path=path)["rn_min_m"][0])


def _assemble(arcs, maneuvers, before, nm, t_in, t_end, c, b_c, rn_min):
    t = np.concatenate([a[0][1:] if i else a[0] for i, a in enumerate(arcs)])
    roe = np.concatenate([a[1][:, 1:] if i else a[1] for i, a in enumerate(arcs)], axis=1)
    d3 = np.concatenate([a[2][1:] if i else a[2] for i, a in enumerate(arcs)])
    rn = np.concatenate([a[3][1:] if i else a[3] for i, a in enumerate(arcs)])
    return FormationRun(maneuvers, t, roe, d3, rn, nm.t2_s, t_in, t_end, c, rn_min, before, b_c)


def missed_maneuver_limits(run: FormationRun, nm: NonlinearModel, mission, window_s, nodes_per_rev=None):
    """For each maneuver of ``run``: the time [s after its first burn] at which, without it and the
    rest of the plan, the formation first leaves its limits (the module's text), and which limit;
    ``(None, None)`` if it holds over ``window_s`` [s]. One batched propagation of every case."""
    if not run.maneuvers:
        return []
    con, ops = mission.constraints, mission.operations
    step = nm.period_s / (ops.nodes_per_rev if nodes_per_rev is None else int(nodes_per_rev))
    rel = np.append(np.arange(0.0, window_s, step), window_s)
    st = [np.stack([b[j] for b in run.states_before], axis=1) for j in range(4)]
    n = st[0].shape[1]
    b_c = np.array([nm.b_carrier_m2_kg] + [run.b_carrier_m2_kg] * (n - 1))
    r_c, v_c, r_d, v_d, _ = propagate_states(*st, rel, nm.force_model(_b_deployed(nm)), b_carrier_m2_kg=b_c)
    roe = mean_aroe_m(r_d, v_d, r_c, v_c)
    rho = r_d - r_c
    cur = curvilinear_path(nm.force_model(nm.b_carrier_m2_kg), (r_c, v_c, r_d, v_d))[0]
    d3, rn = np.sqrt(np.sum(rho * rho, axis=0)), np.hypot(cur[0], cur[2])
    sign = 1.0 if con.configuration == "leading" else -1.0
    out = []
    for j, man in enumerate(run.maneuvers):
        lam = sign * roe[1, j]
        checks = [("passive safety (R-N distance below the minimum)", rn[j] < con.min_rn_distance_m)]
        if man.index == 0:  # the third maneuver
            checks += [("formation lost (evaporation)", lam > con.evaporation_m),
                       ("formation lost (overtaken)", lam < 0.0)]
        else:
            checks += [("along-track window of Table 2", (lam < con.adlambda_min_m) | (lam > con.adlambda_max_m)),
                       ("camera range", d3[j] > mission.camera.detection_range_m)]
        found = [(float(rel[np.argmax(bad)]), what) for what, bad in checks if np.any(bad)]
        out.append(min(found) if found else (None, None))
    return out


def measured_drag_m_per_rad(run: FormationRun, n_rad_s, period_s):
    """The decay of the mean a da per radian of argument of latitude [m/rad] measured on the truth
    model: the least-squares slope of a da against n t over each arc between maneuvers of the
    plan (from one revolution after a second burn to the next first burn), pooled; None without such an arc."""
    starts = [m.t_b_s for m in run.maneuvers]
    ends = [m.t_a_s for m in run.maneuvers[1:]] + [run.t_end_s]
    xs, ys = [], []
    for t0, t1 in zip(starts, ends):
        k = (run.t_s > t0 + period_s) & (run.t_s < t1 - 1.0)
        if np.count_nonzero(k) > 8:
            tt = run.t_s[k] * n_rad_s
            xs.append(tt - tt.mean())
            ys.append(run.roe_m[0, k] - run.roe_m[0, k].mean())
    if not xs:
        return None
    x, y = np.concatenate(xs), np.concatenate(ys)
    return float(-np.sum(x * y) / np.sum(x * x))
