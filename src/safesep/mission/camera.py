"""The camera, defined once, and the nominal trajectory's events.

**The camera** (:class:`CameraSetup`, :func:`camera_of`): the carrier's camera of the visibility
events, from the mission file alone: its window (``[camera]`` window_start_s, window_end_s,
seconds after burn 2), its detection range (``[camera]`` detection_range_m) and its half
fields of view (``[constraints]`` camera_half_fov_r_deg, camera_half_fov_n_deg), looking along
+T when the released satellite leads and along -T when it follows. The truth engine
(:func:`safesep.truth.fields.camera_setup`), the design checks, the safety horizon, the design
chart, the optimizer and the verdict all take this one camera.

**The nominal trajectory** (:func:`nominal_events`): the design's release with no errors, the
nominal differential drag of the mission (Eqs. 24-25 with the nominal dB) and |p| (Eq. 19), in
the paper's linear model (Eq. 2 drift, Eq. 3 impulses, the SPEC's ROE -> RTN map: the same
closed form as the truth engine's linear twin, :func:`safesep.physics.drag.relative_rtn`),
and on it the events of the verdict with the verdict's windows:

- the smallest R-N separation sqrt(r_R^2 + r_N^2) from burn 2 to E24 (the verdict's
  ``rn_below_min``) and the smallest 3-D distance from the release to E24 (``d3_below_min``);
- the camera over its window: the fractions of the window outside the fields of view
  (|atan2(r_R, b r_T)| > FOV_R or |atan2(r_N, b r_T)| > FOV_N, b the boresight), beyond the
  range (|r| > range) and either (the verdict's ``camera_out``), the first time out of view,
  the largest distance and the largest angles from the boresight.

It runs on plain numpy (``safesep design`` imports no compiler): the closed form is evaluated on
a grid of :data:`NODES_PER_REV` per revolution (:data:`CAMERA_NODES_PER_REV` in the camera
window), each minimum or maximum refined by parabolic steps and each crossing of a camera
margin by regula falsi; :func:`safesep.physics.pathevents.trajectory_events`, the
events of every Monte Carlo sample, gives the same numbers on the same trajectory (tested to a
millimetre and 1e-6 of the window). Every function broadcasts over an array of |p|.

>>> from safesep.mission.files import default_mission
>>> from safesep.mission.design import design_separation
>>> m = default_mission()
>>> ev = nominal_events(design_separation(m), m, 0.055)
>>> round(float(ev["first_out_s"])), round(float(ev["range_max_m"]))
(860, 10292)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..physics.drag import relative_rtn
from ..physics.drag import drag_roe_m
from ..physics.execution import reduced_tangential_m_s
from ..physics.impulses import impulse_roe_change
from ..physics.roe import propagate_keplerian

__all__ = ["CameraSetup", "camera_of", "NominalPath", "nominal_path", "nominal_events", "nominal_events_of",
           "camera_view", "NODES_PER_REV", "CAMERA_NODES_PER_REV"]

#: Grid nodes per revolution of the nominal trajectory's minima (89 s at 515 km); each minimum
#: is refined on the closed form, so the grid only has to find the right one.
NODES_PER_REV = 64
#: Grid nodes per revolution in the camera window (5.5 s at 515 km), before each crossing of a
#: camera margin is refined by bisection.
CAMERA_NODES_PER_REV = 1024
#: Steps of the parabolic refinement of a minimum or maximum and the bracket's shrink per step:
#: the grid's bracket (two intervals) shrunk 16^3 times, to about 0.01 s, where the parabola's
#: vertex is exact to far below a millimetre.
PARABOLIC_STEPS = 3
SHRINK = 16.0
#: Regula falsi (Illinois) steps of a camera margin's crossing, from a bracket of one grid step.
CROSSING_STEPS = 8


@dataclass(frozen=True)
class CameraSetup:
    """The camera of the events: window [s after burn 2], range [m], half fields of view [rad] and
    boresight (+1 along +T: the leading configuration's deployed satellite ahead; -1 along -T,
    following)."""

    window_s: tuple
    range_m: float
    half_fov_r_rad: float
    half_fov_n_rad: float
    boresight: float = 1.0


def camera_of(mission, camera_window_s=None, camera_range_m=None) -> CameraSetup:
    """The mission's camera (module docstring): ``[camera]``'s window and range unless
    ``camera_window_s`` (start, end) [s after burn 2] or ``camera_range_m`` [m] replace them
    (checked: one-line InputError naming the argument), the half fields of view of
    ``[constraints]``.

    >>> from safesep.mission.files import default_mission
    >>> c = camera_of(default_mission())
    >>> c.window_s, c.range_m, round(math.degrees(c.half_fov_r_rad), 2)
    ((0.0, 3600.0), 10000.0, 6.8)
    >>> camera_of(default_mission(), (0.0, 1e9))
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: camera_window_s = 1e+09 s: must be an end after the start and at most E24 (86400 s after E2)
    """
    e24_s = 3600.0 * mission.montecarlo.e24_hours
    cam = mission.camera
    w = ((float(cam.window_start_s), float(cam.window_end_s)) if camera_window_s is None
         else tuple(float(x) for x in camera_window_s))
    if len(w) != 2 or not (math.isfinite(w[0]) and 0.0 <= w[0] < e24_s):
        raise InputError("camera_window_s", w[0] if w else None, "s", f"a start in [0, {e24_s:g}) after E2")
    if not (math.isfinite(w[1]) and w[0] < w[1] <= e24_s):
        raise InputError("camera_window_s", w[1], "s", f"an end after the start and at most E24 ({e24_s:g} s after E2)")
    rng = float(cam.detection_range_m) if camera_range_m is None else float(camera_range_m)
    if not (math.isfinite(rng) and rng > 0.0):
        raise InputError("camera_range_m", rng, "m", "> 0")
    c = mission.constraints
    return CameraSetup(w, rng, math.radians(c.camera_half_fov_r_deg), math.radians(c.camera_half_fov_n_deg),
                       1.0 if c.configuration == "leading" else -1.0)


@dataclass(frozen=True)
class NominalPath:
    """The nominal relative trajectory (module docstring) of M values of |p|: ROE [m] after the
    release ``x1`` (6,) and after burn 2 ``x2`` (6, M), burn 2 at ``t2_s`` and E24 at ``te24_s``
    [s from the release], drag scale ``c_m`` [m] (Eq. 25, the nominal dB). ``x1`` may also be
    (6, M): M designs' trajectories that share n, u1, u2, E24 and c (:func:`nominal_events_of`)."""

    n_rad_s: float
    u1_rad: float
    u2_rad: float
    t2_s: float
    te24_s: float
    c_m: float
    x1: np.ndarray
    x2: np.ndarray

    @property
    def period_s(self):
        return 2.0 * math.pi / self.n_rad_s

    def rtn(self, t_s):
        """RTN position [m] ``(3, M, T)`` at ``t_s`` [s from the release]: ``(T,)`` for every |p|
        or ``(M, T)``, each |p| at its own times."""
        t = np.asarray(t_s, dtype=float)
        shape = (3, self.x2.shape[1]) + t.shape[-1:]
        before = t < self.t2_s
        x1 = (self.x1 if self.x1.ndim == 2 else self.x1[:, None])[:, :, None]  # (6, M or 1, 1)
        if t.ndim == 1 and not before.any() or before.all():  # one side of burn 2 only
            x = x1 if before.all() else self.x2[:, :, None]
            u0 = self.u1_rad if before.all() else self.u2_rad
            r, _ = relative_rtn(x, u0, self.u1_rad + self.n_rad_s * t, self.n_rad_s, self.c_m, velocity=False)
            return np.broadcast_to(r, shape)
        if t.ndim == 1:  # a grid across burn 2: each side from its own ROE
            out = np.empty(shape)
            out[..., before] = self.rtn(t[before])
            out[..., ~before] = self.rtn(t[~before])
            return out
        u = self.u1_rad + self.n_rad_s * t
        r1, _ = relative_rtn(x1, self.u1_rad, u, self.n_rad_s, self.c_m, velocity=False)
        r2, _ = relative_rtn(self.x2[:, :, None], self.u2_rad, u, self.n_rad_s, self.c_m, velocity=False)
        return np.where(before, np.broadcast_to(r1, shape), np.broadcast_to(r2, shape))

    def subset(self, index):
        """The trajectories of the |p| values ``index``."""
        return NominalPath(self.n_rad_s, self.u1_rad, self.u2_rad, self.t2_s, self.te24_s, self.c_m,
                           self.x1[:, index] if self.x1.ndim == 2 else self.x1, self.x2[:, index])


def nominal_path(design, mission, p_m_s) -> NominalPath:
    """The nominal trajectory of ``design`` (of ``mission``) at drift reduction ``p_m_s`` [m/s]
    (a number or an array, flattened to M values): the deployer's impulse at u1, Keplerian
    drift with the nominal differential drag from u1 on, the second impulse with |p| (Eq. 19)
    at u2, to E24."""
    n, u1, u2 = design.n_rad_s, design.u1_rad, design.u2_rad
    p = np.abs(np.asarray(p_m_s, dtype=float)).reshape(-1)
    c = float(design.drag_scale_m) if mission.drag.enabled else 0.0
    x1 = impulse_roe_change(np.asarray(design.dv1_rtn_m_s, dtype=float), u1, n)
    before = propagate_keplerian(x1, u1, u2)
    before[:2] += drag_roe_m(c, u2, u1)
    r, t, nn = design.dv2_relative_rtn_m_s
    dv2 = np.stack([np.full(p.shape, float(r)), reduced_tangential_m_s(float(t), p), np.full(p.shape, float(nn))])
    x2 = before[:, None] + impulse_roe_change(dv2, u2, n)
    t2 = (u2 - u1) / n
    return NominalPath(n, u1, u2, t2, t2 + 3600.0 * mission.montecarlo.e24_hours, c, x1, x2)


def _grid(t0, t1, period_s, per_rev):
    return np.linspace(t0, t1, max(3, int(math.ceil((t1 - t0) / period_s * per_rev)) + 1))


def _parabolic(f, lo, hi):
    """The extremum of a smooth f inside [lo, hi] (vectorised over the arrays ``lo``, ``hi``
    (M,); ``f`` of times (M, K) gives (M, K)):
    the vertex of the parabola through the bracket's ends and middle, then through three points
    of a bracket :data:`SHRINK` times narrower around it, :data:`PARABOLIC_STEPS` times (each
    step gains about four digits on a function that is smooth on the grid's scale). Returns
    (t, f(t)) of the smallest value."""
    a, b = np.array(lo, dtype=float), np.array(hi, dtype=float)
    for _ in range(PARABOLIC_STEPS):
        m = 0.5 * (a + b)
        w = 0.5 * (b - a)
        fa, fm, fb = np.moveaxis(f(np.stack([a, m, b], axis=-1)), -1, 0)
        den = fa - 2.0 * fm + fb
        curved = den > 0.0
        shift = np.where(curved, 0.5 * w * (fa - fb) / np.where(curved, den, 1.0), 0.0)
        best = np.where(fa < fb, a, b)
        v = np.where(curved, m + np.clip(shift, -w, w), best)
        a, b = np.maximum(lo, v - w / SHRINK), np.minimum(hi, v + w / SHRINK)
    t = 0.5 * (a + b)
    return t, f(t[:, None])[:, 0]


def _extremum(path, fun, t, maximise=False, skip_first=False):
    """Smallest (or largest) of ``fun`` of the positions (3, M, T) over the grid ``t`` (T,),
    refined on the closed form: every local extremum of the grid (and the window's ends) whose
    grid value is within the grid's error bound of the best one is refined in its two grid
    intervals (:func:`_parabolic`), and the best refined value kept: (value, time), each (M,).
    The bound is (n h)^2 / 8 times twice the largest |value| (the sampling error of a function
    whose second derivative is at most n^2 times its size, h the grid step). ``skip_first``: the
    first node (the release, where the distance grows from 0) is no minimum."""
    sign = -1.0 if maximise else 1.0
    vals = sign * np.array(fun(path.rtn(t)))  # minimise sign * fun
    cand = np.ones(vals.shape, dtype=bool)
    cand[:, 1:-1] = (vals[:, 1:-1] <= vals[:, :-2]) & (vals[:, 1:-1] <= vals[:, 2:])
    if skip_first:
        cand[:, 0] = False
    h = float(np.max(np.diff(t)))
    slack = (path.n_rad_s * h) ** 2 / 8.0 * 2.0 * np.max(np.abs(vals), axis=-1, keepdims=True)
    best = np.min(np.where(cand, vals, np.inf), axis=-1, keepdims=True)
    k, i = np.nonzero(cand & (vals <= best + slack))
    lo, hi = t[np.maximum(i - 1, 0)], t[np.minimum(i + 1, t.size - 1)]
    sub = path.subset(k)
    tm, vm = _parabolic(lambda tt: sign * fun(sub.rtn(tt)), lo, hi)
    out_v = np.full(vals.shape[0], np.inf)
    np.minimum.at(out_v, k, vm)
    pick = vm == out_v[k]
    out_t = np.full(vals.shape[0], np.nan)
    out_t[k[pick]] = tm[pick]
    return sign * out_v, out_t


def _rn(r):
    return np.hypot(r[0], r[2])


def _d3(r):
    return np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)


def _margins(camera: CameraSetup):
    """The camera margins [m] of positions r (3, ...): field of view (the smaller of R and N:
    tan(FOV) b r_T - |r_x|, negative outside), range (range - |r|) and either."""
    tr, tn, b = math.tan(camera.half_fov_r_rad), math.tan(camera.half_fov_n_rad), camera.boresight

    def fov(r):
        return np.minimum(tr * b * r[1] - np.abs(r[0]), tn * b * r[1] - np.abs(r[2]))

    def rng(r):
        return camera.range_m - _d3(r)

    return {"fov": fov, "range": rng, "view": lambda r: np.minimum(fov(r), rng(r))}


def _crossings(f, lo, hi, flo, fhi):
    """Roots of f in the brackets [lo, hi] (f(lo), f(hi) of opposite signs), vectorised: the
    Illinois variant of regula falsi, :data:`CROSSING_STEPS` steps."""
    a, b, fa, fb = (np.array(x, dtype=float) for x in (lo, hi, flo, fhi))
    side = np.zeros(a.shape)
    for _ in range(CROSSING_STEPS):
        c = np.where(fb != fa, (a * fb - b * fa) / np.where(fb != fa, fb - fa, 1.0), 0.5 * (a + b))
        c = np.clip(c, np.minimum(a, b), np.maximum(a, b))
        fc = f(c)
        keep_a = np.sign(fc) == np.sign(fb)  # the root between a and c
        fa = np.where(keep_a & (side == 1.0), 0.5 * fa, fa)  # Illinois: halve the stale end
        fb = np.where(~keep_a & (side == -1.0), 0.5 * fb, fb)
        a, fa, side = np.where(keep_a, a, b), np.where(keep_a, fa, fb), np.where(keep_a, 1.0, -1.0)
        b, fb = c, fc
    return b


def _out_fraction(path, margin, t, w0, w1):
    """Fraction of [w0, w1] with ``margin < 0`` on the grid ``t`` (T,) (each crossing refined),
    and the first time out (NaN: never), each (M,)."""
    mt = margin(path.rtn(t))  # (M, T)
    neg = mt < 0.0
    h = np.diff(t)
    frac = np.sum(np.where(neg[:, :-1] & neg[:, 1:], h, 0.0), axis=-1)
    first = np.where(neg[:, 0], t[0], np.nan)
    k, j = np.nonzero(neg[:, 1:] != neg[:, :-1])  # a crossing in interval j of |p| number k
    if k.size:
        sub, start_neg = path.subset(k), neg[k, j]
        tc = _crossings(lambda tt: margin(sub.rtn(tt[:, None]))[:, 0], t[j], t[j + 1], mt[k, j], mt[k, j + 1])
        np.add.at(frac, k, np.where(start_neg, tc - t[j], t[j + 1] - tc))  # the part on the negative side
        enter = ~start_neg
        np.fmin.at(first, k[enter], tc[enter])
    return frac / (w1 - w0), first


def nominal_events(design, mission, p_m_s, camera: CameraSetup | None = None, camera_events=True) -> dict:
    """The verdict's events on the nominal trajectory (module docstring) at |p| = ``p_m_s``
    [m/s] (a number or an array), each an array of the shape of ``p_m_s``:
    ``rn_min_after_burn2_m`` with its time ``_t_s`` (burn 2 to E24), ``d3_min_m`` with its time
    (release to E24), ``cam_fov_out_frac``, ``cam_range_out_frac``, ``cam_out_frac`` (the
    camera window), ``first_out_s`` (first time out of view, s after burn 2; NaN: never),
    ``range_max_m`` with its time ``range_max_t_s`` (s after burn 2), ``fov_r_max_deg`` and
    ``fov_n_max_deg`` (largest angle from the boresight in the window; ``camera_events=False``:
    the minima only); and the floats ``t2_s``, ``te24_s`` [s from the release].

    At one |p| they are computed once per design and setting (:func:`_memo_key`): the design's
    checks (:func:`safesep.mission.design.design_separation`), its camera explanation and the
    report ask for the same ones."""
    camera = camera_of(mission) if camera is None else camera
    key = _memo_key(mission, p_m_s, camera, camera_events)
    memo = None if key is None or not hasattr(design, "__dict__") else design.__dict__.setdefault(_MEMO, {})
    if memo is not None and key in memo:
        return dict(memo[key])
    out = _events(design, mission, p_m_s, camera, camera_events)
    if memo is not None:
        memo[key] = dict(out)
    return out


#: The attribute of a design that keeps its nominal events at the |p| values asked for (not a
#: field: the design's dict, equality and copies do not see it; ``dataclasses.replace`` starts empty).
_MEMO = "_nominal_events_memo"


def _memo_key(mission, p_m_s, camera, camera_events):
    """What the nominal events of one design depend on beside the design: |p| [m/s] (a number;
    None for an array: not kept), the camera, drag on or off and E24 (:func:`nominal_path`)."""
    if np.ndim(p_m_s) != 0:
        return None
    return float(p_m_s), camera, bool(mission.drag.enabled), float(mission.montecarlo.e24_hours), bool(camera_events)


def nominal_events_of(designs, mission, p_m_s, camera: CameraSetup | None = None, camera_events=True) -> list:
    """:func:`nominal_events` of several designs (of ``mission``'s drag and E24) at one |p| =
    ``p_m_s`` [m/s] (a number): those whose trajectories share n, u1, u2 and the drag scale (a
    design chart's, at one k) computed as the M trajectories of one :class:`NominalPath`, each
    element of every array as alone (the same bits), and kept in each design's memo; a list of
    dicts.

    >>> from safesep.mission.files import default_mission
    >>> from safesep.mission.design import design_separation
    >>> m = default_mission()
    >>> ds = [design_separation(m.replace(aim={"ade_m": a}), checks=False) for a in (530.0, 570.0)]
    >>> both = nominal_events_of(ds, m, 0.055)
    >>> alone = _events(ds[1], m, 0.055, camera_of(m), True)
    >>> all(both[1][k] == alone[k] for k in alone), both[1] is not both[0]
    (True, True)
    """
    camera = camera_of(mission) if camera is None else camera
    key = _memo_key(mission, p_m_s, camera, camera_events)
    out = [None] * len(designs)
    groups = {}
    for i, d in enumerate(designs):
        memo = d.__dict__.get(_MEMO, {})
        if key in memo:
            out[i] = dict(memo[key])
        else:
            path = nominal_path(d, mission, p_m_s)
            groups.setdefault((path.n_rad_s, path.u1_rad, path.u2_rad, path.t2_s, path.te24_s, path.c_m), []).append(
                (i, path))
    for (n, u1, u2, t2, te, c), members in groups.items():
        path = NominalPath(n, u1, u2, t2, te, c, np.stack([q.x1 for _, q in members], axis=1),
                           np.concatenate([q.x2 for _, q in members], axis=1))
        ev = _path_events(path, camera, camera_events, (len(members),))
        for j, (i, _) in enumerate(members):
            one = {k: (float(v[j]) if np.ndim(v) else v) for k, v in ev.items()}
            designs[i].__dict__.setdefault(_MEMO, {})[key] = dict(one)
            out[i] = one
    return out


def _events(design, mission, p_m_s, camera, camera_events):
    """:func:`nominal_events` computed."""
    return _path_events(nominal_path(design, mission, p_m_s), camera, camera_events, np.shape(p_m_s))


def _path_events(path, camera, camera_events, shape):
    """:func:`nominal_events` of the trajectories ``path``, each array of ``shape``."""
    per, t2, te = path.period_s, path.t2_s, path.te24_s
    out = {}
    after = _grid(t2, te, per, NODES_PER_REV)
    out["rn_min_after_burn2_m"], out["rn_min_after_burn2_t_s"] = _extremum(path, _rn, after)
    # 3-D from the release to E24: its local minima (the distance grows from 0 at the release)
    whole = np.concatenate([_grid(0.0, t2, per, NODES_PER_REV)[:-1], [t2 - 1e-3], after])
    out["d3_min_m"], out["d3_min_t_s"] = _extremum(path, _d3, whole, skip_first=True)
    if not camera_events:
        out = {k: np.reshape(v, shape) if shape else float(np.reshape(v, ())) for k, v in out.items()}
        out["t2_s"], out["te24_s"] = t2, te
        return out
    win, (w0, w1) = _window(path, camera)
    marg = _margins(camera)
    out["cam_fov_out_frac"], _ = _out_fraction(path, marg["fov"], win, w0, w1)
    out["cam_range_out_frac"], _ = _out_fraction(path, marg["range"], win, w0, w1)
    out.update(_view(path, camera, win, (w0, w1)))
    b = camera.boresight
    out["fov_r_max_deg"], _ = _extremum(path, lambda r: np.degrees(np.abs(np.arctan2(r[0], b * r[1]))), win, True)
    out["fov_n_max_deg"], _ = _extremum(path, lambda r: np.degrees(np.abs(np.arctan2(r[2], b * r[1]))), win, True)
    out = {k: np.reshape(v, shape) if shape else float(np.reshape(v, ())) for k, v in out.items()}
    out["t2_s"], out["te24_s"] = t2, te
    return out


def _window(path, camera):
    """The camera window's grid (T,) and its ends [s from the release]."""
    w0, w1 = path.t2_s + camera.window_s[0], path.t2_s + camera.window_s[1]
    return _grid(w0, w1, path.period_s, CAMERA_NODES_PER_REV), (w0, w1)


def _view(path, camera, win, ends):
    """``cam_out_frac``, ``first_out_s``, ``range_max_m`` and ``range_max_t_s`` of :func:`nominal_events`
    over the camera window's grid ``win`` from :func:`_window` with its ``ends``."""
    (w0, w1), t2 = ends, path.t2_s
    out = {}
    out["cam_out_frac"], first = _out_fraction(path, _margins(camera)["view"], win, w0, w1)
    out["first_out_s"] = first - t2
    out["range_max_m"], tm = _extremum(path, _d3, win, maximise=True)
    out["range_max_t_s"] = tm - t2
    return out


def camera_view(design, mission, p_m_s, camera: CameraSetup | None = None) -> dict:
    """Of :func:`nominal_events`, only the camera window's fraction out of view, the first time
    out and the largest distance with its time, the same numbers (floats for a number
    ``p_m_s``): what the camera explanation asks of each other admissible k.

    >>> from safesep.mission.files import default_mission
    >>> from safesep.mission.design import design_separation
    >>> m = default_mission(); d = design_separation(m)
    >>> all(camera_view(d, m, 0.055)[k] == nominal_events(d, m, 0.055)[k] for k in ("cam_out_frac", "range_max_m"))
    True
    """
    camera = camera_of(mission) if camera is None else camera
    shape = np.shape(p_m_s)
    path = nominal_path(design, mission, p_m_s)
    out = _view(path, camera, *_window(path, camera))
    return {k: np.reshape(v, shape) if shape else float(np.reshape(v, ())) for k, v in out.items()}
