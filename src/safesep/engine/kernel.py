"""Compiled per-sample Monte Carlo kernel: the model of :mod:`safesep.engine.reference` fused into
one loop over samples.

It reads the drawn dispersions (:func:`safesep.engine.rng.draw_dispersions`) and the parameters
:class:`safesep.engine.outcomes.KernelParams` by name, and writes per sample the rows of
:data:`safesep.engine.outcomes.ENGINE_FIELDS` through :func:`_row`, whose argument names are
checked against that layout at import. Events, summaries and the p sweep are computed
from these rows by :mod:`safesep.engine.outcomes` and :mod:`safesep.engine.chunks`, the same for every
engine. The small formulas are the plain functions of :mod:`safesep.physics.execution`,
:mod:`safesep.physics.safety` and :mod:`safesep.physics.crossing`, compiled here.

The loop :func:`_py_mc_kernel` is plain Python: :mod:`safesep.engine.compiled` gives it compiled,
from the ahead-of-time extension when it was built (no numba import at all), else with
numba just in time (:func:`bind_compiled` binds the compiled helpers it calls first).

Numba's on-disk cache (``cache=True``) is keyed to the time stamp of *this* file only,
yet the compiled kernel holds those modules' functions too: :func:`refresh_cache` drops
the kernel's cached machine code whenever their sources changed.
"""

import hashlib
import inspect
import math
from pathlib import Path

import numpy as np

from . import compiled, philox
from ..physics.execution import dispersions_of_normals, executed_impulse
from .outcomes import ENGINE_FIELDS, KERNEL_PARAMS, check_layout
from .rng import DISPERSION_SIGMAS, SOURCES, dispersion_sigmas
from ..physics.safety import min_rn_terms

__all__ = ["mc_kernel", "simulate_rows", "simulate_rows_counter", "counter_params", "N_FIELDS", "KERNEL_SCALARS",
           "KERNEL_ARRAYS", "SCRATCH"]


def _py_row(f1, f2, delta_b, ada_e2, adlambda_e2, adex_e2, adey_e2, adix_e2, adiy_e2, ade_e2, adi_e2,
            ada_e24, adlambda_e24, min_rn_e2, tn_crossing, slope_ada_e2, slope_adlambda_e24):
    return (f1, f2, delta_b, ada_e2, adlambda_e2, adex_e2, adey_e2, adix_e2, adiy_e2, ade_e2, adi_e2,
            ada_e24, adlambda_e24, min_rn_e2, tn_crossing, slope_ada_e2, slope_adlambda_e24)


check_layout(inspect.signature(_py_row).parameters, ENGINE_FIELDS, "kernel._row")
N_FIELDS = len(ENGINE_FIELDS)

#: The arrays of an :class:`EpochMaps` that close :class:`safesep.engine.outcomes.KernelParams`.
KERNEL_ARRAYS = ("release_to_e2", "impulse_e2", "drag_e2", "e2_to_e24", "drag_e24")
#: The scalar parameters of :class:`safesep.engine.outcomes.KernelParams`, in the order of the
#: kernel's ``scal`` array; the rest are :data:`KERNEL_ARRAYS`.
KERNEL_SCALARS = KERNEL_PARAMS[:len(KERNEL_PARAMS) - len(KERNEL_ARRAYS)]
check_layout(KERNEL_PARAMS[len(KERNEL_SCALARS):], KERNEL_ARRAYS, "kernel.KERNEL_SCALARS")

# Positions in the kernel's ``scal`` array (compile-time constants of the loop).
_N_RAD_S, _SPAN_RAD = KERNEL_SCALARS.index("n_rad_s"), KERNEL_SCALARS.index("span_rad")
_DV1_R, _DV1_T, _DV1_N = (KERNEL_SCALARS.index(f"dv1_{c}_m_s") for c in "rtn")
_DV2_R, _DV2_T, _DV2_N = (KERNEL_SCALARS.index(f"dv2_{c}_m_s") for c in "rtn")
_DV2_T_PER_P, _WANT = KERNEL_SCALARS.index("dv2_t_per_p"), KERNEL_SCALARS.index("want")
_DRAG = KERNEL_SCALARS.index("drag_m_per_delta_b")
# Rows of the counter kernel's draws (the sources of safesep.engine.rng.SOURCES, in that order), their
# dimensions, and positions of the spreads in its ``sig`` array (safesep.engine.rng.DISPERSION_SIGMAS).
_F1, _F2, _ATT1, _ATT2, _DB = (list(SOURCES).index(s) for s in ("f1", "f2", "attitude1", "attitude2", "delta_b"))
_SOURCE_DIMS = tuple(dims for _, dims in SOURCES.values())
_SIG_F1, _SIG_F2, _SIG_ATT, _DB_NOM, _SIG_DB = (DISPERSION_SIGMAS.index(s) for s in (
    "sigma_f1", "sigma_f2", "sigma_att_rad", "delta_b_nom_m2_kg", "delta_b_sigma"))


def bind_compiled():
    """Bind the numba-compiled helpers the loop calls (inlined), and drop stale cached
    machine code (:func:`refresh_cache`); imports numba."""
    from numba import njit

    from ..physics import crossing as crossing_module, execution, safety
    from . import outcomes, rng

    g = globals()
    if "_row" not in g:
        g["_executed"] = njit(cache=True, nogil=True, inline="always")(executed_impulse)
        g["_disperse"] = njit(cache=True, nogil=True, inline="always")(dispersions_of_normals)
        g["_eq26"] = njit(cache=True, nogil=True, inline="always")(min_rn_terms)
        g["_row"] = njit(cache=True, nogil=True, inline="always")(_py_row)
        g["_crossing"] = crossing_module.crossing
        philox.bind_compiled()
        g["_fill"] = philox._fill
        g["_core"] = njit(cache=True, nogil=True)(_py_mc_kernel)
        cache_dir = getattr(getattr(g["_row"], "_cache", None), "_cache_path", None)
        if cache_dir:
            refresh_cache(cache_dir, [m.__file__ for m in (crossing_module, execution, outcomes, rng, safety)])


def _py_mc_kernel(f1, f2, eps1, eps2, delta_b, scal, a12, g2, d2, p24, d24, out):
    """Write the rows ``out`` (N_FIELDS, n) of ``n = f1.size`` samples from their
    dispersions (f1, f2 (n,), eps1, eps2 (3, n) [rad], delta_b (n,) [m^2/kg]); ``scal``:
    :data:`KERNEL_SCALARS`; the rest: the arrays of the run's EpochMaps."""
    inv_n = 1.0 / scal[_N_RAD_S]
    span = scal[_SPAN_RAD]
    v1r, v1t, v1n = scal[_DV1_R], scal[_DV1_T], scal[_DV1_N]
    v2r, v2t, v2n = scal[_DV2_R], scal[_DV2_T], scal[_DV2_N]
    dv2_t_per_p = scal[_DV2_T_PER_P]
    want = scal[_WANT]
    drag = scal[_DRAG]
    x2k = np.empty(6)
    s2 = np.empty(6)
    for i in range(f1.size):
        # Eq. (23) for both maneuvers (the second as commanded with Eq. 19).
        r1, t1, n1 = _executed(f1[i], eps1[0, i], eps1[1, i], eps1[2, i], v1r, v1t, v1n)
        r2, t2, n2 = _executed(f2[i], eps2[0, i], eps2[1, i], eps2[2, i], v2r, v2t, v2n)
        # The epoch maps (transitions.EpochMaps).
        for k in range(6):
            x2k[k] = (a12[k, 0] * r1 + a12[k, 1] * t1 + a12[k, 2] * n1) + (g2[k, 0] * r2 + g2[k, 1] * t2 + g2[k, 2] * n2)
        db = delta_b[i]
        ada2 = x2k[0] + db * d2[0]
        adl2 = x2k[1] + db * d2[1]
        dex = x2k[2] + db * d2[2]
        dey = x2k[3] + db * d2[3]
        dix = x2k[4] + db * d2[4]
        diy = x2k[5] + db * d2[5]
        ada24 = db * d24[0]
        adl24 = db * d24[1]
        for k in range(6):
            ada24 += p24[0, k] * x2k[k]
            adl24 += p24[1, k] * x2k[k]
        # Eq. (26).
        num, den2 = _eq26(dex, dey, dix, diy)
        min_rn = num / math.sqrt(den2) if den2 > 0.0 else np.nan
        tn = _crossing(inv_n * r1, 2.0 * inv_n * t1, drag * db, inv_n * n1, span)
        # d/d|p|: Eq. (23) of the commanded change (0, d dv_T2/d|p|, 0), then propagated.
        sr, st, sn = _executed(f2[i], eps2[0, i], eps2[1, i], eps2[2, i], 0.0, dv2_t_per_p, 0.0)
        slope_l = 0.0
        for k in range(6):
            s2[k] = g2[k, 0] * sr + g2[k, 1] * st + g2[k, 2] * sn
            slope_l += p24[1, k] * s2[k]
        vals = _row(f1=f1[i], f2=f2[i], delta_b=db, ada_e2=ada2, adlambda_e2=adl2, adex_e2=dex, adey_e2=dey,
                    adix_e2=dix, adiy_e2=diy, ade_e2=math.sqrt(dex * dex + dey * dey),
                    adi_e2=math.sqrt(dix * dix + diy * diy), ada_e24=ada24, adlambda_e24=adl24,
                    min_rn_e2=min_rn, tn_crossing=tn, slope_ada_e2=want * s2[0],
                    slope_adlambda_e24=want * slope_l)
        for k in range(N_FIELDS):
            out[k, i] = vals[k]


#: Samples per scratch block of :func:`_py_mc_kernel_counter` (its draws stay in cache).
SCRATCH = 256


def _py_mc_kernel_counter(keys, on, sig, first_sample, scal, a12, g2, d2, p24, d24, out):
    """:func:`_py_mc_kernel` on samples first_sample.. (``out`` (N_FIELDS, n)) whose dispersions
    it draws itself, block by block, from the counter-based streams (:mod:`safesep.engine.philox`) of
    the sources f1, f2, attitude1, attitude2, delta_b: ``keys`` (5,) their Philox keys, ``on``
    (5,) 1 where drawn (else zeros), ``sig`` the spreads :data:`safesep.engine.rng.DISPERSION_SIGMAS`
    (sigma_f1, sigma_f2, sigma_att [rad], dB_nom [m^2/kg], sigma_dB [-]). The dispersions are
    :func:`safesep.physics.execution.dispersions_of_normals`, as in :func:`safesep.engine.rng.draw_dispersions`."""
    n = out.shape[1]
    z = np.zeros((5, 3, SCRATCH))
    f1 = np.empty(SCRATCH)
    f2 = np.empty(SCRATCH)
    db = np.empty(SCRATCH)
    e1 = np.empty((3, SCRATCH))
    e2 = np.empty((3, SCRATCH))
    rows = np.empty((N_FIELDS, SCRATCH))  # whole C-ordered blocks: faster than strided slices of out
    s_f1, s_f2, s_att, db_nom, s_db = sig[_SIG_F1], sig[_SIG_F2], sig[_SIG_ATT], sig[_DB_NOM], sig[_SIG_DB]
    for a in range(0, n, SCRATCH):
        m = min(SCRATCH, n - a)
        for src in range(len(_SOURCE_DIMS)):
            if on[src] != 0:
                dims = _SOURCE_DIMS[src]
                _fill(keys[src], first_sample + a, dims, z[src, :dims, :m])
        for k in range(SCRATCH):  # past m (a last block): earlier or zero draws, valid inputs, not kept
            for q in range(3):  # the attitude axes; the scalar dispersions are those of every q
                f1[k], f2[k], e1[q, k], e2[q, k], db[k] = _disperse(
                    z[_F1, 0, k], z[_F2, 0, k], z[_ATT1, q, k], z[_ATT2, q, k], z[_DB, 0, k], s_f1, s_f2, s_att,
                    db_nom, s_db)
        _core(f1, f2, e1, e2, db, scal, a12, g2, d2, p24, d24, rows)
        out[:, a:a + m] = rows[:, :m]


def _flat_params(prm):
    """The scalars array and the five EpochMaps arrays of KernelParams ``prm``."""
    scal = np.array([float(getattr(prm, k)) for k in KERNEL_SCALARS])
    return scal, [np.ascontiguousarray(getattr(prm, k), dtype=np.float64) for k in KERNEL_ARRAYS]


def counter_params(model, seed, p_m_s):
    """The arguments of the compiled counter kernel but the first sample and the rows:
    (keys, on, sig, scal, five EpochMaps arrays), for :func:`simulate_rows_counter`."""
    from .rng import source_keys

    if model.rng != "counter":
        raise ValueError(f"rng {model.rng!r}: only the counter streams are drawn in the kernel")
    active = set(model.active_sources())
    on = np.array([1 if s in active else 0 for s in SOURCES], dtype=np.int64)
    sig = np.array(dispersion_sigmas(model), dtype=np.float64)
    scal, arrays = _flat_params(model.kernel_params(abs(float(p_m_s))))
    return (source_keys(seed), on, sig, scal, *arrays)


def simulate_rows_counter(model, seed, start, stop, p_m_s, params=None):
    """Rows (N_FIELDS, stop - start) of samples start..stop-1 of run ``seed`` at |p| =
    ``p_m_s``, drawn inside the compiled loop (``model.rng == "counter"``); the same bits as
    :func:`simulate_rows` on :func:`safesep.engine.rng.draw_dispersions` (a test checks).
    ``params``: :func:`counter_params` of the same arguments, computed once for many calls."""
    keys, on, sig, scal, *arrays = counter_params(model, seed, p_m_s) if params is None else params
    out = np.empty((N_FIELDS, stop - start))
    compiled.get("mc_kernel_counter")(keys, on, sig, np.int64(start), scal, *arrays, out)
    return out


def mc_kernel(f1, f2, eps1, eps2, delta_b, prm, out):
    """The compiled loop (:func:`_py_mc_kernel`) on :class:`safesep.engine.outcomes.KernelParams`
    ``prm``: writes the rows ``out`` (N_FIELDS, n) [float64]."""
    scal, c = _flat_params(prm)
    f = [np.asarray(x, dtype=np.float64) for x in (f1, f2, eps1, eps2, delta_b)]
    compiled.get("mc_kernel")(*f, scal, *c, out)


def refresh_cache(cache_dir, sources, prefix="kernel."):
    """Delete the cached ``prefix*.nbi/.nbc`` files in ``cache_dir`` unless a stamp of the
    current ``sources`` (files) is there; returns True if it deleted. Never raises on a
    read-only installation."""
    digest = hashlib.sha256(b"".join(Path(f).read_bytes() for f in sources)).hexdigest()[:16]
    cache_dir = Path(cache_dir)
    stamp = cache_dir / f"{prefix}deps-{digest}.stamp"
    try:
        if stamp.exists():
            return False
        for f in list(cache_dir.glob(f"{prefix}*.nbi")) + list(cache_dir.glob(f"{prefix}*.nbc")):
            f.unlink(missing_ok=True)
        for old in cache_dir.glob(f"{prefix}deps-*.stamp"):
            old.unlink(missing_ok=True)
        stamp.touch()
    except OSError:
        return False
    return True


def simulate_rows(model, disp, p_m_s):
    """Rows (N_FIELDS, n) of the samples with dispersions ``disp`` at |p| = ``p_m_s``."""
    out = np.empty((N_FIELDS, disp.f1.size))
    mc_kernel(disp.f1, disp.f2, disp.eps1_rad, disp.eps2_rad,
              disp.delta_b_m2_kg, model.kernel_params(abs(float(p_m_s))), out)
    return out
