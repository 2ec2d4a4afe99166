"""Rare events of the release: collision probability along the whole timeline and
estimators of small probabilities with a stated relative error (issue 15).

Every sample of the linear Monte Carlo is a function of nine standard normals ``z``
(:data:`NORMAL_ROWS`: f1, f2, the attitude errors of the two maneuvers, dB), drawn from the
engine's streams (:func:`safesep.engine.montecarlo.draw_normals`). The estimators work in that space:

- ``plain``: count / samples (the engine's own run for its events), Wilson interval;
- ``importance``: samples z ~ N(mu, I) with mu the design point (the most likely point of
  the event, found by SLSQP on 0.5 |z|^2 subject to the event margin >= 0), weights
  phi(z) / phi(z - mu) = exp(-mu.z + |mu|^2 / 2) computed exactly; with mu = 0 it is plain
  Monte Carlo sample for sample;
- ``conditional``: for given attitude errors, a da at E2 and a dlambda at E24 are affine
  in the normals of f1, f2 and dB, so the probability of their events is a normal CDF of a
  half-space, integrated exactly; it is averaged over the attitude draws.

Each event has a margin: the event is ``margin > 0`` (metres).

>>> r = conditional_estimate(None, "approach_e2", samples=20000, seed=1)
>>> 1e-4 < r.estimate < 1e-3 and r.relative_error < 0.01
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time

import numpy as np
from scipy import optimize, special

from ...physics.closest import closest_approach
from ...errors import InputError
from ...mission.events import EVENT, engine_events
from ...physics.execution import dispersions_of_normals, executed_impulse
from ...physics.impulses import impulse_roe_change
from ...mission.schema import Mission
from ...mission.files import default_mission
from ...engine.model import Model
from ...engine.outcomes import EVENTS
from ...engine.reference import rows_dict
from ...engine.rng import RNG_BLOCK, SOURCES, Dispersions, dispersion_sigmas, raw_normals
from ...engine.stats import Probability
from ...engine.kernel import simulate_rows

__all__ = [
    "NORMAL_ROWS", "ESTIMATORS", "RARE_EVENTS", "ESTIMATOR_EVENTS", "RareEstimate",
    "hard_body_radii_m", "base_normals", "dispersions_from_normals", "sample_fields", "sample_closest", "event_margin",
    "design_point", "importance_estimate", "conditional_estimate", "plain_estimate", "estimate",
    "run_setup", "sample_blocks",
    "run_estimators",
]

#: Rows of the (9, N) standard normals per source, in :data:`safesep.engine.montecarlo.SOURCES` order.
NORMAL_ROWS = {}
_row = 0
for _s, (_stream, _dims) in SOURCES.items():
    NORMAL_ROWS[_s] = slice(_row, _row + _dims)
    _row += _dims
NORMAL_DIMS = _row

#: The estimators.
ESTIMATORS = ("plain", "importance", "conditional")

#: The engine's events and the contact (minimum 3-D distance below the combined hard-body radius).
RARE_EVENTS = dict(EVENTS, contact=EVENT["recontact"].definition)

#: The engine's events by the engine's name (their margins: the one table of events).
_ENGINE_EVENT = {e.key: e for e in engine_events()}

#: Events each estimator handles (importance needs one connected, nearly half-space region;
#: conditional needs an event affine in f1, f2 and dB).
ESTIMATOR_EVENTS = {
    "plain": tuple(RARE_EVENTS),
    "importance": ("approach_e2", "evaporation_e24", "radar_lost_e24", "overtaken_e24",
                   "rn_distance_below_min_e2", "contact"),
    "conditional": ("approach_e2", "evaporation_e24", "radar_lost_e24", "overtaken_e24"),
}

_Z95 = float(special.ndtri(0.975))

#: Largest |z| of a design point's components (standard deviations): beyond it the linear
#: error model (small attitude angles, Eq. 23) has no meaning.
DESIGN_POINT_BOUND = 40.0


def hard_body_radii_m(mission: Mission):
    """(carrier, deployed, combined) hard-body radius [m] of ``mission`` ([hard_body]).

    >>> round(hard_body_radii_m(default_mission())[2], 4)
    0.7269
    """
    return mission.hard_body.radii_m()


def base_normals(model: Model, seed, start, stop):
    """Standard normals ``(9, stop - start)`` of samples start..stop-1, the engine's draws
    (:func:`safesep.engine.rng.raw_normals`; zeros for a source the model does not draw)."""
    z = raw_normals(model, seed, start, stop)
    return np.concatenate([z[s] for s in SOURCES])


def dispersions_from_normals(model: Model, z):
    """The dispersions (:class:`safesep.engine.rng.Dispersions`) of standard normals ``z`` ``(9, N)``,
    mapped as :func:`safesep.engine.rng.draw_dispersions` maps the engine's draws (a test checks
    that both agree exactly on the engine's normals)."""
    r = NORMAL_ROWS
    return Dispersions(*dispersions_of_normals(z[r["f1"]][0], z[r["f2"]][0], z[r["attitude1"]], z[r["attitude2"]],
                                               z[r["delta_b"]][0], *dispersion_sigmas(model)))


def sample_fields(model: Model, z, p_m_s):
    """Per-sample rows (:data:`safesep.engine.outcomes.ENGINE_FIELDS`, metres) of the normals ``z``
    ``(9, N)`` by the engine's compiled kernel (one definition of the model)."""

    disp = dispersions_from_normals(model, np.asarray(z, dtype=float))
    disp = Dispersions(*(np.ascontiguousarray(x) for x in disp))
    return rows_dict(simulate_rows(model, disp, p_m_s))


def sample_closest(model: Model, z, fields):
    """Closest approach (:func:`safesep.physics.closest.closest_approach`) of the samples ``z`` whose
    outcomes are ``fields``: ROE after the release from the executed impulse, Eqs. (23) and
    (3); ROE after the second maneuver as at E2."""
    eps1 = model.sigma_att_rad * z[NORMAL_ROWS["attitude1"]]
    dv1 = np.stack(np.broadcast_arrays(*executed_impulse(fields["f1"], *eps1, *model.dv1_rtn_m_s)))
    aroe1 = impulse_roe_change(dv1, model.u1_rad, model.n_rad_s)
    aroe2 = np.stack([fields[k] for k in ("ada_e2", "adlambda_e2", "adex_e2", "adey_e2", "adix_e2", "adiy_e2")])
    c = model.drag_m_per_delta_b * fields["delta_b"]
    return closest_approach(aroe1, aroe2, model.u1_rad, model.u2_rad, model.ue_rad, model.n_rad_s, c)


def event_margin(model: Model, event, fields, closest=None, radius_m=None):
    """Margin [m] of ``event`` per sample: the event holds where it is > 0 (NaN: never), the
    continuous form of :func:`safesep.engine.outcomes.event_flags` (a test checks that both flag
    the same samples). ``contact`` needs ``closest`` (:func:`sample_closest`) and the
    combined radius ``radius_m``."""
    th = model.thresholds()
    if event == "contact":  # the table's recontact event on the linear closest approach
        return EVENT["recontact"].margin({"d3_min_m": closest["overall_m"]}, th._replace(contact_radius_m=radius_m))
    if event not in _ENGINE_EVENT:
        raise InputError("--event", event, "-", "one of " + ", ".join(RARE_EVENTS))
    return _ENGINE_EVENT[event].margin(fields, th)


def _margin_of(model, event, z, p_m_s, radius_m):
    fields = sample_fields(model, z, p_m_s)
    closest = sample_closest(model, z, fields) if event == "contact" else None
    return event_margin(model, event, fields, closest, radius_m)


@dataclass
class RareEstimate:
    """A probability estimate with its estimator, 95 % interval and error measures."""

    event: str
    estimator: str
    estimate: float
    ci95: list
    samples: int
    relative_error: float
    effective_samples: float  # plain Monte Carlo samples with the same standard error, p (1 - p) / se^2
    kish_effective_samples: float  # (sum w)^2 / sum w^2 of the weights (diagnostic of the shift)
    seconds: float = 0.0
    shift: list = field(default_factory=list)
    count: int | None = None

    def to_dict(self):
        d = {"estimate": self.estimate, "ci95": list(self.ci95), "samples": self.samples,
             "relative_error": self.relative_error, "effective_samples": self.effective_samples,
             "kish_effective_samples": self.kish_effective_samples, "estimator": self.estimator,
             "seconds": self.seconds}
        if self.count is not None:
            d["count"] = self.count
        if self.shift:
            d["shift"] = list(self.shift)
            d["shift_norm"] = float(np.linalg.norm(self.shift))
        return d


def _check_event(estimator, event):
    if estimator not in ESTIMATORS:
        raise InputError("--estimator", estimator, "-", "one of " + ", ".join(ESTIMATORS))
    if event not in ESTIMATOR_EVENTS[estimator]:
        why = {"importance": "one mean shift covers only a connected, nearly half-space event",
               "conditional": "only events affine in f1, f2 and dB"}.get(estimator, "")
        raise InputError("--event", event, "-", f"one of {', '.join(ESTIMATOR_EVENTS[estimator])} "
                         f"for the {estimator} estimator ({why})" if why else
                         f"one of {', '.join(ESTIMATOR_EVENTS[estimator])}")


def run_setup(mission, samples, seed, p_m_s, model=None):
    """The run's mission, model (``model``, or the mission's), samples, seed and |p|, checked."""
    mission = default_mission() if mission is None else mission
    mc = mission.montecarlo
    samples = mc.samples if samples is None else int(samples)
    seed = mc.seed if seed is None else int(seed)
    p = mc.p_m_s if p_m_s is None else abs(float(p_m_s))
    if not 1 <= samples <= 10 ** 10:
        raise InputError("--samples", samples, "-", f"in [1, {10 ** 10:g}]")
    if not 0 <= seed < 2 ** 63:
        raise InputError("--seed", seed, "-", "in [0, 2**63)")
    if not (math.isfinite(p) and p <= 10.0):
        raise InputError("--p", p, "m/s", "in [0, 10]")
    return mission, Model.from_mission(mission) if model is None else model, samples, seed, p


def sample_blocks(samples):
    """(start, stop) of the consecutive blocks of :data:`safesep.engine.rng.RNG_BLOCK` samples of a run."""
    b = 0
    while b < samples:
        e = min(samples, b + RNG_BLOCK)
        yield b, e
        b = e


def design_point(mission: Mission | None, event, p_m_s=None, model=None):
    """Design point of ``event`` in the space of the standard normals: the z nearest the
    origin with margin(z) >= 0 (SLSQP within |z_k| <= :data:`DESIGN_POINT_BOUND` from the
    linearised design point and, for ``contact``, from f1 = 0 too; the nearest feasible
    result is kept). Returns ``(9,)``."""
    mission, model, _, _, p = run_setup(mission, 1, 0, p_m_s, model)
    radius = hard_body_radii_m(mission)[2]
    active = np.zeros(NORMAL_DIMS, dtype=bool)
    for s in model.active_sources():
        active[NORMAL_ROWS[s]] = True
    idx = np.flatnonzero(active)

    def full(x):
        z = np.zeros((NORMAL_DIMS, 1))
        z[idx, 0] = x
        return z

    def g(x):
        return float(_margin_of(model, event, full(x), p, radius)[0])

    x0 = np.zeros(idx.size)
    g0 = g(x0)
    h = 1e-4
    grad = np.array([(g(x0 + h * e) - g(x0 - h * e)) / (2 * h) for e in np.eye(idx.size)])
    gn = float(grad @ grad)
    start = x0 if gn == 0.0 else -g0 * grad / gn
    starts = [start]
    f1_row = NORMAL_ROWS["f1"].start
    if event == "contact" and model.sigma_f1 > 0 and f1_row in idx:  # the push missing: f1 = 0
        s0 = np.zeros(idx.size)
        s0[list(idx).index(f1_row)] = -1.0 / model.sigma_f1
        starts.append(s0)
    x, best = start, math.inf
    for s0 in starts:
        res = optimize.minimize(lambda v: 0.5 * float(v @ v), s0, jac=lambda v: v, method="SLSQP",
                                bounds=[(-DESIGN_POINT_BOUND, DESIGN_POINT_BOUND)] * idx.size,
                                constraints=[{"type": "ineq", "fun": g}], options={"maxiter": 200, "ftol": 1e-12})
        norm = float(res.x @ res.x)
        if res.success and g(res.x) >= -1e-6 * (1.0 + abs(g0)) and norm < best:
            x, best = res.x, norm
    mu = np.zeros(NORMAL_DIMS)
    mu[idx] = x
    return mu


def importance_estimate(mission: Mission | None, event, samples=None, seed=None, p_m_s=None, shift=None, model=None):
    """Importance sampling of ``event`` with a mean shift (default: :func:`design_point`).

    Sample i is the engine's draw x_i plus the shift mu, weighted by
    w_i = phi(x_i + mu) / phi(x_i) = exp(-mu.x_i - |mu|^2 / 2). Estimate mean(1{event} w),
    95 % interval from its standard error (normal approximation), relative error = standard
    error / estimate, effective samples = the plain Monte Carlo samples that give the same
    error, p (1 - p) / se^2, and Kish's (sum w)^2 / sum w^2 of the weights. With ``shift``
    zero it is plain Monte Carlo sample for sample. One shift covers the region around one
    design point: for an event reached in several separate ways (a small minimum distance)
    the estimate is that of the most likely way and can be low.
    """
    _check_event("importance", event)
    t0 = time.perf_counter()
    mission, model, samples, seed, p = run_setup(mission, samples, seed, p_m_s, model)
    radius = hard_body_radii_m(mission)[2]
    mu = design_point(mission, event, p, model) if shift is None else np.asarray(shift, dtype=float).reshape(NORMAL_DIMS)
    mu2 = float(mu @ mu)
    s1 = s2 = sw = sw2 = 0.0
    count = 0
    for b, e in sample_blocks(samples):
        x = base_normals(model, seed, b, e)
        hit = _margin_of(model, event, x + mu[:, None], p, radius) > 0.0
        with np.errstate(under="ignore"):  # a weight below 1e-308 is 0 to the sums
            w = np.exp(-(mu @ x) - 0.5 * mu2) if mu2 > 0.0 else np.ones(e - b)
            iw = np.where(hit, w, 0.0)
            s1 += float(np.sum(iw))
            s2 += float(np.dot(iw, iw))
            sw += float(np.sum(w))
            sw2 += float(np.dot(w, w))
        count += int(np.count_nonzero(hit))
    return _from_sums("importance", event, samples, s1, s2, sw, sw2, count, time.perf_counter() - t0, mu)


def _from_sums(estimator, event, n, s1, s2, sw, sw2, count, seconds, mu=None):
    """The estimate from the sums of the samples' values and squares. Honest for any ``n``: one
    sample (no spread to measure) gives the interval [0, 1], no event sampled [0, NaN], and NaN (``null``, "n/a") for a relative error or effective sample count that the
    samples do not determine (an unknown upper end is NaN too); an interval always holds its
    estimate and stays in [0, 1]."""
    est = s1 / n
    se = math.sqrt(max(0.0, s2 / n - est * est) / n)
    kish = sw * sw / sw2 if sw2 > 0 else 0.0
    if n < 2 or est <= 0.0:  # no spread from one sample (nothing known: [0, 1]); no event sampled (no upper end)
        ci = [0.0, 1.0] if n < 2 else [0.0, math.nan]
        return RareEstimate(event, estimator, est, ci, n, math.nan, math.nan, kish, seconds,
                            [] if mu is None else [float(v) for v in mu], count)
    rel = se / est
    plain_eq = est * (1.0 - est) / (se * se) if se > 0 else math.nan
    ci = [max(0.0, est - _Z95 * se), min(1.0, max(est, est + _Z95 * se))]
    return RareEstimate(event, estimator, est, ci, n, rel, plain_eq,
                        kish, seconds, [] if mu is None else [float(v) for v in mu], count)


def conditional_estimate(mission: Mission | None, event, samples=None, seed=None, p_m_s=None, model=None):
    """Conditional (semi-analytic) estimate of an event affine in f1, f2 and dB.

    For each of the engine's draws of the attitude errors, the event's margin is
    m = alpha + b1 z1 + b2 z2 + b3 z3 in the standard normals of f1, f2 and dB (a da at E2
    and a dlambda at E24 are affine in the impulse factors, Eq. 23, and in the drag scale,
    Eqs. 24-25; the coefficients come from the model at four points), so
    P(m > 0 | attitude) = Phi(alpha / |b|) exactly; the estimate is its mean over the
    samples, with the standard error of that mean; effective samples p (1 - p) / se^2.
    """
    _check_event("conditional", event)
    t0 = time.perf_counter()
    mission, model, samples, seed, p = run_setup(mission, samples, seed, p_m_s, model)
    rows = [NORMAL_ROWS[s].start for s in ("f1", "f2", "delta_b")]
    s1 = s2 = 0.0
    for b, e in sample_blocks(samples):
        x = base_normals(model, seed, b, e)
        x[rows] = 0.0
        alpha = _margin_of(model, event, x, p, None)
        var = np.zeros_like(alpha)
        for r in rows:
            xe = x.copy()
            xe[r] = 1.0
            var += (_margin_of(model, event, xe, p, None) - alpha) ** 2
        sd = np.sqrt(var)
        prob = np.where(sd > 0, special.ndtr(np.divide(alpha, sd, out=np.zeros_like(alpha), where=sd > 0)),
                        (alpha > 0).astype(float))
        s1 += float(np.sum(prob))
        s2 += float(np.dot(prob, prob))
    n = samples
    return _from_sums("conditional", event, n, s1, s2, float(n), float(n), None, time.perf_counter() - t0)


def plain_estimate(mission: Mission | None, event, samples=None, seed=None, p_m_s=None, model=None):
    """Plain Monte Carlo: count / samples with the Wilson interval (the engine's run for its
    events; the closest approach of each sample for ``contact``)."""
    _check_event("plain", event)
    t0 = time.perf_counter()
    mission, model, samples, seed, p = run_setup(mission, samples, seed, p_m_s, model)
    if event in EVENTS:
        from ...engine.montecarlo import run_montecarlo
        count = run_montecarlo(mission, samples=samples, seed=seed, p_m_s=p, model=model).probabilities[event].count
    else:
        count = importance_estimate(mission, event, samples, seed, p, shift=np.zeros(NORMAL_DIMS), model=model).count
    return _plain_from_probability(event, Probability.from_counts(count, samples), time.perf_counter() - t0)


def _plain_from_probability(event, pr: Probability, seconds):
    est, n = pr.estimate, pr.samples
    rel = math.sqrt((1.0 - est) / (n * est)) if est > 0 else math.nan  # no event: the relative error is unknown
    return RareEstimate(event, "plain", est, list(pr.ci95), n, rel, float(n), float(n), seconds, [], pr.count)


def estimate(mission: Mission | None, event, estimator="plain", samples=None, seed=None, p_m_s=None, model=None):
    """``event``'s probability by ``estimator`` (one of :data:`ESTIMATORS`); ``model``: the
    mission's :class:`Model`, if already made."""
    _check_event(estimator, event)
    fn = {"plain": plain_estimate, "importance": importance_estimate, "conditional": conditional_estimate}[estimator]
    return fn(mission, event, samples, seed, p_m_s, model=model)


# ---------------------------------------------------------------------------------------
# Command line (`safesep montecarlo --estimator ... --event ...`)


def run_estimators(mission: Mission | None, estimator="plain", events=None, samples=None, seed=None, p_m_s=None):
    """Estimates of ``events`` (default: all the estimator handles) as one JSON-ready dict,
    the shape of ``safesep montecarlo --json`` (probabilities: estimate, ci95, samples, plus
    relative_error and effective_samples). Every event is checked before any run."""
    estimator = "plain" if estimator is None else estimator
    if estimator not in ESTIMATORS:
        raise InputError("--estimator", estimator, "-", "one of " + ", ".join(ESTIMATORS))
    events = list(ESTIMATOR_EVENTS[estimator] if not events else events)
    for ev in events:
        _check_event(estimator, ev)
    mission, _, samples, seed, p = run_setup(mission, samples, seed, p_m_s)
    plain = None
    if estimator == "plain" and any(ev in EVENTS for ev in events):  # one engine run for all its events
        from ...engine.montecarlo import run_montecarlo
        t0 = time.perf_counter()
        plain = run_montecarlo(mission, samples=samples, seed=seed, p_m_s=p)
        plain_s = time.perf_counter() - t0
    probs = {}
    for ev in events:
        if plain is not None and ev in EVENTS:
            probs[ev] = _plain_from_probability(ev, plain.probabilities[ev], plain_s).to_dict()
        else:
            probs[ev] = estimate(mission, ev, estimator, samples, seed, p).to_dict()
    return {"mission": mission.name, "samples": samples, "seed": seed, "p_m_s": p, "estimator": estimator,
            "probabilities": probs, "event_definitions": {ev: RARE_EVENTS[ev] for ev in events}}


