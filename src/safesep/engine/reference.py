"""The numpy reference engine: a line-by-line vectorised transcription of the compiled
kernel (:mod:`safesep.engine.kernel`), calling the same formula functions on arrays. The tests
compare the two sample by sample.

Per sample (SPEC, "Monte Carlo"): executed impulses by Eq. (23), the second with its
tangential part reduced by |p| (Eq. 19); the propagation between the epochs
(:mod:`safesep.dynamics.transitions`: by default Eqs. 2-3 and differential drag Eqs. 24-25);
Eq. (26) at E2; the nearest T-N crossing before the second maneuver
(:func:`safesep.physics.crossing.crossing_numpy`).

>>> from safesep.engine.model import Model
>>> from safesep.engine.rng import draw_dispersions
>>> m = Model.from_mission()
>>> rows = simulate_rows(m, draw_dispersions(m, 1, 0, 5), 0.055)
>>> rows.shape
(17, 5)
"""

import numpy as np

from ..physics.crossing import crossing_numpy
from ..physics.execution import executed_impulse
from .outcomes import ENGINE_FIELDS
from ..physics.safety import min_rn_terms
from ..dynamics.transitions import apply_epoch_maps

__all__ = ["simulate_rows", "rows_dict"]


def simulate_rows(model, disp, p_m_s):
    """Rows ``(len(ENGINE_FIELDS), n)`` of the samples with dispersions ``disp``
    (:class:`safesep.engine.rng.Dispersions`) at drift reduction ``p_m_s`` [m/s]."""
    inv_n = 1.0 / model.n_rad_s
    v1 = np.stack(executed_impulse(disp.f1, *disp.eps1_rad, *model.dv1_rtn_m_s))
    v2 = np.stack(executed_impulse(disp.f2, *disp.eps2_rad, *model.commanded_dv2_m_s(abs(float(p_m_s)))))
    prop = model.transitions()
    x2, x24 = apply_epoch_maps(prop, v1, v2, disp.delta_b_m2_kg)
    num, den2 = min_rn_terms(*x2[2:])
    ok = den2 > 0.0
    min_rn = np.where(ok, num / np.sqrt(np.where(ok, den2, 1.0)), np.nan)
    c = model.drag_m_per_delta_b * disp.delta_b_m2_kg
    tn = crossing_numpy(inv_n * v1[0], 2.0 * inv_n * v1[1], c, inv_n * v1[2], model.u2_rad - model.u1_rad)
    zero = np.zeros_like(disp.f2)
    dv_dp = np.stack(executed_impulse(disp.f2, *disp.eps2_rad, zero, zero + model.dv2_slope_t(), zero))
    s2 = np.tensordot(prop.impulse_e2, dv_dp, 1)
    rows = {"f1": disp.f1, "f2": disp.f2, "delta_b": disp.delta_b_m2_kg,
            "ada_e2": x2[0], "adlambda_e2": x2[1], "adex_e2": x2[2], "adey_e2": x2[3], "adix_e2": x2[4],
            "adiy_e2": x2[5], "ade_e2": np.sqrt(x2[2] * x2[2] + x2[3] * x2[3]),
            "adi_e2": np.sqrt(x2[4] * x2[4] + x2[5] * x2[5]),
            "ada_e24": x24[0], "adlambda_e24": x24[1], "min_rn_e2": min_rn, "tn_crossing": tn,
            "slope_ada_e2": model.want * s2[0], "slope_adlambda_e24": model.want * (prop.e2_to_e24[1] @ s2)}
    return np.stack([np.broadcast_to(rows[f], disp.f1.shape) for f in ENGINE_FIELDS])


def rows_dict(rows):
    """field -> row of an engine's output ``(len(ENGINE_FIELDS), n)``."""
    return dict(zip(ENGINE_FIELDS, rows))
