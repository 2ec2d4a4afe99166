"""Safety metrics, vectorised over samples: minimum R-N distance Eq. (26), the along-track
distance at the nearest crossing of the T-N plane before the second maneuver (Figure 9),
and the camera field-of-view and radar-separability checks of Table 1.

Dimensional ROE ``(6, ...)`` [m]; results have the trailing shape ``...``. Bad samples give
NaN and a :mod:`safesep.status` code, never an exception.

>>> import numpy as np
>>> aroe = np.array([0.0, 8000.0, -590.0 * np.cos(1.0), -590.0 * np.sin(1.0),
...                  400.0 * np.cos(1.0), 400.0 * np.sin(1.0)])
>>> float(min_rn_distance(aroe).round(6))
400.0
"""

import numpy as np

from . import status

__all__ = ["min_rn_terms", "min_rn_distance", "nearest_tn_crossing", "within_camera_fov", "radar_separable"]


def min_rn_terms(adex_m, adey_m, adix_m, adiy_m):
    """Eq. (26) in parts: the numerator sqrt(2) |de . di| [m^2] and the squared denominator
    de^2 + di^2 + |de + di| |de - di| [m^2] (dimensional); the distance is their ratio
    numerator / sqrt(denominator). Plain arithmetic on scalars or arrays: the compiled
    kernel compiles this same function."""
    dot = adex_m * adix_m + adey_m * adiy_m
    de2 = adex_m * adex_m + adey_m * adey_m
    di2 = adix_m * adix_m + adiy_m * adiy_m
    plus = np.sqrt(np.maximum(de2 + di2 + 2.0 * dot, 0.0))
    minus = np.sqrt(np.maximum(de2 + di2 - 2.0 * dot, 0.0))
    return np.sqrt(2.0) * np.abs(dot), de2 + di2 + plus * minus


def min_rn_distance(aroe_m):
    """Eq. (26): minimum distance [m] in the R-N plane for a da = 0,

    d = sqrt(2) |de . di| / (de^2 + di^2 + |de + di| |de - di|)^(1/2)  (all dimensional),

    from :func:`min_rn_terms`. NaN where de = di = 0 (undefined) or an input is not finite.
    """
    _, _, dex, dey, dix, diy = np.asarray(aroe_m, dtype=float)
    finite = np.isfinite(dex) & np.isfinite(dey) & np.isfinite(dix) & np.isfinite(diy)
    dex, dey, dix, diy = (np.where(finite, x, 0.0) for x in (dex, dey, dix, diy))
    num, den2 = min_rn_terms(dex, dey, dix, diy)
    ok = finite & (den2 > 0.0)
    den = np.sqrt(den2)
    return np.divide(num, den, out=np.full(np.shape(den), np.nan), where=ok)[()]


def nearest_tn_crossing(aroe1_m, u1_rad, u2_rad, drag_scale_m=0.0, u0_rad=None, newton_steps=8):
    """Along-track distance at the nearest crossing of the T-N plane (r_R = 0) between the
    separation ``u1_rad`` and the second maneuver ``u2_rad`` (Figure 9).

    ``aroe1_m`` are the ROE [m] right after the separation impulse at u1 (position zero).
    Differential drag from ``u0_rad`` (default u1) with scale ``drag_scale_m`` (Eqs. 24-25)
    is included. Every crossing r_R(u) = 0 in (u1, u2] is found (analytically without drag,
    refined by Newton with it; a root that does not converge is dropped: near a grazing
    return drag can lift the orbit off the plane) and the one nearest the carrier in the T-N
    plane is kept.

    Returns a dict of arrays: ``rt_m`` (|r_T| there [m]), ``rn_m`` (r_N there [m]),
    ``u_rad`` (where) and ``status`` (:data:`status.NO_CROSSING` if none).

    Without drag the crossing one revolution after the release has r_T = -3 pi a da1:

    >>> import numpy as np
    >>> from safesep.impulses import impulse_roe_change
    >>> u1 = np.radians(88.0)
    >>> d1 = impulse_roe_change(np.array([-1.329250, -0.162718, 0.441269]), u1, 1.103173e-3)
    >>> round(float(nearest_tn_crossing(d1, u1, u1 + 3 * np.pi)["rt_m"]), 1)
    2780.3
    """
    aroe = np.asarray(aroe1_m, dtype=float)
    da, dl, dex, dey, dix, diy = aroe
    u1 = float(u1_rad)
    u0 = u1 if u0_rad is None else float(u0_rad)
    c = np.asarray(drag_scale_m, dtype=float)
    shape = np.broadcast_shapes(da.shape, c.shape)
    da, dl, dex, dey, dix, diy, c = (np.broadcast_to(x, shape) for x in (da, dl, dex, dey, dix, diy, c))
    finite = np.all(np.isfinite([da, dl, dex, dey, dix, diy, c]), axis=0)
    # Non-finite samples are computed as null states (no crossing) and flagged NON_FINITE below.
    da, dl, dex, dey, dix, diy, c = (np.where(finite, x, 0.0) for x in (da, dl, dex, dey, dix, diy, c))
    amp = np.hypot(dex, dey)
    phi = np.arctan2(dey, dex)
    # Drag-free crossings: amp cos(u - phi) = da.
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(amp > 0.0, da / np.where(amp > 0.0, amp, 1.0), np.inf)
    has = np.abs(ratio) <= 1.0
    half = np.arccos(np.clip(ratio, -1.0, 1.0))
    span = float(u2_rad) - u1
    revs = int(np.ceil(span / (2.0 * np.pi))) + 1
    best_d = np.full(shape, np.inf)
    best_rt = np.full(shape, np.nan)
    best_rn = np.full(shape, np.nan)
    best_u = np.full(shape, np.nan)
    for sign in (1.0, -1.0):
        base = phi + sign * half
        # First candidate at or after u1, then whole revolutions.
        first = base + 2.0 * np.pi * np.ceil((u1 - base) / (2.0 * np.pi) - 1e-12)
        for m in range(revs + 1):
            u = first + 2.0 * np.pi * m
            for _ in range(newton_steps):
                du = u - u0
                f = da - c * du - dex * np.cos(u) - dey * np.sin(u)
                fp = -c + dex * np.sin(u) - dey * np.cos(u)
                step = np.divide(f, fp, out=np.zeros(shape), where=fp != 0.0)
                u = u - np.clip(step, -0.5, 0.5)
            du = u - u0
            resid = da - c * du - dex * np.cos(u) - dey * np.sin(u)
            converged = np.abs(resid) <= 1e-9 * (np.abs(da) + amp) + 1e-9
            rt = (dl - 1.5 * (u - u1) * da + 0.75 * c * du * du
                  + 2.0 * (dex * np.sin(u) - dey * np.cos(u)))
            rn = dix * np.sin(u) - diy * np.cos(u)
            d = np.hypot(rt, rn)
            valid = has & converged & (u > u1 + 1e-6) & (u <= float(u2_rad) + 1e-12) & (d < best_d)
            best_d = np.where(valid, d, best_d)
            best_rt = np.where(valid, np.abs(rt), best_rt)
            best_rn = np.where(valid, rn, best_rn)
            best_u = np.where(valid, u, best_u)
    st = np.where(np.isfinite(best_rt), status.OK, status.NO_CROSSING).astype(np.uint8)
    st = np.where(finite, st, status.NON_FINITE).astype(np.uint8)
    return {"rt_m": best_rt[()], "rn_m": best_rn[()], "u_rad": best_u[()], "status": st[()]}


def within_camera_fov(aroe_m, half_fov_r_rad, half_fov_n_rad, adlambda_ref_m=None):
    """Table 1, visibility #2-#3 with Eq. (12): a de <= tan(FOV_R) |a dl| and
    a di <= tan(FOV_N) |a dl|, with ``adlambda_ref_m`` (the worst case, Table 2's minimum
    along-track separation) instead of each sample's own |a dl| if given. Boolean array.
    """
    _, dl, dex, dey, dix, diy = np.asarray(aroe_m, dtype=float)
    ref = np.abs(dl) if adlambda_ref_m is None else abs(float(adlambda_ref_m))
    return (np.hypot(dex, dey) <= np.tan(half_fov_r_rad) * ref) & (np.hypot(dix, diy) <= np.tan(half_fov_n_rad) * ref)


def radar_separable(aroe_m, adlambda_min_m):
    """Table 1, safety #1: |a dlambda| >= the radar separability distance [m]. Boolean array.

    >>> import numpy as np
    >>> radar_separable(np.array([0, 4000.0, 0, 0, 0, 0]), 5000.0)
    np.False_
    """
    return np.abs(np.asarray(aroe_m, dtype=float)[1]) >= adlambda_min_m
