"""`safesep run` and the other commands under a hostile user (issue 7): a risk over events
that overlap, a target folder written to during the run, concurrent runs, bad output paths,
a full disk, stale partial folders, and the cosmetics of the text output. Each case asserts
the exact one-line message, exit status 2, that nothing the user wrote is removed and that
nothing of ours is left behind."""

import errno
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import safesep.report.run
from safesep.cli import main
from missionfile import NO_WAIVER, run_exit_status, write_mission

#: Samples of the end-to-end runs here (small: the mechanics are under test, not the statistics).
SAMPLES = "2000"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def listing(folder):
    """Every path below ``folder`` (hidden ones included) with its content, to show that
    nothing was added, removed or changed."""
    out = {}
    for p in sorted(pathlib.Path(folder).rglob("*")):
        out[str(p.relative_to(folder))] = p.read_bytes() if p.is_file() else None
    return out


def forbid_computation(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("computation started although the output path is invalid")
    monkeypatch.setattr(safesep.report.run, "run_and_write", fail)


# --- item 1: the risk counts samples with ANY of approach and evaporation -------------------------

def test_overlapping_events_give_a_report_and_an_any_event_interval(capsys, tmp_path, monkeypatch):
    """evaporation at 10 km and E24 at 72 h: approach and evaporation overlap, their summed
    count exceeds the sample count; the report is still written, the risk (a sum) has no
    binomial interval and the any-event count is the samples' own (checked from Parquet)."""
    monkeypatch.chdir(tmp_path)
    mission = tmp_path / "m.toml"
    write_mission(mission, "[constraints]\nevaporation_m = 10000.0\n[montecarlo]\ne24_hours = 72.0\n")
    code, out, err = run(capsys, "run", str(mission), "-o", "r", "--samples", "5000", "--parquet", "--truth-samples", "100")
    assert code == run_exit_status(tmp_path / "r"), err
    s = json.loads((tmp_path / "r" / "summary.json").read_text(encoding="utf-8"))
    timing = s["timing"]  # issue 31: each step's wall and CPU time, the study's and the writing's among them
    assert list(timing["sections"])[0].startswith("the mission and its study")
    assert {"the report's figures", "writing report.html, figures/ and summary.json"} <= set(timing["sections"])
    assert all(v["wall_s"] >= 0.0 and v["cpu_s"] >= 0.0 for v in timing["sections"].values())
    # the command's own steps add up to its wall time; the sections computed beside in a second process
    # (report.sections.SECTIONS_BESIDE) ran while they did: their CPU time counts, their wall time not
    own = [v for v in timing["sections"].values() if not v.get("beside")]
    assert timing["wall_s"] == pytest.approx(sum(v["wall_s"] for v in own))
    assert timing["cpu_s"] == pytest.approx(sum(v["cpu_s"] for v in timing["sections"].values()))
    conf = s["choice"]["configured"]
    rows = s["table3"]["rows"]
    assert any(r["approach"]["count"] + r["evaporation"]["count"] > 5000 for r in rows)  # a sum is not a count
    assert conf["risk"]["ci95"] is None
    import pyarrow.parquet as pq

    t = pq.read_table(tmp_path / "r" / "samples.parquet")
    any_event = (t.column("ada_e2").to_numpy() > 0) | (t.column("adlambda_e24").to_numpy() > 10000.0)
    got = conf["risk"]["any_event"]
    assert got["count"] == int(np.count_nonzero(any_event)) <= 5000
    assert got["ci95"][0] <= got["estimate"] <= got["ci95"][1]
    assert all(row["risk"]["ci95"] is None for row in s["table3"]["rows"])
    # Over the grid (outcomes affine in p, from two runs of the same samples): the either-event
    # count lies between the larger and the sum of the two counts, and at the mission's p it
    # is the count above.
    for row in rows:
        k = row["risk"]["any_event"]["count"]
        assert max(row["approach"]["count"], row["evaporation"]["count"]) <= k
        assert k <= min(5000, row["approach"]["count"] + row["evaporation"]["count"])
    at_p = min(rows, key=lambda r: abs(r["p_m_s"] - conf["p_m_s"]))
    assert at_p["risk"]["any_event"]["count"] == got["count"]


# --- item 2: the final rename refuses a target that is not empty at that moment -------------------

def _fake_report(mission, out_dir, **kwargs):
    (pathlib.Path(out_dir) / "report.html").write_text("new", encoding="utf-8")


def _writes_into_target_during_the_run(target, name="precious.txt", text="mine", real=True):
    """The report run (the real one, or a fake that writes one file) followed by the user
    writing into the target: the hook between the computation and the final rename."""
    compute = safesep.report.run.run_and_write if real else _fake_report

    def run_and_write(mission, out_dir, **kwargs):
        summary = compute(mission, out_dir, **kwargs)
        pathlib.Path(target).mkdir(exist_ok=True)
        (pathlib.Path(target) / name).write_text(text, encoding="utf-8")  # the user, meanwhile
        return summary
    return run_and_write


RACE = ("safesep: error: --output = 'D': must be a new or empty folder when the report is moved into it, "
        "and it was written to during the run; it was left as it is and the report was not written\n")


@pytest.mark.parametrize("made_before", [True, False], ids=["empty-folder", "no-folder"])
def test_a_file_written_into_the_target_during_the_run_survives(capsys, tmp_path, monkeypatch, made_before):
    monkeypatch.chdir(tmp_path)
    if made_before:
        (tmp_path / "D").mkdir()
    monkeypatch.setattr(safesep.report.run, "run_and_write",
                        _writes_into_target_during_the_run(tmp_path / "D", real=made_before))
    code, out, err = run(capsys, "run", "-o", "D", "--samples", SAMPLES, "--truth-samples", "100")
    assert (code, out, err) == (2, "", RACE)
    assert listing(tmp_path) == {"D": None, "D/precious.txt": b"mine"}  # nothing of ours left


def test_force_still_refuses_a_target_changed_during_the_run(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "D").mkdir()
    (tmp_path / "D" / "old-report.html").write_text("old", encoding="utf-8")
    monkeypatch.setattr(safesep.report.run, "run_and_write", _writes_into_target_during_the_run(tmp_path / "D", real=False))
    code, out, err = run(capsys, "run", "-o", "D", "--samples", SAMPLES, "--truth-samples", "100", "--force")
    assert (code, out, err) == (2, "", RACE)
    assert listing(tmp_path) == {"D": None, "D/old-report.html": b"old", "D/precious.txt": b"mine"}


def test_of_two_concurrent_runs_the_later_fails_and_the_earlier_is_kept(capsys, tmp_path, monkeypatch):
    """Run A starts; while it computes, run B starts and finishes into E; then A ends."""
    monkeypatch.chdir(tmp_path)

    calls = []

    def run_and_write(mission, out_dir, **kwargs):
        label = "AB"[len(calls)]
        calls.append(label)
        (pathlib.Path(out_dir) / "report.html").write_text(label, encoding="utf-8")
        if label == "A":
            assert main(["run", "-o", "E", "--samples", SAMPLES, "--truth-samples", "100"]) == 0  # B, from start to end
    monkeypatch.setattr(safesep.report.run, "run_and_write", run_and_write)
    code, out, err = run(capsys, "run", "-o", "E", "--samples", SAMPLES, "--truth-samples", "100")
    assert code == 2
    assert err == RACE.replace("'D'", "'E'")
    files = listing(tmp_path)
    assert {k: v for k, v in files.items() if not k.startswith("E/ccsds")} == {"E": None, "E/report.html": b"B"}
    assert {"E/ccsds/carrier.opm", "E/ccsds/deployed.opm", "E/ccsds/nominal.oem"} <= set(files)  # B's plan


# --- items 3, 4, 12: output paths checked before any computation ---------------------------------

@pytest.mark.parametrize("argv, message", [
    (["-o", "."], "--output = '.': must be a folder other than the current one or one of its parents "
                  "(the report folder is moved into place by a rename)"),
    (["-o", ".", "--force"], "--output = '.': must be a folder other than the current one or one of its parents "
                             "(the report folder is moved into place by a rename)"),
    (["-o", ""], "--output = '': must be a folder name (it is empty)"),
    (["-o", "..", "--force"], "--output = '..': must be a folder other than the current one or one of its parents "
                              "(the report folder is moved into place by a rename)"),
    (["-o", "/", "--force"], "--output = '/': must be a folder that is not a file-system root or a mount point "
                             "(the report folder is moved into place by a rename)"),
    (["-o", "afile/sub"], "--output = 'afile/sub': must be a path through folders only ('{tmp}/afile' is a file)"),
    (["-o", "afile/sub/deeper"], "--output = 'afile/sub/deeper': must be a path through folders only "
                                 "('{tmp}/afile' is a file)"),
    (["-o", "afile"], "--output = 'afile': must be a folder (a file of that name exists)"),
    (["-o", "z1/z2/rep", "--samples", "0"], "--samples = 0: must be in [1, 10000000000] (as montecarlo.samples)"),
    (["-o", "z1/z2/rep", "--seed", "-1"], "--seed = -1: must be in [0, 9223372036854775808) (as montecarlo.seed)"),
])
def test_bad_output_paths_fail_first_and_leave_nothing(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("user data", encoding="utf-8")
    (tmp_path / "notes").mkdir()
    before = listing(tmp_path)
    forbid_computation(monkeypatch)
    code, out, err = run(capsys, "run", *argv)
    real_tmp = os.path.realpath(tmp_path)
    assert (code, out, err) == (2, "", f"safesep: error: {message.format(tmp=real_tmp)}\n")
    assert listing(tmp_path) == before  # no z1/z2, no ..XXXX.old, the user's file intact


def test_a_folder_that_cannot_be_written_is_refused_first(capsys, tmp_path, monkeypatch):
    if os.geteuid() == 0:
        pytest.skip("root may write into any folder")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    forbid_computation(monkeypatch)
    code, _, err = run(capsys, "run", "-o", str(locked / "rep"))
    assert code == 2 and err == (f"safesep: error: --output = {str(locked / 'rep')!r}: must be a path in a writable "
                                 f"folder ({os.path.realpath(locked)!r} is not writable)\n")


def test_missing_parents_are_made_and_removed_again_on_failure(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)

    def broken(mission, out_dir, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(safesep.report.run, "run_and_write", broken)
    code, out, err = run(capsys, "run", "-o", "z1/z2/rep", "--samples", SAMPLES, "--truth-samples", "100")
    assert (code, out) == (2, "")
    assert err == ("safesep: error: --output = 'z1/z2/rep': no space left on the device while writing the report "
                   "(No space left on device); nothing was kept\n")
    assert listing(tmp_path) == {}


# --- item 7: a full disk during a real report run -------------------------------------------------

def test_a_full_disk_while_writing_leaves_nothing_half_written(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("user data", encoding="utf-8")
    import safesep.report.figurefiles  # the report's run writes each figure by save_figure (its worker too)

    def full(fig, stem):  # the parent's first figure, while the worker writes its own share
        with open(f"{stem}.png", "wb") as fh:
            fh.write(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(safesep.report.figurefiles, "save_figure", full)
    code, out, err = run(capsys, "run", "-o", "out/rep", "--samples", SAMPLES, "--truth-samples", "100")
    assert (code, out) == (2, "")
    assert err == ("safesep: error: --output = 'out/rep': no space left on the device while writing the report "
                   "(No space left on device); nothing was kept\n")
    assert listing(tmp_path) == {"keep.txt": b"user data"}


# --- item 10: stale partial folders of our own naming ---------------------------------------------

def _dead_pid():
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_stale_partial_folders_are_cleaned_and_said_so(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(safesep.report.run, "run_and_write",
                        lambda mission, out_dir, **kw: (pathlib.Path(out_dir) / "report.html").write_text("new"))
    dead = _dead_pid()
    stale = tmp_path / f".rep.{dead}.abc123.partial"
    stale.mkdir()
    (stale / "summary.json").write_text("{}", encoding="utf-8")
    alive = tmp_path / f".rep.{os.getppid()}.def456.partial"  # a run still going: not ours to remove
    alive.mkdir()
    users = tmp_path / ".rep.notes"  # not our naming
    users.mkdir()
    code, out, err = run(capsys, "run", "-o", "rep", "--samples", SAMPLES, "--truth-samples", "100")
    assert code == 0  # run_and_write is a stand-in here: no verdict
    assert err == (f"safesep: removed '{stale.name}', a partial report folder left by an interrupted run "
                   f"(process {dead})\n")
    assert not stale.exists() and alive.is_dir() and users.is_dir()
    files = listing(tmp_path / "rep")
    assert {k: v for k, v in files.items() if not k.startswith("ccsds")} == {"report.html": b"new"}
    assert "ccsds/nominal.oem" in files  # the plan is written before the report (which links it)


# --- item 11: a mission's p grid is the mission's fault ---------------------------------------------

@pytest.mark.parametrize("command", [["design"], ["sweep", "--samples", SAMPLES], ["run", "-o", "rep"]])
def test_an_inverted_mission_p_grid_blames_the_mission_field(capsys, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    write_mission((tmp_path / "m.toml"), "[montecarlo]\np_grid_start_m_s = 0.1\np_grid_stop_m_s = 0.05\n")
    code, out, err = run(capsys, command[0], "m.toml", *command[1:])
    assert (code, out) == (2, "")
    assert err == ("safesep: error: m.toml: montecarlo.p_grid_stop_m_s = 0.05 m/s: must be greater than "
                   "montecarlo.p_grid_start_m_s = 0.1 m/s\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml"]


# --- item 13 and issue 8: cosmetics and a schema value that used to crash ----------------------------

def test_design_with_a_ten_sigma_p_works(capsys, tmp_path):
    write_mission((tmp_path / "m.toml"), "[errors]\np_sigma_level = 10.0\n", drop=NO_WAIVER)
    code, out, err = run(capsys, "design", str(tmp_path / "m.toml"))
    assert code == 1 and err == "safesep: 1 check(s) FAIL: Eq. (22)\n"  # the output is whole all the same
    assert "nearest T-N crossing (Figure 9): 2780.3 m nominal, none at 10 sigma under-performance" in out
    assert "10 sigma p = 0.2440770 m/s" in out
    assert ("  FAIL     Eq. (22)           |p| at least the 10-sigma value of Eq. (21) (lower bound of the drift-reduction "
            "range): 0.0550 vs 0.2441 m/s (margin -0.1891)") in out


def test_k1_has_no_crossing_and_prints_none(capsys, tmp_path):
    write_mission((tmp_path / "m.toml"), "[aim]\nk = 1\n")
    code, out, _ = run(capsys, "design", str(tmp_path / "m.toml"))
    assert code == 0
    assert ("  PASS     safety 4           no crossing of the T-N plane before the second maneuver: none vs 150.0 m "
            "(margin none)") in out
    assert "inf" not in out


def test_negative_zero_prints_as_zero(capsys, tmp_path):
    write_mission((tmp_path / "m.toml"), "[deployer]\nu1_deg = -0.0\n")
    code, out, _ = run(capsys, "design", str(tmp_path / "m.toml"))
    assert code == 0 and "u1 = 0.00 deg" in out and "-0.00" not in out
    code, out, _ = run(capsys, "montecarlo", "--samples", "1000", "--p", "-0.0")
    assert code == 0 and "|p| = 0 m/s" in out


def test_text_tables_print_a_dash_where_json_has_null(capsys):
    code, out, _ = run(capsys, "montecarlo", "--samples", "1")  # no sample with a da near 0
    assert code == 0
    row = [line for line in out.splitlines() if line.startswith("min_rn_e2_near_zero_ada")][0]
    assert row.split()[1:] == ["\u2014"] * 5 and "nan" not in out
    code, out, _ = run(capsys, "montecarlo", "--samples", "1", "--json")
    assert json.loads(out)["summaries_m"]["min_rn_e2_near_zero_ada"]["mean"] is None


@pytest.mark.parametrize("argv, message", [
    (["montecarlo", "--seed", str(2 ** 63)],
     "--seed = 9223372036854775808: must be in [0, 9223372036854775808) (as montecarlo.seed)"),
    (["montecarlo", "--chunk-size", "1"], "--chunk-size = 1: must be in [1024, 16777216] (as montecarlo.chunk_size)"),
    (["sweep", "--samples", "0"], "--samples = 0: must be in [1, 10000000000] (as montecarlo.samples)"),
])
def test_options_get_the_schemas_bounds_and_whole_numbers(capsys, argv, message):
    assert run(capsys, *argv) == (2, "", f"safesep: error: {message}\n")


@pytest.mark.parametrize("target, message", [
    # The messages of the engine's one check of new files (samplesout.check_new_file).
    ("", "--samples-out = '': must be a file name (e.g. samples.npy)"),
    ("nodir/x.npy", "--samples-out = 'nodir/x.npy': must be a file in an existing folder (no folder nodir)"),
    ("afile/x.npy", "--samples-out = 'afile/x.npy': must be a file in an existing folder (no folder afile)"),
    ("afile", "--samples-out = 'afile': must be a file that does not exist yet (refusing to overwrite)"),
])
def test_samples_out_is_checked_before_computing(capsys, tmp_path, monkeypatch, target, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("user data", encoding="utf-8")
    import safesep.engine.montecarlo

    monkeypatch.setattr(safesep.engine.montecarlo, "run_montecarlo", lambda *a, **k: pytest.fail("computed"))
    assert run(capsys, "montecarlo", "--samples", "1000", "--samples-out", target) == (
        2, "", f"safesep: error: {message}\n")
    assert listing(tmp_path) == {"afile": b"user data"}


def test_progress_notes_on_a_terminal_only(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(safesep.report.run, "run_and_write", _fake_report)
    assert run(capsys, "run", "-o", "a", "--samples", SAMPLES, "--truth-samples", "100")[2] == ""  # not a terminal: silence
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    code, out, err = run(capsys, "run", "-o", "b", "--samples", SAMPLES, "--truth-samples", "100")
    # On a terminal: a tqdm bar of the run's steps, each named while it runs.
    assert code == 0 and "safesep run (" in err and "steps" in err and "the CCSDS files of the release plan" in err
