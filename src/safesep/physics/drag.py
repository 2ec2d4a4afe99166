"""Differential drag, Eqs. (24)-(25), and the differential ballistic drag coefficient.

``B = c_D A / m`` [m^2/kg] (the paper's ballistic *drag* coefficient); ``delta_b`` is the
deployed satellite's B minus the carrier's. The drag scale ``c = dB rho v^2 / n^2`` [m]
gives, from the separation u0 on (Eqs. 24-25):

    a dlambda(u) = (3/4) c (u - u0)^2,     a da(u) = -c (u - u0).

>>> round(ballistic_drag_coefficient(2.3, 0.01, 1.0) - ballistic_drag_coefficient(2.3, 0.48, 140.0), 4)
0.0151
"""

import numpy as np

from .roe import keplerian_dlambda, roe_against, rtn_of_components, stack3

__all__ = ["ballistic_drag_coefficient", "drag_scale_m", "drag_terms_m", "drag_roe_m", "relative_rtn"]


def ballistic_drag_coefficient(drag_coefficient, area_m2, mass_kg):
    """B = c_D A / m [m^2/kg]."""
    return drag_coefficient * area_m2 / mass_kg


def drag_scale_m(delta_b_m2_kg, rho_kg_m3, v_m_s, n_rad_s):
    """c = dB rho v^2 / n^2 [m]: the change of a da per radian of u (Eq. 25)."""
    return np.asarray(delta_b_m2_kg, dtype=float) * rho_kg_m3 * v_m_s ** 2 / n_rad_s ** 2


def drag_terms_m(c_m, w_rad):
    """Eqs. (25) and (24) as plain arithmetic on scalars or arrays: the (a da, a dlambda) [m]
    accumulated by differential drag of scale ``c_m`` over ``w_rad`` = u - u0, (-c w, (3/4) c w^2).
    The closed forms of the relative motion with drag (:mod:`safesep.physics.crossing`, compiled,
    and :mod:`safesep.physics.closest`) hold these same terms (a test checks them against this).

    >>> drag_terms_m(0.7, 2.0)
    (-1.4, 2.0999999999999996)
    """
    return -c_m * w_rad, 0.75 * c_m * w_rad * w_rad


def drag_roe_m(drag_scale, u_rad, u0_rad):
    """(a da, a dlambda) [m] accumulated by differential drag from ``u0_rad`` to ``u_rad``,
    Eqs. (25) and (24). Broadcasts; returns an array ``(2, ...)``.

    >>> drag_roe_m(0.7, 2.0, 0.0).round(3).tolist()
    [-1.4, 2.1]
    """
    du = np.asarray(u_rad, dtype=float) - u0_rad
    c = np.asarray(drag_scale, dtype=float)
    return np.stack(np.broadcast_arrays(*drag_terms_m(c, du)))


def relative_rtn(aroe_s_m, u_s_rad, u_rad, n_rad_s, drag_scale_m=0.0, velocity=True):
    """RTN position [m] and velocity [m/s] at ``u_rad`` of the deployed satellite relative to
    the carrier, from dimensional ROE ``aroe_s_m`` ``(6, ...)`` at ``u_s_rad`` with no
    maneuver in between: Eq. (2) drift, Eqs. (24)-(25) drag from u_s with scale ``drag_scale_m``
    [m], mapped by :func:`safesep.physics.roe.roe_to_rtn`; the velocity includes the drag rate of a da
    (Eq. 25, -n c in r_R'). ``u_rad`` broadcasts against the samples ``...``. ``velocity=False``:
    the position alone (the velocity None).

    >>> import numpy as np
    >>> r, v = relative_rtn(np.zeros(6), 0.0, 2.0, 1e-3, drag_scale_m=0.7)
    >>> (r.round(3) + 0.0).tolist(), (v.round(6) + 0.0).tolist()
    ([-1.4, 2.1, 0.0], [-0.0007, 0.0021, 0.0])
    """
    # Eq. (2) and Eqs. (24)-(25) per component, broadcast without a (6, ...) stack of the ROE at
    # every u (propagate_keplerian's and drag_roe_m's arithmetic, element by element)
    x, du = roe_against(aroe_s_m, u_s_rad, u_rad)
    c = np.asarray(drag_scale_m, dtype=float)
    dda, ddl = drag_terms_m(c, du)
    comps = (x[0] + dda, keplerian_dlambda(x[1], x[0], du) + ddl, x[2], x[3], x[4], x[5])
    if not velocity:
        return rtn_of_components(*comps, u_rad), None
    r, v = rtn_of_components(*comps, u_rad, n_rad_s)
    return r, stack3(v[0] - n_rad_s * c, v[1], v[2])
