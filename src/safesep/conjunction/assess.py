"""One conjunction assessed the way the field reports it: miss distance, relative speed,
Mahalanobis distance, the 2-D Pc and whether it is valid, the Monte Carlo and the 3-D Nc where
needed, Alfano's maximum Pc over covariance scaling, and a recommendation against NASA CARA's
1e-4 maneuver threshold (:data:`safesep.constants.CARA_PC_THRESHOLD`).

Methods (``method``): ``"2d"`` Foster's 2-D Pc and its validity test; ``"mc"`` also the Monte
Carlo; ``"3d"`` also the 3-D Nc; ``"auto"`` (default) the 2-D Pc, and the Monte Carlo and the 3-D
Nc where the 2-D method is not valid; ``"all"`` every one. The Monte Carlo and the 3-D Nc are
valid for any encounter inside the window (their assumptions: Gaussian states at TCA, the
propagator's dynamics; the 3-D Nc also a linear covariance propagation); the 2-D Pc only where
:func:`safesep.conjunction.validity.validity_2d` passes. The recommended Pc is the 2-D one where
valid, else the Monte Carlo's, else the 3-D one.

The default window is the whole pass: TCA +- half the shorter orbital period (at least
Coppola's validity half-width dt, where that is shorter).

>>> import numpy as np
>>> r1 = np.array([7e6, 0.0, 0.0]); v1 = np.array([0.0, 7546.0, 0.0])
>>> r2 = r1 + np.array([30.0, 0.0, 0.0]); v2 = np.array([0.0, 0.0, 7546.0])   # crossing, 30 m radially
>>> c = np.diag([400.0, 2500.0, 100.0, 1e-4, 1e-4, 1e-4])
>>> a = assess_conjunction(r1, v1, c, r2, v2, c, 5.0, method="2d")
>>> a.valid_methods, a.recommended_method, f"{a.pc_2d:.3e}"
(['2d', 'mc', '3d'], '2d', '4.935e-03')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .. import status
from ..constants import CARA_PC_THRESHOLD
from ..errors import InputError
from .encounter import encounter
from .nc3d import nc3d
from .pc2d import max_pc_over_scale, pc2d_plane
from .sdmc import McResult, pc_monte_carlo, window_of
from .track import conjunction_forces, orbital_period_s
from .validity import Validity2D, validity_2d

__all__ = ["METHODS", "FORCE_CHOICES", "Assessment", "assess_conjunction", "assess_cdm", "with_methods", "default_window_s",
           "threshold_text", "check_conjunction_options"]

#: ``method`` values.
METHODS = ("auto", "2d", "mc", "3d", "all")


@dataclass
class Assessment:
    """A conjunction assessed: the encounter's numbers, each method's Pc (None where not
    computed), which methods are valid, the recommended Pc and the recommendation."""

    hbr_m: float
    window_s: tuple
    miss_distance_m: float
    relative_speed_m_s: float
    mahalanobis: float
    tau_s: tuple
    validity_half_width_s: float
    pc_2d: float
    validity: Validity2D
    max_pc: float
    max_pc_scale: float
    dynamics: str
    pc_mc: McResult | None = None
    pc_3d: float | None = None
    nc_3d: float | None = None
    valid_methods: list = field(default_factory=list)
    recommended_method: str = "2d"
    recommended_pc: float = float("nan")
    recommendation: str = ""

    def to_dict(self):
        return {"hbr_m": self.hbr_m, "window_s": list(self.window_s), "miss_distance_m": self.miss_distance_m,
                "relative_speed_m_s": self.relative_speed_m_s, "mahalanobis_distance": self.mahalanobis,
                "conjunction_duration_s": {"tau0": self.tau_s[0], "tau1": self.tau_s[1],
                                           "validity_half_width": self.validity_half_width_s},
                "pc_2d": self.pc_2d, "pc_2d_valid": self.validity.valid, "pc_2d_invalid_because": list(self.validity.reasons),
                "pc_2d_offset_variation": self.validity.variation,
                "pc_mc": None if self.pc_mc is None else self.pc_mc.to_dict(),
                "pc_3d": self.pc_3d, "nc_3d": self.nc_3d,
                "max_pc_over_covariance_scale": {"pc": self.max_pc, "scale": self.max_pc_scale},
                "dynamics": self.dynamics, "valid_methods": list(self.valid_methods),
                "recommended_method": self.recommended_method, "recommended_pc": self.recommended_pc,
                "threshold": CARA_PC_THRESHOLD, "threshold_source": "NASA CARA (Conjunction Assessment Risk Analysis)",
                "recommendation": self.recommendation}


def default_window_s(enc, r1_m, v1_m_s, r2_m, v2_m_s):
    """The whole pass, TCA +- half the shorter orbital period [s] (a pair (t0, t1)); the
    probability of a conjunction can accumulate far outside Coppola's linear bounds (the 3-D Nc
    of CARA's Omitron test 08 does, over +-300 s where the linear bounds span 4 s)."""
    period = float(np.nanmin([orbital_period_s(r1_m, v1_m_s), orbital_period_s(r2_m, v2_m_s)]))
    return (-period / 2.0, period / 2.0)


def threshold_text(pc, ci=None, method="2-D"):
    """The recommendation against CARA's 1e-4: above, below, or undecided by the interval."""
    t = CARA_PC_THRESHOLD
    tt = f"{t:.0e}".replace("e-0", "e-")
    if pc is None or not math.isfinite(pc):
        return "no Pc could be computed: see the reasons above"
    if ci is not None and ci[0] <= t <= ci[1]:
        return (f"undecided: the {method} Pc {pc:.3g} has a 95 % interval [{ci[0]:.3g}, {ci[1]:.3g}] that holds "
                f"NASA CARA's {tt} maneuver threshold; more samples decide it")
    if (ci[0] if ci is not None else pc) > t:
        return (f"above NASA CARA's {tt} maneuver threshold: the {method} Pc is {pc:.3g}; plan a risk-mitigation "
                "maneuver (or get better orbit determination)")
    return f"below NASA CARA's {tt} maneuver threshold: the {method} Pc is {pc:.3g}; no maneuver needed for this Pc"


def _check(hbr_m, method):
    if method not in METHODS:
        raise InputError("method", method, "-", f"one of {', '.join(METHODS)}")
    if not (math.isfinite(float(hbr_m)) and float(hbr_m) >= 0.0):
        raise InputError("hbr_m", hbr_m, "m", "a finite radius >= 0")


def assess_conjunction(r1_m, v1_m_s, cov1, r2_m, v2_m_s, cov2, hbr_m, window_s=None, method="auto", samples=10_000,
                       seed=0, forces=None, threads=None) -> Assessment:
    """The :class:`Assessment` of one conjunction: inertial states ``(3,)`` [m, m/s] and
    covariances ``(6, 6)`` at TCA, combined hard-body radius [m], ``window_s`` a half-width or
    (t0, t1) [s from TCA] (default :func:`default_window_s`), ``method`` of :data:`METHODS`,
    the Monte Carlo's ``samples`` and ``seed``, ``forces`` (default
    :func:`safesep.conjunction.track.conjunction_forces`)."""
    _check(hbr_m, method)
    hbr = float(hbr_m)
    r1, v1, r2, v2 = (np.asarray(a, dtype=float).reshape(3) for a in (r1_m, v1_m_s, r2_m, v2_m_s))
    c1, c2 = (np.asarray(c, dtype=float).reshape(6, 6) for c in (cov1, cov2))
    enc = encounter(r1, v1, c1, r2, v2, c2, hbr)
    window = default_window_s(enc, r1, v1, r2, v2) if window_s is None else window_of(window_s)
    forces = conjunction_forces(r1, v1, r2, v2, window, forces)
    ok = enc.status == status.OK
    p2 = float(pc2d_plane(enc.miss_plane_m, enc.cov_plane_m2, hbr)) if ok else float("nan")
    mx, k = max_pc_over_scale(enc.miss_plane_m, enc.cov_plane_m2, hbr) if ok else (np.nan, np.nan)
    val = validity_2d(enc, r1, v1, c1, r2, v2, c2, hbr, window, forces)
    want_more = method in ("all",) or (method == "auto" and not val.valid)
    mc = (pc_monte_carlo(r1, v1, c1, r2, v2, c2, hbr, window, samples=samples, seed=seed, forces=forces,
                         threads=threads) if want_more or method == "mc" else None)
    n3 = nc3d(r1, v1, c1, r2, v2, c2, hbr, window, forces) if want_more or method == "3d" else None
    dyn = ("two-body" if forces.zonal_degree == 0 else f"point mass + zonals to J{forces.zonal_degree}") + (
        " + drag" if forces.drag else "")
    a = Assessment(hbr, window, float(enc.miss_distance_m), float(enc.relative_speed_m_s), float(enc.mahalanobis),
                   (float(enc.tau0_s), float(enc.tau1_s)), float(enc.validity_half_width_s), p2, val, float(mx), float(k),
                   dyn)
    return with_methods(a, mc, n3)


def with_methods(a: Assessment, mc=None, n3=None) -> Assessment:
    """``a`` with the Monte Carlo ``mc`` (:class:`McResult`) and the 3-D Nc ``n3``
    (:class:`safesep.conjunction.nc3d.Nc3D`) where given, and its valid methods, recommended Pc
    and recommendation again (the recommended Pc: the 2-D one where valid, else the Monte
    Carlo's where it has hits or no 3-D Nc is there, else the 3-D one)."""
    mc = a.pc_mc if mc is None else mc
    pc3, nc3 = (a.pc_3d, a.nc_3d) if n3 is None else ((n3.pc, n3.nc) if n3.status == status.OK else (None, None))
    valid = (["2d"] if a.validity.valid else []) + ["mc", "3d"]
    mc_ok = mc is not None and math.isfinite(mc.estimate) and (mc.hits > 0 or pc3 is None)
    if a.validity.valid:
        rec, pc, text = "2d", a.pc_2d, threshold_text(a.pc_2d, None, "2-D")
    elif mc_ok:
        rec, pc, text = "mc", mc.estimate, threshold_text(mc.estimate, mc.ci95, "Monte Carlo")
    elif pc3 is not None:
        rec, pc, text = "3d", pc3, threshold_text(pc3, None, "3-D")
    else:
        rec, pc = "2d", a.pc_2d
        text = ("the 2-D method is not valid here (" + "; ".join(a.validity.reasons) + "): compute the Monte Carlo "
                "(--method mc) or the 3-D Nc (--method 3d)")
    return replace(a, pc_mc=mc, pc_3d=pc3, nc_3d=nc3, valid_methods=valid, recommended_method=rec,
                   recommended_pc=float(pc), recommendation=text)


#: ``--forces`` of ``safesep conjunction``: the zonal degree of each choice (None: automatic).
FORCE_CHOICES = {"auto": None, "two-body": 0, "j2": 2}


def check_conjunction_options(samples, window_s, hbr_m):
    """The options of ``safesep conjunction`` checked before the CDM is read (one-line errors)."""
    if samples is not None and not (isinstance(samples, int) and 1 <= samples <= 10 ** 8):
        raise InputError("--samples", samples, "-", "a whole number in [1, 100000000]")
    if window_s is not None and not (math.isfinite(window_s) and window_s > 0.0):
        raise InputError("--window-s", window_s, "s", "a half-width > 0 (the window is TCA - S to TCA + S)")
    if hbr_m is not None and not (math.isfinite(hbr_m) and hbr_m >= 0.0):
        raise InputError("--hbr-m", hbr_m, "m", "a finite radius >= 0")


def assess_cdm(cdm, hbr_m, window_s=None, method="auto", samples=10_000, seed=0, forces="auto") -> Assessment:
    """:func:`assess_conjunction` of a CDM (:class:`safesep.io.formats.cdm.Cdm`: its objects' inertial
    states and RTN covariances at TCA), ``forces`` one of :data:`FORCE_CHOICES`."""
    from ..dynamics.forces import ForceModel
    from .encounter import covariance_to_inertial

    o1, o2 = cdm.objects
    c1 = covariance_to_inertial(o1.cov_rtn, o1.r_m, o1.v_m_s)
    c2 = covariance_to_inertial(o2.cov_rtn, o2.r_m, o2.v_m_s)
    degree = FORCE_CHOICES[forces]
    model = None if degree is None else ForceModel(zonal_degree=degree)
    return assess_conjunction(o1.r_m, o1.v_m_s, c1, o2.r_m, o2.v_m_s, c2, hbr_m, window_s, method, samples, seed,
                              model)
