"""The solar envelope of the verdict (issue 30): every scenario of the activity the mission
must be safe over, judged on the truth model on the same draws, with |p| scheduled by the
density forecast.

The envelope (:mod:`safesep.mission.envelope`) is the mission's ``[solar_scenarios]`` (each its
orbit-averaged NRLMSIS density at the release, :func:`safesep.studies.envelopes.solar.scenario_mission`),
or, without them, the one constant ``[drag] density_kg_m3`` with its stated source. Burn 2 is
commanded hours after the release, when the forecast is known: each scenario flies its own
scheduled |p|, and the forecast's error (``[envelope] forecast_sigma``) is a dispersion of each
release's differential drag. It multiplies ΔB (Eqs. 24-25 see the product ρ ΔB), so it is drawn
with ΔB's own normal: σ_ΔB is replaced by sqrt(σ_ΔB² + σ_ρ² + σ_ΔB² σ_ρ²), the standard
deviation of the product (1 + σ_ΔB z₁)(1 + σ_ρ z₂) of the two independent factors; the carrier's
absolute decay keeps the forecast density (its effect on the relative orbit is of second order).

Per scenario, in this order and each once:

1. the linear engine's run with the exact p sweep (the paper's Table 3 at that activity): its
   admissible band (approach and evaporation), and the reference |p| of the truth run;
2. ONE truth run (:func:`safesep.truth.engine.run_truth`) at that |p|, on the report's draws;
3. the truth model's band over the p grid from that run (:mod:`safesep.studies.envelopes.pband`);
4. the scheduled |p|: of the admissible grid values, the one with the largest margin (the
   smallest largest ratio of a hard event's 95 % upper bound to its threshold), ties to the
   mission's p; with ``schedule = "fixed"`` the mission's p. No admissible p: the scenario FAILs,
   and :func:`what_would_change` says which event binds and which design changes open a band
   (screened on the linear engine).

>>> round(sigma_with_forecast(0.2, 0.15), 4)   # sqrt(0.2^2 + 0.15^2 + (0.2 * 0.15)^2)
0.2518
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...engine.montecarlo import run_montecarlo
from ...engine.rng import draw_dispersions
from ...engine.stats import wilson_interval
from ...mission.solar import Scenario
from ...status import failed
from ...truth.engine import run_truth, truth_fields_of_samples
from ...truth.releases import check_span_expansion
from ...truth.fields import camera_setup
from ...truth.nonlinear import SAFETY_CASE, NonlinearModel
from .pband import grid_span_m_s, hard_events, judge_grid, judge_p, p_slopes
from ..acceptance.safetycase import camera_window_s, thresholds_of
from .solar import ScenarioRun, SolarStudy, scenario_mission
from ..study import Case

__all__ = ["sigma_with_forecast", "envelope_scenarios", "run_envelope", "EnvelopeResult", "ScenarioVerdict",
           "linear_band", "what_would_change", "intervals"]


def sigma_with_forecast(sigma_db, sigma_rho):
    """Relative standard deviation of ΔB times a density factor, both with mean 1 and independent."""
    return math.sqrt(sigma_db ** 2 + sigma_rho ** 2 + (sigma_db * sigma_rho) ** 2)


def envelope_scenarios(mission):
    """The envelope's scenarios: ``[solar_scenarios]``, else the mission's own density as one
    scenario named "constant" (kind "mission")."""
    if mission.solar_scenarios.given:
        return mission.solar_scenarios.scenarios()
    d = mission.drag
    return [Scenario(name="constant" if d.model == "constant" else "mission", f107_sfu=d.f107_sfu or 0.0,
                     f107a_sfu=d.f107a_sfu or 0.0, ap=d.ap or 0.0, kind="custom")]


def intervals(grid, ok):
    """Contiguous runs [lo, hi] of ``grid`` values where ``ok``.

    >>> intervals([0.0, 0.1, 0.2, 0.3], [True, True, False, True])
    [[0.0, 0.1], [0.3, 0.3]]
    """
    out, start = [], None
    for j, (p, good) in enumerate(zip(grid, ok)):
        if good and start is None:
            start = p
        if start is not None and (not good or j == len(grid) - 1):
            out.append([float(start), float(p if good else grid[j - 1])])
            start = None
    return out


def linear_band(run, acceptance, grid):
    """(ok per grid p, ratio per grid p) of approach and evaporation on a linear engine run's sweep."""
    sw = run.sweep
    n = sw.samples
    ratio = np.zeros(len(grid))
    for e, thr in (("approach_e2", acceptance.approach_max), ("evaporation_e24", acceptance.evaporation_max)):
        up = np.array([wilson_interval(int(c), n)[1] for c in sw.counts[e]])
        ratio = np.maximum(ratio, up / thr if thr > 0 else np.inf)
    return ratio <= 1.0, ratio


def _choose(grid, ok, ratio, p_mission):
    """The grid p of the smallest ratio among ``ok`` (all, if none), ties to ``p_mission``."""
    idx = [j for j in range(len(grid)) if ok[j]] or list(range(len(grid)))
    return float(grid[min(idx, key=lambda j: (round(float(ratio[j]), 12), abs(grid[j] - p_mission)))])


@dataclass
class ScenarioVerdict:
    """One scenario of the envelope: its density, the bands, the scheduled p and its verdict."""

    scenario: Scenario
    density_kg_m3: float
    case: Case
    linear_run: object
    p_ref_m_s: float
    p_m_s: float
    status: str
    model: str
    grid: dict = field(default_factory=dict)
    truth: dict = field(default_factory=dict)
    advice: list = field(default_factory=list)
    truth_model: object = field(default=None, repr=False)  # the scenario's truth model at p_ref (the operations plan's)

    def band(self):
        ps = sorted(self.grid)
        return intervals(ps, [self.grid[p]["admissible"] for p in ps])

    def to_dict(self):
        at = self.grid.get(self.p_m_s, {})
        s = self.scenario
        lin_ok, _ = linear_band(self.linear_run, self.case.mission.acceptance, self.linear_run.sweep.grid_m_s)
        return {"name": s.name, "kind": s.kind, "f107_sfu": s.f107_sfu, "f107a_sfu": s.f107a_sfu, "ap": s.ap,
                "weight": s.weight, "density_kg_m3": self.density_kg_m3, "p_m_s": self.p_m_s,
                "p_ref_m_s": self.p_ref_m_s, "status": self.status, "model": self.model,
                "admissible_band_m_s": self.band(),
                "linear_band_m_s": intervals(list(self.linear_run.sweep.grid_m_s), lin_ok),
                "events": at.get("events", {}), "samples": at.get("samples"),
                "repropagated_at_p": at.get("repropagated", 0), "truth_run": self.truth, "advice": self.advice,
                "sigma_delta_b": self.case.mission.errors.delta_b_sigma_fraction,
                "grid": [{"p_m_s": p, "admissible": g["admissible"], "ratio": g["ratio"], "minima": g["minima"],
                          "exact": bool(g.get("exact", False)),
                          "events": {k: v["count"] for k, v in g["events"].items()}}
                         for p, g in sorted(self.grid.items())]}


@dataclass
class EnvelopeResult:
    """Every scenario's verdict, the schedule and the cost of the truth runs."""

    scenarios: list
    samples: int
    seed: int
    model: str
    forecast_sigma: float
    schedule: str
    timing: dict = field(default_factory=dict)

    @property
    def status(self):
        return "PASS" if all(s.status == "PASS" for s in self.scenarios) else "FAIL"

    def solar_study(self):
        """The scenarios' linear runs as a :class:`safesep.studies.envelopes.solar.SolarStudy` (the solar section)."""
        return SolarStudy([ScenarioRun(s.scenario, s.density_kg_m3, s.case, s.linear_run) for s in self.scenarios],
                          self.samples, self.seed)


def what_would_change(case, p_grid, samples, seed, per_event):
    """Lines saying why no |p| is admissible (each hard event's own admissible p range on the
    truth model: ``per_event`` {event: [[lo, hi], ...]}) and which design changes give a band on
    the linear engine (the same draws): each other admissible k, and E24 (the third maneuver)
    earlier."""
    from ...mission.events import EVENT

    lines = [f"{EVENT[e].figure_label}: admissible for |p| in {', '.join(f'[{lo:.3f}, {hi:.3f}]' for lo, hi in r)} m/s"
             if r else f"{EVENT[e].figure_label}: no |p| of the grid satisfies it" for e, r in per_event.items()]
    m, d = case.mission, case.design
    tries = [(f"k = {k} (aδλ_F = {a:.0f} m)", m.replace(aim={"k": int(k)})) for k, a in d.adlambda_f_m.items()
             if int(k) != d.k]
    tries += [(f"the third maneuver at {h:g} h after burn 2 (E24 earlier)", m.replace(montecarlo={"e24_hours": h}))
              for h in (18.0, 12.0) if h < m.montecarlo.e24_hours]
    for label, mm in tries:
        c = Case.from_mission(mm)
        run = run_montecarlo(mm, samples=samples, seed=seed, p_m_s=mm.montecarlo.p_m_s, design=c.design,
                             model=c.model, p_grid=p_grid)
        ok, _ = linear_band(run, mm.acceptance, p_grid)
        band = intervals(list(p_grid), ok)
        lines.append(f"with {label}: " + (f"the linear engine admits |p| in {band[0][0]:.3f}-{band[0][1]:.3f} m/s "
                                          "(to be confirmed on the truth model)" if band else
                                          "no band on the linear engine either"))
    return lines


def _resolution(mission, samples):
    """A line when ``samples`` cannot show the smallest hard threshold (zero events' 95 % bound above it)."""
    zero = float(wilson_interval(0, samples)[1])
    small = min(t for _, t, _ in hard_events(mission.acceptance))
    if zero <= small:
        return []
    return [f"below resolution: {samples} samples cannot show a probability at most {100 * small:.3g} % (no event "
            f"gives a 95 % upper bound of {100 * zero:.3g} %); at least {math.ceil(3.8415 / small)} samples needed"]


def _per_event(grid):
    names = list(dict.fromkeys(e for g in grid.values() for e in g["events"]))
    out = {}
    for e in names:
        ps = sorted(p for p in grid if e in grid[p]["events"])
        out[e] = intervals(ps, [grid[p]["events"][e]["upper95"] <= grid[p]["events"][e]["threshold"] for p in ps])
    return out


def _judge_band(nm, cam, seed, ref, slopes, p_ref, grid, th, events, extra, p_mission, schedule, evaluate):
    """The truth band over ``grid`` from the truth fields ``ref`` at ``p_ref`` (:func:`judge_grid`),
    the scheduled p and its exact counts: (judged, releases propagated again, p)."""
    judged, again = judge_grid(nm, cam, seed, ref, slopes, p_ref, grid, th, events, extra=extra, evaluate=evaluate)
    ps = sorted(judged)
    ok_t = [judged[p]["admissible"] and judged[p]["minima"] for p in ps]
    ratio_t = [judged[p]["ratio"] if judged[p]["minima"] else math.inf for p in ps]
    p_s = p_mission if schedule == "fixed" else _choose(ps, ok_t, ratio_t, p_mission)
    if not judged[p_s]["minima"]:
        p_s = p_ref
    if not judged[p_s].get("exact"):  # the scheduled p's counts, every release settled
        j, n_again = judge_p(evaluate, ref, slopes, p_s, p_ref, th, events, exact=True)
        judged[p_s] = dict(j, repropagated=n_again, minima=True)
        again += n_again
    return judged, again, p_s


def _scenario(study, s, rho, *, samples, model, workers, scheduler, say):
    """One scenario of :func:`run_envelope` (the module docstring's steps 1-4)."""
    import time

    mission = study.mission
    env = mission.envelope
    mm = scenario_mission(mission, s, rho) if mission.solar_scenarios.given else mission
    mm = mm.replace(errors={"delta_b_sigma_fraction": sigma_with_forecast(mission.errors.delta_b_sigma_fraction,
                                                                           env.forecast_sigma)})
    case = Case.from_mission(mm)
    grid = np.asarray(study.p_grid, dtype=float)
    p_mission = float(mission.montecarlo.p_m_s)
    lin = run_montecarlo(mm, samples=study.samples, seed=study.seed, p_m_s=p_mission, design=case.design,
                         model=case.model, p_grid=grid, workers=workers, scheduler=scheduler)
    ok, ratio = linear_band(lin, mm.acceptance, grid)
    p_ref = p_mission if env.schedule == "fixed" else _choose(grid, ok, ratio, p_mission)
    out = ScenarioVerdict(s, float(rho), case, lin, p_ref, p_ref, "FAIL", model)
    say(f"envelope: scenario {s.name} (rho = {rho:.3g} kg/m^3), {samples} samples on the {model} model at "
        f"|p| = {p_ref:g} m/s")
    if model != "nonlinear":  # the linear engine decides (--model linear): its band and schedule
        j = int(np.argmin(np.abs(grid - p_ref)))
        out.status = "PASS" if ok[j] else "FAIL"
        out.grid = {float(p): {"admissible": bool(ok[i]), "ratio": float(ratio[i]), "minima": False, "events": {},
                               "samples": lin.samples} for i, p in enumerate(grid)}
        return out
    wall, cpu = time.perf_counter(), time.process_time()
    nm = NonlinearModel.from_mission(mm, "j2+drag", p_ref, design=case.design)
    cam = camera_setup(mm, camera_window_s(mm), mm.camera.detection_range_m)
    res = run_truth(mm, samples=samples, seed=study.seed, p_m_s=p_ref, camera_window_s=cam.window_s,
                    camera_range_m=cam.range_m, workers=workers, scheduler=scheduler, model=nm, linear=False)
    truth_s = {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}
    th = thresholds_of(mm, case.design.bounds_m["ade"][1], case.design.bounds_m["adi"][1])
    slopes = p_slopes(case.model, study.seed, samples, p_ref)
    extra = (p_mission,) if env.schedule == "fixed" else (p_ref,)
    span = grid_span_m_s(list(grid) + list(extra), p_ref)  # the band's one expansion, its walk's and the exact p's
    evaluated = []  # (indices, p, fields) of every release propagated again: the expansion's check below
    draws = draw_dispersions(nm.linear, study.seed, 0, samples)  # the band's releases' draws, once

    def evaluate(idx, p):
        fields = truth_fields_of_samples(nm, cam, study.seed, idx, p, p_span_m_s=span, draws=draws)
        evaluated.append((np.array(idx, copy=True), float(p), fields))
        return fields

    band = (nm, cam, study.seed, res.fields, slopes, p_ref, grid, th, hard_events(mm.acceptance), extra, p_mission,
            env.schedule)
    judged, again, p_s = _judge_band(*band, evaluate)
    band_check = check_span_expansion(nm, cam, study.seed, evaluated, span, draws=draws)
    if band_check is not None and not band_check["within_contract"]:  # not met in this run: again, in full
        full = replace(SAFETY_CASE, expansion=0)
        judged, again, p_s = _judge_band(*band, lambda idx, p: truth_fields_of_samples(nm, cam, study.seed, idx, p,
                                                                                        settings=full, draws=draws))
        band_check["fell_back"] = True
    out.grid, out.p_m_s, out.truth_model = judged, p_s, nm
    out.status = "PASS" if judged[p_s]["admissible"] else "FAIL"
    out.truth = {"samples": samples, "p_m_s": p_ref, "tol": res.tol, "timing": dict(res.timing, **truth_s),
                 "band_cpu_s": time.process_time() - cpu - truth_s["cpu_s"], "repropagated": int(again),
                 "failed": int(np.count_nonzero(failed(res.fields["status"]))), "band_expansion": band_check}
    if out.status == "FAIL":
        out.advice = _resolution(mm, samples) + what_would_change(case, grid, study.samples, study.seed,
                                                                 _per_event(judged))
    return out


def run_envelope(study, *, truth_samples=None, model="nonlinear", workers=None, scheduler=None, density=None,
                 say=None) -> EnvelopeResult:
    """Every scenario of ``study``'s envelope (:func:`envelope_scenarios`) on the same draws: the
    linear engine's run with its sweep, then (``model="nonlinear"``) one truth run of the first
    ``truth_samples`` samples (default all) and the truth band, the scheduled |p| and its
    verdict (the module docstring). ``density(mission, f107, f107a, ap)`` [kg/m^3] defaults to
    the NRLMSIS orbit average; the "constant" scenario flies the mission's own density."""
    say = say or (lambda text: None)
    mission = study.mission
    if density is None and mission.solar_scenarios.given:
        from ...dynamics.atmosphere import orbit_averaged_density_kg_m3 as density
    n = study.samples if truth_samples is None else min(int(truth_samples), study.samples)
    out = []
    for s in envelope_scenarios(mission):
        rho = density(mission, s.f107_sfu, s.f107a_sfu, s.ap) if mission.solar_scenarios.given else \
            mission.drag.density_kg_m3
        out.append(_scenario(study, s, float(rho), samples=n, model=model, workers=workers, scheduler=scheduler,
                             say=say))
    cpu = sum(s.truth.get("timing", {}).get("cpu_s", 0.0) + s.truth.get("band_cpu_s", 0.0) for s in out)
    return EnvelopeResult(out, n, int(study.seed), model, float(mission.envelope.forecast_sigma),
                          mission.envelope.schedule, {"cpu_s": cpu})
