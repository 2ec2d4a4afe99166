"""The collision probability of the nominal plan's predicted close approaches (issue 32): the
conjunction-grade Pc that a safety board and an operations team ask for, beside the release
Monte Carlo's own.

The nominal (undispersed) release is propagated on the truth model (both bodies, J2 and drag:
:class:`safesep.truth.nonlinear.NonlinearModel`) from the release to E24, the safety window of
the verdict. Its predicted close approaches are the local minima of the 3-D distance between
the bodies from half a revolution after the release on (before it the bodies are leaving each
other; at the release they touch), found as the sign changes of d(|r|^2)/dt at the nodes, each
refined by the one trajectory minimum (:func:`safesep.physics.pathevents.trajectory_minimum`,
both edges of its interval candidates), with the states at the refined TCA from a second
propagation to it. Each approach's window runs from the midpoint with the previous approach
(or half a revolution after the release) to the midpoint with the next (or E24), so that every
time of the horizon belongs to one approach.

At each TCA the bodies carry the mission's orbit-determination uncertainties
(:class:`safesep.mission.conjunction.ConjunctionSettings`, RTN of each body, rotated into the
inertial frame) and the combined hard-body radius of ``[hard_body]``; the Pc is assessed by
:func:`safesep.conjunction.assess.assess_conjunction` with the truth model's forces inside the
window, against NASA CARA's 1e-4 (:data:`safesep.constants.CARA_PC_THRESHOLD`). With
``[conjunction] method = "auto"`` every approach gets the 2-D Pc and its validity test; where the
2-D method is not valid the 3-D Nc, and the Monte Carlo where that Nc is not below
:data:`MC_BELOW`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ... import status
from ...constants import CARA_PC_THRESHOLD
from ...conjunction.assess import assess_conjunction, with_methods
from ...conjunction.encounter import covariance_to_inertial
from ...conjunction.nc3d import nc3d
from ...conjunction.sdmc import pc_monte_carlo
from ...dynamics.propagation import propagate_release
from ...mission.schema import Mission
from ...physics.pathevents import trajectory_minimum
from ...truth.nonlinear import NonlinearModel, executed_impulses

__all__ = ["CloseApproach", "ConjunctionStudy", "close_approaches", "conjunction_study", "nominal_states", "MC_BELOW"]

#: With ``[conjunction] method = "auto"``, an approach whose 2-D method is not valid gets the 3-D
#: Nc, and the Monte Carlo too unless the Nc is below this [-] (eight orders under CARA's 1e-4:
#: no sampling would resolve it, nor would it change a decision).
MC_BELOW = 1e-12


@dataclass(frozen=True)
class CloseApproach:
    """One predicted close approach of the nominal plan: its time ``t_s`` [s from the release],
    miss distance [m], both bodies' inertial states at TCA ``(3,)`` and its window (t0, t1) [s from TCA]."""

    index: int
    t_s: float
    miss_m: float
    r_carrier_m: np.ndarray
    v_carrier_m_s: np.ndarray
    r_deployed_m: np.ndarray
    v_deployed_m_s: np.ndarray
    window_s: tuple


def nominal_states(nm: NonlinearModel, t_s, seed=0):
    """Both bodies' states ``(3, T)`` of the undispersed release at the times ``t_s`` [s from the
    release] on the model ``nm``, and the deployed satellite's ballistic coefficient [m^2/kg]."""
    lin = replace(nm.linear, sigma_f1=0.0, sigma_f2=0.0, sigma_att_rad=0.0, delta_b_sigma=0.0)
    dv1, dv2, _, _, db = executed_impulses(lin, seed, 0, 1, nm.p_m_s)
    b_dep = float(db[0]) + nm.b_carrier_m2_kg if nm.drag else nm.b_carrier_m2_kg
    res = propagate_release(np.asarray(nm.r0_m)[:, None], np.asarray(nm.v0_m_s)[:, None], dv1, np.full(1, nm.t2_s),
                            -dv2, np.asarray(t_s, dtype=float), nm.force_model(nm.b_carrier_m2_kg),
                            b_deployed_m2_kg=np.full(1, b_dep))
    if int(np.asarray(res.status).reshape(-1)[0]) != status.OK:
        raise ValueError(f"the nominal release failed on the truth model: {status.describe(res.status.reshape(-1)[0])}")
    return tuple(np.asarray(x)[:, 0] for x in res[:4]), b_dep


def close_approaches(nm: NonlinearModel):
    """The :class:`CloseApproach` es of the nominal release on ``nm`` from half a revolution to
    E24 (module docstring), and the deployed satellite's ballistic coefficient."""
    t = nm.output_times_s()
    (rc, vc, rd, vd), b_dep = nominal_states(nm, t)
    p, v = rd - rc, vd - vc
    g = np.sum(p * v, axis=0)
    start = 0.5 * nm.period_s
    idx = np.flatnonzero((g[:-1] < 0.0) & (g[1:] >= 0.0) & (t[1:] > start))
    times = []
    for j in idx:
        lo = max(t[j], start)
        _, tm = trajectory_minimum(t, p[:, None], v[:, None], lo, t[j + 1], "3d")
        times.append(float(tm[0]))
    if not times:
        return [], b_dep
    (rc, vc, rd, vd), _ = nominal_states(nm, np.unique(np.concatenate([[0.0], times])))
    rc, vc, rd, vd = (x[:, -len(times):] for x in (rc, vc, rd, vd))
    edges = np.concatenate([[start], 0.5 * (np.array(times[1:]) + np.array(times[:-1])), [nm.te24_s]])
    out = []
    for k, tk in enumerate(times):
        out.append(CloseApproach(k + 1, tk, float(np.linalg.norm(rd[:, k] - rc[:, k])), rc[:, k], vc[:, k],
                                 rd[:, k], vd[:, k], (float(edges[k] - tk), float(edges[k + 1] - tk))))
    return out, b_dep


@dataclass
class ConjunctionStudy:
    """The close approaches of the nominal plan and each one's assessment."""

    mission: Mission
    approaches: list
    assessments: list
    covariances: list = field(default_factory=list)       # (carrier, deployed) inertial 6x6 at each TCA
    release_tai_s: float = math.nan
    samples: int = 0
    seed: int = 0
    forces: object = None                                   # the truth model's, inside the windows

    def worst(self):
        """Index of the approach with the largest recommended Pc (None if there is none)."""
        pcs = [a.recommended_pc for a in self.assessments]
        return None if not pcs else int(np.nanargmax(np.where(np.isfinite(pcs), pcs, -1.0)))

    def to_dict(self):
        c = self.mission.conjunction
        rows = []
        for ap, a in zip(self.approaches, self.assessments):
            d = a.to_dict()
            rows.append({"index": ap.index, "t_from_release_s": ap.t_s, "tca_tai_s": self.release_tai_s + ap.t_s,
                         "miss_distance_m": ap.miss_m, **{k: d[k] for k in (
                             "relative_speed_m_s", "mahalanobis_distance", "window_s", "pc_2d", "pc_2d_valid",
                             "pc_2d_invalid_because", "pc_mc", "pc_3d", "max_pc_over_covariance_scale",
                             "valid_methods", "recommended_method", "recommended_pc", "recommendation", "dynamics")},
                         "above_threshold": bool(a.recommended_pc > CARA_PC_THRESHOLD)})
        worst = self.worst()
        return {"approaches": rows, "threshold": CARA_PC_THRESHOLD,
                "threshold_source": "NASA CARA (NASA Spacecraft Conjunction Assessment and Collision Avoidance Best "
                                    "Practices Handbook, 2020): the Pc above which a risk-mitigation maneuver is planned",
                "hbr_m": self.mission.hard_body.radii_m()[2], "method": c.method, "samples": self.samples,
                "seed": self.seed, "covariance_sources": {"carrier": c.carrier_source, "deployed": c.deployed_source},
                "carrier_sigma_rtn": {"m": list(c.carrier_sigma_rtn_m), "m_s": list(c.carrier_sigma_rtn_m_s)},
                "deployed_sigma_rtn": {"m": list(c.deployed_sigma_rtn_m), "m_s": list(c.deployed_sigma_rtn_m_s)},
                "worst": None if worst is None else rows[worst]["index"],
                "any_above_threshold": any(r["above_threshold"] for r in rows)}


def conjunction_study(mission: Mission, design=None, nm: NonlinearModel | None = None, seed=None,
                      samples=None) -> ConjunctionStudy:
    """The :class:`ConjunctionStudy` of ``mission`` (the design and the truth model ``nm`` if
    already made; ``samples`` of the Monte Carlo per approach, default ``[conjunction] mc_samples``)."""
    from ...dynamics.atmosphere import release_tai_s

    nm = NonlinearModel.from_mission(mission, "j2+drag", design=design) if nm is None else nm
    seed = mission.montecarlo.seed if seed is None else int(seed)
    c = mission.conjunction
    n = c.mc_samples if samples is None else int(samples)
    approaches, b_dep = close_approaches(nm)
    forces = nm.force_model(b_dep)
    hbr = mission.hard_body.radii_m()[2]
    out, covs = [], []
    for ap in approaches:
        cc = covariance_to_inertial(c.covariance_rtn("carrier"), ap.r_carrier_m, ap.v_carrier_m_s)
        cd = covariance_to_inertial(c.covariance_rtn("deployed"), ap.r_deployed_m, ap.v_deployed_m_s)
        covs.append((cc, cd))
        args = (ap.r_carrier_m, ap.v_carrier_m_s, cc, ap.r_deployed_m, ap.v_deployed_m_s, cd, hbr, ap.window_s)
        if c.method == "auto":   # the 2-D Pc; where it is not valid the 3-D Nc, and the Monte Carlo where that is not negligible
            a = assess_conjunction(*args, method="2d", forces=forces)
            if not a.validity.valid:
                n3 = nc3d(*args, forces)
                mc = None if n3.status == status.OK and n3.pc < MC_BELOW else pc_monte_carlo(
                    *args, samples=n, seed=seed + ap.index, forces=forces)
                a = with_methods(a, mc, n3)
        else:
            a = assess_conjunction(*args, method=c.method, samples=n, seed=seed + ap.index, forces=forces)
        out.append(a)
    return ConjunctionStudy(mission, approaches, out, covs, release_tai_s(mission, nm.forces), n, seed, forces)
