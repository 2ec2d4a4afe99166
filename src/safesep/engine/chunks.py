"""Chunks of a Monte Carlo run: their simulation (:func:`run_chunk`, what a worker runs), their
statistics, merged in sample order, and their checkpoint files.

A worker process or a Dask worker imports this module to run a chunk, and the model's
(:class:`safesep.engine.model.Model`): neither imports pydantic nor the mission's schema, so a
worker starts in about numpy's import time.

A chunk's statistics are integer counts (events, p sweep), moment block states
(:mod:`safesep.engine.moments`) with the values of the samples of its two partial blocks, and its
share of the deterministic subsample. Merged in chunk order, they give the same bits
whatever the chunk size, the number of workers and the executor.

Checkpoint files are written to a temporary name, fsync'ed and renamed, so a file of the
final name is always whole; one that cannot be read back (zero length, truncated) is
reported and recomputed, never trusted.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import os
from pathlib import Path
import sys
from typing import TYPE_CHECKING
import zipfile

import numpy as np

from .moments import MOMENT_BLOCK, chan_merge_into, empty_states, block_states, row_block_states
from .outcomes import (ENGINE_FIELDS, EVENTS, QUANTITIES, SAMPLE_FIELDS, SWEEP_EVENTS, LayoutError, event_flags,
                       quantity_values)
from .reference import rows_dict
from .rng import RNG_BLOCK, draw_dispersions
from .sweep import sweep_counts

if TYPE_CHECKING:
    from .model import Model

__all__ = ["ChunkStats", "chunk_stats", "run_chunk", "run_params", "chunk_ranges", "InOrder", "OrderedMerge", "save_chunk",
           "load_chunk", "write_atomic", "read_manifest", "TMP_SUFFIX", "COUNTER_PIECE"]

#: Suffix of the temporary files this module writes (stale ones are ours to remove).
TMP_SUFFIX = ".safesep-tmp"

_N_Q = len(QUANTITIES)


@dataclass
class ChunkStats:
    """Mergeable statistics of samples ``start..stop-1``."""

    start: int
    stop: int
    counts: np.ndarray  # (events,) int64
    sweep: np.ndarray | None  # (sweep events, grid) int64
    head_values: np.ndarray  # (Q, h): samples before the first block boundary
    head_include: np.ndarray  # (Q, h) bool
    head_closes: bool  # the head reaches the boundary (its block is complete)
    blocks: np.ndarray  # (Q, blocks, 6): states of the whole blocks inside the chunk
    tail_values: np.ndarray  # (Q, t): samples after the last block boundary
    tail_include: np.ndarray
    sub: np.ndarray  # (len(SAMPLE_FIELDS), k): the subsample's rows

    def to_arrays(self):
        d = {k: getattr(self, k) for k in ("counts", "head_values", "head_include", "blocks", "tail_values",
                                           "tail_include", "sub")}
        d["range"] = np.array([self.start, self.stop, int(self.head_closes)], dtype=np.int64)
        if self.sweep is not None:
            d["sweep"] = self.sweep
        return d

    @classmethod
    def from_arrays(cls, a):
        start, stop, closes = (int(x) for x in a["range"])
        return cls(start, stop, np.asarray(a["counts"], dtype=np.int64),
                   np.asarray(a["sweep"], dtype=np.int64) if "sweep" in a else None,
                   a["head_values"], a["head_include"].astype(bool), bool(closes), a["blocks"],
                   a["tail_values"], a["tail_include"].astype(bool), a["sub"])


def chunk_stats(matrix, model, start, stride, p_m_s, grid=None) -> ChunkStats:
    """Statistics of the samples ``start..`` whose engine rows are ``matrix``
    (len(ENGINE_FIELDS), n); the moment blocks are read from it in place
    (:func:`safesep.engine.moments.row_block_states`)."""
    rows = rows_dict(matrix)
    size = int(np.shape(rows["ada_e2"])[0])
    stop = start + size
    th = model.thresholds()
    counts = np.array([np.count_nonzero(f) for f in event_flags(rows, th)], dtype=np.int64)
    sweep = None
    if grid is not None:
        by_event = sweep_counts(rows, p_m_s, th, grid)
        sweep = np.stack([by_event[e] for e in SWEEP_EVENTS])
    qv = quantity_values(rows, model.ada_band_m)

    def stacked(a, b):  # the quantities' values and inclusion of samples a..b-1 (of this chunk)
        if b <= a:
            return np.empty((_N_Q, 0)), np.empty((_N_Q, 0), dtype=bool)
        return (np.stack([np.asarray(qv[q][0], dtype=float)[a:b] for q in QUANTITIES]),
                np.stack([np.ones(b - a, dtype=bool) if qv[q][1] is None else qv[q][1][a:b] for q in QUANTITIES]))

    b = MOMENT_BLOCK
    first_boundary = -(-start // b) * b
    head_end = min(stop, first_boundary)
    tail_start = max(head_end, (stop // b) * b)
    bounds = np.arange(head_end, tail_start + 1, b, dtype=np.int64) - start
    blocks = np.empty((_N_Q, max(0, bounds.size - 1), 6))
    if bounds.size > 1:
        row_block_states(matrix, model.ada_band_m, bounds, blocks)
    h, t = head_end - start, tail_start - start
    head, tail = stacked(0, h), stacked(t, size)
    first = -(-start // stride) * stride - start
    sub = np.stack([np.asarray(rows[f], dtype=float)[first::stride] for f in SAMPLE_FIELDS])
    return ChunkStats(start, stop, counts, sweep, head[0], head[1], head_end % b == 0, blocks, tail[0], tail[1], sub)


#: Samples per piece of a chunk with the counter streams (a multiple of the moment block; the
#: default chunk, 65536, is one piece). Each piece's statistics are some fifty numpy calls whose
#: Python part holds the GIL, a worker thread's serial part: at 16384 a 10^7-sample run made 611
#: pieces, now 153 (its rows, 17 x 8 bytes a sample, 8.9 MB, stay in the shared L3 cache from the
#: kernel to the statistics; the same bits for any piece, test_montecarlo).
COUNTER_PIECE = 65536


def _engine_rows(engine, model, disp, p_m_s):
    """Rows ``(len(ENGINE_FIELDS), n)`` of one engine: "compiled", "numpy", or any callable
    ``engine(model, dispersions, p_m_s)`` with that contract (a future engine; for worker
    processes or Dask it must be a module-level function)."""
    if engine == "numpy":
        from .reference import simulate_rows
    elif engine == "compiled":
        from .kernel import simulate_rows
    else:
        simulate_rows = engine
    rows = simulate_rows(model, disp, p_m_s)
    if np.shape(rows) != (len(ENGINE_FIELDS), disp.f1.size):
        raise LayoutError(f"engine {engine!r}: rows of shape {np.shape(rows)}, not "
                          f"({len(ENGINE_FIELDS)}, {disp.f1.size}) (outcomes.ENGINE_FIELDS by samples)")
    return rows


def _concat(parts):
    """One chunk's statistics from those of its consecutive pieces (interior piece
    boundaries are RNG block boundaries, hence moment block boundaries)."""
    if len(parts) == 1:
        return parts[0]
    first, last = parts[0], parts[-1]
    return ChunkStats(first.start, last.stop, sum(p.counts for p in parts),
                      None if first.sweep is None else sum(p.sweep for p in parts),
                      first.head_values, first.head_include, first.head_closes,
                      np.concatenate([p.blocks for p in parts], axis=1), last.tail_values, last.tail_include,
                      np.concatenate([p.sub for p in parts], axis=1))


def run_chunk(model: Model, seed, start, stop, p_m_s, grid=None, keep_samples=False, stride=1,
              engine="compiled", params=None):
    """Simulate samples ``start..stop-1``: their :class:`ChunkStats` and, if asked, their
    per-sample rows (field -> array). ``stride`` selects the deterministic subsample.
    ``params``: :func:`run_params` of the same run, made once for all its chunks."""
    pieces, kept = [], []
    fused = engine == "compiled" and model.rng == "counter"  # the kernel draws its own dispersions
    if fused:
        from .kernel import simulate_rows_counter

        params = run_params(model, seed, p_m_s, engine) if params is None else params
    piece = COUNTER_PIECE if model.rng == "counter" else RNG_BLOCK
    b = start
    while b < stop:  # aligned pieces (moment-block multiples) whose rows stay in cache
        e = min(stop, (b // piece + 1) * piece)
        if fused:
            matrix = simulate_rows_counter(model, seed, b, e, p_m_s, params)
        else:
            matrix = _engine_rows(engine, model, draw_dispersions(model, seed, b, e), p_m_s)
        pieces.append(chunk_stats(matrix, model, b, stride, abs(float(p_m_s)), grid))
        if keep_samples:  # every field, the p slopes included (each sample's outcomes at any p)
            kept.append(np.asarray(matrix, dtype=float))
        b = e
    samples = dict(zip(ENGINE_FIELDS, np.concatenate(kept, axis=1))) if keep_samples else None
    return _concat(pieces), samples


def run_params(model: Model, seed, p_m_s, engine="compiled"):
    """What every chunk of a run (``model``, ``seed``, |p| = ``p_m_s``) passes to the compiled
    counter kernel (:func:`safesep.engine.kernel.counter_params`: the propagation between the
    epochs, the impulses, the streams' keys), made once per run rather than once per chunk (in
    a worker thread it held the GIL); None for the other engines.

    >>> from safesep.engine.model import Model
    >>> run_params(Model.from_mission(), 1, 0.055)[1].tolist()
    [1, 1, 1, 1, 1]
    """
    if engine != "compiled" or model.rng != "counter":
        return None
    from .kernel import counter_params

    return counter_params(model, seed, p_m_s)


def _task(args):
    return run_chunk(*args)


def chunk_ranges(samples, chunk_size):
    """The sample ranges ``[(start, stop), ...]`` of a run of ``samples`` in chunks of ``chunk_size``.

    >>> chunk_ranges(2500, 1024)
    [(0, 1024), (1024, 2048), (2048, 2500)]
    """
    return [(a, min(samples, a + chunk_size)) for a in range(0, samples, chunk_size)]


class InOrder:
    """Takes chunk results in chunk order as they arrive (``take(result)``; those that finish
    ahead of an earlier chunk wait): a merge that concatenates gives the same bits whatever the
    workers and the executor. Memory holds only the chunks that finished early."""

    def __init__(self, take=None):
        self._take_fn = take
        self.next = 0
        self.pending = {}

    def _take(self, result):
        self._take_fn(result)

    def _drain(self):
        while self.next in self.pending:
            self._take(self.pending.pop(self.next))
            self.next += 1

    def add(self, i, result):
        self.pending[i] = result
        self._drain()

    def check_complete(self, count):
        """Take what is left; a RuntimeError if a chunk of the ``count`` is missing."""
        self._drain()
        if self.next != count:
            raise RuntimeError(f"chunk {self.next} of {count} is missing")


class OrderedMerge(InOrder):
    """Merges chunk statistics in chunk order as they arrive; memory holds only the chunks
    that finished ahead of an earlier one. With ``subsample_size`` (the run's subsample, its
    samples known up front) each chunk's share is copied into place as it is merged, while
    the workers compute, rather than all at the end."""

    def __init__(self, subsample_size=None):
        super().__init__()
        self.counts = np.zeros(len(EVENTS), dtype=np.int64)
        self.sweep = None
        self.moments = empty_states((_N_Q,))
        self.carry = []
        self.subs = []
        self.sub = None if subsample_size is None else np.empty((len(SAMPLE_FIELDS), int(subsample_size)))
        self.sub_filled = 0
        self.samples = 0

    def _close_carry(self):
        if self.carry:
            v = np.concatenate([c[0] for c in self.carry], axis=1)
            inc = np.concatenate([c[1] for c in self.carry], axis=1)
            st = np.empty((_N_Q, 1, 6))
            block_states(v, inc, np.array([0, v.shape[1]], dtype=np.int64), st)
            chan_merge_into(self.moments, st)
            self.carry = []

    def _take(self, st: ChunkStats):
        self.samples += st.stop - st.start
        self.counts += st.counts
        if st.sweep is not None:
            self.sweep = st.sweep.copy() if self.sweep is None else self.sweep + st.sweep
        if st.head_values.shape[1]:
            self.carry.append((st.head_values, st.head_include))
        if st.head_closes:
            self._close_carry()
        chan_merge_into(self.moments, st.blocks)
        if st.tail_values.shape[1]:
            self.carry.append((st.tail_values, st.tail_include))
        if self.sub is None:
            self.subs.append(st.sub)
        else:
            k = st.sub.shape[1]
            self.sub[:, self.sub_filled:self.sub_filled + k] = st.sub
            self.sub_filled += k

    def finish(self, count):
        """Close the last block; returns (samples, counts, sweep, moments, subsample)."""
        self.check_complete(count)
        self._close_carry()
        if self.sub is not None:
            if self.sub_filled != self.sub.shape[1]:
                raise RuntimeError(f"subsample of {self.sub_filled} samples, not {self.sub.shape[1]}")
            sub = self.sub
        else:
            sub = np.concatenate(self.subs, axis=1) if self.subs else np.zeros((len(SAMPLE_FIELDS), 0))
        return self.samples, self.counts, self.sweep, self.moments, sub


def write_atomic(path, write):
    """Write ``path`` whole or not at all: ``write(file)`` into a temporary file next to it,
    fsync, rename over ``path``, fsync the folder."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}{TMP_SUFFIX}")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def save_chunk(path, st: ChunkStats, fingerprint):
    """Save ``st`` atomically, tagged with the run's ``fingerprint``."""
    write_atomic(path, lambda f: np.savez(f, fingerprint=np.array(fingerprint), **st.to_arrays()))


def load_chunk(path, start, stop, fingerprint):
    """The chunk saved at ``path`` if it is whole, of the run ``fingerprint`` and of
    samples start..stop-1, else None (with a note on stderr)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        if str(arrays.pop("fingerprint", "")) != fingerprint:
            raise ValueError("of another run")
        st = ChunkStats.from_arrays(arrays)
        if (st.start, st.stop) != (start, stop) or st.counts.shape != (len(EVENTS),):
            raise ValueError("of another range")
        return st
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        print(f"safesep: checkpoint {path} is unreadable ({type(exc).__name__}): computing it again",
              file=sys.stderr)
        return None


def read_manifest(path):
    """The manifest's dict, or None if it is missing or unreadable (note on stderr)."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        d = json.loads(path.read_text())
        if not isinstance(d, dict):
            raise ValueError("not an object")
        return d
    except (OSError, ValueError) as exc:
        print(f"safesep: checkpoint manifest {path} is unreadable ({type(exc).__name__}): writing it again",
              file=sys.stderr)
        return None
