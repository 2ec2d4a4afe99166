"""Events along a relative trajectory: ONE definition for the linear and the truth model.

A relative trajectory is given by its curvilinear RTN position ``p`` and rate ``v`` ``(3, N, T)``
[m, m/s] of the deployed satellite relative to the carrier at nodes ``t`` ``(T,)`` [s from the
release]. Between two nodes each component is the cubic Hermite polynomial of its two values
and two rates; every event below is a property of that piecewise cubic, computed exactly (to
root-finding precision) rather than by sampling:

- :func:`trajectory_minimum`: the minimum distance in the R-N plane (``components="rn"``) or in
  3-D (``"3d"``) on a window, with its time: THE definition of a minimum along a trajectory
  (the truth engine, the fidelity budget, the failure modes, the recontact at release and the
  campaign's truth model call it; the linear model's closed-form closest approach,
  :func:`safesep.physics.closest.closest_approach`, is tested against it). Local minima are the
  roots of g = sum c c' (half the derivative of the squared distance) where g turns from
  negative to positive; g is bracketed on each interval's two halves and refined by Newton
  steps kept inside the bracket (bisection where a step leaves it) to 1e-13 of the interval.
  The window's two edges are candidates, evaluated at the edge itself (where the closest point
  is at the edge, the minimum is the edge's value, never a point outside the window), except a
  window that opens at the release (``release_guard_s``, :func:`guard_after_release_s`): there
  the distance is 0 and grows as |dv1| t, and neither the start nor a root within the one
  release guard (:data:`safesep.constants.RELEASE_GUARD_RAD` of the orbit) is a closest approach.
- the first time below a limit and the nearest crossing of the T-N plane, on the same cubics:
  :mod:`safesep.physics.pathcrossings`.
- :func:`window_fractions`: the fractions of a window with the deployed satellite outside the
  camera's half fields of view, judged at its own along-track distance,
  |atan2(r_R, r_T)| > fov_R or |atan2(r_N, r_T)| > fov_N (r_T -> -r_T for a camera looking
  backwards, ``boresight=-1``), beyond the detection range |r| > range, and either
  (:mod:`safesep.physics.camerafractions`: exact crossings of the margins, to 1e-13 of an interval).
- :func:`trajectory_events`: all of them in one pass over each sample's intervals (an interval
  whose Bernstein hull cannot hold a smaller distance, or fixes every camera margin's sign, is
  settled without root finding).

Accuracy is that of the interpolant: with the truth engine's 32 nodes per revolution (178 s at
515 km; :data:`safesep.truth.fields.NODES_PER_REV`) the R-N minimum is within 0.4 mm and the 3-D
minimum within 6 mm of 256 nodes per revolution, the fractions within 1e-6. The tests compare the
minima with a 1 s scan of the linear model's closed form refined on a 0.1 ms grid, and the
fractions with a brute-force 0.1 s evaluation.

>>> t = np.linspace(0.0, 100.0, 3)
>>> p = np.zeros((3, 1, 3)); v = np.zeros((3, 1, 3))
>>> p[1, 0], v[1, 0] = 3.0 * (t - 42.0), 3.0      # along-track 3 m/s, passing 5 m below at 42 s
>>> p[0, 0] = 5.0
>>> d, tm = trajectory_minimum(t, p, v, 0.0, 100.0, "3d")
>>> round(float(d[0]), 9), round(float(tm[0]), 9)
(5.0, 42.0)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..constants import RELEASE_GUARD_RAD
from .camerafractions import _interval_fractions
from .hermite import _coefs, _d1, _d2, _ev

__all__ = ["trajectory_minimum", "window_fractions", "trajectory_events", "window_events", "MinimumWindow",
           "event_nodes", "guard_after_release_s"]


def guard_after_release_s(n_rad_s):
    """The one release guard in time [s] on an orbit of mean motion ``n_rad_s`` [rad/s]:
    :data:`safesep.constants.RELEASE_GUARD_RAD` / n, the ``release_guard_s`` of a window that
    opens at the release.

    >>> round(guard_after_release_s(1.103173e-3) * 1e3, 4)   # ms, at 515 km
    0.9065
    """
    return RELEASE_GUARD_RAD / float(n_rad_s)

@njit(cache=True, nogil=True)
def _fg(c, comps, s):
    """Squared distance f, g = f'/2 and g' in s of the components ``comps``."""
    f = 0.0
    g = 0.0
    gp = 0.0
    for k in comps:
        x, x1, x2 = _ev(c, k, s), _d1(c, k, s), _d2(c, k, s)
        f += x * x
        g += x * x1
        gp += x1 * x1 + x * x2
    return f, g, gp


@njit(cache=True, nogil=True)
def _refine_min(c, comps, lo, hi, glo, ghi):
    """Root of g in [lo, hi] with g(lo) < 0 <= g(hi): safeguarded Newton; returns (f, s)."""
    x = lo - glo * (hi - lo) / (ghi - glo)
    for _ in range(80):
        f, g, gp = _fg(c, comps, x)
        if g < 0.0:
            lo = x
        else:
            hi = x
        if g == 0.0 or hi - lo <= 1e-13:
            break
        nx = x - g / gp if gp > 0.0 else 0.5 * (lo + hi)
        if not (lo < nx < hi):
            nx = 0.5 * (lo + hi)
        x = nx
    f, g, gp = _fg(c, comps, x)
    return f, x


@njit(cache=True, nogil=True)
def _interval_min(c, comps, low, ta, h, sa, sb, keep_start, t_from, guard, best_f, best_t):
    """Update (best_f, best_t) with the local minima of the squared distance on [sa, sb] of an
    interval (and its start with ``keep_start``); skipped where ``low``, a lower bound of the
    squared distance on the interval, cannot beat best_f."""
    if low >= best_f:
        return best_f, best_t
    f0, g0, _ = _fg(c, comps, sa)
    if keep_start and f0 < best_f:
        best_f, best_t = f0, ta + sa * h
    sm = 0.5 * (sa + sb)
    fm, gm, _ = _fg(c, comps, sm)
    f1, g1, _ = _fg(c, comps, sb)
    for lo, hi, glo, ghi in ((sa, sm, g0, gm), (sm, sb, gm, g1)):
        if glo < 0.0 and ghi >= 0.0:
            f, s = _refine_min(c, comps, lo, hi, glo, ghi)
            tm = ta + s * h
            if (keep_start or tm - t_from > guard) and f < best_f:
                best_f, best_t = f, tm
    return best_f, best_t


@njit(cache=True, nogil=True, inline="always")
def _node_hull_low(p, v, k, i, j, h):
    """Lower bound of |component k| on interval j of sample i from the Bernstein points of its
    cubic Hermite polynomial, p0, p0 + h v0 / 3, p1 - h v1 / 3, p1 (without forming the cubic)."""
    p0, p1 = p[k, i, j], p[k, i, j + 1]
    b1, b2 = p0 + h * v[k, i, j] / 3.0, p1 - h * v[k, i, j + 1] / 3.0
    lo, hi = min(p0, b1, b2, p1), max(p0, b1, b2, p1)
    return 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))


@njit(cache=True, nogil=True)
def _end_value(t, p, v, i, t_to, comps, c):
    """Squared distance at t_to (the window's end, a candidate of every minimum)."""
    j = max(0, min(t.size - 2, np.searchsorted(t, t_to) - 1))
    h = t[j + 1] - t[j]
    _coefs(p, v, i, j, h, c)
    f, _, _ = _fg(c, comps, min(1.0, max(0.0, (t_to - t[j]) / h)))
    return f


@njit(cache=True, nogil=True)
def _events_kernel(t, p, v, win, keep_start, guard, want, w_from, w_to, do_frac, tan_r, tan_n, r2, mins, fracs):
    """One pass over each sample's intervals for K windows of minima at once: on window k,
    ``win[k]`` (t_from, t_to), the R-N and 3-D minima where ``want[k]`` (rn, 3d) says so
    (``mins`` (K, 4, N): d_rn, t_rn, d_3d, t_3d), the window's start a candidate where
    ``keep_start[k]`` and roots within ``guard[k]`` of it left out; and the camera fractions on
    [w_from, w_to] (``fracs`` (3, N)). Each interval's Bernstein bounds are formed once for every
    window, from its nodes, and its cubics only where a bound may beat a window's best (the
    windows' results are those of one window at a time)."""
    n_s, n_t, nk = p.shape[1], t.size, win.shape[0]
    c = np.empty((3, 4))
    q = np.empty(4)
    roots = np.empty(32)
    acc = np.zeros(3)
    bf = np.empty((nk, 2))
    bt = np.empty((nk, 2))
    rn, d3 = np.array([0, 2]), np.array([0, 1, 2])
    span = w_to - w_from
    for i in range(n_s):
        for k in range(nk):
            bf[k, 0] = _end_value(t, p, v, i, win[k, 1], rn, c) if want[k, 0] else 0.0
            bf[k, 1] = _end_value(t, p, v, i, win[k, 1], d3, c) if want[k, 1] else 0.0
            bt[k, 0], bt[k, 1] = win[k, 1], win[k, 1]
        acc[:] = 0.0
        for j in range(n_t - 1):
            ta, tb = t[j], t[j + 1]
            h = tb - ta
            if not h > 0.0:
                continue
            in_min = False
            for k in range(nk):
                if (want[k, 0] or want[k, 1]) and tb > win[k, 0] and ta < win[k, 1]:
                    in_min = True
            in_win = do_frac and tb > w_from and ta < w_to
            if not (in_min or in_win):
                continue
            have_c = in_win
            if in_win:
                _coefs(p, v, i, j, h, c)
            if in_min:  # the bounds from the nodes' Bernstein points; the cubics only where one may beat a best
                low_r, low_n = _node_hull_low(p, v, 0, i, j, h), _node_hull_low(p, v, 2, i, j, h)
                low_rn = low_r * low_r + low_n * low_n
                low_3d = -1.0
                for k in range(nk):
                    m_from, m_to = win[k, 0], win[k, 1]
                    if not (tb > m_from and ta < m_to):
                        continue
                    go_rn = want[k, 0] and low_rn < bf[k, 0]
                    go_3d = False
                    if want[k, 1]:
                        if low_3d < 0.0:
                            low_t = _node_hull_low(p, v, 1, i, j, h)
                            low_3d = low_rn + low_t * low_t
                        go_3d = low_3d < bf[k, 1]
                    if not (go_rn or go_3d):
                        continue
                    if not have_c:
                        _coefs(p, v, i, j, h, c)
                        have_c = True
                    sa = max(0.0, (m_from - ta) / h)
                    sb = min(1.0, (m_to - tb) / h + 1.0)
                    keep = keep_start[k] and ta <= m_from
                    if go_rn:
                        bf[k, 0], bt[k, 0] = _interval_min(c, rn, low_rn, ta, h, sa, sb, keep, m_from, guard[k],
                                                           bf[k, 0], bt[k, 0])
                    if go_3d:
                        bf[k, 1], bt[k, 1] = _interval_min(c, d3, low_3d, ta, h, sa, sb, keep, m_from, guard[k],
                                                           bf[k, 1], bt[k, 1])
            if in_win:
                _interval_fractions(c, q, roots, h, max(0.0, (w_from - ta) / h), min(1.0, (w_to - tb) / h + 1.0),
                                    tan_r, tan_n, r2, acc)
        for k in range(nk):
            mins[k, 0, i], mins[k, 1, i] = math.sqrt(max(bf[k, 0], 0.0)), bt[k, 0]
            mins[k, 2, i], mins[k, 3, i] = math.sqrt(max(bf[k, 1], 0.0)), bt[k, 1]
        if do_frac:
            fracs[0, i], fracs[1, i], fracs[2, i] = acc[0] / span, acc[1] / span, acc[2] / span


def _prepare(t_s, p_m, v_m_s):
    t = np.ascontiguousarray(t_s, dtype=float)
    p = np.asarray(p_m, dtype=float)
    v = np.asarray(v_m_s, dtype=float)
    finite = np.all(np.isfinite(p) & np.isfinite(v), axis=(0, 2))
    if finite.all():  # the usual case: no copy of a contiguous trajectory
        return t, np.ascontiguousarray(p), np.ascontiguousarray(v), finite
    p = np.ascontiguousarray(np.where(finite[None, :, None], p, 0.0))
    v = np.ascontiguousarray(np.where(finite[None, :, None], v, 0.0))
    return t, p, v, finite


def trajectory_minimum(t_s, p_m, v_m_s, t_from_s, t_to_s, components="rn", release_guard_s=None):
    """Minimum distance [m] ``(N,)`` and its time [s] ``(N,)`` for ``t_from_s <= t <= t_to_s``
    of the relative trajectory ``p_m``, ``v_m_s`` ``(3, N, T)`` at nodes ``t_s``: in the R-N
    plane (``components="rn"``, sqrt(r_R^2 + r_N^2), curvilinear RTN) or in 3-D (``"3d"``, any
    Cartesian or curvilinear coordinates). Method in the module docstring (``release_guard_s``
    [s], :func:`guard_after_release_s`: the window opens at the release); NaN where a sample's
    nodes are not finite.

    >>> t = np.linspace(0.0, 1000.0, 11)                # two straight lines 28 m apart at the
    >>> p = np.zeros((3, 1, 11)); v = np.zeros((3, 1, 11))   # window's start, opening at 1 cm/s
    >>> p[2, 0], v[2, 0] = 28.0 + 0.01 * t, 0.01
    >>> d, tm = trajectory_minimum(t, p, v, 300.0, 1000.0, "3d")
    >>> round(float(d[0]), 9), float(tm[0])
    (31.0, 300.0)
    """
    ev = trajectory_events(t_s, p_m, v_m_s, (t_from_s, t_to_s), None, release_guard_s=release_guard_s)
    k = {"rn": "rn", "3d": "d3"}[components]
    return ev[f"{k}_min_m"], ev[f"{k}_min_t_s"]


def trajectory_events(t_s, p_m, v_m_s, min_window_s, camera_window_s, half_fov_r_rad=0.1, half_fov_n_rad=0.1,
                      range_m=1.0, release_guard_s=None, boresight=1.0):
    """All events of a relative trajectory (``p_m``, ``v_m_s`` ``(3, N, T)`` curvilinear RTN at
    nodes ``t_s``) in one pass: the R-N and 3-D minima with their times on ``min_window_s``
    (t_from, t_to) [s] (``rn_min_m``, ``rn_min_t_s``, ``d3_min_m``, ``d3_min_t_s``) and, with a
    ``camera_window_s`` (t_from, t_to), the fractions ``cam_fov_out_frac``,
    ``cam_range_out_frac``, ``cam_out_frac`` (:func:`window_fractions`; the camera looks along
    ``boresight`` (+1 or -1) times T). Dict of ``(N,)``."""
    windows = [] if min_window_s is None else [MinimumWindow(*min_window_s, release_guard_s)]
    mins, cam = window_events(t_s, p_m, v_m_s, windows, camera_window_s, half_fov_r_rad, half_fov_n_rad, range_m,
                              boresight)
    return (mins[0] if windows else {}) | cam


class MinimumWindow(NamedTuple):
    """A window of minima for :func:`window_events`: [t_from_s, t_to_s] [s], the release guard
    [s] (:func:`guard_after_release_s`: the window opens at the release, its start and the roots
    within the guard are no closest approach; None: its start is a candidate) and the
    components whose minima are wanted ("rn", "3d" or both)."""

    t_from_s: float
    t_to_s: float
    release_guard_s: float | None = None
    components: tuple = ("rn", "3d")


def window_events(t_s, p_m, v_m_s, windows, camera_window_s=None, half_fov_r_rad=0.1, half_fov_n_rad=0.1,
                  range_m=1.0, boresight=1.0):
    """The minima on each of several windows (:class:`MinimumWindow`) and the camera fractions
    of one relative trajectory (as :func:`trajectory_events`) in ONE pass over its intervals:
    ``(minima, camera)``, ``minima`` a list of dicts per window (``rn_min_m``, ``rn_min_t_s``
    and/or ``d3_min_m``, ``d3_min_t_s`` by its components), ``camera`` the fractions' dict
    (empty without ``camera_window_s``). Each window's result is the one it has alone.

    >>> t = np.linspace(0.0, 100.0, 3)
    >>> p = np.zeros((3, 1, 3)); v = np.zeros((3, 1, 3))
    >>> p[1, 0], v[1, 0] = 3.0 * (t - 42.0), 3.0          # along-track 3 m/s, 5 m below at 42 s
    >>> p[0, 0] = 5.0
    >>> wins = [MinimumWindow(0.0, 100.0), MinimumWindow(50.0, 100.0, None, ("3d",))]   # the second: from 50 s
    >>> (a, b), _ = window_events(t, p, v, wins)
    >>> round(float(a["d3_min_m"][0]), 9), round(float(b["d3_min_m"][0]), 9), sorted(b)
    (5.0, 24.515301344, ['d3_min_m', 'd3_min_t_s'])
    """
    t, p, v, finite = _prepare(t_s, p_m, v_m_s)
    n, nk = p.shape[1], len(windows)
    mins, fracs = np.full((nk, 4, n), np.nan), np.full((3, n), np.nan)
    do_frac = camera_window_s is not None
    w0, w1 = (float(x) for x in (camera_window_s if do_frac else (0.0, 1.0)))
    if do_frac and not w1 > w0:
        raise ValueError("trajectory_events: the camera window must end after it starts")
    win = np.array([[float(w.t_from_s), float(w.t_to_s)] for w in windows], dtype=float).reshape(nk, 2)
    keep = np.array([w.release_guard_s is None for w in windows], dtype=np.bool_)
    guard = np.array([-math.inf if w.release_guard_s is None else float(w.release_guard_s) for w in windows])
    want = np.array([["rn" in w.components, "3d" in w.components] for w in windows], dtype=np.bool_).reshape(nk, 2)
    sign = 1.0 if boresight >= 0.0 else -1.0  # margins sign * tan(fov) * r_T -+ r_R: the same cubics
    _events_kernel(t, p, v, win, keep, guard, want, w0, w1, do_frac, sign * math.tan(half_fov_r_rad),
                   sign * math.tan(half_fov_n_rad), float(range_m) ** 2, mins, fracs)
    out = []
    for k, w in enumerate(windows):
        names = (("rn_min_m", 0), ("rn_min_t_s", 1)) * ("rn" in w.components) + \
            (("d3_min_m", 2), ("d3_min_t_s", 3)) * ("3d" in w.components)
        out.append({name: np.where(finite, mins[k, row], np.nan) for name, row in names})
    cam = {}
    if do_frac:
        for k, name in enumerate(("cam_fov_out_frac", "cam_range_out_frac", "cam_out_frac")):
            cam[name] = np.where(finite, fracs[k], np.nan)
    return out, cam


# ----------------------------------------------------------------------------------------
# Fractions of a window.

def window_fractions(t_s, p_m, v_m_s, t_from_s, t_to_s, half_fov_r_rad, half_fov_n_rad, range_m, boresight=1.0):
    """Fractions ``(3, N)`` of the window ``t_from_s .. t_to_s`` [s] with the deployed satellite
    outside the camera's half fields of view (row 0), beyond ``range_m`` (row 1) and either
    (row 2), for the relative trajectory ``p_m``, ``v_m_s`` ``(3, N, T)`` (curvilinear RTN) at
    nodes ``t_s`` (method in the module docstring). NaN where a sample is not finite.

    >>> t = np.array([0.0, 50.0, 100.0])
    >>> p = np.zeros((3, 1, 3)); v = np.zeros((3, 1, 3))
    >>> p[1, 0], v[1, 0] = 5000.0 + 100.0 * t, 100.0        # 5 km -> 15 km along-track
    >>> window_fractions(t, p, v, 0.0, 100.0, 0.1, 0.1, 10e3)[:, 0].round(12).tolist()
    [0.0, 0.5, 0.5]
    """
    ev = trajectory_events(t_s, p_m, v_m_s, None, (t_from_s, t_to_s), half_fov_r_rad, half_fov_n_rad, range_m,
                           boresight=boresight)
    return np.stack([ev["cam_fov_out_frac"], ev["cam_range_out_frac"], ev["cam_out_frac"]])


def event_nodes(t2_s, te24_s, period_s, nodes_per_rev=64):
    """Nodes [s from the release] of a trajectory for these events: a uniform grid (at most a
    revolution / ``nodes_per_rev`` apart) from 0 to E24 (``te24_s``) with burn 2 (``t2_s``)
    and E24 as nodes, and a node 1 ms before burn 2 (the state just before it, so that no
    interval holds the burn).

    >>> event_nodes(100.0, 300.0, 6400.0)[[0, -3, -2, -1]].round(3).tolist()
    [0.0, 100.0, 200.0, 300.0]
    """
    h = period_s / nodes_per_rev
    before = np.linspace(0.0, t2_s, max(2, int(math.ceil(t2_s / h)) + 1))
    after = np.linspace(t2_s, te24_s, max(2, int(math.ceil((te24_s - t2_s) / h)) + 1))
    pre = t2_s - 1e-3
    return np.concatenate([before[:-1][before[:-1] < pre], [pre], after])
