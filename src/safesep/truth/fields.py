"""The physical per-sample fields of the Monte Carlo's releases, with ONE event definition for
the linear model and the nonlinear (truth) model: what they are, and the linear model's.

Sample i is the same release in both models and in :func:`safesep.engine.montecarlo.run_montecarlo`
for the same seed: the executed impulses and dB come from the engine's per-source draws
(:func:`safesep.truth.nonlinear.executed_impulses`). Each model gives the relative trajectory as
curvilinear RTN position and rate at the nodes of :func:`safesep.physics.pathevents.event_nodes`
(:data:`NODES_PER_REV` per revolution, those of the safety case's truth model,
:data:`safesep.truth.nonlinear.SAFETY_CASE`; burn 2 and E24 among them):

- linear: the closed form of :func:`safesep.physics.drag.relative_rtn` (Eq. 2 drift, Eqs. 24-25
  drag, the SPEC's ROE -> RTN map) from the ROE after the release (Eq. 3) and after burn 2
  (:func:`safesep.truth.nonlinear.linear_epochs`), burn 2 at t = k pi / n (here,
  :func:`linear_physical_fields`);
- truth: both bodies propagated with J2 and drag, burn 2 at the carrier's mean u2, mapped by
  :func:`safesep.dynamics.relative.curvilinear_path` (the one truth engine,
  :func:`safesep.truth.engine.run_truth`).

The fields (:data:`PHYSICAL_FIELDS`) are the mean-ROE drift quantities (E2, E24 of each model),
the minimum R-N and 3-D distances from the release to E24 with their times, and the camera
fractions over the camera window, measured in seconds after each model's E2: one pass of
:func:`safesep.physics.pathevents.window_events` over the trajectory's three windows
(:func:`trajectory_fields`) for either model.
"""

from __future__ import annotations

import math
import os

import numpy as np

from .. import status
from ..physics.drag import relative_rtn
from ..physics.curvilinear import curvilinear_state
from ..engine.executors import run_tasks
from ..physics.impulses import impulse_roe_change
from ..mission.camera import CameraSetup, camera_of
from ..mission.schema import Mission
from ..mission.files import default_mission
from ..engine.model import Model
from .nonlinear import SAFETY_CASE, check_run_options, executed_impulses, linear_epochs
from ..physics.pathcrossings import first_below, nearest_tn_crossing
from ..physics.pathevents import MinimumWindow, event_nodes, guard_after_release_s, window_events

__all__ = ["PHYSICAL_FIELDS", "TRAJECTORY_FIELDS", "NODES_PER_REV", "linear_physical_fields", "trajectory_fields",
           "camera_setup", "linear_trajectory", "linear_epochs_s", "CameraSetup", "warm_kernels"]

PHYSICAL_FIELDS = ("ada_e2_m", "adlambda_e24_m", "ade_e2_m", "adi_e2_m", "rn_min_m", "rn_min_t_s", "d3_min_m",
                   "d3_min_t_s", "cam_fov_out_frac", "cam_range_out_frac", "cam_out_frac", "rn_min_after_burn2_m",
                   "rn_min_after_burn2_t_s", "d3_min_before_burn2_m", "d3_min_before_burn2_t_s",
                   "rn_min_before_burn2_m", "status")

#: The fields that :func:`trajectory_fields` computes along a trajectory.
TRAJECTORY_FIELDS = ("rn_min_m", "rn_min_t_s", "d3_min_m", "d3_min_t_s", "cam_fov_out_frac", "cam_range_out_frac",
                     "cam_out_frac", "rn_min_after_burn2_m", "rn_min_after_burn2_t_s", "d3_min_before_burn2_m",
                     "d3_min_before_burn2_t_s", "rn_min_before_burn2_m")

#: Nodes per revolution of the linear model's trajectories: those of the safety case's truth
#: model (:data:`safesep.truth.nonlinear.SAFETY_CASE`, whose docstring gives their accuracy).
NODES_PER_REV = SAFETY_CASE.nodes_per_rev

#: Samples per chunk by default (the chunking changes no bit of a sample).
DEFAULT_CHUNK = 512


def camera_setup(mission: Mission, camera_window_s=None, camera_range_m=None) -> CameraSetup:
    """The mission's one camera (:func:`safesep.mission.camera.camera_of`): [camera]'s window
    (seconds after E2) and range unless given, [constraints]' half fields of view, checked
    (one-line InputError naming the argument).

    >>> camera_setup(default_mission(), (0.0, 1e9))
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: camera_window_s = 1e+09 s: must be an end after the start and at most E24 (86400 s after E2)
    """
    return camera_of(mission, camera_window_s, camera_range_m)


def trajectory_fields(t_s, p_m, v_m_s, t2_s, te24_s, camera: CameraSetup | None, n_rad_s):
    """The events along one model's relative trajectory (curvilinear RTN ``p_m``, ``v_m_s``
    ``(3, N, T)`` at nodes ``t_s``; burn 2 at ``t2_s``, E24 at ``te24_s``; the carrier's mean
    motion ``n_rad_s``, for the release guard): dict of :data:`TRAJECTORY_FIELDS` arrays ``(N,)``
    (without a ``camera``, its fractions NaN). The same function for both models."""
    guard = guard_after_release_s(n_rad_s)  # the minima from the release: it is not a closest approach
    windows = [MinimumWindow(0.0, te24_s, guard),
               # after burn 2 alone: before it, every single-impulse release returns to r_R = r_N = 0 one
               # revolution after the release (SPEC, Figure 9), where only the along-track distance protects
               MinimumWindow(t2_s, te24_s, None, ("rn",)),
               # the early phase (issue 30): release to burn 2, where only the along-track separation protects
               MinimumWindow(0.0, t2_s, guard)]
    if camera is None:
        (out, after, early), _ = window_events(t_s, p_m, v_m_s, windows)
        nan = np.full(np.shape(p_m)[1], np.nan)
        out.update(cam_fov_out_frac=nan, cam_range_out_frac=nan.copy(), cam_out_frac=nan.copy())
    else:
        w0, w1 = camera.window_s
        (out, after, early), cam = window_events(t_s, p_m, v_m_s, windows, (t2_s + w0, t2_s + w1),
                                                 camera.half_fov_r_rad, camera.half_fov_n_rad, camera.range_m,
                                                 boresight=camera.boresight)
        out.update(cam)
    out["rn_min_after_burn2_m"], out["rn_min_after_burn2_t_s"] = after["rn_min_m"], after["rn_min_t_s"]
    out["d3_min_before_burn2_m"], out["d3_min_before_burn2_t_s"] = early["d3_min_m"], early["d3_min_t_s"]
    out["rn_min_before_burn2_m"] = early["rn_min_m"]
    return out


def _drift_fields(x2, x24):
    return {"ada_e2_m": x2[0], "adlambda_e24_m": x24[1], "ade_e2_m": np.hypot(x2[2], x2[3]),
            "adi_e2_m": np.hypot(x2[4], x2[5])}


def _with_status(fields, st):
    st = np.asarray(st, dtype=np.uint8)
    out = {k: np.where(st == status.OK, np.asarray(fields[k], dtype=float), np.nan) for k in PHYSICAL_FIELDS[:-1]}
    out["status"] = st
    return out


def linear_trajectory(model: Model, dv1, x2, delta_b, t_s):
    """The linear model's relative trajectory under its fast dynamics (``model.fast``):
    curvilinear RTN position [m] and rate [m/s] ``(3, N, T)`` at ``t_s`` (T,) [s from the release]
    of executed deployer impulses ``dv1`` ``(3, N)`` [m/s], ROE after burn 2 ``x2`` ``(6, N)`` [m]
    (as at E2) and dB ``(N,)``: the paper's, :func:`safesep.physics.drag.relative_rtn` from the
    ROE after the release (Eq. 3) before burn 2 (t < k pi / n) and from ``x2`` after it; with the
    J2 term, its release arc's (:meth:`safesep.dynamics.releasearc.ReleaseArc.rtn_trajectory`)."""
    if model.fast.j2:  # issue 29: the fast model's own dynamics (J2 STM, burn 2 at the mean u2)
        return model.arc.rtn_trajectory(dv1, x2, t_s, delta_b)
    n, u1, u2 = model.n_rad_s, model.u1_rad, model.u2_rad
    t = np.asarray(t_s, dtype=float)
    u = u1 + n * t
    c = (model.drag_m_per_delta_b * np.asarray(delta_b, dtype=float))[:, None]
    before = t < (u2 - u1) / n
    x1, x2 = impulse_roe_change(dv1, u1, n), np.asarray(x2, dtype=float)
    size = x2.shape[1]
    r, v = np.empty((3, size, t.size)), np.empty((3, size, t.size))
    nb = int(np.count_nonzero(before))
    early, late = (slice(0, nb), slice(nb, t.size)) if before[:nb].all() else (before, ~before)  # nodes in order
    for a in range(0, size, _BLOCK):  # blocks whose temporaries stay in the cache (elementwise: the same bits)
        b = min(size, a + _BLOCK)
        r[:, a:b, early], v[:, a:b, early] = relative_rtn(x1[:, a:b, None], u1, u[None, early], n, c[a:b])
        r[:, a:b, late], v[:, a:b, late] = relative_rtn(x2[:, a:b, None], u2, u[None, late], n, c[a:b])
    return r, v


#: Samples per block of :func:`linear_trajectory` (64 x 537 nodes: 270 kB per component).
_BLOCK = 64


def linear_epochs_s(model: Model):
    """Burn 2 (E2) and E24 of the linear model [s from the release] (:meth:`safesep.engine.model.Model.epochs_s`)."""
    return model.epochs_s()


def _linear_chunk(model: Model, p_m_s, camera, seed, start, stop):
    """Linear model's physical fields of samples start..stop-1."""
    dv1, dv2, _, _, db = executed_impulses(model, seed, start, stop, p_m_s)
    x2, x24 = linear_epochs(model, dv1, dv2, db)
    t2, te = linear_epochs_s(model)
    t = event_nodes(t2, te, 2.0 * math.pi / model.n_rad_s, NODES_PER_REV)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    out = _drift_fields(x2, x24) | trajectory_fields(t, p, v, t2, te, camera, model.n_rad_s)
    finite = np.all(np.isfinite(p) & np.isfinite(v), axis=(0, 2))
    return _with_status(out, np.where(finite, status.OK, status.NON_FINITE))


def _linear_task(args):
    return _linear_chunk(*args)


def _ranges(samples, chunk_size):
    return [(s, min(samples, s + chunk_size)) for s in range(0, samples, chunk_size)]


def _concat(parts):
    return {k: np.concatenate([p[k] for p in parts], axis=-1) for k in parts[0]}


def _options(mission, samples, seed, workers, chunk_size, scheduler, max_chunk=DEFAULT_CHUNK):
    mission = default_mission() if mission is None else mission
    samples = mission.montecarlo.samples if samples is None else samples
    seed = mission.montecarlo.seed if seed is None else seed
    workers = min(2, os.cpu_count() or 1) if workers is None else workers  # threads: the kernels release the GIL
    check_run_options(samples, seed, workers, chunk_size, scheduler)
    chunk = int(chunk_size) if chunk_size is not None else max(1, min(max_chunk, -(-samples // (2 * workers))))
    return mission, int(samples), int(seed), int(workers), chunk


def linear_physical_fields(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None,
                           camera_window_s=None, camera_range_m=None, workers=None, chunk_size=None, model=None,
                           first_sample=0):
    """The linear model's :data:`PHYSICAL_FIELDS` (dict of ``(samples,)`` arrays) of the
    Monte Carlo's releases (the engine's draws for ``seed``; ``p_m_s`` default the mission's;
    ``model`` the mission's :class:`safesep.engine.model.Model`, if already made; ``first_sample``
    the index of the first sample, e.g. a confirmation's fresh draws).

    >>> f = linear_physical_fields(samples=3, seed=1)
    >>> sorted(f) == sorted(PHYSICAL_FIELDS), f["rn_min_m"].shape
    (True, (3,))
    """
    mission, samples, seed, workers, chunk = _options(mission, samples, seed, workers, chunk_size, None)
    camera = camera_setup(mission, camera_window_s, camera_range_m)
    model = Model.from_mission(mission) if model is None else model
    p = abs(float(mission.montecarlo.p_m_s if p_m_s is None else p_m_s))
    first = int(first_sample)
    tasks = {i: (model, p, camera, seed, first + a, first + b) for i, (a, b) in enumerate(_ranges(samples, chunk))}
    parts = {}
    run_tasks(_linear_task, tasks, parts.__setitem__, workers=workers)
    return _concat([parts[i] for i in range(len(tasks))])


def warm_kernels():
    """Compile (or load from numba's on-disk cache) the event and curvilinear kernels on a small
    linear run, so that a user's first truth run compiles none of them (``safesep.warmup``)."""
    linear_physical_fields(samples=2, seed=1, workers=1)
    one = np.array([[7e6], [0.0], [0.0]])
    curvilinear_state(one, one[::-1] * 1e-3, -one * 1e-6, one + 1.0, one[::-1] * 1e-3)
    t, p = np.array([0.0, 1.0]), np.ones((3, 1, 2))
    first_below(t, p, p, 0.0, 1.0, 2.0)
    nearest_tn_crossing(t, p, p, 0.0, 1.0)
