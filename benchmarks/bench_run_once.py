"""`safesep run` before and after a change, timed in the same run, and where its time goes.

Two revisions of this repository are checked out side by side (``git worktree``) and the same
command, ``python -m safesep run --samples N -o DIR``, is timed on each, alternating, best of
``--repeats``, both with numba's just-in-time kernels (``SAFESEP_JIT=1``, after a warm-up run of
each, so that neither pays for compiling): the wall time and the CPU time of the run (user +
system of the child process, which the machine's other load changes less).

Then the time per section of the fastest run of each revision, from its ``summary.json``
``"timing"`` (issue 31: each step of the run with its wall and CPU time, the process's CPU of
every thread; :class:`safesep.engine.progress.SectionTimes`): the study (design, model, truth
model), the operations plan, the CCSDS files, the Monte Carlo runs, the safety case on the truth
model, the envelope and each of its solar scenarios, the figures, each added section (fidelity,
horizon, rare events, design chart, failure modes and recovery, conjunctions), the envelope's,
solar and operations sections and the writing. A revision older than the timing shows totals only.
The machine's load average is printed before and after (a shared machine slows every figure).

Defaults: ``--before main --after HEAD`` (earlier uses: issue 19's study computed once,
``--before 1061b04 --after 881e4ca``; issue 29's truth model built once, ``--before d108254``).

Run: ``nice .venv/bin/python benchmarks/bench_run_once.py [--samples N] [--repeats R] [--before REV] [--after REV]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEFORE = "main"
AFTER = "HEAD"


def checkout(rev, where):
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), rev], check=True,
                   capture_output=True)


def timed_run(tree, samples, out):
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), SAFESEP_JIT="1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "safesep", "run", "--samples", str(samples), "-o", str(out),
                           "--force"], env=env, capture_output=True, text=True)
    if proc.returncode not in (0, 1):  # 1: the verdict fails, the report is written
        raise SystemExit(f"{tree}: safesep run failed ({proc.returncode}): {proc.stderr.strip()}")
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def timing(out):
    """The ``"timing"`` of the report in ``out`` (None for a revision without it)."""
    try:
        return json.loads((out / "summary.json").read_text(encoding="utf-8")).get("timing")
    except (OSError, ValueError):
        return None


def section_table(timings):
    """Lines of the time per section, one column pair (wall, CPU) per revision that has it."""
    names = [n for n in dict.fromkeys(k for t in timings.values() if t for k in t["sections"])]
    cols = [name for name, t in timings.items() if t]
    if not cols:
        return ["  (no revision writes the time per section)"]
    lines = ["  time per section [s]:" + "".join(f"  {c + ' wall':>12} {c + ' CPU':>11}" for c in cols)]
    for n in names:
        cells = []
        for c in cols:
            v = timings[c]["sections"].get(n)
            cells.append(f"  {v['wall_s']:12.2f} {v['cpu_s']:11.2f}" if v else f"  {'-':>12} {'-':>11}")
        beside = any((timings[c]["sections"].get(n) or {}).get("beside") for c in cols)
        label = (n[:63] + " [beside]") if beside else n[:72]  # computed in a second process
        lines.append(f"    {label:<72}" + "".join(cells))
    lines.append(f"    {'sum (wall: the command; CPU: with the sections computed beside)':<72}" + "".join(f"  {timings[c]['wall_s']:12.2f} {timings[c]['cpu_s']:11.2f}"
                                         for c in cols))
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--before", default=BEFORE)
    ap.add_argument("--after", default=AFTER)
    args = ap.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        trees = {}
        try:
            for name, rev in (("before", args.before), ("after", args.after)):
                trees[name] = Path(tmp) / name
                checkout(rev, trees[name])
            for name, tree in trees.items():  # warm-up: numba's cache of each tree
                timed_run(tree, 2000, Path(tmp) / f"warm-{name}")
            best = {name: float("inf") for name in trees}
            cpu = {name: float("inf") for name in trees}
            sections = dict.fromkeys(trees)
            for _ in range(args.repeats):
                for name, tree in trees.items():
                    out = Path(tmp) / f"rep-{name}"
                    wall, used = timed_run(tree, args.samples, out)
                    if wall < best[name]:
                        sections[name] = timing(out)
                    best[name], cpu[name] = min(best[name], wall), min(cpu[name], used)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                               capture_output=True)
    la = lambda x: " ".join(f"{v:.2f}" for v in x)  # noqa: E731
    print(f"safesep run --samples {args.samples} (best of {args.repeats}, just-in-time kernels, "
          f"load average {la(load_before)} before, {la(os.getloadavg())} after, {os.cpu_count()} cores):")
    print(f"  before ({args.before}): {best['before']:.2f} s wall, {cpu['before']:.2f} s CPU")
    print(f"  after  ({args.after}): {best['after']:.2f} s wall, {cpu['after']:.2f} s CPU")
    print(f"  after / before: {best['after'] / best['before']:.3f} wall, {cpu['after'] / cpu['before']:.3f} CPU")
    for line in section_table(sections):
        print(line)


if __name__ == "__main__":
    main()
