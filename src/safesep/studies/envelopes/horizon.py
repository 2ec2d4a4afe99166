"""The safety horizon: how long the released formation stays passively safe, and visible, after
the second maneuver without a correction.

Under J2 the relative e vector rotates (about -3.5 deg/day at 515 km, 97.4 deg) while the i
vector barely moves, so the (anti-)parallel e/i alignment that Eq. (26) rewards is lost with
time. From the ROE at E2 (just after burn 2) the ROE are propagated by the J2 STM with
differential drag (:mod:`safesep.dynamics.stm`): the mission's fast dynamics
(:class:`safesep.dynamics.fastdynamics.FastDynamics`, its drag term) with the J2 term on whatever its
``fast_model`` (the horizon is the time J2 takes to undo the e/i alignment; without J2 the R-N
distance of Eq. 26 would never change), and

- the **safety horizon** is the first time after burn 2 at which the minimum R-N distance of
  Eq. (26) falls below ``constraints.min_rn_distance_m``;
- the **camera horizon** is the first time at which the formation leaves the camera window of
  Table 1: a dlambda (with the configuration's sign) outside [adlambda_min, adlambda_max], or
  a de, a di outside the half fields of view at the current |a dlambda| (Eq. 12). It is set
  by the along-track drift rate.

Both are found on a time grid and refined by bisection; a horizon beyond ``t_max_s`` is
``inf`` (never within the window searched), a non-finite sample NaN with a status code.

>>> from safesep.mission.files import default_mission
>>> h = safety_horizon(default_mission(), samples=400, seed=1)
>>> h.nominal_safety_s / 86400 > 1.0     # the nominal release stays safe for days
True
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ...physics.execution import executed_impulse, reduced_tangential_m_s
from ... import status
from ...constants import DEG_RAD, SECONDS_PER_DAY
from ...mission.design import Design, design_separation
from ...errors import InputError
from ...mission.schema import Mission
from ...mission.files import default_mission
from ...physics.safety import camera_fov_limits_m, min_rn_distance
from ...dynamics.fastdynamics import FastDynamics, fast_dynamics
from ...dynamics.releasearc import ReleaseArc, mission_arc
from ...engine.model import Model
from ...engine.rng import draw_dispersions

__all__ = ["HORIZON_DAYS", "GRID_STEP_S", "DESIGN_SAMPLES", "HorizonResult", "j2_arc", "first_time_below", "oscillation_margin_m",
           "rn_distance_history", "camera_margin_m", "safety_horizon"]

#: Window searched and plotted after burn 2 [days].
HORIZON_DAYS = 30.0
#: Time step of the search grid [s] (also the plotted one); each first crossing is refined by
#: bisection. Both functions searched change slowly on it: the e vector turns by 0.4 deg in
#: 3 h, and a dlambda is quadratic in time.
GRID_STEP_S = 3 * 3600.0
#: Monte Carlo samples of the horizon in ``safesep design`` (p01 from the 40th smallest).
DESIGN_SAMPLES = 4000
#: Bisection steps of a crossing time (GRID_STEP_S / 2**30: well below a millisecond).
BISECTION_STEPS = 30
#: Sub-steps per grid interval where a function near its threshold is scanned finely.
FINE_SUB_STEPS = 16
#: Most neighbourhoods of near-threshold grid points scanned per sample (the earliest ones;
#: past them the grid's answer stands): bounds the cost when a strong oscillation keeps a
#: sample near its threshold for long.
MAX_NEAR_WINDOWS = 8


def j2_arc(mission: Mission, design: Design | None = None, fast: FastDynamics | None = None) -> ReleaseArc:
    """The release arc of ``mission`` under the J2 STM: the fast dynamics ``fast`` (default the
    mission's, :func:`safesep.dynamics.fastdynamics.fast_dynamics`, with its drag term) with the J2 term
    on (:meth:`safesep.dynamics.fastdynamics.FastDynamics.with_j2`), E24 at ``montecarlo.e24_hours``."""
    return mission_arc(mission, design, (fast_dynamics(mission) if fast is None else fast).with_j2())


def rn_distance_history(arc: ReleaseArc, aroe_e2_m, tau_s, delta_b_m2_kg=0.0):
    """Minimum R-N distance of Eq. (26) [m], shape ``(..., T)``, at ``tau_s`` (``(T,)``, s after
    burn 2) from the dimensional ROE at E2 ``(6, ...)`` propagated by ``arc``'s dynamics."""
    return min_rn_distance(arc.propagate_after_e2(aroe_e2_m, tau_s, delta_b_m2_kg))


def camera_margin_m(aroe_m, mission: Mission):
    """Smallest margin [m] of the camera window of Table 1 (negative: outside), ``(...)``:
    want * a dlambda - adlambda_min, adlambda_max - want * a dlambda, and Eq. (12) at the
    current along-track distance, tan(FOV_R) |a dl| - a de and tan(FOV_N) |a dl| - a di."""
    con = mission.constraints
    want = 1.0 if con.configuration == "leading" else -1.0
    _, dl, dex, dey, dix, diy = np.asarray(aroe_m, dtype=float)
    sep = want * dl
    ade_max, adi_max = camera_fov_limits_m(dl, con.camera_half_fov_r_deg * DEG_RAD, con.camera_half_fov_n_deg * DEG_RAD)
    fov_r = ade_max - np.hypot(dex, dey)
    fov_n = adi_max - np.hypot(dix, diy)
    return np.minimum(np.minimum(sep - con.adlambda_min_m, con.adlambda_max_m - sep), np.minimum(fov_r, fov_n))


def _bisect(fun, lo, hi, threshold):
    """Bisection of the crossing below ``threshold`` in [lo, hi] (``fun(lo)`` not below,
    ``fun(hi)`` below), per sample; returns hi."""
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        v = np.asarray(fun(mid[..., None]), dtype=float)[..., 0]
        if v.shape != mid.shape:
            raise ValueError(f"fun of per-sample times {mid.shape + (1,)} gave {v.shape + (1,)}")
        is_below = np.isfinite(v) & (v < threshold)
        hi = np.where(is_below, mid, hi)
        lo = np.where(is_below, lo, mid)
    return hi


def oscillation_margin_m(arc: ReleaseArc, delta_b_m2_kg):
    """Bound [m] on how far the R-N distance and the camera margins can move within one
    revolution beyond their secular trend: the orbital-period drag term of the e vector
    (:func:`safesep.dynamics.stm.drag_e_vector_m`) has diameter 2 |k|, k = 2 a_T / (n u'), and these
    distances move by at most about as much as the e vector does (twice that, for safety)."""
    a_t = arc.drag_accel_t_per_db * np.asarray(delta_b_m2_kg, dtype=float)
    return 4.0 * np.abs(2.0 * a_t / (arc.n_rad_s * arc.u_rate_rad_s))


def sub_steps_for(arc: ReleaseArc, step_s):
    """Sub-steps of a grid interval of ``step_s`` [s] that sample a revolution 32 times."""
    return max(FINE_SUB_STEPS, int(math.ceil(32.0 * step_s * arc.u_rate_rad_s / (2.0 * math.pi))))


def first_time_below(fun, t_grid_s, threshold, margin=0.0, sub_steps=FINE_SUB_STEPS):
    """First time [s] in ``t_grid_s`` (ascending, starting at 0) at which ``fun(t)`` falls
    below ``threshold``, refined by bisection between grid points: ``0`` if already below at
    the start, ``inf`` if never on the grid, NaN (status NON_FINITE) where ``fun`` is not finite
    at the start. ``fun`` maps times of shape ``(T,)`` to values ``(..., T)``, and per-sample
    times of shape ``(..., K)`` to ``(..., K)``. Returns ``(time_s, status)``.

    ``margin`` (>= 0, the unit of ``fun``, scalar or per sample) bounds how far ``fun`` can
    dip between two grid points below what they show (an oscillation faster than the grid,
    such as the orbital-period drag term of the e vector): the intervals next to each grid
    point within ``margin`` of the threshold are then scanned on ``sub_steps`` sub-steps, in
    time order (the first :data:`MAX_NEAR_WINDOWS` of them), so a dip that the grid steps
    over is found; the result then no longer depends on the grid.

    >>> import numpy as np
    >>> t, st = first_time_below(lambda t: np.array([[10.0], [30.0]]) - t, np.linspace(0, 20, 5), 2.5)
    >>> t.round(6).tolist(), st.tolist()
    ([7.5, inf], [0, 0])
    """
    t = np.asarray(t_grid_s, dtype=float)
    vals = np.asarray(fun(t), dtype=float)
    finite0 = np.isfinite(vals[..., 0])
    finite = np.isfinite(vals)
    below = finite & (vals < threshold)
    any_below = below.any(axis=-1)
    j = np.argmax(below, axis=-1)
    out = np.where(any_below, t[j], np.inf)
    refine = any_below & (j > 0)
    lo, hi = t[np.maximum(j - 1, 0)], t[j]
    margin = np.broadcast_to(np.asarray(margin, dtype=float), vals.shape[:-1])
    if np.any(margin > 0.0):
        # Grid points near the threshold, up to the first one below: scan their neighbourhood.
        n_t = t.size
        idx = np.arange(n_t)
        near = finite & (vals < threshold + margin[..., None]) & (idx <= np.where(any_below, j, n_t - 1)[..., None])
        nxt = np.where(near, idx, n_t)  # next near point at or after each index
        nxt = np.minimum.accumulate(nxt[..., ::-1], axis=-1)[..., ::-1]
        pos = nxt[..., 0]
        frac = np.arange(1, 2 * sub_steps + 1) / (2.0 * sub_steps)
        found = np.zeros(vals.shape[:-1], dtype=bool)
        for _ in range(MAX_NEAR_WINDOWS):
            active = ~found & (pos < n_t)
            if not np.any(active):
                break
            k = np.minimum(pos, n_t - 1)
            w_lo, w_hi = t[np.maximum(k - 1, 0)], t[np.minimum(k + 1, n_t - 1)]
            fine = w_lo[..., None] + (w_hi - w_lo)[..., None] * frac
            v = np.asarray(fun(fine), dtype=float)
            b = np.isfinite(v) & (v < threshold) & active[..., None]
            hit = b.any(axis=-1)
            f = np.argmax(b, axis=-1)
            f_lo = np.where(f > 0, np.take_along_axis(fine, np.maximum(f - 1, 0)[..., None], -1)[..., 0], w_lo)
            f_hi = np.take_along_axis(fine, f[..., None], -1)[..., 0]
            take = hit & ~found
            lo, hi = np.where(take, f_lo, lo), np.where(take, f_hi, hi)
            out = np.where(take, f_hi, out)
            refine |= take
            found |= hit
            after = np.minimum(k + 2, n_t - 1)
            pos = np.where(found | (k + 2 >= n_t), n_t,
                           np.take_along_axis(nxt, after[..., None], -1)[..., 0])
    if np.any(refine):
        out = np.where(refine, _bisect(fun, lo, hi, threshold), out)
    st = np.where(finite0, status.OK, status.NON_FINITE).astype(np.uint8)
    out = np.where(finite0, out, np.nan)
    return out[()], st[()]


@dataclass(frozen=True)
class HorizonResult:
    """Safety and camera horizons [s after burn 2] of the nominal release and over samples.

    ``*_quantiles_s`` hold ``min``, ``p01`` and ``p50`` over the samples (``inf``: beyond
    ``t_max_s``); ``times_s`` / ``nominal_rn_m`` / ``band_rn_m`` (p01, p50, p99 rows) are the
    minimum R-N distance against time for :func:`figure_rn_distance_history`.
    """

    samples: int
    seed: int
    p_m_s: float
    min_rn_distance_m: float
    t_max_s: float
    nominal_safety_s: float
    nominal_camera_s: float
    safety_quantiles_s: dict
    camera_quantiles_s: dict
    e_vector_rotation_deg_day: float
    adlambda_drift_m_day: float
    adlambda_drift_from_ada_m_day: float
    adlambda_drift_from_drag_m_day: float
    adi_vector_drift_m_day: float
    times_s: np.ndarray
    nominal_rn_m: np.ndarray
    band_rn_m: np.ndarray

    def to_dict(self):
        """Plain-JSON dict (days, ``None`` for beyond the window)."""
        def days(x):
            return None if not math.isfinite(x) else x / SECONDS_PER_DAY
        return {
            "samples": self.samples, "seed": self.seed, "p_m_s": self.p_m_s,
            "min_rn_distance_m": self.min_rn_distance_m, "window_days": self.t_max_s / SECONDS_PER_DAY,
            "nominal_safety_days": days(self.nominal_safety_s), "nominal_camera_days": days(self.nominal_camera_s),
            "safety_days": {k: days(v) for k, v in self.safety_quantiles_s.items()},
            "camera_days": {k: days(v) for k, v in self.camera_quantiles_s.items()},
            "e_vector_rotation_deg_day": self.e_vector_rotation_deg_day,
            "adlambda_drift_m_day": self.adlambda_drift_m_day,
            "adlambda_drift_from_ada_m_day": self.adlambda_drift_from_ada_m_day,
            "adlambda_drift_from_drag_m_day": self.adlambda_drift_from_drag_m_day,
            "adi_vector_drift_m_day": self.adi_vector_drift_m_day,
        }



def _quantiles(x):
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return {"min": math.nan, "p01": math.nan, "p50": math.nan}
    # Order statistics (no interpolation: horizons beyond the window are inf).
    return {"min": float(np.min(x)), "p01": float(np.quantile(x, 0.01, method="inverted_cdf")),
            "p50": float(np.quantile(x, 0.5, method="inverted_cdf"))}


def _sample_e2(mission: Mission, design: Design, arc: ReleaseArc, samples, seed, p_m_s, fast: FastDynamics):
    """Executed impulses of samples 0..samples-1 (the Monte Carlo's draws and Eq. 23, of the model
    with the fast dynamics ``fast``) and their ROE at E2 under ``arc``: ``(aroe_e2 (6, N), delta_b (N,))``."""

    model = Model.from_mission(mission, design, fast)
    disp = draw_dispersions(model, seed, 0, samples)
    v1 = np.stack(executed_impulse(disp.f1, *disp.eps1_rad, *model.dv1_rtn_m_s))
    v2 = np.stack(executed_impulse(disp.f2, *disp.eps2_rad, *model.commanded_dv2_m_s(abs(p_m_s))))
    db = disp.delta_b_m2_kg if model.drag_m_per_delta_b else np.zeros_like(disp.f1)
    return arc.roe_m(v1, v2, db)[0], db


def safety_horizon(mission: Mission | None = None, *, samples=10_000, seed=None, p_m_s=None,
                   t_max_s=HORIZON_DAYS * SECONDS_PER_DAY, step_s=GRID_STEP_S,
                   design: Design | None = None, fast: FastDynamics | None = None) -> HorizonResult:
    """Safety and camera horizons of ``mission`` under J2 (:class:`HorizonResult`): for the
    nominal release (nominal impulses, dB_nom) and over ``samples`` Monte Carlo samples (the
    same draws as :func:`safesep.engine.montecarlo.run_montecarlo` with ``seed``), at drift reduction
    ``p_m_s`` (default the mission's), searched over ``t_max_s`` after burn 2; ``fast`` the
    mission's fast dynamics (default :func:`safesep.dynamics.fastdynamics.fast_dynamics`), propagated
    with the J2 term on (:func:`j2_arc`)."""
    mission = default_mission() if mission is None else mission
    d = design_separation(mission) if design is None else design
    fast = fast_dynamics(mission) if fast is None else fast
    seed = mission.montecarlo.seed if seed is None else int(seed)
    p = mission.montecarlo.p_m_s if p_m_s is None else float(p_m_s)
    if not 1 <= int(samples) <= 10 ** 7:
        raise InputError("horizon.samples", samples, "-", "in [1, 1e7]")
    if not (math.isfinite(t_max_s) and 0.0 < t_max_s <= 3650.0 * SECONDS_PER_DAY):
        raise InputError("horizon.t_max_s", t_max_s, "s", "in (0, 3650 days]")
    if not (math.isfinite(step_s) and 0.0 < step_s <= t_max_s):
        raise InputError("horizon.step_s", step_s, "s", f"in (0, {t_max_s:g}]")
    arc = j2_arc(mission, d, fast)
    limit = mission.constraints.min_rn_distance_m
    db_nom = d.delta_b_m2_kg if fast.drag else 0.0
    dv2_nom = np.array(d.dv2_relative_rtn_m_s)
    dv2_nom[1] = reduced_tangential_m_s(dv2_nom[1], p)
    e2_nom = arc.roe_m(np.array(d.dv1_rtn_m_s), dv2_nom, db_nom)[0]
    grid = np.arange(0.0, t_max_s + 0.5 * step_s, step_s)
    grid = grid[grid <= t_max_s]

    def rn_of(x, db):
        return lambda t: rn_distance_history(arc, x, t, db)

    def cam_of(x, db):
        return lambda t: camera_margin_m(arc.propagate_after_e2(x, t, db), mission)

    subs = sub_steps_for(arc, step_s)
    near = oscillation_margin_m(arc, db_nom)
    nom_safe, _ = first_time_below(rn_of(e2_nom, db_nom), grid, limit, near, subs)
    nom_cam, _ = first_time_below(cam_of(e2_nom, db_nom), grid, 0.0, near, subs)
    e2s, dbs = _sample_e2(mission, d, arc, int(samples), seed, p, fast)
    safe = np.empty(e2s.shape[1])
    cam = np.empty(e2s.shape[1])
    plot_t = grid
    band = np.empty((e2s.shape[1], plot_t.size))
    block = 2048
    for s in range(0, e2s.shape[1], block):
        x, db = e2s[:, s:s + block], dbs[s:s + block]
        near = oscillation_margin_m(arc, db)
        safe[s:s + block] = first_time_below(rn_of(x, db), grid, limit, near, subs)[0]
        cam[s:s + block] = first_time_below(cam_of(x, db), grid, 0.0, near, subs)[0]
        band[s:s + block] = rn_distance_history(arc, x, plot_t, db)
    w = arc.propagate_after_e2(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), SECONDS_PER_DAY)[:, 0]
    day = np.array([0.0, SECONDS_PER_DAY])
    after_day = arc.propagate_after_e2(e2_nom, day, db_nom)
    drift = after_day[1]
    # The along-track drift split: without drag (the residual a da after burn 2, with J2), and the rest.
    drift_ada = arc.propagate_after_e2(e2_nom, day, 0.0)[1]
    di_moved = float(np.hypot(after_day[4, 1] - after_day[4, 0], after_day[5, 1] - after_day[5, 0]))
    with np.errstate(invalid="ignore"):
        pct = np.nanpercentile(band, [1.0, 50.0, 99.0], axis=0)
    return HorizonResult(
        samples=int(samples), seed=seed, p_m_s=p, min_rn_distance_m=limit, t_max_s=float(t_max_s),
        nominal_safety_s=float(nom_safe), nominal_camera_s=float(nom_cam),
        safety_quantiles_s=_quantiles(safe), camera_quantiles_s=_quantiles(cam),
        e_vector_rotation_deg_day=float(np.degrees(np.arctan2(w[3], w[2]))),
        adlambda_drift_m_day=float(drift[1] - drift[0]),
        adlambda_drift_from_ada_m_day=float(drift_ada[1] - drift_ada[0]),
        adlambda_drift_from_drag_m_day=float((drift[1] - drift[0]) - (drift_ada[1] - drift_ada[0])),
        adi_vector_drift_m_day=di_moved,
        times_s=plot_t, nominal_rn_m=rn_distance_history(arc, e2_nom, plot_t, db_nom), band_rn_m=pct)


