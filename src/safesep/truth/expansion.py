"""The truth model by expansion (issue 31): every release's relative trajectory as a cubic
polynomial of its dispersions about the undispersed release, fitted once per model to
releases propagated in full.

A release of the Monte Carlo differs from the undispersed one by its seven executed
parameters ``q = (dv1 (3) [m/s], dv2 (3) [m/s], dB [m^2/kg])`` (Eq. 23, the SPEC's
dispersions). Its outputs at the truth engine's nodes (the curvilinear relative position and
rate, ``(3, T)`` each, and the mean ROE at E2 and E24, ``(6,)`` each: everything the physical
fields are computed from) are smooth functions of q. Park and Scheeres (2006) carry such
functions to second order by state transition tensors; here the polynomial is of degree 3 and
its coefficients come from a least-squares fit to a fixed design of releases propagated in full
(a response surface: the truncation error is spread over the design's range instead of growing
from zero at the centre). Measured on the built-in mission (``benchmarks/bench_nonlinear.py``):
degree 2 misses by 14 mm at 3.3 sigma, degree 3 by 0.01 mm over 2 000 releases.

Coordinates: ``z = W (q - q0)``, the dispersions whitened by their covariance at the undispersed
release (the Jacobian of Eq. 23 and the dB rule in the nine standard normals of the SPEC's
draws; directions without spread, e.g. no dB dispersion, are left out). The design: 512
normal deviates of 1.6 sigma (a fixed seed: the fit is a property of the model), out to about 7
sigma. A release is expanded when its ``|z|`` is at
most :data:`VALID_RADIUS` and it lies in the spread's span (a p other than the model's moves dv2
out of the design: propagated in full); all others are propagated in full. The polynomial is
evaluated in blocks of :data:`BLOCK` rows of one shape, so that a release's bits depend on
neither the chunking nor the other releases.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from ..engine.rng import dispersion_sigmas
from ..physics.execution import dispersions_of_normals, executed_impulse

__all__ = ["DEGREE", "DESIGN_POINTS", "VALID_RADIUS", "BLOCK", "SPAN_SIGMA", "SPAN_RADIUS", "Expansion", "whitening",
           "design_parameters", "fit_expansion", "parameters"]

#: Degree of the polynomial (3: the measured choice, see the module docstring).
DEGREE = 3
#: Releases propagated in full for the fit (about four per coefficient of the cubic in 7 dimensions).
DESIGN_POINTS = 512
#: The design's spread in standard deviations of the dispersions (points out to about 7 sigma).
DESIGN_SCALE = 1.6
#: Seed of the design's normal deviates (fixed: the fit is a property of the model).
DESIGN_SEED = 31
#: Largest whitened distance ``|z|`` [sigma] of an expanded release (1e5 draws reach about 5.6).
VALID_RADIUS = 6.0
#: Releases propagated in full to validate a fit: half at the largest expanded distance.
VALIDATION_POINTS = 32
#: The fit's largest error on them [m] (a tenth of the accuracy contract's centimetre), else no expansion.
VALIDATION_TOLERANCE_M = 1e-3
#: Rows per evaluation block (one matrix shape for every block: the same arithmetic for every row).
BLOCK = 256
#: An expansion over a span of |p| (the envelope's p band): the span's ends at this many standard
#: deviations from its middle, releases expanded to :data:`SPAN_RADIUS` (the span's end plus a
#: release's own 5.6 sigma, the largest of 1e5 draws, within it), the fit on more releases.
SPAN_SIGMA = 3.0
SPAN_RADIUS = 8.0
SPAN_DESIGN_POINTS = 768


def parameters(dv1, dv2, db):
    """The executed parameters ``q`` ``(7, N)``: dv1, dv2 (RTN, m/s) and dB (m^2/kg)."""
    return np.vstack([np.asarray(dv1, dtype=float), np.asarray(dv2, dtype=float),
                      np.asarray(db, dtype=float).reshape(1, -1)])


def _q_of_normals(model, p_m_s, normals):
    """q of the nine standard normals (f1, f2, attitude 1 (3), attitude 2 (3), dB): Eq. (23)."""
    z_f1, z_f2, a1, a2, z_db = normals[0], normals[1], normals[2:5], normals[5:8], normals[8]
    f1, f2, eps1, eps2, db = dispersions_of_normals(z_f1, z_f2, a1, a2, z_db, *dispersion_sigmas(model))
    dv1 = np.stack(executed_impulse(f1, *eps1, *model.dv1_rtn_m_s))
    dv2 = np.stack(executed_impulse(f2, *eps2, *model.commanded_dv2_m_s(abs(float(p_m_s)))))
    return parameters(dv1, dv2, db)


def whitening(model, p_m_s, p_span_m_s=None):
    """``(q0 (7,), W (d, 7), W+ (7, d))``: the undispersed release's parameters and the map to
    whitened coordinates ``z = W (q - q0)`` (and back, ``q = q0 + W+ z``) of the model's
    dispersions (:class:`safesep.engine.model.Model`) with burn 2 at ``p_m_s``. With a span of
    |p| ``p_span_m_s`` (lo, hi) [m/s] instead: about the undispersed release at its middle, the
    covariance stretched along the commanded burn 2's change over the span, the span's ends
    :data:`SPAN_SIGMA` from the middle (the releases of every |p| of the span in one expansion).

    >>> from safesep.mission.files import default_mission
    >>> from safesep.truth.nonlinear import NonlinearModel
    >>> nm = NonlinearModel.from_mission(default_mission(), "j2+drag")
    >>> q0, w, back = whitening(nm.linear, nm.p_m_s)
    >>> w.shape, bool(np.allclose(w @ back, np.eye(w.shape[0])))
    ((7, 7), True)
    """
    if p_span_m_s is not None:
        lo, hi = (abs(float(x)) for x in p_span_m_s)
        p_m_s = 0.5 * (lo + hi)
        ends = _q_of_normals(model, hi, np.zeros((9, 1))) - _q_of_normals(model, lo, np.zeros((9, 1)))
    q0 = _q_of_normals(model, p_m_s, np.zeros((9, 1)))[:, 0]
    eye = np.eye(9)
    jac = (_q_of_normals(model, p_m_s, eye) - _q_of_normals(model, p_m_s, -eye)) / 2.0  # exact: linear in each
    if p_span_m_s is not None:  # the span's half as SPAN_SIGMA standard deviations of one more normal
        jac = np.hstack([jac, ends / (2.0 * SPAN_SIGMA)])
    lam, u = np.linalg.eigh(jac @ jac.T)
    keep = lam > 1e-14 * max(float(lam.max()), 1e-300)
    lam, u = lam[keep], u[:, keep]
    return q0, (u / np.sqrt(lam)).T, u * np.sqrt(lam)


def design_parameters(q0, back, points=DESIGN_POINTS, scale=DESIGN_SCALE, seed=DESIGN_SEED):
    """The fit's releases: ``(q (7, points), z (d, points))``, ``points`` normal deviates of ``scale`` sigma (numpy's PCG64 generator, fixed ``seed``)."""
    z = scale * np.random.Generator(np.random.PCG64(seed)).standard_normal((back.shape[1], points))
    return q0[:, None] + back @ z, z


def _product(m, x):
    """``m @ x`` summed in a fixed order (a matrix product's rounding depends on its shape: one
    release's coordinates would depend on how many are converted with it)."""
    out = m[:, :1] * x[:1]
    for j in range(1, m.shape[1]):
        out = out + m[:, j:j + 1] * x[j:j + 1]
    return out


def _powers(d, degree):
    return [c for k in range(degree + 1) for c in itertools.combinations_with_replacement(range(d), k)]


def _basis(z, powers):
    """Monomials of ``z`` ``(d, N)``: ``(N, len(powers))``, each a product in a fixed order."""
    out = np.empty((z.shape[1], len(powers)))
    for j, c in enumerate(powers):
        col = np.ones(z.shape[1])
        for i in c:
            col = col * z[i]
        out[:, j] = col
    return out


@dataclass(frozen=True)
class Expansion:
    """A fitted expansion of one model at one setting: ``evaluate`` gives the outputs of releases."""

    q0: np.ndarray  # (7,)
    w: np.ndarray  # (d, 7)
    back: np.ndarray  # (7, d)
    powers: tuple
    coef: np.ndarray  # (terms, 6 T + 12)
    y0: np.ndarray  # (6 T + 12,): the design's mean outputs
    nodes: int  # T
    fit_residual: float  # largest residual of the fit on the design [m]
    radius: float = VALID_RADIUS
    validation_m: float = math.nan  # largest error on the validation releases [m]

    @property
    def terms(self) -> int:
        return len(self.powers)

    def coordinates(self, q):
        """``(z (d, N), inside (N,))``: whitened coordinates of ``q`` ``(7, N)`` and where the
        expansion holds (``|z| <= radius`` and ``q`` in the spread's span)."""
        dq = np.asarray(q, dtype=float) - self.q0[:, None]
        z = _product(self.w, dq)
        off = np.max(np.abs(dq - _product(self.back, z)), axis=0)
        scale = np.maximum(np.abs(self.q0), 1e-12)[:, None]
        inside = np.all(np.isfinite(z), axis=0) & (np.sqrt(np.sum(z * z, axis=0)) <= self.radius) & \
            (off <= 1e-9 * np.max(scale))
        return z, inside

    def evaluate(self, z):
        """Outputs of releases at ``z`` ``(d, N)``: ``(p (3, N, T), v (3, N, T), aroe_e2 (6, N),
        aroe_e24 (6, N))`` [m, m/s, m] (:func:`_outputs`' layout)."""
        n = z.shape[1]
        y = np.empty((n, self.y0.size))
        block = np.zeros((z.shape[0], BLOCK))
        for a in range(0, n, BLOCK):
            k = min(BLOCK, n - a)
            block[:, :k], block[:, k:] = z[:, a:a + k], 0.0
            y[a:a + k] = (_basis(block, self.powers) @ self.coef)[:k] + self.y0
        return _unpack(y, self.nodes)


def _outputs(path, a2, a24):
    """One row per release: p and v (3 T each), the mean ROE at E2 and E24 (6 each)."""
    p, v = path
    n = p.shape[1]
    return np.hstack([p.transpose(1, 0, 2).reshape(n, -1), v.transpose(1, 0, 2).reshape(n, -1), a2.T, a24.T])


def _unpack(y, nodes):
    n, t3 = y.shape[0], 3 * nodes
    p = y[:, :t3].reshape(n, 3, nodes).transpose(1, 0, 2)
    v = y[:, t3:2 * t3].reshape(n, 3, nodes).transpose(1, 0, 2)
    return p, v, y[:, 2 * t3:2 * t3 + 6].T, y[:, 2 * t3 + 6:].T


def _validation_z(d, points=VALIDATION_POINTS, radius=VALID_RADIUS, seed=DESIGN_SEED + 1):
    """Validation coordinates: half on the sphere ``|z| = radius`` (the edge of what is expanded),
    half inside it (radius times a uniform fraction of the radius)."""
    g = np.random.Generator(np.random.PCG64(seed))
    z = g.standard_normal((d, points))
    z /= np.sqrt(np.sum(z * z, axis=0))
    frac = np.where(np.arange(points) < points // 2, 1.0, g.uniform(0.0, 1.0, points))
    return z * radius * frac


def _position_error_m(y_fit, y_true, nodes):
    """Largest 3-D error of the relative positions and of the mean ROE (metres) between two
    sets of output rows."""
    t3, n = 3 * nodes, y_fit.shape[0]
    dp = (y_fit[:, :t3] - y_true[:, :t3]).reshape(n, 3, nodes)
    return max(float(np.max(np.sqrt(np.sum(dp * dp, axis=1)))), float(np.max(np.abs(y_fit - y_true)[:, 2 * t3:])))


def fit_expansion(model, p_m_s, trajectories, degree=DEGREE, points=DESIGN_POINTS, p_span_m_s=None):
    """Fit the expansion of a truth model: ``trajectories(dv1, dv2, db)`` propagates releases in
    full and returns ``(path (p, v), aroe_e2, aroe_e24, ok (N,))`` (the truth engine's). Every
    design and validation release must propagate, and the fit must meet its
    :data:`VALIDATION_POINTS` validation releases within :data:`VALIDATION_TOLERANCE_M` (else
    ``None``: the releases are propagated in full). ``p_span_m_s`` (lo, hi): one expansion for
    every |p| of the span (:func:`whitening`; :data:`SPAN_RADIUS`, :data:`SPAN_DESIGN_POINTS`)."""
    radius = VALID_RADIUS if p_span_m_s is None else SPAN_RADIUS
    points = points if p_span_m_s is None else max(points, SPAN_DESIGN_POINTS)
    q0, w, back = whitening(model, p_m_s, p_span_m_s)
    q, z = design_parameters(q0, back, points)
    zv = _validation_z(z.shape[0], radius=radius)
    qa = np.hstack([q, q0[:, None] + back @ zv])
    path, a2, a24, ok = trajectories(qa[0:3], qa[3:6], qa[6])
    if not np.all(ok):
        return None
    ya = _outputs(path, a2, a24)
    y, yv = ya[:points], ya[points:]
    y0 = y.mean(axis=0)  # the fit of the deviations from the design's mean (the digits of the small ones)
    powers = tuple(_powers(z.shape[0], degree))
    a = _basis(z, powers)
    qm, r = np.linalg.qr(a)
    coef = np.linalg.solve(r, qm.T @ (y - y0))
    nodes = int(path[0].shape[2])
    exp = Expansion(q0, w, back, powers, coef, y0, nodes, _position_error_m(a @ coef + y0, y, nodes), radius)
    zc, _ = exp.coordinates(q0[:, None] + back @ zv)
    p, v, e2, e24 = exp.evaluate(zc)
    error = _position_error_m(_outputs((p, v), e2, e24), yv, nodes)
    return replace(exp, validation_m=error) if error <= VALIDATION_TOLERANCE_M else None


def contract_check(expanded, propagated, camera_window_s):
    """Largest differences of the expanded releases' physical fields from the same releases
    propagated in full (dicts of ``(N,)``): ``{"distance_m", "time_s", "fraction_s"}`` (camera
    fractions times the camera window) and the field of each."""
    out = {}
    for kind in ("distance_m", "time_s", "fraction_s"):
        out[kind], out[kind + "_field"] = 0.0, None
    for k in propagated:
        if k == "status":
            continue
        a, b = np.asarray(expanded[k], dtype=float), np.asarray(propagated[k], dtype=float)
        both = np.isfinite(a) & np.isfinite(b)
        d = float(np.max(np.abs(a[both] - b[both]))) if np.any(both) else 0.0
        if np.any(np.isnan(a) != np.isnan(b)):
            d = math.inf
        kind = "time_s" if k.endswith("_t_s") else "fraction_s" if k.endswith("_frac") else "distance_m"
        if kind == "fraction_s":
            d *= camera_window_s
        if out[kind + "_field"] is None or d > out[kind]:
            out[kind], out[kind + "_field"] = d, k
    return out
