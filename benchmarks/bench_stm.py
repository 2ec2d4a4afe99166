"""J2 fast model against the paper's Keplerian one, same run, one core (issue 10).

Prints, all measured in this run on the default (BIROS/AVANTI) mission:
- seconds of a Monte Carlo run of N samples (default 10^6) with [dynamics] fast_model =
  keplerian and = j2 (the compiled kernel takes either as data), and their ratio;
- the one-off cost of building the J2 release arc (STMs and the mean-element impulse map);
- seconds of the safety horizon over 10^4 samples (safesep design uses 4000).

Run: ``.venv/bin/python benchmarks/bench_stm.py [--samples N] [--repeats R]``.
"""

import argparse

from safesep.studies.envelopes.horizon import safety_horizon
from safesep.mission.files import default_mission
from safesep.engine.montecarlo import run_montecarlo
from safesep.dynamics.releasearc import mission_arc

from bench_montecarlo import best_of  # one timing helper for the benchmarks (run from benchmarks/)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    kep = default_mission()
    j2 = kep.replace(dynamics={"fast_model": "j2"})
    models = (("keplerian", kep), ("j2", j2))
    for _, m in models:
        run_montecarlo(m, samples=20_000, workers=1)  # compile and warm up the kernel
    # Interleaved repeats, best of each: a shared machine's load drifts between runs.
    t = {name: float("inf") for name, _ in models}
    for _ in range(args.repeats):
        for name, m in models:
            t[name] = min(t[name], best_of(lambda m=m: run_montecarlo(m, samples=args.samples, workers=1), 1))
    for name, _ in models:
        print(f"{name:>9}: {args.samples} samples in {t[name]:.3f} s ({args.samples / t[name]:.3g} samples/s)")
    print(f"J2 / Keplerian time ratio: {t['j2'] / t['keplerian']:.3f} (issue 10 asks for at most 1.2)")
    arc_s = best_of(lambda: mission_arc(j2), args.repeats)
    print(f"J2 release arc (STMs + mean impulse map), once per run: {1e3 * arc_s:.1f} ms")
    h_s = best_of(lambda: safety_horizon(kep, samples=10_000), 1)
    print(f"safety horizon over 10^4 samples (30 days, 3 h grid + bisection): {h_s:.2f} s")


if __name__ == "__main__":
    main()
