"""Work computed beside the caller in a forked child (issue 31): the same results as in the
caller's process, each failure raised in the caller, the child killed when the caller fails; the
report's sections computed beside are the sections computed in turn."""

import json
import os
import re
import threading

import pytest

import safesep.report.sections as sections
from safesep.engine.beside import Beside, second_core
from safesep.engine.progress import SectionTimes
from safesep.errors import InputError
from safesep.studies.pipeline import RunBundle
from safesep.studies.study import Study

needs_two_cores = pytest.mark.skipif(not second_core(), reason="a second core and fork")


def _tasks():
    return {"pid": os.getpid, "sum": lambda: sum(range(1000)), "text": lambda: "x" * 3}


@needs_two_cores
def test_the_tasks_run_in_a_child_and_give_what_they_give_here():
    with Beside(_tasks()) as side:
        assert side.beside
        got = {k: side.result(k) for k in ("sum", "text", "pid")}
    here = {k: fn() for k, fn in _tasks().items()}
    assert got["pid"] != here["pid"]  # computed in another process
    assert (got["sum"], got["text"]) == (here["sum"], here["text"])
    assert set(side.timing("sum")) == {"wall_s", "cpu_s"}


def test_without_the_child_each_task_runs_when_asked():
    with Beside(_tasks(), enabled=False) as side:
        assert not side.beside
        assert side.result("pid") == os.getpid()


def _bad_input():
    raise InputError("samples", -1, "-", ">= 1")


def _unpicklable():
    class Local(Exception):  # a class of a function's body does not pickle
        pass

    raise Local("deep inside")


@needs_two_cores
def test_a_tasks_error_is_raised_in_the_caller_when_it_asks_for_that_task():
    with Beside({"ok": lambda: 1, "bad": _bad_input, "odd": _unpicklable}) as side:
        assert side.result("ok") == 1
        with pytest.raises(InputError, match="samples = -1"):
            side.result("bad")
        with pytest.raises(RuntimeError, match="deep inside"):
            side.result("odd")


@needs_two_cores
def test_a_child_that_dies_is_an_error_naming_what_it_computed():
    with Beside({"first": lambda: 1, "dies": lambda: os._exit(7), "never": lambda: 2}) as side:
        assert side.result("first") == 1
        with pytest.raises(RuntimeError, match=r"dies, never beside stopped \(exit status 7\)"):
            side.result("never")


@needs_two_cores
def test_the_child_is_killed_when_the_caller_fails():
    forever = threading.Event()  # never set: the task would wait for ever
    with pytest.raises(ValueError, match="the caller failed"):
        with Beside({"wait": forever.wait}) as side:
            proc = side._proc
            raise ValueError("the caller failed")
    assert not proc.is_alive() and proc.exitcode is not None


@needs_two_cores
def test_the_sections_computed_beside_are_the_sections_computed_in_turn(monkeypatch):
    """The three sections computed beside (small sizes), against the same built in turn: the same
    data but for the seconds each step took and the CDMs' creation dates; their times recorded
    as computed beside."""
    for key in sections.SECTION_ORDER:
        if key not in sections.SECTIONS_BESIDE:  # only the ones under test
            monkeypatch.setitem(sections._SECTION_FUNCTIONS, key, lambda study, n: ({}, {}))
    bundle = RunBundle(Study.from_mission(samples=300, seed=3), {})
    counts = {"horizon": 200, "rare": 300, "conjunctions": 40}
    with SectionTimes() as times:
        beside, figs_b = sections.build_sections(bundle, counts=counts, beside=True)
    alone, figs_a = sections.build_sections(bundle, counts=counts, beside=False)
    assert list(beside) == list(alone) == list(sections.SECTION_ORDER) and sorted(figs_b) == sorted(figs_a)

    def plain(d):
        text = json.dumps(d, default=str, sort_keys=True)
        text = re.sub(r'"seconds": [0-9.e+-]+', "", text)
        return re.sub(r"CREATION_DATE +=  *[0-9T:.-]+", "", text)

    for key in sections.SECTIONS_BESIDE:
        assert plain(beside[key]) == plain(alone[key]), key
    timed = times.to_dict()["sections"]
    assert [name for name, t in timed.items() if t.get("beside")] == [
        f"{sections.SECTION_NAMES[k]} ({counts[k]} samples)" for k in sections.SECTIONS_BESIDE]


@needs_two_cores
def test_the_child_dies_with_its_parent_even_when_the_parent_is_killed(tmp_path):
    """A parent killed by SIGKILL while the child computes: the child is gone too (no work goes on
    for a command that has ended). The parent (a plain child of the test) writes the child's pid,
    then is killed; the test waits on the child's end, not on the clock."""
    import signal
    import subprocess
    import sys

    pid_file = tmp_path / "child.pid"
    code = (
        "import os, sys, threading\n"
        "from safesep.engine.beside import Beside\n"
        "with Beside({'wait': threading.Event().wait}) as side:\n"
        f"    open({str(pid_file)!r}, 'w').write(str(side._proc.pid))\n"
        "    sys.stdout.write('ready\\n'); sys.stdout.flush()\n"
        "    threading.Event().wait()\n")
    with subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True) as parent:
        try:
            assert parent.stdout.readline().strip() == "ready"
            child = int(pid_file.read_text())
            parent.send_signal(signal.SIGKILL)
            parent.wait()
            assert _ended(child), "the child outlived its killed parent"
        finally:
            parent.kill()


def _ended(pid, bound_s=120.0):
    """Whether process ``pid`` ends (its /proc entry gone or a zombie's), waiting for it; False only
    after ``bound_s`` (a failure bound, so that a broken case fails instead of hanging)."""
    import time

    deadline = time.monotonic() + bound_s
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split(") ")[1].startswith(("Z", "X")):
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.01)
    return False
