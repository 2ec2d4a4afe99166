"""Mean (first-order J2) orbital elements <-> osculating ones, and mean ROE of two bodies.

Convention of safesep: the mission's carrier altitude, inclination, eccentricity, RAAN and
separation argument of latitude u1 are MEAN elements in the sense of this module. A numerical
propagation starts from the osculating state whose mean elements they are
(:func:`mean_to_osculating`), and the ROE compared with the linear model are mean ROE
(:func:`mean_roe_from_cartesian`), never osculating ones.

The map is Brouwer-Lyddane's first-order J2 short-period (and long-period) mapping as written
by Schaub & Junkins, Analytical Mechanics of Space Systems (AIAA, 2nd ed. 2009 and later),
Appendix F, Eqs. (F.7)-(F.22): :func:`brouwer_lyddane_map`. It is written in the nonsingular
combinations (e + de) e^{iM}, e dM and sin(i/2) e^{i Omega} of Eqs. (F.14)-(F.21), so it holds
for the near-circular carrier (e -> 0). Mean -> osculating is the map itself; osculating ->
mean is its numerical inverse (a fixed-point iteration started from the first-order inverse
with the sign of J2 flipped), so that a round trip returns the mission's mean elements.

Elements are ``(6, ...)`` arrays ``(a [m], e [-], i [rad], raan [rad], argp [rad], M [rad])``
(as :mod:`safesep.kepler`).

>>> import numpy as np
>>> mean = np.array([6893137.0, 0.0, np.radians(97.4), 0.0, 0.0, np.radians(88.0)])
>>> osc = mean_to_osculating(mean)
>>> round(float(osc[0] - mean[0]))   # at u = 88 deg osculating a is 3 a gamma2 sin^2 i below the mean a
-9402
>>> back = osculating_to_mean(osc)
>>> bool(abs(back[0] - mean[0]) < 1e-6 and abs(wrap_pi(back[4] + back[5] - mean[5])) < 1e-13)
True
"""

import numpy as np

from .constants import J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from .kepler import cartesian_to_keplerian, keplerian_to_cartesian, solve_kepler, wrap_pi
from .roe import roe_from_keplerian

__all__ = [
    "brouwer_lyddane_map",
    "mean_to_osculating",
    "osculating_to_mean",
    "mean_elements_from_cartesian",
    "cartesian_from_mean_elements",
    "mean_roe_from_cartesian",
    "j2_secular_rates",
    "mean_argument_of_latitude",
]


def _true_anomaly(m, e):
    big_e = solve_kepler(m, e)
    return 2.0 * np.arctan2(np.sqrt(1.0 + e) * np.sin(big_e / 2.0), np.sqrt(1.0 - e) * np.cos(big_e / 2.0))


def brouwer_lyddane_map(elements, sign, j2=J2_EARTH, r_e_m=R_EARTH_M):
    """First-order J2 map between mean and osculating elements, Schaub & Junkins Appendix F,
    Eqs. (F.7)-(F.22): ``sign = +1`` maps mean -> osculating, ``sign = -1`` osculating -> mean
    (to first order in J2). ``(6, ...)`` elements in and out.

    >>> import numpy as np
    >>> x = np.array([7e6, 0.01, 1.0, 0.5, 0.3, 2.0])
    >>> y = brouwer_lyddane_map(brouwer_lyddane_map(x, +1), -1)
    >>> bool(abs(y[0] - x[0]) < 10.0)   # first-order inverse: O(J2^2) a ~ metres
    True
    """
    a, e, inc, raan, argp, m = (np.asarray(x, dtype=float) for x in elements)
    f = _true_anomaly(m, e)
    gamma2 = sign * 0.5 * j2 * (r_e_m / a) ** 2
    eta = np.sqrt(1.0 - e * e)
    gamma2p = gamma2 / eta ** 4
    a_r = (1.0 + e * np.cos(f)) / eta ** 2
    c = np.cos(inc)
    c2 = c * c
    s2 = 1.0 - c2
    k5 = 1.0 - 5.0 * c2  # critical-inclination factor
    cf = np.cos(f)
    w2 = 2.0 * argp
    # (F.7)
    a_p = a + a * gamma2 * ((3.0 * c2 - 1.0) * (a_r ** 3 - 1.0 / eta ** 3) + 3.0 * s2 * a_r ** 3 * np.cos(w2 + 2.0 * f))
    # (F.8)
    long_e = 1.0 - 11.0 * c2 - 40.0 * c2 * c2 / k5
    de1 = gamma2p / 8.0 * e * eta ** 2 * long_e * np.cos(w2)
    # (F.9)
    cubic = 3.0 * cf + 3.0 * e * cf * cf + e * e * cf ** 3
    de = de1 + eta ** 2 / 2.0 * (
        gamma2 * ((3.0 * c2 - 1.0) / eta ** 6 * (e * eta + e / (1.0 + eta) + cubic)
                  + 3.0 * s2 / eta ** 6 * (e + cubic) * np.cos(w2 + 2.0 * f))
        - gamma2p * s2 * (3.0 * np.cos(w2 + f) + np.cos(w2 + 3.0 * f)))
    # (F.10)
    di = (-e * de1 / (eta ** 2 * np.tan(inc))
          + gamma2p / 2.0 * c * np.sqrt(s2) * (3.0 * np.cos(w2 + 2.0 * f) + 3.0 * e * np.cos(w2 + f)
                                               + e * np.cos(w2 + 3.0 * f)))
    # (F.11)
    eq_centre = f - m + e * np.sin(f)
    short3 = 3.0 * np.sin(w2 + 2.0 * f) + 3.0 * e * np.sin(w2 + f) + e * np.sin(w2 + 3.0 * f)
    node_long = e * e * c * (11.0 + 80.0 * c2 / k5 + 200.0 * c2 * c2 / k5 ** 2) * np.sin(w2)
    lam_p = (m + argp + raan
             + gamma2p / 8.0 * eta ** 3 * long_e * np.sin(w2)
             - gamma2p / 16.0 * (2.0 + e * e - 11.0 * (2.0 + 3.0 * e * e) * c2 - 40.0 * (2.0 + 5.0 * e * e) * c2 * c2 / k5
                                 - 400.0 * e * e * c2 ** 3 / k5 ** 2) * np.sin(w2)
             + gamma2p / 4.0 * (-6.0 * k5 * eq_centre + (3.0 - 5.0 * c2) * short3)
             - gamma2p / 8.0 * node_long
             - gamma2p / 2.0 * c * (6.0 * eq_centre - short3))
    # (F.12)
    aeta2 = (a_r * eta) ** 2
    edm = (gamma2p / 8.0 * e * eta ** 3 * long_e * np.sin(w2)
           - gamma2p / 4.0 * eta ** 3 * (2.0 * (3.0 * c2 - 1.0) * (aeta2 + a_r + 1.0) * np.sin(f)
                                         + 3.0 * s2 * ((-aeta2 - a_r + 1.0) * np.sin(w2 + f)
                                                       + (aeta2 + a_r + 1.0 / 3.0) * np.sin(w2 + 3.0 * f))))
    # (F.13)
    draan = -gamma2p / 8.0 * node_long - gamma2p / 2.0 * c * (6.0 * eq_centre - short3)
    # (F.14)-(F.17)
    d1 = (e + de) * np.sin(m) + edm * np.cos(m)
    d2 = (e + de) * np.cos(m) - edm * np.sin(m)
    m_p = np.arctan2(d1, d2)
    e_p = np.sqrt(d1 * d1 + d2 * d2)
    # (F.18)-(F.21)
    sh, ch = np.sin(inc / 2.0), np.cos(inc / 2.0)
    d3 = (sh + ch * di / 2.0) * np.sin(raan) + sh * draan * np.cos(raan)
    d4 = (sh + ch * di / 2.0) * np.cos(raan) - sh * draan * np.sin(raan)
    raan_p = np.arctan2(d3, d4)
    inc_p = 2.0 * np.arcsin(np.minimum(np.sqrt(d3 * d3 + d4 * d4), 1.0))
    # (F.22)
    argp_p = lam_p - m_p - raan_p
    two_pi = 2.0 * np.pi
    return np.stack(np.broadcast_arrays(a_p, e_p, inc_p, raan_p % two_pi, argp_p % two_pi, m_p % two_pi))


def _nonsingular(kep):
    """(a, ex, ey, i, raan, u) of ``(6, ...)`` elements (u = argp + M)."""
    a, e, inc, raan, argp, m = kep
    return np.stack([a, e * np.cos(argp), e * np.sin(argp), inc, raan, argp + m])


def _from_nonsingular(ns):
    a, ex, ey, inc, raan, u = ns
    e = np.hypot(ex, ey)
    argp = np.where(e > 0.0, np.arctan2(ey, ex), 0.0)
    two_pi = 2.0 * np.pi
    return np.stack([a, e, inc, raan % two_pi, argp % two_pi, (u - argp) % two_pi])


def mean_to_osculating(kep_mean, j2=J2_EARTH):
    """Osculating ``(6, ...)`` elements of the mean elements ``kep_mean`` (Eqs. F.7-F.22, sign +1)."""
    return brouwer_lyddane_map(kep_mean, +1.0, j2)


def osculating_to_mean(kep_osc, j2=J2_EARTH, iterations=6):
    """Mean ``(6, ...)`` elements whose :func:`mean_to_osculating` image is ``kep_osc``: the
    first-order inverse (Eqs. F.7-F.22 with sign -1), refined by ``iterations`` fixed-point
    steps in the nonsingular elements (each gains a factor ~J2 ~ 1e-3)."""
    osc = np.asarray(kep_osc, dtype=float)
    target = _nonsingular(osc)
    mean_ns = _nonsingular(brouwer_lyddane_map(osc, -1.0, j2))
    for _ in range(iterations):
        image = _nonsingular(mean_to_osculating(_from_nonsingular(mean_ns), j2))
        diff = target - image
        diff[4:6] = wrap_pi(diff[4:6])
        mean_ns = mean_ns + diff
    return _from_nonsingular(mean_ns)


def mean_elements_from_cartesian(r_m, v_m_s, j2=J2_EARTH):
    """Mean ``(6, ...)`` elements of ECI states ``(3, ...)`` [m, m/s]."""
    return osculating_to_mean(cartesian_to_keplerian(r_m, v_m_s), j2)


def cartesian_from_mean_elements(kep_mean, j2=J2_EARTH):
    """ECI position [m] and velocity [m/s], ``(3, ...)`` each, of the mean elements."""
    return keplerian_to_cartesian(mean_to_osculating(kep_mean, j2))


def mean_roe_from_cartesian(r_deployed_m, v_deployed_m_s, r_carrier_m, v_carrier_m_s, j2=J2_EARTH):
    """Nondimensional mean ROE, Eq. (1) on the two bodies' mean elements, ``(6, ...)``;
    multiply by the carrier's mean a (``mean_elements_from_cartesian(...)[0]``) for metres."""
    return roe_from_keplerian(mean_elements_from_cartesian(r_deployed_m, v_deployed_m_s, j2),
                              mean_elements_from_cartesian(r_carrier_m, v_carrier_m_s, j2))


def mean_argument_of_latitude(r_m, v_m_s, j2=J2_EARTH):
    """Mean argument of latitude u = argp + M of the mean elements [rad], in [0, 2 pi)."""
    kep = mean_elements_from_cartesian(r_m, v_m_s, j2)
    return (kep[4] + kep[5]) % (2.0 * np.pi)


def j2_secular_rates(kep_mean, j2=J2_EARTH, mu_m3_s2=MU_EARTH_M3_S2, r_e_m=R_EARTH_M):
    """First-order J2 secular rates (dRAAN/dt, dargp/dt, dM/dt) [rad/s], ``(3, ...)``:
    dRAAN = -1.5 n J2 (R/p)^2 cos i, dargp = 0.75 n J2 (R/p)^2 (5 cos^2 i - 1),
    dM = n [1 + 0.75 J2 (R/p)^2 eta (3 cos^2 i - 1)], n = sqrt(mu/a^3), p = a eta^2
    (Schaub & Junkins Eqs. 11.139-11.141; Vallado Eqs. 9-41 to 9-43), on MEAN elements.

    >>> import numpy as np
    >>> rates = j2_secular_rates(np.array([6893137.0, 0.0, np.radians(97.4), 0, 0, 0]))
    >>> round(float(np.degrees(rates[0]) * 86400 * 365.2422), 1)   # near sun-synchronous (360 deg/yr)
    357.2
    """
    a, e, inc = (np.asarray(x, dtype=float) for x in np.asarray(kep_mean)[:3])
    n = np.sqrt(mu_m3_s2 / a ** 3)
    eta = np.sqrt(1.0 - e * e)
    k = j2 * (r_e_m / (a * eta * eta)) ** 2
    c = np.cos(inc)
    return np.stack(np.broadcast_arrays(-1.5 * n * k * c, 0.75 * n * k * (5.0 * c * c - 1.0),
                                        n * (1.0 + 0.75 * k * eta * (3.0 * c * c - 1.0))))
