"""Design-search benchmark (issue 14) on the default (BIROS/AVANTI) mission, one process.

Prints, all measured in this run:
- the time of ``optimize_design`` over at least 200 candidate designs (aimed orbit x k,
  each with its exact p sweep) on 10^5 common samples (target: <= 60 s on 2 cores);
- the profile of one plain run that motivates common random numbers: the draws against the
  per-sample model and the p sweep;
- the naive search: the same candidates design by design, each an independent
  ``run_montecarlo`` with the p grid (its own draws). Only a few are timed; the total is
  extrapolated to the number of candidate designs of the search (printed as such);
- the search under the acceptance rule (issue 24: the advisory visibility event evaluated at
  the best p of each design) against the same search with no acceptance event in the score
  (the search before issue 24), and the confirmation (fresh draws, truth model, robustness).

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_optimize.py [--quick]``.
"""

import argparse
import time

from safesep.engine.kernel import simulate_rows
from safesep.mission.files import default_mission
from safesep.engine.model import Model
from safesep.engine.montecarlo import run_montecarlo
from safesep.mission.design import design_separation
from safesep.studies.design.confirm import confirm_result
from safesep.studies.design.optimize import CrnEvaluator, optimize_design
from safesep.engine.reference import rows_dict
from safesep.engine.rng import draw_dispersions
from safesep.engine.sweep import mission_p_grid, sweep_counts


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="2e4 samples, 60 aimed orbits (a smoke run)")
    args = ap.parse_args()
    samples, orbits = (20_000, 60) if args.quick else (100_000, 240)
    mission = default_mission()
    grid = mission_p_grid(mission)

    # Warm the compiled kernel and the sweep (numba caches) so neither side pays for it.
    optimize_design(mission, samples=2000, seed=1, candidates=10)
    run_montecarlo(mission, samples=2000, seed=1, p_grid=grid, workers=1)

    model = Model.from_mission(mission)
    t0 = time.perf_counter()
    disp = draw_dispersions(model, 2015, 0, samples)
    t1 = time.perf_counter()
    rows = rows_dict(simulate_rows(model, disp, 0.0))
    t2 = time.perf_counter()
    sweep_counts(rows, 0.0, model.thresholds(), grid)
    t3 = time.perf_counter()
    ev = CrnEvaluator(mission, samples, 2015)
    ev.disp = disp
    design = design_separation(mission)
    ev._rows(design, mission, 0.0, crossing=False)  # first call of this signature: numba dispatch
    t4 = time.perf_counter()
    ev._rows(design, mission, 0.0, crossing=False)
    t5 = time.perf_counter()
    print(f"profile of one design, {samples} samples: draws {t1 - t0:.3f} s, per-sample model {t2 - t1:.3f} s "
          f"({t5 - t4:.3f} s without the per-sample T-N crossing search, as the search runs it), "
          f"p sweep ({grid.size} values) {t3 - t2:.3f} s")

    t, c0 = time.perf_counter(), time.process_time()
    r = optimize_design(mission, samples=samples, seed=2015, candidates=orbits)
    t_opt, cpu_opt = time.perf_counter() - t, time.process_time() - c0
    n_designs = len(r.candidates)
    print(f"optimize: {r.evaluations} candidate designs (aimed orbit x admissible k, every p of the grid) "
          f"on {samples} common samples: {t_opt:.1f} s ({1e3 * t_opt / n_designs:.1f} ms per design)")

    feas = [c for c in r.candidates if c.feasible][:4]
    t = time.perf_counter()
    for c in feas:
        m = mission.replace(aim={"ade_m": c.ade_m, "adi_m": c.adi_m, "k": c.k})
        run_montecarlo(m, samples=samples, seed=2015, p_grid=grid, workers=1)
    per = (time.perf_counter() - t) / len(feas)
    naive = per * n_designs
    print(f"naive: independent run_montecarlo per design with the same p grid: {per:.3f} s per design "
          f"(timed {len(feas)}), extrapolated to {n_designs} designs: {naive:.1f} s")
    print(f"ratio naive / CRN optimize: {naive / t_opt:.2f}")

    # The search before issue 24: no chance constraint can bind, no advisory penalty.
    free = mission.replace(acceptance={"approach_max": 1.0, "evaporation_max": 1.0, "visibility_max": 1.0},
                           optimize={"advisory_penalty": 0.0})
    t, c0 = time.perf_counter(), time.process_time()
    u = optimize_design(free, samples=samples, seed=2015, candidates=orbits)
    t_free, cpu_free = time.perf_counter() - t, time.process_time() - c0
    print(f"search without acceptance events in the score: {t_free:.1f} s wall, {cpu_free:.1f} s CPU; under the "
          f"acceptance rule: {t_opt:.1f} s wall, {cpu_opt:.1f} s CPU; ratio {t_opt / t_free:.2f} wall, "
          f"{cpu_opt / cpu_free:.2f} CPU (this process's CPU time does not count the other processes on the machine)")
    t = time.perf_counter()
    c = confirm_result(mission, r, samples=samples)
    t_conf = time.perf_counter() - t
    print(f"confirmation ({samples} fresh samples, {c['nonlinear']['samples']} truth-model releases per design, "
          f"8 robustness runs): {t_conf:.1f} s")
    for name, x in (("best under the acceptance rule", r.best), ("best without it", u.best), ("the paper's design", r.baseline)):
        vis = x.counts.get("visibility_e2", 0) / samples
        print(f"{name}: a de_F {x.ade_m:.1f} m, a di_F {x.adi_m:.1f} m, k {x.k}, |p| {x.p_m_s:.4f} m/s, "
              f"risk {100 * (x.risk_estimate if x.feasible else float('nan')):.4f} %, visibility {100 * vis:.3f} %")


if __name__ == "__main__":
    main()
