"""Nothing lost, no traceback (issue 7, engine side): checkpoints and per-sample files that
are never corrupt or half-written, bad paths and schedulers refused up front in one line,
a full disk turned into one line that removes what it wrote, workers that die with their
parent and ignore Ctrl-C."""

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from safesep.engine import chunks, montecarlo as mc, samplesout
from safesep import cli
from safesep.errors import InputError
from safesep.engine.montecarlo import run_montecarlo
from childproc import interrupt, interruptible, python_child, wait_for

SMALL = dict(samples=30_000, seed=8, chunk_size=10_000)
SRC = str(Path(__file__).resolve().parents[1] / "src")


def no_computation(monkeypatch):
    """Fail the test if any chunk is computed."""
    def refuse(args):
        raise AssertionError("a chunk was computed before the input was checked")
    monkeypatch.setattr(mc, "_task", refuse)


def run_cli(capsys, *args):
    code = cli.main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# --- Checkpoints -------------------------------------------------------------------------


def test_a_zero_length_chunk_and_a_truncated_manifest_are_recomputed(tmp_path, capsys):
    ckpt = tmp_path / "ckpt"
    whole = run_montecarlo(**SMALL, checkpoint_dir=ckpt)
    (ckpt / "chunk_00000001.npz").write_bytes(b"")
    manifest = (ckpt / "manifest.json").read_text()
    (ckpt / "manifest.json").write_text(manifest[: len(manifest) // 2])
    again = run_montecarlo(**SMALL, checkpoint_dir=ckpt)
    err = capsys.readouterr().err
    assert "manifest.json is unreadable (JSONDecodeError): writing it again" in err
    assert "chunk_00000001.npz is unreadable (EOFError): computing it again" in err
    assert again.to_dict() == whole.to_dict()
    assert sorted(p.name for p in ckpt.iterdir()) == ["chunk_00000000.npz", "chunk_00000001.npz",
                                                      "chunk_00000002.npz", "manifest.json"]


def test_stale_temporary_checkpoint_files_of_ours_are_removed(tmp_path, capsys):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".chunk_00000001.npz.{int(dead.stdout)}.safesep-tmp"
    stale.write_bytes(b"half a chunk")
    run_montecarlo(**SMALL, checkpoint_dir=tmp_path)
    assert f"safesep: removed {stale}, left by an interrupted run" in capsys.readouterr().err
    assert not stale.exists()


def test_chunks_of_another_run_are_never_mixed_in_even_without_a_manifest(tmp_path, capsys):
    ckpt = tmp_path / "ckpt"
    run_montecarlo(**{**SMALL, "seed": 9}, checkpoint_dir=ckpt)
    (ckpt / "manifest.json").write_text("")  # the one record of which run the chunks are from
    resumed = run_montecarlo(**SMALL, checkpoint_dir=ckpt)
    assert capsys.readouterr().err.count("unreadable (ValueError): computing it again") == 3
    assert resumed.to_dict() == run_montecarlo(**SMALL).to_dict()


def test_a_chunk_file_is_whole_or_absent(tmp_path, monkeypatch):
    # A crash in the middle of writing a chunk (here: the writer fails half-way) leaves no
    # file of the final name and no temporary file.
    real = np.savez

    def half_then_fail(f, **arrays):
        real(f, **arrays)
        f.truncate(100)
        raise OSError(errno.EIO, "I/O error")

    monkeypatch.setattr(chunks.np, "savez", half_then_fail)
    with pytest.raises(OSError):
        run_montecarlo(**SMALL, checkpoint_dir=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["manifest.json"]


@pytest.mark.parametrize("where, message", [
    ("afile", "--checkpoint = '{p}/afile': must be a folder (a file of that name exists)"),
    ("afile/sub", "--checkpoint = '{p}/afile/sub': must be a folder path ({p}/afile is a file, not a folder)"),
])
def test_a_checkpoint_path_through_a_file_is_refused_before_computing(tmp_path, monkeypatch, capsys, where, message):
    (tmp_path / "afile").write_text("mine")
    no_computation(monkeypatch)
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "20000", "--checkpoint", str(tmp_path / where))
    assert code == 2
    assert err == f"safesep: error: {message.format(p=tmp_path)}\n"
    assert (tmp_path / "afile").read_text() == "mine"


# --- Per-sample output -------------------------------------------------------------------


@pytest.mark.parametrize("name, message", [
    ("nodir/x.npy", "--samples-out = '{p}/nodir/x.npy': must be a file in an existing folder (no folder {p}/nodir)"),
    ("", "--samples-out = '': must be a file name (e.g. samples.npy)"),
])
def test_a_samples_out_path_that_cannot_be_written_is_refused_before_computing(tmp_path, monkeypatch, capsys,
                                                                             name, message):
    no_computation(monkeypatch)
    monkeypatch.chdir(tmp_path)
    target = str(tmp_path / name) if name else ""
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "20000", "--samples-out", target)
    assert code == 2
    assert err == f"safesep: error: {message.format(p=tmp_path)}\n"
    assert list(tmp_path.iterdir()) == []


def test_samples_out_larger_than_the_free_space_is_refused_naming_both(tmp_path, monkeypatch, capsys):
    no_computation(monkeypatch)
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "10000000000", "--samples-out", str(tmp_path / "big.npy"))
    assert code == 2
    assert err.startswith(f"safesep: error: --samples-out = '{tmp_path}/big.npy': must be on a file system with "
                          "1.4 TB free (it needs 1.4 TB; ")  # 17 fields of 8 bytes a sample: the p slopes included
    assert err.endswith(" free)\n") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_no_space_while_writing_samples_is_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    calls = {"n": 0}
    real = os.pwrite

    def full_after_one(fd, data, offset):
        calls["n"] += 1
        if calls["n"] > 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data, offset)

    monkeypatch.setattr(samplesout.os, "pwrite", full_after_one)
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "30000", "--chunk-size", "10000",
                           "--samples-out", str(tmp_path / "x.npy"))
    assert code == 2
    assert err == (f"safesep: error: --samples-out = '{tmp_path}/x.npy': must be on a file system with room for it "
                   "(no space left on the device; the partial file was removed)\n")
    assert list(tmp_path.iterdir()) == []


def test_no_space_while_writing_a_checkpoint_is_one_line(tmp_path, monkeypatch, capsys):
    def full(path, st, fingerprint):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(mc, "save_chunk", full)
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "20000", "--checkpoint", str(tmp_path / "c"))
    assert code == 2
    assert err == (f"safesep: error: --checkpoint = '{tmp_path}/c': must be on a file system with room for it "
                   "(no space left on the device; the chunks saved so far are kept for a resume)\n")


def test_stale_partials_of_ours_are_removed_and_a_users_partial_is_kept(tmp_path, capsys):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".b.npy.safesep-{int(dead.stdout)}.partial"
    stale.write_bytes(b"x" * 1000)
    users = tmp_path / "b.npy.partial"
    users.write_text("the user's own file")
    run_montecarlo(samples=2000, seed=1, samples_path=tmp_path / "b.npy")
    assert f"safesep: removed {stale}, left by an interrupted run" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.npy", "b.npy.partial"]
    assert users.read_text() == "the user's own file"


# --- Schedulers, limits ------------------------------------------------------------------


@pytest.mark.parametrize("address, message", [
    ("nonsense", "--scheduler = 'nonsense': must be a Dask scheduler address such as tcp://host:8786"),
    ("tcp://127.0.0.1:1", "--scheduler = 'tcp://127.0.0.1:1': must be a Dask scheduler that answers "
                          "(none did within 5 s)"),
])
def test_a_bad_scheduler_is_one_line_quickly(monkeypatch, capsys, address, message):
    """Quickly: a malformed address is refused before any connection, and a scheduler that does
    not answer is waited for at most SCHEDULER_TIMEOUT_S (5 s), once (asserted on the connection
    attempts, not on the clock: the machine may be busy)."""
    distributed = pytest.importorskip("distributed")
    from safesep.engine.executors import SCHEDULER_TIMEOUT_S

    no_computation(monkeypatch)
    attempts, real = [], distributed.Client

    def client(address, **kwargs):
        attempts.append((address, kwargs.get("timeout")))
        return real(address, **kwargs)
    monkeypatch.setattr(distributed, "Client", client)
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "20000", "--scheduler", address)
    assert code == 2 and err == f"safesep: error: {message}\n"
    assert SCHEDULER_TIMEOUT_S == 5.0
    assert attempts == ([] if address == "nonsense" else [(address, SCHEDULER_TIMEOUT_S)])


def test_chunk_size_below_the_schemas_minimum_is_refused_with_the_schemas_bound(monkeypatch, capsys):
    from safesep.mission.schema import MonteCarlo

    no_computation(monkeypatch)
    lo = MonteCarlo.model_json_schema()["properties"]["chunk_size"]["minimum"]
    code, _, err = run_cli(capsys, "montecarlo", "--samples", "20000", "--chunk-size", "1")
    assert code == 2
    # The CLI (report branch) names the mission field the option overrides.
    assert err == f"safesep: error: --chunk-size = 1: must be in [{lo}, 16777216] (as montecarlo.chunk_size)\n"
    with pytest.raises(InputError, match=r"--seed = -1: must be in \[0, 2\*\*63\)"):
        run_montecarlo(samples=10, seed=-1)


# --- Workers -----------------------------------------------------------------------------

# As the console script runs it: main() reads sys.argv, so the program's own exit path is taken.
_RUN = ("import sys; sys.path.insert(0, {src!r}); from safesep.cli import main; "
        "sys.argv = ['safesep', 'montecarlo', '--samples', '{samples}', '--chunk-size', '4096', '--workers', '2', "
        "'--executor', 'processes']; sys.exit(main())")


def _children(pid):
    import psutil
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def test_workers_die_with_their_parent():
    psutil = pytest.importorskip("psutil")
    parent = subprocess.Popen([sys.executable, "-c", _RUN.format(src=SRC, samples=400000)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    kids = []
    while time.monotonic() < deadline and len(kids) < 3:  # two workers and the resource tracker
        time.sleep(0.2)
        kids = _children(parent.pid)
    assert len(kids) >= 2
    parent.kill()
    parent.wait()
    gone, alive = psutil.wait_procs(kids, timeout=10)
    assert alive == []


#: The child of the Ctrl-C tests: the console script's montecarlo with two worker processes; the file
#: {ready} is created when the pool starts its workers ("start": the parent submits, the workers import
#: safesep) or when the first chunk's result has come back ("results": workers computing and sending).
_RUN_SIGNALLED = """import sys, pathlib
sys.path.insert(0, {src!r})
import safesep.engine.executors as executors
import safesep.engine.montecarlo as montecarlo
ready, phase = pathlib.Path({ready!r}), {phase!r}
local, run_tasks = executors._local, montecarlo.run_tasks
def signalled_local(*args, **kwargs):
    if phase == "start":
        ready.touch()
    return local(*args, **kwargs)
def signalled_run_tasks(fn, tasks, finish, *args, **kwargs):
    def finished(i, result):
        finish(i, result)
        if phase == "results":
            ready.touch()
    return run_tasks(fn, tasks, finished, *args, **kwargs)
executors._local, montecarlo.run_tasks = signalled_local, signalled_run_tasks
from safesep.cli import main
sys.argv = ['safesep', 'montecarlo', '--samples', '{samples}', '--chunk-size', '4096', '--workers', '2',
            '--executor', 'processes']
sys.exit(main())
"""


@pytest.mark.parametrize("samples", [400000, 10000000])
@pytest.mark.parametrize("phase", ["start", "results"])
def test_ctrl_c_while_workers_start_or_run_is_one_line(samples, phase, tmp_path):
    # Ctrl-C as the workers start, and once results come back: one worker terminated mid-message
    # used to hang the exit (the short run reproduced it; the long one, 10^7 samples, is still
    # computing). The child starts with SIGINT at its default whatever the suite inherited, and the
    # test waits for the child's event, not for a delay (tests/childproc.py).
    ready = tmp_path / "ready"
    code = _RUN_SIGNALLED.format(src=SRC, ready=str(ready), phase=phase, samples=samples)
    with interruptible(python_child(code), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as proc:
        wait_for(proc, ready)
        code, out, err = interrupt(proc)
    if code in (0, -signal.SIGINT) and "min_rn_e2_near_zero_ada" in out and err == "":
        # A fast machine: the whole result was printed before Ctrl-C came (at the exit, Python's
        # default handler ends the process silently); nothing was interrupted.
        pytest.skip("the run ended before Ctrl-C")
    assert (code, err) == (130, "safesep: interrupted\n")


def test_ctrl_c_with_a_thread_left_that_would_block_the_exit_still_ends_the_program():
    # A pool's manager thread stuck on a half-written pipe used to hang Python's exit (it joins
    # every non-daemon thread); the program now ends after its one line, with status 130.
    code = ("import sys, threading; sys.path.insert(0, {src!r}); import safesep.cli as cli\n"
            "threading.Thread(target=threading.Event().wait).start()  # never ends\n"
            "def interrupted(args): raise KeyboardInterrupt\n"
            "cli.resolve_handler = lambda name: interrupted\n"
            "sys.argv = ['safesep', 'design']; sys.exit(cli.main())").format(src=SRC)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (proc.returncode, proc.stderr) == (130, "safesep: interrupted\n")


def test_an_empty_p_grid_of_the_mission_names_the_mission_fields(monkeypatch):
    from safesep.mission.schema import MissionError
    from safesep.mission.files import default_mission

    no_computation(monkeypatch)
    with pytest.raises(MissionError) as info:  # the schema's check: the mission is to blame, not --p-grid
        default_mission().replace(montecarlo={"p_grid_start_m_s": 0.1, "p_grid_stop_m_s": 0.05})
    assert str(info.value) == ("mission: montecarlo.p_grid_stop_m_s = 0.05 m/s: must be greater than "
                               "montecarlo.p_grid_start_m_s = 0.1 m/s")


def test_chunks_on_local_threads_run_with_one_blas_thread_each():
    """Issue 31: the worker threads already fill the cores; OpenBLAS's own threads beside them
    spun (the expansion's products took 2.3x the CPU). Inside a chunk on local threads BLAS has one
    thread; after the run, as many as before."""
    from threadpoolctl import threadpool_info

    from safesep.engine.executors import run_tasks

    def blas_threads():
        return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]

    before = blas_threads()
    got = {}
    run_tasks(lambda _: blas_threads(), {0: None, 1: None, 2: None}, got.__setitem__, workers=2)
    assert before and all(v == [1] * len(before) for v in got.values())
    assert blas_threads() == before
