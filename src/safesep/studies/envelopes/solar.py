"""Solar-activity scenarios (issue 26, ``[solar_scenarios]``): the mission's Monte Carlo
repeated with the density of each scenario, on the same draws.

Each scenario (F10.7, F10.7a, Ap; :mod:`safesep.mission.solar`) gives its orbit-averaged
NRLMSIS density at the release epoch; the mission with that density is designed and modelled
once (:class:`safesep.studies.study.Case`) and run by the Monte Carlo engine
(:func:`safesep.engine.montecarlo.run_montecarlo`) with the study's samples, seed and p grid.
The seed fixes every draw (deployer and maneuver errors, attitude, ΔB), so the runs are
*paired*: what differs between two scenarios is the density alone, through the drag scale
c = rho v^2 / n^2 ΔB of Eqs. (24)-(25).

Differential drag is what makes a small |p| work (the paper's Table 3): with the satellite
leading and ΔB > 0 it adds drift away from the carrier, so a denser atmosphere lowers the
approach probability and raises the evaporation probability at the same p; the p sweep of each
scenario says where the risk's minimum moves.

A lognormal distribution of F10.7 is integrated by Gauss-Hermite quadrature over its nodes
(:func:`safesep.mission.solar.lognormal_nodes`): the engine's drag scale is one number per run,
and P(event) = E_F[P(event | rho(F))] is a one-dimensional integral of the paired runs'
conditional probabilities, smooth in ln F. Its 95 % interval is Wilson's at the weighted count:
on paired draws the estimate is the mean of a per-sample value sum_i w_i x_ij in [0, 1], whose
variance is at most a Bernoulli's of the same mean, so the interval is conservative.

>>> from safesep.mission.files import default_mission
>>> from safesep.studies.study import Study
>>> m = default_mission().replace(drag={"density_kg_m3": 2e-12})
>>> study = Study.from_mission(m, samples=2000, seed=3)
>>> scen = [Scenario(name="x", f107_sfu=100.0, f107a_sfu=100.0, ap=4.0, kind="custom")]
>>> r = run_solar_scenarios(study, density=lambda m, f, fa, ap: 1e-12 * f / 100.0, scenarios=scen)
>>> r.runs[0].density_kg_m3, r.runs[0].run.samples, r.runs[0].run.seed
(1e-12, 2000, 3)
"""

from __future__ import annotations

from dataclasses import dataclass

from ...engine.montecarlo import MonteCarloResult, run_montecarlo
from ...engine.stats import Probability, wilson_interval
from ...mission.schema import Mission
from ...mission.solar import Scenario
from ..acceptance.chance import acceptance_status, event_roles
from ..study import Case, Study

__all__ = ["ScenarioRun", "SolarStudy", "run_solar_scenarios", "scenario_mission", "run_row"]


@dataclass(frozen=True)
class ScenarioRun:
    """One scenario: its indices, its orbit-averaged density [kg/m^3], its case and its run."""

    scenario: Scenario
    density_kg_m3: float
    case: Case
    run: MonteCarloResult


@dataclass(frozen=True)
class SolarStudy:
    """The paired runs of every scenario of a mission (same samples, seed and p grid)."""

    runs: list
    samples: int
    seed: int

    def mixture(self):
        """The lognormal distribution's probability of each event at the mission's p: the
        quadrature's weighted sum over its nodes, with its (conservative) 95 % Wilson interval;
        None without a distribution."""
        nodes = [r for r in self.runs if r.scenario.kind == "lognormal node"]
        if not nodes:
            return None
        out = {}
        for event in nodes[0].run.probabilities:
            count = sum(r.scenario.weight * r.run.probabilities[event].count for r in nodes)
            out[event] = {"estimate": count / self.samples, "weighted_count": count, "samples": self.samples,
                          "ci95": wilson_interval(count, self.samples),
                          "interval": "Wilson score at the weighted count, 95 % (conservative on paired draws)"}
        return out


def scenario_mission(mission: Mission, scenario: Scenario, density_kg_m3: float) -> Mission:
    """``mission`` with the scenario's indices and its density [kg/m^3] (the constant rho of
    Eqs. 24-25; a nonlinear run of it evaluates NRLMSIS with the same indices)."""
    return mission.replace(drag={"density_kg_m3": float(density_kg_m3), "f107_sfu": scenario.f107_sfu,
                                 "f107a_sfu": scenario.f107a_sfu, "ap": scenario.ap})


def run_solar_scenarios(study: Study | Mission, *, density=None, scenarios=None, samples=None, seed=None,
                        workers=None, scheduler=None, progress=False) -> SolarStudy:
    """The Monte Carlo of ``study``'s mission (a :class:`Study`, or a mission whose study is made
    here with ``samples`` and ``seed``) under each of ``scenarios`` (default: the
    mission's ``[solar_scenarios]``), each with the density ``density(mission, f107_sfu,
    f107a_sfu, ap)`` [kg/m^3] (default: NRLMSIS 2.1 averaged over one revolution of the carrier
    at the release, :func:`safesep.dynamics.atmosphere.orbit_averaged_density_kg_m3`), the
    study's samples, seed and p grid, at the mission's p, with the p sweep: paired runs (the
    same draws in each)."""
    if density is None:
        # here: skyfield and pymsis only for missions with scenarios (a quick `safesep run` otherwise)
        from ...dynamics.atmosphere import orbit_averaged_density_kg_m3 as density
    if not isinstance(study, Study):
        study = Study.from_mission(study, samples=samples, seed=seed)
    mission = study.mission
    scenarios = mission.solar_scenarios.scenarios() if scenarios is None else list(scenarios)
    runs = []
    for s in scenarios:
        rho = float(density(mission, s.f107_sfu, s.f107a_sfu, s.ap))
        case = Case.from_mission(scenario_mission(mission, s, rho))
        run = run_montecarlo(case.mission, samples=study.samples, seed=study.seed, p_m_s=mission.montecarlo.p_m_s,
                             design=case.design, model=case.model, p_grid=study.p_grid, workers=workers,
                             scheduler=scheduler, progress=f"Monte Carlo, solar scenario {s.name}" if progress else False)
        runs.append(ScenarioRun(s, rho, case, run))
    return SolarStudy(runs, int(study.samples), int(study.seed))


def run_row(mission: Mission, run: MonteCarloResult, density_kg_m3: float) -> dict:
    """A scenario's numbers (plain JSON): the density, every engine event's probability with its
    95 % interval, the acceptance events against ``[acceptance]``, the risk at the mission's p
    and the p sweep's minimum."""
    w = mission.montecarlo.evaporation_weight
    probs = run.probabilities
    sweep = run.sweep
    row = {"density_kg_m3": float(density_kg_m3), "p_m_s": float(run.p_m_s),
           "probabilities": {e: p.to_dict() for e, p in probs.items()},
           "acceptance": acceptance_status({e: p.count for e, p in probs.items()}, run.samples, event_roles(mission)),
           "risk": probs["approach_e2"].estimate + w * probs["evaporation_e24"].estimate}
    if sweep is not None:
        j = sweep.best_index
        row["best_p_m_s"] = sweep.best_p_m_s
        row["best_risk"] = float(sweep.risk[j])
        row["best"] = {e: Probability.from_counts(int(sweep.counts[e][j]), sweep.samples).to_dict()
                       for e in ("approach_e2", "evaporation_e24")}
        row["sweep_risk"] = [float(x) for x in sweep.risk]
    return row
