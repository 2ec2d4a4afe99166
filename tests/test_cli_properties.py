"""Property test of the whole command line (issues 7 and 8): missions drawn from the whole
schema (every section and key, `p_sigma_level` included, inside and at the edges of the
schema's bounds) and command-line options and output paths drawn around and beyond their
limits. `design`, `montecarlo` (small N) and `run` (small N) either work or end with one line
on stderr and exit status 2; a failed `run` leaves the folder it was given exactly as it was.
Issue 20 adds OPM files (`design --carrier-opm` on hostile edits of a valid OPM), every
command's options (checked before the computation, which is stubbed), and leap seconds (UTC
text round trips and OPM epochs around each step of the IERS table).

Example counts follow the Hypothesis profile (tests/conftest.py)."""

import contextlib
import io
import math
import os
import pathlib
import re
import tempfile

import numpy as np
import pytest
from hypothesis import event, given, settings, strategies as st

from pydantic import BaseModel

from safesep.io.formats import ccsds, opm
from safesep.cli import main
from safesep.io.invocation import NOT_WITH_ESTIMATOR, NOT_WITH_SCHEDULER
from safesep.physics.timescales import leap_seconds, tai_s_to_utc_iso, utc_iso_to_tai_s
from safesep.mission.schema import Mission

from test_mission_files import _bounds, mission_dicts, to_toml

SECTIONS = {name: f.annotation for name, f in Mission.model_fields.items()
            if isinstance(f.annotation, type) and issubclass(f.annotation, BaseModel)}  # sections, not top-level keys


def _inside(info):
    """Values the schema allows for one field (edges included where the bound is closed)."""
    ann, (lo, hi) = info.annotation, _bounds(info)
    if isinstance(ann, type) and issubclass(ann, BaseModel):  # a sub-table ([failure_modes.burn2_missed]): its defaults
        return st.just({})
    if ann is bool:
        return st.booleans()
    if "list" in str(ann):  # a size: one radius or three box edges [m] ([hard_body])
        size = st.floats(1e-3, 1e3)
        return st.one_of(size, st.lists(size, min_size=3, max_size=3))
    args = getattr(ann, "__args__", ())
    if float in args and "Literal" in str(ann):  # [deployer] u1_deg: a number ("contact" in tests/test_contacts.py)
        return st.floats(0.0, 360.0, exclude_max=True)
    if type(None) in args and any(isinstance(a, type) and issubclass(a, BaseModel) for a in args):
        return st.none()  # an optional sub-table ([solar_scenarios] f107_lognormal): omitted
    if "Literal" in str(ann):
        return st.sampled_from(list(ann.__args__))
    if ann is str or "str" in str(ann):
        return st.text(st.characters(exclude_categories=("Cs",)), min_size=1, max_size=30)  # TOML: no surrogates
    if "int" in str(ann):
        return st.integers(min_value=int(lo), max_value=min(int(hi) - 1, 2 ** 20) if hi else 2 ** 20)
    return st.floats(min_value=float(lo), max_value=float(hi), exclude_min=info.metadata and any(
        getattr(m, "gt", None) is not None for m in info.metadata), exclude_max=any(
        getattr(m, "lt", None) is not None for m in info.metadata), allow_nan=False)


def _near(info):
    """Values near the default, within the schema's bounds (most designs stay feasible)."""
    default, (lo, hi) = info.default, _bounds(info)
    if isinstance(default, bool) or not isinstance(default, (int, float)) or lo is None or hi is None:
        return _inside(info)
    return st.floats(0.99, 1.01).map(lambda f: type(default)(min(max(default * f, lo), hi))).filter(
        lambda x: (lo < x < hi) or (x == lo and info.metadata and not any(getattr(m, "gt", None) is not None
                                                                          for m in info.metadata))
        or (x == hi and not any(getattr(m, "lt", None) is not None for m in info.metadata)))


@st.composite
def schema_missions(draw):
    """Missions inside the schema: each key of each section left at its default, drawn near
    it, or drawn from its whole allowed range (`p_sigma_level` included), so that many reach
    the design and the Monte Carlo and some hit the schema's edges."""
    data = {}
    for section, model in SECTIONS.items():
        body = {}
        for key, info in model.model_fields.items():
            choice = draw(st.integers(0, 19))
            if choice < 14:
                continue
            value = draw(_near(info) if choice < 19 else _inside(info))
            if section == "aim" and key == "k":  # odd, as its validator says (Eq. 10)
                value = value | 1
            body[key] = value
        data[section] = body
    return data


def _mostly(good, bad, one_in=4):
    """``good`` values, and about one draw in ``one_in`` from ``bad`` (values beyond the limits)."""
    return st.one_of(*([good] * (one_in - 1)), bad)


SAMPLES = _mostly(st.integers(1, 3000), st.sampled_from([0, -1, 10 ** 11]))
SEEDS = _mostly(st.one_of(st.none(), st.integers(0, 2 ** 63 - 1)), st.sampled_from([-1, 2 ** 63]))
P_VALUES = _mostly(st.one_of(st.none(), st.floats(0.0, 0.2)), st.sampled_from(["nan", "inf", "-0.0", "-1", "11"]))
CHUNKS = _mostly(st.one_of(st.none(), st.integers(1024, 4096)), st.sampled_from([1, 1023, 2 ** 25]))
OUTPUTS = st.sampled_from(["rep", "deep/er/rep", "", ".", "..", "afile", "afile/x", "full", "empty", "/"])


def _call(argv, cwd):
    """(exit status, stdout, stderr) of ``safesep argv`` run in ``cwd``."""
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        # The command line runs with numpy's defaults, where an underflow to zero is ignored;
        # overflow, division by zero and invalid operations still raise here.
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), np.errstate(under="ignore"):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse
                code = exc.code
    finally:
        os.chdir(old)
    return code, out.getvalue(), err.getvalue()


def _one_line_error(code, out, err):
    assert code == 2, (code, err)
    assert out == ""
    assert err.startswith("safesep: error: ") and err.endswith("\n") and err.count("\n") == 1, err


def _listing(folder):
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(pathlib.Path(folder).rglob("*"))}


def _workspace(tmp, data):
    tmp = pathlib.Path(tmp)
    (tmp / "m.toml").write_text(to_toml(data), encoding="utf-8")
    (tmp / "afile").write_text("user data", encoding="utf-8")
    (tmp / "full").mkdir()
    (tmp / "full" / "notes.txt").write_text("mine", encoding="utf-8")
    (tmp / "empty").mkdir()
    return tmp


@settings(max_examples=settings.default.max_examples)
@given(data=_mostly(schema_missions(), mission_dicts(), one_in=4), samples=SAMPLES, seed=SEEDS, p=P_VALUES, chunk=CHUNKS)
def test_montecarlo_works_or_fails_with_one_line(data, samples, seed, p, chunk):
    argv = ["montecarlo", "m.toml", "--samples", str(samples), "--workers", "1"]
    argv += [] if seed is None else ["--seed", str(seed)]
    argv += [] if p is None else ["--p", str(p)]
    argv += [] if chunk is None else ["--chunk-size", str(chunk)]
    with tempfile.TemporaryDirectory() as tmp:
        code, out, err = _call(argv, _workspace(tmp, data))
    event(f"montecarlo: exit {code}")
    if code == 0:
        assert err == "" and out.startswith("mission: ") and "nan" not in out
    else:
        _one_line_error(code, out, err)


@settings(max_examples=max(3, settings.default.max_examples // 5))
@given(data=schema_missions(), samples=SAMPLES, output=OUTPUTS, force=st.booleans(), seed=SEEDS)
def test_run_works_or_fails_with_one_line_and_leaves_the_folder_as_it_was(data, samples, output, force, seed):
    argv = ["run", "m.toml", "-o", output, "--samples", str(min(samples, 1500)) if samples > 0 else str(samples),
            "--workers", "1"] + (["--force"] if force else []) + ([] if seed is None else ["--seed", str(seed)])
    with tempfile.TemporaryDirectory() as tmp:
        ws = _workspace(tmp, data)
        before = _listing(ws)
        code, out, err = _call(argv, ws)
        after = _listing(ws)
    event(f"run: exit {code}" + ("" if code == 0 else f" ({err.split(':')[2].strip() if err.count(':') > 2 else err})"))
    if code in (0, 1):  # 1: the report is written, its verdict FAILs
        assert out.startswith("report written to ")
        assert ("safesep: verdict FAIL" in err) == (code == 1)
        assert all(line.startswith(("safesep: note: ", "safesep: replaced the previous contents", "safesep: verdict"))
                   for line in err.splitlines()), err
        added = {k for k in after if k not in before}
        assert {k.split("/")[0] for k in added} <= {output.split("/")[0]}
        assert (pathlib.PurePath(output) / "summary.json").as_posix() in after
        for k, v in before.items():  # nothing else touched
            if not k.startswith(output + "/") and k != output:
                assert after.get(k) == v, k
    else:
        _one_line_error(code, out, err)
        assert after == before


@settings(max_examples=10 * settings.default.max_examples)
@given(data=schema_missions())
def test_design_works_or_fails_with_one_line_on_the_whole_schema(data):
    with tempfile.TemporaryDirectory() as tmp:
        code, out, err = _call(["design", "m.toml"], _workspace(tmp, data))
    if code in (0, 1):  # 1: complete output, a check FAILs (said in one line)
        assert (err == "") if code == 0 else re.fullmatch(r"safesep: \d+ check\(s\) FAIL: [^\n]+\n", err), err
        assert "Table 1 and Eq. (22) checks" in out
        assert "nan" not in out and "inf" not in out.replace("infeasible", "")
    else:
        _one_line_error(code, out, err)


# --- OPM files and every command's options (issue 20, the second hostile probe) -------------



def _base_opm(xml=False):
    """A valid OPM of a near-circular 600 km carrier, with a maneuver (KVN or XML)."""
    a, inc = 6378137.0 + 600e3, math.radians(97.6)
    v = math.sqrt(3.986004418e14 / a)
    t = utc_iso_to_tai_s("2026-02-01T06:00:00.000")
    man = ccsds.Maneuver(t + 5000.0, (0.0, -0.1, 0.0), 0.0, 0.0)
    state = ccsds.OpmState("CARRIER", "2026-001A", t, np.array([a, 0.0, 0.0]),
                           np.array([0.0, v * math.cos(inc), v * math.sin(inc)]), maneuvers=(man,))
    return ccsds.opm_text(state, "FUZZ", t, xml=xml)


_OPM_TOKENS = st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "0", "0.0", "", "abc", "1e-320", "7000",
                               "2016-12-31T23:59:60.9999996", "2016-12-31T23:59:61", "2017-06-30T23:59:60",
                               "1960-01-01T00:00:00", "2999-01-01T00:00:00", "ITRF", "GCRF", "TEME", "TDB", "GPS",
                               "MARS", "&x;", "<x/>", "\x00\x01", "é" * 3])


@st.composite
def opm_files(draw):
    """OPM texts (KVN or XML) from a valid one by a few edits: a keyword's value replaced by a
    hostile token (NaN, infinities, huge, empty, leap-second epochs, frames, time systems,
    entities, binary), a line dropped or repeated, the text truncated or given a binary tail."""
    lines = _base_opm(xml=draw(st.booleans())).splitlines()
    for _ in range(draw(st.integers(0, 3))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["value", "value", "drop", "repeat"]))
        if kind == "value" and "=" in lines[i]:
            key = lines[i].split("=")[0]
            lines[i] = f"{key}= {draw(_OPM_TOKENS)}"
        elif kind == "value" and "</" in lines[i].split(">", 1)[-1]:
            head, rest = lines[i].split(">", 1)
            lines[i] = f"{head}>{draw(_OPM_TOKENS)}</{rest.split('</', 1)[1]}"
        elif kind == "drop":
            del lines[i]
        else:
            lines.insert(i, lines[i])
    text = "\n".join(lines) + "\n"
    tail = draw(st.sampled_from(["", "", "", "truncate", "binary"]))
    if tail == "truncate":
        text = text[:draw(st.integers(0, len(text)))]
    elif tail == "binary":
        text += "\x00\xff\x7f" * 5
    return text


def _ok_or_one_line(code, out, err):
    if code == 0:
        assert all(line.startswith("safesep: note: ") for line in err.splitlines()), err
    else:
        _one_line_error(code, out, err)


@settings(max_examples=5 * settings.default.max_examples)
@given(text=opm_files())
def test_design_on_an_opm_works_or_fails_with_one_line(text):
    with tempfile.TemporaryDirectory() as tmp:
        (pathlib.Path(tmp) / "c.opm").write_text(text, encoding="utf-8", errors="surrogateescape")
        with np.errstate(all="warn"):  # the command line's numpy settings: a warning would reach stderr
            code, out, err = _call(["design", "--carrier-opm", "c.opm"], tmp)
    event(f"design on an OPM: exit {code}")
    _ok_or_one_line(code, out, err)
    if code == 0:
        assert "nan" not in out and "inf" not in out.replace("infeasible", "")


class _Reached(Exception):
    """A stub in place of a command's computation was called: every check before it passed."""


def _stub(*args, **kwargs):
    raise _Reached


@contextlib.contextmanager
def _stubbed():
    """Every command's computation replaced by :func:`_stub` (undone on exit); the modules that
    bind these functions at import are imported first, so that none binds a stub."""
    import safesep.api, safesep.campaign.plan, safesep.studies.design.designchart, safesep.studies.pipeline  # noqa: E401, F401
    from safesep.campaign import summary as campaigncli
    from safesep.mission import design
    from safesep.io import export
    from safesep.studies.envelopes import horizon
    from safesep.studies.design import j2design, optimize, trade
    from safesep.studies.risk import rare
    from safesep.engine import montecarlo
    from safesep.report import run as report
    from safesep.report import failuremodes
    from safesep.truth import fidelity as validate

    with pytest.MonkeyPatch.context() as patch:
        for module, name in ((design, "design_separation"), (montecarlo, "run_montecarlo"),
                             (rare, "run_estimators"), (validate, "run_validation"), (optimize, "optimize_design"),
                             (trade, "run_trade"), (export, "write_ccsds"), (report, "run_and_write"),
                             (horizon, "safety_horizon"), (j2design, "design_under_j2"),
                             (campaigncli, "campaign_summary"), (failuremodes, "analyse_failure_modes")):
            patch.setattr(module, name, _stub)
        yield


_COUNTS = _mostly(st.integers(1, 5000), st.sampled_from(["0", "-1", "1e3", "x", "99999999999", ""]))
_OPTION_VALUES = {
    "--samples": _COUNTS, "--seed": _mostly(st.integers(0, 2 ** 63 - 1), st.sampled_from(["-1", str(2 ** 63), "s"])),
    "--workers": _mostly(st.integers(1, 4), st.sampled_from(["0", "-3", "300", "two"])),
    "--scheduler": st.sampled_from(["tcp://192.0.2.1:8786", "", "not an address"]),
    "--rng": st.sampled_from(["counter", "numpy-blocks", "mt19937"]),
    "--executor": st.sampled_from(["threads", "processes", "fibers"]),
    "--p": P_VALUES.map(lambda p: "0.05" if p is None else str(p)),
    "--chunk-size": CHUNKS.map(lambda c: "4096" if c is None else str(c)),
    "--checkpoint": st.sampled_from(["ckpt", "afile", ""]),
    "--samples-out": st.sampled_from(["s.npy", "afile", "full", "", "nodir/s.npy"]),
    "--estimator": st.sampled_from(["plain", "importance", "conditional", "magic"]),
    "--event": st.sampled_from(["approach_e2", "contact", "overtaken_e24", "nothing"]),
    "--dynamics": st.sampled_from(["keplerian", "j2", "newtonian"]),
    "--p-grid": st.sampled_from(["0:0.12:121", "0.1:0:5", "0:1:1", "a:b:c", "0:0.1:100001"]),
    "--forces": st.sampled_from(["j2", "j2+drag", "srp"]),
    "-o": OUTPUTS, "--objective": st.sampled_from(["approach_e2=1", "approach_e2=-1", "nothing=1", "x"]),
    "--candidates": st.sampled_from(["60", "5", "x", "100001"]),
    "--vary": st.sampled_from(["deployer.dv_m_s=1:1.5:2", "nothing=1:2:2", "deployer.dv_m_s=1:2", "x"]),
    "--figure": st.sampled_from(["fig.png", "fig.txt", "afile", "nodir/fig.pdf", ""]),
    "--carrier-opm": st.sampled_from(["c.opm", "nope.opm", "afile"]),
}
_FLAGS = {"design": ["--json", "--horizon", "--j2-design"], "montecarlo": ["--json", "--no-drag"],
          "sweep": ["--json", "--no-drag"], "run": ["--force", "--parquet"], "validate": ["--json"],
          "export": ["--xml", "--force"], "optimize": ["--json"], "trade": ["--json"], "campaign": ["--json"],
          "contingency": ["--json"]}
_RUNNER = ["--samples", "--seed", "--workers", "--scheduler", "--rng", "--dynamics", "--carrier-opm"]
_COMMAND_OPTIONS = {
    "design": ["--dynamics", "--carrier-opm"],
    "montecarlo": _RUNNER + ["--executor", "--p", "--chunk-size", "--checkpoint", "--samples-out", "--estimator",
                             "--event"],
    "sweep": _RUNNER + ["--executor", "--p-grid"], "run": _RUNNER + ["-o"], "validate": _RUNNER + ["--forces"],
    "export": ["-o", "--carrier-opm"], "optimize": ["--samples", "--seed", "--objective", "--candidates",
                                                    "--carrier-opm"],
    "trade": ["--samples", "--seed", "--objective", "--candidates", "--vary", "--figure", "--carrier-opm"],
    "campaign": ["--samples", "--seed", "--workers", "--scheduler", "--rng", "--carrier-opm", "--executor",
                 "--chunk-size"],
    "contingency": ["--samples", "--seed", "--carrier-opm"],
}


@st.composite
def command_lines(draw):
    """A command and a few of its options, each with a good or a hostile value."""
    command = draw(st.sampled_from(sorted(_COMMAND_OPTIONS)))
    names = draw(st.lists(st.sampled_from(_COMMAND_OPTIONS[command]), max_size=4, unique=True))
    if command == "trade" and "--vary" not in names:
        names.append("--vary")
    argv = [command]
    for name in names:
        argv += [name, str(draw(_OPTION_VALUES[name]))]
    argv += draw(st.lists(st.sampled_from(_FLAGS[command]), max_size=2, unique=True))
    return argv


@settings(max_examples=10 * settings.default.max_examples)
@given(argv=command_lines())
def test_every_commands_options_are_checked_up_front(argv):
    """Each command line either reaches the computation (stubbed) with every option applying,
    or ends with one line and exit status 2 before it; an option that does not apply
    (with --estimator, with --scheduler) is never ignored."""
    given_options = set(argv[1::2]) | set(argv)
    with tempfile.TemporaryDirectory() as tmp:
        ws = _workspace(tmp, {})
        (ws / "c.opm").write_text(_base_opm(), encoding="utf-8")
        with _stubbed():
            try:
                code, out, err = _call(argv, ws)
            except _Reached:
                code = None
    event(f"{argv[0]}: {'reached' if code is None else f'exit {code}'}")
    if code is None:
        if "--estimator" in given_options or "--event" in given_options:
            assert not {"--" + a.replace("_", "-") for a in NOT_WITH_ESTIMATOR} & given_options, argv
        if "--scheduler" in given_options:
            assert not {"--" + a.replace("_", "-") for a in NOT_WITH_SCHEDULER} & given_options, argv
    else:
        _one_line_error(code, out, err)


_STEPS = [(i, (int(m) - 51544) * 86400.0 + float(o)) for i, (m, o) in
          enumerate(zip(leap_seconds().mjd, leap_seconds().tai_minus_utc_s)) if i > 0]


@settings(max_examples=10 * settings.default.max_examples)
@given(step=st.sampled_from(_STEPS), offset_us=st.integers(-3_000_000, 3_000_000), sub_us=st.floats(-0.49, 0.49))
def test_leap_seconds_round_trip_at_every_rounding(step, offset_us, sub_us):
    """Around each step of the IERS table: an instant written as UTC text (microseconds) reads
    back within half a microsecond, and UTC text with microseconds round-trips exactly."""
    _, start_tai_s = step
    t = start_tai_s + (offset_us + sub_us) * 1e-6
    text = tai_s_to_utc_iso(t)
    resolution = 0.5e-6 + 4 * np.spacing(abs(t))  # half the last digit, and the float's own
    assert abs(utc_iso_to_tai_s(text) - t) <= resolution, (t, text)
    exact = tai_s_to_utc_iso(start_tai_s + offset_us * 1e-6)
    assert tai_s_to_utc_iso(utc_iso_to_tai_s(exact)) == exact


@settings(max_examples=2 * settings.default.max_examples)
@given(step=st.sampled_from(_STEPS[-8:]), offset_us=st.integers(-2_000_000, 2_000_000),
       sub_us=st.floats(-0.49, 0.49), burn_us=st.integers(0, 3_000_000))
def test_written_opm_epochs_agree_with_the_maneuver_epochs(step, offset_us, sub_us, burn_us):
    """An OPM written with its state and a maneuver near a leap second reads back with the
    maneuver as far after the state as it was (to the microsecond of the files)."""
    _, start_tai_s = step
    t = start_tai_s + (offset_us + sub_us) * 1e-6
    burn = ccsds.Maneuver(t + burn_us * 1e-6, (0.0, 0.001, 0.0))
    state = ccsds.OpmState("C", "C", t, np.array([7e6, 0.0, 0.0]), np.array([0.0, 7.5e3, 0.0]), maneuvers=(burn,))
    back = opm.read_opm_text(ccsds.opm_text(state, "FUZZ", t))
    assert abs(back.epoch_tai_s - t) <= 0.5e-6 + 4 * np.spacing(abs(t))
    assert abs((back.maneuvers[0].epoch_ignition_tai_s - back.epoch_tai_s) - burn_us * 1e-6) <= 1e-6 + 1e-7
