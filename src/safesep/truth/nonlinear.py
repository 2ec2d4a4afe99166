"""The truth model of a mission: the linear engine's releases, to be propagated numerically (J2, drag).

Sample i here is the same physical release as sample i of :func:`safesep.engine.montecarlo.run_montecarlo`
for the same seed: f1, f2, the attitude errors of both maneuvers and dB come from the same
per-source Philox streams by sample index (:func:`safesep.engine.rng.draw_dispersions`), the executed
impulses from the same Eq. (23) function (:func:`safesep.physics.execution.executed_impulse`), the
commanded second tangential component is reduced by |p| (Eq. 19,
:meth:`safesep.engine.model.Model.commanded_dv2_m_s`). The carrier commands the negative of the
relative-equivalent second impulse.

:class:`NonlinearModel` is made once per mission (a run's study holds it,
:attr:`safesep.studies.study.Study.truth_model`): the osculating carrier state whose mean elements are
the mission's (carrier altitude, inclination, eccentricity, RAAN and u1 are mean elements;
:func:`safesep.dynamics.propagation.carrier_initial_state`), the mission's forces
(:func:`safesep.dynamics.propagation.force_model`: [dynamics] and [drag]; with NRLMSIS the density
field fitted along the orbit), and burn 2 when the carrier's mean argument of latitude reaches
u2 = u1 + k pi (E2 just after it, E24 ``e24_hours`` later in time). Each body has its own
ballistic coefficient: B_deployed = dB + B_carrier per sample. :class:`TruthSettings` says how
the one truth engine (:mod:`safesep.truth.engine`) samples and integrates the trajectories.
"""


from __future__ import annotations

from dataclasses import dataclass, replace
import math

import numpy as np

from ..constants import MU_EARTH_M3_S2
from ..mission.design import Design, design_separation
from ..errors import InputError
from ..dynamics.forces import FORCE_PRESETS, ForceModel, check_lifetime, preset_force_model
from ..dynamics.integrators import DEFAULT_TOL
from ..physics.kepler import cartesian_to_keplerian
from ..mission.schema import Mission
from ..physics.execution import executed_impulse
from ..engine.model import Model
from ..engine.rng import draw_dispersions
from ..dynamics.transitions import apply_epoch_maps  # noqa: F401 (linear_epochs' doctest compares against it)
from ..physics.pathevents import event_nodes
from ..physics.roe import roe_from_keplerian
from ..engine.executors import check_scheduler

__all__ = [
    "FORCES", "ROE_NAMES", "NonlinearModel", "TruthSettings", "SAFETY_CASE", "REFERENCE", "executed_impulses",
    "mean_aroe_m", "linear_epochs", "check_run_options",
]

#: ``--forces`` choices (:data:`safesep.dynamics.forces.FORCE_PRESETS`).
FORCES = FORCE_PRESETS

#: Names of the ROE components, SPEC order (dimensional, metres).
ROE_NAMES = ("ada", "adlambda", "adex", "adey", "adix", "adiy")


@dataclass(frozen=True)
class TruthSettings:
    """How the truth engine samples and integrates a trajectory: ``nodes_per_rev`` output nodes
    per carrier revolution (between them the events interpolate by cubic Hermite polynomials,
    :mod:`safesep.physics.pathevents`), the Taylor integrator's tolerance ``tol`` and its
    ``lanes`` per batch (each lane steps on its own: a sample's bits depend on neither the lanes
    nor the chunking, tested; ``key`` is what they depend on). The one place to change how the
    truth model is integrated.

    >>> SAFETY_CASE.key, REFERENCE.key
    ((32, 1e-08, 3), (64, 1e-13, 0))
    """

    nodes_per_rev: int
    tol: float
    lanes: int = 8
    #: Degree of the expansion that carries the releases (:mod:`safesep.truth.expansion`; 0: every
    #: release propagated in full).
    expansion: int = 0

    @property
    def key(self):
        """What a sample's numbers depend on: (nodes per revolution, tolerance, expansion degree)."""
        return (int(self.nodes_per_rev), float(self.tol), int(self.expansion))


#: The safety case's truth model (``safesep run``: every release of the verdict, and the first
#: ones the report's Fidelity section reads from the same propagation), chosen by measurement
#: (issue 31: ``benchmarks/bench_nonlinear.py --truth-samples 20000`` runs every candidate, the
#: present engine among them, in the same run) under the accuracy contract: every physical field
#: within 1 cm and 1 s of :data:`REFERENCE` on samples 0..31 and the tails of 20 000 releases
#: (``tests/test_truth_contract.py``). 32 nodes and tol 1e-8 keep it with margin (largest
#: differences 2.1 mm, the R-N minimum after burn 2, and 0.32 s, its time); tol 1e-7 moves a
#: dlambda at E24 by 5.2 cm and 24 nodes the 3-D minimum by 1.2 cm: outside. 32 lanes per batch
#: (heyoka's SIMD batch; the bits do not depend on it): a quarter of the batches of 8, 1.14x
#: faster in the same run (4, 16 and 64 lanes slower). Earlier measurements (256 releases against tol 1e-13): relative position within 2 mm
#: at 33 h, the R-N and 3-D minima within 0.1 mm, camera fractions within 3e-7; against 256 nodes
#: per revolution: R-N minimum within 0.4 mm, 3-D minimum within 6 mm, their times within 0.05 s,
#: camera fractions within 1e-6. On the 200 releases of the Fidelity section the fidelity budget
#: moves by at most 1.7 mm from :data:`REFERENCE` (mean a dlambda at E24; every other ROE component
#: 0.07 mm; the same events).
SAFETY_CASE = TruthSettings(nodes_per_rev=32, tol=1e-8, lanes=32, expansion=3)

#: ``safesep validate`` and the optimizer's confirmation: the propagator's default tolerance
#: (:data:`safesep.dynamics.integrators.DEFAULT_TOL`, 1e-13) and 64 nodes per revolution.
REFERENCE = TruthSettings(nodes_per_rev=64, tol=DEFAULT_TOL, lanes=4)


@dataclass(frozen=True)
class NonlinearModel:
    """Everything a worker needs to propagate releases (small and picklable)."""

    linear: Model
    p_m_s: float
    preset: str  # the force preset's name (:data:`FORCES`)
    forces: ForceModel  # both bodies' forces, the deployed satellite's B that of the nominal release
    r0_m: tuple
    v0_m_s: tuple
    t2_s: float
    te24_s: float
    period_s: float
    mu_m3_s2: float = MU_EARTH_M3_S2

    @property
    def zonal_degree(self) -> int:
        return self.forces.zonal_degree

    @property
    def drag(self) -> bool:
        return self.forces.drag

    @property
    def b_carrier_m2_kg(self) -> float:
        return self.forces.b_carrier_m2_kg

    @classmethod
    def from_mission(cls, mission: Mission, forces="j2+drag", p_m_s=None, design: Design | None = None):
        """The model of ``mission`` under the force preset ``forces`` (:data:`FORCES`)."""
        fm = preset_force_model(mission, forces)
        if not fm.drag:  # the linear model without drag too: the budget compares like with like
            mission = mission.replace(drag={"enabled": False})
        elif fm.exponential:  # the linear model's constant density: the carrier's
            rho_c = fm.rho_ref_kg_m3 * math.exp(-(mission.carrier.altitude_m - fm.h_ref_m) / fm.scale_height_m)
            mission = mission.replace(drag={"density_kg_m3": min(rho_c, 1e-6)})
        d = design_separation(mission) if design is None else design
        lin = Model.from_mission(mission, d)
        p = mission.montecarlo.p_m_s if p_m_s is None else float(p_m_s)
        if not (math.isfinite(p) and 0.0 <= p <= 10.0):
            raise InputError("--p", p, "m/s", "in [0, 10]")
        b_c = fm.b_carrier_m2_kg
        period = 2.0 * math.pi / d.n_rad_s
        if fm.drag:  # before any propagation: refuse a carrier that re-enters before E24
            horizon = (d.u2_rad - d.u1_rad) / d.n_rad_s + mission.montecarlo.e24_hours * 3600.0
            b_3sigma = b_c + lin.delta_b_nom_m2_kg * (1.0 + 3.0 * lin.delta_b_sigma)
            check_lifetime(mission, horizon, fm, bodies={"carrier": b_c, "deployed satellite at 3 sigma of dB": b_3sigma},
                           margin=1.5, until="E24")
        from ..dynamics.propagation import carrier_initial_state
        r0, v0 = carrier_initial_state(mission, fm)
        if fm.drag and mission.drag.model == "nrlmsis":  # the NRLMSIS field along the trajectory (issue 26)
            from ..dynamics.atmosphere import with_msis_field  # here: skyfield and pymsis only for NRLMSIS
            span = (d.u2_rad - d.u1_rad) / d.n_rad_s + mission.montecarlo.e24_hours * 3600.0 + period
            fm = with_msis_field(mission, fm, r0, span)
        nm = cls(linear=lin, p_m_s=p, preset=forces, forces=fm, r0_m=tuple(map(float, r0)),
                 v0_m_s=tuple(map(float, v0)), t2_s=math.nan, te24_s=math.nan, period_s=period)
        t2 = nm.burn2_time_s()
        return replace(nm, t2_s=t2, te24_s=t2 + mission.montecarlo.e24_hours * 3600.0)

    def burn2_time_s(self):
        """Time [s] from the release when the carrier's mean u has advanced by k pi (SPEC: burn 2
        at u2). The carrier flies alone until then: the same time for every sample. Point
        mass: k pi / n exactly (u = argp + M advances at n)."""
        du = self.linear.u2_rad - self.linear.u1_rad
        if self.zonal_degree == 0:
            return du / self.linear.n_rad_s
        from ..dynamics.propagation import find_time_of_argument_of_latitude
        t2, st = find_time_of_argument_of_latitude(np.asarray(self.r0_m), np.asarray(self.v0_m_s), du,
                                                   self.force_model(self.b_carrier_m2_kg), kind="mean")
        t2 = float(np.asarray(t2).reshape(-1)[0])
        if not math.isfinite(t2):
            raise InputError("carrier", "burn 2", "-", "an orbit on which the carrier's mean argument of latitude "
                             "reaches u2 (the search failed)")
        return t2

    def force_model(self, b_deployed_m2_kg):
        """The propagator's :class:`safesep.dynamics.forces.ForceModel` for these deployed B [m^2/kg]."""
        return replace(self.forces, b_deployed_m2_kg=b_deployed_m2_kg)

    def output_times_s(self, settings: TruthSettings = SAFETY_CASE):
        """Output nodes [s from release] at ``settings``: a uniform grid (at most a revolution /
        ``settings.nodes_per_rev`` apart) from 0 to E24 with burn 2 and E24 as nodes, and a node
        1 ms before burn 2 (the state just before it, so that no interpolation interval holds
        the burn): :func:`safesep.physics.pathevents.event_nodes`."""
        return event_nodes(self.t2_s, self.te24_s, self.period_s, settings.nodes_per_rev)


def executed_impulses(model: Model, seed, start, stop, p_m_s, dispersions=None):
    """Executed impulses of samples start..stop-1 of the linear engine's releases.

    Returns ``(dv1, dv2, f1, f2, delta_b)``: the deployer impulse on the deployed satellite and
    the relative-equivalent second impulse, each ``(3, N)`` [m/s] in RTN (Eq. 23 applied to the
    commanded impulses; the commanded dv_T2 reduced by |p|, Eq. 19), factors ``(N,)`` and dB
    ``(N,)`` [m^2/kg]. The carrier's commanded burn is ``-dv2``. ``dispersions``: those samples'
    :class:`safesep.engine.rng.Dispersions`, drawn already (the same draws; none drawn again).
    """
    d = draw_dispersions(model, seed, start, stop) if dispersions is None else dispersions
    size = stop - start
    full = lambda x: np.array(np.broadcast_to(x, (size,)), dtype=float)  # noqa: E731
    dv1 = np.stack([full(x) for x in executed_impulse(d.f1, *d.eps1_rad, *model.dv1_rtn_m_s)])
    dv2 = np.stack([full(x) for x in executed_impulse(d.f2, *d.eps2_rad, *model.commanded_dv2_m_s(abs(float(p_m_s))))])
    return dv1, dv2, full(d.f1), full(d.f2), full(d.delta_b_m2_kg)


def mean_aroe_m(r_d, v_d, r_c, v_c, zonal_degree=2, mu_m3_s2=MU_EARTH_M3_S2):
    """Dimensional mean ROE [m] ``(6, ...)`` of the deployed satellite relative to the carrier
    from their osculating ECI states ``(3, ...)``: ``a_c * roe_from_keplerian(mean_d, mean_c)``
    (Eq. 1 on mean elements, first-order J2 theory of :mod:`safesep.dynamics.meanelements`; a_c the
    carrier's mean semi-major axis). Without zonal terms the elements are osculating Keplerian."""
    if zonal_degree == 0:
        kd = cartesian_to_keplerian(r_d, v_d, mu_m3_s2)
        kc = cartesian_to_keplerian(r_c, v_c, mu_m3_s2)
    else:
        from ..dynamics.meanelements import mean_elements_from_cartesian
        kd, kc = mean_elements_from_cartesian(r_d, v_d), mean_elements_from_cartesian(r_c, v_c)
    return kc[0] * roe_from_keplerian(kd, kc)


def linear_epochs(model: Model, dv1, dv2, delta_b):
    """The linear model's six dimensional ROE [m] ``(6, N)`` at E2 and at E24 of executed
    impulses ``(3, N)`` [m/s] and dB ``(N,)``: :func:`safesep.dynamics.transitions.apply_epoch_maps`'s
    affine map (the model's propagation, by default Eqs. 2-3 and 24-25) written as element-wise
    sums, so that a sample's numbers do not depend on how many samples share the call (a
    matrix product's rounding does).

    >>> m = Model.from_mission()
    >>> v = np.array([[-1.3], [-0.16], [0.44]])
    >>> x2, x24 = linear_epochs(m, v, -v, np.array([0.0151]))
    >>> y2, y24 = apply_epoch_maps(m.transitions(), v, -v, np.array([0.0151]))
    >>> bool(np.allclose(x2, y2, rtol=0, atol=1e-9) and np.allclose(x24, y24, rtol=0, atol=1e-9))
    True
    """
    prop = model.transitions()

    def affine(mat, vec):
        return [sum(mat[i, j] * vec[j] for j in range(mat.shape[1])) for i in range(mat.shape[0])]

    x2k = [a + b for a, b in zip(affine(prop.release_to_e2, dv1), affine(prop.impulse_e2, dv2))]
    db = np.asarray(delta_b, dtype=float)
    x2 = np.stack([x + prop.drag_e2[i] * db for i, x in enumerate(x2k)])
    x24 = np.stack([x + prop.drag_e24[i] * db for i, x in enumerate(affine(prop.e2_to_e24, x2k))])
    return x2, x24


def check_run_options(samples, seed, workers=1, chunk_size=None, scheduler=None):
    """Check a run's options up front (one-line InputError naming the option).

    >>> check_run_options(10, 1, workers=0)
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: --workers = 0: must be a whole number in [1, 256]
    """
    for name, value, lo, hi in (("--samples", samples, 1, 10 ** 7), ("--seed", seed, 0, 2 ** 63 - 1),
                                ("--workers", workers, 1, 256), ("--chunk-size", chunk_size, 1, 65536)):
        if name == "--chunk-size" and value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
            raise InputError(name, value, "-", f"a whole number in [{lo}, {hi if hi < 2 ** 62 else '2**63 - 1'}]")
    if scheduler is not None:
        check_scheduler(scheduler)
