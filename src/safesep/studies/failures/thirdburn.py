"""The third maneuver (issue 23): the drift-removal burn of the paper's mission, planned on
ground after radar orbit determination of the deployed satellite, and the safety horizon it
gives.

Plan (``[third_maneuver]``, :class:`safesep.mission.failuremodes.ThirdManeuver`): at
``time_after_release_s`` (default E24) the deployed satellite's mean ROE are known with the
orbit-determination errors ``od_sigma_roe_m`` (Gaussian, independent). The carrier makes a
double burn half a revolution apart, Eq. (7) with du = pi (:func:`safesep.physics.impulses.double_impulse_general`,
chi = 0): two equal tangential halves cancel the estimated a da (the drift, Eq. 2; to c pi,
whose mean over the next revolution under the nominal differential drag c of Eq. 25 is zero)
and leave the e vector; with ``target_adlambda_m``, two equal radial halves move a dlambda to
it (default: none, drift removal alone). The drift and drag between the burns, which
Eq. (7) neglects, are predicted by Eqs. (2)-(3) and (24)-(25) (:func:`safesep.physics.roe.propagate_keplerian`,
:func:`safesep.physics.impulses.impulse_roe_change`, :func:`safesep.physics.drag.drag_roe_m`) and corrected by
iteration. The carrier commands the negative of these relative-equivalent
impulses, executed with the mission's f2 and attitude errors (Eq. 23).

Both bodies are propagated numerically before (:func:`safesep.dynamics.propagation.propagate_release`) and
after (:func:`safesep.dynamics.freeflight.propagate_states`) the maneuver. The safety horizon is the
first time the R-N distance along the trajectory falls below ``constraints.min_rn_distance_m``
after burn 2 (:func:`safesep.studies.failures.failuremodes` metrics), with and without the maneuver: from the
distance the trajectory has, not Eq. (26) with a da != 0.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ...physics.drag import drag_roe_m
from ...errors import InputError
from ...physics.execution import executed_impulse
from .failuremodes import case_status, output_times_s, trajectory_metrics
from ...dynamics.freeflight import propagate_states
from ...physics.impulses import double_impulse_general, impulse_roe_change
from ...mission.schema import Mission
from ...mission.files import default_mission
from ...truth.nonlinear import NonlinearModel, ROE_NAMES, mean_aroe_m
from ...dynamics.propagation import argument_of_latitude, propagate_release, rtn_to_inertial
from ...physics.roe import propagate_keplerian

__all__ = ["plan_double_burn", "third_maneuver", "ThirdManeuverResult", "drift_m_per_rev"]


def drift_m_per_rev(ada_m):
    """Along-track drift of a dlambda per revolution [m] for a da [m], Eq. (2): -3 pi a da.

    >>> round(float(drift_m_per_rev(-295.0)), 1)
    2780.3
    """
    aroe = np.zeros((6,) + np.shape(ada_m))
    aroe[0] = ada_m
    return propagate_keplerian(aroe, 0.0, 2.0 * math.pi)[1]


def plan_double_burn(aroe_m, u_rad, n_rad_s, target_adlambda_m=None, drag_scale_m=0.0, ada_target_m=None):
    """Relative-equivalent impulses ``(dv_a, dv_b)``, each ``(3, ...)`` [m/s], at ``u_rad`` and
    ``u_rad + pi`` taking the dimensional mean ROE ``aroe_m`` ``(6, ...)`` to a dlambda =
    ``target_adlambda_m`` (default None: no radial halves, dlambda drifts by Eq. 2 during the
    half revolution) and a da = c pi, whose mean over the next
    revolution under the differential drag ``drag_scale_m`` = c (Eq. 25) is zero, or
    ``ada_target_m`` [m] just after the second burn (the formation keeping of
    :mod:`safesep.operations.formation`); e and i unchanged (Eq. 7, du = pi; the drift and drag
    between the burns, Eqs. 2, 24-25, corrected by iteration).

    >>> x = np.array([-10.0, 7000.0, 300.0, -400.0, 0.0, 400.0])
    >>> a, b = plan_double_burn(x, 1.0, 1.103e-3, target_adlambda_m=7500.0)
    >>> y = propagate_keplerian(x + impulse_roe_change(a, 1.0, 1.103e-3), 1.0, 1.0 + np.pi)
    >>> y = y + impulse_roe_change(b, 1.0 + np.pi, 1.103e-3)
    >>> [round(float(v), 9) + 0.0 for v in y - x]
    [10.0, 500.0, 0.0, 0.0, 0.0, 0.0]
    >>> a, b = plan_double_burn(x, 1.0, 1.103e-3)   # drift removal alone: tangential halves
    >>> [round(float(v), 6) + 0.0 for v in (a[0], a[1], b[1])]
    [0.0, 0.002757, 0.002757]
    """
    x = np.asarray(aroe_m, dtype=float)
    ada_aim = drag_scale_m * math.pi if ada_target_m is None else ada_target_m
    u2 = u_rad + math.pi
    da, dl_star = ada_aim - x[0], np.zeros_like(x[1])
    for _ in range(4):  # each pass corrects the drift and drag between the burns
        dv = double_impulse_general(da, dl_star, 0.0, 0.0, u_rad, u2, n_rad_s)
        dv_a = np.stack([dv[0], dv[1], np.zeros_like(dv[0])])
        dv_b = np.stack([dv[2], dv[3], np.zeros_like(dv[2])])
        y = propagate_keplerian(x + impulse_roe_change(dv_a, u_rad, n_rad_s), u_rad, u2)
        d = drag_roe_m(drag_scale_m, u2, u_rad)
        y[:2] = y[:2] + d.reshape(d.shape + (1,) * (y.ndim - d.ndim))
        y = y + impulse_roe_change(dv_b, u2, n_rad_s)
        da = da + (ada_aim - y[0])
        if target_adlambda_m is not None:  # else no radial halves: dlambda drifts during the maneuver
            dl_star = dl_star + (float(target_adlambda_m) - y[1])
    return dv_a, dv_b


@dataclass
class ThirdManeuverResult:
    """The third maneuver and the safety horizon with and without it (``to_dict`` for JSON);
    ``state_at_burn`` (carrier r, v, deployed r, v, each (3,) ECI, just before the first burn),
    ``dv_nominal`` (the relative-equivalent impulses of perfect knowledge and execution, (3,) each)
    and ``t_formation_s`` (the times [s from the release] whose mean ROE average to
    ``formation_after_m``) let a test replay the maneuver."""

    data: dict
    state_at_burn: tuple = ()
    dv_nominal: tuple = ()
    t_formation_s: np.ndarray | None = None

    def to_dict(self):
        return self.data


def _after(nm, state, t_rel, dv_a, dv_b, b_d):
    """Both bodies from the state at t3 through the carrier burns -dv_a (at t3) and -dv_b
    (half a revolution later): states (3, N, T) at t3 + t_rel."""
    r_c, v_c, r_d, v_d = state
    v_c = v_c + rtn_to_inertial(-dv_a, r_c, v_c)  # an impulse changes only the velocity
    forces = nm.force_model(nm.b_carrier_m2_kg)
    out = propagate_states(r_c, v_c, r_d, v_d, t_rel, forces, b_deployed_m2_kg=b_d,
                           burn_s=np.full(r_c.shape[1], 0.5 * nm.period_s), dv_carrier_rtn_m_s=-dv_b)
    return out


def third_maneuver(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None,
                   model: NonlinearModel | None = None, window_days=None):
    """Plan, execute and judge the third maneuver on the nominal release: a :class:`ThirdManeuverResult`."""
    mission = default_mission() if mission is None else mission
    tm = mission.third_maneuver
    samples = tm.samples if samples is None else int(samples)
    seed = mission.montecarlo.seed if seed is None else int(seed)
    nm = NonlinearModel.from_mission(mission, "j2+drag", p_m_s) if model is None else model
    lin = nm.linear
    window = (mission.failure_modes.window_days if window_days is None else float(window_days)) * 86400.0
    t3 = nm.te24_s if tm.time_after_release_s is None else float(tm.time_after_release_s)
    if not nm.t2_s < t3 < window - 1.5 * nm.period_s:
        raise InputError("third_maneuver.time_after_release_s", t3, "s",
                         f"after burn 2 ({nm.t2_s:.0f} s) and 1.5 revolutions before the window's end ({window:.0f} s)")
    t = output_times_s(window, nm.t2_s, nm.period_s, mission.failure_modes.nodes_per_rev)
    t = np.union1d(t[np.abs(t - t3) > 1e-3], [t3])
    dv1 = np.asarray(lin.dv1_rtn_m_s, dtype=float)[:, None]
    dv2 = np.asarray(lin.commanded_dv2_m_s(nm.p_m_s), dtype=float)[:, None]
    b_d = nm.b_carrier_m2_kg + lin.delta_b_nom_m2_kg if nm.drag else nm.b_carrier_m2_kg
    res = propagate_release(np.asarray(nm.r0_m)[:, None], np.asarray(nm.v0_m_s)[:, None], dv1, np.array([nm.t2_s]),
                            -dv2, t, nm.force_model(b_d))
    without = tuple(np.asarray(x, dtype=float) for x in res[:4])
    i3 = int(np.flatnonzero(t == t3)[0])
    s3 = tuple(x[:, 0, i3] for x in without)
    true_roe = mean_aroe_m(s3[2], s3[3], s3[0], s3[1])
    u3 = float(argument_of_latitude(s3[0], s3[1], "mean"))
    # Orbit determination and execution errors (lane 0: perfect knowledge and execution).
    rng = np.random.default_rng([seed, 23])
    n = samples + 1
    od = rng.standard_normal((6, n)) * np.asarray(tm.od_sigma_roe_m)[:, None]
    od[:, 0] = 0.0
    est = true_roe[:, None] + od
    c = lin.drag_m_per_delta_b * lin.delta_b_nom_m2_kg if nm.drag else 0.0  # Eq. (25)
    plan_a, plan_b = plan_double_burn(est, u3, nm.linear.n_rad_s, tm.target_adlambda_m, c)
    f = 1.0 + lin.sigma_f2 * rng.standard_normal((2, n))
    eps = lin.sigma_att_rad * rng.standard_normal((2, 3, n))
    f[:, 0], eps[:, :, 0] = 1.0, 0.0
    dv_a = np.stack(executed_impulse(f[0], *eps[0], *plan_a))
    dv_b = np.stack(executed_impulse(f[1], *eps[1], *plan_b))
    t_rel = t[i3:] - t3
    state = tuple(np.repeat(x[:, None], n, 1) for x in s3)
    after = _after(nm, state, t_rel, dv_a, dv_b, np.full(n, b_d))[:4]
    with_m = tuple(np.concatenate([np.repeat(w[:, :, :i3], n, 1), a], axis=2) for w, a in zip(without, after))
    data, rev = _summarise(mission, nm, t, t3, i3, without, with_m, true_roe, est, dv_a, dv_b, plan_a, plan_b,
                           window, samples, seed)
    return ThirdManeuverResult(data, s3, (dv_a[:, 0], dv_b[:, 0]), t[rev])


def _summarise(mission, nm, t, t3, i3, without, with_m, true_roe, est, dv_a, dv_b, plan_a, plan_b, window,
               samples, seed):
    con = mission.constraints
    args = (nm.t2_s, window, nm.period_s, con.min_rn_distance_m, con.evaporation_m, nm.linear.want,
            nm.force_model(nm.b_carrier_m2_kg))
    lane_without = trajectory_metrics(t, without, *args)[0]
    lanes_with = trajectory_metrics(t, with_m, *args, unsafe_only_from=1)  # of the dispersed: their first_below
    # The formation after the maneuver: mean ROE over the revolution after the second burn.
    tb = t3 + 0.5 * nm.period_s
    rev = np.flatnonzero((t > tb + 60.0) & (t <= tb + nm.period_s))
    r_c, v_c, r_d, v_d = with_m
    roe_rev = mean_aroe_m(r_d[..., rev], v_d[..., rev], r_c[..., rev], v_c[..., rev]).mean(axis=2)
    drift = drift_m_per_rev(roe_rev[0])
    total = np.linalg.norm(dv_a, axis=0) + np.linalg.norm(dv_b, axis=0)

    def horizon(lane):
        return {"first_below_limit_s": lane["first_below_limit_s"], "formation_lost": lane["formation_lost"],
                "t_formation_lost_s": lane["t_formation_lost_s"], "min_distance_3d_m": lane["min_distance_3d_m"],
                "min_rn_distance_m": lane["min_rn_distance_m"], "status": case_status(lane, con.min_rn_distance_m)}

    disp = slice(1, None)
    return {
        "time_after_release_s": t3, "burn_b_after_s": 0.5 * nm.period_s, "window_s": window,
        "target_adlambda_m": mission.third_maneuver.target_adlambda_m,
        "od_sigma_roe_m": list(mission.third_maneuver.od_sigma_roe_m), "samples": samples, "seed": seed,
        "true_mean_roe_m": dict(zip(ROE_NAMES, map(float, true_roe))),
        "dv_relative_rtn_m_s": {"a": [float(x) for x in plan_a[:, 0]], "b": [float(x) for x in plan_b[:, 0]]},
        "dv_carrier_rtn_m_s": {"a": [float(-x) for x in plan_a[:, 0]], "b": [float(-x) for x in plan_b[:, 0]]},
        "dv_total_m_s": float(total[0]),
        "dv_total_m_s_dispersion": {"mean": float(np.mean(total[disp])), "std": float(np.std(total[disp])),
                                    "max": float(np.max(total[disp]))} if samples else None,
        "formation_after_m": dict(zip(ROE_NAMES, map(float, roe_rev[:, 0]))),
        "formation_after_std_m": dict(zip(ROE_NAMES, map(float, np.std(roe_rev[:, disp], axis=1)))) if samples else None,
        "drift_after_m_rev": float(drift[0]),
        "drift_after_m_rev_abs_p95": float(np.percentile(np.abs(drift[disp]), 95)) if samples else None,
        "drift_before_m_rev": float(drift_m_per_rev(true_roe[0])),
        "drift_limit_m_rev": mission.third_maneuver.drift_limit_m_rev,
        "without": horizon(lane_without), "with": horizon(lanes_with[0]),
        "with_dispersed_first_below_limit_s_min": (
            min((x["first_below_limit_s"] for x in lanes_with[1:] if x["first_below_limit_s"] is not None),
                default=None) if samples else None),
        "series": {"t_day": (t / 86400.0).tolist()[::4], "rn_without_m": lane_without["rn"].tolist()[::4],
                   "rn_with_m": lanes_with[0]["rn"].tolist()[::4]},
    }, rev
