"""Quasi-nonsingular relative orbital elements (ROE), Eq. (1), and their linear dynamics.

State of the deployed satellite relative to the carrier, order
``(da, dlambda, dex, dey, dix, diy)``. Nondimensional ROE (``roe``) are normalised by the
carrier's semi-major axis ``a``; dimensional ROE (``aroe_m``) are ``a * roe`` in metres.

Shape rule: ROE are ``(6, ...)``, RTN positions and velocities ``(3, ...)``; the mean
argument of latitude ``u`` [rad] broadcasts against the trailing shape ``...``.

RTN frame at the carrier: R radial outward, N along the orbit normal, T = N x R.

>>> import numpy as np
>>> aroe = np.array([0.0, 5000.0, 100.0, 0.0, 0.0, 200.0])
>>> r, v = roe_to_rtn(aroe, u_rad=0.0, n_rad_s=1.1e-3)
>>> r.round(6).tolist()
[-100.0, 5000.0, -200.0]
>>> bool(np.allclose(rtn_to_roe(r, v, 0.0, 1.1e-3), aroe))
True
"""

import numpy as np

from ..constants import MU_EARTH_M3_S2
from .kepler import cartesian_to_keplerian, wrap_pi

__all__ = [
    "roe_from_keplerian",
    "roe_from_cartesian",
    "roe_to_rtn",
    "rtn_of_components",
    "stack3",
    "rtn_to_roe",
    "propagate_keplerian",
    "keplerian_dlambda",
    "roe_against",
    "rtn_basis",
]


def roe_from_keplerian(kep_deployed, kep_carrier):
    """Exact nondimensional ROE of Eq. (1) from two ``(6, ...)`` Keplerian element sets.

    Elements are ``(a, e, i, raan, argp, M)`` [m, -, rad, rad, rad, rad]; the carrier is the
    paper's subscript-d spacecraft. Angle differences are wrapped to [-pi, pi).

    >>> import numpy as np
    >>> c = np.array([7e6, 0.0, 1.0, 0.0, 0.0, 0.0])
    >>> d = c + np.array([70.0, 0, 0, 0, 0, 1e-3])
    >>> roe_from_keplerian(d, c).round(9).tolist()
    [1e-05, 0.001, 0.0, 0.0, 0.0, 0.0]
    """
    a, e, i, raan, argp, m = np.asarray(kep_deployed, dtype=float)
    ac, ec, ic, raanc, argpc, mc = np.asarray(kep_carrier, dtype=float)
    d_raan = wrap_pi(raan - raanc)
    du = wrap_pi((argp + m) - (argpc + mc))
    return np.stack(np.broadcast_arrays(
        (a - ac) / ac,
        wrap_pi(du + d_raan * np.cos(ic)),
        e * np.cos(argp) - ec * np.cos(argpc),
        e * np.sin(argp) - ec * np.sin(argpc),
        i - ic,
        d_raan * np.sin(ic),
    ))


def roe_from_cartesian(r_deployed_m, v_deployed_m_s, r_carrier_m, v_carrier_m_s,
                       mu_m3_s2=MU_EARTH_M3_S2):
    """Exact nondimensional ROE of Eq. (1) from two ECI states, each ``(3, ...)`` [m, m/s]."""
    return roe_from_keplerian(cartesian_to_keplerian(r_deployed_m, v_deployed_m_s, mu_m3_s2),
                              cartesian_to_keplerian(r_carrier_m, v_carrier_m_s, mu_m3_s2))


def roe_to_rtn(aroe_m, u_rad, n_rad_s):
    """Linear map (near-circular carrier) from dimensional ROE [m] to RTN position [m] and
    velocity [m/s] at the carrier's mean argument of latitude ``u_rad``.

    r_R = a da - a dex cos u - a dey sin u;  r_T = a dl + 2a dex sin u - 2a dey cos u;
    r_N = a dix sin u - a diy cos u; velocities are n d/du of these with dl' = -1.5 da (Eq. 2).
    """
    return rtn_of_components(*np.asarray(aroe_m, dtype=float), u_rad, n_rad_s)


def roe_to_rtn_position(aroe_m, u_rad):
    """The position part of :func:`roe_to_rtn` alone [m] (the camera's searches need no velocity)."""
    return rtn_of_components(*np.asarray(aroe_m, dtype=float), u_rad)


def rtn_of_components(da, dl, dex, dey, dix, diy, u_rad, n_rad_s=None):
    """:func:`roe_to_rtn` of the six dimensional ROE given apart [m], each broadcasting against
    the others and ``u_rad`` (no ``(6, ...)`` array needed): position ``(3, ...)`` [m], and with
    ``n_rad_s`` the velocity [m/s] (position and velocity), the one place of the map."""
    c, s = np.cos(u_rad), np.sin(u_rad)
    r = _rtn_position(da, dl, dex, dey, dix, diy, c, s)
    if n_rad_s is None:
        return r
    v = n_rad_s * stack3(
        dex * s - dey * c,
        -1.5 * da + 2.0 * (dex * c + dey * s),
        dix * c + diy * s,
    )
    return r, v


def _rtn_position(da, dl, dex, dey, dix, diy, c, s):
    return stack3(
        da - dex * c - dey * s,
        dl + 2.0 * (dex * s - dey * c),
        dix * s - diy * c,
    )


def stack3(x, y, z):
    """The three components ``(3, ...)`` of arrays (or numbers) that broadcast together: what
    ``np.stack(np.broadcast_arrays(x, y, z))`` gives, with two numpy calls instead of about twenty
    (the nominal trajectory's searches call it tens of thousands of times on a few values).

    >>> stack3(1.0, np.zeros(2), np.array([[2.0], [3.0]])).tolist()
    [[[1.0, 1.0], [1.0, 1.0]], [[0.0, 0.0], [0.0, 0.0]], [[2.0, 2.0], [3.0, 3.0]]]
    """
    out = np.empty((3,) + np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z)),
                   dtype=np.result_type(x, y, z, 1.0))
    out[0], out[1], out[2] = x, y, z
    return out


def rtn_to_roe(r_m, v_m_s, u_rad, n_rad_s):
    """Inverse of :func:`roe_to_rtn`: dimensional ROE [m] from RTN position [m] and
    velocity [m/s] at ``u_rad``."""
    x, y, z = np.asarray(r_m, dtype=float)
    vx, vy, vz = np.asarray(v_m_s, dtype=float) / n_rad_s
    c, s = np.cos(u_rad), np.sin(u_rad)
    da = 4.0 * x + 2.0 * vy
    p = 3.0 * x + 2.0 * vy  # dex cos u + dey sin u
    q = vx  # dex sin u - dey cos u
    return np.stack(np.broadcast_arrays(
        da,
        y - 2.0 * q,
        p * c + q * s,
        p * s - q * c,
        z * s + vz * c,
        -z * c + vz * s,
    ))


def propagate_keplerian(aroe_m, u0_rad, u_rad):
    """Keplerian relative motion, Eq. (2): only dlambda changes,
    dlambda(u) = dlambda0 - 1.5 (u - u0) da0. Works on dimensional or nondimensional ROE.

    >>> import numpy as np
    >>> propagate_keplerian(np.array([-295.0, 0, 0, 0, 0, 0]), 0.0, 2 * np.pi)[1].round(1)
    np.float64(2780.3)
    """
    roe, du = roe_against(aroe_m, u0_rad, u_rad)
    out = np.array(np.broadcast_to(roe, (6,) + np.broadcast_shapes(roe.shape[1:], du.shape)))
    out[1] = keplerian_dlambda(out[1], out[0], du)
    return out


def keplerian_dlambda(dlambda0, da0, du_rad):
    """Eq. (2): dlambda after ``du_rad`` of mean argument of latitude from (dlambda0, da0), the one
    place of the drift (broadcasts; dimensional or not)."""
    return dlambda0 - 1.5 * du_rad * da0


def roe_against(aroe_m, u0_rad, u_rad):
    """``(roe, du)``: the ROE ``(6, ...)`` reshaped to broadcast against ``du = u - u0`` [rad]
    (the ROE's sample axes last), for the maps of the relative motion over times."""
    roe = np.asarray(aroe_m, dtype=float)
    du = np.asarray(u_rad, dtype=float) - u0_rad
    lead = len(np.broadcast_shapes(roe.shape[1:], du.shape)) - roe.ndim + 1
    return roe.reshape((6,) + (1,) * lead + roe.shape[1:]), du


def rtn_basis(r_carrier_m, v_carrier_m_s):
    """Unit vectors (R, T, N), each ``(3, ...)``, of the carrier's RTN frame in ECI."""
    r = np.asarray(r_carrier_m, dtype=float)
    v = np.asarray(v_carrier_m_s, dtype=float)
    e_r = r / np.sqrt(np.sum(r * r, axis=0))
    h = np.cross(r, v, axis=0)
    e_n = h / np.sqrt(np.sum(h * h, axis=0))
    e_t = np.cross(e_n, e_r, axis=0)
    return e_r, e_t, e_n
