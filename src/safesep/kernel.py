"""Compiled per-sample Monte Carlo kernel (numba): the model of
:func:`safesep.montecarlo.simulate` fused into one loop, with event counts, summaries, the
deterministic subsample and the exact p-sweep boundaries accumulated on the fly.
:func:`safesep.montecarlo.simulate` is the plain numpy transcription that the tests check
this kernel against, sample by sample.
"""

import math

import numpy as np
from numba import njit

__all__ = ["mc_kernel", "sweep_bins", "crossing", "crossing_scan", "P_FIELDS", "N_OUT", "N_EVENTS", "N_QUANT"]

#: Order of the model parameters packed into the kernel's ``prm`` vector.
P_FIELDS = ("n", "u1", "u2", "ue", "dv1r", "dv1t", "dv1n", "dv2r", "dv2t", "dv2n", "sign_t2", "want",
            "sigma_f1", "sigma_f2", "sigma_att_rad", "delta_b_nom", "delta_b_sigma", "drag_per_db",
            "adlambda_min", "evaporation", "ade_max", "adi_max", "min_rn", "ada_band")
N_OUT = 15  # per-sample fields, montecarlo.SAMPLE_FIELDS order
N_EVENTS = 7  # montecarlo.EVENTS order
N_QUANT = 9  # montecarlo.QUANTITIES order

_TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True, inline="always")
def _acc(summ, q, x):
    if math.isfinite(x):
        summ[q, 0] += 1.0
        summ[q, 2] += x
        summ[q, 3] += x * x
        if x < summ[q, 4]:
            summ[q, 4] = x
        if x > summ[q, 5]:
            summ[q, 5] = x
    else:
        summ[q, 1] += 1.0


@njit(cache=True, nogil=True)
def sweep_bins(alpha, beta, sign, thr, grid, inv_dg, pos, neg):
    """Bin, per sample, the grid index where the event sign (alpha + beta p) > thr switches.

    ``pos[j]`` counts samples whose event holds exactly for grid indices >= j (slope > 0),
    ``neg[j]`` those whose event holds exactly for indices < j (slope < 0; a zero slope
    is binned as always or never). The estimate from q = (thr - alpha) / beta (direct on a
    uniform grid, ``inv_dg`` > 0, else a binary search) is corrected by evaluating the event
    on the neighbouring grid values, so the counts equal those of evaluating every grid value.
    """
    size = grid.size
    g0 = grid[0]
    for i in range(alpha.size):
        a = sign * alpha[i]
        bb = sign * beta[i]
        if not (math.isfinite(a) and math.isfinite(bb)):
            continue
        if bb == 0.0:
            if a > thr:
                neg[size] += 1  # holds for every grid index
            else:
                pos[size] += 1  # holds for none
            continue
        q = (thr - a) / bb
        if inv_dg > 0.0:
            x = (q - g0) * inv_dg
            j = 0 if not x > 0.0 else (size if x >= size else int(math.ceil(x)))
        else:
            j = np.searchsorted(grid, q)
        if bb > 0.0:
            while j > 0 and a + bb * grid[j - 1] > thr:
                j -= 1
            while j < size and not (a + bb * grid[j] > thr):
                j += 1
            pos[j] += 1
        else:
            while j < size and a + bb * grid[j] > thr:
                j += 1
            while j > 0 and not (a + bb * grid[j - 1] > thr):
                j -= 1
            neg[j] += 1


@njit(cache=True, nogil=True, inline="always")
def _series(delta):
    """sin and cos of a small angle from their series (|delta| <= 0.3: error below 1e-12)."""
    d2 = delta * delta
    sd = delta * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)))
    cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0))
    return sd, cd


@njit(cache=True, nogil=True, inline="always")
def _candidate(b, da, c, nn, w0, s0, c0):
    """Crossing near the drag-free root w0 (sin s0, cos c0): (w, r_T, r_N, reliable).

    The drag shift of the root solves the local quadratic of r_R; where it exceeds
    NEWTON_FROM rad, two Newton steps on the exact r_R follow. Where the quadratic has no
    root or the shift exceeds SCAN_FROM rad, ``reliable`` is False and the caller scans.
    """
    r0 = da * (1.0 - c0) + b * s0 - c * w0
    r1 = da * s0 + b * c0 - c
    r2 = da * c0 - b * s0
    disc = r1 * r1 - 2.0 * r2 * r0
    if disc < 0.0:
        return np.nan, np.nan, np.nan, False
    den = r1 + math.copysign(math.sqrt(disc), r1)
    if den == 0.0:
        return np.nan, np.nan, np.nan, False
    delta = -2.0 * r0 / den
    if abs(delta) > SCAN_FROM:
        return np.nan, np.nan, np.nan, False
    if abs(delta) > NEWTON_FROM:
        for _ in range(2):
            sd, cd = _series(delta)
            s = s0 * cd + c0 * sd
            co = c0 * cd - s0 * sd
            fp = da * s + b * co - c
            if fp != 0.0:
                delta -= (da * (1.0 - co) + b * s - c * (w0 + delta)) / fp
    sd, cd = _series(delta)
    s = s0 * cd + c0 * sd
    co = c0 * cd - s0 * sd
    w = w0 + delta
    rt = -2.0 * b * (1.0 - co) + 2.0 * da * s - 1.5 * da * w + 0.75 * c * w * w
    return w, rt, nn * s, True


#: Drag shift of a crossing [rad] above which the quadratic estimate is refined by Newton.
NEWTON_FROM = 1e-2
#: Drag shift [rad] above which the local expansion is not trusted: r_R is scanned instead.
SCAN_FROM = 0.05
#: Step [rad] of the scan for sign changes of r_R.
SCAN_STEP = 0.01


@njit(cache=True, nogil=True)
def crossing_scan(b, da, c, nn, span):
    """Nearest T-N crossing by scanning r_R(w) for sign changes on (0, span] in steps of
    SCAN_STEP and bisecting each; slow, used where the local expansion is not trusted."""
    steps = max(1, int(math.ceil(span / SCAN_STEP)))
    h = span / steps
    best_d = np.inf
    best = np.nan
    w_prev = 0.5 * h  # r_R(0) = 0 is the release itself
    f_prev = da * (1.0 - math.cos(w_prev)) + b * math.sin(w_prev) - c * w_prev
    for k in range(1, steps + 1):
        w_k = k * h
        f_k = da * (1.0 - math.cos(w_k)) + b * math.sin(w_k) - c * w_k
        if f_prev == 0.0 or f_prev * f_k < 0.0:
            lo, hi, flo = w_prev, w_k, f_prev
            if f_prev != 0.0:
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    fm = da * (1.0 - math.cos(mid)) + b * math.sin(mid) - c * mid
                    if fm == 0.0:
                        lo = hi = mid
                        break
                    if (fm < 0.0) == (flo < 0.0):
                        lo, flo = mid, fm
                    else:
                        hi = mid
            w = 0.5 * (lo + hi)
            rt = -2.0 * b * (1.0 - math.cos(w)) + 2.0 * da * math.sin(w) - 1.5 * da * w + 0.75 * c * w * w
            rn = nn * math.sin(w)
            dist = math.sqrt(rt * rt + rn * rn)
            if dist < best_d:
                best_d = dist
                best = abs(rt)
        w_prev, f_prev = w_k, f_k
    return best


@njit(cache=True, nogil=True, inline="always")
def _nearer(w, rt, rn, span, best_d, best):
    """(distance, |r_T|) of the nearer of the best crossing so far and the one at w."""
    if w > 1e-6 and w <= span:
        dist = math.sqrt(rt * rt + rn * rn)
        if dist < best_d:
            return dist, abs(rt)
    return best_d, best


@njit(cache=True, nogil=True)
def crossing(b, da, c, nn, span):
    """Along-track distance |r_T| [m] at the nearest crossing of the T-N plane (Figure 9).

    After a release with position zero at u1, with w = u - u1, b = dv_R1/n, da = 2 dv_T1/n,
    drag scale c (Eqs. 24-25) and nn = dv_N1/n [m]:
    r_R = da (1 - cos w) + b sin w - c w,  r_T = -2b (1 - cos w) + 2 da sin w - 1.5 da w
    + 0.75 c w^2,  r_N = nn sin w. Drag-free roots are w = 2 pi m (branch A, where r_T =
    -3 pi m da) and tan(w/2) = -b/da (branch B, where r_T = -4b - 1.5 da w); each is moved by
    drag (see :func:`_candidate`). A branch-B root is skipped when a bound shows it cannot be
    nearer than the best so far. Where drag moves a root too far for the local expansion,
    the whole interval is scanned (:func:`crossing_scan`). NaN where no crossing lies in
    (0, span].
    """
    h = b * b + da * da
    if not h > 0.0:
        return np.nan
    revs = int(span / _TWO_PI)
    best_d = np.inf
    best = np.nan
    for m in range(1, revs + 1):
        w, rt, rn, reliable = _candidate(b, da, c, nn, _TWO_PI * m, 0.0, 1.0)
        if not reliable:
            return crossing_scan(b, da, c, nn, span)
        best_d, best = _nearer(w, rt, rn, span, best_d, best)
    sb = -2.0 * b * da / h
    cb = (da * da - b * b) / h
    wb = -1.0
    for m in range(revs + 1):
        lo_w = _TWO_PI * m
        if lo_w > span:
            break
        hi_w = min(lo_w + _TWO_PI, span)
        # Lower bound of |r_T| over the interval, and of what drag can change in it.
        t_lo = -4.0 * b - 1.5 * da * lo_w
        t_hi = -4.0 * b - 1.5 * da * hi_w
        low = 0.0 if t_lo * t_hi <= 0.0 else min(abs(t_lo), abs(t_hi))
        slope = abs(da * sb + b * cb) - abs(c)
        if slope > 0.0:
            shift = 2.0 * abs(c) * hi_w / slope
            if shift < 0.1:
                margin = (0.75 * abs(c) * hi_w * hi_w
                          + (2.0 * abs(b) + 3.5 * abs(da) + 1.5 * abs(c) * hi_w) * shift + 1e-3)
                if low - margin > best_d:
                    continue
        if wb < 0.0:
            wb = math.atan2(sb, cb)
            if wb <= 0.0:
                wb += _TWO_PI
        w, rt, rn, reliable = _candidate(b, da, c, nn, wb + lo_w, sb, cb)
        if not reliable:
            return crossing_scan(b, da, c, nn, span)
        best_d, best = _nearer(w, rt, rn, span, best_d, best)
    return best


@njit(cache=True, nogil=True)
def mc_kernel(zf1, zf2, za1, za2, zdb, prm, p, do_sweep, start, stride, sub, keep, out, counts,
              summ, sw):
    """Simulate ``len(zf1)`` samples (global indices ``start..``) from their standard normals.

    Accumulates ``counts`` (N_EVENTS,), ``summ`` (N_QUANT, 6) = (n, nan, sum, sum of squares,
    min, max); writes the per-sample fields of every sample whose index is a multiple of
    ``stride`` into ``sub`` (N_OUT, ...) in order, and of all samples into ``out`` when
    ``keep``; with ``do_sweep`` writes into ``sw`` (4, n) the affine dependence on |p| of
    want * a da at E2 and want * a dlambda at E24: (alpha_a, beta_a, alpha_s, beta_s).
    """
    n = prm[0]
    u1 = prm[1]
    u2 = prm[2]
    ue = prm[3]
    v1r, v1t, v1n = prm[4], prm[5], prm[6]
    v2r, v2t, v2n = prm[7], prm[8], prm[9]
    sgn = prm[10]
    want = prm[11]
    sf1, sf2, satt = prm[12], prm[13], prm[14]
    dbn, dbs, dpd = prm[15], prm[16], prm[17]
    adl_min, evap, ade_max, adi_max, min_rn_lim, band = prm[18], prm[19], prm[20], prm[21], prm[22], prm[23]
    inv_n = 1.0 / n
    c1 = math.cos(u1)
    s1 = math.sin(u1)
    c2 = math.cos(u2)
    s2 = math.sin(u2)
    du12 = u2 - u1
    due = ue - u2
    dtot = ue - u1
    cmd_t = v2t - sgn * p
    sq2 = math.sqrt(2.0)
    next_sub = ((start + stride - 1) // stride) * stride
    k_sub = 0
    for i in range(zf1.size):
        f1 = 1.0 + sf1 * zf1[i]
        f2 = 1.0 + sf2 * zf2[i]
        ex1 = satt * za1[0, i]
        ey1 = satt * za1[1, i]
        ez1 = satt * za1[2, i]
        ex2 = satt * za2[0, i]
        ey2 = satt * za2[1, i]
        ez2 = satt * za2[2, i]
        db = dbn * (1.0 + dbs * zdb[i])
        # Eq. (23).
        r1 = f1 * (v1r + ez1 * v1t - ey1 * v1n)
        t1 = f1 * (v1t - ez1 * v1r + ex1 * v1n)
        n1 = f1 * (v1n + ey1 * v1r - ex1 * v1t)
        r2 = f2 * (v2r + ez2 * cmd_t - ey2 * v2n)
        t2 = f2 * (cmd_t - ez2 * v2r + ex2 * v2n)
        n2 = f2 * (v2n + ey2 * v2r - ex2 * cmd_t)
        # Eqs. (2)-(3).
        ada_k = 2.0 * inv_n * (t1 + t2)
        adl_k = -2.0 * inv_n * (r1 + r2) - (3.0 * du12 * inv_n) * t1
        dex = inv_n * (r1 * s1 + (2.0 * c1) * t1 + r2 * s2 + (2.0 * c2) * t2)
        dey = inv_n * ((2.0 * s1) * t1 - r1 * c1 + (2.0 * s2) * t2 - r2 * c2)
        dix = inv_n * (n1 * c1 + n2 * c2)
        diy = inv_n * (n1 * s1 + n2 * s2)
        # Eqs. (24)-(25).
        c = dpd * db
        ada2 = ada_k - c * du12
        adl2 = adl_k + c * (0.75 * du12 * du12)
        ada24 = ada_k - c * dtot
        adl24 = adl_k - (1.5 * due) * ada_k + c * (0.75 * dtot * dtot)
        de2 = dex * dex + dey * dey
        di2 = dix * dix + diy * diy
        ade = math.sqrt(de2)
        adi = math.sqrt(di2)
        # Eq. (26).
        dot = dex * dix + dey * diy
        plus = math.sqrt(de2 + di2 + 2.0 * dot)
        minus = math.sqrt(max(de2 + di2 - 2.0 * dot, 0.0))
        den2 = de2 + di2 + plus * minus
        min_rn = sq2 * abs(dot) / math.sqrt(den2) if den2 > 0.0 else np.nan
        tn = crossing(inv_n * r1, 2.0 * inv_n * t1, c, inv_n * n1, du12)
        # Events (montecarlo.EVENTS order).
        sep = want * adl24
        if want * ada2 > 0.0:
            counts[0] += 1
        if sep > evap:
            counts[1] += 1
        if sep < adl_min:
            counts[2] += 1
        if sep < 0.0:
            counts[3] += 1
        if ade > ade_max or adi > adi_max:
            counts[4] += 1
        if min_rn < min_rn_lim:
            counts[5] += 1
        if tn < min_rn_lim:
            counts[6] += 1
        # Summaries (montecarlo.QUANTITIES order).
        _acc(summ, 0, ada2)
        _acc(summ, 1, adl2)
        _acc(summ, 2, ade)
        _acc(summ, 3, adi)
        _acc(summ, 4, ada24)
        _acc(summ, 5, adl24)
        _acc(summ, 6, min_rn)
        _acc(summ, 7, tn)
        if abs(ada2) <= band:
            _acc(summ, 8, min_rn)
        if do_sweep:
            # d/d|p| of the executed second impulse: -f2 (I + [eps2]) (0, sign, 0).
            b_ada = 2.0 * inv_n * (-sgn * f2)
            b_adl24 = -2.0 * inv_n * (-sgn * f2 * ez2) - (1.5 * due) * b_ada
            ya = want * ada2
            ba = want * b_ada
            ys = want * adl24
            bs = want * b_adl24
            sw[0, i] = ya - ba * p
            sw[1, i] = ba
            sw[2, i] = ys - bs * p
            sw[3, i] = bs
        is_sub = start + i == next_sub
        if keep or is_sub:
            vals = (f1, f2, db, ada2, adl2, dex, dey, dix, diy, ade, adi, ada24, adl24, min_rn, tn)
            if keep:
                for k in range(N_OUT):
                    out[k, i] = vals[k]
            if is_sub:
                for k in range(N_OUT):
                    sub[k, k_sub] = vals[k]
                k_sub += 1
                next_sub += stride
