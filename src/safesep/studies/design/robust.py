"""Robustness of a design to its dispersions (issue 24): the mission with one dispersion sigma
(f1, f2, attitude, dB; :data:`SIGMA_FIELDS`) scaled by each of :data:`SIGMA_FACTORS`, one at a
time. The standard normals stay those of the sample indices (:mod:`safesep.engine.rng`), so a scaled
mission's samples are the mission's own releases with larger errors.

>>> from safesep.mission.files import default_mission
>>> [(src, k, m.errors.sigma_f1) for src, k, m in scaled_missions(default_mission())][:2]
[('f1', 1.5, 0.15000000000000002), ('f1', 2.0, 0.2)]
"""

from __future__ import annotations

__all__ = ["SIGMA_FACTORS", "SIGMA_FIELDS", "scaled_missions"]

#: Dispersion factors of the robustness check.
SIGMA_FACTORS = (1.5, 2.0)
#: Dispersion -> the mission's [errors] field scaled.
SIGMA_FIELDS = {"f1": "sigma_f1", "f2": "sigma_f2", "attitude": "attitude_sigma_arcsec",
                "delta_b": "delta_b_sigma_fraction"}


def scaled_missions(mission):
    """[(source, factor, mission with that source's sigma times factor)] for every source of
    :data:`SIGMA_FIELDS` and factor of :data:`SIGMA_FACTORS`."""
    return [(src, k, mission.replace(errors={fld: float(getattr(mission.errors, fld)) * k}))
            for src, fld in SIGMA_FIELDS.items() for k in SIGMA_FACTORS]
