"""Crossings along a relative trajectory, on the piecewise cubic Hermite trajectory of
:mod:`safesep.physics.pathevents` (the same nodes, cubics and root finding):

- :func:`first_below`: the first time on a window at which the distance falls below a limit
  (the root of the squared distance minus the limit's square, bracketed as the minima are), with
  the position there.
- :func:`nearest_tn_crossing`: the crossing of the T-N plane (the roots of the cubic r_R, each
  interval's sign changes in monotone pieces) nearest to the carrier in that plane (Figure 9).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .camerafractions import _cubic_roots
from .hermite import _coefs, _ev, _hull_abs_low
from .pathevents import _fg, _prepare, _refine_min, guard_after_release_s  # noqa: F401 (the doctest's guard)

__all__ = ["first_below", "nearest_tn_crossing"]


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
