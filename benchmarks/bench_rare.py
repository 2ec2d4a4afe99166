"""Rare-event benchmark on the default (BIROS/AVANTI) mission (issue 15).

Prints, all measured in this run:

1. Agreement: for events near 1e-2..1e-5 (approach and evaporation at p = 0.055 m/s,
   radar lost and overtaken at p = 0), the plain Monte Carlo estimate with its 95 % Wilson
   interval from ``--plain-samples`` samples (default 10^8, the engine's
   :func:`safesep.engine.montecarlo.run_montecarlo`), and the importance (10^6 samples) and
   conditional (10^5) estimates, each marked IN or OUT of the plain interval, with their
   difference in combined standard errors (for radar lost, 3 %, the plain run of 10^8 is
   the more precise one).
2. Reach: evaporation near 1e-7 and 1e-6 (|p| = 0.03, 0.04 m/s) and at the paper's p
   (0.055 m/s): the
   importance estimator's samples and time to 10 % relative error (doubling the samples
   from 1000, at most 10^6), against the samples plain Monte Carlo needs for the same
   error, p (1 - p) / se^2, and the time they would take at the plain rate measured in part 1.
3. Contact (minimum 3-D distance below the combined hard-body radius): importance estimate.

Run: ``.venv/bin/python benchmarks/bench_rare.py [--plain-samples N] [--workers W]``.
"""

import argparse
import math
import time

from safesep.mission.files import default_mission
from safesep.engine.montecarlo import run_montecarlo
from safesep.studies.risk.rare import conditional_estimate, hard_body_radii_m, importance_estimate

SEED = 2015


def agreement(mission, plain_samples, workers):
    print(f"1. agreement with plain Monte Carlo ({plain_samples:.3g} samples, 95 % Wilson interval)")
    cases = {0.055: ("approach_e2", "evaporation_e24"), 0.0: ("radar_lost_e24", "overtaken_e24")}
    rate = None
    ok = agree = True
    for p, events in cases.items():
        t = time.perf_counter()
        plain = run_montecarlo(mission, samples=plain_samples, seed=SEED, p_m_s=p, workers=workers)
        dt = time.perf_counter() - t
        rate = plain_samples / dt
        print(f"   p = {p:g} m/s: plain run {dt:.1f} s ({rate / 1e6:.2f} M samples/s, {workers} worker(s))")
        for ev in events:
            pr = plain.probabilities[ev]
            lo, hi = pr.ci95
            print(f"   {ev:<18} plain        {pr.estimate:.4e}  [{lo:.4e}, {hi:.4e}]  ({pr.count} events)")
            se_plain = (pr.estimate * (1 - pr.estimate) / plain_samples) ** 0.5
            for est in (importance_estimate(mission, ev, 1_000_000, SEED + 1, p),
                        conditional_estimate(mission, ev, 100_000, SEED + 2, p)):
                inside = lo <= est.estimate <= hi
                z = abs(est.estimate - pr.estimate) / math.hypot(se_plain, est.estimate * est.relative_error)
                ok &= inside
                agree &= z <= 2.0
                print(f"   {'':<18} {est.estimator:<12} {est.estimate:.4e}  rel. error {100 * est.relative_error:.3f} %"
                      f"  from {est.samples:.0e} samples in {est.seconds:.2f} s  {'IN' if inside else 'OUT'}"
                      f"  (difference {z:.2f} combined standard errors)")
    print(f"   all inside the plain interval: {ok}; all within 2 combined standard errors: {agree}")
    return rate


def reach(mission, plain_rate):
    print("2. reach: importance sampling to 10 % relative error (samples doubled from 1000, at most 1e6)")
    for p in (0.03, 0.04, 0.055):
        n = 1000
        while True:
            est = importance_estimate(mission, "evaporation_e24", n, SEED, p)
            if est.relative_error <= 0.10 or n >= 1_000_000:
                break
            n = min(1_000_000, 2 * n)
        ref = conditional_estimate(mission, "evaporation_e24", 100_000, SEED + 2, p)
        plain_t = est.effective_samples / plain_rate
        print(f"   evaporation at p = {p:g} m/s: {est.estimate:.3e} (conditional {ref.estimate:.3e}), "
              f"rel. error {100 * est.relative_error:.1f} % from {est.samples} samples in {est.seconds:.2f} s")
        print(f"      plain Monte Carlo needs {est.effective_samples:.3g} samples for that error, "
              f"about {plain_t:.3g} s at the rate above: {est.effective_samples / est.samples:.3g} x the "
              f"samples, {plain_t / max(est.seconds, 1e-9):.3g} x the time")


def contact(mission):
    rc, rd, r = hard_body_radii_m(mission)
    print(f"3. contact: minimum 3-D distance (release to E24) below {r:.4f} m (carrier {rc:.4f} + deployed {rd:.4f})")
    est = importance_estimate(mission, "contact", 200_000, SEED)
    print(f"   importance: {est.estimate:.3e} [{est.ci95[0]:.2e}, {est.ci95[1]:.2e}], rel. error "
          f"{100 * est.relative_error:.0f} % from {est.samples} samples in {est.seconds:.1f} s; design point "
          f"f1 = {1 + mission.errors.sigma_f1 * est.shift[0]:.4f} (the push missing)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plain-samples", type=int, default=100_000_000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    mission = default_mission()
    rate = agreement(mission, args.plain_samples, args.workers)
    reach(mission, rate)
    contact(mission)


if __name__ == "__main__":
    main()
