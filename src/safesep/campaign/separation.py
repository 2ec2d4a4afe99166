"""The separation of every pair at the identification time under the dispersions (issue 34): its
mean, its standard deviation, its sigma level and its probability of being lost, in closed form.

A pair's mean along-track separation at the identification time, A = a dl - 1.5 a da w + 0.75 c w^2
(the pair's ROE, :func:`safesep.campaign.pairs.along_track_separation_m`; Eq. 2, Eq. 3 of each
ejection and carrier burn, Eqs. 24-25 of each body's drag), is affine in the inputs of
:class:`safesep.campaign.pairs.Inputs`: each body's A_b = A_b(nominal) + G_b (inputs - nominal), and
a pair's A = A_j - A_i. ``G`` is found by the linear model itself, one unit step of each input
(exact for an affine map, to round-off). The inputs' dispersions to first order: an executed
impulse (Eq. 23, e = (f - 1) dv + f [eps] dv) has the covariance

    C = sigma_f^2 dv dv^T + sigma_att^2 (|dv|^2 I - dv dv^T)

(f - 1 ~ N(0, sigma_f^2), each attitude angle ~ N(0, sigma_att^2), independent), a drag scale c has
(sigma_B c)^2 (the Monte Carlo's draws, :func:`safesep.campaign.montecarlo.draw_inputs`). A pair's
standard deviation is sigma = sqrt(g C g^T), g = G_j - G_i (the stage's drag and burns, shared,
cancel where they should). Gaussian to first order, the pair loses separability (|A| < s, s =
``separability_m``) with probability

    P = Phi((s - mu) / sigma) - Phi((-s - mu) / sigma)

and its **sigma level** is k = (|mu| - s) / sigma: the number of standard deviations between its
mean separation and the limit (negative: lost nominally). A limit on P per pair,
``[campaign] design_max_probability``, is the level k = Phi^-1(1 - P) (:func:`required_level`; the
default 1e-3 is 3.09 sigma), which the sequence design (:mod:`safesep.campaign.sequence`) must give
every pair. Tested against the Monte Carlo (its mean, standard deviation and counts).

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]},
...     {"name": "B", "direction_rtn": [0, 1, 0], "release_time_s": 600.0}], "campaign": {"window_h": 6.0}})
>>> s = pair_separation(c)
>>> [round(float(x)) for x in s["mu_m"]], [round(float(x)) for x in s["sigma_m"]], round(required_level(1e-3), 3)
([372971, -360579, -733550], [36836, 36581, 51909], 3.09)
"""

from __future__ import annotations

from statistics import NormalDist

import numpy as np
from scipy.special import ndtr

from .pairs import Inputs, body_events, nominal_inputs, pair_list, roe_at

__all__ = ["required_level", "body_roe", "body_along_track", "impulse_covariance", "input_covariance", "whitened", "pair_separation",
           "level_of"]


def required_level(max_probability):
    """The sigma level k = Phi^-1(1 - P) [-] of a largest probability ``max_probability`` per pair."""
    return NormalDist().inv_cdf(1.0 - float(max_probability))


def level_of(mu_m, sigma_m, separability_m):
    """Sigma level (|mu| - s) / sigma [-] (broadcasts; inf where sigma is 0 and |mu| > s)."""
    mu, sg = np.abs(np.asarray(mu_m, dtype=float)), np.asarray(sigma_m, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (mu - separability_m) / sg
    return np.where(sg > 0.0, k, np.where(mu > separability_m, np.inf, -np.inf))


def body_roe(campaign, u_rad=None):
    """Each body's mean ROE [m] (N + 1, 6) at ``u_rad`` (default the identification time's u) on
    the nominal inputs, and its gradient ``G`` (N + 1, 6, M) over the M = 3 N + 3 K + N + 1 inputs
    (satellites' impulses R, T, N, the burns' impulses, the bodies' drag scales, in that order):
    the linear model is affine in them, so one unit step of each gives G exactly (to round-off)."""
    plan = campaign.plan
    nom = nominal_inputs(campaign)
    n_sat, n_burn = nom.dv_sats_m_s.shape[0], nom.dv_burns_m_s.shape[0]
    m = 3 * n_sat + 3 * n_burn + n_sat + 1
    steps = np.eye(m)
    sats = nom.dv_sats_m_s + steps[:3 * n_sat].reshape(n_sat, 3, m)
    burns = nom.dv_burns_m_s + steps[3 * n_sat:3 * (n_sat + n_burn)].reshape(n_burn, 3, m)
    drag = nom.drag_scale_m + steps[3 * (n_sat + n_burn):]
    inputs = Inputs(np.concatenate([nom.dv_sats_m_s, sats], axis=2), np.concatenate([nom.dv_burns_m_s, burns], axis=2),
                    np.concatenate([nom.drag_scale_m, drag], axis=1))
    hist = body_events(plan, inputs)
    u = float(plan.u_of_t(plan.identification_t_s)) if u_rad is None else float(u_rad)
    a = np.stack([roe_at(hist, inputs, b, u) for b in range(n_sat + 1)])  # (N + 1, 6, 1 + M)
    return a[:, :, 0], a[:, :, 1:] - a[:, :, :1]


def body_along_track(campaign):
    """Each body's mean along-track position [m] (N + 1,) at the identification time (relative to
    the reference orbit, :mod:`safesep.campaign.pairs`) on the nominal inputs, and its gradient
    ``G`` (N + 1, M) over the inputs of :func:`body_roe`."""
    mu, g = body_roe(campaign)
    return mu[:, 1], g[:, 1, :]


def impulse_covariance(dv_m_s, sigma_f, sigma_att_rad):
    """First-order covariance [m^2/s^2] (3, 3) of the executed impulse of Eq. (23) (module text)."""
    dv = np.asarray(dv_m_s, dtype=float)
    outer = np.outer(dv, dv)
    return sigma_f ** 2 * outer + sigma_att_rad ** 2 * (float(dv @ dv) * np.eye(3) - outer)


def input_covariance(campaign):
    """The inputs' covariance in :func:`body_along_track`'s order, block diagonal (module text): the
    impulses' blocks (N + K, 3, 3) [m^2/s^2] and the drag scales' variances (N + 1,) [m^2]."""
    p = campaign.plan
    sat_sig, (sig_f2, sig_att2) = campaign.sigmas()
    blocks = [impulse_covariance(dv, sf, sa) for (sf, sa), dv in zip(sat_sig, p.dv_rtn_m_s)]
    blocks += [impulse_covariance(dv, sig_f2, sig_att2) for dv in p.burn_dv_rtn_m_s]
    sig_b = campaign.mission.errors.delta_b_sigma_fraction
    on = p.drag_m_per_b != 0.0 and sig_b > 0.0
    drag = (sig_b * p.drag_m_per_b * np.asarray(p.b_m2_kg, dtype=float)) ** 2 if on else np.zeros(len(p.b_m2_kg))
    return np.array(blocks).reshape(-1, 3, 3), drag


def whitened(g, blocks, drag_var):
    """g L (B, M) with C = L L^T (block by block: L = V sqrt(lambda) of each 3 x 3 block)."""
    lam, vec = np.linalg.eigh(blocks)  # (K, 3), (K, 3, 3)
    root = vec * np.sqrt(np.maximum(lam, 0.0))[:, None, :]
    k = blocks.shape[0]
    imp = np.einsum("bkr,krc->bkc", g[:, :3 * k].reshape(g.shape[0], k, 3), root).reshape(g.shape[0], 3 * k)
    return np.concatenate([imp, g[:, 3 * k:] * np.sqrt(drag_var)], axis=1)


def pair_separation(campaign, pairs=None):
    """Per pair (``pairs`` of (i, j), default every pair in :func:`safesep.campaign.pairs.pair_list`
    order): ``mu_m`` the nominal mean along-track separation A_j - A_i [m] at the identification
    time, ``sigma_m`` its standard deviation [m], ``level`` its sigma level [-] and ``p_lost`` the
    probability that |A| < separability_m (module text); arrays (P,)."""
    mu_b, g = body_along_track(campaign)
    blocks, drag_var = input_covariance(campaign)
    pairs = pair_list(len(campaign.sats) + 1) if pairs is None else [tuple(p) for p in pairs]
    i = np.array([p[0] for p in pairs], dtype=int)
    j = np.array([p[1] for p in pairs], dtype=int)
    gl = whitened(g, blocks, drag_var)  # per body g L, per pair sigma = |g_j L - g_i L|
    sigma = np.sqrt(np.sum(np.square(gl[j] - gl[i]), axis=1))
    mu = mu_b[j] - mu_b[i]
    s = campaign.separability_m()
    with np.errstate(divide="ignore", invalid="ignore"):
        p_lost = np.where(sigma > 0.0, ndtr((s - mu) / sigma) - ndtr((-s - mu) / sigma),
                          (np.abs(mu) < s).astype(float))
    return {"mu_m": mu, "sigma_m": sigma, "level": level_of(mu, sigma, s), "p_lost": np.clip(p_lost, 0.0, 1.0)}
