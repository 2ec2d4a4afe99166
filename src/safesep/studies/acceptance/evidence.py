"""Per-sample evidence of a report run, from the per-sample outcomes the nominal run wrote (the
same samples the report's statistics come from, never a second draw or a second run):

- the count of samples with ANY of approach (E2) and evaporation (E24), the event whose
  binomial interval the risk needs (a sum of two counts can exceed the sample count);
- the paired comparison of two values of p on the same samples: the discordant samples
  (the event under one p and not the other) and the exact McNemar p-value;
- the any-event counts over the p grid of Table 3.

Each sample's a da (E2) and a dlambda (E24) are affine in |p| (Eqs. 19 and 23); the engine
writes their slopes with the sample (:data:`safesep.engine.outcomes.SLOPE_FIELDS`), so the outcomes
at any other p come from :func:`safesep.engine.outcomes.sweep_affine`, the one definition the exact
sweep uses too. The per-sample flags are checked against the engine's own counts, so that the
two never disagree silently.
"""

from __future__ import annotations

import numpy as np

from ...engine.outcomes import EVENTS, event_flags, sweep_affine
from ...engine.stats import Probability, mcnemar_exact

__all__ = ["risk_event_flags", "load_outcomes", "any_event", "paired_comparison", "grid_any_counts", "RISK_EVENTS"]

#: Samples handled at once over the p grid (bounded memory: samples x grid booleans).
GRID_BLOCK = 65536

#: The events the risk of Table 3 combines.
RISK_EVENTS = ("approach_e2", "evaporation_e24")


def load_outcomes(path):
    """The structured per-sample array written by ``run_montecarlo(samples_path=...)``."""
    return np.load(path, mmap_mode="r")


def _columns(rows, a=0, b=None):
    return {f: np.asarray(rows[f][a:b], dtype=float) for f in rows.dtype.names}


def risk_event_flags(rows, thresholds):
    """Per-sample flags of the risk events (approach at E2, evaporation at E24) at the run's
    own p, for :class:`safesep.engine.outcomes.Thresholds` ``thresholds``:
    :func:`safesep.engine.outcomes.event_flags`, the one definition."""
    flags = dict(zip(EVENTS, event_flags(_columns(rows), thresholds)))
    return {e: flags[e] for e in RISK_EVENTS}


def _affine_flags(cols, p_m_s, thresholds, grid):
    """event -> (samples, grid) flags of the risk events at every |p| of ``grid`` [m/s], from
    rows computed at ``p_m_s`` with their slopes (:func:`safesep.engine.outcomes.sweep_affine`)."""
    aff = sweep_affine(cols, p_m_s, thresholds)
    g = np.asarray(grid, dtype=float)[None, :]
    return {e: (aff[e][0][:, None] + aff[e][1][:, None] * g) > aff[e][2] for e in RISK_EVENTS}


def _checked(flags, result):
    """The flags, after checking that they count what the engine counted."""
    for event, f in flags.items():
        if int(np.count_nonzero(f)) != result.probabilities[event].count:
            raise AssertionError(f"per-sample {event} flags disagree with the run's count")
    return flags


def any_event(rows, thresholds, result):
    """:class:`Probability` of approach OR evaporation over the samples of ``result``."""
    flags = _checked(risk_event_flags(rows, thresholds), result)
    union = flags["approach_e2"] | flags["evaporation_e24"]
    return Probability.from_counts(int(np.count_nonzero(union)), union.size)


def paired_comparison(rows, result, p_b_m_s, thresholds):
    """The run's p (A) against another |p| (B, [m/s]) on the same samples, per event and for
    "any of the risk events": counts, discordant samples and the exact McNemar p-value.
    B's outcomes come from each sample's slopes."""
    fa = _checked(risk_event_flags(rows, thresholds), result)
    fb = {e: f[:, 0] for e, f in _affine_flags(_columns(rows), float(result.p_m_s), thresholds, [p_b_m_s]).items()}
    fa["any"] = fa["approach_e2"] | fa["evaporation_e24"]
    fb["any"] = fb["approach_e2"] | fb["evaporation_e24"]
    out = {}
    for event in ("approach_e2", "evaporation_e24", "any"):
        a, b = fa[event], fb[event]
        only_a = int(np.count_nonzero(a & ~b))
        only_b = int(np.count_nonzero(b & ~a))
        out[event] = {"count_a": int(np.count_nonzero(a)), "count_b": int(np.count_nonzero(b)),
                      "only_a": only_a, "only_b": only_b, "p_value": mcnemar_exact(only_a, only_b)}
    return {"p_a_m_s": float(result.p_m_s), "p_b_m_s": float(p_b_m_s), "samples": int(result.samples),
            "test": "exact McNemar (two-sided binomial test of the discordant samples)", "events": out}


def grid_any_counts(rows, result, thresholds, grid, sweep_counts):
    """Counts over the p ``grid`` [m/s] of samples with approach, evaporation and either of
    them, from each sample's outcomes and slopes. Returns a dict event -> int64 counts over
    the grid, or None when the approach or evaporation counts differ anywhere from the exact
    sweep's ``sweep_counts`` (then no interval is claimed)."""
    g = np.asarray(grid, dtype=float)
    counts = {e: np.zeros(g.size, dtype=np.int64) for e in (*RISK_EVENTS, "any")}
    for a in range(0, rows.shape[0], GRID_BLOCK):
        flags = _affine_flags(_columns(rows, a, a + GRID_BLOCK), float(result.p_m_s), thresholds, g)
        for event in RISK_EVENTS:
            counts[event] += np.count_nonzero(flags[event], axis=0)
        counts["any"] += np.count_nonzero(flags["approach_e2"] | flags["evaporation_e24"], axis=0)
    for event in RISK_EVENTS:
        if not np.array_equal(counts[event], np.asarray(sweep_counts[event], dtype=np.int64)):
            return None
    return counts
