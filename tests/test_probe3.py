"""The third hostile probe (issue 36), the parts outside the campaign: every case it found gets
the exact one-line message and exit status 2 (or the corrected number).

Carrier files as other tools write them are read against Orekit: every OPM of Orekit's own test
resources (tests/data/orekit_ccsds/, copied from CS-SI/Orekit) is accepted or refused with one
line saying why it cannot be used, and each frame safesep rotates (TOD, MOD, TEME, GTOD, ITRF)
agrees with Orekit's transformation to GCRF (Orekit's Earth orientation fed with skyfield's UT1,
no polar motion, as safesep uses it).
"""

import contextlib
import hashlib
import json
import math
import os
import re
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

from childproc import interruptible, python_child
from missionfile import ORBIT_KEYS, write_mission
from safesep.cli import main
from safesep.constants import MU_EARTH_M3_S2, R_EARTH_M
from safesep.io.formats.frames import to_inertial
from safesep.io.formats.opm import read_opm_text
from safesep.physics.timescales import leap_seconds, utc_iso_to_tai_s

ROOT = Path(__file__).resolve().parents[1]
OREKIT_FILES = ROOT / "tests" / "data" / "orekit_ccsds"
CARRIERS = ROOT / "examples" / "carriers"
TLE = ("1 99901U 25001A   25365.50000000  .00001200  00000-0  21000-3 0  9991",
       "2 99901  97.4400  20.0000 0012000  90.0000  40.0000 15.17200000 23452")

one_millimetre = 1e-3
five_centimetres = 0.05
ten_centimetres = 0.1
#: Orekit's TEME comes from the IAU 1980 nutation, skyfield's from IAU 2000A: metres apart.
two_metres = 2.0


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys, message, *argv):
    """``safesep argv`` ends with exactly ``safesep: error: message`` and exit status 2, no output."""
    assert run(capsys, *argv) == (2, "", f"safesep: error: {message}\n")


@pytest.fixture
def mission_file(tmp_path):
    """``mission_file(changes, drop=())``: the built-in mission with TOML ``changes`` at tmp_path/m.toml."""
    return lambda changes="", drop=(): write_mission(tmp_path / "m.toml", changes, drop)


# --- 2. deployer.offset_rtn_m ----------------------------------------------------------------

@pytest.mark.parametrize("value, shown", [("[nan, 0.0, 0.0]", "[nan, 0, 0]"), ("[0.0, inf, 0.0]", "[0, inf, 0]"),
                                          ("[1e300, 0.0, 0.0]", "[1e+300, 0, 0]"), ("[0.0, 0.0, -1e7]", "[0, 0, -1e+07]")])
def test_a_deployer_offset_outside_its_range_is_refused(value, shown, mission_file, capsys):
    path = mission_file(f"[deployer]\noffset_rtn_m = {value}\n")
    refused(capsys, f"{path}: deployer.offset_rtn_m = {shown} m: must be three numbers in [-1000, 1000] m",
            "design", path)


def test_a_deployer_offset_inside_its_range_is_used(mission_file, capsys):
    path = mission_file("[deployer]\noffset_rtn_m = [0.3, -1000.0, 1000.0]\n")
    assert run(capsys, "design", path, "--json")[0] == 0


# --- 7. waivers ---------------------------------------------------------------------------

@pytest.mark.parametrize("key, value, message", [
    ("eq22_lower_bound_waiver", "'   '", "acceptance.eq22_lower_bound_waiver = '   ': must be a reason in words, not "
                                       "blank"),
    ("eq22_lower_bound_waiver_owner", '" \\t"', "acceptance.eq22_lower_bound_waiver_owner = ' \\t': must be a name "
                                              "or role in words, not blank"),
    ("eq22_lower_bound_waiver_date", "'2015-13-45'", "acceptance.eq22_lower_bound_waiver_date = '2015-13-45': must be "
                                                   "a date of the calendar, YYYY-MM-DD (month 01-12, a day of that "
                                                   "month)"),
    ("eq22_lower_bound_waiver_date", "'2015-02-29'", "acceptance.eq22_lower_bound_waiver_date = '2015-02-29': must be "
                                                   "a date of the calendar, YYYY-MM-DD (month 01-12, a day of that "
                                                   "month)")])
def test_a_blank_or_impossible_waiver_is_refused(key, value, message, mission_file, capsys):
    path = mission_file(f"[acceptance]\n{key} = {value}\n")
    refused(capsys, f"{path}: {message}", "design", path)


# --- 8. an OMM or OPM read once: its SHA-256 is that of what was read ------------------------

@contextlib.contextmanager
def pipe_of(data):
    """A path that reads ``data`` once, as the shell's ``<(cat f)`` gives it."""
    r, w = os.pipe()
    os.write(w, data)
    os.close(w)
    try:
        yield f"/dev/fd/{r}"
    finally:
        os.close(r)


@pytest.mark.parametrize("option, path", [("--carrier-omm", CARRIERS / "tle_carrier.omm"),
                                          ("--carrier-omm", CARRIERS / "tle_carrier.omm.xml")])
def test_an_omm_through_a_pipe_is_hashed_as_read(option, path, capsys):
    data = path.read_bytes()
    with pipe_of(data) as piped:
        code, out, err = run(capsys, "design", option, piped)
    assert code == 0
    assert f"carrier OMM: SHA-256 {hashlib.sha256(data).hexdigest()}" in err
    assert hashlib.sha256(b"").hexdigest() not in err


def test_an_opm_through_a_pipe_is_hashed_as_read(capsys):
    from test_probe2 import opm_text

    data = opm_text().encode()
    with pipe_of(data) as piped:
        code, _, err = run(capsys, "design", "--carrier-opm", piped)
    assert code == 0 and f"(SHA-256 {hashlib.sha256(data).hexdigest()}, epoch" in err


def test_a_mission_file_through_a_pipe_is_read_once_and_hashed_as_read(tmp_path, capsys):
    """A pipe gives its bytes once: the mission's every later read (here export's document SHA-256)
    sees the bytes of the first (safesep.errors.read_user_bytes)."""
    pytest.importorskip("ccsds_ndm")
    data = write_mission(tmp_path / "m.toml").read_bytes()
    with pipe_of(data) as piped:
        code, _, err = run(capsys, "export", piped, "-o", tmp_path / "plan")
    assert code == 0, err
    assert f"mission file SHA-256: {hashlib.sha256(data).hexdigest()}" in (tmp_path / "plan" / "carrier.opm").read_text()


# --- 9. the release's window: the leap seconds and a TLE's 30 days ---------------------------

def test_a_release_past_the_leap_second_table_is_refused(mission_file, capsys):
    expires = leap_seconds().expires
    path = mission_file("[deployer]\nrelease_revolution = 100000\n")
    code, out, err = run(capsys, "design", path)
    assert (code, out) == (2, "") and err.count("\n") == 1
    assert err.startswith(f"safesep: error: deployer.release_revolution = 100000: must be a mission that ends before "
                          f"{expires} (the leap-second table of astropy-iers-data expires then; update the package): "
                          "its E24 is 2044-")


def test_an_epoch_whose_e24_passes_the_leap_second_table_is_refused(mission_file, capsys):
    day = leap_seconds().expires
    path = mission_file(f'epoch = "{day.fromordinal(day.toordinal() - 1)}T12:00:00.000"\n')
    code, out, err = run(capsys, "design", path)
    assert (code, out) == (2, "") and err.startswith(f"safesep: error: epoch = '{day.fromordinal(day.toordinal() - 1)}"
                                                     f"T12:00:00.000': must be a mission that ends before {day} ")


def test_a_tle_carried_past_its_30_days_by_release_revolutions_is_refused(mission_file, capsys):
    path = mission_file(f"carrier_tle = {json.dumps(TLE)}\n[deployer]\nrelease_revolution = 600\n")
    refused(capsys, "deployer.release_revolution = 600: must be a release within 30 days of the carrier TLE's epoch "
            "2025-12-31T12:00:00.000 UTC (SGP4 is a model for days); the release, 2026-02-09T14:12:19.243 UTC, is "
            "40.09 days after it", "design", path)
    path = mission_file(f"carrier_tle = {json.dumps(TLE)}\n[deployer]\nrelease_revolution = 400\n")
    assert run(capsys, "design", path)[0] == 0  # 26.4 days after the TLE's epoch


# --- lesser: the file's own carrier source, u1_in_contacts, space weather, NRLMSIS ------------

def test_an_orbit_field_beside_the_files_carrier_tle_is_refused(mission_file, capsys):
    path = mission_file(f"carrier_tle = {json.dumps(TLE)}\n[carrier]\naltitude_m = 515e3\n")
    refused(capsys, f"{path}: [carrier] altitude_m = 515000.0 m: must be left out with carrier_tle (the TLE, "
            "propagated to the epoch, gives the carrier's orbit)", "design", path)


def test_the_epoch_beside_the_files_carrier_opm_is_refused(mission_file, tmp_path, capsys):
    from test_probe2 import opm_text

    (tmp_path / "c.opm").write_text(opm_text())
    path = mission_file('carrier_opm = "c.opm"\nepoch = "2026-01-01T00:00:00.000"\n')
    refused(capsys, f"{path}: epoch = '2026-01-01T00:00:00.000' UTC: must be left out with carrier_opm (the OPM's "
            "state gives the carrier's orbit and the epoch)", "design", path)


def test_u1_in_contacts_without_u1_free_is_refused(mission_file, capsys):
    path = mission_file("[optimize]\nu1_in_contacts = true\n")
    refused(capsys, f"{path}: optimize.u1_in_contacts = true: must be used with optimize.u1_free = true (it restricts "
            "the search of a free u1 to the ground contacts; with u1_free = false u1 is the mission's)", "design", path)


def _nrlmsis(tmp_path, rows):
    (tmp_path / "sw.csv").write_text("DATE,AP_AVG,F10.7_OBS,F10.7_OBS_CENTER81\n" + "".join(r + "\n" for r in rows))
    return write_mission(tmp_path / "m.toml", '[drag]\nmodel = "nrlmsis"\nspace_weather_file = "sw.csv"\n',
                         drop=("drag.density_kg_m3",))


def test_a_day_twice_in_a_space_weather_file_is_refused(tmp_path, capsys):
    path = _nrlmsis(tmp_path, ["2025-12-31,5,140.0,150.0", "2026-01-01,7,160.0,151.0", "2025-12-31,9,141.0,150.0"])
    refused(capsys, f"drag.space_weather_file = '{tmp_path}/sw.csv': must be a file with one row per day (2025-12-31 "
            "is on lines 2 and 4)", "design", path)


@pytest.mark.parametrize("rows, message", [
    (["2025-12-31,5,540.0,150.0", "2026-01-01,7,160.0,151.0"], "F10.7_OBS on 2025-12-31 is in [50, 400] sfu (the range "
     "of drag.f107_sfu); it reads 540 sfu"),
    (["2025-12-31,5,140.0,150.0", "2026-01-01,7,160.0,30.0"], "F10.7_OBS_CENTER81 on 2026-01-01 is in [50, 400] sfu "
     "(the range of drag.f107a_sfu); it reads 30 sfu"),
    (["2025-12-31,5,140.0,150.0", "2026-01-01,700,160.0,151.0"], "AP_AVG on 2026-01-01 is in [0, 400] (the range of "
     "drag.ap); it reads 700")])
def test_a_space_weather_value_out_of_range_names_the_file_and_the_day(rows, message, tmp_path, capsys):
    path = _nrlmsis(tmp_path, rows)
    refused(capsys, f"drag.space_weather_file = '{tmp_path}/sw.csv': must be a file whose {message}", "design", path)


def test_an_exponential_density_with_nrlmsis_is_refused_by_design_as_by_validate(tmp_path, capsys):
    path = write_mission(tmp_path / "m.toml", '[drag]\nmodel = "nrlmsis"\nf107_sfu = 150.0\nf107a_sfu = 150.0\n'
                         'ap = 10.0\n[dynamics]\ndensity_model = "exponential"\nrho_ref_kg_m3 = 6.967e-13\n'
                         'h_ref_m = 500e3\nscale_height_m = 63822.0\n', drop=("drag.density_kg_m3",))
    message = (f"{path}: dynamics.density_model = 'exponential': must be 'constant' with drag.model = 'nrlmsis' (the "
               "nonlinear model takes the NRLMSIS field)")
    for command in ("design", "validate"):
        refused(capsys, message, command, path)


# --- the OMM: leap seconds, XML without its parts, DOCTYPE, an empty OBJECT_ID -----------------

def _omm_with(tmp_path, suffix, old, new):
    source = {".omm": "tle_carrier.omm", ".xml": "tle_carrier.omm.xml", ".csv": "tle_carrier.csv"}[suffix]
    text = (CARRIERS / source).read_text()
    assert old in text
    path = tmp_path / f"c{suffix}"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("suffix, old", [(".omm", "EPOCH = 2025-12-31T12:00:00.000000"),
                                         (".xml", "<EPOCH>2025-12-31T12:00:00.000000</EPOCH>"),
                                         (".csv", "2025-12-31T12:00:00.000000")])
def test_an_omm_epoch_in_a_leap_second_is_one_line(suffix, old, tmp_path, capsys):
    path = _omm_with(tmp_path, suffix, old, old.replace("2025-12-31T12:00:00.000000", "2016-12-31T23:59:60.5"))
    line = next(n for n, x in enumerate(path.read_text().splitlines(), 1) if "23:59:60.5" in x)
    where = "" if suffix == ".csv" else f"line {line}: "  # a CSV row has its keywords in the header
    refused(capsys, f"{path}: {where}EPOCH = 2016-12-31T23:59:60.5, expected an epoch outside a leap second (SGP4 "
            "counts days of 86400 s, which have no second 60)", "design", "--carrier-omm", path)


@pytest.mark.parametrize("part", ["metadata", "meanElements", "tleParameters"])
def test_an_xml_omm_segment_without_a_part_is_one_line(part, tmp_path, capsys):
    text = (CARRIERS / "tle_carrier.omm.xml").read_text()
    path = tmp_path / "c.xml"
    path.write_text(re.sub(rf"<{part}>.*?</{part}>", "", text, flags=re.S))
    shown = {"metadata": "<metadata>", "meanElements": "<data><meanElements>", "tleParameters": "<data><tleParameters>"}
    line = next(n for n, x in enumerate(text.splitlines(), 1) if "<segment>" in x)
    refused(capsys, f"{path}: line {line}: the <segment> has no {shown[part]}, expected <metadata>, <data><meanElements> "
            "and <data><tleParameters> (CCSDS 502.0-B-3 OMM: SGP4's elements)", "design", "--carrier-omm", path)


def test_an_xml_omm_with_a_doctype_and_an_entity_is_refused_as_an_opm(tmp_path, capsys):
    text = (CARRIERS / "tle_carrier.omm.xml").read_text()
    name = re.search(r"<OBJECT_NAME>(.*?)</OBJECT_NAME>", text).group(1)
    path = tmp_path / "c.xml"
    path.write_text(text.replace("?>\n", '?>\n<!DOCTYPE omm [<!ENTITY n "EVIL">]>\n', 1)
                    .replace(f"<OBJECT_NAME>{name}</OBJECT_NAME>", "<OBJECT_NAME>&n;</OBJECT_NAME>"))
    line = next(n for n, x in enumerate(path.read_text().splitlines(), 1) if "&n;" in x)
    refused(capsys, f"{path}: line {line}: XML entities (and DOCTYPE declarations) are refused in an OMM; write the "
            "values themselves", "design", "--carrier-omm", path)


@pytest.mark.parametrize("name, line", [("OMM-empty-object-id.txt", 6), ("OMM-empty-object-id.xml", 11)])
def test_an_omm_with_an_empty_object_id_names_the_object_id(name, line, capsys):
    path = OREKIT_FILES / name
    refused(capsys, f"{path}: line {line}: OBJECT_ID is empty, expected the carrier's identifier (e.g. its "
            "international designator 1998-067A)", "design", "--carrier-omm", path)


def test_an_xml_omm_in_a_namespace_is_read_as_without(tmp_path, capsys):
    path = tmp_path / "ns.xml"
    path.write_text((CARRIERS / "tle_carrier.omm.xml").read_text().replace("<omm ", '<omm xmlns="urn:ccsds:ndm" ', 1))
    plain = run(capsys, "design", "--carrier-omm", CARRIERS / "tle_carrier.omm.xml", "--json")[1]
    code, out, _ = run(capsys, "design", "--carrier-omm", path, "--json")
    assert code == 0 and json.loads(out)["a_m"] == json.loads(plain)["a_m"]


def test_an_object_id_too_long_for_the_carrier_names_the_object_id(tmp_path, capsys):
    path = tmp_path / "c.omm"
    path.write_text(re.sub(r"OBJECT_ID = .*", "OBJECT_ID = " + "X" * 80, (CARRIERS / "tle_carrier.omm").read_text()))
    refused(capsys, f"{path}: the OMM's OBJECT_ID = '{'X' * 70}': must be 1 to 64 characters (it names the carrier, "
            "carrier.object_id)", "design", "--carrier-omm", path)


def test_a_unit_with_a_huge_power_is_no_unit():
    from safesep.io.formats.opm import parse_unit

    assert parse_unit("km^99999") is None and parse_unit("km**3/s**2") == (1e9, {"m": 3, "s": -2})


# --- full disk under stdout -----------------------------------------------------------------

FULL = "safesep: error: stdout: no space left on device: the output was not written in full\n"


@pytest.mark.parametrize("argv", [["schema"], ["sweep", "--samples", "1000"], ["windows", "--days", "0.05", "--json"],
                                  ["contingency", "--samples", "2", "--json"]], ids=lambda a: " ".join(a))
def test_printing_to_a_full_disk_is_one_line(argv, monkeypatch, capsys):
    if argv[0] == "contingency":  # its computation is numerical (the printing is what is checked here)
        from safesep.report import failuremodes

        monkeypatch.setattr(failuremodes, "analyse_failure_modes", lambda *a, **k: ({"cases": ["x" * 100000]}, None, None))
    with open("/dev/full", "w") as full:  # the full device: every write fails with ENOSPC
        with contextlib.redirect_stdout(full):
            code = main(argv)
        with contextlib.suppress(OSError):  # the buffer it could not write
            full.close()
    assert (code, capsys.readouterr().err) == (2, FULL)


def test_the_program_on_a_full_disk_ends_with_one_line_and_status_2():
    """As the console script runs: nothing more at the interpreter's exit (its own flush of stdout)."""
    code = "import sys; from safesep.cli import main; sys.argv = ['safesep', 'schema']; sys.exit(main())"
    with open("/dev/full", "w") as full, interruptible(python_child(code), stdout=full, stderr=subprocess.PIPE,
                                                       text=True) as proc:
        _, err = proc.communicate(timeout=120)
    assert (proc.returncode, err) == (2, FULL)


# --- the command line: no orbit with a carrier file, --truth-samples, run's note ---------------

@pytest.mark.parametrize("option, path", [("--carrier-tle", None), ("--carrier-omm", CARRIERS / "tle_carrier.omm")])
def test_a_mission_without_orbit_takes_its_carrier_from_the_command_line(option, path, tmp_path, capsys):
    if path is None:
        path = tmp_path / "c.tle"
        path.write_text("\n".join(TLE) + "\n")
    mission = write_mission(tmp_path / "m.toml", drop=ORBIT_KEYS)
    code, out, err = run(capsys, "design", mission, option, path, "--json")
    assert code == 0 and abs(json.loads(out)["a_m"] - (R_EARTH_M + 512e3)) < 10e3
    refused(capsys, f"{mission}: missing [carrier] altitude_m: altitude above R_E [m]; a mission file must give every "
            "physical parameter (only numerical settings default)", "design", mission)


def test_truth_samples_above_the_samples_is_refused(tmp_path, capsys):
    refused(capsys, "--truth-samples = 5000: must be at most the report's samples, 200 (--samples or "
            "montecarlo.samples): the safety case takes its samples from the report's",
            "run", "--samples", "200", "--truth-samples", "5000", "-o", tmp_path / "rep")
    assert not (tmp_path / "rep").exists()


def test_run_without_the_ccsds_extra_says_nothing_before_an_error(tmp_path, monkeypatch, capsys):
    import safesep.io.formats.ccsds
    import safesep.report.run
    from safesep.errors import OutputError

    monkeypatch.setattr(safesep.io.formats.ccsds, "ndm_available", lambda: False)

    def failing(study, out_dir, **kw):
        raise OutputError("--output: the disk is full")

    monkeypatch.setattr(safesep.report.run, "run_and_write", failing)
    refused(capsys, "--output: the disk is full", "run", "-o", tmp_path / "rep")


# --- a 100-station contact search without a fitting contact -----------------------------------

def test_a_100_station_contact_search_without_a_fit_is_one_line(mission_file, capsys):
    stations = ", ".join(f'{{name = "S{i}", latitude_deg = {-60 + 1.2 * i:.1f}, longitude_deg = {(37 * i) % 360 - 180}.0, '
                         f"altitude_m = 0.0, min_elevation_deg = 5.0}}" for i in range(100))
    path = mission_file(f'ground_station = [{stations}]\n[deployer]\nu1_deg = "contact"\n[contact]\n'
                        "release_margin_s = 3600.0\nsearch_days = 3.0\n")
    code, out, err = run(capsys, "design", path)
    assert (code, out) == (2, "")
    assert re.fullmatch(r"safesep: error: deployer\.u1_deg = 'contact': must be a contact of a ground station that "
                        r"fits within contact\.search_days = 3 d of the epoch \([0-9]{4} contacts, none with the "
                        r"release contact\.release_margin_s = 3600 s after its start and before its end\)\n", err), err


# --- carrier files as other tools write them: Orekit's own OPMs --------------------------------

_ECCENTRIC = "the OPM's carrier orbit is outside the model: carrier.eccentricity = {e}: must be in [0, 0.01)"
_CENTER = "line {n}: CENTER_NAME = {c}, expected EARTH (the carrier's state about the Earth's centre)"
_TIME = "line {n}: TIME_SYSTEM = {t}, expected one of UTC, TAI, TT, GPS"
_FRAME = ("line {n}: REF_FRAME = ZZRF, expected a frame safesep can rotate into its inertial one (EME2000, GCRF, ICRF, "
          "TOD, MOD, TEME, GTOD, TDR, ITRF; ITRF realisations such as ITRF2000)")
#: Orekit's OPM test files: why each cannot be a carrier (its eccentricity where it is an orbit
#: far from near-circular: about 0.73 and 0.59 for the LEO examples, 0.0208 for the GEO ones).
OREKIT_OPMS = {
    "OPM-dummy-earth-barycenter.txt": _CENTER.format(n=6, c="EARTH         BARYCENTER"),
    "OPM-dummy-earth-dash-moon-barycenter.txt": _CENTER.format(n=6, c="Earth-Moon Barycenter"),
    "OPM-dummy-earth-moon-barycenter.txt": _CENTER.format(n=6, c="Earth Moon Barycenter"),
    "OPM-dummy-emb.txt": _CENTER.format(n=6, c="EMB"),
    "OPM-dummy-moon-EME2000.txt": _CENTER.format(n=6, c="MOON"),
    "OPM-dummy-solar-system-barycenter.txt": _CENTER.format(n=6, c="SOLAR SYSTEM BARYCENTER"),
    "OPM-dummy-ssb.txt": _CENTER.format(n=6, c="SSB"),
    "OPM-frame-mapper-gcrf.txt": _ECCENTRIC.format(e=0.0208138),
    "OPM-incompatible-units.txt": "line 20: SOLAR_RAD_AREA in [s], expected an area ([m**2] or another unit of it)",
    "OPM-no-designator.txt": _TIME.format(n=11, t="GMST"),
    "OPM-non-standard-units.txt": _TIME.format(n=12, t="GMST"),
    "OPM-number-format-error.txt": _TIME.format(n=8, t="MET"),
    "OPM-unknown-center.txt": _CENTER.format(n=11, c="UNKNOWN-CENTER"),
    "OPM-unknown-frame-mapper.txt": _FRAME.format(n=12),
    "OPM-unknown-frame.txt": _FRAME.format(n=7),
    "OPM-wrong-keyword.txt": "line 11: unknown keyword WRONG_KEYWORD (CCSDS 502.0-B-3 OPM, Tables 3-1 to 3-3)",
    "OPMExample1.txt": _ECCENTRIC.format(e=0.731227),  # ITRF2000
    "OPMExample2.txt": _ECCENTRIC.format(e=0.0208138),  # TOD, a J2000 maneuver
    "OPMExample3.txt": _ECCENTRIC.format(e=0.590415),  # TOD
    "OPMExample3.xml": _ECCENTRIC.format(e=0.590415),
    "OPMExample4.txt": _ECCENTRIC.format(e=0.0208138),
    "OPMExample5.txt": _ECCENTRIC.format(e=0.0208138),  # GPS time, an EME2000 maneuver
    "OPMExample6.txt": _TIME.format(n=13, t="GMST"),
    "OPMExample7.txt": _CENTER.format(n=8, c="MARS"),
    "OPMExample8.txt": _CENTER.format(n=8, c="SSB"),
    "OPMExamplePartialManeuver.txt": _ECCENTRIC.format(e=0.0208138),  # a maneuver without duration and mass
    "spurious-metadata.xml": "missing mandatory keyword EPOCH",
}


def test_every_orekit_opm_test_file_is_listed():
    assert sorted(OREKIT_OPMS) == sorted(p.name for p in OREKIT_FILES.iterdir() if p.name.startswith(("OPM", "spur")))


@pytest.mark.parametrize("name", sorted(OREKIT_OPMS))
def test_orekit_opm_files_are_read_or_refused_with_a_reason(name, capsys):
    path = OREKIT_FILES / name
    code, out, err = run(capsys, "design", "--carrier-opm", path)
    assert (code, out) == (2, "") and err.count("\n") == 1
    expected = f"safesep: error: {path}: {OREKIT_OPMS[name]}\n"
    if "eccentricity" in expected:  # the eccentricity to six digits
        e = float(re.search(r"eccentricity = ([0-9.e-]+):", err).group(1))
        shown = re.search(r"eccentricity = ([0-9.e-]+):", expected).group(1)
        assert e == pytest.approx(float(shown), rel=1e-5)
        err = err.replace(f"= {e!r}:", f"= {shown}:")
    assert err == expected


@pytest.mark.parametrize("name", ["OPMExample2.txt", "OPMExample5.txt", "OPMExamplePartialManeuver.txt",
                                  "OPM-frame-mapper-gcrf.txt"])
def test_maneuvers_in_an_inertial_frame_or_without_duration_are_kept_not_refused(name):
    state = read_opm_text((OREKIT_FILES / name).read_text(), name)
    assert state.maneuvers and state.maneuvers[0].frame in ("J2000", "EME2000")
    assert state.maneuvers[0].dv_rtn_m_s[0] == pytest.approx(-23.257 if "Partial" not in name else 1.015)


def test_a_state_in_metres_reads_as_in_kilometres():
    from test_ccsds import GOOD_KVN

    km = read_opm_text(GOOD_KVN)
    m = read_opm_text(GOOD_KVN.replace("X = 6893.137 [km]", "X = 6893137.0 [m]")
                      .replace("Y_DOT = -0.98 [km/s]", "Y_DOT = -980.0 [m×s⁻¹]").replace("Z_DOT = 7.54 [km/s]",
                                                                                      "Z_DOT = 7540 [m/s]"))
    assert m.r_m.tolist() == km.r_m.tolist() and m.v_m_s.tolist() == km.v_m_s.tolist()


# --- the frames against Orekit -----------------------------------------------------------------

def orekit_frames(epoch_tai_s):
    """An Orekit context of its own whose Earth orientation is skyfield's (UT1-UTC a day at a time
    around the epoch; polar motion, LOD and the nutation corrections zero) and UTC from
    astropy-iers-data, and Orekit's frames by name."""
    pytest.importorskip("orekit_jpype")
    from orekit_ccsds import new_context

    ctx = new_context()
    from org.orekit.frames import ITRFVersion
    from org.orekit.utils import IERSConventions

    from orekit_env import add_eop_history
    from safesep.dynamics.contacts import skyfield_time

    mjd0 = int(math.floor(epoch_tai_s / 86400.0 + 51544.5)) - 10
    mjds = list(range(mjd0, mjd0 + 21))
    add_eop_history(ctx, mjds, [float(skyfield_time(0.0).ts.utc(1858, 11, 17 + m).dut1) for m in mjds])
    f, c = ctx.getFrames(), IERSConventions.IERS_2010
    return ctx, {"TOD": f.getTOD(c, True), "MOD": f.getMOD(c), "TEME": f.getTEME(), "GTOD": f.getGTOD(c, True),
                 "ITRF": f.getITRF(c, True), "ITRF2000": f.getITRF(ITRFVersion.ITRF_2000, c, True),
                 "GCRF": f.getGCRF()}


def orekit_transform(ctx, frames, source, target, r_m, v_m_s, epoch_tai_s):
    """Orekit's state in ``target`` of the state ``r_m``, ``v_m_s`` in ``source`` at ``epoch_tai_s``."""
    from org.hipparchus.geometry.euclidean.threed import Vector3D
    from org.orekit.time import AbsoluteDate
    from org.orekit.utils import PVCoordinates

    date = AbsoluteDate(AbsoluteDate(2000, 1, 1, 0, 0, 0.0, ctx.getTimeScales().getTAI()), float(epoch_tai_s))
    pv = frames[source].getTransformTo(frames[target], date).transformPVCoordinates(
        PVCoordinates(Vector3D(*map(float, r_m)), Vector3D(*map(float, v_m_s))))
    p, v = pv.getPosition(), pv.getVelocity()
    return np.array([p.getX(), p.getY(), p.getZ()]), np.array([v.getX(), v.getY(), v.getZ()])


#: Each frame's agreement with Orekit, (position [m], velocity [m/s], the mean semi-major axis
#: made from it [m]): of-date frames to the precession-nutation models' rounding (measured: 0.2 mm,
#: 3e-7 m/s); Earth-fixed ones to UT1's interpolation between daily values (Orekit and skyfield each
#: interpolate) and the rate of the Earth's rotation (skyfield's constant one, Orekit's from UT1;
#: measured: 1.4 cm, 2.9e-5 m/s) and, for ITRF2000, Orekit's Helmert transformation between
#: realisations (5.5 cm); TEME: Orekit makes it from the IAU 1980 nutation, skyfield from IAU 2000A
#: (1.04 m, 6e-4 m/s). The semi-major axis moves by 2 a^2 v dv / mu: 1.9 m per mm/s at 700 km.
TOLERANCE = {"TOD": (one_millimetre, 1e-6, 0.01), "MOD": (one_millimetre, 1e-6, 0.01),
             "GTOD": (five_centimetres, 1e-4, ten_centimetres * 2), "ITRF": (five_centimetres, 1e-4, ten_centimetres * 2),
             "ITRF2000": (ten_centimetres, 1e-4, ten_centimetres * 2), "TEME": (two_metres, 1e-3, 2 * two_metres)}


@pytest.fixture(scope="module", params=["1998-12-18T14:28:15.1172", "2006-06-03T00:00:00", "2026-03-01T12:00:00"])
def epoch_frames(request):
    t = utc_iso_to_tai_s(request.param)
    return (t,) + orekit_frames(t)


@pytest.mark.parametrize("frame", sorted(TOLERANCE))
def test_each_frame_rotates_as_orekits(frame, epoch_frames):
    t, ctx, frames = epoch_frames
    r, v = np.array([6503514.0, 1239647.0, -717490.0]), np.array([-873.16, 8740.42, -4191.076])  # OPMExample1's state
    theirs = orekit_transform(ctx, frames, frame, "GCRF", r, v, t)
    ours = to_inertial(frame, r, v, t)
    assert np.linalg.norm(ours[0] - theirs[0]) < TOLERANCE[frame][0]
    assert np.linalg.norm(ours[1] - theirs[1]) < TOLERANCE[frame][1]


def test_a_frame_frozen_at_its_ref_frame_epoch_is_that_epochs_frame():
    t = utc_iso_to_tai_s("2006-06-03T00:00:00")
    r, v = np.array([7e6, 0.0, 0.0]), np.array([0.0, 7.5e3, 0.0])
    frozen = to_inertial("TOD", r, v, t + 86400.0, frame_epoch_tai_s=t)
    assert np.allclose(frozen[0], to_inertial("TOD", r, v, t)[0], rtol=0.0, atol=1e-9)


def _state_opm(path, frame, r_m, v_m_s, epoch, maneuver=False, xml=False):
    """An OPM (KVN, metres) of a state in ``frame``, as another tool writes it (units in brackets)."""
    lines = ["CCSDS_OPM_VERS = 2.0", "CREATION_DATE = 2026-02-01T00:00:00", "ORIGINATOR = OTHER TOOL",
             "OBJECT_NAME = CARRIER-700", "OBJECT_ID = 2026-001A", "CENTER_NAME = EARTH", f"REF_FRAME = {frame}",
             "TIME_SYSTEM = UTC", f"EPOCH = {epoch}"]
    lines += [f"{k} = {float(x)!r} [m]" for k, x in zip("XYZ", r_m)]
    lines += [f"{k}_DOT = {float(x)!r} [m/s]" for k, x in zip("XYZ", v_m_s)]
    if maneuver:
        lines += ["MAN_EPOCH_IGNITION = 2026-03-01T13:00:00", "MAN_DURATION = 0.0 [s]", "MAN_DELTA_MASS = -0.1 [kg]",
                  "MAN_REF_FRAME = EME2000", "MAN_DV_1 = 0.001 [km/s]", "MAN_DV_2 = 0.0 [km/s]",
                  "MAN_DV_3 = 0.0 [km/s]"]
    Path(path).write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("frame", ["TOD", "ITRF2000", "TEME", "MOD", "GTOD"])
def test_a_leo_carrier_in_another_frame_gives_the_same_design(frame, tmp_path, capsys):
    """The circular 700 km carrier of tests/test_probe2.py, its state rotated by Orekit from GCRF
    into ``frame`` and written in metres with an EME2000 maneuver block: accepted, with the mean
    elements of the same state given in EME2000 (to the frames' agreement above)."""
    from test_probe2 import OPM_ALTITUDE_M, opm_text

    epoch = "2026-03-01T12:00:00.000"
    t = utc_iso_to_tai_s(epoch)
    a = R_EARTH_M + OPM_ALTITUDE_M
    v = math.sqrt(MU_EARTH_M3_S2 / a)
    r0, v0 = np.array([a, 0.0, 0.0]), np.array([0.0, v * math.cos(math.radians(97.4)), v * math.sin(math.radians(97.4))])
    ctx, frames = orekit_frames(t)
    r, vf = orekit_transform(ctx, frames, "GCRF", frame, r0, v0, t)
    (tmp_path / "eme.opm").write_text(opm_text(r0, v0, epoch))
    code, out, err = run(capsys, "design", "--carrier-opm", tmp_path / "eme.opm", "--json")
    reference = json.loads(out)
    code, out, err = run(capsys, "design", "--carrier-opm", _state_opm(tmp_path / "c.opm", frame, r, vf, epoch, True),
                         "--json")
    assert code == 0, err
    got = json.loads(out)
    assert got["a_m"] == pytest.approx(reference["a_m"], abs=TOLERANCE[frame][2])
    assert f"carrier OPM: state in {frame} rotated to GCRS by skyfield" in err
    assert "carrier OPM: its 1 maneuver block(s) not used (only its state is; the carrier's burn is the design's)" in err


# --- the Ctrl-C tests' children start in a known state, whatever the suite inherited -----------

_REPORT = ("import signal, sys; mask = set(signal.pthread_sigmask(signal.SIG_BLOCK, [])); "
           "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler, signal.SIGINT in mask)")


@pytest.mark.parametrize("inherited", ["ignored", "blocked"])
def test_a_ctrl_c_child_starts_with_sigint_at_its_default(inherited):
    """A suite started in the background (SIGINT ignored) or by a process that blocks it: the
    child of tests/childproc.py has Python's KeyboardInterrupt handler and SIGINT unblocked."""
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if inherited == "ignored" else None
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if inherited == "blocked" else None
    try:
        with interruptible(python_child(_REPORT), stdout=subprocess.PIPE, text=True) as proc:
            out, _ = proc.communicate(timeout=120)
        if inherited == "ignored":  # without the helper, the same child inherits SIG_IGN
            plain = subprocess.run(python_child(_REPORT), capture_output=True, text=True, timeout=120)
            assert plain.stdout == "False False\n"
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    assert out == "True False\n"
