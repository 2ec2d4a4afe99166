"""The envelope's cost against one truth-model run per scenario, measured in the same run (issue 30).

Baseline: one truth run of the built-in mission (the safety case's: its NonlinearModel made,
every sample propagated with J2 and drag, the linear twin on the same draws). Then the whole
envelope of the built-in mission on the same samples (the ECSS low, moderate and high
scenarios): per scenario the linear engine's run with its sweep, one truth run, the truth band
over the p grid, the scheduled p and, for a failing scenario, the linear what-ifs. The target:
envelope CPU <= scenarios x baseline CPU.

    nice python benchmarks/bench_envelope.py [SAMPLES]
"""

import os
import sys
import time

from safesep.mission.files import default_mission
from safesep.studies.envelopes.envelope import run_envelope
from safesep.studies.acceptance.safetycase import camera_window_s
from safesep.studies.study import Study
from safesep.truth.engine import run_truth


def cpu(fn):
    wall, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.process_time() - c, time.perf_counter() - wall


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    m = default_mission()
    study = Study.from_mission(m, samples=n, seed=m.montecarlo.seed)
    run_truth(m, samples=16, seed=1, workers=1)  # warm the kernels
    load0 = os.getloadavg()
    _, base_cpu, base_wall = cpu(lambda: run_truth(m, samples=n, seed=study.seed, camera_window_s=camera_window_s(m),
                                                   camera_range_m=m.camera.detection_range_m, workers=2))
    env, env_cpu, env_wall = cpu(lambda: run_envelope(study, workers=2))
    s = len(env.scenarios)
    band = sum(x.truth["band_cpu_s"] for x in env.scenarios)
    again = sum(x.truth["repropagated"] for x in env.scenarios)
    print(f"safesep envelope, {n} samples, {os.cpu_count()} cores, load average {load0[0]:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after")
    print(f"  one truth-model run (baseline)        CPU {base_cpu:8.2f} s   wall {base_wall:8.2f} s")
    print(f"  envelope, {s} scenarios                CPU {env_cpu:8.2f} s   wall {env_wall:8.2f} s")
    print(f"    of which the truth bands (band CPU {band:.2f} s, {again} releases propagated again)")
    print(f"  envelope / ({s} x baseline), CPU        {env_cpu / (s * base_cpu):8.3f}   (target <= 1)")
    for x in env.scenarios:
        d = x.to_dict()
        print(f"    {d['name']:6s} rho {d['density_kg_m3']:.3e}  band {d['admissible_band_m_s']}  p {d['p_m_s']:.3f}  "
              f"{d['status']}")


if __name__ == "__main__":
    main()
