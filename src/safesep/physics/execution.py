"""How the impulses are commanded and executed: the reduced second tangential impulse,
Eq. (19), the executed impulse with magnitude and attitude errors, Eq. (23), and the
dispersions of those errors (and of the differential drag) from standard normals.

Both are plain arithmetic on scalars or numpy arrays: the numpy reference calls them on
arrays, and the compiled kernel compiles these same functions (``numba.njit(fn)``).

>>> round(float(reduced_tangential_m_s(-0.162718, 0.055)), 6)
-0.107718
>>> [round(x, 6) for x in executed_impulse(1.1, 0.0, 0.0, 1e-4, -1.3, -0.16, 0.44)]
[-1.430018, -0.175857, 0.484]
"""

import numpy as np

__all__ = ["reduction_direction", "reduced_tangential_m_s", "executed_impulse", "dispersions_of_normals"]


def reduction_direction(dv_t2_m_s):
    """Eq. (19): the sign of dv_T2, along which |p| is taken off (d dv_T2 / d|p| = -this)."""
    return np.copysign(1.0, dv_t2_m_s)


def reduced_tangential_m_s(dv_t2_m_s, p_m_s):
    """Eq. (19): the commanded second tangential impulse dv_T2 - |p| [m/s], reduced in
    magnitude (towards zero) by |p| whatever the sign of dv_T2 (SPEC, "Design")."""
    return dv_t2_m_s - reduction_direction(dv_t2_m_s) * np.abs(p_m_s)


def executed_impulse(f, eps_x_rad, eps_y_rad, eps_z_rad, dv_r_m_s, dv_t_m_s, dv_n_m_s):
    """Eq. (23): the executed impulse f (I + [eps]) dv [m/s] of a commanded impulse dv
    (RTN), with magnitude factor f and small attitude errors eps (rad, infinitesimal
    rotation). Returns the (R, T, N) components."""
    return (f * (dv_r_m_s + eps_z_rad * dv_t_m_s - eps_y_rad * dv_n_m_s),
            f * (dv_t_m_s - eps_z_rad * dv_r_m_s + eps_x_rad * dv_n_m_s),
            f * (dv_n_m_s + eps_y_rad * dv_r_m_s - eps_x_rad * dv_t_m_s))


def dispersions_of_normals(z_f1, z_f2, z_att1, z_att2, z_db, sigma_f1, sigma_f2, sigma_att_rad, delta_b_nom_m2_kg,
                           delta_b_sigma):
    """The dispersions of standard normals (SPEC, "Monte Carlo"): f1 = 1 + sigma_f1 z,
    f2 = 1 + sigma_f2 z, eps = sigma_att z per axis of either maneuver [rad] and
    dB = dB_nom (1 + sigma_dB z) [m^2/kg], as ``(f1, f2, eps1, eps2, dB)``. Always the same
    IEEE operations in the same order, (z sigma) + 1, so every engine gets the same bits:
    numpy arrays in :func:`safesep.engine.rng.draw_dispersions` and :mod:`safesep.studies.risk.rare`, scalars in
    the compiled kernel.

    >>> [round(float(x), 6) for x in dispersions_of_normals(1.0, -1.0, 2.0, 0.0, 1.0, 0.1, 0.01, 1e-3, 0.015, 0.1)]
    [1.1, 0.99, 0.002, 0.0, 0.0165]
    """
    return (z_f1 * sigma_f1 + 1.0, z_f2 * sigma_f2 + 1.0, z_att1 * sigma_att_rad, z_att2 * sigma_att_rad,
            (z_db * delta_b_sigma + 1.0) * delta_b_nom_m2_kg)
