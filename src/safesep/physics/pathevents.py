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
- :func:`first_below`: the first time on a window at which the distance falls below a limit
  (the root of the squared distance minus the limit's square, bracketed as the minima are), with
  the position there.
- :func:`nearest_tn_crossing`: the crossing of the T-N plane (the roots of the cubic r_R, each
  interval's sign changes in monotone pieces) nearest to the carrier in that plane (Figure 9).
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

import numpy as np
from numba import njit

from ..constants import RELEASE_GUARD_RAD
from .camerafractions import _cubic_roots, _interval_fractions
from .hermite import _coefs, _d1, _d2, _ev, _hull_abs_low

__all__ = ["trajectory_minimum", "window_fractions", "trajectory_events", "event_nodes", "first_below",
           "nearest_tn_crossing", "guard_after_release_s"]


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


@njit(cache=True, nogil=True)
def _end_value(t, p, v, i, t_to, comps, c):
    """Squared distance at t_to (the window's end, a candidate of every minimum)."""
    j = max(0, min(t.size - 2, np.searchsorted(t, t_to) - 1))
    h = t[j + 1] - t[j]
    _coefs(p, v, i, j, h, c)
    f, _, _ = _fg(c, comps, min(1.0, max(0.0, (t_to - t[j]) / h)))
    return f


@njit(cache=True, nogil=True)
def _events_kernel(t, p, v, m_from, m_to, do_min, include_start, guard, w_from, w_to, do_frac, tan_r, tan_n,
                   r2, mins, fracs):
    """One pass over each sample's intervals: the R-N and 3-D minima on [m_from, m_to]
    (``mins`` (4, N): d_rn, t_rn, d_3d, t_3d) and the camera fractions on [w_from, w_to]
    (``fracs`` (3, N))."""
    n_s, n_t = p.shape[1], t.size
    c = np.empty((3, 4))
    q = np.empty(4)
    roots = np.empty(32)
    acc = np.zeros(3)
    rn, d3 = np.array([0, 2]), np.array([0, 1, 2])
    span = w_to - w_from
    for i in range(n_s):
        bf_rn = _end_value(t, p, v, i, m_to, rn, c) if do_min else 0.0
        bf_3d = _end_value(t, p, v, i, m_to, d3, c) if do_min else 0.0
        bt_rn, bt_3d = m_to, m_to
        acc[:] = 0.0
        for j in range(n_t - 1):
            ta, tb = t[j], t[j + 1]
            h = tb - ta
            in_min = do_min and tb > m_from and ta < m_to and h > 0.0
            in_win = do_frac and tb > w_from and ta < w_to and h > 0.0
            if not (in_min or in_win):
                continue
            _coefs(p, v, i, j, h, c)
            if in_min:
                sa = max(0.0, (m_from - ta) / h)
                sb = min(1.0, (m_to - tb) / h + 1.0)
                keep = include_start and ta <= m_from
                low_r, low_t, low_n = _hull_abs_low(c, 0), _hull_abs_low(c, 1), _hull_abs_low(c, 2)
                low_rn = low_r * low_r + low_n * low_n
                bf_rn, bt_rn = _interval_min(c, rn, low_rn, ta, h, sa, sb, keep, m_from, guard, bf_rn, bt_rn)
                bf_3d, bt_3d = _interval_min(c, d3, low_rn + low_t * low_t, ta, h, sa, sb, keep, m_from, guard, bf_3d,
                                             bt_3d)
            if in_win:
                _interval_fractions(c, q, roots, h, max(0.0, (w_from - ta) / h), min(1.0, (w_to - tb) / h + 1.0),
                                    tan_r, tan_n, r2, acc)
        mins[0, i], mins[1, i] = math.sqrt(max(bf_rn, 0.0)), bt_rn
        mins[2, i], mins[3, i] = math.sqrt(max(bf_3d, 0.0)), bt_3d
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
    t, p, v, finite = _prepare(t_s, p_m, v_m_s)
    n = p.shape[1]
    mins, fracs = np.full((4, n), np.nan), np.full((3, n), np.nan)
    do_min, do_frac = min_window_s is not None, camera_window_s is not None
    m0, m1 = (float(x) for x in (min_window_s if do_min else (0.0, 1.0)))
    w0, w1 = (float(x) for x in (camera_window_s if do_frac else (0.0, 1.0)))
    if do_frac and not w1 > w0:
        raise ValueError("trajectory_events: the camera window must end after it starts")
    sign = 1.0 if boresight >= 0.0 else -1.0  # margins sign * tan(fov) * r_T -+ r_R: the same cubics
    include_start = release_guard_s is None  # else the window opens at the release: its start is no minimum
    guard = -math.inf if include_start else float(release_guard_s)
    _events_kernel(t, p, v, m0, m1, do_min, include_start, guard, w0, w1, do_frac,
                   sign * math.tan(half_fov_r_rad), sign * math.tan(half_fov_n_rad), float(range_m) ** 2, mins, fracs)
    out = {}
    if do_min:
        for k, name in enumerate(("rn_min_m", "rn_min_t_s", "d3_min_m", "d3_min_t_s")):
            out[name] = np.where(finite, mins[k], np.nan)
    if do_frac:
        for k, name in enumerate(("cam_fov_out_frac", "cam_range_out_frac", "cam_out_frac")):
            out[name] = np.where(finite, fracs[k], np.nan)
    return out


# ----------------------------------------------------------------------------------------
# The first time below a limit, and the nearest T-N crossing.

@njit(cache=True, nogil=True)
def _refine_level(c, comps, lo, hi, level):
    """Root of f - level in [lo, hi] with f(lo) >= level > f(hi): safeguarded Newton (f' = 2 g)."""
    x = 0.5 * (lo + hi)
    for _ in range(80):
        f, g, _ = _fg(c, comps, x)
        if f >= level:
            lo = x
        else:
            hi = x
        if hi - lo <= 1e-13:
            break
        nx = x - (f - level) / (2.0 * g) if g < 0.0 else 0.5 * (lo + hi)
        if not (lo < nx < hi):
            nx = 0.5 * (lo + hi)
        x = nx
    return hi


@njit(cache=True, nogil=True)
def _interval_below(c, comps, sa, sb, level):
    """First s in [sa, sb] where the squared distance of ``comps`` is below ``level``, or -1."""
    f0, g0, _ = _fg(c, comps, sa)
    if f0 < level:
        return sa
    sm = 0.5 * (sa + sb)
    for lo, hi in ((sa, sm), (sm, sb)):
        _, glo, _ = _fg(c, comps, lo)
        fhi, ghi, _ = _fg(c, comps, hi)
        if fhi < level:
            return _refine_level(c, comps, lo, hi, level)
        if glo < 0.0 and ghi >= 0.0:  # a local minimum inside: below the level there?
            fm, sm_ = _refine_min(c, comps, lo, hi, glo, ghi)
            if fm < level:
                return _refine_level(c, comps, lo, sm_, level)
    return -1.0


@njit(cache=True, nogil=True)
def _below_kernel(t, p, v, t_from, t_to, comps, levels, out):
    """Per sample the first time in [t_from, t_to] with the squared distance below its
    ``levels[i]`` and the position there: ``out`` (4, N) = t, r_R, r_T, r_N (left NaN where never)."""
    n_s, n_t = p.shape[1], t.size
    c = np.empty((3, 4))
    for i in range(n_s):
        level = levels[i]
        for j in range(n_t - 1):
            ta, tb = t[j], t[j + 1]
            h = tb - ta
            if not (tb >= t_from and ta <= t_to and h > 0.0):
                continue
            _coefs(p, v, i, j, h, c)
            low = 0.0  # a lower bound of the squared distance on the interval (Bernstein hulls)
            for k in comps:
                x = _hull_abs_low(c, k)
                low += x * x
            sa, sb = max(0.0, (t_from - ta) / h), min(1.0, (t_to - ta) / h)
            if low >= level or sb < sa:
                continue
            s = _interval_below(c, comps, sa, sb, level)
            if s >= 0.0:
                out[0, i] = ta + s * h
                for k in range(3):
                    out[1 + k, i] = _ev(c, k, s)
                break


def first_below(t_s, p_m, v_m_s, t_from_s, t_to_s, limit_m, components="rn"):
    """The first time [s] ``(N,)`` in ``t_from_s <= t <= t_to_s`` at which the distance of the
    relative trajectory ``p_m``, ``v_m_s`` ``(3, N, T)`` at nodes ``t_s`` falls below ``limit_m``
    (``(N,)`` or one value; R-N, ``components="rn"``, or ``"3d"``), ``t_from_s`` itself where it
    is below there, and
    the position [m] ``(3, N)`` at that time: on the trajectory's Hermite cubics (a root of the
    squared distance minus limit^2, bracketed on each interval's halves and by its local minima,
    as :func:`trajectory_minimum`). NaN where it never does or a sample is not finite.

    >>> t = np.linspace(0.0, 100.0, 3)
    >>> p = np.zeros((3, 1, 3)); v = np.zeros((3, 1, 3))
    >>> p[0, 0], v[0, 0] = 200.0 - 2.0 * t, -2.0          # r_R closing at 2 m/s from 200 m
    >>> tb, pos = first_below(t, p, v, 0.0, 100.0, 150.0)
    >>> round(float(tb[0]), 9), round(float(pos[0, 0]), 9)
    (25.0, 150.0)
    """
    t, p, v, finite = _prepare(t_s, p_m, v_m_s)
    out = np.full((4, p.shape[1]), np.nan)
    comps = np.array({"rn": [0, 2], "3d": [0, 1, 2]}[components])
    levels = np.ascontiguousarray(np.broadcast_to(np.asarray(limit_m, dtype=float) ** 2, finite.shape))
    _below_kernel(t, p, v, float(t_from_s), float(t_to_s), comps, levels, out)
    out[:, ~finite] = np.nan
    return out[0], out[1:]


@njit(cache=True, nogil=True)
def _crossing_kernel(t, p, v, t_from, t_to, guard, out):
    """Per sample the crossing of r_R = 0 in (t_from + guard, t_to] nearest to the carrier in
    the T-N plane: ``out`` (2, N) = |r_T| and its time (left NaN where there is none)."""
    n_s, n_t = p.shape[1], t.size
    c = np.empty((3, 4))
    q = np.empty(4)
    roots = np.empty(4)
    for i in range(n_s):
        best = np.inf
        for j in range(n_t - 1):
            ta, tb = t[j], t[j + 1]
            h = tb - ta
            if not (tb > t_from and ta < t_to and h > 0.0):
                continue
            _coefs(p, v, i, j, h, c)
            for k in range(4):
                q[k] = c[0, k]
            n = _cubic_roots(q, max(0.0, (t_from - ta) / h), min(1.0, (t_to - ta) / h), roots, 0)
            for m in range(n):
                s = roots[m]
                if ta + s * h - t_from <= guard:
                    continue
                rt, rn = _ev(c, 1, s), _ev(c, 2, s)
                d = rt * rt + rn * rn
                if d < best:
                    best = d
                    out[0, i], out[1, i] = abs(rt), ta + s * h


def nearest_tn_crossing(t_s, p_m, v_m_s, t_from_s, t_to_s, release_guard_s=0.0):
    """Along-track distance |r_T| [m] ``(N,)`` at the crossing of the T-N plane (r_R = 0) nearest
    to the carrier in that plane for ``t_from_s < t <= t_to_s`` (Figure 9), and its time [s]
    ``(N,)``, on the Hermite cubics of the curvilinear relative trajectory ``p_m``, ``v_m_s``
    ``(3, N, T)`` at nodes ``t_s``. Crossings within ``release_guard_s`` [s] of ``t_from_s`` are
    left out (a window that opens at the release, where r_R = 0: :func:`guard_after_release_s`).
    NaN where r_R keeps its sign (no crossing: a property of the trajectory, not a failure) or a
    sample is not finite.

    >>> t = np.linspace(0.0, 100.0, 3)
    >>> p = np.zeros((3, 1, 3)); v = np.zeros((3, 1, 3))
    >>> p[0, 0], v[0, 0] = 30.0 - t, -1.0                 # r_R through 0 at 30 s, r_T = 2800 m
    >>> p[1, 0] = 2800.0
    >>> d, tc = nearest_tn_crossing(t, p, v, 0.0, 100.0, guard_after_release_s(1.1e-3))
    >>> round(float(d[0]), 9), round(float(tc[0]), 9)
    (2800.0, 30.0)
    """
    t, p, v, finite = _prepare(t_s, p_m, v_m_s)
    out = np.full((2, p.shape[1]), np.nan)
    _crossing_kernel(t, p, v, float(t_from_s), float(t_to_s), float(release_guard_s), out)
    out[:, ~finite] = np.nan
    return out[0], out[1]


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
