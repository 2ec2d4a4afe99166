"""The admissible p band on the truth model from ONE truth run (issue 30).

A truth run at |p| = p_ref gives every release's physical fields. At another |p| only burn 2
changes: the carrier's commanded tangential component (Eq. 19), executed with the release's own
f2 and attitude errors (Eq. 23). Each release's events at p are found without propagating all
releases again:

- the drift fields (aδa at E2, aδλ at E24) move with p by the linear model's exact per-sample
  slope (its ROE are affine in p: :func:`safesep.truth.nonlinear.linear_epochs` at two p); the
  truth model's slope differs from it by the J2 and drag terms of the p-induced drift, a small
  fraction of it (``DRIFT_SLACK``);
- the minima after burn 2 (R-N, and the 3-D distance, which is at least the R-N distance) move
  by at most the size of the p-induced relative orbit: |Δaδa| + |Δaδe| + |Δaδi| in the R-N plane
  (Eq. 2 and the SPEC's ROE -> RTN map), times ``BOUND_FACTOR``;
- the early phase (release to burn 2) does not depend on p at all.

Every release whose event could change between p_ref and p by these bounds is propagated again
with the truth model at p (:func:`safesep.truth.engine.truth_fields_of_samples`); the others keep
their flags, which the bounds prove. The counts at every p are then the truth model's, and the
cost is one truth run plus the few releases near a threshold. ``tests/test_envelope.py`` checks
the bounds against direct truth runs at other p.

The band is judged where the drift events pass first (an approach or an evaporation limit out of
reach needs no minimum); at the other grid values the minima are not evaluated (status "drift").
"""

from __future__ import annotations

import math

import numpy as np

from ... import status
from ...engine.stats import wilson_interval
from ...mission.events import EVENT_TABLE, flag, physical_rows
from ...truth.engine import truth_fields_of_samples
from ...truth.nonlinear import executed_impulses, linear_epochs

__all__ = ["p_slopes", "band_rows", "judge_grid", "judge_p", "hard_events", "grid_span_m_s", "DRIFT_SLACK", "BOUND_FACTOR",
           "BOUND_SLACK_M"]

#: Relative error allowed to the linear slope of aδa at E2 and of aδλ at E24 on the truth model,
#: and metres on top (measured in tests/test_envelope.py: 1e-4 and 4e-3 of the change).
DRIFT_SLACK = {"ada_e2_m": (2e-3, 0.5), "adlambda_e24_m": (0.02, 5.0)}
#: Factor and metres on the bound of the minima's change with p.
BOUND_FACTOR = 1.5
BOUND_SLACK_M = 5.0
#: Fields that move with p (the rest of a row is p-independent or bounded).
DRIFT_FIELDS = ("ada_e2_m", "adlambda_e24_m")


def hard_events(acceptance, table=EVENT_TABLE):
    """The judged, hard (not advisory) events of ``table``: (event, threshold [-], source)."""
    out = []
    for e in table:
        if e.acceptance is None:
            continue
        value, source, advisory, _ = acceptance.threshold(e.acceptance)
        if not advisory:
            out.append((e, float(value), source))
    return out


def p_slopes(model, seed, samples, p_ref_m_s, step_m_s=1e-3):
    """Per-sample slopes [m per m/s] of the linear model's ROE at E2 and E24 with |p| ``(6, N)``
    each (exact: affine in p), for samples 0..N-1 of ``seed``."""
    out = []
    for p in (p_ref_m_s, p_ref_m_s + step_m_s):
        dv1, dv2, _, _, db = executed_impulses(model, seed, 0, samples, p)
        out.append(linear_epochs(model, dv1, dv2, db))
    (x2a, x24a), (x2b, x24b) = out
    return (x2b - x2a) / step_m_s, (x24b - x24a) / step_m_s


def _rn_bound_m(s2, dp):
    """Bound [m] of the change of an R-N distance between p and p + dp (per sample; dp a number or ``(N,)``)."""
    amp = np.abs(s2[0]) + np.hypot(s2[2], s2[3]) + np.hypot(s2[4], s2[5])
    return BOUND_FACTOR * amp * np.abs(dp) + BOUND_SLACK_M


def band_rows(ref, slopes, p_m_s, p_ref_m_s, th, *, minima=True):
    """The rows at ``p_m_s`` estimated from the truth fields ``ref`` at ``p_ref_m_s`` and the
    slopes ``(s2, s24)``, and the indices whose events the estimate cannot settle (to be
    propagated again): ``(rows, candidates)``."""
    s2, s24 = slopes
    dp = float(p_m_s) - np.asarray(p_ref_m_s, dtype=float)  # per sample: each release's last exact p
    rows = {k: np.array(v, copy=True) for k, v in ref.items()}
    rows["ada_e2_m"] = ref["ada_e2_m"] + s2[0] * dp
    rows["adlambda_e24_m"] = ref["adlambda_e24_m"] + s24[1] * dp
    (ra, ka), (rl, kl) = DRIFT_SLACK["ada_e2_m"], DRIFT_SLACK["adlambda_e24_m"]
    near = (np.abs(th.want * rows["ada_e2_m"]) < ra * np.abs(s2[0] * dp) + ka) | (
        np.abs(th.want * rows["adlambda_e24_m"] - th.evaporation_m) < rl * np.abs(s24[1] * dp) + kl)
    if minima:
        low = ref["rn_min_after_burn2_m"] - _rn_bound_m(s2, dp)
        # after burn 2 the 3-D distance is at least the R-N distance; before it nothing depends on p
        near |= low < max(th.min_rn_m, th.contact_radius_m)
        rows["rn_min_after_burn2_m"] = np.where(near, rows["rn_min_after_burn2_m"], low)
        rows["d3_min_m"] = np.where(near, rows["d3_min_m"], np.fmin(ref["d3_min_before_burn2_m"], low))
    ok = ref["status"] == status.OK
    return rows, np.flatnonzero(near & ok & (dp != 0.0))


def _flags(rows, events, th):
    r = physical_rows(rows)
    return {e.name: flag(e, r, th) for e, _, _ in events}


def _judged(flags, events, samples, undecided=None):
    """Counts, 95 % upper bounds and admissibility; with ``undecided`` indices, the bounds over
    every outcome of those samples: (judged, decided, proven inadmissible)."""
    out, lo_ok, hi_ok = {}, True, True
    for e, thr, source in events:
        f = flags[e.name]
        n = int(np.count_nonzero(f))
        if undecided is not None and undecided.size:
            settled = n - int(np.count_nonzero(f[undecided]))
            lo_ok &= wilson_interval(settled, samples)[1] <= thr
            hi_ok &= wilson_interval(settled + undecided.size, samples)[1] <= thr
        out[e.name] = {"count": n, "upper95": float(wilson_interval(n, samples)[1]), "threshold": thr,
                       "source": source}
    ratio = max((c["upper95"] / c["threshold"] if c["threshold"] > 0 else math.inf) for c in out.values())
    decided = undecided is None or not undecided.size or not lo_ok or hi_ok
    admissible = bool(ratio <= 1.0) if undecided is None or not undecided.size else bool(hi_ok)
    return {"samples": samples, "events": out, "admissible": admissible, "ratio": float(ratio)}, decided, not lo_ok


#: Releases propagated again per batch when a |p| may be proven inadmissible part way
#: (:func:`judge_p`'s ``stop_early``): the first batch, doubled after each.
FIRST_BATCH = 256


def _likely_first(rows, cand, minima):
    """``cand`` ordered with the releases most likely to hold an event first: the smallest estimated
    R-N minimum after burn 2 (the minima's bound), else as given."""
    if not minima or cand.size < 2:
        return cand
    return cand[np.argsort(rows["rn_min_after_burn2_m"][cand], kind="stable")]


def judge_p(evaluate, ref, slopes, p, p_ref_m_s, th, events, *, minima=True, exact=False, state=None,
            stop_early=False):
    """One |p| judged on the truth model: the estimated rows, and the releases the estimate
    cannot settle propagated again at p, unless (``exact=False``) the settled ones alone decide
    the admissibility. ``stop_early`` (with ``exact=False``): the releases propagated again in
    batches, the most likely events first (:func:`_likely_first`), until the events found prove p
    inadmissible (then ``exact`` is False: the counts are those found plus the estimate of the
    rest); an admissible p is always settled in full, as without it. ``state`` (fields, p per
    sample): each release's last exact fields, which the releases propagated again here update (a
    walk along the grid bounds each release from its nearest exact p). Returns (judged, releases
    propagated again)."""
    samples = int(ref["status"].size)
    if state is not None:
        ref, p_ref_m_s = state
    rows, cand = band_rows(ref, slopes, p, p_ref_m_s, th, minima=minima)
    if not exact and cand.size:
        judged, decided, _ = _judged(_flags(rows, events, th), events, samples, cand)
        if decided:
            return dict(judged, exact=False), 0
    order = _likely_first(rows, cand, minima) if stop_early and not exact else cand
    a, size = 0, (FIRST_BATCH if stop_early and not exact else max(order.size, 1))
    while a < order.size:
        part = order[a:a + size]
        fields = evaluate(part, p)
        rows = _replace(rows, part, fields)
        if state is not None:
            for k in ref:
                if k in fields:
                    ref[k][part] = fields[k]
            p_ref_m_s[part] = p
        a, size = a + part.size, 2 * size
        if a < order.size:
            judged, _, inadmissible = _judged(_flags(rows, events, th), events, samples, order[a:])
            if inadmissible:
                return dict(judged, exact=False), a
    judged, _, _ = _judged(_flags(rows, events, th), events, samples)
    return dict(judged, exact=True), int(cand.size)


def judge_grid(nm, camera, seed, ref, slopes, p_ref_m_s, grid_m_s, th, events, *, extra=(), evaluate=None):
    """Every grid |p| judged on the truth model (module docstring): ``{p: {"events", "admissible",
    "ratio", "exact", "minima", "repropagated"}}`` and the total of releases propagated again.
    ``extra``: values of p judged exactly in full (counts of every event); ``evaluate(idx, p)``:
    the fields of releases ``idx`` at p (default :func:`safesep.truth.engine.truth_fields_of_samples`
    with the one expansion of the grid's span, :func:`grid_span_m_s`; a caller's own, or a test's
    stand-in)."""
    ps = sorted(set(float(x) for x in grid_m_s) | set(float(x) for x in extra))
    span = grid_span_m_s(ps, p_ref_m_s)
    evaluate = evaluate or (lambda idx, p: truth_fields_of_samples(nm, camera, seed, idx, p, p_span_m_s=span))
    drift = [(e, t, s) for e, t, s in events if set(e.needs) <= set(DRIFT_FIELDS) | {"ada_e2", "adlambda_e24"}]
    out, total = {}, 0
    up = [p for p in ps if p >= p_ref_m_s]
    down = [p for p in reversed(ps) if p < p_ref_m_s]
    for walk in (up, down):  # outward from p_ref: each release bounded from its nearest exact p
        state = ({k: np.array(v, copy=True) for k, v in ref.items()}, np.full(ref["status"].size, float(p_ref_m_s)))
        for p in walk:
            full = p in extra
            first, n1 = judge_p(evaluate, ref, slopes, p, p_ref_m_s, th, drift, minima=False, state=state)
            total += n1
            if not first["admissible"] and not full:
                out[p] = dict(first, repropagated=n1, minima=False)
                continue
            # once the band holds an admissible p, the schedule chooses among admissible ones only:
            # an inadmissible p needs no more than the events that prove it
            early = any(g["admissible"] and g["minima"] for g in out.values())
            judged, n2 = judge_p(evaluate, ref, slopes, p, p_ref_m_s, th, events, exact=full, state=state,
                                 stop_early=early)
            total += n2
            out[p] = dict(judged, repropagated=n1 + n2, minima=True)
    return out, total


def grid_span_m_s(grid_m_s, p_ref_m_s):
    """The span (lo, hi) [m/s] of |p| over a band's grid and its reference |p|: the releases
    propagated again anywhere on it are carried by one expansion
    (:func:`safesep.truth.engine.truth_fields_of_samples`)."""
    ps = [abs(float(x)) for x in grid_m_s] + [abs(float(p_ref_m_s))]
    return min(ps), max(ps)


def _replace(rows, idx, fields):
    if fields is None:
        return rows
    for k in rows:
        if k in fields:
            rows[k][idx] = fields[k]
    return rows
