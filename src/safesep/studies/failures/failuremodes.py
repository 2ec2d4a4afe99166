"""Failure modes of the release (issue 23): what happens when the plan does not go as planned.

Each case of a mode of the mission's ``[failure_modes]`` (:mod:`safesep.mission.failuremodes`)
changes the release of :class:`safesep.truth.nonlinear.NonlinearModel` (the commanded impulses of
the design, Eq. 23 for their execution, burn 2 at the carrier's mean u2): burn 2 missed, late
or early, reversed or with swapped axes, partial; the deployer weak, stuck then late (the
carrier still burns at its planned time), or tipped off; the carrier's drag area changed
after the release (dB = B_deployed - B_carrier shrinks or changes sign); and the nominal plan
with the drift left as it is (no third maneuver). Both bodies are propagated numerically
(:func:`safesep.dynamics.propagation.propagate_release`: J2, drag on each body) over the window, for
the undispersed release and for ``samples`` releases dispersed as the Monte Carlo's
(:func:`safesep.engine.rng.draw_dispersions`, the same draws for every case).

Per case, on the relative trajectory of the two propagated bodies
(:mod:`safesep.dynamics.relative`: inertial for the 3-D distance, curvilinear RTN with exact rates
for the R-N distance), by the one definition of events along a trajectory
(:mod:`safesep.physics.pathevents`):

- the minimum 3-D distance from half a revolution after the release (before it the bodies
  are leaving each other; :mod:`safesep.studies.failures.recontact` treats the release itself) and the
  minimum R-N distance from the planned burn 2 on, with their times
  (:func:`safesep.physics.pathevents.trajectory_minimum`: the roots of the distance's derivative);
- the first time the R-N distance falls below ``constraints.min_rn_distance_m`` after the
  planned burn 2 (:func:`safesep.physics.pathcrossings.first_below`, a root on the trajectory; None
  if never) and the along-track distance then: the end of passive safety;
- formation lost: the mean along-track separation (:func:`safesep.truth.nonlinear.mean_aroe_m`)
  beyond ``constraints.evaporation_m`` (evaporation) or on the wrong side of the carrier
  (overtaken), after the planned burn 2;
- status: ``unsafe`` (the 3-D distance below the limit, or passive safety lost before the
  formation is lost), else ``formation-lost``, else ``safe``. No case has the third maneuver
  (:mod:`safesep.studies.failures.thirdburn`): each failure is judged with the drift left as it is, and
  ``passively_safe_until_e24`` says whether passive safety holds until the third maneuver's
  planned time;
- over the dispersed samples: the probability of recontact (minimum 3-D distance below the
  combined hard-body radius, :func:`safesep.studies.risk.rare.hard_body_radii_m`) and of passive safety
  lost, with Wilson 95 % intervals (:class:`safesep.engine.stats.Probability`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math

import numpy as np

from ...errors import InputError
from ...physics.execution import executed_impulse
from ...mission.schema import Mission
from ...mission.files import default_mission
from ...truth.nonlinear import NonlinearModel, mean_aroe_m
from ...physics.pathcrossings import first_below
from ...dynamics.propagation import propagate_release
from ...dynamics.relative import curvilinear_path, distance_minima, finite_samples
from ..risk.rare import hard_body_radii_m
from ...engine.rng import draw_dispersions
from ...engine.stats import Probability

__all__ = ["ModeCase", "CaseResult", "mode_cases", "propagate_case", "run_failure_modes", "FailureModesResult",
           "output_times_s", "reason_text", "trajectory_metrics", "case_status", "STATUSES"]

#: Verdicts of a case ("failed": the propagation of the undispersed release failed, NaN states).
STATUSES = ("safe", "unsafe", "formation-lost", "failed")

#: Mean ROE are evaluated every this many output nodes (formation lost).
ROE_EVERY = 8

_SWAPS = {"swap_rt": (1, 0, 2), "swap_tn": (0, 2, 1), "swap_rn": (2, 1, 0)}


@dataclass(frozen=True)
class ModeCase:
    """One case of a failure mode: how it changes the planned release.

    ``dv1_matrices``: the commanded deployer impulse is ``M @ dv1`` for each M (several: the
    case's result is the worst of them, e.g. the azimuths of a tip-off); ``dv2_matrix``: the
    commanded relative-equivalent burn 2 is ``M @ dv2``; ``t2_offset_s``: burn 2 later (> 0);
    ``release_delay_s``: the release later than planned, burn 2 at its planned time;
    ``carrier_area_factor``: the carrier's B scaled from the release on."""

    mode: str
    label: str
    parameters: dict
    probability: float | None = None
    dv1_matrices: tuple = (np.eye(3),)
    dv2_matrix: np.ndarray = field(default_factory=lambda: np.eye(3))
    t2_offset_s: float = 0.0
    release_delay_s: float = 0.0
    carrier_area_factor: float = 1.0


def _tipoff_matrices(dv1, angle_rad):
    """Rotations of ``dv1`` (3,) by ``angle_rad`` towards four azimuths about it (the first
    towards R, then by quarter turns)."""
    u = dv1 / np.linalg.norm(dv1)
    e1 = np.array([1.0, 0.0, 0.0]) - u[0] * u
    e1 = e1 / np.linalg.norm(e1) if np.linalg.norm(e1) > 1e-9 else np.array([0.0, 1.0, 0.0])
    e2 = np.cross(u, e1)
    out = []
    for az in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
        w = math.cos(angle_rad) * u + math.sin(angle_rad) * (math.cos(az) * e1 + math.sin(az) * e2)
        # The rotation taking u to w (Rodrigues), applied to the whole commanded vector.
        k = np.cross(u, w)
        s, c = np.linalg.norm(k), float(u @ w)
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        out.append(np.eye(3) + kx + kx @ kx * ((1.0 - c) / (s * s) if s > 0 else 0.0))
    return tuple(out)


def mode_cases(mission: Mission, nm: NonlinearModel):
    """The cases of the mission's enabled failure modes, in :data:`safesep.mission.failuremodes.MODE_NAMES` order."""
    fm = mission.failure_modes
    period = nm.period_s
    dv1 = np.asarray(nm.linear.dv1_rtn_m_s, dtype=float)
    cases = []

    def add(mode, label, params, **kw):
        cases.append(ModeCase(mode, label, params, getattr(fm, mode).probability, **kw))

    if fm.nominal_no_third_maneuver.enabled:
        add("nominal_no_third_maneuver", "nominal plan, no third maneuver", {})
    if fm.burn2_missed.enabled:
        add("burn2_missed", "burn 2 missed", {"f2": 0.0}, dv2_matrix=np.zeros((3, 3)))
    if fm.burn2_timing.enabled:
        for x in fm.burn2_timing.offsets_orbits:
            add("burn2_timing", f"burn 2 {'late' if x > 0 else 'early'} by {abs(x):g} orbit",
                {"offset_orbits": x, "offset_s": x * period}, t2_offset_s=x * period)
    if fm.burn2_direction.enabled:
        for c in fm.burn2_direction.cases:
            m = -np.eye(3) if c == "reversed" else np.eye(3)[list(_SWAPS[c])]
            add("burn2_direction", f"burn 2 {c.replace('_', ' ')}", {"direction": c}, dv2_matrix=m)
    if fm.burn2_partial.enabled:
        for f in fm.burn2_partial.f2:
            add("burn2_partial", f"burn 2 partial, f2 = {f:g}", {"f2": f}, dv2_matrix=f * np.eye(3))
    if fm.deployer_weak.enabled:
        for f in fm.deployer_weak.f1:
            add("deployer_weak", f"deployer weak, f1 = {f:g}", {"f1": f}, dv1_matrices=(f * np.eye(3),))
    if fm.deployer_late.enabled:
        f = fm.deployer_late.f1
        for x in fm.deployer_late.delays_orbits:
            add("deployer_late", f"deployer late by {x:g} orbit, f1 = {f:g}",
                {"delay_orbits": x, "delay_s": x * period, "f1": f}, dv1_matrices=(f * np.eye(3),),
                release_delay_s=x * period)
    if fm.deployer_tipoff.enabled:
        for a in fm.deployer_tipoff.angles_deg:
            add("deployer_tipoff", f"deployer tip-off {a:g} deg (worst of 4)", {"angle_deg": a},
                dv1_matrices=_tipoff_matrices(dv1, math.radians(a)))
    if fm.carrier_drag_area.enabled:
        b_c, db = nm.b_carrier_m2_kg, nm.linear.delta_b_nom_m2_kg
        for k in fm.carrier_drag_area.area_factors:
            add("carrier_drag_area", f"carrier drag area x {k:g}",
                {"area_factor": k, "delta_b_m2_kg": b_c + db - k * b_c}, carrier_area_factor=k)
    return cases


def output_times_s(window_s, t2_s, period_s, nodes_per_rev):
    """Output nodes [s]: uniform, at most a revolution / ``nodes_per_rev`` apart, from 0 to
    ``window_s``, with burn 2 (``t2_s``) and a node 1 ms before it (no interval holds the burn).

    >>> t = output_times_s(1000.0, 333.0, 640.0, 64)
    >>> bool(333.0 in t and 332.999 in t and t[-1] == 1000.0 and np.all(np.diff(t) > 0))
    True
    """
    n = max(2, int(math.ceil(window_s / (period_s / nodes_per_rev))) + 1)
    t = np.linspace(0.0, window_s, n)
    if 0.0 < t2_s < window_s:
        t = np.union1d(t[np.abs(t - t2_s) > 1e-3], [t2_s - 1e-3, t2_s])
    return t


def reason_text(lane, limit_m, status):
    """The physical reason of a verdict, one sentence (times in hours from the release)."""
    h = 1.0 / 3600.0
    if status == "failed":
        return "the numerical propagation failed (NaN states)"
    if status == "unsafe" and not lane["min_distance_3d_m"] >= limit_m:
        return (f"the bodies come within {lane['min_distance_3d_m']:.0f} m in 3-D at "
                f"{lane['t_min_distance_3d_s'] * h:.1f} h")
    if status == "unsafe":
        return (f"the R-N distance falls below {limit_m:g} m at {lane['first_below_limit_s'] * h:.1f} h with "
                f"{lane['along_track_at_below_m']:.0f} m along-track: only the along-track drift keeps them apart")
    if status == "formation-lost":
        return f"{lane['formation_lost']} at {lane['t_formation_lost_s'] * h:.1f} h (mean along-track separation)"
    return "R-N separation kept and the formation held over the window"


@dataclass
class CaseResult:
    """Per-case numbers (the undispersed release; ``dispersed`` over the samples)."""

    case: ModeCase
    min_distance_3d_m: float
    t_min_distance_3d_s: float
    min_rn_distance_m: float
    t_min_rn_distance_s: float
    first_below_limit_s: float | None
    formation_lost: str | None
    t_formation_lost_s: float | None
    status: str
    dispersed: dict
    series: dict  # time [day], 3-D and R-N distance of the undispersed release [m] (for the figure)
    reason: str = ""
    along_track_at_below_m: float | None = None
    #: The carrier's ECI state at the case's (possibly late) release, ``(r (3,) [m], v (3,) [m/s])``: the start
    #: of its propagations, kept for the recovery's (:func:`safesep.studies.failures.recovery.recovery`).
    carrier_at_release: tuple | None = None


def _lanes(nm: NonlinearModel, case: ModeCase, draws, p_m_s):
    """Executed impulses ``(3, L)`` of the undispersed release (one lane per dv1 matrix), then
    of the dispersed ones (with the worst matrix chosen later: all matrices, sample-major)."""
    lin = nm.linear
    dv1c = [m @ np.asarray(lin.dv1_rtn_m_s) for m in case.dv1_matrices]
    dv2c = case.dv2_matrix @ np.asarray(lin.commanded_dv2_m_s(abs(float(p_m_s))))
    zero = np.zeros(1)
    nominal1 = np.stack([np.array(executed_impulse(1.0, zero, zero, zero, *v)).reshape(3) for v in dv1c], axis=1)
    nominal2 = np.repeat(dv2c[:, None], len(dv1c), axis=1)
    db = np.full(len(dv1c), lin.delta_b_nom_m2_kg)
    if draws is None:
        return nominal1, nominal2, db
    v1 = np.concatenate([np.stack(executed_impulse(draws.f1, *draws.eps1_rad, *v)) for v in dv1c], axis=1)
    v2 = np.tile(np.stack(executed_impulse(draws.f2, *draws.eps2_rad, *dv2c)), len(dv1c))
    return (np.concatenate([nominal1, v1], axis=1), np.concatenate([nominal2, v2], axis=1),
            np.concatenate([db, np.tile(draws.delta_b_m2_kg, len(dv1c))]))


def _carrier_at_release(nm: NonlinearModel, delay_s):
    """The carrier's ECI state ``(3,)`` at the (possibly late) release."""
    r0, v0 = np.asarray(nm.r0_m), np.asarray(nm.v0_m_s)
    if delay_s <= 0.0:
        return r0, v0
    res = propagate_release(r0[:, None], v0[:, None], np.zeros((3, 1)), np.array([2 * delay_s]), np.zeros((3, 1)),
                            np.array([0.0, delay_s]), nm.force_model(nm.b_carrier_m2_kg))
    return np.asarray(res[0])[:, 0, -1], np.asarray(res[1])[:, 0, -1]


def trajectory_metrics(t, states, t_rn_from, window_s, period_s, limit_m, evaporation_m, want, forces):
    """Per-lane minima with their times, first time below the limit and formation lost of both
    bodies' ECI states ``(r_c, v_c, r_d, v_d)`` ``(3, L, T)`` at nodes ``t`` (see the module
    docstring); ``forces`` the carrier's (its acceleration for the curvilinear rates)."""
    r_c, v_c, r_d, v_d = states
    finite = finite_samples(states)
    path = curvilinear_path(forces, states, finite)
    m = distance_minima(t, states, forces, 0.5 * period_s, t_rn_from, window_s, path=path)
    t_below, p_below = first_below(t, *path, t_rn_from, window_s, limit_m, "rn")
    rho = r_d - r_c
    d3 = np.sqrt(np.sum(rho * rho, axis=0))
    rn = np.hypot(path[0][0], path[0][2])
    sub = slice(None, None, ROE_EVERY)
    dl = mean_aroe_m(r_d[..., sub], v_d[..., sub], r_c[..., sub], v_c[..., sub])[1]
    ts = t[sub]
    lanes = []
    for j in range(r_c.shape[1]):
        after = ts >= t_rn_from
        evap = np.flatnonzero(after & (np.abs(dl[j]) > evaporation_m))
        over = np.flatnonzero(after & (want * dl[j] < 0.0))
        found = [(float(ts[ix[0]]), why) for ix, why in ((evap, "evaporation"), (over, "overtaken")) if ix.size]
        lost = min(found, default=(None, None))
        below = float(t_below[j]) if np.isfinite(t_below[j]) else None
        lanes.append({"min_distance_3d_m": float(m["d3_min_m"][j]), "t_min_distance_3d_s": float(m["d3_min_t_s"][j]),
                      "min_rn_distance_m": float(m["rn_min_m"][j]), "t_min_rn_distance_s": float(m["rn_min_t_s"][j]),
                      "first_below_limit_s": below,
                      "along_track_at_below_m": float(p_below[1, j]) if below is not None else None,
                      "formation_lost": lost[1], "t_formation_lost_s": lost[0], "d3": d3[j], "rn": rn[j],
                      "finite": bool(finite[j])})
    return lanes


def case_status(lane, limit_m):
    """unsafe: the 3-D distance below the limit, or passive safety lost before the formation
    is (a pass of the R-N origin 50 km along-track after evaporation threatens nothing);
    formation-lost; else safe."""
    below, lost = lane["first_below_limit_s"], lane["t_formation_lost_s"]
    if not lane["finite"]:
        return "failed"
    if not lane["min_distance_3d_m"] >= limit_m or (below is not None and (lost is None or below < lost)):
        return "unsafe"
    return "formation-lost" if lane["formation_lost"] else "safe"


def propagate_case(mission: Mission, nm: NonlinearModel, case: ModeCase, samples=0, seed=None, p_m_s=None):
    """Propagate one case (undispersed, and ``samples`` dispersed releases): a :class:`CaseResult`."""
    fm, con = mission.failure_modes, mission.constraints
    seed = mission.montecarlo.seed if seed is None else int(seed)
    p = nm.p_m_s if p_m_s is None else float(p_m_s)
    window = fm.window_days * 86400.0
    t2_plan = nm.t2_s - case.release_delay_s
    t2 = t2_plan + case.t2_offset_s
    t = output_times_s(window, t2, nm.period_s, fm.nodes_per_rev)
    draws = draw_dispersions(nm.linear, seed, 0, samples) if samples else None
    dv1, dv2, db = _lanes(nm, case, draws, p)
    n_var = len(case.dv1_matrices)
    r0, v0 = _carrier_at_release(nm, case.release_delay_s)
    lanes = dv1.shape[1]
    b_c = case.carrier_area_factor * nm.b_carrier_m2_kg
    forces = nm.force_model(nm.b_carrier_m2_kg)
    b_d = np.maximum(db + nm.b_carrier_m2_kg, 0.0) if nm.drag else np.full(lanes, b_c)
    res = propagate_release(np.repeat(r0[:, None], lanes, 1), np.repeat(v0[:, None], lanes, 1), dv1,
                            np.full(lanes, t2 if 0.0 < t2 < window else window + 1e6), -dv2, t, forces,
                            b_carrier_m2_kg=np.full(lanes, b_c), b_deployed_m2_kg=b_d)
    states = tuple(np.asarray(x, dtype=float) for x in res[:4])
    per = trajectory_metrics(t, states, t2_plan, window, nm.period_s, con.min_rn_distance_m, con.evaporation_m,
                             nm.linear.want, replace(forces, b_carrier_m2_kg=b_c))
    # The worst variant (e.g. tip-off azimuth): the most severe verdict, then the earliest end of
    # passive safety, then the smallest 3-D distance.
    severity = {"failed": 0, "unsafe": 0, "formation-lost": 1, "safe": 2}
    worst = min(range(n_var), key=lambda j: (severity[case_status(per[j], con.min_rn_distance_m)],
                                             per[j]["first_below_limit_s"] or math.inf, per[j]["min_distance_3d_m"]))
    nom = per[worst]
    dispersed = {"samples": int(samples)}
    if samples:
        radius = hard_body_radii_m(mission)[2]
        d3 = np.array([x["min_distance_3d_m"] for x in per[n_var:]]).reshape(n_var, samples)
        unsafe = np.array([case_status(x, con.min_rn_distance_m) == "unsafe"
                           for x in per[n_var:]]).reshape(n_var, samples)
        d3, unsafe = d3[worst], unsafe[worst]
        hits = int(np.count_nonzero(~(d3 >= radius)))
        dispersed.update({"hard_body_radius_m": radius,
                          "recontact": Probability.from_counts(hits, samples).to_dict(),
                          "passive_safety_lost":
                              Probability.from_counts(int(np.count_nonzero(unsafe)), samples).to_dict(),
                          "min_distance_3d_m_smallest": float(np.nanmin(d3)),
                          "min_distance_3d_m_median": float(np.nanmedian(d3)), "seed": seed})
    step = max(1, fm.nodes_per_rev // 16)
    series = {"t_day": t[::step] / 86400.0, "d3_m": nom["d3"][::step], "rn_m": nom["rn"][::step]}
    params = dict(case.parameters)
    if n_var > 1:
        params["worst_azimuth_deg"] = 90.0 * worst
    case = replace(case, parameters=params)
    return CaseResult(case, nom["min_distance_3d_m"], nom["t_min_distance_3d_s"], nom["min_rn_distance_m"],
                      nom["t_min_rn_distance_s"], nom["first_below_limit_s"], nom["formation_lost"],
                      nom["t_formation_lost_s"], case_status(nom, con.min_rn_distance_m), dispersed, series,
                      reason_text(nom, con.min_rn_distance_m, case_status(nom, con.min_rn_distance_m)),
                      nom["along_track_at_below_m"], (r0, v0))


@dataclass
class FailureModesResult:
    """All cases of a mission's failure modes."""

    mission_name: str
    window_days: float
    limit_m: float
    p_m_s: float
    t2_s: float
    period_s: float
    cases: list


def run_failure_modes(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None,
                      model: NonlinearModel | None = None):
    """Every enabled case of the mission's failure modes (``samples`` dispersed releases each;
    default ``failure_modes.samples``): a :class:`FailureModesResult`."""
    mission = default_mission() if mission is None else mission
    fm = mission.failure_modes
    samples = fm.samples if samples is None else int(samples)
    if not 0 <= samples <= 100_000:
        raise InputError("--samples", samples, "-", "a whole number in [0, 100000]")
    nm = NonlinearModel.from_mission(mission, "j2+drag", p_m_s) if model is None else model
    cases = [propagate_case(mission, nm, c, samples, seed, nm.p_m_s) for c in mode_cases(mission, nm)]
    return FailureModesResult(mission.name, fm.window_days, mission.constraints.min_rn_distance_m, nm.p_m_s,
                              nm.t2_s, nm.period_s, cases)
