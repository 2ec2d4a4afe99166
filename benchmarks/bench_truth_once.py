"""The truth-model work of one ``safesep run``, built and propagated once (issue 29) against the
flow before it, timed in the same process, alternating, best of ``--repeats``:

- before: the safety case, the Fidelity section and the failure-mode section each build the
  mission's truth model (``NonlinearModel.from_mission``: the carrier state, the burn-2 search,
  the NRLMSIS field fit), and the Fidelity section propagates its 200 releases again at 64 nodes
  per revolution and tolerance 1e-13 (``run_validation`` at ``REFERENCE``);
- after: the study builds the model once (``Study.truth_model``) and the Fidelity section reads
  the safety case's propagation (``Study.truth``).

Both sides run the same code of this revision (the sections' own functions), so the ratio is the
work saved, not a difference of versions; the whole ``safesep run`` is timed against another
revision by ``benchmarks/bench_run_once.py``.

Run: ``.venv/bin/python benchmarks/bench_truth_once.py [--samples N] [--repeats R] [--mission FILE]``.
"""

from __future__ import annotations

import argparse
import os
import time

from safesep.mission.files import default_mission, load_mission
from safesep.report.failuremodes import analyse_failure_modes
from safesep.studies.acceptance.safetycase import run_safety_case
from safesep.studies.study import Study
from safesep.truth.fidelity import run_validation
from safesep.truth.nonlinear import NonlinearModel

FIDELITY = 200
FAILURE_SAMPLES = 4


def _timed(fn):
    """Wall and CPU seconds (this process, all its threads) of ``fn()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def before(study, n):
    m, d = study.mission, study.design

    def work():
        run_safety_case(m, d, samples=n, seed=study.seed, p_m_s=m.montecarlo.p_m_s, workers=2)
        run_validation(m, samples=FIDELITY, seed=study.seed, workers=1, design=d)
        analyse_failure_modes(m, samples=FAILURE_SAMPLES, seed=study.seed, design=d)
    return _timed(work)


def after(study, n):
    m = study.mission

    def work():
        study.truth.budget_samples = FIDELITY  # as the report sets it: the Fidelity section's releases
        run_safety_case(m, study.design, samples=n, seed=study.seed, p_m_s=m.montecarlo.p_m_s, workers=2,
                 truth_runs=study.truth)
        run_validation(m, samples=FIDELITY, seed=study.seed, workers=1, truth_runs=study.truth)
        analyse_failure_modes(m, samples=FAILURE_SAMPLES, seed=study.seed, model=study.truth_model)
    return _timed(work)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--mission", default=None)
    args = ap.parse_args()
    mission = default_mission() if args.mission is None else load_mission(args.mission)
    make = lambda: Study.from_mission(mission, samples=args.samples)  # noqa: E731  (a fresh study each time)
    before(make(), 8), after(make(), 8)  # warm-up: integrators and kernels compiled, not timed
    design = make().design
    build = _timed(lambda: NonlinearModel.from_mission(mission, "j2+drag", design=design))[1]
    best = {"before": (float("inf"),) * 2, "after": (float("inf"),) * 2}
    for _ in range(args.repeats):
        for name, fn in (("before", before), ("after", after)):
            wall, cpu = fn(make(), args.samples)
            best[name] = (min(best[name][0], wall), min(best[name][1], cpu))
    print(f"{mission.name}: the safety case on {args.samples} releases, Fidelity on {FIDELITY}, failure modes "
          f"({FAILURE_SAMPLES} dispersed per case); best of {args.repeats}, load average {os.getloadavg()[0]:.1f}:")
    print(f"  one build of the truth model: {build:.3f} s CPU")
    for name, text in (("before", "three builds, Fidelity propagated again at 64 nodes, 1e-13"),
                       ("after", "one build, Fidelity read from the safety case's propagation")):
        print(f"  {name:6s} ({text}): {best[name][0]:.2f} s wall, {best[name][1]:.2f} s CPU")
    print(f"  after / before: {best['after'][0] / best['before'][0]:.3f} wall, "
          f"{best['after'][1] / best['before'][1]:.3f} CPU (the CPU time is the comparable one on a loaded machine)")


if __name__ == "__main__":
    main()
