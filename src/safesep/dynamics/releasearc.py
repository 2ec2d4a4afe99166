"""The release arc as one matrix for the fast engines: Eq. (3) as a matrix (Keplerian and, under
J2, for MEAN elements), composed with the state transition matrices of :mod:`safesep.dynamics.stm` over
release -> burn 2 -> E24 (:class:`ReleaseArc`, :func:`release_arc`, :func:`mission_arc`), the
matrices the Monte Carlo engine takes (:class:`safesep.dynamics.transitions.EpochMaps`). Under the J2
model the ROE are MEAN ROE: burn 2 comes when the carrier's mean u reaches u2, and the impulses
map into mean elements by :func:`mean_impulse_matrix` (Eq. 3 through the Jacobian of the
first-order osculating -> mean map); the Keplerian model is the paper's. The dynamics are one
:class:`safesep.dynamics.fastdynamics.FastDynamics` (the mission's, :func:`safesep.dynamics.fastdynamics.fast_dynamics`).

>>> from safesep.mission.files import default_mission
>>> from safesep.dynamics.fastdynamics import fast_dynamics
>>> m = default_mission()
>>> arc = mission_arc(m, fast=fast_dynamics(m).with_j2())
>>> e2, e24 = arc.roe_m(np.array([-1.32925, -0.162718, 0.441269]), np.array([-1.32925, 0.162718, 0.0]), 0.0)
>>> e2.shape, e24.shape
((6,), (6,))
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..constants import DEG_RAD, J2_EARTH
from ..errors import InputError
from ..physics.impulses import impulse_roe_change
from ..physics.orbit import MAX_ECCENTRICITY
from ..physics.roe import roe_from_keplerian, roe_to_rtn, rtn_basis
from .fastdynamics import KEPLERIAN, FastDynamics, fast_dynamics
from .stm import (_check_chief, apply_stm, drag_e_vector_m, drag_e_vector_rate_m_s, drag_rates_from_paper, j2_drag_stm,
                  j2_drag_stm_rate, j2_factors, j2_secular_rates, mean_argument_of_latitude_rate)
from ..mission.design import design_separation
from ..physics.kepler import cartesian_to_keplerian
from .meanelements import cartesian_from_mean_elements, osculating_to_mean
from .transitions import EpochMaps

__all__ = ["impulse_matrix", "mean_impulse_matrix", "ReleaseArc", "release_arc", "mission_arc"]


def impulse_matrix(u_rad, n_rad_s):
    """Eq. (3) as a matrix ``(6, 3, ...)``: dimensional ROE change [m] per RTN impulse [m/s]
    at the mean argument of latitude ``u_rad``.

    >>> import numpy as np
    >>> b = impulse_matrix(0.3, 1e-3)
    >>> bool(np.allclose(b @ [0.1, -0.2, 0.3], impulse_roe_change(np.array([0.1, -0.2, 0.3]), 0.3, 1e-3)))
    True
    """
    u = np.asarray(u_rad, dtype=float)
    eye = np.eye(3).reshape((3, 3) + (1,) * u.ndim)
    return impulse_roe_change(eye, u, n_rad_s)


def mean_impulse_matrix(kep_mean_carrier, j2=J2_EARTH, step_m_s=1e-2):
    """Eq. (3) for MEAN elements under J2, ``(6, 3)``: dimensional mean ROE change [m] per RTN
    impulse [m/s] on the deployed satellite at the carrier's mean elements ``kep_mean_carrier``
    ``(a, e, i, raan, argp, M)`` [m, -, rad, rad, rad, rad].

    Eq. (3) is the Gauss map of the osculating elements; an impulse at a given osculating
    state changes the MEAN elements (SPEC: the ROE compared are mean ROE) by that change
    passed through the Jacobian of the osculating -> mean map (first-order J2,
    Brouwer-Lyddane, :mod:`safesep.dynamics.meanelements`). The short-period J2 terms of a alone move
    a da by metres per m/s (about J2 (R_E/a)^2 a 3 de). Computed by central differences
    (``step_m_s``) around the carrier's osculating state; with J2 = 0 it is Eq. (3).

    >>> import numpy as np
    >>> kep = np.array([6893137.0, 0.0, 1.7, 0.0, 0.0, 1.5])
    >>> g = mean_impulse_matrix(kep, j2=0.0)
    >>> bool(np.allclose(g, impulse_matrix(1.5, np.sqrt(3.986004418e14 / 6893137.0**3)), atol=1e-3))
    True
    """

    kep = np.array(kep_mean_carrier, dtype=float)
    kep[3:] = np.mod(kep[3:], 2.0 * math.pi)  # the mean-element map wants angles in [0, 2 pi)
    _check_chief(kep[0], kep[1], kep[2], MAX_ECCENTRICITY, "near-circular ROE model: Eq. 3")
    r, v = cartesian_from_mean_elements(kep, j2)
    basis = np.stack(rtn_basis(r, v), axis=1)  # columns R, T, N in ECI
    out = np.empty((6, 3))
    for k in range(3):
        pair = []
        for sign in (1.0, -1.0):
            mean = osculating_to_mean(cartesian_to_keplerian(r, v + sign * step_m_s * basis[:, k]), j2)
            pair.append(roe_from_keplerian(mean, kep) * kep[0])
        out[:, k] = (pair[0] - pair[1]) / (2.0 * step_m_s)
    return out


@dataclass(frozen=True)
class ReleaseArc:
    """The release arc as data, for the fast engines: release (t = 0, u1) -> burn 2 (t2_s, u2)
    -> E24 (te_s). Dimensional ROE [m] at E2 (just after burn 2) and E24 are

        roe_e2  = m_e2[:, :3] dv1 + m_e2[:, 3:6] dv2 + m_e2[:, 6] dB
        roe_e24 = m_e24 @ (same 7-vector)

    for the executed RTN impulses dv1 (deployer, at u1) and dv2 (relative-equivalent, at the
    mean u2) [m/s] and the differential ballistic coefficient dB [m^2/kg]. Also the 6x6 STMs
    ``phi_12`` (release -> burn 2) and ``phi_2e`` (burn 2 -> E24) and the drag offsets
    ``drag_12_m``, ``drag_2e_m`` [m per m^2/kg] (E2 and E24 from the drag alone, see
    :func:`release_arc`), which is how the compiled kernel takes the propagation; the chief's
    mean a, e, i and argument of perigee at burn 2, the dimensional drag rates ``(a da', a dex',
    a dey')`` [m/s] per unit dB and the release's impulse map ``impulse_1`` (6, 3) [m per m/s],
    for :meth:`propagate_after_e2` and :meth:`rtn_trajectory`; the dynamics ``fast``.
    """

    fast: FastDynamics
    n_rad_s: float
    u_rate_rad_s: float
    u1_rad: float
    u2_rad: float
    ue_rad: float
    t2_s: float
    te_s: float
    phi_12: np.ndarray
    phi_2e: np.ndarray
    drag_12_m: np.ndarray
    drag_2e_m: np.ndarray
    m_e2: np.ndarray
    m_e24: np.ndarray
    a_m: float = 0.0
    e: float = 0.0
    i_rad: float = 0.0
    argp2_rad: float = 0.0
    drag_rates_per_db: np.ndarray = None
    drag_accel_t_per_db: float = 0.0  # [m/s^2 per m^2/kg] of drag_e_vector_m (0: not modelled)
    argp1_rad: float = 0.0  # the chief's argument of perigee at the release
    impulse_1: np.ndarray = None  # (6, 3) ROE [m] per release impulse [m/s] (Eq. 3, or its mean-element map)

    @property
    def dynamics(self) -> str:
        """The name of the arc's gravity (:data:`safesep.dynamics.fastdynamics.FAST_MODELS`)."""
        return self.fast.name

    def propagate_after_e2(self, aroe_e2_m, tau_s, delta_b_m2_kg=0.0):
        """Dimensional ROE [m] ``(6, ..., T)`` at ``tau_s`` (shape ``(T,)``, seconds after
        burn 2) from the ROE at E2 ``(6, ...)``, by this arc's dynamics with the drag of
        ``delta_b_m2_kg`` (shape ``...``) acting on."""
        tau = np.atleast_1d(np.asarray(tau_s, dtype=float))
        big = j2_drag_stm(tau, self.a_m, self.e, self.i_rad, self.argp2_rad, self.fast)
        x = np.asarray(aroe_e2_m, dtype=float)
        db = np.broadcast_to(np.asarray(delta_b_m2_kg, dtype=float), x.shape[1:])
        x9 = np.concatenate([x, self.drag_rates_per_db.reshape((3,) + (1,) * db.ndim) * db[None]])
        if tau.ndim == 1:  # one time axis for all samples: contract without broadcasting phi
            out = np.einsum("ijt,j...->i...t", big[:6], x9)
        else:
            out = apply_stm(big, x9[..., None])[:6]
        if self.drag_accel_t_per_db:
            de = drag_e_vector_m(self.drag_accel_t_per_db, self.u2_rad, self.u2_rad + self.u_rate_rad_s * tau,
                                 self.n_rad_s, self.u_rate_rad_s)
            if tau.ndim == 1:
                de = de.reshape((2,) + (1,) * db.ndim + tau.shape)
            out[2:4] += de * db[..., None]
        return out

    def _roe_and_rate(self, x_m, tau_s, argp_rad, u_from_rad, db):
        """Mean ROE [m] and their rate [m/s] ``(6, ..., T)`` at ``tau_s`` (T,) [s] after ROE ``x_m``
        ``(6, ...)`` at the mean u ``u_from_rad`` (chief's argument of perigee ``argp_rad``), with the
        drag of ``db`` ``(...)``: :func:`j2_drag_stm` and its derivative :func:`j2_drag_stm_rate`."""
        args = (tau_s, self.a_m, self.e, self.i_rad, argp_rad, self.fast)
        x9 = np.concatenate([x_m, self.drag_rates_per_db.reshape((3,) + (1,) * db.ndim) * db[None]])
        roe = np.einsum("ijt,j...->i...t", j2_drag_stm(*args)[:6], x9)
        rate = np.einsum("ijt,j...->i...t", j2_drag_stm_rate(*args)[:6], x9)
        if self.drag_accel_t_per_db:
            u = u_from_rad + self.u_rate_rad_s * tau_s
            shape = (2,) + (1,) * db.ndim + tau_s.shape
            de = drag_e_vector_m(self.drag_accel_t_per_db, u_from_rad, u, self.n_rad_s, self.u_rate_rad_s)
            roe[2:4] += de.reshape(shape) * db[..., None]
            rate[2:4] += drag_e_vector_rate_m_s(self.drag_accel_t_per_db, u, self.n_rad_s).reshape(shape) * db[..., None]
        return roe, rate

    def roe_trajectory(self, dv1_rtn_m_s, aroe_e2_m, t_s, delta_b_m2_kg=0.0):
        """The mean ROE [m] and their rate [m/s] ``(6, N, T)`` along the linear model's trajectory
        at ``t_s`` (T,) [s from the release], and the mean u [rad] ``(T,)``: ``impulse_1 @ dv1``
        (executed release impulses ``(3, N)`` [m/s]) before burn 2, at t < ``t2_s``, and the ROE
        just after burn 2 ``aroe_e2_m`` ``(6, N)`` (as at E2) after it, each propagated by the arc's
        STM with the drag of dB ``delta_b_m2_kg`` ``(N,)``."""
        t = np.asarray(t_s, dtype=float)
        dv1 = np.asarray(dv1_rtn_m_s, dtype=float)
        db = np.broadcast_to(np.asarray(delta_b_m2_kg, dtype=float), dv1.shape[1:])
        before = t < self.t2_s
        t1, t2 = t[before], t[~before] - self.t2_s
        x1 = np.einsum("ij,j...->i...", self.impulse_1, dv1)
        roe1, rate1 = self._roe_and_rate(x1, t1, self.argp1_rad, self.u1_rad, db)
        roe2, rate2 = self._roe_and_rate(np.asarray(aroe_e2_m, dtype=float), t2, self.argp2_rad, self.u2_rad, db)
        u = np.concatenate([self.u1_rad + self.u_rate_rad_s * t1, self.u2_rad + self.u_rate_rad_s * t2])
        return np.concatenate([roe1, roe2], axis=-1), np.concatenate([rate1, rate2], axis=-1), u

    def rtn_trajectory(self, dv1_rtn_m_s, aroe_e2_m, t_s, delta_b_m2_kg=0.0):
        """The linear model's relative trajectory under this arc's dynamics: curvilinear RTN
        position [m] and rate [m/s] ``(3, N, T)`` at ``t_s`` (T,) [s from the release], from the
        mean ROE of :meth:`roe_trajectory` (same arguments) mapped by
        :func:`safesep.physics.roe.roe_to_rtn` at the mean u; the rate is the time derivative of
        that position (the chain rule with the ROE's rate, :func:`safesep.dynamics.stm.j2_drag_stm_rate`)."""
        roe, rate, u = self.roe_trajectory(dv1_rtn_m_s, aroe_e2_m, t_s, delta_b_m2_kg)
        r, v_at_rest = roe_to_rtn(roe, u, self.n_rad_s)  # v_at_rest: n d/du at fixed ROE, and dl' = -1.5 n da
        dr_du = v_at_rest / self.n_rad_s
        dr_du[1] += 1.5 * roe[0]
        return r, self.u_rate_rad_s * dr_du + roe_to_rtn(rate, u, self.n_rad_s)[0]

    def epoch_maps(self):
        """This arc as the Monte Carlo engine's :class:`safesep.dynamics.transitions.EpochMaps`."""

        def c(x):
            return np.ascontiguousarray(x, dtype=float)

        return EpochMaps(release_to_e2=c(self.m_e2[:, :3]), impulse_e2=c(self.m_e2[:, 3:6]),
                           drag_e2=c(self.m_e2[:, 6]), e2_to_e24=c(self.phi_2e), drag_e24=c(self.m_e24[:, 6]))

    def roe_m(self, dv1_rtn_m_s, dv2_rtn_m_s, delta_b_m2_kg=0.0):
        """Dimensional ROE [m] ``(6, ...)`` at E2 and E24 for executed impulses ``(3, ...)``."""
        dv1 = np.asarray(dv1_rtn_m_s, dtype=float)
        dv2 = np.asarray(dv2_rtn_m_s, dtype=float)
        shape = np.broadcast_shapes(dv1.shape[1:], dv2.shape[1:], np.shape(delta_b_m2_kg))
        x = np.concatenate([np.broadcast_to(dv1, (3,) + shape), np.broadcast_to(dv2, (3,) + shape),
                            np.broadcast_to(np.asarray(delta_b_m2_kg, dtype=float), (1,) + shape)])
        return apply_stm(self.m_e2, x), apply_stm(self.m_e24, x)


def release_arc(a_m, e, i_rad, u1_rad, u2_rad, e24_s, fast: FastDynamics = KEPLERIAN, argp_rad=0.0, impulse_map=None,
                raan_rad=0.0, drag_e_vector=None):
    """Compose the release arc under the fast dynamics ``fast`` into single matrices (:class:`ReleaseArc`).

    The carrier's mean u advances at :func:`mean_argument_of_latitude_rate` (n for the
    Keplerian model, the J2 rate with the J2 term), so burn 2 at the mean u2 comes t2 = (u2 - u1) /
    rate after the release; E24 is ``e24_s`` later in time (SPEC). Impulses by Eq. (3) at the
    mean u; propagation by :func:`keplerian_stm` (the paper's Eq. 2) or :func:`j2_stm`;
    drag from the release on by :func:`j2_drag_stm` (J2 = 0 for the Keplerian model, which
    is the paper's Eqs. 24-25) with the rates of :func:`drag_rates_from_paper` per unit dB at
    ``fast.density_kg_m3``. The carrier must be near-circular (e < 0.01): Eq. (3) and Eqs. (24)-(25) are.
    ``impulse_map="mean"`` replaces Eq. (3) by :func:`mean_impulse_matrix` at the carrier's
    mean elements at u1 and u2 (RAAN ``raan_rad`` at the release, advancing at the J2 rate),
    so that the arc's ROE are mean ROE also across the impulses. ``drag_e_vector`` adds the
    short-period e-vector change of the drag acceleration (:func:`drag_e_vector_m`). Both default
    to the dynamics' own (:attr:`safesep.dynamics.fastdynamics.FastDynamics.mean_roe`: on with the J2 term).

    >>> from safesep.constants import R_EARTH_M, DEG_RAD
    >>> import numpy as np
    >>> arc = release_arc(R_EARTH_M + 515e3, 0.0, 97.4 * DEG_RAD, 88 * DEG_RAD, (88 + 540) * DEG_RAD, 86400.0)
    >>> roe2, _ = arc.roe_m(np.array([-1.32925, -0.162718, 0.441269]), np.array([-1.32925, 0.162718, 0.0]))
    >>> round(float(roe2[1]), 1), round(float(np.hypot(roe2[2], roe2[3])), 1)
    (8990.2, 590.0)
    """
    if not isinstance(fast, FastDynamics):
        raise TypeError(f"release_arc: fast must be a safesep.dynamics.fastdynamics.FastDynamics, not {fast!r}")
    _check_chief(a_m, e, i_rad, MAX_ECCENTRICITY, "near-circular ROE model: Eq. 3 and Eqs. 24-25")
    for name, value in (("deployer.u1_rad", u1_rad), ("aim.u2_rad", u2_rad)):
        if not math.isfinite(value):
            raise InputError(name, value, "rad", "finite")
    if not (math.isfinite(e24_s) and e24_s >= 0.0):
        raise InputError("montecarlo.e24_hours", e24_s / 3600.0, "h", ">= 0")
    if not u2_rad > u1_rad:
        raise InputError("aim.u2_rad", u2_rad, "rad", f"> u1 = {u1_rad:g} rad")
    impulse_map = ("mean" if fast.mean_roe else "eq3") if impulse_map is None else impulse_map
    drag_e_vector = fast.mean_roe if drag_e_vector is None else drag_e_vector
    rho_kg_m3 = fast.density_kg_m3
    f = j2_factors(a_m, e, i_rad, **fast.constants)
    n = float(f["n"])
    rate = float(mean_argument_of_latitude_rate(a_m, e, i_rad, fast))
    t2 = (u2_rad - u1_rad) / rate
    te = t2 + e24_s
    # The chief's argument of perigee advances with J2 (matters only for e > 0).
    argp2 = argp_rad + float(f["kappa"] * f["Q"]) * t2
    big12 = j2_drag_stm(t2, a_m, e, i_rad, argp_rad, fast)
    big2e = j2_drag_stm(te - t2, a_m, e, i_rad, argp2, fast)
    rates = drag_rates_from_paper(1.0, rho_kg_m3, n * a_m, e) * a_m  # dimensional, per unit dB
    drag_12 = big12[:6, 6:] @ rates
    drag_2e = big2e[:6, 6:] @ rates
    phi_12, phi_2e = big12[:6, :6], big2e[:6, :6]
    if impulse_map == "eq3":
        b1 = impulse_matrix(u1_rad, n)
        b2 = impulse_matrix(u2_rad, n)
    elif impulse_map == "mean":
        raan_dot, _, _ = j2_secular_rates(a_m, e, i_rad, **fast.constants)
        b1 = mean_impulse_matrix([a_m, e, i_rad, raan_rad, argp_rad, u1_rad - argp_rad], fast.j2)
        b2 = mean_impulse_matrix([a_m, e, i_rad, raan_rad + float(raan_dot) * t2, argp2, u2_rad - argp2], fast.j2)
    else:
        raise InputError("impulse_map", impulse_map, "-", "'eq3' or 'mean'")
    accel_t = -0.5 * rho_kg_m3 * (n * a_m) ** 2 if drag_e_vector else 0.0  # per unit dB [m/s^2]
    if accel_t:
        drag_12[2:4] += drag_e_vector_m(accel_t, u1_rad, u2_rad, n, rate)
        drag_2e[2:4] += drag_e_vector_m(accel_t, u2_rad, u2_rad + rate * e24_s, n, rate)
    m_e2 = np.concatenate([phi_12 @ b1, b2, drag_12[:, None]], axis=1)
    m_e24 = phi_2e @ m_e2
    m_e24[:, 6] += drag_2e
    return ReleaseArc(fast=fast, n_rad_s=n, u_rate_rad_s=rate, u1_rad=float(u1_rad),
                      u2_rad=float(u2_rad), ue_rad=float(u2_rad + rate * e24_s), t2_s=t2, te_s=te,
                      phi_12=phi_12, phi_2e=phi_2e, drag_12_m=drag_12, drag_2e_m=drag_2e,
                      m_e2=m_e2, m_e24=m_e24, a_m=float(a_m), e=float(e), i_rad=float(i_rad),
                      argp2_rad=argp2, drag_rates_per_db=rates, drag_accel_t_per_db=accel_t,
                      argp1_rad=float(argp_rad), impulse_1=np.asarray(b1, dtype=float))


def mission_arc(mission, design=None, fast: FastDynamics | None = None) -> ReleaseArc:
    """The release arc of a :class:`safesep.mission.schema.Mission` (its design by default) under
    the fast dynamics ``fast`` (default: the mission's, :func:`safesep.dynamics.fastdynamics.fast_dynamics`:
    ``[dynamics] fast_model`` and the drag of ``[drag]``), E24 ``montecarlo.e24_hours`` after burn 2.
    The Keplerian model is the paper's (Eq. 3 impulses); the J2 model uses the mean-element impulse
    map (:func:`mean_impulse_matrix`), since its ROE are mean ROE, and the drag's short-period
    e-vector change (:func:`drag_e_vector_m`)."""

    d = design_separation(mission) if design is None else design
    fast = fast_dynamics(mission) if fast is None else fast
    return release_arc(d.a_m, mission.carrier.eccentricity, mission.carrier.inclination_deg * DEG_RAD,
                       d.u1_rad, d.u2_rad, mission.montecarlo.e24_hours * 3600.0, fast,
                       raan_rad=mission.carrier.raan_deg * DEG_RAD)
