"""Recontact at the release (issue 23): the closest approach from t = 0 of the deployed
satellite, which leaves the deployer's exit point ``deployer.offset_rtn_m`` (carrier RTN axes
at the release, from the carrier's centre of mass) with the executed push, over the first
revolution at fine resolution, for the undispersed and the dispersed releases (Eq. 23 on the
Monte Carlo's draws, :func:`safesep.engine.rng.draw_dispersions`).

Both bodies are propagated numerically (:func:`safesep.dynamics.freeflight.propagate_states`: J2, drag);
the distance is sampled every :data:`STEP_S` and its minimum from half a revolution on (the
return one revolution after the release) and the time of it found by the one definition of a
minimum along a trajectory (:func:`safesep.physics.pathevents.trajectory_minimum`).
In the first seconds the motion is a straight line from the exit point: a push that points
into the carrier (``offset . dv1 < 0``) passes its centre at ``|offset x dv1| / |dv1|``. A
recontact is either distance below the combined hard-body radius (:func:`safesep.studies.risk.rare.hard_body_radii_m`).
"""

from __future__ import annotations

import numpy as np

from ...physics.execution import executed_impulse
from ...dynamics.freeflight import propagate_states
from ...mission.schema import Mission
from ...truth.nonlinear import NonlinearModel
from ...physics.pathevents import trajectory_minimum
from ...dynamics.propagation import rtn_to_inertial
from ..risk.rare import hard_body_radii_m
from ...engine.rng import draw_dispersions

__all__ = ["release_recontact", "STEP_S"]

#: Output step over the first revolution [s] (the bodies part at about a metre a second).
STEP_S = 2.0


def release_recontact(mission: Mission, nm: NonlinearModel, samples=0, seed=None):
    """Closest approach from the release: a dict with the undispersed release's ``nominal`` and,
    over ``samples`` dispersed ones, the ``worst``, each with ``near_field_min_m`` (the pass by
    the carrier's centre in the first seconds, straight-line motion from the exit point),
    ``push_into_carrier``, ``min_distance_m`` and ``t_s`` (the return, from half a revolution to
    1.25 revolutions, numerical) and ``recontact`` (either below the combined hard-body radius)."""
    seed = mission.montecarlo.seed if seed is None else int(seed)
    lin = nm.linear
    zero = np.zeros(1)
    dv1 = [np.array(executed_impulse(1.0, zero, zero, zero, *lin.dv1_rtn_m_s)).reshape(3, 1)]
    if samples:
        d = draw_dispersions(lin, seed, 0, samples)
        dv1.append(np.stack(executed_impulse(d.f1, *d.eps1_rad, *lin.dv1_rtn_m_s)))
    dv1 = np.concatenate(dv1, axis=1)
    n = dv1.shape[1]
    r0 = np.repeat(np.asarray(nm.r0_m)[:, None], n, 1)
    v0 = np.repeat(np.asarray(nm.v0_m_s)[:, None], n, 1)
    offset = np.asarray(mission.deployer.offset_rtn_m, dtype=float)
    r_d = r0 + rtn_to_inertial(np.repeat(offset[:, None], n, 1), r0, v0)
    v_d = v0 + rtn_to_inertial(dv1, r0, v0)
    t = np.arange(0.0, 1.25 * nm.period_s + STEP_S, STEP_S)
    b_d = nm.b_carrier_m2_kg + lin.delta_b_nom_m2_kg if nm.drag else nm.b_carrier_m2_kg
    r_c, v_c, rd, vd, _ = propagate_states(r0, v0, r_d, v_d, t, nm.force_model(b_d))
    radius = hard_body_radii_m(mission)[2]
    d_far, t_far = trajectory_minimum(t, rd - r_c, vd - v_c, 0.5 * nm.period_s, t[-1], "3d")
    rows = []
    for j in range(n):
        # Near field (seconds): a straight line from the exit point; it closes on the carrier's
        # centre only if the push points into the body (offset . dv1 < 0).
        closing = float(offset @ dv1[:, j])
        u = dv1[:, j] / np.linalg.norm(dv1[:, j])
        near = float(np.linalg.norm(offset - (offset @ u) * u)) if closing < 0.0 else float(np.linalg.norm(offset))
        rows.append({"near_field_min_m": near, "push_into_carrier": closing < 0.0,
                     "min_distance_m": float(d_far[j]), "t_s": float(t_far[j]),
                     "recontact": bool((closing < 0.0 and near < radius) or not d_far[j] >= radius)})
    worst = min(rows[1:], key=lambda r: min(r["min_distance_m"], r["near_field_min_m"] if r["push_into_carrier"]
                                            else float("inf")), default=None)
    return {"offset_rtn_m": [float(x) for x in offset], "hard_body_radius_m": radius, "step_s": STEP_S,
            "window_s": float(t[-1]), "nominal": rows[0], "worst": worst, "samples": int(samples),
            "recontacts": int(sum(r["recontact"] for r in rows[1:])),
            "offset_dot_dv1_m2_s": float(offset @ dv1[:, 0])}
