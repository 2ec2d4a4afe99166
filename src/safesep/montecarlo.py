"""Monte Carlo dispersion of the separation (paper section "Monte Carlo simulation").

Per sample: deployer factor f1 ~ N(1, sigma_f1), thruster factor f2 ~ N(1, sigma_f2),
attitude errors eps_x,y,z ~ N(0, sigma_att) for each maneuver, dB ~ dB_nom (1 + sigma_dB N(0,1)).
Executed impulses by Eq. (23); the commanded second tangential component is reduced by |p|
(Eq. 19); differential drag Eqs. (24)-(25) acts from the separation on. Outcomes at E2
(right after the second maneuver) and E24 (``e24_hours`` later), as fixed in the SPEC.

Random numbers come from counter-based Philox streams, one per source (f1, f2, attitude of
maneuver 1, attitude of maneuver 2, dB), keyed by the run's seed and the source, split in
blocks of :data:`RNG_BLOCK` samples whose counters depend only on the block index. Sample i
therefore always gets the same draws, whatever the chunking and the number of workers, and
switching one source off (sigma = 0) leaves the other sources' draws unchanged.

Each sample's ROE at E2 and E24 are affine in p: the p sweep (Table 3) finds, per sample and
event, the exact p where the event switches, so a whole risk curve costs about one run and is
exact for the drawn samples.

>>> from safesep.mission import default_mission
>>> r = run_montecarlo(default_mission(), samples=20000, seed=1, p_m_s=0.0732231)
>>> r.probabilities["approach_e2"].count   # Figure 4 (without drag there are none at all)
0
"""

from __future__ import annotations

from dataclasses import dataclass, field, asdict
import hashlib
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from .constants import ARCSEC_RAD
from .design import Design, design_separation
from .errors import InputError
from .mission import Mission, default_mission
from .stats import Probability, Summary

__all__ = [
    "RNG_BLOCK", "SOURCES", "EVENTS", "SWEEP_EVENTS", "QUANTITIES", "Model", "draw_normals",
    "simulate", "run_montecarlo", "MonteCarloResult", "SweepResult", "parse_p_grid",
]

#: Samples per random-number block (the unit of the counter-based streams).
RNG_BLOCK = 65536

#: Random sources: name -> (stream id, normals per sample).
SOURCES = {"f1": (1, 1), "f2": (2, 1), "attitude1": (3, 3), "attitude2": (4, 3), "delta_b": (5, 1)}

#: Per-sample events counted (SPEC, "Per-sample outcomes").
EVENTS = {
    "approach_e2": "drift towards the carrier after the second maneuver (a da > 0 when leading) at E2",
    "evaporation_e24": "a dlambda beyond the evaporation distance at E24",
    "radar_lost_e24": "a dlambda below the radar separability distance at E24",
    "overtaken_e24": "a dlambda of the wrong sign (carrier passed) at E24",
    "visibility_e2": "a de or a di above Table 2's maximum at E2",
    "rn_distance_below_min_e2": "minimum R-N distance (Eq. 26) below the minimum at E2",
    "tn_crossing_below_min": "nearest T-N crossing before the second maneuver below the minimum R-N distance",
}

#: Events whose probability the p sweep gives exactly over a grid of p.
SWEEP_EVENTS = ("approach_e2", "evaporation_e24", "radar_lost_e24", "overtaken_e24")

#: Continuous per-sample outcomes summarised (all in metres, dimensional ROE).
QUANTITIES = ("ada_e2", "adlambda_e2", "ade_e2", "adi_e2", "ada_e24", "adlambda_e24",
              "min_rn_e2", "tn_crossing", "min_rn_e2_near_zero_ada")


@dataclass(frozen=True)
class Model:
    """Everything a worker needs to simulate samples (small and picklable)."""

    n: float
    u1: float
    u2: float
    ue: float
    dv1: tuple
    dv2: tuple
    sign_t2: float
    want: float
    sigma_f1: float
    sigma_f2: float
    sigma_att_rad: float
    delta_b_nom: float
    delta_b_sigma: float
    drag_per_db: float
    adlambda_min: float
    evaporation: float
    ade_max: float
    adi_max: float
    min_rn: float
    ada_band: float

    @classmethod
    def from_mission(cls, mission: Mission, design: Design | None = None):
        d = design_separation(mission) if design is None else design
        err = mission.errors
        drag_on = mission.drag.enabled and mission.drag.density_kg_m3 > 0.0
        ue = d.u2_rad + d.n_rad_s * mission.montecarlo.e24_hours * 3600.0
        return cls(
            n=d.n_rad_s, u1=d.u1_rad, u2=d.u2_rad, ue=ue, dv1=tuple(d.dv1_rtn_m_s),
            dv2=tuple(d.dv2_relative_rtn_m_s), sign_t2=math.copysign(1.0, d.dv2_relative_rtn_m_s[1]),
            want=1.0 if d.configuration == "leading" else -1.0,
            sigma_f1=err.sigma_f1, sigma_f2=err.sigma_f2,
            sigma_att_rad=err.attitude_sigma_arcsec * ARCSEC_RAD,
            delta_b_nom=d.delta_b_m2_kg, delta_b_sigma=err.delta_b_sigma_fraction,
            drag_per_db=(mission.drag.density_kg_m3 * d.v_m_s ** 2 / d.n_rad_s ** 2) if drag_on else 0.0,
            adlambda_min=mission.constraints.adlambda_min_m, evaporation=mission.constraints.evaporation_m,
            ade_max=d.bounds_m["ade"][1], adi_max=d.bounds_m["adi"][1],
            min_rn=mission.constraints.min_rn_distance_m,
            ada_band=ADA_NEAR_ZERO_M,
        )

    def param_vector(self):
        """Parameters packed in :data:`safesep.kernel.P_FIELDS` order."""
        from .kernel import P_FIELDS
        d = asdict(self)
        d.update(dict(zip(("dv1r", "dv1t", "dv1n"), self.dv1)), **dict(zip(("dv2r", "dv2t", "dv2n"), self.dv2)))
        return np.array([float(d[k]) for k in P_FIELDS])

    def active_sources(self):
        """Sources drawn for this model (a source with zero spread is not drawn)."""
        on = {"f1": self.sigma_f1 > 0, "f2": self.sigma_f2 > 0, "attitude1": self.sigma_att_rad > 0,
              "attitude2": self.sigma_att_rad > 0,
              "delta_b": self.delta_b_sigma > 0 and self.drag_per_db != 0.0}
        return [s for s in SOURCES if on[s]]


#: Runs of at least this many samples use one local process per core by default.
AUTO_WORKERS_FROM = 2_000_000

#: Largest deterministic subsample kept for percentiles and figures.
MAX_SUBSAMPLE = 200_000

#: Version of the checkpoint format (part of a checkpoint's fingerprint).
FORMAT_VERSION = 1

#: |a da| band [m] within which a sample counts as "a da about 0" (Figure 8).
ADA_NEAR_ZERO_M = 10.0


def draw_normals(seed, source, start, stop):
    """Standard normals ``(dims, stop - start)`` of samples ``start..stop-1`` for ``source``.

    Sample i's draws depend only on (seed, source, i): block b = i // RNG_BLOCK is drawn from
    ``Philox(key=seed * 256 + stream, counter=b << 128)``.

    >>> a = draw_normals(7, "attitude1", 0, 20000)
    >>> b = draw_normals(7, "attitude1", 12345, 12350)
    >>> bool(np.array_equal(a[:, 12345:12350], b))
    True
    """
    stream, dims = SOURCES[source]
    key = int(seed) * 256 + stream
    parts = []
    for block in range(start // RNG_BLOCK, (stop - 1) // RNG_BLOCK + 1):
        base = block * RNG_BLOCK
        lo = max(start, base) - base
        hi = min(stop, base + RNG_BLOCK) - base
        gen = np.random.Generator(np.random.Philox(key=key, counter=block << 128))
        z = gen.standard_normal(hi * dims)
        parts.append(z[lo * dims:].reshape(hi - lo, dims))
    out = parts[0] if len(parts) == 1 else np.concatenate(parts)
    return out.T


def _draws(model: Model, seed, start, stop):
    """The dispersed factors of samples start..stop-1 (scalars where a source is off)."""
    active = set(model.active_sources())
    z = {s: draw_normals(seed, s, start, stop) for s in SOURCES if s in active}
    f1 = 1.0 + model.sigma_f1 * z["f1"][0] if "f1" in z else 1.0
    f2 = 1.0 + model.sigma_f2 * z["f2"][0] if "f2" in z else 1.0
    e1 = model.sigma_att_rad * z["attitude1"] if "attitude1" in z else (0.0, 0.0, 0.0)
    e2 = model.sigma_att_rad * z["attitude2"] if "attitude2" in z else (0.0, 0.0, 0.0)
    db = model.delta_b_nom * (1.0 + model.delta_b_sigma * z["delta_b"][0]) if "delta_b" in z else model.delta_b_nom
    return f1, f2, e1, e2, db


def _executed(f, eps, v):
    """Eq. (23): f (I + [eps]) v for the infinitesimal rotation of the paper."""
    ex, ey, ez = eps
    vr, vt, vn = v
    return (f * (vr + ez * vt - ey * vn), f * (vt - ez * vr + ex * vn), f * (vn + ey * vr - ex * vt))


def _series_sin_cos(delta):
    d2 = delta * delta
    sd = delta * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)))
    cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0))
    return sd, cd


def _crossing_fast(b, da, c, nn, span, newton_from=1e-2):
    """Numpy transcription of :func:`safesep.kernel.crossing` (nearest T-N crossing, Figure 9):
    |r_T| [m] at the crossing nearest in the T-N plane, NaN if none in (0, span]. Every
    candidate root is evaluated (the kernel skips those that provably cannot be nearest)."""
    b, da, c, nn = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (b, da, c, nn)))
    two_pi = 2.0 * math.pi
    h = b * b + da * da
    ok_h = h > 0.0
    hs = np.where(ok_h, h, 1.0)
    sb = -2.0 * b * da / hs
    cb = (da * da - b * b) / hs
    wb = np.arctan2(sb, cb)
    wb = np.where(wb <= 0.0, wb + two_pi, wb)
    revs = int(span / two_pi)
    best_d = np.full(b.shape, np.inf)
    best = np.full(b.shape, np.nan)
    cands = [(two_pi * (m + 1), 0.0, 1.0) for m in range(revs)]
    cands += [(wb + two_pi * m, sb, cb) for m in range(revs + 1) if two_pi * m <= span]
    for w0, s0, c0 in cands:
        r0 = da * (1.0 - c0) + b * s0 - c * w0
        r1 = da * s0 + b * c0 - c
        r2 = da * c0 - b * s0
        disc = r1 * r1 - 2.0 * r2 * r0
        den = r1 + np.copysign(np.sqrt(np.maximum(disc, 0.0)), r1)
        good = ok_h & (disc >= 0.0) & (den != 0.0)
        delta = np.where(good, -2.0 * r0 / np.where(den != 0.0, den, 1.0), 0.0)
        good &= np.abs(delta) <= 0.3
        delta = np.where(good, delta, 0.0)
        refine = np.abs(delta) > newton_from
        dn = delta
        for _ in range(2):
            sd, cd = _series_sin_cos(dn)
            s = s0 * cd + c0 * sd
            co = c0 * cd - s0 * sd
            fp = da * s + b * co - c
            f = da * (1.0 - co) + b * s - c * (w0 + dn)
            dn = dn - np.where(fp != 0.0, f / np.where(fp != 0.0, fp, 1.0), 0.0)
        delta = np.where(refine, dn, delta)
        sd, cd = _series_sin_cos(delta)
        s = s0 * cd + c0 * sd
        co = c0 * cd - s0 * sd
        w = w0 + delta
        rt = -2.0 * b * (1.0 - co) + 2.0 * da * s - 1.5 * da * w + 0.75 * c * w * w
        rn = nn * s
        dist = np.sqrt(rt * rt + rn * rn)
        take = good & (w > 1e-6) & (w <= span) & (dist < best_d)
        best_d = np.where(take, dist, best_d)
        best = np.where(take, np.abs(rt), best)
    return best


def simulate(model: Model, seed, start, stop, p_m_s, grid=None):
    """Simulate samples ``start..stop-1`` at drift reduction ``p_m_s`` [m/s].

    Returns ``(outputs, sweep)``: ``outputs`` a dict of per-sample arrays (metres, the
    quantities of :data:`QUANTITIES` plus the drawn factors), ``sweep`` (if ``grid`` is given)
    a dict event -> int64 counts over the grid.
    """
    f1, f2, e1, e2, db = _draws(model, seed, start, stop)
    n = model.n
    p = abs(float(p_m_s))
    r1, t1, n1 = _executed(f1, e1, model.dv1)
    cmd2 = (model.dv2[0], model.dv2[1] - model.sign_t2 * p, model.dv2[2])
    r2, t2, n2 = _executed(f2, e2, cmd2)
    c1, s1 = math.cos(model.u1), math.sin(model.u1)
    c2, s2 = math.cos(model.u2), math.sin(model.u2)
    inv_n = 1.0 / n
    du12 = model.u2 - model.u1
    due = model.ue - model.u2
    # Eqs. (2)-(3): Keplerian ROE right after the second maneuver.
    ada_k = 2.0 * inv_n * (t1 + t2)
    adl_k = -2.0 * inv_n * (r1 + r2) - (3.0 * du12 * inv_n) * t1
    dex = inv_n * (r1 * s1 + (2.0 * c1) * t1 + r2 * s2 + (2.0 * c2) * t2)
    dey = inv_n * ((2.0 * s1) * t1 - r1 * c1 + (2.0 * s2) * t2 - r2 * c2)
    dix = inv_n * (n1 * c1 + n2 * c2)
    diy = inv_n * (n1 * s1 + n2 * s2)
    # Eqs. (24)-(25) from u0 = u1.
    c = model.drag_per_db * db
    ada2 = ada_k - c * du12
    adl2 = adl_k + c * (0.75 * du12 * du12)
    dtot = model.ue - model.u1
    ada24 = ada_k - c * dtot
    adl24 = adl_k - (1.5 * due) * ada_k + c * (0.75 * dtot * dtot)
    de2 = dex * dex + dey * dey
    di2 = dix * dix + diy * diy
    ade = np.sqrt(de2)
    adi = np.sqrt(di2)
    # Eq. (26).
    dot = dex * dix + dey * diy
    plus = np.sqrt(de2 + di2 + 2.0 * dot)
    minus = np.sqrt(np.maximum(de2 + di2 - 2.0 * dot, 0.0))
    den2 = de2 + di2 + plus * minus
    min_rn = np.where(den2 > 0, math.sqrt(2.0) * np.abs(dot) / np.sqrt(np.where(den2 > 0, den2, 1.0)), np.nan)
    tn = _crossing_fast(inv_n * r1, 2.0 * inv_n * t1, c, inv_n * n1, du12)
    size = stop - start
    out = {
        "f1": np.broadcast_to(f1, (size,)), "f2": np.broadcast_to(f2, (size,)),
        "delta_b": np.broadcast_to(db, (size,)),
        "ada_e2": ada2, "adlambda_e2": adl2, "adex_e2": dex, "adey_e2": dey,
        "adix_e2": np.broadcast_to(dix, (size,)), "adiy_e2": np.broadcast_to(diy, (size,)),
        "ade_e2": ade, "adi_e2": np.broadcast_to(adi, (size,)),
        "ada_e24": ada24, "adlambda_e24": adl24, "min_rn_e2": min_rn, "tn_crossing": tn,
    }
    sweep = None
    if grid is not None:
        # d/d|p| of the executed second impulse: -f2 (I + [eps2]) (0, sign, 0).
        ex2, _, ez2 = e2
        slope_r = -model.sign_t2 * f2 * ez2
        slope_t = -model.sign_t2 * f2
        b_ada = 2.0 * inv_n * slope_t
        b_adl24 = -2.0 * inv_n * slope_r - (1.5 * due) * b_ada
        w = model.want
        families = ((w * ada2, w * b_ada), (w * adl24, w * b_adl24))  # as in _SWEEP_DEFS
        sweep = {}
        for ev in SWEEP_EVENTS:
            fam, sign, thr = _SWEEP_DEFS[ev](model)
            y, slope = families[fam]
            sweep[ev] = _affine_counts(sign * (y - slope * p), sign * slope, thr, grid)
    return out, sweep


def _affine_counts(alpha, beta, thr, grid):
    """Exact counts over an ascending ``grid`` of samples with alpha + beta g > thr."""
    alpha, beta = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(beta, float))
    g = np.asarray(grid, dtype=float)
    size = g.size
    finite = np.isfinite(alpha) & np.isfinite(beta)
    counts = np.zeros(size, dtype=np.int64)
    zero = finite & (beta == 0.0)
    counts += int(np.count_nonzero(alpha[zero] > thr))
    for positive in (True, False):
        sel = finite & ((beta > 0.0) if positive else (beta < 0.0))
        a, b = alpha[sel], beta[sel]
        q = (thr - a) / b
        j = np.searchsorted(g, q, side="right" if positive else "left")

        def event(idx):
            return a + b * g[np.clip(idx, 0, size - 1)] > thr

        # Exact fix-up against the rounding of q: the event is monotone in g.
        if positive:  # events for g_j, j >= j
            j = np.where((j > 0) & event(j - 1), j - 1, j)
            j = np.where((j < size) & ~event(j), j + 1, j)
            counts += np.cumsum(np.bincount(j, minlength=size + 1))[:size]
        else:  # events for j < j
            j = np.where((j < size) & event(j), j + 1, j)
            j = np.where((j > 0) & ~event(j - 1), j - 1, j)
            counts += a.size - np.cumsum(np.bincount(j, minlength=size + 1))[:size]
    return counts


# ---------------------------------------------------------------------------------------
# Chunks: statistics merged in chunk order, so results are bit-identical for any workers.


@dataclass
class ChunkStats:
    """Mergeable statistics of one or more consecutive chunks, and their share of the run's
    deterministic subsample (every sample whose index is a multiple of the stride)."""

    samples: int = 0
    counts: dict = field(default_factory=lambda: {e: 0 for e in EVENTS})
    summaries: dict = field(default_factory=lambda: {q: Summary() for q in QUANTITIES})
    sweep: dict | None = None
    sub: np.ndarray = field(default_factory=lambda: np.zeros((len(SAMPLE_FIELDS), 0)))

    @classmethod
    def combine(cls, parts):
        """Statistics of consecutive chunks ``parts`` (in sample order), merged."""
        total = cls()
        for st in parts:
            total.merge(st, with_subsample=False)
        total.sub = np.concatenate([total.sub] + [st.sub for st in parts], axis=1)
        return total

    def merge(self, other: "ChunkStats", with_subsample=True):
        """Add the statistics of the chunk that follows this one."""
        self.samples += other.samples
        for e in EVENTS:
            self.counts[e] += other.counts[e]
        for q in QUANTITIES:
            self.summaries[q].merge(other.summaries[q])
        if other.sweep is not None:
            if self.sweep is None:
                self.sweep = {e: np.zeros_like(v) for e, v in other.sweep.items()}
            for e, v in other.sweep.items():
                self.sweep[e] += v
        if with_subsample:
            self.sub = np.concatenate([self.sub, other.sub], axis=1)
        return self

    def to_arrays(self):
        arrays = {"samples": np.array([self.samples]),
                  "counts": np.array([self.counts[e] for e in EVENTS], dtype=np.int64),
                  "summaries": np.stack([self.summaries[q].state() for q in QUANTITIES]),
                  "sub": self.sub}
        if self.sweep is not None:
            for e, v in self.sweep.items():
                arrays[f"sweep_{e}"] = v
        return arrays

    @classmethod
    def from_arrays(cls, arrays):
        s = cls()
        s.samples = int(arrays["samples"][0])
        s.counts = {e: int(v) for e, v in zip(EVENTS, arrays["counts"])}
        s.summaries = {q: Summary.from_state(row) for q, row in zip(QUANTITIES, arrays["summaries"])}
        s.sub = np.asarray(arrays["sub"], dtype=float)
        sw = {e: np.asarray(arrays[f"sweep_{e}"], dtype=np.int64) for e in SWEEP_EVENTS if f"sweep_{e}" in arrays}
        s.sweep = sw or None
        return s


#: Per-sample fields (per-sample output and the subsample), all dimensional [m] but f1, f2 [-]
#: and delta_b [m^2/kg].
SAMPLE_FIELDS = ("f1", "f2", "delta_b", "ada_e2", "adlambda_e2", "adex_e2", "adey_e2", "adix_e2",
                 "adiy_e2", "ade_e2", "adi_e2", "ada_e24", "adlambda_e24", "min_rn_e2", "tn_crossing")


def _chunk_stats(out, sweep, model: Model, start, stride):
    st = ChunkStats()
    w = model.want
    ada2, sep24 = w * out["ada_e2"], w * out["adlambda_e24"]
    st.samples = int(out["ada_e2"].shape[0])
    st.counts["approach_e2"] = int(np.count_nonzero(ada2 > 0.0))
    st.counts["evaporation_e24"] = int(np.count_nonzero(sep24 > model.evaporation))
    st.counts["radar_lost_e24"] = int(np.count_nonzero(sep24 < model.adlambda_min))
    st.counts["overtaken_e24"] = int(np.count_nonzero(sep24 < 0.0))
    st.counts["visibility_e2"] = int(np.count_nonzero((out["ade_e2"] > model.ade_max) | (out["adi_e2"] > model.adi_max)))
    st.counts["rn_distance_below_min_e2"] = int(np.count_nonzero(out["min_rn_e2"] < model.min_rn))
    st.counts["tn_crossing_below_min"] = int(np.count_nonzero(out["tn_crossing"] < model.min_rn))
    for q in QUANTITIES:
        if q == "min_rn_e2_near_zero_ada":
            x = out["min_rn_e2"][np.abs(out["ada_e2"]) <= model.ada_band]
        else:
            x = out[q]
        st.summaries[q] = Summary.of(x)
    st.sweep = sweep
    first = -(-start // stride) * stride - start
    st.sub = np.stack([np.broadcast_to(out[f], (st.samples,))[first::stride] for f in SAMPLE_FIELDS]).astype(float)
    return st


#: Sweep events as (affine family: 0 = want a da at E2, 1 = want a dlambda at E24, sign,
#: threshold): the event is sign * (alpha + beta |p|) > threshold.
_SWEEP_DEFS = {
    "approach_e2": lambda m: (0, 1.0, 0.0),
    "evaporation_e24": lambda m: (1, 1.0, m.evaporation),
    "radar_lost_e24": lambda m: (1, -1.0, -m.adlambda_min),
    "overtaken_e24": lambda m: (1, -1.0, 0.0),
}


def _sweep_counts(pos, neg, size):
    """Counts over the grid from the boundary bins of :func:`safesep.kernel.sweep_bins`."""
    return (np.cumsum(pos)[:size] + (neg.sum() - np.cumsum(neg)[:size])).astype(np.int64)


def _uniform_inverse_step(grid):
    """1 / spacing of a uniform grid (within 1e-9 relative), else 0: the kernel then uses a
    binary search for its first estimate (results are exact either way)."""
    if grid.size < 2:
        return 0.0
    d = np.diff(grid)
    return float(1.0 / d[0]) if np.all(np.abs(d - d[0]) <= 1e-9 * d[0]) else 0.0


def _raw_normals(model: Model, seed, start, stop):
    """Standard normals of samples start..stop-1 per source; zeros for sources switched off."""
    active = set(model.active_sources())
    size = stop - start
    z = {}
    for s, (_, dims) in SOURCES.items():
        z[s] = draw_normals(seed, s, start, stop) if s in active else np.zeros((dims, size))
    return z


def run_chunk(model: Model, seed, start, stop, p_m_s, grid=None, keep_samples=False, stride=1,
              engine="compiled"):
    """Simulate samples ``start..stop-1``: their statistics (and per-sample arrays if asked).

    ``stride`` selects the deterministic subsample (indices that are multiples of it).
    ``engine="compiled"`` runs the fused kernel (:mod:`safesep.kernel`); ``"numpy"`` the plain
    numpy transcription :func:`simulate`, the reference the tests compare against.
    """
    pieces = []
    samples = [] if keep_samples else None
    b = start
    if engine == "numpy":
        while b < stop:
            e = min(stop, (b // RNG_BLOCK + 1) * RNG_BLOCK)
            out, sweep = simulate(model, seed, b, e, p_m_s, grid)
            pieces.append(_chunk_stats(out, sweep, model, b, stride))
            if keep_samples:
                samples.append(np.stack([np.broadcast_to(out[f], (e - b,)) for f in SAMPLE_FIELDS]))
            b = e
    else:
        from . import kernel

        g = np.zeros(0) if grid is None else np.ascontiguousarray(grid, dtype=float)
        prm = model.param_vector()
        inv_dg = _uniform_inverse_step(g)
        while b < stop:  # blocks aligned with the random-number blocks stay in cache
            e = min(stop, (b // RNG_BLOCK + 1) * RNG_BLOCK)
            z = _raw_normals(model, seed, b, e)
            counts = np.zeros(kernel.N_EVENTS, dtype=np.int64)
            summ = np.zeros((kernel.N_QUANT, 6))
            summ[:, 4], summ[:, 5] = np.inf, -np.inf
            nsub = len(range(-(-b // stride) * stride, e, stride))
            sub = np.empty((kernel.N_OUT, nsub))
            out = np.empty((kernel.N_OUT, e - b if keep_samples else 0))
            sw = np.empty((4, e - b if grid is not None else 0))
            kernel.mc_kernel(z["f1"][0], z["f2"][0], z["attitude1"], z["attitude2"], z["delta_b"][0], prm,
                             abs(float(p_m_s)), grid is not None, b, stride, sub, keep_samples, out, counts,
                             summ, sw)
            st = ChunkStats()
            st.samples = e - b
            st.counts = {ev: int(c) for ev, c in zip(EVENTS, counts)}
            st.summaries = {q: Summary.from_state(summ[k]) for k, q in enumerate(QUANTITIES)}
            if grid is not None:
                st.sweep = {}
                for k, ev in enumerate(SWEEP_EVENTS):
                    fam, sign, thr = _SWEEP_DEFS[ev](model)
                    pos = np.zeros(g.size + 1, dtype=np.int64)
                    neg = np.zeros(g.size + 1, dtype=np.int64)
                    kernel.sweep_bins(sw[2 * fam], sw[2 * fam + 1], sign, thr, g, inv_dg, pos, neg)
                    st.sweep[ev] = _sweep_counts(pos, neg, g.size)
            st.sub = sub
            pieces.append(st)
            if keep_samples:
                samples.append(out)
            b = e
    total = ChunkStats.combine(pieces)
    if keep_samples:
        samples = dict(zip(SAMPLE_FIELDS, np.concatenate(samples, axis=1)))
    return total, samples


def _task(args):
    return run_chunk(*args)


# ---------------------------------------------------------------------------------------
# Results


@dataclass
class MonteCarloResult:
    """Statistics of a Monte Carlo run at one p (and the sweep over a grid, if asked)."""

    mission_name: str
    samples: int
    seed: int
    p_m_s: float
    chunk_size: int
    probabilities: dict
    summaries: dict
    sweep: "SweepResult | None" = None
    subsample: dict = field(default_factory=dict)
    subsample_stride: int = 1

    def to_dict(self):
        d = {"mission": self.mission_name, "samples": self.samples, "seed": self.seed, "p_m_s": self.p_m_s,
             "chunk_size": self.chunk_size,
             "probabilities": {k: v.to_dict() for k, v in self.probabilities.items()},
             "event_definitions": dict(EVENTS),
             "summaries_m": self.summaries,
             "subsample": {"stride": self.subsample_stride,
                           "samples": int(len(next(iter(self.subsample.values()), [])))}}
        if self.sweep is not None:
            d["sweep"] = self.sweep.to_dict()
        return d


@dataclass
class SweepResult:
    """Table 3: probabilities of the sweep events over a grid of p, and the best p."""

    grid_m_s: np.ndarray
    samples: int
    counts: dict
    evaporation_weight: float = 1.0

    def probability(self, event):
        return self.counts[event] / self.samples

    @property
    def risk(self):
        """P(approach) + w P(evaporation) over the grid."""
        return self.probability("approach_e2") + self.evaporation_weight * self.probability("evaporation_e24")

    @property
    def best_index(self):
        risk = self.risk
        return int(np.flatnonzero(risk == risk.min())[0])

    @property
    def best_p_m_s(self):
        return float(self.grid_m_s[self.best_index])

    def rows(self):
        """Table 3 rows: p, and per event a :class:`Probability`."""
        out = []
        for j, p in enumerate(self.grid_m_s):
            row = {"p_m_s": float(p)}
            for e in SWEEP_EVENTS:
                row[e] = Probability.from_counts(int(self.counts[e][j]), self.samples)
            row["risk"] = float(self.risk[j])
            out.append(row)
        return out

    def to_dict(self):
        return {
            "grid_m_s": [float(x) for x in self.grid_m_s],
            "samples": self.samples,
            "counts": {e: [int(x) for x in v] for e, v in self.counts.items()},
            "probabilities": {e: [float(x) for x in self.probability(e)] for e in SWEEP_EVENTS},
            "ci95": {e: [Probability.from_counts(int(c), self.samples).ci95 for c in self.counts[e]]
                     for e in SWEEP_EVENTS},
            "risk": [float(x) for x in self.risk],
            "risk_definition": f"P(approach_e2) + {self.evaporation_weight:g} P(evaporation_e24)",
            "best_p_m_s": self.best_p_m_s,
            "best_risk": float(self.risk[self.best_index]),
        }


def parse_p_grid(text):
    """``START:STOP:COUNT`` [m/s] -> ascending grid of COUNT values (inclusive).

    >>> parse_p_grid("0:0.1:5").round(12).tolist()
    [0.0, 0.025, 0.05, 0.075, 0.1]
    """
    parts = str(text).split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise InputError("--p-grid", text, "m/s", "START:STOP:COUNT, e.g. 0:0.12:121") from None
    if not (math.isfinite(start) and math.isfinite(stop) and 0.0 <= start < stop <= 10.0):
        raise InputError("--p-grid", text, "m/s", "START:STOP:COUNT with 0 <= START < STOP <= 10")
    if not 2 <= count <= 100_000:
        raise InputError("--p-grid COUNT", count, "-", "in [2, 100000]")
    return np.linspace(start, stop, count)


def _fingerprint(model, seed, samples, chunk_size, p, grid, stride):
    blob = json.dumps({"model": asdict(model), "seed": seed, "samples": samples, "chunk": chunk_size,
                       "stride": stride, "version": FORMAT_VERSION,
                       "p": p, "grid": None if grid is None else [float(x) for x in grid]}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def _progress(total, enabled):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="sample", unit_scale=True, file=sys.stderr, leave=False,
                disable=not sys.stderr.isatty())


def run_montecarlo(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None,
                   chunk_size=None, workers=None, scheduler=None, p_grid=None, checkpoint_dir=None,
                   samples_path=None, progress=False, design: Design | None = None,
                   max_subsample=MAX_SUBSAMPLE, engine="compiled"):
    """Run the Monte Carlo of ``mission`` (default: BIROS/AVANTI); settings default to the
    mission's ``[montecarlo]`` section.

    ``workers`` local processes (1: in this process; ``None``: one per core for runs of
    at least :data:`AUTO_WORKERS_FROM` samples, else 1), or a Dask ``scheduler`` address or
    ``distributed.Client`` (``distributed`` extra). ``p_grid`` (ascending, m/s) adds the exact p sweep.
    ``checkpoint_dir`` keeps finished chunks so that a rerun resumes; ``samples_path`` (.npy)
    receives the per-sample outputs as a structured array. Every sample whose index is a
    multiple of ceil(samples / max_subsample) forms the deterministic subsample that gives
    percentiles and figures. Results do not depend on
    ``workers`` or ``scheduler`` (bit-identical); counts do not depend on ``chunk_size``.
    """
    mission = default_mission() if mission is None else mission
    mc = mission.montecarlo
    samples = mc.samples if samples is None else int(samples)
    seed = mc.seed if seed is None else int(seed)
    p = mc.p_m_s if p_m_s is None else float(p_m_s)
    chunk = mc.chunk_size if chunk_size is None else int(chunk_size)
    if not 1 <= samples <= 10 ** 10:
        raise InputError("--samples", samples, "-", f"in [1, {10 ** 10:g}]")
    if not 0 <= seed < 2 ** 63:
        raise InputError("--seed", seed, "-", "in [0, 2**63)")
    if not (math.isfinite(p) and 0.0 <= p <= 10.0):
        raise InputError("--p", p, "m/s", "in [0, 10]")
    if not 1 <= chunk <= 2 ** 24:
        raise InputError("--chunk-size", chunk, "-", "in [1, 16777216]")
    if workers is None:
        workers = (os.cpu_count() or 1) if samples >= AUTO_WORKERS_FROM else 1
    if not 1 <= int(workers) <= 256:
        raise InputError("--workers", workers, "-", "in [1, 256]")
    grid = None
    if p_grid is not None:
        grid = np.asarray(p_grid, dtype=float)
        if grid.ndim != 1 or grid.size < 1 or np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(grid)):
            raise InputError("p_grid", "not ascending", "m/s", "a finite ascending 1-D grid")
    if engine not in ("compiled", "numpy"):
        raise InputError("engine", engine, "-", "'compiled' or 'numpy'")
    model = Model.from_mission(mission, design)
    stride = max(1, -(-samples // int(max_subsample)))
    ranges = [(s, min(samples, s + chunk)) for s in range(0, samples, chunk)]
    keep = samples_path is not None

    ckpt = None
    resumable = set()
    if checkpoint_dir is not None:
        ckpt = Path(checkpoint_dir)
        ckpt.mkdir(parents=True, exist_ok=True)
        fp = _fingerprint(model, seed, samples, chunk, p, grid, stride)
        manifest = ckpt / "manifest.json"
        if manifest.exists():
            old = json.loads(manifest.read_text())
            if old.get("fingerprint") != fp:
                raise InputError("--checkpoint", str(ckpt), "-",
                                 "a folder of the same run (it holds chunks of a different run)")
        else:
            manifest.write_text(json.dumps({"fingerprint": fp, "samples": samples, "seed": seed,
                                            "chunk_size": chunk, "p_m_s": p}, indent=1))
        if not keep:  # per-sample output needs every chunk computed again
            resumable = {i for i in range(len(ranges)) if (ckpt / f"chunk_{i:08d}.npz").exists()}

    def load(i):
        with np.load(ckpt / f"chunk_{i:08d}.npz") as z:
            return ChunkStats.from_arrays(dict(z))

    merger = _OrderedMerge(resumable, load)
    writer = None
    partial = None
    if keep:
        dtype = np.dtype([(f, "<f8") for f in SAMPLE_FIELDS])
        partial = Path(str(samples_path) + ".partial")
        writer = np.lib.format.open_memmap(partial, mode="w+", dtype=dtype, shape=(samples,))

    bar = _progress(samples, progress)
    if bar is not None and resumable:
        bar.update(sum(ranges[i][1] - ranges[i][0] for i in resumable))
    todo = [i for i in range(len(ranges)) if i not in resumable]
    tasks = {i: (model, seed, ranges[i][0], ranges[i][1], p, grid, keep, stride, engine) for i in todo}

    def finish(i, result):
        st, smp = result
        if ckpt is not None:
            tmp = ckpt / f"chunk_{i:08d}.tmp.npz"
            np.savez(tmp, **st.to_arrays())
            os.replace(tmp, ckpt / f"chunk_{i:08d}.npz")
        if writer is not None:
            a, b = ranges[i]
            for f in SAMPLE_FIELDS:
                writer[f][a:b] = smp[f]
        merger.add(i, st)
        if bar is not None:
            bar.update(ranges[i][1] - ranges[i][0])

    complete = False
    try:
        if scheduler is not None:
            _run_dask(scheduler, tasks, finish)
        elif int(workers) == 1 or len(todo) <= 1:
            for i in todo:
                finish(i, _task(tasks[i]))
        else:
            _run_processes(int(workers), tasks, finish)
        complete = True
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.flush()
            del writer
            if complete:
                os.replace(partial, samples_path)
            else:
                partial.unlink(missing_ok=True)

    total = merger.result(len(ranges))
    probs = {e: Probability.from_counts(total.counts[e], total.samples) for e in EVENTS}
    sub = dict(zip(SAMPLE_FIELDS, total.sub))
    near = np.abs(sub["ada_e2"]) <= model.ada_band
    sub_of = {q: sub["min_rn_e2"][near] if q == "min_rn_e2_near_zero_ada" else sub[q] for q in QUANTITIES}
    summaries = {q: total.summaries[q].to_dict(sub_of[q]) for q in QUANTITIES}
    sweep = None
    if grid is not None:
        sweep = SweepResult(grid, total.samples, total.sweep, mc.evaporation_weight)
    return MonteCarloResult(mission.name, total.samples, seed, p, chunk, probs, summaries, sweep,
                            subsample=sub, subsample_stride=stride)


class _OrderedMerge:
    """Merges chunk statistics in chunk order as they arrive, so that memory holds only the
    chunks that finished ahead of an earlier one; chunks in ``resumable`` are read back from
    the checkpoint (``load``) when their turn comes."""

    def __init__(self, resumable, load):
        self.total = ChunkStats()
        self.subs = []
        self.next = 0
        self.pending = {}
        self.resumable = resumable
        self.load = load

    def _drain(self):
        while True:
            if self.next in self.pending:
                st = self.pending.pop(self.next)
            elif self.next in self.resumable:
                st = self.load(self.next)
            else:
                return
            self.total.merge(st, with_subsample=False)
            self.subs.append(st.sub)
            self.next += 1

    def add(self, i, st):
        self.pending[i] = st
        self._drain()

    def result(self, count):
        self._drain()
        if self.next != count:
            raise RuntimeError(f"chunk {self.next} of {count} is missing")
        self.total.sub = np.concatenate([self.total.sub] + self.subs, axis=1)
        return self.total


def _run_processes(workers, tasks, finish):
    import concurrent.futures as cf
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    order = list(tasks)
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        pending = {}
        it = iter(order)
        for i in it:  # bounded number of chunks in flight: memory stays bounded
            pending[pool.submit(_task, tasks[i])] = i
            if len(pending) >= 2 * workers:
                break
        while pending:
            fut = next(cf.as_completed(pending))
            i = pending.pop(fut)
            finish(i, fut.result())
            nxt = next(it, None)
            if nxt is not None:
                pending[pool.submit(_task, tasks[nxt])] = nxt


def _run_dask(scheduler, tasks, finish):
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("--scheduler", scheduler, "-",
                         "usable only with the 'distributed' extra installed (pip install safesep[distributed])") from None
    own = isinstance(scheduler, str)
    client = Client(scheduler) if own else scheduler
    try:
        order = list(tasks)
        window = max(4, 2 * sum(client.nthreads().values()))
        futures = {}
        it = iter(order)
        for i in it:
            futures[client.submit(_task, tasks[i], pure=False)] = i
            if len(futures) >= window:
                break
        ac = as_completed(list(futures))
        for fut in ac:
            i = futures.pop(fut)
            finish(i, fut.result())
            nxt = next(it, None)
            if nxt is not None:
                nf = client.submit(_task, tasks[nxt], pure=False)
                futures[nf] = nxt
                ac.add(nf)
    finally:
        if own:
            client.close()
