"""Progress on a terminal: a tqdm bar of a command's steps (each step's name shown while it
runs), and nothing at all off a terminal (pipes, files, tests), where tqdm is not even
imported; and the time of each step (:class:`SectionTimes`, issue 31), on a terminal or not.

>>> with SectionTimes() as times:
...     steps = Steps(3, enabled=False, times=times)   # off a terminal: no bar, the steps still timed
...     steps("design"); steps("Monte Carlo")
...     with section("figures"):   # a part of the current step, timed on its own
...         pass
...     steps.close()
>>> list(times.to_dict()["sections"])
['design', 'Monte Carlo', 'figures']
"""

from __future__ import annotations

import contextlib
import contextvars
import sys
import time

__all__ = ["Steps", "on_terminal", "SectionTimes", "section", "current_times"]

#: The times of the command that runs (None: nothing is timed; :func:`section` does nothing).
_CURRENT = contextvars.ContextVar("safesep_section_times", default=None)


class SectionTimes:
    """Wall and CPU time [s] per section of a command, each moment in exactly one section: starting
    a section (:meth:`start`) ends the one that runs, and :func:`section` times a part of it on its
    own, then returns to it (a section started twice adds up). The CPU time is the process's
    (``time.process_time``: every thread, worker threads included; worker processes not).
    Made current for :func:`section` while it is in use (``with times:``)."""

    def __init__(self):
        self._sections = {}  # name -> [wall_s, cpu_s, spells]
        self._beside = {}  # name -> (wall_s, cpu_s) of a section computed in another process
        self._current = None
        self._mark = None
        self._token = None

    def _switch(self, name):
        now = (time.perf_counter(), time.process_time())
        if self._current is not None:
            rec = self._sections[self._current]
            rec[0] += now[0] - self._mark[0]
            rec[1] += now[1] - self._mark[1]
        if name is not None:
            self._sections.setdefault(name, [0.0, 0.0, 0])[2] += 1
        self._current, self._mark = name, now

    def start(self, name):
        """End the section that runs and start ``name``."""
        self._switch(name)

    def stop(self):
        """End the section that runs."""
        self._switch(None)

    def add(self, name, wall_s, cpu_s):
        """A section computed beside these in another process (:class:`safesep.engine.beside.Beside`),
        with its own wall and CPU time [s]: its CPU time counts in the sum, its wall time (spent
        while these ran) does not."""
        self._beside[name] = (float(wall_s), float(cpu_s))

    @contextlib.contextmanager
    def part(self, name):
        """Time the block as the section ``name``, then go on with the one that ran before it."""
        before = self._current
        self._switch(name)
        try:
            yield
        finally:
            self._switch(before)

    def __enter__(self):
        self._token = _CURRENT.set(self)
        return self

    def __exit__(self, *exc):
        _CURRENT.reset(self._token)
        return False

    def to_dict(self):
        """``{"sections": {name: {"wall_s", "cpu_s"}}, "wall_s", "cpu_s"}``: the sections in the order
        they first started, and their sums (a section that still runs counts up to now); then the
        sections computed beside (:meth:`add`, ``"beside": true``), their CPU time in the sum."""
        if self._current is not None:
            self._switch(self._current)
        out = {name: {"wall_s": w, "cpu_s": c} for name, (w, c, _) in self._sections.items()}
        wall, cpu = sum(v["wall_s"] for v in out.values()), sum(v["cpu_s"] for v in out.values())
        for name, (w, c) in self._beside.items():
            out[name] = {"wall_s": w, "cpu_s": c, "beside": True}
            cpu += c
        return {"sections": out, "wall_s": wall, "cpu_s": cpu}


def section(name):
    """A context manager timing its block as the section ``name`` of the current
    :class:`SectionTimes`; nothing when none is current (the library, tests)."""
    times = _CURRENT.get()
    return contextlib.nullcontext() if times is None else times.part(name)


def current_times():
    """The current :class:`SectionTimes` (``with times:``), or None."""
    return _CURRENT.get()


def on_terminal():
    """Whether stderr is a terminal (progress is shown only there)."""
    return sys.stderr.isatty()


class Steps:
    """A bar of ``total`` steps on stderr; calling it with a step's name ends the previous step
    and starts this one (and so in ``times``, a :class:`SectionTimes`, if given). ``enabled=None``:
    shown when stderr is a terminal."""

    def __init__(self, total, enabled=None, desc="safesep", times=None):
        self.bar = None
        self.desc = desc
        self.started = False
        self.times = times
        if enabled if enabled is not None else on_terminal():
            from tqdm import tqdm  # only on a terminal (start-up time of the quick commands)

            self.bar = tqdm(total=total, unit="step", file=sys.stderr, leave=False, position=0,
                            bar_format="{desc}: {n_fmt}/{total_fmt} steps |{bar}| {elapsed}")

    def __call__(self, text):
        if self.times is not None:
            self.times.start(text)
        if self.bar is None:
            return
        if self.started:
            self.bar.update(1)
        self.started = True
        self.bar.set_description_str(f"{self.desc}: {text}")
        self.bar.refresh()

    def close(self):
        if self.times is not None:
            self.times.stop()
        if self.bar is not None:
            if self.started:
                self.bar.update(1)
            self.bar.close()
            self.bar = None
