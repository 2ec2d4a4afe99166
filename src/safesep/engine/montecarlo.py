"""Monte Carlo dispersion of the separation (paper section "Monte Carlo simulation"): the
run and its result.

Per sample: deployer factor f1 ~ N(1, sigma_f1), thruster factor f2 ~ N(1, sigma_f2),
attitude errors eps_x,y,z ~ N(0, sigma_att) for each maneuver, dB ~ dB_nom (1 + sigma_dB N(0,1))
(:mod:`safesep.engine.rng`); the model of one sample is :mod:`safesep.engine.kernel` (compiled) or
:mod:`safesep.engine.reference` (numpy); its outcomes are defined once in :mod:`safesep.engine.outcomes`;
chunks are merged in sample order (:mod:`safesep.engine.chunks`) and run where
:mod:`safesep.engine.executors` says. Each sample's ROE at E2 and E24 are affine in p: the p
sweep (Table 3, :mod:`safesep.engine.sweep`) is exact for the drawn samples.

>>> from safesep.mission.files import default_mission
>>> r = run_montecarlo(default_mission(), samples=20000, seed=1, p_m_s=0.0732231)
>>> r.probabilities["approach_e2"].count   # Figure 4 (without drag there are none at all)
0
"""

from __future__ import annotations

from dataclasses import dataclass, field
import errno
import hashlib
import json
import math
import os
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .chunks import (TMP_SUFFIX, ChunkStats, OrderedMerge, _engine_rows, _task, chunk_ranges, load_chunk,
                     read_manifest, run_chunk, run_params, save_chunk, write_atomic)
from ..mission.design import Design
from ..errors import InputError
from .executors import check_scheduler, run_tasks
from ..mission.schema import Mission, MonteCarlo
from ..mission.files import default_mission
from .model import Model
from .moments import moments_dict
from .outcomes import ADA_NEAR_ZERO_M, ENGINE_FIELDS, EVENTS, QUANTITIES, SAMPLE_FIELDS, SWEEP_EVENTS, quantity_values
from .reference import rows_dict
from .rng import RNG_BLOCK, SOURCES, draw_dispersions, draw_normals
from .samplesout import SamplesWriter, check_folder, check_new_file, clean_stale, samples_dtype
from .stats import Probability
from .sweep import SweepResult, parse_p_grid

__all__ = [
    "RNG_BLOCK", "SOURCES", "EVENTS", "SWEEP_EVENTS", "QUANTITIES", "SAMPLE_FIELDS", "ADA_NEAR_ZERO_M", "Model",
    "draw_normals", "draw_dispersions", "simulate", "run_chunk", "run_montecarlo", "MonteCarloResult",
    "SweepResult", "parse_p_grid", "ChunkStats", "schema_range", "run_settings", "RunSettings", "progress_bar",
    "default_workers",
]

#: Runs of at least this many chunks use one local thread per core by default (threads
#: start in well under a millisecond and share the loaded kernel, so a second chunk already
#: pays off; see benchmarks/bench_speed.py).
AUTO_WORKERS_FROM_CHUNKS = 2

EXECUTORS = ("threads", "processes")

#: Largest deterministic subsample kept for percentiles and figures.
MAX_SUBSAMPLE = 200_000

#: Version of the checkpoint format (part of a checkpoint's fingerprint).
FORMAT_VERSION = 2

ENGINES = ("compiled", "numpy")

def simulate(model: Model, seed, start, stop, p_m_s, grid=None, engine="numpy"):
    """Per-sample rows (field -> array, :data:`safesep.engine.outcomes.ENGINE_FIELDS`) of samples
    ``start..stop-1`` at drift reduction ``p_m_s`` [m/s], and the sweep counts over
    ``grid`` (event -> int64 array) if one is given."""
    rows = rows_dict(_engine_rows(engine, model, draw_dispersions(model, seed, start, stop), p_m_s))
    if grid is None:
        return rows, None
    from .sweep import sweep_counts
    return rows, sweep_counts(rows, p_m_s, model.thresholds(), grid)


@dataclass
class MonteCarloResult:
    """Statistics of a Monte Carlo run at one p (and the sweep over a grid, if asked)."""

    mission_name: str
    samples: int
    seed: int
    p_m_s: float
    chunk_size: int
    probabilities: dict
    summaries: dict
    sweep: "SweepResult | None" = None
    subsample: dict = field(default_factory=dict)
    subsample_stride: int = 1

    def to_dict(self):
        """Plain-JSON dict of the results (not of how they were computed: chunk size,
        workers and executor do not change a bit of them)."""
        d = {"mission": self.mission_name, "samples": self.samples, "seed": self.seed, "p_m_s": self.p_m_s,
             "probabilities": {k: v.to_dict() for k, v in self.probabilities.items()},
             "event_definitions": dict(EVENTS),
             "summaries_m": self.summaries,
             "subsample": {"stride": self.subsample_stride,
                           "samples": int(len(next(iter(self.subsample.values()), [])))}}
        if self.sweep is not None:
            d["sweep"] = self.sweep.to_dict()
        return d


def schema_range(name):
    """(low, high, high included) of the ``[montecarlo]`` field ``name`` from the mission
    schema: the one source of these limits."""
    lo, hi, closed = -math.inf, math.inf, True
    for m in MonteCarlo.model_fields[name].metadata:
        lo = getattr(m, "ge", lo)
        if getattr(m, "le", None) is not None:
            hi, closed = m.le, True
        if getattr(m, "lt", None) is not None:
            hi, closed = m.lt, False
    return lo, hi, closed


def _fmt_limit(x):
    if isinstance(x, int) and x >= 2 ** 32 and (x & (x - 1)) == 0:
        return f"2**{x.bit_length() - 1}"
    if isinstance(x, int) and x >= 10 ** 9:
        return f"{x:g}"
    return f"{x:g}" if isinstance(x, float) else str(x)


def _check(option, name, value, unit="-"):
    lo, hi, closed = schema_range(name)
    ok = math.isfinite(value) and lo <= value and (value <= hi if closed else value < hi)
    if not ok:
        raise InputError(option, value, unit, f"in [{_fmt_limit(lo)}, {_fmt_limit(hi)}{']' if closed else ')'}")
    return value


def _fingerprint(model, seed, samples, chunk_size, p, grid, stride):
    blob = json.dumps({"model": model.to_dict(), "seed": seed, "samples": samples, "chunk": chunk_size,
                       "stride": stride, "version": FORMAT_VERSION,
                       "p": p, "grid": None if grid is None else [float(x) for x in grid]}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def progress_bar(total, enabled):
    """A tqdm bar of samples on a terminal (``enabled``: True, or the bar's text), else None."""
    if not enabled or not sys.stderr.isatty():  # no bar off a terminal: tqdm not even imported
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="sample", unit_scale=True, file=sys.stderr, leave=False,
                desc=enabled if isinstance(enabled, str) else None)


def _checkpoint(ckpt: Path, fp, ranges, meta):
    """Chunks of an earlier run of the same fingerprint that read back whole: index -> stats."""
    manifest = ckpt / "manifest.json"
    old = read_manifest(manifest)
    if old is not None and old.get("fingerprint") != fp:
        raise InputError("--checkpoint", str(ckpt), "-", "a folder of the same run (it holds chunks of a different run)")
    if old is None:
        write_atomic(manifest, lambda f: f.write(json.dumps({"fingerprint": fp, **meta}, indent=1).encode()))
    clean_stale(ckpt.glob(f".*{TMP_SUFFIX}"), lambda p: p.name[:-len(TMP_SUFFIX)].rsplit(".", 1)[-1])
    done = {}
    for i, (a, b) in enumerate(ranges):
        path = ckpt / f"chunk_{i:08d}.npz"
        if path.exists():
            st = load_chunk(path, a, b, fp)
            if st is not None:
                done[i] = st
            else:
                path.unlink(missing_ok=True)
    return done


def _space_error(field, path):
    return InputError(field, str(path), "-", "on a file system with room for it (no space left on the device; "
                      "the chunks saved so far are kept for a resume)")


def run_montecarlo(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None,
                   chunk_size=None, workers=None, scheduler=None, p_grid=None, checkpoint_dir=None,
                   samples_path=None, progress=False, design: Design | None = None,
                   max_subsample=MAX_SUBSAMPLE, engine="compiled", executor="threads", model=None):
    """Run the Monte Carlo of ``mission`` (default: BIROS/AVANTI); settings default to the
    mission's ``[montecarlo]`` section.

    ``workers`` local threads (or processes, ``executor="processes"``; 1: in this process;
    ``None``: one per core, at most one per chunk, for runs of at least
    :data:`AUTO_WORKERS_FROM_CHUNKS` chunks), or a
    Dask ``scheduler`` address or ``distributed.Client``. ``p_grid`` (ascending, m/s) adds
    the exact p sweep. ``checkpoint_dir`` keeps finished chunks so that a rerun resumes;
    ``samples_path`` (.npy) receives the per-sample outputs as a structured array. Every
    sample whose index is a multiple of ceil(samples / max_subsample) forms the
    deterministic subsample that gives percentiles and figures. ``model`` overrides the
    mission's :class:`Model` (e.g. with another propagation); ``engine`` is "compiled",
    "numpy" or a function of :func:`_engine_rows`' contract. Results are bit-identical
    whatever ``chunk_size``, ``workers``, ``executor`` and ``scheduler``.
    """
    mission = default_mission() if mission is None else mission
    run = run_settings(mission, samples=samples, seed=seed, chunk_size=chunk_size, workers=workers, engine=engine,
                       executor=executor)
    samples, seed, chunk, workers, ranges = run
    p = _check("--p", "p_m_s", mission.montecarlo.p_m_s if p_m_s is None else float(p_m_s), "m/s")
    grid = _check_grid(p_grid)
    _check_outputs(samples, samples_path, checkpoint_dir, scheduler)
    model = Model.from_mission(mission, design) if model is None else model
    stride = max(1, -(-samples // int(max_subsample)))
    ckpt = None if checkpoint_dir is None else Path(checkpoint_dir)
    keep = samples_path is not None
    done = {}
    fp = _fingerprint(model, seed, samples, chunk, p, grid, stride)
    if ckpt is not None:
        done = _open_checkpoint(ckpt, fp, ranges, {"samples": samples, "seed": seed, "chunk_size": chunk, "p_m_s": p})
        if keep:  # per-sample output needs every chunk computed again
            done = {}
    merger = OrderedMerge(subsample_size=-(-samples // stride))  # the multiples of stride below samples
    writer = SamplesWriter(samples_path, samples) if keep else None
    bar = progress_bar(samples, progress)
    params = run_params(model, seed, p, engine)  # once per run, not once per chunk
    tasks = {i: (model, seed, a, b, p, grid, keep, stride, engine, params) for i, (a, b) in enumerate(ranges)
             if i not in done}

    def finish(i, result):
        st, smp = result
        if ckpt is not None:
            try:
                save_chunk(ckpt / f"chunk_{i:08d}.npz", st, fp)
            except OSError as exc:
                raise (_space_error("--checkpoint", ckpt) if exc.errno == errno.ENOSPC else exc) from None
        if writer is not None:
            writer.write(ranges[i][0], smp)
        merger.add(i, st)
        if bar is not None:
            bar.update(ranges[i][1] - ranges[i][0])

    complete = False
    try:
        for i, st in done.items():
            merger.add(i, st)
        if bar is not None and done:
            bar.update(sum(ranges[i][1] - ranges[i][0] for i in done))
        run_tasks(_task, tasks, finish, workers, scheduler, executor)
        complete = True
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.commit() if complete else writer.abort()
    return _result(mission, model, merger.finish(len(ranges)), seed, p, chunk, grid, stride,
                   threads=workers if scheduler is None else 1)


class RunSettings(NamedTuple):
    """The checked settings of a Monte Carlo run of a mission: samples, seed, chunk size, local
    workers and the chunks' sample ranges (:func:`safesep.engine.chunks.chunk_ranges`)."""

    samples: int
    seed: int
    chunk_size: int
    workers: int
    ranges: list


def run_settings(mission, *, samples=None, seed=None, chunk_size=None, workers=None, engine="compiled",
                 executor="threads") -> RunSettings:
    """The settings of a run (each defaulting to the mission's ``[montecarlo]``), checked against
    the schema's bounds with one-line errors naming the option (``--samples = 0: must be in [1,
    10000000000]``, ``--seed``, ``--chunk-size``, ``--workers`` in [1, 256]): the one rule of every
    Monte Carlo of a mission, the engine's and a campaign's.

    >>> from safesep.mission.files import default_mission
    >>> run_settings(default_mission(), samples=3000, chunk_size=1024).ranges[-1]
    (2048, 3000)
    """
    mc = mission.montecarlo
    samples = _check("--samples", "samples", mc.samples if samples is None else int(samples))
    seed = _check("--seed", "seed", mc.seed if seed is None else int(seed))
    chunk = _check("--chunk-size", "chunk_size", mc.chunk_size if chunk_size is None else int(chunk_size))
    ranges = chunk_ranges(samples, chunk)
    return RunSettings(samples, seed, chunk, _check_run_options(workers, engine, executor, len(ranges)), ranges)


def default_workers(chunks):
    """The default number of local workers: one per core, at most one per chunk, from
    :data:`AUTO_WORKERS_FROM_CHUNKS` chunks on, else 1 (this process).

    >>> default_workers(1)
    1
    """
    return max(1, min(os.cpu_count() or 1, chunks)) if chunks >= AUTO_WORKERS_FROM_CHUNKS else 1


def _check_run_options(workers, engine, executor, chunks):
    if workers is None:
        workers = default_workers(chunks)
    if not 1 <= int(workers) <= 256:
        raise InputError("--workers", workers, "-", "in [1, 256]")
    if engine not in ENGINES and not callable(engine):
        raise InputError("engine", engine, "-", "'compiled', 'numpy' or a function (model, dispersions, p) -> rows")
    if executor not in EXECUTORS:
        raise InputError("--executor", executor, "-", "'threads' or 'processes'")
    return int(workers)


def _check_grid(p_grid):
    if p_grid is None:
        return None
    grid = np.asarray(p_grid, dtype=float)
    if grid.ndim != 1 or grid.size < 1 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
        raise InputError("p_grid", "not ascending", "m/s", "a finite ascending 1-D grid")
    return grid


def _check_outputs(samples, samples_path, checkpoint_dir, scheduler):
    """Every output path and the scheduler, before any computation."""
    if samples_path is not None:
        check_new_file("--samples-out", samples_path, samples * samples_dtype().itemsize + 128)
    if checkpoint_dir is not None:
        check_folder("--checkpoint", checkpoint_dir)
    if scheduler is not None:
        check_scheduler(scheduler)


def _open_checkpoint(ckpt, fp, ranges, meta):
    try:
        ckpt.mkdir(parents=True, exist_ok=True)
        return _checkpoint(ckpt, fp, ranges, meta)
    except OSError as exc:
        if exc.errno == errno.ENOSPC:
            raise _space_error("--checkpoint", ckpt) from None
        raise InputError("--checkpoint", str(ckpt), "-", f"a folder we can write ({exc.strerror})") from None


def _summaries(moments, qv, threads):
    """Quantity -> :func:`moments_dict` (its percentiles from the subsample's values ``qv``), in
    ``threads`` local threads: each is one partition of the subsample, which numpy runs without
    the GIL, and they are the serial tail of a run. The same numbers whatever ``threads``."""
    def one(k):
        q = QUANTITIES[k]
        return moments_dict(moments[k], qv[q][0] if qv[q][1] is None else qv[q][0][qv[q][1]])

    if threads <= 1:
        return {q: one(k) for k, q in enumerate(QUANTITIES)}
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(min(threads, len(QUANTITIES)), thread_name_prefix="safesep-percentiles") as pool:
        return dict(zip(QUANTITIES, pool.map(one, range(len(QUANTITIES)))))


def _result(mission, model, merged, seed, p, chunk, grid, stride, threads=1):
    n, counts, sweep_counts, moments, sub_rows = merged
    probs = {e: Probability.from_counts(int(c), n) for e, c in zip(EVENTS, counts)}
    sub = dict(zip(SAMPLE_FIELDS, sub_rows))
    summaries = _summaries(moments, quantity_values(sub, model.ada_band_m), threads)
    sweep = None
    if grid is not None:
        sweep = SweepResult(grid, n, dict(zip(SWEEP_EVENTS, sweep_counts)), mission.montecarlo.evaporation_weight)
    return MonteCarloResult(mission.name, n, seed, p, chunk, probs, summaries, sweep,
                            subsample=sub, subsample_stride=stride)


assert ENGINE_FIELDS[:len(SAMPLE_FIELDS)] == SAMPLE_FIELDS
