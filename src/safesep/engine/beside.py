"""Work computed beside the caller in a second process (issue 31): a report's sections that run
on one core (numpy without threads) are computed in a forked child while the parent computes
the sections that leave a core half idle (the design chart's Python, the failure modes), and
each result comes back pickled, with the child's wall and CPU time of it.

The child is forked, not spawned: it starts with everything the parent computed once (the
study: its design, model and draws) and imports nothing again; it writes no file and takes no
input. Its results are the parent's own functions' results, computed the same way (the same
bits; a task that depends on what another task computed first gets it in either process only if
that one ran before the fork). A task's exception is raised again in the parent when the caller
asks for that task's result (its traceback's text kept in the message where the exception does
not pickle); a child that dies is a ``RuntimeError`` there. When the parent fails, the child is
killed and waited for; when the parent is killed, the child dies with it (Linux). Without a second core, or where ``fork`` is not available, the tasks run
in the caller's process when their results are asked for (the same results).

>>> with Beside({"a": lambda: 6 * 7, "b": lambda: "b"}) as side:
...     side.result("a"), side.result("b")[0]
(42, 'b')
>>> sorted(side.timing("a"))
['cpu_s', 'wall_s']
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import time
import traceback

__all__ = ["Beside", "second_core"]


def second_core():
    """Whether this process may use a second core (its affinity) and fork a child."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return cores >= 2 and "fork" in mp.get_all_start_methods()


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    value = fn()
    return value, {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}


def _die_with(parent_pid):
    """The child killed when its parent dies, even by SIGKILL (Linux's PR_SET_PDEATHSIG): no work
    goes on for a command that has ended."""
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the pipe's end stops it at its next result
        return
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)


def _child(conn, tasks, parent_pid):
    """The forked child: each task in turn, its result (or error) sent as it ends."""
    _die_with(parent_pid)
    for key, fn in tasks.items():
        try:
            value, timing = _timed(fn)
            payload = pickle.dumps(("ok", key, value, timing), pickle.HIGHEST_PROTOCOL)
        except BaseException as exc:  # noqa: BLE001 -- every failure goes to the parent
            text = "".join(traceback.format_exception(exc))
            try:
                payload = pickle.dumps(("error", key, exc, text), pickle.HIGHEST_PROTOCOL)
                pickle.loads(payload)
            except Exception:  # noqa: BLE001 -- an exception that does not pickle: its text
                payload = pickle.dumps(("error", key, None, text), pickle.HIGHEST_PROTOCOL)
        conn.send_bytes(payload)
    conn.close()


class Beside:
    """The tasks ``{key: fn}`` (each ``fn()`` a callable without arguments, its result
    picklable) computed in a forked child in their order, from ``with`` on (module docstring);
    :meth:`result` gives each (waiting for it), :meth:`timing` its wall and CPU time [s] where it
    ran. ``enabled=False`` (or no second core): each computed by :meth:`result` in this process."""

    def __init__(self, tasks, enabled=None):
        self.tasks = dict(tasks)
        self.enabled = second_core() if enabled is None else bool(enabled) and second_core()
        self._proc = None
        self._conn = None
        self._done = {}
        self._timing = {}
        self.beside = False  # whether the tasks ran in the child

    def __enter__(self):
        if self.enabled and self.tasks:
            ctx = mp.get_context("fork")
            parent, child = ctx.Pipe(duplex=False)
            self._proc = ctx.Process(target=_child, args=(child, self.tasks, os.getpid()), daemon=True,
                                     name="safesep-beside")
            self._proc.start()
            child.close()
            self._conn, self.beside = parent, True
        return self

    def __exit__(self, exc_type, exc, tb):
        if self._proc is not None:
            if exc_type is not None or len(self._done) < len(self.tasks):
                self._proc.kill()  # the caller failed or needs no more: nothing left to wait for
            self._proc.join()
            self._conn.close()
            self._proc = None
        return False

    def result(self, key):
        """The result of task ``key``: its exception raised here if it failed."""
        if key not in self._done:
            if self._proc is None:
                value, self._timing[key] = _timed(self.tasks[key])
                self._done[key] = ("ok", value)
            while key not in self._done:
                self._receive()
        status, value = self._done[key]
        if status == "error":
            exc, text = value
            if exc is not None:
                raise exc
            raise RuntimeError(f"{key} (computed beside): {text.strip().splitlines()[-1]}\n{text}")
        return value

    def timing(self, key):
        """``{"wall_s", "cpu_s"}`` of task ``key`` (after its :meth:`result`), in the process it ran in."""
        return dict(self._timing[key])

    def _receive(self):
        try:
            status, key, value, extra = pickle.loads(self._conn.recv_bytes())
        except EOFError:
            self._proc.join(1.0)
            code = self._proc.exitcode
            raise RuntimeError(f"the process computing {', '.join(k for k in self.tasks if k not in self._done)} "
                               f"beside stopped (exit status {code})") from None
        if status == "ok":
            self._done[key], self._timing[key] = ("ok", value), extra
        else:
            self._done[key] = ("error", (value, extra))
