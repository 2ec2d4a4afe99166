"""Speed at every scale (issue 13): start-up, workers, the random-number floor, memory.

Prints, every figure measured in this run against a baseline this script also runs:

- ``safesep design --json`` wall time / ``python -c "import numpy"`` wall time (target <= 3x);
- ``safesep montecarlo --samples 100000`` wall time / the same baseline (target <= 5x);
- throughput of the whole ``safesep montecarlo --samples 10000000`` command with 2 workers
  (threads, the default) / with 1 worker (target >= 1.7x): ``--pairs`` runs, 1 and 2 workers
  alternating, each pair's ratio, their median and spread; and with 2 worker processes;
- the serial part of that command, load-independent: its whole-process CPU time split into the
  chunks' (the compiled kernel and their statistics, in the workers) and the rest (start-up,
  the tail, the exit), and the ratio those give on two free cores;
- the in-process engine time / the time numpy takes only to draw the same normals (9 per
  sample) with each of its bit generators, the fastest one being the target's baseline
  (target <= 1.3x); the engine draws its normals itself, inside the compiled loop
  (Philox4x32-10 by sample index + the ziggurat, :mod:`safesep.engine.philox`): that generator
  alone is timed too, and the engine on the old streams (``--rng numpy-blocks``);
- the peak RSS of a 10^8-sample command (target < 1 GiB).

Before and after the worker commands it also measures how many cores are free for us: CPU
time / wall time of two threads running the compiled (nogil) kernel alone. On a shared
machine where another job holds a core this is about 1, and no 2-worker ratio can be more.

The machine's load average (``os.getloadavg``) is printed before and after: on a shared
machine every ratio of a loaded spell is pessimistic, the 2-worker one most of all.
``--instructions`` also counts the instructions of ``import numpy`` and ``safesep design --json``
with ``valgrind --tool=callgrind`` (when valgrind is there): a ratio no load changes.

The warm-up run first writes the package's bytecode (:mod:`safesep.warmup`); the script says
how many modules have current bytecode (without it, the start-up compiles safesep's sources).

Run: ``make bench`` or ``python benchmarks/bench_speed.py [--quick] [--json]``. Commands are
run as ``python -m safesep`` with this interpreter (so the same installation is measured).
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

from bench_montecarlo import best_of  # one timing helper for the benchmarks (run from benchmarks/)

NORMALS_PER_SAMPLE = 9  # f1, f2, 3 + 3 attitude angles, dB
BIT_GENERATORS = ("Philox", "SFC64", "PCG64DXSM", "PCG64", "MT19937")


def wall(argv, repeats):
    """Best wall time [s] of ``repeats`` runs of the command ``argv`` (output discarded). Its stderr
    is a pipe, never this script's terminal: the command then draws no progress bar (no tqdm to
    import, no bar to update), wherever the benchmark runs; shown if the command fails."""
    def run():
        proc = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if proc.returncode:
            raise RuntimeError(f"{' '.join(argv)} exited {proc.returncode}: {proc.stderr.strip()}")

    return best_of(run, repeats)


def safesep(*args):
    return [sys.executable, "-m", "safesep", *args]


def draw_floor(bit_generator, samples, chunk=65536):
    """Time [s] numpy takes only to draw 9 standard normals per sample, in chunks."""
    gen = np.random.Generator(getattr(np.random, bit_generator)(12345))
    out = np.empty(NORMALS_PER_SAMPLE * chunk)
    t = time.perf_counter()
    left = samples
    while left > 0:
        m = min(chunk, left)
        gen.standard_normal(out=out[:NORMALS_PER_SAMPLE * m])
        left -= m
    return time.perf_counter() - t


def engine_normals_floor(samples, chunk=65536):
    """Time [s] the engine's own generator (Philox4x32-10 by sample index through the
    ziggurat, :mod:`safesep.engine.philox`, compiled) takes to draw the same 9 normals per sample,
    outside the kernel, in chunks; and their mean and standard deviation (a sanity check)."""
    from safesep.engine.philox import fill_normals, source_key
    from safesep.engine.rng import SOURCES

    keys = [(source_key(12345, stream), dims) for stream, dims in SOURCES.values()]
    outs = {dims: np.empty((dims, chunk)) for _, dims in keys}
    fill_normals(keys[0][0], 0, outs[1][:, :16])  # load the compiled function
    t = time.perf_counter()
    for start in range(0, samples, chunk):
        m = min(chunk, samples - start)
        for key, dims in keys:
            fill_normals(key, start, outs[dims][:, :m])
    dt = time.perf_counter() - t
    return dt, float(outs[3].mean()), float(outs[3].std())


def cores_free(seconds=1.0):
    """CPU time / wall time of two threads running the compiled kernel alone (nogil) for
    about ``seconds``: about 2 when both cores are free for us, about 1 when other jobs hold
    one; the 2-worker ratio cannot exceed it."""
    from concurrent.futures import ThreadPoolExecutor

    from safesep.engine.kernel import simulate_rows
    from safesep.mission.files import default_mission
    from safesep.engine.model import Model
    from safesep.engine.rng import draw_dispersions

    model = Model.from_mission(default_mission())
    disp = draw_dispersions(model, 1, 0, 65536)
    simulate_rows(model, disp, 0.055)
    end = time.perf_counter() + seconds

    def spin(_):
        while time.perf_counter() < end:
            simulate_rows(model, disp, 0.055)

    t, c = time.perf_counter(), time.process_time()
    with ThreadPoolExecutor(2) as pool:
        list(pool.map(spin, range(2)))
    return (time.process_time() - c) / (time.perf_counter() - t)


#: A child that runs the command ``sys.argv[1:]`` (``safesep ...`` arguments) as the program and
#: prints, at its exit, the CPU time [s] of the chunks' phase (``run_tasks``, every worker thread)
#: and the part of it spent inside the compiled functions (:func:`safesep.engine.compiled.get`),
#: which run without the GIL: the rest of the chunks' phase (the statistics' numpy and Python,
#: the merge) may hold it, and two threads then take turns.
_CHUNKS_CPU = """
import atexit, sys, time
import safesep.engine.compiled as cp
import safesep.engine.montecarlo as mc
run_tasks, spent, nogil, get = mc.run_tasks, [], [], cp.get
def timed(*args, **kwargs):
    t = time.process_time()
    try:
        return run_tasks(*args, **kwargs)
    finally:
        spent.append(time.process_time() - t)
def timed_get(name):
    fn = get(name)
    def call(*args):
        t = time.thread_time()
        try:
            return fn(*args)
        finally:
            nogil.append(time.thread_time() - t)
    return call
mc.run_tasks, cp.get = timed, timed_get
atexit.register(lambda: sys.stderr.write(f"chunks_cpu_s={sum(spent)!r} nogil_cpu_s={sum(nogil)!r}\\n"))
from safesep.cli import main
sys.argv = ["safesep", *sys.argv[1:]]
sys.exit(main())
"""


def cpu_split(args, repeats):
    """(serial CPU [s], chunks CPU [s], of which in the compiled functions [s]) of the command
    ``safesep <args>`` in a fresh process, the run of ``repeats`` with the least serial CPU: the
    whole process's CPU time (getrusage of the child: start-up, every thread, the exit) less that
    of its chunks' phase. CPU time, not wall time: a busy machine changes it little."""
    best = None
    for _ in range(repeats):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        proc = subprocess.run([sys.executable, "-c", _CHUNKS_CPU, *args], check=True, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        whole = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        tail = proc.stderr.rsplit("chunks_cpu_s=", 1)[1].split()
        chunks, nogil = float(tail[0]), float(tail[1].split("=")[1])
        if best is None or whole - chunks < best[0]:
            best = (whole - chunks, chunks, nogil)
    return best


def instructions(argv):
    """Instructions executed by the command ``argv`` (valgrind's callgrind), or None without valgrind."""
    import re
    import shutil
    import tempfile

    if shutil.which("valgrind") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/out", *argv],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", proc.stderr).group(1))


def peak_rss_mib(argv):
    """(max RSS [MiB] of the command's process, wall time [s]); run in a fresh child."""
    code = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code, *argv], check=True, capture_output=True, text=True).stdout
    return int(out.split()[-1]) / 1024.0, time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers-samples", type=int, default=10_000_000, help="samples of the 1- vs 2-worker commands")
    ap.add_argument("--engine-samples", type=int, default=4_000_000, help="samples of the in-process engine run")
    ap.add_argument("--memory-samples", type=int, default=100_000_000, help="samples of the memory run (0: skip)")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the short commands (best of)")
    ap.add_argument("--pairs", type=int, default=5, help="alternating 1- and 2-worker runs of the workers command")
    ap.add_argument("--instructions", action="store_true", help="also count instructions with valgrind (minutes)")
    ap.add_argument("--quick", action="store_true", help="small sizes (a smoke run, not a measurement)")
    ap.add_argument("--json", action="store_true", help="also print the figures as one JSON line")
    args = ap.parse_args()
    if args.quick:
        args.workers_samples, args.engine_samples, args.memory_samples, args.repeats, args.pairs = (
            400_000, 400_000, 0, 2, 2)
    load_before = os.getloadavg()
    subprocess.run([sys.executable, "-m", "safesep.warmup"], check=True, stdout=subprocess.DEVNULL)
    from safesep.warmup import stale_bytecode

    stale, modules = stale_bytecode()
    r = args.repeats

    # Start-up, interleaved so that a slow spell of the machine hits baseline and command alike.
    t_numpy = t_design = t_mc = float("inf")
    for _ in range(r):
        t_numpy = min(t_numpy, wall([sys.executable, "-c", "import numpy"], 1))
        t_design = min(t_design, wall(safesep("design", "--json"), 1))
        t_mc = min(t_mc, wall(safesep("montecarlo", "--samples", "100000", "--json"), 1))

    # Workers: the whole command, 1 worker against 2 (threads, the default; and processes), in
    # alternating pairs; each pair with the cores free for us just before it and the load average.
    free_before = cores_free()
    n_w = str(args.workers_samples)
    pairs = []
    for _ in range(args.pairs):
        free = cores_free(0.5)
        t1 = wall(safesep("montecarlo", "--samples", n_w, "--workers", "1", "--json"), 1)
        t2 = wall(safesep("montecarlo", "--samples", n_w, "--workers", "2", "--json"), 1)
        pairs.append({"load_1min": os.getloadavg()[0], "cores_free": free, "one_worker_s": t1, "two_threads_s": t2,
                      "ratio": t1 / t2})
    ratios = sorted(p["ratio"] for p in pairs)
    t_w1, t_w2 = min(p["one_worker_s"] for p in pairs), min(p["two_threads_s"] for p in pairs)
    t_w2p = wall(safesep("montecarlo", "--samples", n_w, "--workers", "2", "--executor", "processes", "--json"), 1)
    free_after = cores_free()
    # The serial part, in CPU time (whole process less its chunks), and the ratio it leaves on two free cores.
    s1, c1, k1 = cpu_split(["montecarlo", "--samples", n_w, "--workers", "1", "--json"], 3)
    s2, c2, k2 = cpu_split(["montecarlo", "--samples", n_w, "--workers", "2", "--json"], 3)
    two_core_bound = (s1 + c1) / (s2 + c2 / 2)
    # The chunks' CPU outside the compiled (GIL-free) functions, g2, taken as run one thread at a
    # time: the ratio two free cores give at worst.
    g2 = c2 - k2
    two_core_gil = (s1 + c1) / (s2 + g2 + (c2 - g2) / 2)

    # The floor: the in-process engine against numpy drawing only the normals.
    from safesep.engine.montecarlo import run_montecarlo

    n_e = args.engine_samples
    from safesep.mission.files import default_mission

    legacy = default_mission().replace(montecarlo={"rng": "numpy-blocks"})
    run_montecarlo(samples=70_000, workers=1)
    run_montecarlo(legacy, samples=70_000, workers=1)
    t_engine = t_legacy = float("inf")
    t_bg = dict.fromkeys(BIT_GENERATORS, float("inf"))
    for _ in range(3):
        t = time.perf_counter()
        run_montecarlo(samples=n_e, workers=1)
        t_engine = min(t_engine, time.perf_counter() - t)
        t = time.perf_counter()
        run_montecarlo(legacy, samples=n_e, workers=1)
        t_legacy = min(t_legacy, time.perf_counter() - t)
        for bg in BIT_GENERATORS:
            t_bg[bg] = min(t_bg[bg], draw_floor(bg, n_e))
    fastest = min(t_bg, key=t_bg.get)
    t_kernel_rng, z_mean, z_std = min(engine_normals_floor(n_e) for _ in range(3))

    mem = (None, None)
    if args.memory_samples:
        mem = peak_rss_mib(safesep("montecarlo", "--samples", str(args.memory_samples), "--json"))
    ir = (None, None)
    if args.instructions:
        ir = (instructions([sys.executable, "-c", "import numpy"]), instructions(safesep("design", "--json")))
    load_after = os.getloadavg()

    f = {
        "load_average_before": load_before, "load_average_after": load_after, "cpu_count": os.cpu_count(),
        "import_numpy_s": t_numpy, "design_json_s": t_design, "montecarlo_1e5_s": t_mc,
        "design_over_numpy": t_design / t_numpy, "montecarlo_1e5_over_numpy": t_mc / t_numpy,
        "workers_samples": args.workers_samples, "one_worker_s": t_w1, "two_threads_s": t_w2,
        "two_processes_s": t_w2p, "cores_free_before_after": [free_before, free_after],
        "two_threads_speedup_pairs": pairs, "two_threads_speedup": ratios[len(ratios) // 2],
        "two_threads_speedup_min_max": [ratios[0], ratios[-1]], "two_processes_speedup": t_w1 / t_w2p,
        "serial_cpu_s_one_two_workers": [s1, s2], "chunks_cpu_s_one_two_workers": [c1, c2],
        "two_free_cores_speedup_from_cpu": two_core_bound, "compiled_cpu_s_one_two_workers": [k1, k2],
        "two_free_cores_speedup_gil_serial": two_core_gil,
        "bytecode_current_modules": [modules - len(stale), modules],
        "instructions_import_numpy_design": list(ir),
        "engine_samples": n_e, "engine_s": t_engine, "engine_samples_per_s": n_e / t_engine,
        "normals_s": t_bg, "fastest_bit_generator": fastest, "engine_over_fastest_floor": t_engine / t_bg[fastest],
        "engine_over_philox_floor": t_engine / t_bg["Philox"],
        "engine_old_streams_s": t_legacy, "engine_normals_s": t_kernel_rng, "in_kernel_normals_mean_std": [z_mean, z_std],
        "memory_samples": args.memory_samples, "memory_peak_rss_mib": mem[0], "memory_run_s": mem[1],
    }
    la = " ".join(f"{x:.2f}" for x in load_before)
    print(f"safesep speed, {os.cpu_count()} cores, load average {la} before, "
          f"{' '.join(f'{x:.2f}' for x in load_after)} after")
    print(f"  bytecode current for {modules - len(stale)} of {modules} safesep modules")
    print(f"  python -c 'import numpy'               {t_numpy:7.3f} s   (baseline, best of {r})")
    print(f"  safesep design --json                  {t_design:7.3f} s   {f['design_over_numpy']:5.2f} x   (target <= 3)")
    print(f"  safesep montecarlo --samples 100000    {t_mc:7.3f} s   {f['montecarlo_1e5_over_numpy']:5.2f} x   "
          f"(target <= 5)")
    if ir[0]:
        print(f"  instructions (callgrind): import numpy {ir[0] / 1e6:,.0f} M, design --json {ir[1] / 1e6:,.0f} M   "
              f"{ir[1] / ir[0]:5.2f} x")
    print(f"  montecarlo --samples {args.workers_samples:,}, whole command; cores free for us "
          f"(2 nogil kernel threads, CPU / wall): {free_before:.2f} before, {free_after:.2f} after:")
    for i, p in enumerate(pairs):
        print(f"    pair {i + 1}: load {p['load_1min']:5.2f}, cores free {p['cores_free']:.2f}:  1 worker "
              f"{p['one_worker_s']:6.2f} s, 2 workers (threads) {p['two_threads_s']:6.2f} s   {p['ratio']:5.2f} x")
    print(f"    2 workers (threads, the default)    median {f['two_threads_speedup']:5.2f} x throughput, "
          f"{ratios[0]:.2f}-{ratios[-1]:.2f} over {len(pairs)} pairs   (target >= 1.7)")
    print(f"    2 worker processes                   {t_w2p:7.2f} s   {f['two_processes_speedup']:5.2f} x throughput "
          f"(against the fastest 1-worker run)")
    print(f"    CPU time (best of 3): serial part (start-up, tail, exit) {s1:.3f} s with 1 worker, {s2:.3f} s with 2; "
          f"chunks {c1:.2f} s and {c2:.2f} s;")
    print(f"      on two free cores these give (S1 + C1) / (S2 + C2 / 2) = {two_core_bound:.2f} x")
    print(f"      of the chunks' CPU, {k1:.2f} s and {k2:.2f} s in the compiled functions (no GIL): the rest, "
          f"G2 = {g2:.2f} s, run one thread at a time gives (S1 + C1) / (S2 + G2 + (C2 - G2) / 2) = "
          f"{two_core_gil:.2f} x")
    print(f"  in-process engine, {n_e:,} samples, one core: {t_engine:.3f} s "
          f"({n_e / t_engine / 1e6:.2f} M samples/s; best of 3)")
    for bg in BIT_GENERATORS:
        print(f"    numpy {bg:<10} 9 normals/sample   {t_bg[bg]:7.3f} s   engine / it {t_engine / t_bg[bg]:5.2f} x"
              + ("   (fastest: target <= 1.3)" if bg == fastest else "")
              + ("   (the old streams' generator)" if bg == "Philox" else ""))
    print(f"    the engine's own normals (Philox4x32-10 by index + ziggurat) {t_kernel_rng:7.3f} s   engine / it "
          f"{t_engine / t_kernel_rng:5.2f} x   (mean {z_mean:+.4f}, std {z_std:.4f})")
    print(f"    the engine on the old streams (--rng numpy-blocks) {t_legacy:7.3f} s   "
          f"{t_legacy / t_engine:5.2f} x the engine's time")
    if mem[0] is not None:
        print(f"  peak RSS, montecarlo --samples {args.memory_samples:,}: {mem[0]:.0f} MiB in {mem[1]:.1f} s   "
              f"(target < 1024 MiB)")
    if args.json:
        print(json.dumps(f))


if __name__ == "__main__":
    main()
