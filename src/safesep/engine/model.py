"""The Monte Carlo model of one mission: everything an engine needs per sample, small and
picklable, with units in every name (SPEC, "Monte Carlo").

>>> m = Model.from_mission()
>>> round(m.n_rad_s, 9), m.active_sources()
(0.001103173, ['f1', 'f2', 'attitude1', 'attitude2', 'delta_b'])
"""

from __future__ import annotations

from dataclasses import dataclass, asdict, field
from typing import TYPE_CHECKING

import numpy as np

from ..constants import ARCSEC_RAD
from ..physics.drag import drag_scale_m
from ..physics.execution import reduced_tangential_m_s, reduction_direction
from .outcomes import ADA_NEAR_ZERO_M, KernelParams, Thresholds
from .rng import SOURCES
from ..dynamics.fastdynamics import KEPLERIAN, FastDynamics, fast_dynamics
from ..dynamics.transitions import EpochMaps, keplerian_epoch_maps

if TYPE_CHECKING:  # the mission (pydantic) only in from_mission: a worker that unpickles a Model imports neither
    from ..dynamics.releasearc import ReleaseArc
    from ..mission.design import Design
    from ..mission.schema import Mission

__all__ = ["Model"]


@dataclass(frozen=True)
class Model:
    """Everything a worker needs to simulate samples."""

    n_rad_s: float
    u1_rad: float
    u2_rad: float
    ue_rad: float  # E24: e24_hours after the second maneuver
    dv1_rtn_m_s: tuple  # commanded release (deployer) impulse
    dv2_rtn_m_s: tuple  # second impulse, relative-equivalent, before the reduction by |p|
    want: float  # +1 leading, -1 following
    sigma_f1: float
    sigma_f2: float
    sigma_att_rad: float
    delta_b_nom_m2_kg: float
    delta_b_sigma: float  # fraction of the nominal dB
    drag_m_per_delta_b: float  # rho v^2 / n^2 [m per m^2/kg]: drag scale c = this * dB (Eq. 25)
    adlambda_min_m: float
    evaporation_m: float
    ade_max_m: float
    adi_max_m: float
    min_rn_m: float
    ada_band_m: float
    epoch_maps: EpochMaps | None = None  # None: the paper's (transitions.keplerian_epoch_maps)
    rng: str = "counter"  # random streams (safesep.engine.rng.RNG_STREAMS)
    fast: FastDynamics = KEPLERIAN  # the relative dynamics (safesep.dynamics.fastdynamics), made once from the mission
    # with the J2 term: its safesep.dynamics.releasearc.ReleaseArc (None: the paper's closed forms); its
    # matrices are in ``epoch_maps`` (compared, printed and fingerprinted there)
    arc: ReleaseArc | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_mission(cls, mission: Mission | None = None, design: Design | None = None,
                     fast: FastDynamics | None = None):
        """The model of ``mission`` (default BIROS/AVANTI) with its ``design`` and fast dynamics
        ``fast`` (default: the mission's, :func:`safesep.dynamics.fastdynamics.fast_dynamics`)."""
        from ..mission.design import design_separation
        from ..mission.files import default_mission

        mission = default_mission() if mission is None else mission
        d = design_separation(mission) if design is None else design
        fast = fast_dynamics(mission) if fast is None else fast
        err = mission.errors
        ue_rad, epoch_maps, arc = d.u2_rad + d.n_rad_s * mission.montecarlo.e24_hours * 3600.0, None, None
        if fast.j2:  # J2 STM, Koenig et al. 2017 (safesep.dynamics.stm)
            from ..dynamics.releasearc import mission_arc
            arc = mission_arc(mission, d, fast)
            ue_rad, epoch_maps = arc.ue_rad, arc.epoch_maps()
        return cls(
            n_rad_s=d.n_rad_s, u1_rad=d.u1_rad, u2_rad=d.u2_rad, ue_rad=ue_rad, epoch_maps=epoch_maps,
            fast=fast, arc=arc,
            dv1_rtn_m_s=tuple(d.dv1_rtn_m_s), dv2_rtn_m_s=tuple(d.dv2_relative_rtn_m_s),
            want=1.0 if d.configuration == "leading" else -1.0,
            sigma_f1=err.sigma_f1, sigma_f2=err.sigma_f2, sigma_att_rad=err.attitude_sigma_arcsec * ARCSEC_RAD,
            delta_b_nom_m2_kg=d.delta_b_m2_kg, delta_b_sigma=err.delta_b_sigma_fraction,
            drag_m_per_delta_b=float(drag_scale_m(1.0, fast.density_kg_m3, d.v_m_s, d.n_rad_s)) if fast.drag else 0.0,
            adlambda_min_m=mission.constraints.adlambda_min_m, evaporation_m=mission.constraints.evaporation_m,
            ade_max_m=d.bounds_m["ade"][1], adi_max_m=d.bounds_m["adi"][1],
            min_rn_m=mission.constraints.min_rn_distance_m, ada_band_m=ADA_NEAR_ZERO_M, rng=mission.montecarlo.rng)

    def transitions(self) -> EpochMaps:
        """The epoch maps: the propagation between the epochs (the paper's unless one was given)."""
        if self.epoch_maps is not None:
            return self.epoch_maps
        return keplerian_epoch_maps(self.n_rad_s, self.u1_rad, self.u2_rad, self.ue_rad, self.drag_m_per_delta_b)

    def epochs_s(self):
        """Burn 2 (E2) and E24 of this model [s from the release]: (u2 - u1) / n and (ue - u1) / n
        for the paper's, the release arc's ``t2_s``, ``te_s`` (burn 2 at the mean u2) with J2."""
        if self.arc is not None:
            return self.arc.t2_s, self.arc.te_s
        return (self.u2_rad - self.u1_rad) / self.n_rad_s, (self.ue_rad - self.u1_rad) / self.n_rad_s

    def thresholds(self) -> Thresholds:
        return Thresholds(self.want, self.adlambda_min_m, self.evaporation_m, self.ade_max_m, self.adi_max_m,
                          self.min_rn_m)

    def commanded_dv2_m_s(self, p_m_s):
        """The commanded second impulse [m/s] with its tangential part reduced by |p| (Eq. 19)."""
        r, t, n = self.dv2_rtn_m_s
        return (r, float(reduced_tangential_m_s(t, p_m_s)), n)

    def dv2_slope_t(self):
        """d/d|p| of the commanded tangential second impulse (Eq. 19): -sign(dv_T2)."""
        return -float(reduction_direction(self.dv2_rtn_m_s[1]))

    def kernel_params(self, p_m_s) -> KernelParams:
        """The compiled kernel's parameters at drift reduction ``p_m_s`` [m/s]."""
        prop = self.transitions()
        cmd = self.commanded_dv2_m_s(p_m_s)
        return KernelParams(
            n_rad_s=self.n_rad_s, span_rad=self.u2_rad - self.u1_rad,
            dv1_r_m_s=self.dv1_rtn_m_s[0], dv1_t_m_s=self.dv1_rtn_m_s[1], dv1_n_m_s=self.dv1_rtn_m_s[2],
            dv2_r_m_s=cmd[0], dv2_t_m_s=cmd[1], dv2_n_m_s=cmd[2], dv2_t_per_p=self.dv2_slope_t(),
            want=self.want, drag_m_per_delta_b=self.drag_m_per_delta_b,
            **{k: np.ascontiguousarray(v, dtype=float) for k, v in prop._asdict().items()})

    def active_sources(self):
        """Sources drawn for this model (a source with zero spread is not drawn)."""
        on = {"f1": self.sigma_f1 > 0, "f2": self.sigma_f2 > 0, "attitude1": self.sigma_att_rad > 0,
              "attitude2": self.sigma_att_rad > 0,
              "delta_b": self.delta_b_sigma > 0 and self.drag_m_per_delta_b != 0.0}
        return [s for s in SOURCES if on[s]]

    def to_dict(self):
        """Plain-JSON dict (fingerprints)."""
        # "propagation": the epoch maps' key in the fingerprint, kept (same place, same name) so that
        # the checkpoints of earlier runs still resume
        d = {("propagation" if k == "epoch_maps" else k): v for k, v in asdict(self).items()}
        d.pop("arc")  # its matrices are the epoch maps'
        d["propagation"] = self.transitions().to_list()
        return d

