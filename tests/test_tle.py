"""The carrier from a TLE or a CCSDS OMM (issue 26): checked up front, SGP4 to the mission epoch,
TEME -> GCRS by skyfield, then the mean elements as for an OPM.

Oracles: the published SGP4 verification values of Vallado, Crawford, Hujsak, Kelso, "Revisiting
Spacetrack Report #3", AIAA 2006-6753 (the SGP4-VER.TLE cases and their tcppver.out results,
shipped with the sgp4 package) for the TEME state; Orekit's TLEPropagator and frames for the
GCRS state.
"""

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
import sgp4

from missionfile import write_mission
from safesep.cli import main
from safesep.constants import R_EARTH_M
from safesep.dynamics.meanelements import mean_elements_from_cartesian
from safesep.constants import J2_EARTH
from safesep.io.formats.carrier import carrier_from_omm, carrier_from_tle
from safesep.io.formats.omm import OmmError, read_omm, read_omm_text
from safesep.io.formats.tle import TleError, check_tle, gcrs_state, tle_elements
from safesep.mission.files import default_mission, load_mission
from safesep.physics.timescales import leap_seconds, utc_iso_to_tai_s

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "tle_carrier.toml"
OMM_KVN = ROOT / "examples" / "carriers" / "tle_carrier.omm"
OMM_XML = ROOT / "examples" / "carriers" / "tle_carrier.omm.xml"
OMM_CSV = ROOT / "examples" / "carriers" / "tle_carrier.csv"  # CelesTrak's GP format: the OMM's keywords as CSV

#: The example's TLE (generated with sgp4's exporter from chosen elements: not a real satellite).
TLE = ("1 99901U 25001A   25365.50000000  .00001200  00000-0  21000-3 0  9991",
       "2 99901  97.4400  20.0000 0012000  90.0000  40.0000 15.17200000 23452")
#: Satellite 00005 (58002B), the first case of SGP4-VER.TLE (Vallado et al. 2006, Appendix).
TLE_00005 = ("1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753",
             "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667")

one_metre = 1.0
one_centimetre = 1e-2
one_millimetre = 1e-3
one_millimetre_per_second = 1e-3
#: The rotation between Orekit's TEME -> GCRF (IAU-76/80, no EOP corrections) and skyfield's (IAU 2000A):
#: 31.3 mas at 2026-01-02 (measured); bounded here by 40 mas = 1.94e-7 rad (1.3 m, 1.5 mm/s at most
#: in LEO, where the offending axis is across the position).
FRAME_MODELS_RAD = 40e-3 / 206264.806


# --- the TEME state: published SGP4 verification values -------------------------------------------

@pytest.mark.parametrize("tsince_min, r_km, v_km_s", [
    # tcppver.out of Vallado et al. 2006 ("Revisiting Spacetrack Report #3", AIAA 2006-6753), case 00005:
    # minutes since epoch, TEME position [km], velocity [km/s]
    (0.0, (7022.46529266, -1400.08296755, 0.03995155), (1.893841015, 6.405893759, 4.534807250)),
    (360.0, (-7154.03120202, -3783.17682504, -3536.19412294), (4.741887409, -4.151817765, -2.093935425)),
    (1440.0, (-938.55923943, -6268.18748831, -4294.02924751), (7.536105209, -0.427127707, 0.989878080)),
])
def test_the_checked_tle_gives_the_published_sgp4_state(tsince_min, r_km, v_km_s):
    elements = tle_elements(TLE_00005)
    assert elements.epoch_utc == "2000-06-27T18:50:19.733568"  # day 179.78495062 of 2000
    error, r, v = elements.satrec.sgp4_tsince(tsince_min)
    assert error == 0
    np.testing.assert_allclose(np.array(r) * 1e3, np.array(r_km) * 1e3, rtol=0, atol=one_millimetre)
    np.testing.assert_allclose(np.array(v) * 1e3, np.array(v_km_s) * 1e3, rtol=0, atol=one_millimetre_per_second)


# --- the GCRS state: Orekit's TLE propagator and frames -------------------------------------------

def orekit_gcrf_state(lines, tai_s, teme="orekit"):
    """Orekit's SGP4 (TLEPropagator, TEME) of ``lines`` at ``tai_s``, transformed to GCRF by Orekit's frames.

    ``teme="orekit"``: Orekit's own TEME frame. It needs no EOP, and none is fed: it is built on
    Orekit's true-of-date frame of the IERS 1996 conventions *without* EOP corrections
    (LazyLoadedFrames.getTEME: getTOD(IERS_1996, false, true) and a TEMEProvider with no EOP history),
    and GCRF -> EME2000 -> MOD -> TOD is the frame bias, IAU-76 precession and IAU-80 nutation, functions
    of TT only. Its true equator is IAU-80's without celestial-pole offsets, skyfield's is IAU 2000A's:
    the two differ by a rotation of about 31 mas in 2026 (:data:`FRAME_MODELS_RAD`).

    ``teme="iau2000a"``: TEME as skyfield defines it (Rhodes, skyfield.sgp4lib.TEME, after Vallado et al.
    2006, Appendix C: the true equator of date, rotated about it by GMST82 - GAST) from Orekit's pieces:
    Orekit's TOD of the IERS 2010 conventions (IAU 2006/2000A, no EOP corrections) and Orekit's
    GAST (IERS 2010) and GMST82 (IERS 1996) functions. No EOP is fed: Orekit's UT1 is then UTC, which
    moves GAST and GMST82 alike (their difference changes by 1e-15 rad per second of UT1).

    UTC (the TLE's epoch) gets its leap seconds from astropy-iers-data through orekit_ccsds.context().
    """
    orekit_ccsds = pytest.importorskip("orekit_ccsds")
    ctx = orekit_ccsds.context()
    from org.hipparchus.geometry.euclidean.threed import Rotation, RotationConvention, Vector3D
    from org.orekit.frames import Transform
    from org.orekit.propagation.analytical.tle import TLE as OrekitTLE, TLEPropagator
    from org.orekit.utils import IERSConventions

    frames, scales = ctx.getFrames(), ctx.getTimeScales()
    tle = OrekitTLE(lines[0], lines[1], scales.getUTC())
    assert OrekitTLE.isFormatOK(lines[0], lines[1])
    pv = TLEPropagator.selectExtrapolator(tle).getPVCoordinates(orekit_ccsds.from_seconds_tai(tai_s),
                                                                frames.getTEME())
    date = pv.getDate()
    if teme == "orekit":
        to_gcrf = frames.getTEME().getTransformTo(frames.getGCRF(), date)
    else:
        ut1 = scales.getUT1(IERSConventions.IERS_2010, True)
        gast = IERSConventions.IERS_2010.getGASTFunction(ut1, frames.getEOPHistory(IERSConventions.IERS_2010, True),
                                                         scales).value(date)
        gmst82 = IERSConventions.IERS_1996.getGMSTFunction(ut1, scales).value(date)
        angle = math.remainder(gast - gmst82, 2 * math.pi)
        to_tod = Transform(date, Rotation(Vector3D.PLUS_K, -angle, RotationConvention.FRAME_TRANSFORM))
        tod = frames.getTOD(IERSConventions.IERS_2010, False)
        to_gcrf = Transform(date, to_tod, tod.getTransformTo(frames.getGCRF(), date))
    pv = to_gcrf.transformPVCoordinates(pv)
    p, v = pv.getPosition(), pv.getVelocity()
    return np.array([p.getX(), p.getY(), p.getZ()]), np.array([v.getX(), v.getY(), v.getZ()])


#: Epochs of the comparisons: a day of the example TLE at 2 h 07 min steps (not a multiple of its
#: 95-min period: the satellite at many places), one near 30 days, and 00005 a day after its epoch.
ORACLE_CASES = ([(TLE, f"2026-01-01T{h:02d}:{m:02d}:00.000") for h, m in ((0, 0), (2, 7), (4, 14), (6, 21), (8, 28),
                                                                            (10, 35), (12, 42), (14, 49), (16, 56),
                                                                            (19, 3), (21, 10), (23, 17))]
                + [(TLE, "2026-01-30T06:30:00.000"), (TLE_00005, "2000-06-28T12:00:00.000")])


@pytest.mark.parametrize("lines, epoch", ORACLE_CASES)
def test_the_gcrs_state_agrees_with_orekits_tle_propagator_and_frames(lines, epoch):
    """Within 1 cm of Orekit's SGP4 in TEME, carried to GCRF by Orekit's IAU 2000A frames (the TEME
    skyfield uses), and within the frame models' difference of Orekit's own (IAU-80) TEME."""
    tai_s = utc_iso_to_tai_s(epoch)
    r, v = gcrs_state(tle_elements(lines), tai_s)
    r_ok, v_ok = orekit_gcrf_state(lines, tai_s, teme="iau2000a")
    assert np.linalg.norm(r - r_ok) < one_centimetre
    assert np.linalg.norm(v - v_ok) < one_millimetre_per_second
    r_ok, v_ok = orekit_gcrf_state(lines, tai_s, teme="orekit")
    assert np.linalg.norm(r - r_ok) < FRAME_MODELS_RAD * np.linalg.norm(r_ok)  # 1.3 m at 6900 km
    assert np.linalg.norm(v - v_ok) < FRAME_MODELS_RAD * np.linalg.norm(v_ok)  # 1.5 mm/s at 7.6 km/s


def test_design_of_the_example_gives_the_carriers_mean_elements(capsys):
    """``safesep design examples/tle_carrier.toml``: a = the mean semi-major axis of Orekit's state at the
    mission epoch (the same first-order J2 map as an OPM's)."""
    assert main(["design", str(EXAMPLE), "--json"]) == 0
    out, err = capsys.readouterr()
    a_m = json.loads(out)["a_m"]
    mission = load_mission(EXAMPLE)
    r, v = orekit_gcrf_state(TLE, utc_iso_to_tai_s(mission.epoch), teme="iau2000a")
    a_oracle = float(mean_elements_from_cartesian(r, v, J2_EARTH)[0])
    assert abs(a_m - a_oracle) < one_metre
    assert 505e3 < a_m - R_EARTH_M < 520e3  # the TLE's 15.172 rev/day: about 515 km
    notes = err.splitlines()
    assert notes[0] == ("safesep: note: carrier from the TLE of satellite 99901 of 2025-12-31T12:00:00.000000 UTC: "
                        f"SGP4 (sgp4 {sgp4.__version__}, WGS-72) to the mission epoch 2026-01-01T00:00:00.000 UTC")
    assert notes[2] == ("safesep: note: carrier TLE: SHA-256 7e37c137c7880ba61a8353b2c4153ba59a2835b8bb8907e4d317a23247322f61 "
                        "(of its two lines)")
    assert notes[3].startswith("safesep: note: carrier mean elements at 2026-01-01T00:00:00.000 UTC: altitude 511")


def test_the_carrier_has_the_mean_elements_of_the_converted_state():
    mission, notes = carrier_from_tle(default_mission(), list(TLE))
    r, v = gcrs_state(tle_elements(TLE), utc_iso_to_tai_s(mission.epoch))
    a, e, inc, raan, argp, m = mean_elements_from_cartesian(r, v, J2_EARTH)
    c = mission.carrier
    assert abs(c.altitude_m - (a - R_EARTH_M)) < one_millimetre
    assert abs(c.inclination_deg - np.degrees(inc)) < 1e-9 and abs(c.raan_deg - np.degrees(raan) % 360) < 1e-9
    assert abs(c.u_epoch_deg - np.degrees(argp + m) % 360) < 1e-9 and abs(c.eccentricity - e) < 1e-12
    assert mission.epoch == default_mission().epoch and c.object_id == "2025-001A" and c.name == "BIROS"
    assert mission.carrier_tle == list(TLE)  # shown in the report's inputs; resolving it again changes nothing
    again, _ = carrier_from_tle(mission, mission.carrier_tle)
    assert again == mission


@pytest.mark.parametrize("path", [OMM_KVN, OMM_XML, OMM_CSV], ids=["kvn", "xml", "csv"])
def test_an_omm_gives_the_same_carrier_as_the_tle(path):
    from_tle, _ = carrier_from_tle(default_mission(), list(TLE))
    from_omm, notes = carrier_from_omm(default_mission(), path)
    a, b = from_tle.carrier, from_omm.carrier
    assert abs(a.altitude_m - b.altitude_m) < one_millimetre
    for key in ("inclination_deg", "raan_deg", "argp_deg", "u_epoch_deg"):
        assert abs(getattr(a, key) - getattr(b, key)) < 1e-7, key  # 1e-7 deg: 1.2 cm at 7000 km
    assert b.name == "SAFESEP-CARRIER" and b.object_id == "2025-001A"
    assert notes[0].startswith(f"carrier from the OMM {path.name} of satellite 99901 of 2025-12-31T12:00:00.000000 UTC")
    assert notes[2] == f"carrier OMM: SHA-256 {hashlib.sha256(path.read_bytes()).hexdigest()}"


@pytest.mark.parametrize("path", [OMM_KVN, OMM_XML], ids=["kvn", "xml"])
def test_orekit_reads_the_example_omm_as_the_same_element_set(path):
    """Orekit's OMM parser takes the example files (KVN and XML) and gives back the TLE's elements. Only
    the mean motion's derivative differs: Orekit reads MEAN_MOTION_DOT as the derivative itself, sgp4 and
    CelesTrak as the TLE's field (half of it); SGP4 does not use it (only SGP did), so the state is the same."""
    orekit_ccsds = pytest.importorskip("orekit_ccsds")
    ctx = orekit_ccsds.context()
    from org.orekit.data import DataSource
    from org.orekit.files.ccsds.ndm import ParserBuilder

    omm = ParserBuilder(ctx).buildOmmParser().parseMessage(DataSource(str(path)))
    tle = omm.generateTLE()
    assert tle.getLine2() == TLE[1]
    assert tle.getLine1()[:33] == TLE[0][:33] and tle.getLine1()[43:68] == TLE[0][43:68]
    tai_s = utc_iso_to_tai_s("2026-01-01T00:00:00.000")
    r, _ = orekit_gcrf_state((tle.getLine1(), tle.getLine2()), tai_s, teme="iau2000a")
    r_ours, _ = gcrs_state(read_omm(path), tai_s)
    assert np.linalg.norm(r - r_ours) < one_centimetre


# --- checked up front: one line naming the line and column ----------------------------------------

def _with(line, col, text):
    """``line`` with ``text`` at 1-based column ``col`` (the checksum left as it is)."""
    return line[:col - 1] + text + line[col - 1 + len(text):]


def _fix_checksum(line):
    from safesep.io.formats.tle import checksum

    return line[:68] + str(checksum(line))


@pytest.mark.parametrize("lines, message", [
    ((_with(TLE[0], 69, "4"), TLE[1]),
     "carrier_tle line 1 column 69: checksum 4, expected 1 (the digits of columns 1-68 summed, each '-' counting 1, "
     "modulo 10)"),
    ((TLE[0], _with(TLE[1], 69, "0")),
     "carrier_tle line 2 column 69: checksum 0, expected 2 (the digits of columns 1-68 summed, each '-' counting 1, "
     "modulo 10)"),
    ((TLE[0][:-1], TLE[1]), "carrier_tle line 1: 68 characters, expected 69 (a TLE line holds columns 1-69)"),
    ((TLE[1], TLE[0]), "carrier_tle line 1 column 1: line number '2', expected '1'"),
    ((_fix_checksum(_with(TLE[0], 18, "0")), TLE[1]),
     "carrier_tle line 1 column 18: '0', expected a blank (the TLE's fixed columns)"),
    ((TLE[0], _fix_checksum(_with(TLE[1], 10, "x"))),
     "carrier_tle line 2 columns 9-16 (inclination): ' x7.4400', expected a decimal number"),
    ((TLE[0], _fix_checksum(_with(TLE[1], 9, "   .    "))),
     "carrier_tle line 2 columns 9-16 (inclination): '   .    ', expected a decimal number"),
    ((_fix_checksum(_with(TLE[0], 19, " 5")), TLE[1]),
     "carrier_tle line 1 columns 19-20 (epoch year): ' 5', expected two digits"),
    ((TLE[0], _fix_checksum(_with(TLE[1], 3, "99902"))),
     "carrier_tle line 2 columns 3-7: satellite number '99902', expected '99901' as on line 1"),
    ((_fix_checksum(_with(TLE[0], 21, "367.50000000")), TLE[1]),
     "carrier_tle line 1 columns 21-32 (epoch day of the year): 367.50000000, expected a day in [1, 366) of 2025"),
    ((_fix_checksum(_with(TLE[0], 19, "29")), TLE[1]),
     "carrier_tle line 1 columns 19-32 (epoch): 2029-12-31T12:00:00.000 UTC, expected an epoch before "
     f"{leap_seconds().expires} "
     "(the leap-second table of astropy-iers-data expires then; update the package)"),
    ((TLE[0], _fix_checksum(_with(TLE[1], 9, "197.4400"))),
     "carrier_tle line 2 columns 9-16 (inclination): 197.44 deg, expected a value in [0, 180] deg"),
    ((TLE[0], _fix_checksum(_with(TLE[1], 53, "17.50000000"))),
     "carrier_tle line 2 columns 53-63 (mean motion): 17.5 rev/day, expected a value in (0, 17] rev/day"),
])
def test_a_malformed_tle_is_one_line_naming_the_line_and_column(lines, message):
    with pytest.raises(TleError) as exc:
        carrier_from_tle(default_mission(), list(lines))
    assert str(exc.value) == message


def test_a_malformed_tle_in_a_mission_file_is_an_error_of_the_command_line(tmp_path, capsys):
    bad = (_with(TLE[0], 69, "4"), TLE[1])
    path = write_mission(tmp_path / "m.toml", f"carrier_tle = {json.dumps(bad)}\n")
    assert main(["design", str(path)]) == 2
    out, err = capsys.readouterr()
    assert (out, err) == ("", "safesep: error: carrier_tle line 1 column 69: checksum 4, expected 1 (the digits of "
                          "columns 1-68 summed, each '-' counting 1, modulo 10)\n")


def test_an_epoch_too_far_from_the_tles_is_refused():
    mission = default_mission().replace(epoch="2026-02-09T12:00:00.000")
    with pytest.raises(TleError) as exc:
        carrier_from_tle(mission, list(TLE))
    assert str(exc.value) == ("epoch = 2026-02-09T12:00:00.000 UTC: must be within 30 days of the carrier TLE's "
                              "epoch 2025-12-31T12:00:00.000 UTC (SGP4 is a model for days), it is 40 days after")
    carrier_from_tle(default_mission().replace(epoch="2026-01-30T11:00:00.000"), list(TLE))  # 29.96 days: accepted


def test_an_sgp4_error_is_one_line():
    # BSTAR 0.05 at 16.2 rev/day (about 250 km): SGP4 has the satellite decayed half a day later
    decaying = ("1 99902U 25002A   25365.50000000  .00000000  00000-0  50000-1 0  9990",
                "2 99902  97.0000   0.0000 0010000   0.0000   0.0000 16.20000000    18")
    with pytest.raises(TleError) as exc:
        carrier_from_tle(default_mission(), list(decaying))
    assert str(exc.value) == ("epoch = 2026-01-01T00:00:00.000 UTC: SGP4 cannot propagate the carrier TLE there, "
                              "+0.5 days from its epoch: error 6, mrt is less than 1.0 which indicates the satellite "
                              "has decayed")


# --- the mission file: which keys, and at most one carrier source ---------------------------------

def test_a_tle_mission_needs_no_orbit_but_an_epoch(tmp_path, capsys):
    orbit = [f"carrier.{k}" for k in ("altitude_m", "inclination_deg", "eccentricity", "raan_deg", "argp_deg",
                                      "u_epoch_deg")]
    path = write_mission(tmp_path / "m.toml", f"carrier_tle = {json.dumps(TLE)}\n", drop=orbit)
    assert main(["design", str(path), "--json"]) == 0
    capsys.readouterr()
    path = write_mission(tmp_path / "n.toml", f"carrier_tle = {json.dumps(TLE)}\n", drop=orbit + ["epoch"])
    assert main(["design", str(path)]) == 2
    assert capsys.readouterr().err == (f"safesep: error: {path}: missing epoch (top level): mission epoch, UTC, ISO 8601 "
                                       "[UTC]; a "
                                       "mission file must give every physical parameter (only numerical settings "
                                       "default)\n")


def test_at_most_one_carrier_source(tmp_path, capsys):
    path = write_mission(tmp_path / "m.toml", f'carrier_opm = "c.opm"\ncarrier_tle = {json.dumps(TLE)}\n')
    assert main(["design", str(path)]) == 2
    assert capsys.readouterr().err == (f"safesep: error: {path}: carrier_opm and carrier_tle: give at most one of "
                                       "them (each gives the carrier's orbit)\n")


def test_a_tle_option_is_refused_over_a_missions_opm(tmp_path, capsys):
    path = write_mission(tmp_path / "m.toml", 'carrier_opm = "c.opm"\n', drop=["epoch"])
    assert main(["design", str(path), "--carrier-omm", str(OMM_KVN)]) == 2
    assert capsys.readouterr().err == (f"safesep: error: --carrier-omm = '{OMM_KVN}': must be left out with the "
                                       "mission's carrier_opm (its OPM gives the epoch; a TLE or OMM needs the "
                                       "mission's own epoch)\n")


def test_the_tle_and_omm_options_of_the_command_line(tmp_path, capsys):
    (tmp_path / "c.tle").write_text("SAFESEP-CARRIER\n" + "\n".join(TLE) + "\n")
    assert main(["design", "--carrier-tle", str(tmp_path / "c.tle"), "--json"]) == 0
    a_tle = json.loads(capsys.readouterr().out)["a_m"]
    assert main(["design", "--carrier-omm", str(OMM_KVN), "--json"]) == 0
    assert abs(json.loads(capsys.readouterr().out)["a_m"] - a_tle) < one_millimetre
    assert main(["design", "--carrier-omm", str(OMM_KVN), "--carrier-tle", str(tmp_path / "c.tle")]) == 2
    assert capsys.readouterr().err == (f"safesep: error: --carrier-omm = '{OMM_KVN}': must be left out with "
                                       "--carrier-tle (the carrier's orbit comes from one source)\n")


# --- the OMM: CCSDS 502.0-B-3 keywords -----------------------------------------------------------

@pytest.mark.parametrize("change, message", [
    (("REF_FRAME = TEME", "REF_FRAME = GCRF"), "c.omm: line 10: REF_FRAME = GCRF, expected TEME (an SGP4 element set)"),
    (("MEAN_MOTION = 15.17200000 [rev/day]", "SEMI_MAJOR_AXIS = 6887.0 [km]"),
     "c.omm: keyword MEAN_MOTION is missing: MEAN_ELEMENT_THEORY = SGP4 needs it (SEMI_MAJOR_AXIS is not an SGP4 "
     "element)"),
    (("INCLINATION = 97.4400 [deg]", "INCLINATION = 197.44 [deg]"),
     "c.omm: line 17: INCLINATION = 197.44 deg, expected a value in [0, 180] deg"),
    (("EPOCH = 2025-12-31T12:00:00.000000", "EPOCH = 2025-13-31T12:00:00"),
     "c.omm: line 14: EPOCH = 2025-13-31T12:00:00, expected a UTC date (YYYY-MM-DDThh:mm:ss.d)"),
    (("BSTAR = 0.00021 [1/ER]", "B_STAR = 0.00021"),
     "c.omm: line 27: unknown keyword B_STAR (CCSDS 502.0-B-3 OMM, Tables 4-1 to 4-3)"),
])
def test_a_malformed_omm_is_one_line(change, message):
    text = OMM_KVN.read_text()
    assert change[0] in text
    with pytest.raises(OmmError) as exc:
        read_omm_text(text.replace(*change), "c.omm")
    assert str(exc.value) == message


def test_a_csv_of_several_objects_is_refused():
    text = OMM_CSV.read_text()
    with pytest.raises(OmmError) as exc:
        read_omm_text(text + text.splitlines()[1] + "\n", "c.csv")
    assert str(exc.value) == "c.csv: 2 rows of elements, expected one (the carrier) below the header row"
    with pytest.raises(OmmError) as exc:
        read_omm_text(text.replace(",97.4400,", ",197.44,"), "c.csv")
    assert str(exc.value) == "c.csv: INCLINATION = 197.44 deg, expected a value in [0, 180] deg"


def test_a_malformed_omm_xml_is_one_line():
    with pytest.raises(OmmError) as exc:
        read_omm_text(OMM_XML.read_text().replace("</omm>", ""), "c.xml")
    assert str(exc.value).startswith("c.xml: line 43: not well-formed XML, expected a complete <omm> document (")


def test_check_tle_returns_the_epoch():
    assert check_tle(*TLE) == "2025-12-31T12:00:00.000000"


# --- every command: the one way into a mission ---------------------------------------------------

@pytest.mark.parametrize("command", ["design", "montecarlo", "run", "validate", "export", "optimize", "trade",
                                     "campaign"])
def test_every_command_gets_the_carrier_of_the_missions_tle(command, tmp_path, monkeypatch):
    from test_probe2 import COMMANDS, Reached, reach

    path = write_mission(tmp_path / "m.toml", f"carrier_tle = {json.dumps(TLE)}\n")
    monkeypatch.chdir(tmp_path)
    seen = {}
    reach(monkeypatch, seen)
    with pytest.raises(Reached):
        main([command, str(path), *COMMANDS[command]])
    (mission,) = seen.values()
    mission = getattr(mission, "mission", mission)  # a campaign's mission
    expected, _ = carrier_from_tle(load_mission(path), list(TLE))
    assert mission.carrier == expected.carrier and mission.carrier.object_id == "2025-001A"


def test_the_notes_reach_the_ccsds_files_of_export(tmp_path, capsys):
    """As an OPM's note: COMMENT lines of the files ``export`` (and ``run``'s ccsds/) writes, each within
    KVN's 254 characters."""
    pytest.importorskip("ccsds_ndm")
    assert main(["export", str(EXAMPLE), "-o", str(tmp_path / "plan")]) == 0
    notes = [line.removeprefix("safesep: note: ") for line in capsys.readouterr().err.splitlines()]
    text = (tmp_path / "plan" / "carrier.opm").read_text()
    comments = [line.removeprefix("COMMENT ") for line in text.splitlines() if line.startswith("COMMENT")]
    assert len(notes) == 4 and all(n in comments for n in notes)
    assert max(len(line) for line in text.splitlines()) <= 254


def test_every_one_character_change_is_read_or_refused_in_one_line():
    """Any character of either line replaced (checksum fixed or not): a checked element set or a
    one-line TleError naming the line, never another exception."""
    epoch = utc_iso_to_tai_s(default_mission().epoch)
    for n in (0, 1):
        for col in range(1, 70):
            for c in "x-. 9+A":
                for fix in (False, True):
                    line = _with(TLE[n], col, c)
                    lines = list(TLE)
                    lines[n] = _fix_checksum(line) if fix else line
                    try:
                        elements = tle_elements(lines)
                    except TleError as exc:
                        assert str(exc).startswith("carrier_tle line ") and "\n" not in str(exc)
                        continue
                    try:  # what passes the checks propagates, or SGP4's error is one line
                        r, v = gcrs_state(elements, epoch)
                        assert np.all(np.isfinite(r)) and np.all(np.isfinite(v))
                    except TleError as exc:
                        assert str(exc).startswith("epoch = 2026-01-01T00:00:00.000 UTC: ") and "\n" not in str(exc)


def test_every_bad_value_of_an_omm_is_refused_in_one_line():
    """Each keyword's value replaced by text, an empty, non-finite, negative, huge or date value: a
    checked element set that propagates, or one line (OmmError or SGP4's TleError), never another exception."""
    lines = OMM_KVN.read_text().split("\n")
    epoch = utc_iso_to_tai_s(default_mission().epoch)
    for i, line in enumerate(lines):
        key, sep, rest = line.partition(" = ")
        if not sep or key == "COMMENT":
            continue
        unit = rest[rest.index(" ["):] if " [" in rest else ""
        for bad in ("", "x", "nan", "inf", "-1", "1e400", "999999999999", "0", "2025-12-31", "1.5"):
            text = "\n".join(lines[:i] + [f"{key} = {bad}{unit}"] + lines[i + 1:])
            try:
                gcrs_state(read_omm_text(text, "c.omm"), epoch)
            except TleError as exc:  # OmmError is a TleError
                assert str(exc).startswith(("c.omm: ", "epoch = ")) and "\n" not in str(exc)
