"""The truth engine's releases (issue 31): both bodies of each release propagated in full
(:func:`propagate`, the one call of the propagator) or carried by the model's expansion
(:mod:`safesep.truth.expansion`) where it holds, and the mean ROE and curvilinear trajectory that
every physical field is computed from. :mod:`safesep.truth.engine` runs them in chunks."""

from __future__ import annotations

import math
import os
from collections import OrderedDict
from dataclasses import replace

import numpy as np

from .. import status
from ..errors import InputError
from ..engine.executors import run_tasks
from ..dynamics.relative import curvilinear_path, finite_samples, stand_in
from .expansion import DESIGN_POINTS, SPAN_DESIGN_POINTS, Expansion, contract_check, fit_expansion, parameters
from .fields import PHYSICAL_FIELDS, CameraSetup, _concat, _drift_fields, _ranges, _with_status, trajectory_fields
from .nonlinear import SAFETY_CASE, NonlinearModel, TruthSettings, executed_impulses, mean_aroe_m

__all__ = ["propagate", "expansion_of", "check_expansion", "check_span_expansion", "merge_checks",
           "truth_fields_of_samples", "CHECK_SAMPLES", "CONTRACT"]

def propagate(nm: NonlinearModel, dv1, dv2_carrier, b_deployed, t, settings: TruthSettings):
    """Both bodies of each sample at times ``t``: states ``(r_c, v_c, r_d, v_d)`` each
    ``(3, N, T)`` and a status ``(N,)``, each sample with its own executed impulses ``(3, N)``
    [m/s] and deployed B [m^2/kg] ``(N,)``, at the tolerance and lanes of ``settings``. A
    negative B (the SPEC's dispersion of dB can give one when dB_nom is close to -B_carrier) is
    not propagated: NaN and :data:`safesep.status.NEGATIVE_B`. The one call of the propagator by
    the truth engine (the place to swap the integrator)."""
    from ..dynamics.propagation import propagate_release  # here: heyoka loads with the first propagation
    size = dv1.shape[1]
    r0 = np.broadcast_to(np.asarray(nm.r0_m)[:, None], (3, size))
    v0 = np.broadcast_to(np.asarray(nm.v0_m_s)[:, None], (3, size))
    b = np.asarray(b_deployed, dtype=float) if nm.drag else np.full(size, nm.b_carrier_m2_kg)
    st = np.where(b >= 0.0, status.OK, status.NEGATIVE_B).astype(np.uint8)
    good = np.flatnonzero(st == status.OK)  # lanes step on their own: leaving samples out changes no other
    if good.size == 0:
        return tuple(np.full((3, size, t.size), np.nan) for _ in range(4)), st
    res = propagate_release(r0[:, good], v0[:, good], dv1[:, good], np.full(good.size, nm.t2_s),
                            dv2_carrier[:, good], t, nm.force_model(nm.b_carrier_m2_kg),
                            b_deployed_m2_kg=b[good], batch_size=int(settings.lanes), tol=float(settings.tol))
    st[good] = np.asarray(getattr(res, "status", np.zeros(good.size, dtype=np.uint8)), dtype=np.uint8)
    if good.size == size:  # every sample propagated: the propagator's arrays as they are (no copy)
        return tuple(np.asarray(res[k], dtype=float) for k in range(4)), st
    states = [np.full((3, size, t.size), np.nan) for _ in range(4)]
    for k in range(4):
        states[k][:, good] = np.asarray(res[k], dtype=float)
    return tuple(states), st



def _propagated(nm: NonlinearModel, dv1, dv2, db, settings: TruthSettings):
    """Both bodies of executed releases (impulses ``(3, N)`` [m/s], dB ``(N,)``) at the nodes of
    ``settings``: nodes, the index of burn 2, states, status (the one rule: not OK where the
    propagation failed or a state is not finite) and the finite samples."""
    t = nm.output_times_s(settings)
    i2 = int(np.flatnonzero(t == nm.t2_s)[0])
    states, st = propagate(nm, dv1, -dv2, db + nm.b_carrier_m2_kg, t, settings)
    finite = finite_samples(states)
    st = np.where(st != status.OK, st, np.where(finite, status.OK, status.NON_FINITE)).astype(np.uint8)
    return t, i2, states, st, finite


def _trajectory(nm: NonlinearModel, t, i2, states, finite, keep_trajectory=False):
    """The mean ROE at E2 and E24 ``(a2, a24)`` (and at every node, ``aroe_t``, with
    ``keep_trajectory``) and the curvilinear trajectory of propagated states."""
    sr_c, sv_c, sr_d, sv_d = stand_in(states, finite)  # harmless states for the conversions, NaN results
    pick = slice(None) if keep_trajectory else [i2, t.size - 1]
    aroe_t = mean_aroe_m(sr_d[..., pick], sv_d[..., pick], sr_c[..., pick], sv_c[..., pick], nm.zonal_degree,
                         nm.mu_m3_s2)
    aroe_t = np.where(finite[None, :, None], aroe_t, np.nan)
    aroe = (aroe_t[:, :, i2], aroe_t[:, :, -1]) if keep_trajectory else (aroe_t[:, :, 0], aroe_t[:, :, 1])
    return aroe, aroe_t, curvilinear_path(nm.force_model(nm.b_carrier_m2_kg), states, finite)


def _fields(nm: NonlinearModel, t, aroe, path, st, camera):
    """The physical fields (with ``status``) of the mean ROE at E2 and E24 and the trajectory."""
    phys = _drift_fields(*aroe) | trajectory_fields(t, *path, nm.t2_s, nm.te24_s, camera, nm.linear.n_rad_s)
    return _with_status(phys, st)


def _physical(nm: NonlinearModel, t, i2, states, st, finite, camera, keep_trajectory=False):
    """The physical fields (with ``status``) of propagated states, the mean ROE at E2 and E24 (and
    at every node with ``keep_trajectory``) and the curvilinear trajectory."""
    aroe, aroe_t, path = _trajectory(nm, t, i2, states, finite, keep_trajectory)
    return _fields(nm, t, aroe, path, st, camera), aroe, aroe_t, path


#: Fitted expansions of the latest models (about 3 MB each): (id of the model, settings' key, p) -> (model,
#: Expansion or None).
_EXPANSIONS: OrderedDict = OrderedDict()


def expansion_of(nm: NonlinearModel, settings: TruthSettings, p_m_s=None, workers=1, p_span_m_s=None):
    """The fitted expansion (:mod:`safesep.truth.expansion`) of ``nm`` at ``settings`` about its
    undispersed release with burn 2 at ``p_m_s`` (default the model's p), or over the span of |p|
    ``p_span_m_s`` (lo, hi) [m/s]: None where the settings ask for none, a design release fails or
    the fit misses its validation releases; fitted once per model, settings and p or span (its
    releases propagated on ``workers`` threads: the same bits)."""
    if not settings.expansion:
        return None
    p_m_s = nm.p_m_s if p_m_s is None else float(p_m_s)
    span = None if p_span_m_s is None else tuple(float(x) for x in p_span_m_s)
    key = (id(nm), settings.key, p_m_s if span is None else span)
    hit = _EXPANSIONS.get(key)
    if hit is not None and hit[0] is nm:
        _EXPANSIONS.move_to_end(key)
        return hit[1]
    full = replace(settings, expansion=0)

    def piece(args):
        t, i2, states, st, finite = _propagated(nm, *args, full)
        aroe, _, path = _trajectory(nm, t, i2, states, finite)
        return path, aroe[0], aroe[1], st == status.OK

    def trajectories(dv1, dv2, db):
        cut = [0, dv1.shape[1] // 2, dv1.shape[1]] if workers > 1 else [0, dv1.shape[1]]
        tasks = {i: (dv1[:, a:b], dv2[:, a:b], db[a:b]) for i, (a, b) in enumerate(zip(cut[:-1], cut[1:]))}
        parts = {}
        run_tasks(piece, tasks, parts.__setitem__, workers=workers)
        got = [parts[i] for i in range(len(tasks))]  # (path (p, v), aroe_e2, aroe_e24, ok) of each piece
        path = tuple(np.concatenate([g[0][k] for g in got], axis=1) for k in (0, 1))
        a2, a24, ok = (np.concatenate([g[j] for g in got], axis=-1) for j in (1, 2, 3))
        return path, a2, a24, ok

    exp = fit_expansion(nm.linear, p_m_s, trajectories, settings.expansion, p_span_m_s=span)
    _EXPANSIONS[key] = (nm, exp)
    while len(_EXPANSIONS) > 32:
        _EXPANSIONS.popitem(last=False)
    return exp


def _expanded(nm: NonlinearModel, exp: Expansion, dv1, dv2, db, settings: TruthSettings, full=None):
    """Releases by the expansion where it holds, the others propagated in full (or taken from
    ``full``, :func:`_propagated` of the same releases when the caller has it): nodes, the index of
    burn 2, the mean ROE at E2 and E24, the trajectory and the status."""
    t = nm.output_times_s(settings)
    i2 = int(np.flatnonzero(t == nm.t2_s)[0])
    n = dv1.shape[1]
    z, inside = _carried(nm, exp, dv1, dv2, db)
    p, v = np.empty((3, n, t.size)), np.empty((3, n, t.size))
    a2, a24, st = np.empty((6, n)), np.empty((6, n)), np.zeros(n, dtype=np.uint8)
    i = np.flatnonzero(inside)
    if i.size:
        p[:, i], v[:, i], a2[:, i], a24[:, i] = exp.evaluate(z[:, i])
    o = np.flatnonzero(~inside)
    if o.size:
        if full is None:
            _, _, states, st[o], finite = _propagated(nm, dv1[:, o], dv2[:, o], db[o], replace(settings, expansion=0))
        else:
            states, st[o], finite = tuple(x[:, o] for x in full[2]), full[3][o], full[4][o]
        (a2[:, o], a24[:, o]), _, (p[:, o], v[:, o]) = _trajectory(nm, t, i2, states, finite)
    return t, i2, (a2, a24), (p, v), st


def _carried(nm: NonlinearModel, exp: Expansion, dv1, dv2, db):
    """The whitened coordinates of releases and where the expansion carries them (inside it, and
    a B the propagator accepts: a negative one is its to flag)."""
    z, inside = exp.coordinates(parameters(dv1, dv2, db))
    if nm.drag:
        inside &= db + nm.b_carrier_m2_kg >= 0.0
    return z, inside


#: Releases of a run propagated in full to bound the expansion's error in that run: half the
#: expanded releases farthest from the centre, half spread evenly over the run.
CHECK_SAMPLES = 64

#: The accuracy contract (issue 31): every physical field within 1 cm (distances and mean ROE) and
#: 1 s (times of the minima; camera fractions times the camera window) of the full propagation.
CONTRACT = {"distance_m": 0.01, "time_s": 1.0, "fraction_s": 1.0}


def check_expansion(nm: NonlinearModel, exp: Expansion, settings: TruthSettings, camera, seed, start, fields,
                    budget=0):
    """The expansion's error bound in a run: the run's physical ``fields`` (samples start.. of
    ``seed``) of :data:`CHECK_SAMPLES` expanded releases against the same releases propagated in
    full at ``settings`` (not among the samples below ``budget``, propagated in full for the
    fidelity budget's trajectory fields already). A dict: counts, the largest differences
    (:func:`contract_check`) and whether they meet :data:`CONTRACT` with the same status."""
    n = int(np.size(fields["status"]))
    dv1, dv2, _, _, db = executed_impulses(nm.linear, seed, start, start + n, nm.p_m_s)
    z, inside = _carried(nm, exp, dv1, dv2, db)
    expanded = int(np.count_nonzero(inside))
    idx = np.flatnonzero(inside & (np.arange(start, start + n) >= budget))  # not those propagated already
    out = {"degree": int(settings.expansion), "terms": exp.terms, "design_releases": DESIGN_POINTS,
           "radius_sigma": exp.radius, "fit_residual_m": exp.fit_residual, "validation_m": exp.validation_m,
           "expanded": expanded,
           "propagated": n - expanded, "checked": 0, "largest": contract_check({}, {}, 0.0),
           "within_contract": True}
    if idx.size == 0:
        return out
    pick = idx[_check_picks(np.sum(z[:, idx] ** 2, axis=0))]
    t, i2, states, st, finite = _propagated(nm, dv1[:, pick], dv2[:, pick], db[pick], replace(settings, expansion=0))
    full = _physical(nm, t, i2, states, st, finite, camera)[0]
    return _checked(out, {k: np.asarray(fields[k])[pick] for k in PHYSICAL_FIELDS},
                    {k: full[k] for k in PHYSICAL_FIELDS}, camera)


def _check_picks(r2):
    """Positions (sorted) of the releases an expansion's check propagates in full, of releases whose
    squared whitened radii are ``r2`` (N,): the :data:`CHECK_SAMPLES` / 2 farthest from the
    expansion's centre and as many spread evenly over them (the two halves may meet)."""
    far = np.argsort(-r2, kind="stable")[:CHECK_SAMPLES // 2]
    even = np.linspace(0, r2.size - 1, min(r2.size, CHECK_SAMPLES // 2)).astype(int)
    return np.unique(np.concatenate([far, even]))


def _checked(out, mine, full, camera):
    """The check record ``out`` with the expanded releases' fields ``mine`` against the same releases
    propagated in full, ``full``: their count, the largest differences (:func:`contract_check`) and
    whether they meet :data:`CONTRACT` with the same status."""
    window = 0.0 if camera is None else float(camera.window_s[1] - camera.window_s[0])
    d = contract_check(mine, full, window)
    same = bool(np.array_equal(mine["status"], full["status"]))
    out.update(checked=int(np.size(mine["status"])), largest=d, same_status=same,
               within_contract=same and all(d[k] <= CONTRACT[k] for k in CONTRACT))
    return out


def check_span_expansion(nm: NonlinearModel, camera, seed, evaluated, p_span_m_s, settings=None, draws=None):
    """The error bound, in a run, of the one expansion of a span of |p| (the p band's, issue 31):
    ``evaluated`` [(indices, p [m/s], fields)], the releases :func:`truth_fields_of_samples` gave
    with ``p_span_m_s``; of those the expansion carried, those of :func:`_check_picks` (half the
    farthest from its centre, half spread evenly over them in the order given) propagated in full at
    their p and compared (:func:`contract_check`), as :func:`check_expansion` checks a run's.
    A dict: counts, the largest differences and whether they meet :data:`CONTRACT` with the same
    status (None: no expansion of the span). ``draws`` as :func:`truth_fields_of_samples`'s."""
    settings = _settings(None, settings)
    exp = expansion_of(nm, settings, p_span_m_s=p_span_m_s)
    if exp is None:
        return None
    carried = []  # (p, sample, its fields, its position in them, its squared whitened radius)
    for idx, p, fields in evaluated:
        idx = np.asarray(idx, dtype=np.int64).reshape(-1)
        if idx.size:
            dv1, dv2, db = _releases_of(nm, seed, idx, p, draws)
            z, inside = _carried(nm, exp, dv1, dv2, db)
            r = np.sum(z * z, axis=0)
            carried += [(float(p), int(i), fields, j, float(r[j])) for j, i in enumerate(idx) if inside[j]]
    out = {"degree": int(settings.expansion), "terms": exp.terms, "design_releases": SPAN_DESIGN_POINTS,
           "radius_sigma": exp.radius, "validation_m": exp.validation_m, "p_span_m_s": list(p_span_m_s),
           "evaluated": int(sum(np.size(i) for i, _, _ in evaluated)), "expanded": len(carried), "checked": 0,
           "largest": contract_check({}, {}, 0.0), "same_status": True, "within_contract": True}
    if not carried:
        return out
    pick = [carried[k][:4] for k in _check_picks(np.array([c[4] for c in carried]))]
    mine, full = {k: [] for k in PHYSICAL_FIELDS}, {k: [] for k in PHYSICAL_FIELDS}
    for p in dict.fromkeys(q for q, _, _, _ in pick):
        group = [(i, f, j) for q, i, f, j in pick if q == p]
        got = truth_fields_of_samples(nm, camera, seed, [i for i, _, _ in group], p, workers=1,
                                      settings=replace(settings, expansion=0), draws=draws)
        for k in PHYSICAL_FIELDS:
            mine[k].append(np.array([np.asarray(f[k])[j] for _, f, j in group]))
            full[k].append(got[k])
    return _checked(out, *({k: np.concatenate(v) for k, v in d.items()} for d in (mine, full)), camera)


def merge_checks(checks):
    """One record of consecutive runs' expansion records (None where none used an expansion)."""
    checks = [c for c in checks if c is not None]
    if not checks:
        return None
    out = dict(checks[-1])
    for k in ("expanded", "propagated", "checked"):
        out[k] = sum(c[k] for c in checks)
    out["within_contract"] = all(c["within_contract"] for c in checks)
    out["fell_back"] = any(c.get("fell_back", False) for c in checks)
    largest = {}
    for kind in CONTRACT:
        worst = max(checks, key=lambda c: c["largest"][kind])
        largest[kind], largest[kind + "_field"] = worst["largest"][kind], worst["largest"][kind + "_field"]
    out["largest"] = largest
    return out


def _settings(tol, settings):
    settings = SAFETY_CASE if settings is None else settings
    if tol is None:
        return settings
    tol = float(tol)
    if not (math.isfinite(tol) and 1e-16 <= tol <= 1e-6):
        raise InputError("tol", tol, "-", "in [1e-16, 1e-6]")
    return replace(settings, tol=tol)


def truth_fields_of_samples(nm: NonlinearModel, camera: CameraSetup, seed, indices, p_m_s, tol=None,
                            settings: TruthSettings | None = None, workers=None, p_span_m_s=None, draws=None):
    """The physical fields (:data:`safesep.truth.fields.PHYSICAL_FIELDS`) of the releases ``indices``
    (sample numbers of the Monte Carlo of ``seed``: the same draws as :func:`run_truth`'s) with
    burn 2 commanded at ``p_m_s`` [m/s] instead of the model's p, at ``settings`` (default the
    safety case's; ``tol`` replaces its tolerance): the envelope's p band propagates again only the
    releases whose events can change with p (issue 30), the accuracy contract compares the safety
    case with :data:`REFERENCE` on its releases. Dict of ``(len(indices),)``; in chunks of
    :data:`_PIECE` releases on ``workers`` threads (default 2 where the machine has them: the bits
    depend on neither). ``p_span_m_s`` (lo, hi) [m/s], a span of |p| holding ``p_m_s``: the releases
    carried by the one expansion of that span (the p band's walk along its grid), else by the
    expansion at ``p_m_s``. ``draws``: the dispersions of samples 0.. of ``seed`` (at least up to
    the largest index), drawn once by a caller that asks again and again (the same bits).

    >>> from safesep.mission.files import default_mission
    >>> from safesep.truth.fields import camera_setup
    >>> m = default_mission()
    >>> nm = NonlinearModel.from_mission(m, "j2+drag", 0.055)
    >>> f = truth_fields_of_samples(nm, camera_setup(m), 1, [3, 1], 0.055)
    >>> from safesep.truth.engine import run_truth
    >>> g = run_truth(m, samples=4, seed=1, model=nm, workers=1).fields
    >>> bool(np.array_equal(f["rn_min_m"], g["rn_min_m"][[3, 1]]))
    True
    """
    idx = np.asarray(indices, dtype=np.int64).reshape(-1)
    if idx.size == 0:
        return {k: np.zeros(0, dtype=np.uint8 if k == "status" else float) for k in PHYSICAL_FIELDS}
    dv1, dv2, db = _releases_of(nm, seed, idx, p_m_s, draws)
    settings = _settings(tol, settings)
    workers = min(2, os.cpu_count() or 1) if workers is None else int(workers)
    exp = None if p_span_m_s is None else expansion_of(nm, settings, workers=workers, p_span_m_s=p_span_m_s)
    exp = expansion_of(nm, settings, p_m_s, workers=workers) if exp is None else exp
    tasks = {i: (nm, camera, settings, exp, dv1[:, a:b], dv2[:, a:b], db[a:b])
             for i, (a, b) in enumerate(_ranges(idx.size, _PIECE))}
    parts = {}
    run_tasks(_fields_task, tasks, parts.__setitem__, workers=workers)
    return _concat([parts[i] for i in range(len(tasks))])


#: Releases per chunk of :func:`truth_fields_of_samples`.
_PIECE = 256


def _fields_task(args):
    """The physical fields of executed releases: expanded where ``exp`` holds, else in full."""
    nm, camera, settings, exp, dv1, dv2, db = args
    if exp is None:
        t, i2, states, st, finite = _propagated(nm, dv1, dv2, db, replace(settings, expansion=0))
        out = _physical(nm, t, i2, states, st, finite, camera)[0]
    else:
        t, i2, aroe, path, st = _expanded(nm, exp, dv1, dv2, db, settings)
        out = _fields(nm, t, aroe, path, st, camera)
    return {k: out[k] for k in PHYSICAL_FIELDS}


#: Widest span of sample numbers drawn at once for :func:`truth_fields_of_samples` (its memory).
_SPAN = 65536


def _releases_of(nm: NonlinearModel, seed, idx, p_m_s, draws=None):
    """Executed impulses dv1, dv2 ``(3, N)`` and dB ``(N,)`` of the releases ``idx`` (sample
    numbers, any order): taken from ``draws`` (:class:`safesep.engine.rng.Dispersions` of samples
    0.. of ``seed``, drawn once by the caller) where given, else drawn a span at a time (a sample's
    draws are the same whatever range holds it), not one call per sample."""
    if draws is not None:
        size = np.size(draws.f1)
        one = lambda x: np.broadcast_to(np.asarray(x, dtype=float), np.shape(x)[:-1] + (size,))[..., idx]  # noqa: E731
        mine = type(draws)(*(one(x) for x in draws))
        r = executed_impulses(nm.linear, seed, 0, idx.size, p_m_s, dispersions=mine)
        return r[0], r[1], r[4]
    dv1, dv2, db = np.empty((3, idx.size)), np.empty((3, idx.size)), np.empty(idx.size)
    order = np.argsort(idx, kind="stable")
    a = 0
    while a < idx.size:
        lo = int(idx[order[a]])
        b = int(np.searchsorted(idx[order], lo + _SPAN, side="left"))
        take = order[a:b]
        r = executed_impulses(nm.linear, seed, lo, int(idx[order[b - 1]]) + 1, p_m_s)
        dv1[:, take], dv2[:, take], db[take] = r[0][:, idx[take] - lo], r[1][:, idx[take] - lo], r[4][idx[take] - lo]
        a = b
    return dv1, dv2, db
