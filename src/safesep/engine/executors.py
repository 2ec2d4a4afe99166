"""Where the chunks run: in this process, in local threads (the default: the compiled
kernel, the random draws and the statistics release the GIL, and every thread shares the
kernel already loaded), in local processes, or on a Dask cluster, through one bounded-window submit loop (memory stays bounded: at most
``window`` chunks are in flight or finished ahead of the merge).

Local worker processes ignore Ctrl-C (the parent reports it once) and die with their
parent (Linux ``PR_SET_PDEATHSIG``), so a killed run leaves no worker behind.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import signal
import sys

from ..errors import InputError

__all__ = ["run_tasks", "check_scheduler", "SCHEDULER_TIMEOUT_S"]

#: Seconds to wait for a Dask scheduler to answer.
SCHEDULER_TIMEOUT_S = 5.0


def _worker_init(parent_pid):
    """In each worker: die with the parent, leave Ctrl-C to it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent_pid:  # the parent died before the line above
        os._exit(1)


def _window_loop(submit, wait_first, order, window, finish):
    """Submit ``order`` keeping at most ``window`` in flight; ``finish(i, result)`` each."""
    pending = {}
    it = iter(order)

    def top_up():
        while len(pending) < window:
            i = next(it, None)
            if i is None:
                return
            pending[submit(i)] = i

    top_up()
    while pending:
        for fut in wait_first(list(pending)):
            finish(pending.pop(fut), fut.result())
        top_up()


class _DeferredInterrupt:
    """Ctrl-C noted by a handler and raised by the submit loop between two waits.

    A KeyboardInterrupt raised at any bytecode can land inside the process pool's own pipe
    writes (``pool.submit`` wakes the pool's manager thread through a pipe): half a message
    left there blocks that thread for ever, and Python's exit joins it. Here the signal only
    sets a flag; the loop raises at a point where no pool call is running. Outside the main
    thread (where signal handlers cannot be set) Ctrl-C keeps its default behaviour.
    """

    def __init__(self):
        self.hit = False
        self._old = None

    def __enter__(self):
        import threading

        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._note)
        return self

    def _note(self, signum, frame):
        self.hit = True

    def check(self):
        if self.hit:
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


#: Seconds between two looks at a deferred Ctrl-C while the workers compute.
_POLL_S = 0.1


def _local(pool, fn, tasks, finish, window, masked=False):
    if not masked:
        def submit(i):
            return pool.submit(fn, tasks[i])

        def wait_first(futs):
            return cf.wait(futs, return_when=cf.FIRST_COMPLETED).done

        _window_loop(submit, wait_first, list(tasks), window, finish)
        return

    with _DeferredInterrupt() as ctrl_c:
        def submit(i):
            ctrl_c.check()
            # A worker spawned here inherits Ctrl-C blocked: none prints a traceback.
            old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            try:
                return pool.submit(fn, tasks[i])
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)

        def wait_first(futs):
            while True:
                ctrl_c.check()
                done = cf.wait(futs, timeout=_POLL_S, return_when=cf.FIRST_COMPLETED).done
                if done:
                    return done

        _window_loop(submit, wait_first, list(tasks), window, finish)
        ctrl_c.check()


def _processes(workers, fn, tasks, finish):
    import multiprocessing as mp

    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                  initializer=_worker_init, initargs=(os.getpid(),))
    try:
        _local(pool, fn, tasks, finish, 2 * workers, masked=True)
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(5.0)
        # A worker terminated while sending a result leaves half a message in the result pipe:
        # the pool's manager thread then waits for the rest forever, and so does the exit.
        # With every worker gone, closing our own writing end makes that read end (EOF), which
        # the manager thread takes for a broken pool, and it ends.
        writer = getattr(getattr(pool, "_result_queue", None), "_writer", None)
        if writer is not None:
            writer.close()
        manager = getattr(pool, "_executor_manager_thread", None)  # shutdown() forgets it
        pool.shutdown(wait=False, cancel_futures=True)
        # Let the manager thread see the broken pool and close its pipes now: Python's exit hook
        # for process pools (CPython 3.11) writes to that pipe without the pool's lock, and a
        # close racing with it prints a traceback at exit.
        if manager is not None:
            manager.join(10.0)
        raise
    pool.shutdown(wait=True)


def _dask_client(scheduler):
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("--scheduler", scheduler, "-",
                         "usable only with the 'distributed' extra installed (pip install safesep[distributed])") from None
    if not isinstance(scheduler, str):
        return scheduler, False
    from distributed.comm import parse_address

    try:
        proto, loc = parse_address(scheduler, strict=True)
        if not loc or ":" not in loc:
            raise ValueError("no port")
    except ValueError:
        raise InputError("--scheduler", scheduler, "-", "a Dask scheduler address such as tcp://host:8786") from None
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S), True
    except (OSError, TimeoutError):
        raise InputError("--scheduler", scheduler, "-",
                         f"a Dask scheduler that answers (none did within {SCHEDULER_TIMEOUT_S:g} s)") from None


def _dask(scheduler, fn, tasks, finish):
    from distributed import wait

    client, own = _dask_client(scheduler)
    try:
        window = max(4, 2 * sum(client.nthreads().values()))

        def wait_first(futs):
            return wait(futs, return_when="FIRST_COMPLETED").done

        _window_loop(lambda i: client.submit(fn, tasks[i], pure=False), wait_first, list(tasks), window, finish)
    finally:
        if own:
            client.close()


def run_tasks(fn, tasks, finish, workers=1, scheduler=None, executor="threads"):
    """Run ``fn(tasks[i])`` for every ``i`` and call ``finish(i, result)`` in this process
    as each completes. ``scheduler`` (a Dask address or client) wins over ``workers``;
    ``executor`` is "threads" or "processes" for ``workers`` > 1."""
    if scheduler is not None:
        return _dask(scheduler, fn, tasks, finish)
    if workers <= 1 or len(tasks) <= 1:
        for i, t in tasks.items():
            finish(i, fn(t))
        return None
    if executor == "threads":
        from threadpoolctl import threadpool_limits

        pool = cf.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="safesep")
        # one BLAS thread per worker thread: the workers already fill the cores (OpenBLAS's own
        # threads beside them spin: the expansion's products took 2.3x the CPU, benchmarks/bench_nonlinear.py)
        with threadpool_limits(limits=1, user_api="blas"):
            try:
                _local(pool, fn, tasks, finish, 2 * workers)
            except BaseException:  # Ctrl-C or an error: drop the queued chunks, let running ones end
                pool.shutdown(wait=True, cancel_futures=True)
                raise
            pool.shutdown(wait=True)
        return None
    return _processes(workers, fn, tasks, finish)


def check_scheduler(scheduler):
    """Check a Dask scheduler address up front (InputError if unusable); returns nothing."""
    if isinstance(scheduler, str):
        client, own = _dask_client(scheduler)
        if own:
            client.close()
