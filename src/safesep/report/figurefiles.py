"""The figure files of a report, ``figures/STEM.png`` and ``figures/STEM.svg``, rendered in up
to :data:`RENDER_PROCESSES` processes (issue 31): matplotlib draws on one core, and the report's
twenty figures cost some 12 s of drawing. The parent keeps a share and a spawned worker draws the
rest (each figure pickled: the same artists, so the same bytes as drawn in the parent; tests
compare them). The worker is started when the report begins (:meth:`FigureFiles.start`), so that
its imports (numpy, matplotlib) are done by the time the figures are written; each figure is
assigned by its size (artists), the largest first, to the process with the least work.

A failure in the worker (a full disk, a killed process) is raised in the parent, and the parent
waits for the worker to stop before it raises anything: no file is written into a folder after
its writer has given up (the command's folder is then removed whole, :mod:`safesep.io.outdir`).

>>> from matplotlib.figure import Figure
>>> import tempfile
>>> fig = Figure(figsize=(2.0, 1.0)); _ = fig.add_subplot().plot([0, 1], [1, 0])
>>> with tempfile.TemporaryDirectory() as d, FigureFiles(d, processes=1) as files:
...     png = files.write({"f": fig})["f"]
>>> png[:4] == b"\\x89PNG"
True
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path

from .figurestyle import save_figure

__all__ = ["FigureFiles", "RENDER_PROCESSES", "render_share"]

#: Processes that draw a report's figures at most (the parent and one worker): the machine's
#: cores, at most two (the figures of one report keep two busy; a third gains little).
RENDER_PROCESSES = 2


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _worker_init():
    """The worker leaves Ctrl-C to the parent (which stops it), instead of a traceback of its own."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _warm():
    """The worker's first task: the imports of drawing (done while the parent computes)."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.backends.backend_svg  # noqa: F401

    return os.getpid()


def render_share(folder, pickled):
    """Draw the pickled figures ``[(stem, bytes)]`` into ``folder`` (the worker's task): a list of
    ``(stem, PNG bytes)``."""
    out = []
    for stem, blob in pickled:
        out.append((stem, save_figure(pickle.loads(blob), str(Path(folder) / stem))))
    return out


def _cost(fig):
    """A figure's drawing cost, in artists (the time of a draw grows with them)."""
    return len(fig.findobj())


class FigureFiles:
    """Writes figures' PNG and SVG files into ``folder`` (:func:`safesep.report.figurestyle.save_figure`)
    in ``processes`` processes (default :data:`RENDER_PROCESSES`, at most the cores; 1: all in
    this one). Use as a context manager: leaving it stops the worker, whatever happened."""

    def __init__(self, folder, processes=None):
        self.folder = Path(folder)
        self.processes = max(1, min(int(RENDER_PROCESSES if processes is None else processes), _cores()))
        self._pool = None
        self._warm = None

    def start(self):
        """Start the worker (if any) and its imports now; returns self."""
        if self.processes > 1 and self._pool is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn, not fork: the parent runs thread pools (heyoka, numba) that a fork would copy mid-flight
            self._pool = ProcessPoolExecutor(max_workers=self.processes - 1, initializer=_worker_init,
                                             mp_context=multiprocessing.get_context("spawn"))
            self._warm = self._pool.submit(_warm)
        return self

    def write(self, figures):
        """Write every figure of ``figures`` (stem -> Figure) as ``STEM.png`` and ``STEM.svg``;
        returns stem -> PNG bytes, in the order of ``figures``."""
        self.folder.mkdir(exist_ok=True)
        self.start()
        if self._pool is None or len(figures) < 2:
            return {stem: save_figure(fig, str(self.folder / stem)) for stem, fig in figures.items()}
        mine, theirs = self._split(figures)
        futures = [self._pool.submit(render_share, str(self.folder),
                                     [(stem, pickle.dumps(figures[stem], pickle.HIGHEST_PROTOCOL)) for stem in share])
                   for share in theirs if share]
        images = {stem: save_figure(figures[stem], str(self.folder / stem)) for stem in mine}
        for f in futures:
            images.update(f.result())
        return {stem: images[stem] for stem in figures}

    def _split(self, figures):
        """(the parent's stems, [each worker's stems]): the largest figure first to the least loaded."""
        loads = [[0, []] for _ in range(self.processes)]
        costs = {stem: _cost(fig) for stem, fig in figures.items()}
        for stem in sorted(figures, key=lambda s: (-costs[s], s)):
            least = min(range(self.processes), key=lambda k: (loads[k][0], k))
            loads[least][0] += costs[stem]
            loads[least][1].append(stem)
        return loads[0][1], [share for _, share in loads[1:]]

    def close(self):
        """Stop the worker: pending work is cancelled, the running task is waited for."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
