"""The drift ladder of a release sequence at a sigma level (issue 34): each satellite's along-track
ejection speed x [m/s] such that every two neighbours are separable at the identification time
by k standard deviations of their separation under the dispersions
(:mod:`safesep.campaign.separation`).

A satellite b released at t_b with the along-track part dv_T = sign x of its ejection (and the
rest of its speed cross-track) is, at the identification time, at the mean along-track position
A_b = A0_b + g_b sign x (A0_b: its position with no ejection, the drag of the stage before its
release and its own after; g_b = dA_b / d dv_T = -3 (t_id - t_b), Eqs. 2-3), outward on its side
y_b = -sign A_b = -sign A0_b + 3 (t_id - t_b) x. Its own variance, of its executed impulse
(Eq. 23, flown at the slowest speed its dispenser allows, s = clip(x, lo, hi): the attitude error
acts on the whole speed), is

    g_b^2 (sigma_f^2 x^2 + sigma_att^2 (s^2 - x^2)) + g_R^2 sigma_att^2 s^2

and the rest of a pair's variance (the drag scales and the stage's burns) is the exact
|r_j - r_i|^2 of :func:`safesep.campaign.separation.pair_separation`. Each side's ladder starts at
the stage (rung 0) and goes outward, the satellites ordered by the fastest speed their
dispensers offer (then the slowest: the slow springs near the stage, where their attitude error
is smallest, the fast ones at the top, where only they reach); each rung takes the smallest x
with y_b - y_prev >= separability_m + k sqrt(var_prev + var_b + |r_b - r_prev|^2). The level k is
the largest in [0, :data:`K_MAX`] at which every satellite's x stays within its dispenser
(:func:`best_level`, bisection): the design's level, max-min over the neighbours.

>>> import numpy as np
>>> lad = Ladder(np.zeros(3), np.array([-3e5, -3e5]), np.zeros(2), np.zeros((3, 1)), np.array([0.5, 0.5]),
...              np.array([2.0, 2.0]), np.zeros(2), np.array([0.02, 0.02]), np.array([0.0, 0.0]),
...              ((-1.0, (0, 1)),), 2000.0, np.zeros(2), 0.0)
>>> x, ok = place(lad, 3.0)  # 3e5 x0 = 2000 + 3 (6000 x0); 3e5 (x1 - x0) = 2000 + 3 (6000 |(x0, x1)|)
>>> [round(float(v), 4) for v in x], bool(ok.all())
([0.0071, 0.0147], True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from numba import njit

from .separation import body_along_track, input_covariance, whitened

__all__ = ["K_MAX", "Ladder", "ladder_of", "side_assignment", "place", "best_level", "fitting_count", "speed_of",
           "all_fit", "largest_error", "ERROR_STEPS", "x_min_of"]

#: The largest level the ladder is built at [-] (beyond it the satellites spread to their fastest
#: springs for no gain: far tails of a linearised Gaussian).
K_MAX = 12.0
#: Bisection steps of x within a rung and of the level.
X_STEPS = 50
K_STEPS = 40
#: Bisection steps of :func:`largest_error` (relative resolution 2^-30 of the error now).
ERROR_STEPS = 30


@dataclass(frozen=True)
class Ladder:
    """The ladder's data for one schedule of release times: per body the position A0 [m] (N + 1,)
    without ejection (module text; the stage's is its own), per satellite g_T and g_R [s] (N,),
    per body the rest of its whitened row r (N + 1, M) [m], per satellite the speeds [m/s] lo, hi
    and the smallest along-track part x_min the cone allows, sigma_f [-] and sigma_att [rad]; the
    sides ((sign of dv_T, satellites from the stage outward), ...) and separability_m [m]."""

    a0_m: np.ndarray
    g_t_s: np.ndarray
    g_r_s: np.ndarray
    rest_m: np.ndarray
    lo_m_s: np.ndarray
    hi_m_s: np.ndarray
    x_min_m_s: np.ndarray
    sigma_f: np.ndarray
    sigma_att_rad: np.ndarray
    sides: tuple
    separability_m: float
    rest_diff_m2: np.ndarray  # (N,) each rung's |r_b - r_prev|^2, its predecessor on its side
    cross_m_s: float


def side_assignment(ranges, signs):
    """((sign, satellites from the stage outward), ...): satellites ordered by their fastest speed,
    then their slowest (``ranges`` (N, 2) [m/s]), dealt to the ``signs`` in turn."""
    order = np.lexsort((np.arange(len(ranges)), ranges[:, 0], ranges[:, 1]))
    return tuple((float(sg), tuple(int(j) for j in order[k::len(signs)])) for k, sg in enumerate(signs))


def ladder_of(trial, ranges, sides, max_off_axis_deg, x_floor_m_s=0.0, cross_m_s=0.0):
    """The :class:`Ladder` of campaign ``trial`` (its release times; its impulses only to take them
    out of A0), speed ranges (N, 2) [m/s], :func:`side_assignment` ``sides``, the cone's half angle
    [deg], the smallest along-track part [m/s] and the cross-track speed [m/s] each ejection keeps."""
    mu, g = body_along_track(trial)
    blocks, drag_var = input_covariance(trial)
    rest = whitened(g, blocks, drag_var)
    n = len(trial.sats)
    dv = np.asarray(trial.plan.dv_rtn_m_s, dtype=float).reshape(-1, 3)
    own = np.array([g[j + 1, 3 * j:3 * j + 3] for j in range(n)]).reshape(-1, 3)
    for j in range(n):
        rest[j + 1, 3 * j:3 * j + 3] = 0.0
    a0 = mu.copy()
    a0[1:] -= np.sum(own * dv, axis=1)
    sat_sig, _ = trial.sigmas()
    dr = np.zeros(n)
    for _, sats in sides:
        prev = 0
        for j in sats:
            dr[j] = float(np.sum(np.square(rest[j + 1] - rest[prev])))
            prev = j + 1
    x_min = x_min_of(ranges, max_off_axis_deg, x_floor_m_s)
    return Ladder(a0, own[:, 1], own[:, 0], rest, ranges[:, 0].copy(), ranges[:, 1].copy(), x_min,
                  np.array([s[0] for s in sat_sig]), np.array([s[1] for s in sat_sig]), tuple(sides),
                  float(trial.separability_m()), dr, float(cross_m_s))


def x_min_of(ranges, max_off_axis_deg, x_floor_m_s):
    """Per satellite the smallest along-track part [m/s] (N,): its slowest speed's along-track part at
    the cone's edge (``ranges`` (N, 2) [m/s], half angle [deg]), at least ``x_floor_m_s``, at most its fastest."""
    cos_lim = math.cos(math.radians(max_off_axis_deg)) if max_off_axis_deg < 90.0 else 0.0
    return np.minimum(np.maximum(ranges[:, 0] * cos_lim, x_floor_m_s), ranges[:, 1])


def speed_of(lad, j, x):
    """The spring speed [m/s] of satellite j with along-track part x (module text)."""
    return _speed(x, lad.lo_m_s[j], lad.hi_m_s[j], lad.cross_m_s)


@njit(cache=True, nogil=True, inline="always")
def _speed(x, lo, hi, cross):
    return min(max(math.sqrt(x * x + cross * cross), lo), hi)


@njit(cache=True, nogil=True, inline="always")
def _own_var(x, lo, hi, cross, g_t, g_r, sf, sa):
    s = _speed(x, lo, hi, cross)
    att = sa * sa
    return g_t * g_t * (sf * sf * x * x + att * max(s * s - x * x, 0.0)) + g_r * g_r * att * s * s


@njit(cache=True, nogil=True, inline="always")
def _gap(xj, j, base, y_prev, var_prev, dr, k, sep, lo, hi, cross, g_t, g_r, sf, sa):
    return base - g_t[j] * xj - y_prev - sep - k * math.sqrt(
        _own_var(xj, lo[j], hi[j], cross, g_t[j], g_r[j], sf[j], sa[j]) + var_prev + dr)


@njit(cache=True, nogil=True)
def _place(a0, g_t, g_r, lo, hi, x_min, sf, sa, cross, seq, signs, starts, dr, sep, k, x, ok):
    """:func:`place` on arrays: ``seq`` the satellites side after side from the stage outward,
    side m from ``starts[m]`` to ``starts[m + 1]`` with sign ``signs[m]``, ``dr`` (N,) each rung's
    |r_b - r_prev|^2 [m^2]."""
    for m in range(signs.size):
        sign = signs[m]
        var_prev, y_prev = 0.0, -sign * a0[0]
        for q in range(starts[m], starts[m + 1]):
            j = seq[q]
            base = -sign * a0[j + 1]
            a, b = x_min[j], hi[j]
            ok[j] = True
            if _gap(b, j, base, y_prev, var_prev, dr[j], k, sep, lo, hi, cross, g_t, g_r, sf, sa) < 0.0:
                xj = b
                ok[j] = False
            elif _gap(a, j, base, y_prev, var_prev, dr[j], k, sep, lo, hi, cross, g_t, g_r, sf, sa) >= 0.0:
                xj = a
            else:
                for _ in range(X_STEPS):
                    mid = 0.5 * (a + b)
                    if _gap(mid, j, base, y_prev, var_prev, dr[j], k, sep, lo, hi, cross, g_t, g_r, sf, sa) >= 0.0:
                        b = mid
                    else:
                        a = mid
                xj = b
            x[j] = xj
            var_prev = _own_var(xj, lo[j], hi[j], cross, g_t[j], g_r[j], sf[j], sa[j])
            y_prev = base - g_t[j] * xj


def place(lad, k):
    """Each satellite's along-track part x [m/s] (N,) on the ladder at level ``k`` and whether it
    fits (N,) bool (a satellite that does not is put at its fastest and the rung above builds on it)."""
    n = lad.lo_m_s.size
    x, ok = np.zeros(n), np.ones(n, dtype=bool)
    seq = np.array([j for _, sats in lad.sides for j in sats], dtype=np.int64)
    starts = np.cumsum([0] + [len(sats) for _, sats in lad.sides]).astype(np.int64)
    signs = np.array([sg for sg, _ in lad.sides], dtype=float)
    _place(lad.a0_m, lad.g_t_s, lad.g_r_s, lad.lo_m_s, lad.hi_m_s, lad.x_min_m_s, lad.sigma_f, lad.sigma_att_rad,
           float(lad.cross_m_s), seq, signs, starts, lad.rest_diff_m2, float(lad.separability_m), float(k), x, ok)
    return x, ok


def best_level(lad, k_max=K_MAX):
    """The largest level k [-] in [0, ``k_max``] at which every satellite fits, and :func:`place`'s
    (x, ok) there (k = 0 and some not fitting: the dispensers cannot separate them even nominally)."""
    x, ok = place(lad, 0.0)
    if not ok.all():
        return 0.0, x, ok
    top = place(lad, k_max)
    if top[1].all():
        return float(k_max), top[0], top[1]
    lo, hi = 0.0, float(k_max)
    for _ in range(K_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if place(lad, mid)[1].all() else (lo, mid)
    x, ok = place(lad, lo)
    return lo, x, ok


def fitting_count(lad, k):
    """How many satellites the ladder holds at level ``k``: on each side those below the first that
    does not fit."""
    _, ok = place(lad, k)
    total = 0
    for _, sats in lad.sides:
        flags = [bool(ok[j]) for j in sats]
        total += flags.index(False) if False in flags else len(flags)
    return total


def all_fit(lad, k):
    """Whether every satellite fits the ladder at level ``k`` (:func:`place`)."""
    return bool(place(lad, k)[1].all())


def largest_error(make, now, k):
    """The largest error e in [0, ``now``] at which ``make(e)``, a :class:`Ladder`, holds every
    satellite at level ``k`` (bisection, :data:`ERROR_STEPS`; the ladder's variances grow with the
    error, so the fit is monotone in it): ``now`` if it fits as now, None if not even at 0.

    >>> import numpy as np, dataclasses
    >>> lad = Ladder(np.zeros(3), np.array([-3e5, -3e5]), np.zeros(2), np.zeros((3, 1)), np.array([0.5, 0.5]),
    ...              np.array([0.014, 0.014]), np.zeros(2), np.array([0.02, 0.02]), np.array([0.0, 0.0]),
    ...              ((-1.0, (0, 1)),), 2000.0, np.zeros(2), 0.0)
    >>> e = largest_error(lambda f: dataclasses.replace(lad, sigma_f=np.full(2, f)), 0.02, 3.0)
    >>> round(e, 5), [all_fit(dataclasses.replace(lad, sigma_f=np.full(2, f)), 3.0) for f in (e, 1.01 * e)]
    (0.00989, [True, False])
    """
    if all_fit(make(now), k):
        return float(now)
    if not all_fit(make(0.0), k):
        return None
    lo, hi = 0.0, float(now)
    for _ in range(ERROR_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if all_fit(make(mid), k) else (lo, mid)
    return lo
