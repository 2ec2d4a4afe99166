"""The R-N separation of every pair under the dispersions (issue 34): the minimum R-N distance of
a pair's relative e/i vectors, its standard deviation and its sigma level, in closed form.

Two bodies whose mean along-track separation vanishes (an along-track crossing, or the early
phase right after the later release) are kept apart by their relative motion in the R-N plane
(D'Amico and Montenbruck 2006, "Proximity operations of formation-flying spacecraft using an
eccentricity/inclination vector separation", JGCD 29(3); the SPEC's ROE -> RTN map with a da = 0):

    r_R = -a de cos(u - phi),   r_N = a di sin(u - theta)

(a de, phi and a di, theta the magnitudes and phases of the relative e and i vectors). With the
vectors parallel (theta = phi) the motion is an ellipse of semi-axes a de and a di about the
origin (anti-parallel, theta = phi + pi, the same ellipse run the other way), and the minimum R-N
distance is

    d = min(|a de|, |a di|)

(Eq. 26 of the paper, :func:`safesep.physics.safety.min_rn_distance`, in that case). The relative
e/i vectors are affine in the ejections and burns (Eq. 3; drag changes a da and a dl only), so a
pair's 4-vector v = (a dex, a dey, a dix, a diy) is v0 + W z with z the whitened inputs
(:func:`safesep.campaign.separation.whitened`: speed error sigma_f, attitude error sigma_att of
each executed impulse, Eq. 23) and covariance C = W W^T. To first order d moves with the error
of the smaller vector along its own direction u_s (the perpendicular error turns the vectors,
which lowers d at second order only while the two magnitudes differ):

    sigma_d^2 = u_s^T C_ss u_s

(C_ss the 2 x 2 block of the smaller vector, :func:`parallel_rn_sigma`). At any angle d is
Eq. (26) and sigma_d^2 = g^T C g with g its gradient in v (:func:`rn_sigma`, the same where
parallel; the angle's error enters at first order there). The pair's **R-N level** is
k = (d - min_distance_m) / sigma_d and its probability of an R-N distance below min_distance_m
Phi((min_distance_m - d) / sigma_d). Tested against the Monte Carlo's Eq. (26) per sample.
Eq. (26) takes a da = 0, as the paper does: a pair that drifts relative to the other has its R-N
ellipse shifted radially by a da, and its 3-D minimum can fall below d (the level is no bound there;
the Monte Carlo's 3-D distance is the measure).

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -0.6, 0.8]},
...     {"name": "B", "direction_rtn": [0, -0.6, 0.8], "release_time_s": 1200.0}]})
>>> r = pair_rn_separation(c, [(1, 2)])
>>> [round(float(r[k][0]), 1) for k in ("de_m", "di_m", "rn_m", "sigma_m")], abs(round(float(r["angle_deg"][0]), 3))
([1885.4, 1256.9, 1256.9, 88.9], 180.0)
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from ..physics.safety import min_rn_distance
from .pairs import pair_list
from .separation import body_roe, input_covariance, whitened

__all__ = ["pair_ei", "parallel_rn_sigma", "rn_sigma", "pair_rn_separation", "CHUNK_PAIRS", "GRADIENT_STEP"]

#: Pairs whose 4 x 4 covariance is formed at once (memory: 4 x M rows per pair).
CHUNK_PAIRS = 512
#: The step of :func:`rn_sigma`'s central differences, a fraction of the vectors' size [-].
GRADIENT_STEP = 1e-6


def pair_ei(campaign):
    """Per body the relative e/i vector (a dex, a dey, a dix, a diy) [m] (N + 1, 4) at the window's
    end on the nominal inputs and its whitened rows W (N + 1, 4, M') [m] (C = W W^T per pair's
    difference): :func:`safesep.campaign.separation.body_roe`, :func:`safesep.campaign.separation.whitened`."""
    plan = campaign.plan
    mu, g = body_roe(campaign, float(plan.u_of_t(plan.window_end_t_s)))
    blocks, drag_var = input_covariance(campaign)
    nb, m = g.shape[0], g.shape[2]
    w = whitened(g[:, 2:6, :].reshape(nb * 4, m), blocks, drag_var)
    return mu[:, 2:6], w.reshape(nb, 4, -1)


def parallel_rn_sigma(v_m, cov_m2):
    """First-order standard deviation [m] (...) of min(|a de|, |a di|) for relative e/i vectors
    ``v_m`` (4, ...) [m] with covariance ``cov_m2`` (4, 4, ...) [m^2] (module text): the
    variance of the smaller vector's error along its own direction.

    >>> import numpy as np
    >>> v = np.array([300.0, 0.0, 600.0, 0.0])
    >>> float(parallel_rn_sigma(v, np.diag([4.0, 9.0, 16.0, 25.0])))
    2.0
    """
    v = np.asarray(v_m, dtype=float)
    cov = np.asarray(cov_m2, dtype=float)
    de, di = np.hypot(v[0], v[1]), np.hypot(v[2], v[3])
    use_e = de <= di
    mag = np.where(use_e, de, di)
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = np.where(use_e, v[0], v[2]) / mag
        uy = np.where(use_e, v[1], v[3]) / mag
    ux, uy = np.where(mag > 0.0, ux, 1.0), np.where(mag > 0.0, uy, 0.0)
    cxx = np.where(use_e, cov[0, 0], cov[2, 2])
    cyy = np.where(use_e, cov[1, 1], cov[3, 3])
    cxy = np.where(use_e, cov[0, 1], cov[2, 3])
    return np.sqrt(np.maximum(ux * ux * cxx + 2.0 * ux * uy * cxy + uy * uy * cyy, 0.0))


def rn_sigma(v_m, cov_m2):
    """First-order standard deviation [m] (...) of the Eq. (26) minimum R-N distance of relative e/i
    vectors ``v_m`` (4, ...) [m] at any angle, with covariance ``cov_m2`` (4, 4, ...) [m^2]:
    sqrt(g^T C g), g the gradient of Eq. (26) (central differences of
    :func:`safesep.physics.safety.min_rn_distance`, steps of :data:`GRADIENT_STEP` of the vectors'
    size); for parallel vectors :func:`parallel_rn_sigma` (tested).

    >>> import numpy as np
    >>> round(float(rn_sigma(np.array([300.0, 0.0, 600.0, 0.0]), np.diag([4.0, 9.0, 16.0, 25.0]))), 6)
    2.0
    """
    v = np.asarray(v_m, dtype=float)
    cov = np.asarray(cov_m2, dtype=float)
    h = GRADIENT_STEP * np.maximum(np.hypot(np.hypot(v[0], v[1]), np.hypot(v[2], v[3])), 1.0)
    g = np.empty_like(v)
    for c in range(4):
        step = np.zeros_like(v)
        step[c] = h
        up, down = (np.concatenate([np.zeros((2,) + v.shape[1:]), v + sg * step]) for sg in (1.0, -1.0))
        g[c] = (np.nan_to_num(min_rn_distance(up)) - np.nan_to_num(min_rn_distance(down))) / (2.0 * h)
    return np.sqrt(np.maximum(np.einsum("a...,ab...,b...->...", g, cov, g), 0.0))


def pair_rn_separation(campaign, pairs=None):
    """Per pair (``pairs`` of (i, j), default every pair in :func:`safesep.campaign.pairs.pair_list`
    order), arrays (P,): ``de_m``, ``di_m`` the magnitudes [m] of the relative e and i vectors,
    ``angle_deg`` the angle between them [deg] (0: parallel, +/-180: anti-parallel), ``rn_m`` the Eq. (26) minimum R-N
    distance [m], ``sigma_m`` its first-order standard deviation [m] (:func:`rn_sigma`),
    ``level`` (rn_m - min_distance_m) / sigma_m [-] and ``p_below`` the probability of an R-N
    distance below min_distance_m (module text)."""
    v_b, w_b = pair_ei(campaign)
    pairs = pair_list(len(campaign.sats) + 1) if pairs is None else [tuple(p) for p in pairs]
    i = np.array([p[0] for p in pairs], dtype=int)
    j = np.array([p[1] for p in pairs], dtype=int)
    v = (v_b[j] - v_b[i]).T  # (4, P)
    cov = np.empty((4, 4, len(pairs)))
    for lo in range(0, len(pairs), CHUNK_PAIRS):
        sl = slice(lo, lo + CHUNK_PAIRS)
        w = w_b[j[sl]] - w_b[i[sl]]  # (p, 4, M')
        cov[:, :, sl] = np.einsum("pam,pbm->abp", w, w)
    rn = np.nan_to_num(min_rn_distance(np.concatenate([np.zeros((2, v.shape[1])), v])), nan=0.0)
    sigma = rn_sigma(v, cov)
    d_min = campaign.min_distance_m()
    de, di = np.hypot(v[0], v[1]), np.hypot(v[2], v[3])
    angle = np.degrees(np.arctan2(v[0] * v[3] - v[1] * v[2], v[0] * v[2] + v[1] * v[3]))
    with np.errstate(divide="ignore", invalid="ignore"):
        level = np.where(sigma > 0.0, (rn - d_min) / sigma, np.where(rn > d_min, np.inf, -np.inf))
        p_below = np.where(sigma > 0.0, ndtr((d_min - rn) / sigma), (rn < d_min).astype(float))
    return {"de_m": de, "di_m": di, "angle_deg": angle, "rn_m": rn, "sigma_m": sigma, "level": level,
            "p_below": p_below}
