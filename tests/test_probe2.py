"""The second hostile probe (issue 20): one test per defect, each asserting the exact message
and exit status, and the properties behind them (one way into a mission for every command,
options refused where they do not apply, honest intervals, atomic export, leap seconds).

The commands' heavy library calls are replaced by a stub that records the mission it was
given (:func:`reach`), so that what is tested here, the checks before any computation, stays
fast; the few tests that compute say so."""

import errno
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from childproc import interrupt, interruptible, python_child, safesep_child_code, wait_for
from missionfile import write_mission
from safesep.io.formats import ccsds
from safesep.cli import main
from safesep.constants import MU_EARTH_M3_S2, R_EARTH_M
from safesep.mission.schema import HardBody, MissionError
from safesep.mission.files import default_mission
from safesep.engine.stats import wilson_interval
from safesep.physics.timescales import tai_s_to_utc_iso, utc_iso_to_tai_s

SRC = str(Path(__file__).resolve().parents[1] / "src")

#: The OPM carrier's altitude [m]: far from the built-in mission's 515 km.
OPM_ALTITUDE_M = 700e3
#: The mean altitude from the OPM's osculating state agrees with it to this (first-order J2 map).
TEN_KILOMETRES = 10e3


def opm_text(r_m=None, v_m_s=None, epoch="2026-03-01T12:00:00.000"):
    """A KVN OPM of a circular 700 km, 97.4 deg orbit (or of the state given)."""
    a = R_EARTH_M + OPM_ALTITUDE_M
    inc = math.radians(97.4)
    v = math.sqrt(MU_EARTH_M3_S2 / a)
    r_m = np.array([a, 0.0, 0.0]) if r_m is None else np.asarray(r_m, dtype=float)
    v_m_s = np.array([0.0, v * math.cos(inc), v * math.sin(inc)]) if v_m_s is None else np.asarray(v_m_s, dtype=float)
    with np.errstate(all="ignore"):
        state = ccsds.OpmState("CARRIER-700", "2026-001A", utc_iso_to_tai_s(epoch), r_m, v_m_s)
        return ccsds.opm_text(state, "PROBE", utc_iso_to_tai_s(epoch))


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


class Reached(Exception):
    """Raised by a stub in place of a command's computation: every check before it passed."""


def reach(monkeypatch, seen):
    """Replace every command's computation by a stub that records its mission in ``seen``. The
    modules that bind these functions at import are imported first: none binds a stub."""
    import safesep.api, safesep.campaign.plan, safesep.studies.design.designchart, safesep.studies.pipeline  # noqa: E401, F401
    from safesep.campaign import summary as campaigncli
    from safesep.mission import design
    from safesep.io import export
    from safesep.engine import montecarlo
    from safesep.studies.design import optimize, trade
    from safesep.studies.risk import rare
    from safesep.report import run as report
    from safesep.truth import fidelity as validate

    def stub(name):
        def f(mission=None, *args, **kwargs):
            seen[name] = mission
            raise Reached(name)
        return f

    monkeypatch.setattr(design, "design_separation", stub("design"))
    monkeypatch.setattr(montecarlo, "run_montecarlo", stub("montecarlo"))
    monkeypatch.setattr(rare, "run_estimators", stub("estimators"))
    monkeypatch.setattr(validate, "run_validation", stub("validate"))
    monkeypatch.setattr(optimize, "optimize_design", stub("optimize"))
    monkeypatch.setattr(trade, "run_trade", stub("trade"))
    monkeypatch.setattr(export, "write_ccsds", stub("export"))
    monkeypatch.setattr(report, "run_and_write", stub("run"))
    monkeypatch.setattr(campaigncli, "campaign_summary", stub("campaign"))
    from safesep.report import failuremodes
    monkeypatch.setattr(failuremodes, "analyse_failure_modes", stub("contingency"))


#: Every command that takes a mission, with the options it needs.
COMMANDS = {"design": [], "montecarlo": [], "sweep": [], "validate": [], "optimize": [],
            "trade": ["--vary", "deployer.dv_m_s=1:1.5:2"], "export": ["-o", "plan"], "run": ["-o", "rep"],
            "campaign": [], "contingency": []}


def one_line(code, out, err, message):
    assert (code, out, err) == (2, "", f"safesep: error: {message}\n")


# --- 1. every command sees the mission's carrier_opm -----------------------------------------


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_uses_the_carrier_of_the_missions_opm(command, tmp_path, monkeypatch, capsys):
    (tmp_path / "p700").mkdir()
    (tmp_path / "p700" / "carrier.opm").write_text(opm_text())
    write_mission(tmp_path / "m.toml", 'carrier_opm = "p700/carrier.opm"\n')
    monkeypatch.chdir(tmp_path)
    seen = {}
    reach(monkeypatch, seen)
    with pytest.raises(Reached):
        main([command, str(tmp_path / "m.toml"), *COMMANDS[command]])
    (mission,) = seen.values()
    mission = getattr(mission, "mission", mission)  # a campaign's mission
    assert abs(mission.carrier.altitude_m - OPM_ALTITUDE_M) < TEN_KILOMETRES
    assert mission.epoch == "2026-03-01T12:00:00.000000" and mission.carrier.name == "CARRIER-700"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_uses_the_carrier_opm_option(command, tmp_path, monkeypatch, capsys):
    (tmp_path / "c.opm").write_text(opm_text())
    monkeypatch.chdir(tmp_path)
    seen = {}
    reach(monkeypatch, seen)
    with pytest.raises(Reached):
        main([command, "--carrier-opm", "c.opm", *COMMANDS[command]])
    (mission,) = seen.values()
    assert abs(getattr(mission, "mission", mission).carrier.altitude_m - OPM_ALTITUDE_M) < TEN_KILOMETRES


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_missing_opm_is_an_error_for_every_command(command, tmp_path, monkeypatch, capsys):
    write_mission(tmp_path / "m.toml", 'carrier_opm = "nope.opm"\n')
    monkeypatch.chdir(tmp_path)
    reach(monkeypatch, {})
    one_line(*run(capsys, command, tmp_path / "m.toml", *COMMANDS[command]), f"{tmp_path}/nope.opm: no such OPM file")


# --- 2. leap seconds at every rounding --------------------------------------------------------


def test_leap_second_epochs_round_in_tai():
    # The probe's two epochs (the leap second at the end of 2016, IERS Bulletin C 52).
    assert tai_s_to_utc_iso(utc_iso_to_tai_s("2016-12-31T23:59:60.9999996")) == "2017-01-01T00:00:00.000000"
    assert tai_s_to_utc_iso(utc_iso_to_tai_s("2016-12-31T23:59:59.9999996")) == "2016-12-31T23:59:60.000000"
    assert tai_s_to_utc_iso(utc_iso_to_tai_s("2016-12-31T23:59:60.4")) == "2016-12-31T23:59:60.400000"


def test_the_release_plan_at_a_leap_second_agrees_with_its_maneuver_epochs():
    """Computes: the release plan of a carrier at u1 at the probe's epoch (the epoch is the
    release), and of one 1e-11 deg before u1 (an OPM written at the release; it crashed)."""
    from safesep.io.export import release_plan

    for u_epoch in (88.0, 88.0 - 1e-11):
        m = default_mission().replace(epoch="2016-12-31T23:59:60.9999996", carrier={"u_epoch_deg": u_epoch})
        plan = release_plan(m)
        assert plan.release_epoch_utc == "2017-01-01T00:00:00.000000"
        burn2 = utc_iso_to_tai_s(plan.burn2_epoch_utc) - utc_iso_to_tai_s(plan.release_epoch_utc)
        assert abs(burn2 - plan.t2_s) <= 1e-6  # one microsecond, the files' resolution


# --- 3. options that do not apply are refused -------------------------------------------------


@pytest.mark.parametrize("option, value, why", [
    ("--samples-out", "x.npy", "the rare-event estimators write no per-sample file"),
    ("--checkpoint", "ckpt", "the rare-event estimators keep no checkpoint"),
    ("--scheduler", "tcp://192.0.2.1:8786", "the rare-event estimators run in this process"),
    ("--workers", "2", "the rare-event estimators run in this process"),
    ("--chunk-size", "4096", "the rare-event estimators draw in blocks of their own"),
    ("--executor", "processes", "the rare-event estimators run in this process")])
def test_an_option_the_estimators_do_not_use_is_refused(option, value, why, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    reach(monkeypatch, {})
    shown = repr(value) if not value.isdigit() else value
    one_line(*run(capsys, "montecarlo", "--estimator", "plain", option, value),
             f"{option} = {shown}: must be left out with --estimator ({why})")
    assert list(tmp_path.iterdir()) == []


def test_workers_with_a_scheduler_are_refused(monkeypatch, capsys):
    reach(monkeypatch, {})
    for command in ("montecarlo", "sweep", "validate", "run", "campaign"):
        one_line(*run(capsys, command, "--scheduler", "tcp://192.0.2.1:8786", "--workers", "2"),
                 "--workers = 2: must be left out with --scheduler (the cluster's workers run the chunks)")


# --- 4, 5. honest intervals -------------------------------------------------------------------


def test_one_sample_claims_no_precision(capsys):
    """Computes one sample of the conditional estimator."""
    code, out, err = run(capsys, "montecarlo", "--samples", "1", "--estimator", "conditional")
    assert code == 0 and err == ""
    line = next(x for x in out.splitlines() if x.startswith("approach_e2"))
    assert "[0.0000e+00, 1.0000e+00]" in line and line.split()[-3:-1] == ["n/a", "n/a"]
    assert "inf" not in out
    code, out, _ = run(capsys, "montecarlo", "--samples", "1", "--estimator", "conditional", "--json")
    d = json.loads(out)["probabilities"]["approach_e2"]
    assert d["ci95"] == [0.0, 1.0] and d["relative_error"] is None and d["effective_samples"] is None


@pytest.mark.parametrize("samples", [1, 2, 7, 200, 10 ** 5, 10 ** 9])
def test_a_wilson_interval_holds_its_estimate(samples):
    for count in {0, 1, samples // 2, samples - 1, samples}:
        lo, hi = wilson_interval(count, samples)
        assert 0.0 <= lo <= count / samples <= hi <= 1.0
    assert wilson_interval(0, samples)[0] == 0.0 and wilson_interval(samples, samples)[1] == 1.0


def test_no_contact_sampled_prints_no_inf(capsys):
    """Computes 200 samples of the plain estimator (contact: none sampled)."""
    code, out, err = run(capsys, "montecarlo", "--samples", "200", "--estimator", "plain", "--event", "contact")
    line = next(x for x in out.splitlines() if x.startswith("contact"))
    assert code == 0 and "0.0000e+00   [0.0000e+00, 1.8845e-02]" in line and "n/a" in line
    assert "inf" not in out


# --- 6. hard-body sizes ---------------------------------------------------------------------


def test_a_one_element_hard_body_list_is_refused(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"hard_body.carrier_m = \[1\] m: must be a radius"):
        HardBody(carrier_m=[1.0], deployed_m=1.0)
    (tmp_path / "m.toml").write_text("[hard_body]\ncarrier_m = [1.0]\n")
    one_line(*run(capsys, "design", tmp_path / "m.toml"), f"{tmp_path}/m.toml: hard_body.carrier_m = [1] m: must be "
             "a radius in (0, 1000] m or three box edges in (0, 1000] m")


# --- 7. export on a full disk ---------------------------------------------------------------


@pytest.mark.parametrize("existing", [False, True])
def test_export_on_a_full_disk_leaves_nothing(existing, tmp_path, monkeypatch, capsys):
    from safesep.io import export

    out = tmp_path / "plan"
    if existing:
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    texts = {f"{n}{x}": "text\n" for x in ("", ".xml") for n in export.CCSDS_FILES}
    monkeypatch.setattr(export, "release_plan", lambda mission, design=None, notes=(): None)
    monkeypatch.setattr(export, "ccsds_texts", lambda plan, sha, xml=False, **kw: {
        k: v for k, v in texts.items() if k.endswith(".xml") == xml})
    opened = []

    def full_open(path, *args, **kwargs):
        opened.append(path)
        if len(opened) == 6:  # the last of the six files does not fit
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return open(path, *args, **kwargs)

    monkeypatch.setattr(export, "open", full_open, raising=False)
    one_line(*run(capsys, "export", "-o", out, "--xml"), f"--output = '{out}': no space left on the device while "
             "writing the CCSDS files (No space left on device); nothing was kept")
    assert sorted(p.name for p in tmp_path.rglob("*")) == (["notes.txt", "plan"] if existing else [])


# --- 8. Ctrl-C ------------------------------------------------------------------------------


def test_validate_honours_ctrl_c(tmp_path):
    """Computes: a long validate, interrupted once it has started computing (its first batch of
    dispersed releases: the event, a file the child creates), in a child whose SIGINT is at its
    default whatever the suite inherited (tests/childproc.py)."""
    ready = tmp_path / "computing"
    code = safesep_child_code(["validate", "--samples", "20000"], ready, "safesep.truth.fidelity", "run_nonlinear")
    with interruptible(python_child(code), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as proc:
        wait_for(proc, ready)
        assert interrupt(proc) == (130, "", "safesep: interrupted\n")


# --- 9. input sizes -------------------------------------------------------------------------


def test_an_oversized_opm_and_mission_are_refused_before_parsing(tmp_path, capsys, monkeypatch):
    """Refused on their size alone: the size check's message (it is raised before the bytes are
    returned to any parser), and no TOML text above the limit parsed (a spy on the parser, where
    this test once bounded the wall time, which a busy machine can break)."""
    import tomllib

    parsed, loads = [], tomllib.loads
    monkeypatch.setattr(tomllib, "loads", lambda text, **kw: parsed.append(len(text)) or loads(text, **kw))
    big = tmp_path / "big.opm"
    body = opm_text()
    big.write_text("COMMENT padding\n" * 70_000 + body)
    one_line(*run(capsys, "design", "--carrier-opm", big), f"{big}: the OPM file is larger than the limit of "
             "1000000 bytes")
    (tmp_path / "m.toml").write_text("# padding\n" * 110_000)
    one_line(*run(capsys, "design", tmp_path / "m.toml"), f"{tmp_path}/m.toml: the mission file is larger than the "
             "limit of 1000000 bytes")
    assert parsed and max(parsed) <= 1_000_000  # the built-in mission only, never the padded file


# --- 11, 14. unphysical exponential atmospheres ---------------------------------------------


@pytest.mark.parametrize("h_ref_m, scale_height_m", [(500e3, 1.0), (500e3, 1e-300), (2e6, 1e3)])
def test_an_exponential_atmosphere_denser_than_air_is_refused(h_ref_m, scale_height_m, tmp_path, capsys):
    # rho_ref exp((h_ref - 100 km) / H) <= 1.225 kg/m^3 (sea-level air, U.S. Standard Atmosphere 1976)
    smallest = f"{(h_ref_m - 100e3) / math.log(1.225 / 6.967e-13):.1f}"
    write_mission(tmp_path / "m.toml", f'[dynamics]\ndensity_model = "exponential"\nrho_ref_kg_m3 = 6.967e-13\n'
                  f"h_ref_m = {h_ref_m!r}\nscale_height_m = {scale_height_m!r}\n")
    for command in ("validate", "export"):
        one_line(*run(capsys, command, tmp_path / "m.toml", *(["-o", tmp_path / "x"] if command == "export" else [])),
                 f"{tmp_path}/m.toml: dynamics.scale_height_m = {scale_height_m:g} m: must be >= {smallest} m "
                 f"(with rho_ref_kg_m3 = 6.967e-13 kg/m^3 at h_ref_m = {h_ref_m:g} m, a smaller scale height makes "
                 "the atmosphere denser than sea-level air, 1.225 kg/m^3, above 100 km)")


def test_run_on_a_full_disk_names_the_output_folder(tmp_path, monkeypatch, capsys):
    """Computes the design-check case (2000 samples). The per-sample file's free-space check is
    inside the report's partial folder: the error names -o as given, not that internal path."""
    import collections

    from safesep.engine import samplesout

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(samplesout.shutil, "disk_usage", lambda p: collections.namedtuple("U", "total used free")(
        10 ** 6, 10 ** 6 - 1000, 1000))
    code, out, err = run(capsys, "run", "-o", "rep", "--samples", "2000", "--workers", "1")
    assert (code, out) == (2, "") and err.startswith("safesep: error: --output = 'rep': must be on a file system ")
    assert err.endswith(" for the report; nothing was kept\n") and ".partial" not in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


# --- 12. trade --figure -----------------------------------------------------------------------


def test_trade_figure_suffix_is_checked_up_front(tmp_path, monkeypatch, capsys):
    reach(monkeypatch, {})
    (tmp_path / "out").mkdir()
    code, out, err = run(capsys, "trade", "--vary", "deployer.dv_m_s=1:1.5:2", "--figure", tmp_path / "out/fig.txt")
    assert (code, out) == (2, "") and err.startswith(f"safesep: error: --figure = '{tmp_path}/out/fig.txt': must be a "
                                                     "file name ending in a figure format (") and ".png" in err


# --- 13. states that are no orbit, one line and no warning ----------------------------------


@pytest.mark.parametrize("r_m, v_m_s, why", [
    ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "its position is 0 km from the Earth's centre, inside the Earth"),
    ([1e15, 0.0, 0.0], [0.0, 7.5e3, 0.0], "its position or velocity is beyond 1e9 km or 1e9 km/s"),
    ([7e6, 0.0, 0.0], [0.0, 2e4, 0.0], "its energy is not negative (an escape orbit)"),
    ([7e6, 0.0, 0.0], [7.5e3, 0.0, 0.0], "its velocity is zero or along the radius (no orbit plane)"),
    ([7e6, 0.0, 0.0], [0.0, math.inf, 0.0], "its position or velocity is not finite"),
    ([7e6, 0.0, 0.0], [0.0, math.nan, 0.0], "its position or velocity is not finite")])
def test_an_opm_state_that_is_no_orbit_gives_one_line(r_m, v_m_s, why, tmp_path, capsys):
    opm = tmp_path / "c.opm"
    opm.write_text(opm_text(r_m, v_m_s))
    with np.errstate(all="warn"):  # the command line's numpy settings: a warning would be printed
        one_line(*run(capsys, "design", "--carrier-opm", opm),
                 f"{opm}: the OPM's state is not a bound orbit about the Earth: {why}")


def test_a_huge_xml_attribute_gives_one_line(tmp_path, capsys):
    opm = tmp_path / "c.opm.xml"
    opm.write_text('<?xml version="1.0"?>\n<opm id="' + "x" * 20_000_000 + '" version="3.0"></opm>\n')
    code, out, err = run(capsys, "design", "--carrier-opm", opm)
    assert (code, out) == (2, "") and err.count("\n") == 1


def test_warnings_wait_for_the_result(monkeypatch, capsys):
    import warnings

    from safesep.mission import design

    def warns_then_fails(mission, *a, **k):
        warnings.warn("overflow encountered in exp", RuntimeWarning)
        raise MissionError("mission: something the user gave")

    monkeypatch.setattr(design, "design_separation", warns_then_fails)
    one_line(*run(capsys, "design"), "mission: something the user gave")


# --- 15. XML entities -------------------------------------------------------------------------


def test_xml_entities_are_refused_by_name(tmp_path, capsys):
    head = '<?xml version="1.0"?>\n'
    body = ('<opm id="CCSDS_OPM_VERS" version="3.0"><header><CREATION_DATE>2026-01-01T00:00:00</CREATION_DATE>'
            "<ORIGINATOR>X</ORIGINATOR></header>\n<body><segment><metadata><OBJECT_NAME>&name;</OBJECT_NAME>"
            "</metadata></segment></body></opm>\n")
    declared, undeclared = tmp_path / "a.opm.xml", tmp_path / "b.opm.xml"
    declared.write_text(head + '<!DOCTYPE opm [<!ENTITY name "SAT">]>\n' + body)
    undeclared.write_text(head + body)
    one_line(*run(capsys, "design", "--carrier-opm", declared), f"{declared}: line 4: XML entities (and DOCTYPE "
             "declarations) are refused in an OPM; write the values themselves")
    one_line(*run(capsys, "design", "--carrier-opm", undeclared), f"{undeclared}: line 3: XML entities are refused in "
             "an OPM (Entity 'name' not defined, line 3, column 45)")


# --- found by the extended fuzz: incomplete maneuver blocks -----------------------------------


def _with_maneuver_lines(edit):
    t = utc_iso_to_tai_s("2026-03-01T12:00:00.000")
    a = R_EARTH_M + OPM_ALTITUDE_M
    state = ccsds.OpmState("C", "C", t, np.array([a, 0.0, 0.0]), np.array([0.0, 0.0, math.sqrt(MU_EARTH_M3_S2 / a)]),
                           maneuvers=(ccsds.Maneuver(t + 100.0, (0.0, 0.001, 0.0), 0.0, 0.0),))
    lines = ccsds.opm_text(state, "PROBE", t).splitlines()
    return "\n".join(edit(lines)) + "\n", next(i for i, x in enumerate(lines, 1) if x.startswith("MAN_EPOCH"))


@pytest.mark.parametrize("edit, message", [
    (lambda ls: [x for x in ls if not x.startswith("MAN_EPOCH")], "line {n}: MAN_DURATION before MAN_EPOCH_IGNITION, "
     "expected a maneuver block opened by MAN_EPOCH_IGNITION"),
    (lambda ls: [x for x in ls if not x.startswith("MAN_DV_2")], "line {n}: maneuver block without MAN_DV_2, expected "
     "MAN_EPOCH_IGNITION, MAN_REF_FRAME, MAN_DV_1, MAN_DV_2, MAN_DV_3 (MAN_DURATION and MAN_DELTA_MASS may be left out)"),
    (lambda ls: [y for x in ls for y in ([x, x] if x.startswith("MAN_DV_1") else [x])],
     "line {m}: MAN_DV_1 twice in one maneuver block, expected it once")])
def test_an_incomplete_maneuver_block_gives_one_line(edit, message, tmp_path, capsys):
    text, n = _with_maneuver_lines(edit)
    m = next(i for i, x in enumerate(text.splitlines(), 1) if x.startswith("MAN_DV_1")) + 1
    (tmp_path / "c.opm").write_text(text)
    one_line(*run(capsys, "design", "--carrier-opm", tmp_path / "c.opm"),
             f"{tmp_path}/c.opm: " + message.format(n=n, m=m))  # a dropped line: the next one takes its number


def test_a_finished_command_line_ignores_a_late_ctrl_c():
    """Once the command has printed its result, a Ctrl-C during the interpreter's exit does not
    end it by the signal (rc -2 after a complete output): main() ignores it as it returns."""
    code = ("import signal, sys; sys.argv = ['safesep', 'schema']; from safesep.cli import main; "
            "code = main(); print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN, file=sys.stderr); sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": SRC}, capture_output=True,
                          text=True, timeout=60)
    assert (done.returncode, done.stderr) == (0, "True\n") and json.loads(done.stdout)


def test_an_export_whose_carrier_cannot_reach_u2_names_the_users_k(tmp_path, capsys):
    """Computes a short propagation: a 150 km carrier in a dense atmosphere (1e-6 kg/m^3) falls
    before it reaches u2; the error shows the user's k (3), not the angle to go. (The release
    itself is where the mean elements, advanced secularly from the epoch, reach u1: issue 22's
    one nominal, no propagation.)"""
    write_mission(tmp_path / "m.toml", "[carrier]\naltitude_m = 150e3\nu_epoch_deg = 90.0\n[drag]\ndensity_kg_m3 = 1e-6\n")
    one_line(*run(capsys, "export", tmp_path / "m.toml", "-o", tmp_path / "x"), "aim.k = 3: must be "
             "reached by the carrier's mean argument of latitude (the carrier's propagation from the epoch failed: "
             "burn time before the release or not found)")
    assert not (tmp_path / "x").exists()
