"""The figure files of a report, ``figures/STEM.png`` and ``figures/STEM.svg``, drawn in two
processes (issue 31): matplotlib draws on one core, and the report's twenty figures cost some
12 s of drawing. The parent keeps a share and a worker process draws the rest: each figure
pickled (the same artists), sent over a pipe, drawn, its PNG bytes sent back. The worker is a
plain ``python -c`` child (:func:`serve`), not a multiprocessing one, so that it never imports
the caller's main script again (a script without ``if __name__ == "__main__"`` would run twice),
and it is started when the report begins (:meth:`FigureFiles.start`), so that its imports
(numpy, matplotlib) are done by the time the figures are written; the figures made first (the
report's own, before its sections, then each section's as it ends) are sent to it at once
(:meth:`FigureFiles.submit`) and drawn while the sections compute; the others the parent draws
meanwhile (where none were sent ahead, they are assigned by their size (artists), the largest
first, to the process with the least work): the same figures give the same split, so the same
files. (matplotlib's layout carries the last bits of what a process
drew before into an SVG's clip-path ids: a figure's SVG drawn after other figures may differ from
one drawn alone in those ids; its PNG does not.)

A failure in the worker (a full disk, a figure that fails to draw) is raised in the parent; if
the parent fails, the worker is killed and waited for before the error goes on: no file is
written into a folder after its writer has given up (the command's folder is then removed whole,
:mod:`safesep.io.outdir`).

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
import struct
import subprocess
import sys
from pathlib import Path

from .figurestyle import save_figure

__all__ = ["FigureFiles", "RENDER_PROCESSES", "render_share", "serve"]

#: Processes that draw a report's figures at most (the parent and one worker): the figures of
#: one report keep two busy; fewer where the machine has fewer cores.
RENDER_PROCESSES = 2

#: The worker's time to draw a figure against the parent's (measured on the demo's report: 6.9 s
#: against 5.6 s for shares of the same size): the parent built the figures, so their text's
#: metrics and mathtext are in its caches, and the worker unpickles them first.
WORKER_SLOWDOWN = 1.23

_FRAME = struct.Struct("<Q")


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _send(stream, obj):
    blob = pickle.dumps(obj, pickle.HIGHEST_PROTOCOL)
    stream.write(_FRAME.pack(len(blob)))
    stream.write(blob)
    stream.flush()


def _receive(stream):
    head = stream.read(_FRAME.size)
    if len(head) < _FRAME.size:
        raise EOFError("the other end closed the pipe")
    size = _FRAME.unpack(head)[0]
    blob = stream.read(size)
    if len(blob) < size:
        raise EOFError("the other end closed the pipe")
    return pickle.loads(blob)


def render_share(folder, pickled, with_bytes=True):
    """Draw the pickled figures ``[(stem, bytes)]`` into ``folder`` (the worker's task): a list of
    ``(stem, PNG bytes)`` (``with_bytes=False``: ``(stem, None)``, the PNG read from its file)."""
    out = []
    for stem, blob in pickled:
        png = save_figure(pickle.loads(blob), str(Path(folder) / stem))
        out.append((stem, png if with_bytes else None))
    return out


def _warm_up():
    """The worker's first drawing, before any work (while the parent computes): the imports of
    drawing, the fonts, the mathtext parser and both backends' first use (0.5 s the first figure of
    a fresh process would pay on the report's time)."""
    import io

    from matplotlib.figure import Figure

    fig = Figure(figsize=(2.0, 1.5), layout="constrained")
    ax = fig.add_subplot()
    ax.semilogy([0.0, 1.0], [1.0, 10.0], label=r"$a\delta\lambda$ [m]")
    ax.hexbin([0.0, 0.5, 1.0], [1.0, 2.0, 3.0], gridsize=4)
    ax.legend()
    fig.suptitle("warm-up")
    save_figure(fig, None, io.BytesIO(), io.BytesIO())


def serve():
    """The worker's loop: read ``(folder, share)`` from stdin, draw it (:func:`render_share`),
    write ``("ok", [(stem, PNG bytes)])`` or ``("error", exception)`` to stdout; stop at the end
    of stdin. Ctrl-C is left to the parent, which stops the worker."""
    import signal

    import queue
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # nothing printed while drawing may enter the channel
    shares = queue.Queue()

    def read():  # the pipe drained at once: the parent's sends never wait for a drawing
        while True:
            try:
                shares.put(_receive(inp))
            except EOFError:
                shares.put(None)
                return

    threading.Thread(target=read, daemon=True).start()
    _warm_up()
    while True:
        got = shares.get()
        if got is None:
            return
        folder, share, with_bytes = got
        try:
            answer = ("ok", render_share(folder, share, with_bytes))
        except Exception as exc:  # the parent raises it
            answer = ("error", exc)
        try:
            _send(out, answer)
        except (pickle.PicklingError, TypeError, AttributeError):  # an exception that does not pickle
            _send(out, ("error", RuntimeError(f"the figure worker failed: {answer[1]!r}")))


#: A figure's drawing cost besides its artists', in artists (measured: 0.1 s a figure, 0.9 ms an artist).
_FIGURE_COST = 120


def _cost(fig):
    """A figure's drawing cost, in artists (the time of a draw grows with them)."""
    return _FIGURE_COST + len(fig.findobj())


class FigureFiles:
    """Writes figures' PNG and SVG files into ``folder`` (:func:`safesep.report.figurestyle.save_figure`)
    in ``processes`` processes (default :data:`RENDER_PROCESSES`, at most the cores and two; 1:
    all in this one). Use as a context manager: leaving it stops the worker, whatever happened."""

    def __init__(self, folder, processes=None):
        self.folder = Path(folder)
        self.processes = max(1, min(int(RENDER_PROCESSES if processes is None else processes), _cores(), 2))
        self._proc = None
        self._busy = False
        self._ahead = []  # shares sent ahead (:meth:`submit`), their answers not read yet

    def start(self):
        """Start the worker (if any) and its imports now; returns self."""
        if self.processes > 1 and self._proc is None:
            import safesep

            root = str(Path(safesep.__file__).resolve().parent.parent)  # this safesep, whatever the path
            env = dict(os.environ, PYTHONPATH=os.pathsep.join([root] + [p for p in [os.environ.get("PYTHONPATH")]
                                                                         if p]))
            self._proc = subprocess.Popen([sys.executable, "-c", "from safesep.report.figurefiles import serve; serve()"],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        return self

    def worker_pid(self):
        """The worker's process id (None without one)."""
        return None if self._proc is None else self._proc.pid

    def submit(self, figures):
        """Send ``figures`` (stem -> Figure, final: not changed after this) to the worker now, to be
        drawn while this process computes the rest of the report; :meth:`write` collects them
        (without a worker, or with a figure that does not pickle, nothing is sent: :meth:`write`
        draws them). Any number of times before :meth:`write`: the worker draws the shares in
        order, and its short answers (the stems; the PNGs are read from their files) never fill
        the pipe."""
        self.start()
        if self._proc is None or not figures:
            return
        try:
            sent = [(stem, pickle.dumps(fig, pickle.HIGHEST_PROTOCOL)) for stem, fig in figures.items()]
        except (pickle.PicklingError, TypeError, AttributeError):  # e.g. a lambda formatter: all drawn later
            return
        self.folder.mkdir(exist_ok=True)
        self._busy = True
        _send(self._proc.stdin, (str(self.folder), sent, False))
        self._ahead.append([stem for stem, _ in sent])

    def _answer(self):
        """The worker's answer to its oldest share: stem -> PNG bytes (read from the file where the
        answer has none; its error raised here)."""
        try:
            status, payload = _receive(self._proc.stdout)
        except EOFError:
            raise RuntimeError(f"the figure worker stopped (exit status {self._proc.wait()})") from None
        if status != "ok":
            self._busy = bool(self._ahead)
            raise payload
        return {stem: (self.folder / f"{stem}.png").read_bytes() if png is None else png for stem, png in payload}

    def write(self, figures):
        """Write every figure of ``figures`` (stem -> Figure) as ``STEM.png`` and ``STEM.svg``;
        returns stem -> PNG bytes, in the order of ``figures`` (those sent ahead by :meth:`submit`
        collected from the worker)."""
        self.folder.mkdir(exist_ok=True)
        self.start()
        images = {}
        ahead = {stem for stems in self._ahead for stem in stems}
        if self._ahead:  # the worker still draws what was sent ahead: this process draws the rest meanwhile
            images.update({stem: save_figure(fig, str(self.folder / stem)) for stem, fig in figures.items()
                           if stem not in ahead})
        while self._ahead:
            self._ahead.pop(0)
            images.update(self._answer())
        self._busy = False
        rest = {stem: fig for stem, fig in figures.items() if stem not in images}
        mine, theirs = (list(rest), []) if self._proc is None or len(rest) < 2 else self._split(rest)
        sent = []
        for stem in theirs:
            try:
                sent.append((stem, pickle.dumps(rest[stem], pickle.HIGHEST_PROTOCOL)))
            except (pickle.PicklingError, TypeError, AttributeError):  # e.g. a lambda formatter: drawn here
                mine.append(stem)
        if sent:
            self._busy = True
            _send(self._proc.stdin, (str(self.folder), sent, True))
        images.update({stem: save_figure(rest[stem], str(self.folder / stem)) for stem in mine})
        if sent:
            images.update(self._answer())
            self._busy = False
        return {stem: images[stem] for stem in figures}

    def _split(self, figures):
        """(the parent's stems, the worker's): the largest figure first to the least loaded."""
        loads = [[0.0, []], [0.0, []]]
        costs = {stem: _cost(fig) for stem, fig in figures.items()}
        for stem in sorted(figures, key=lambda s: (-costs[s], s)):
            least = min((0, 1), key=lambda k: (loads[k][0], k))
            loads[least][0] += costs[stem] * (WORKER_SLOWDOWN if least else 1.0)
            loads[least][1].append(stem)
        return loads[0][1], loads[1][1]

    def close(self):
        """Stop the worker: at once (killed) if it still draws, i.e. the writing failed; waited for."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if self._busy:
            proc.kill()
        try:
            proc.stdin.close()
        except OSError:  # a pipe already broken by a dead worker
            pass
        proc.wait()
        proc.stdout.close()
        self._busy = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
