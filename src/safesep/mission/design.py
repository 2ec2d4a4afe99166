"""The separation design: Table 1 logic, Table 2 bounds (Eqs. 11-12), the baseline
(Eqs. 10, 13-17), the admissible k (Eq. 15) with dlambda_F (Eq. 14), and the drift-reduction
range of p (Eqs. 18-22).

>>> d = design_separation(default_mission())
>>> [round(x, 6) for x in d.dv1_rtn_m_s], d.k_admissible
([-1.32925, -0.162718, 0.441269], [1, 3])
"""

from __future__ import annotations

from dataclasses import dataclass, field, asdict
import math

import numpy as np

from ..constants import DEG_RAD
from ..physics.drag import ballistic_drag_coefficient, drag_scale_m
from ..errors import InfeasibleDesignError
from ..physics.impulses import impulse_roe_change, kpi_release_impulse, kpi_tangential_m_s
from .schema import Mission
from .stations import u1_deg_of
from .files import default_mission
from ..physics.orbit import CarrierOrbit
from ..physics.roe import propagate_keplerian
from ..physics.crossing import crossing_numpy
from ..physics.execution import reduced_tangential_m_s
from ..physics.safety import camera_fov_limits_m, min_rn_distance
from .camera import camera_of, nominal_events

__all__ = ["Design", "Check", "ROLES", "trajectory_checks", "eq22_lower_bound", "design_separation", "table2_bounds", "baseline_impulses", "admissible_k", "p_range",
           "release_tn_crossing_m", "carrier_orbit", "delta_b_m2_kg", "k_max_search", "design_checks",
           "final_adlambda_m"]

#: Largest odd k searched for Eq. (15).
k_max_search = 999


#: Roles of a check: ``hard`` (a failure fails the design), ``advisory`` (shown, not failing: the
#: role of the verdict's event it mirrors, [acceptance] PREFIX_advisory), ``proxy`` (the paper's
#: linear stand-in for a check made along the trajectory; shown beside it, never judged).
ROLES = ("hard", "advisory", "proxy")


@dataclass(frozen=True)
class Check:
    """One constraint of Table 1: pass/fail and its margin (positive = satisfied), its role
    (:data:`ROLES`) and, for a check along the nominal trajectory, the verdict's event of the
    same question and window (:data:`safesep.mission.events.EVENT`)."""

    identifier: str
    description: str
    passed: bool
    value: float
    limit: float
    margin: float
    unit: str
    role: str = "hard"
    event: str | None = None
    waiver: str | None = None  # the mission's reason to accept the check broken ([acceptance])

    @property
    def fails(self):
        """A hard check that does not pass and is not waived (an advisory or proxy one never
        fails the design)."""
        return self.role == "hard" and not self.passed and not self.waiver


@dataclass(frozen=True)
class Design:
    """A separation design; every length in metres, every impulse in m/s (RTN)."""

    a_m: float
    n_rad_s: float
    v_m_s: float
    u1_rad: float
    configuration: str
    eta_rad: float
    e_tilde_m_s: float
    ade_min_m: float
    adi_margin_m: float
    bounds_m: dict
    ade_f_m: float
    adi_f_m: float
    dv1_rtn_m_s: tuple
    dv2_relative_rtn_m_s: tuple
    dv2_carrier_burn_without_p_rtn_m_s: tuple
    adlambda_star_m: float
    ada1_m: float
    k_admissible: list
    adlambda_f_m: dict
    k: int
    u2_rad: float
    e1_m_s: float
    e2_m_s: float
    p_range_m_s: tuple
    p_3sigma_m_s: float
    delta_b_m2_kg: float
    drag_scale_m: float
    nearest_tn_crossing_m: float | None
    nearest_tn_crossing_3sigma_m: float | None
    checks: list = field(default_factory=list)

    def to_dict(self):
        """Plain-JSON dict (k keys as strings)."""
        d = asdict(self)
        d["adlambda_f_m"] = {str(k): v for k, v in self.adlambda_f_m.items()}
        for key in ("dv1_rtn_m_s", "dv2_relative_rtn_m_s", "dv2_carrier_burn_without_p_rtn_m_s", "p_range_m_s"):
            d[key] = list(d[key])
        return d

    def carrier_burn_rtn_m_s(self, p_m_s):
        """Burn 2 as the carrier commands it [m/s], RTN: minus the relative-equivalent dv2 of
        Eq. (17) with its tangential component reduced in magnitude by |p| (Eq. 19). The one
        definition of the commanded burn (``design --json``, ``carrier.opm``, the report).

        >>> d = design_separation(default_mission())
        >>> [round(x, 6) for x in d.carrier_burn_rtn_m_s(0.055)]
        [1.32925, -0.107718, 0.0]
        """
        rel = list(self.dv2_relative_rtn_m_s)
        rel[1] = float(reduced_tangential_m_s(rel[1], p_m_s))
        return tuple(-x + 0.0 for x in rel)

    def aroe_after_first_m(self, f1=1.0):
        """Dimensional ROE [m] right after the (scaled) separation impulse, ``(6, ...)``."""
        dv = np.multiply.outer(np.asarray(self.dv1_rtn_m_s), np.asarray(f1, dtype=float))
        return impulse_roe_change(dv, self.u1_rad, self.n_rad_s)

    def aroe_final_m(self, p_m_s=0.0):
        """Nominal dimensional ROE [m] right after the second maneuver (no drag), with the
        commanded tangential component reduced in magnitude by |p| (Eq. 19; for the leading
        configuration dv_T2 > 0 and this is dv_T2 - |p|)."""
        d1 = self.aroe_after_first_m()
        d1 = propagate_keplerian(d1, self.u1_rad, self.u2_rad)
        r, t, nn = self.dv2_relative_rtn_m_s
        dv2 = np.array([r, reduced_tangential_m_s(t, p_m_s), nn])
        return d1 + impulse_roe_change(dv2, self.u2_rad, self.n_rad_s)


def carrier_orbit(mission: Mission) -> CarrierOrbit:
    """The carrier's near-circular orbit from the mission description."""
    c = mission.carrier
    return CarrierOrbit.from_altitude(c.altitude_m, c.inclination_deg, c.eccentricity, c.raan_deg)


def delta_b_m2_kg(mission: Mission) -> float:
    """Differential ballistic drag coefficient dB = B_deployed - B_carrier [m^2/kg]."""
    d, c = mission.deployed, mission.carrier
    return (ballistic_drag_coefficient(d.drag_coefficient, d.area_m2, d.mass_kg)
            - ballistic_drag_coefficient(c.drag_coefficient, c.area_m2, c.mass_kg))


def table2_bounds(mission: Mission, n_rad_s, check_aim=True):
    """Eq. (11), safety #5 and #7, Eq. (12): the Table 2 bounds [m] of a de and a di, with
    the deployer error e~ [m/s], a de_min [m] and the cross-track margin e~/n [m].
    Raises :class:`InfeasibleDesignError` where a range is empty or (``check_aim``) the aim
    lies outside."""
    dep, con, aim = mission.deployer, mission.constraints, mission.aim
    e_tilde = dep.error_fraction * dep.dv_m_s
    ade_min = 4.0 * e_tilde / n_rad_s
    adi_margin = e_tilde / n_rad_s
    # Lower bounds also from passive safety (#5), upper from the camera FOV (Eq. 12) at the
    # worst case, the smallest along-track separation.
    ade_lo = max(ade_min, con.min_rn_distance_m)
    adi_lo = con.min_rn_distance_m + adi_margin
    ade_hi, adi_hi = camera_fov_limits_m(con.adlambda_min_m, con.camera_half_fov_r_deg * DEG_RAD,
                                         con.camera_half_fov_n_deg * DEG_RAD)
    bounds = {"adlambda": [con.adlambda_min_m, con.adlambda_max_m],
              "ade": [ade_lo, ade_hi], "adi": [adi_lo, adi_hi]}
    if ade_lo > ade_hi:
        raise InfeasibleDesignError(
            "Table 2 (a de)", f"minimum a de {ade_lo:.2f} m (Eq. 11 / min R-N distance) exceeds the camera "
            f"limit {ade_hi:.2f} m (Eq. 12) by {ade_lo - ade_hi:.2f} m", ade_lo - ade_hi, "m")
    if adi_lo > adi_hi:
        raise InfeasibleDesignError(
            "Table 2 (a di)", f"minimum a di {adi_lo:.2f} m (min R-N distance + margin) exceeds the camera "
            f"limit {adi_hi:.2f} m (Eq. 12) by {adi_lo - adi_hi:.2f} m", adi_lo - adi_hi, "m")
    for name, val, lo, hi in (("aim.ade_m", aim.ade_m, ade_lo, ade_hi), ("aim.adi_m", aim.adi_m, adi_lo, adi_hi)):
        if not check_aim:
            break
        if val < lo:
            raise InfeasibleDesignError(f"Table 2 ({name})", f"{name} = {val:g} m is below the minimum "
                                        f"{lo:.2f} m by {lo - val:.2f} m", lo - val, "m")
        if val > hi:
            raise InfeasibleDesignError(f"Table 2 ({name})", f"{name} = {val:g} m is above the maximum "
                                        f"{hi:.2f} m by {val - hi:.2f} m", val - hi, "m")
    return e_tilde, ade_min, adi_margin, bounds


def baseline_impulses(mission: Mission, n_rad_s):
    """Eqs. (10) and (13): the release dv1 and the relative-equivalent second impulse dv2
    (RTN, m/s), a dlambda* [m] and a da1 [m]. Table 1's signs: leading -> dv_R1, dv_T1 < 0."""
    dv, aim = mission.deployer.dv_m_s, mission.aim
    leading = mission.constraints.configuration == "leading"
    sign = -1.0 if leading else 1.0
    eta = math.pi if leading else 0.0  # anti-parallel / parallel e/i vectors (Table 1)
    dv1 = kpi_release_impulse(dv, aim.ade_m, aim.adi_m, n_rad_s, eta, radial_sign=sign)
    if dv1 is None:
        dv_t1, dv_n1 = kpi_tangential_m_s(aim.ade_m, n_rad_s, eta), n_rad_s * aim.adi_m
        need = math.hypot(dv_t1, dv_n1)
        raise InfeasibleDesignError(
            "Eq. (13)", f"deployer.dv_m_s = {dv:g} m/s is too small for aim.ade_m = {aim.ade_m:g} m and "
            f"aim.adi_m = {aim.adi_m:g} m: their tangential and normal components alone need {need:.6f} m/s "
            f"({need - dv:.6f} m/s more)",
            need - dv, "m/s")
    dv_r1, dv_t1, _ = dv1
    dv2 = (dv_r1, -dv_t1, 0.0)  # Eq. (10): dv_R2 = dv_R1, dv_T2 = -dv_T1
    return dv1, dv2, -4.0 * dv_r1 / n_rad_s, 2.0 * dv_t1 / n_rad_s  # first of Eq. (10); a da1


def final_adlambda_m(k, ada1_m, adlambda_star_m):
    """Eq. (14): a dlambda_F [m] after the second maneuver at u1 + k pi (k odd), from a da1
    and a dlambda* [m]; numpy arrays broadcast."""
    return -1.5 * k * math.pi * ada1_m + adlambda_star_m


def admissible_k(mission: Mission, ada1_m, adlambda_star_m):
    """Eqs. (14)-(15): the odd k whose a dlambda_F(k) = -1.5 k pi a da1 + a dlambda* lies
    in the along-track window, the k used (the mission's, else the largest), and
    a dlambda_F [m] per admissible k."""
    con, aim = mission.constraints, mission.aim
    lo, hi = con.adlambda_min_m, con.adlambda_max_m
    want = 1.0 if con.configuration == "leading" else -1.0

    def adl_f(k):
        return final_adlambda_m(k, ada1_m, adlambda_star_m)

    def gap(k):
        return min(abs(want * adl_f(k) - lo), abs(want * adl_f(k) - hi))

    ks = [k for k in range(1, k_max_search + 1, 2) if lo <= want * adl_f(k) <= hi]
    if not ks:
        best = min(range(1, k_max_search + 1, 2), key=gap)
        raise InfeasibleDesignError(
            "Eq. (15)", f"no odd k puts a dlambda_F in [{lo:g}, {hi:g}] m; the nearest, k = {best}, gives "
            f"{adl_f(best):.1f} m, {gap(best):.1f} m outside", gap(best), "m")
    if aim.k is not None and aim.k not in ks:
        raise InfeasibleDesignError(
            "Eq. (15)", f"aim.k = {aim.k} gives a dlambda_F = {adl_f(aim.k):.1f} m outside [{lo:g}, {hi:g}] m; "
            f"admissible k: {ks}", gap(aim.k), "m")
    return ks, (ks[-1] if aim.k is None else aim.k), {kk: adl_f(kk) for kk in ks}


def p_range(mission: Mission, dv_t1_m_s, dv_t2_m_s, n_rad_s):
    """Eqs. (21)-(22): the tangential execution errors e1, e2 [m/s] at the mission's sigma
    level and the range [e1 + e2, n a de_F / 4 - e2] of |p| [m/s]."""
    err = mission.errors
    e1 = err.p_sigma_level * err.sigma_f1 * abs(dv_t1_m_s)
    e2 = err.p_sigma_level * err.sigma_f2 * abs(dv_t2_m_s)
    return e1, e2, (e1 + e2, 0.25 * n_rad_s * mission.aim.ade_m - e2)


def release_tn_crossing_m(dv1_rtn_m_s, n_rad_s, span_rad, drag_scale_m=0.0):
    """|r_T| [m] at the nearest T-N crossing before the second maneuver of the release
    ``dv1_rtn_m_s`` (:func:`safesep.physics.crossing.crossing_numpy`, Figure 9); None if none."""
    dv_r, dv_t, dv_n = dv1_rtn_m_s
    x = float(crossing_numpy(dv_r / n_rad_s, 2.0 * dv_t / n_rad_s, drag_scale_m, dv_n / n_rad_s, span_rad))
    return _or_none(x)


def design_separation(mission: Mission | None = None, *, checks=True) -> Design:
    """Design the two-impulse separation of ``mission`` (default: BIROS/AVANTI), step by
    step: :func:`table2_bounds`, :func:`baseline_impulses`, :func:`admissible_k`,
    :func:`p_range`; with its :func:`design_checks` at the mission's p (``checks=False``: its
    ``checks`` left empty, for a search that checks each design at its own p; the nominal
    trajectory's events are the costly part of a design).

    Raises :class:`InfeasibleDesignError` naming the failing constraint and by how much.
    """
    mission = default_mission() if mission is None else mission
    orbit = carrier_orbit(mission)
    a, n, v = orbit.a_m, orbit.n_rad_s, orbit.v_m_s
    con, aim, err = mission.constraints, mission.aim, mission.errors
    leading = con.configuration == "leading"
    u1 = u1_deg_of(mission) * DEG_RAD
    e_tilde, ade_min, adi_margin, bounds = table2_bounds(mission, n)
    dv1, dv2, adl_star, ada1 = baseline_impulses(mission, n)
    ks, k, adl_f = admissible_k(mission, ada1, adl_star)
    u2 = u1 + k * math.pi
    e1, e2, (p_lo, p_hi) = p_range(mission, dv1[1], dv2[1], n)
    db = delta_b_m2_kg(mission)
    c_drag = float(drag_scale_m(db, mission.drag.density_kg_m3, v, n)) if mission.drag.enabled else 0.0
    low = 1.0 - err.p_sigma_level * err.sigma_f1  # deployer under-performance at that sigma level
    design = Design(
        a_m=a, n_rad_s=n, v_m_s=v, u1_rad=u1, configuration=con.configuration, eta_rad=math.pi if leading else 0.0,
        e_tilde_m_s=e_tilde, ade_min_m=ade_min, adi_margin_m=adi_margin, bounds_m=bounds,
        ade_f_m=aim.ade_m, adi_f_m=aim.adi_m, dv1_rtn_m_s=dv1, dv2_relative_rtn_m_s=dv2,
        dv2_carrier_burn_without_p_rtn_m_s=tuple(-x + 0.0 for x in dv2), adlambda_star_m=adl_star, ada1_m=ada1,
        k_admissible=ks, adlambda_f_m=adl_f, k=k, u2_rad=u2,
        e1_m_s=e1, e2_m_s=e2, p_range_m_s=(p_lo, p_hi), p_3sigma_m_s=e1 + e2, delta_b_m2_kg=db,
        drag_scale_m=c_drag, nearest_tn_crossing_m=release_tn_crossing_m(dv1, n, u2 - u1),
        nearest_tn_crossing_3sigma_m=release_tn_crossing_m(tuple(low * x for x in dv1), n, u2 - u1),
    )
    if checks:
        object.__setattr__(design, "checks", design_checks(design, mission))
    return design


def _or_none(x):
    return x if math.isfinite(x) else None


def _check(identifier, description, value, limit, kind, unit, role="hard", event=None):
    margin = (value - limit) if kind == ">=" else (limit - value)
    return Check(identifier, description, bool(margin >= 0.0), float(value), float(limit), float(margin), unit, role,
                 event)


def _role(mission, prefix):
    """The role of a check that mirrors the verdict's event judged by ``[acceptance] PREFIX_*``."""
    return "advisory" if getattr(mission.acceptance, f"{prefix}_advisory") else "hard"


def trajectory_checks(d: Design, mission: Mission, p_m_s, events=None):
    """The checks of the nominal trajectory (:func:`safesep.mission.camera.nominal_events`, the
    verdict's windows and the mission's one camera) at |p| = ``p_m_s`` [m/s]: the R-N
    separation after burn 2 and the 3-D distance against their limits, the camera's range and
    fields of view over the camera window. ``events``: the nominal events if already computed."""
    con = mission.constraints
    cam = camera_of(mission)
    ev = nominal_events(d, mission, p_m_s, cam) if events is None else events
    w0, w1 = cam.window_s
    window = f"{w0:g}-{w1:g} s after burn 2"
    vis = _role(mission, "visibility")
    out = "" if ev["first_out_s"] != ev["first_out_s"] else f"; out of view from {ev['first_out_s']:.0f} s after burn 2"
    checks = [
        _check("safety 5", "passive safety: R-N separation after burn 2 along the nominal trajectory, burn 2 to E24 "
               "(with p and the nominal drag)", ev["rn_min_after_burn2_m"], con.min_rn_distance_m, ">=", "m",
               _role(mission, "passive_safety"), "rn_below_min"),
        _check("3-D distance", "3-D distance along the nominal trajectory, release to E24 (with p and the nominal "
               "drag)", ev["d3_min_m"], con.min_distance_3d_m, ">=", "m", _role(mission, "distance_3d"),
               "d3_below_min"),
    ]
    rng = _check("visibility 1", f"camera range: largest distance along the nominal trajectory over the camera "
                 f"window ({window}{out}) <= [camera] detection_range_m", ev["range_max_m"], cam.range_m, "<=", "m",
                 vis, "camera_range_out")
    fov_r = _check("visibility 2", f"camera FOV in R: largest angle from the boresight in R along the nominal "
                   f"trajectory over the camera window ({window}) <= half FOV_R", ev["fov_r_max_deg"],
                   con.camera_half_fov_r_deg, "<=", "deg", vis, "camera_fov_out")
    fov_n = _check("visibility 3", f"camera FOV in N: largest angle from the boresight in N along the nominal "
                   f"trajectory over the camera window ({window}) <= half FOV_N", ev["fov_n_max_deg"],
                   con.camera_half_fov_n_deg, "<=", "deg", vis, "camera_fov_out")
    return checks + [rng, fov_r, fov_n]


def design_checks(d: Design, mission: Mission, p_m_s=None, events=None):
    """Table 1 constraints of the nominal design at drift reduction ``p_m_s`` [m/s]
    (default: mission.montecarlo.p_m_s), as :class:`Check` s: the paper's design rules, the
    checks along the nominal trajectory (:func:`trajectory_checks`, the verdict's questions
    and windows) and, beside them, the paper's linear proxies of those (role ``proxy``)."""
    con = mission.constraints
    adl = abs(d.adlambda_f_m[d.k])
    p = mission.montecarlo.p_m_s if p_m_s is None else float(p_m_s)
    final = d.aroe_final_m(p)
    ade_star = 2.0 * abs(d.dv1_rtn_m_s[1] - reduced_tangential_m_s(d.dv2_relative_rtn_m_s[1], p)) / d.n_rad_s
    drag_sign = math.copysign(1.0, d.delta_b_m2_kg) * (1.0 if d.configuration == "leading" else -1.0)
    along = trajectory_checks(d, mission, p, events)
    return [
        _check("safety 1", "radar tracking: |a dlambda_F| >= min", adl, con.adlambda_min_m, ">=", "m"),
        _check("safety 3", "differential drag increases the separation (dB sign x direction)",
               drag_sign, 0.0, ">=", "-"),
        (_check("safety 4", f"nearest T-N crossing at {mission.errors.p_sigma_level:g} sigma deployer "
                "under-performance >= min R-N distance", d.nearest_tn_crossing_3sigma_m, con.min_rn_distance_m, ">=", "m")
         if d.nearest_tn_crossing_3sigma_m is not None else
         Check("safety 4", "no crossing of the T-N plane before the second maneuver", True, math.inf,
               con.min_rn_distance_m, math.inf, "m")),
        along[0],
        _check("safety 5 proxy", "the paper's proxy of safety 5: min R-N distance (Eq. 26) of the final orbit with p "
               "(exact only for a da = 0)", float(min_rn_distance(final)), con.min_rn_distance_m, ">=", "m", "proxy"),
        _check("safety 5", "passive safety: a de_F* with p (Eq. 20) >= min R-N distance", ade_star,
               con.min_rn_distance_m, ">=", "m"),
        along[1],
        _check("safety 6", "drift direction: |dv_T1| > deployer error e~ (Eq. 11)", abs(d.dv1_rtn_m_s[1]),
               d.e_tilde_m_s, ">=", "m/s"),
        _check("safety 7", "a di_F >= min R-N distance + e~/n", d.adi_f_m, d.bounds_m["adi"][0], ">=", "m"),
        along[2],
        _check("visibility 1 proxy", "the paper's proxy of visibility 1: camera detectability |a dlambda_F| <= max "
               "(the mean along-track separation alone)", adl, con.adlambda_max_m, "<=", "m", "proxy"),
        along[3],
        _check("visibility 2 proxy", "the paper's proxy of visibility 2: camera FOV in R, a de_F <= tan(FOV_R) min "
               "a dlambda (Eq. 12)", d.ade_f_m, d.bounds_m["ade"][1], "<=", "m", "proxy"),
        along[4],
        _check("visibility 3 proxy", "the paper's proxy of visibility 3: camera FOV in N, a di_F <= tan(FOV_N) min "
               "a dlambda (Eq. 12)", d.adi_f_m, d.bounds_m["adi"][1], "<=", "m", "proxy"),
        _check("Eq. (22)", "p within the drift-reduction range (upper bound)", p, d.p_range_m_s[1], "<=", "m/s"),
        eq22_lower_bound(d, mission, p),
    ]


def eq22_lower_bound(d: Design, mission: Mission, p_m_s):
    """The lower bound of Eq. (22): |p| at least the n-sigma value of Eq. (21), hard unless the
    mission states why it may be broken (``acceptance.eq22_lower_bound_waiver``: then WAIVED)."""
    lo, p = float(d.p_range_m_s[0]), float(p_m_s)
    return Check("Eq. (22)", f"|p| at least the {mission.errors.p_sigma_level:g}-sigma value of Eq. (21) (lower bound "
                 "of the drift-reduction range)", bool(p >= lo), p, lo, p - lo, "m/s",
                 waiver=mission.acceptance.eq22_lower_bound_waiver)
