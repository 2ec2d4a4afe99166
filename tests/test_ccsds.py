"""CCSDS exchange (issue 11): OPM and OEM files that Orekit reads back and propagates.

Orekit (orekit-jpype, offline; UTC from the astropy-iers-data leap seconds, see
``orekit_ccsds.py``) is the independent reader and propagator. Same constants on both sides
(mu, R_E, J2 of ``safesep.constants``).
"""

import math

import numpy as np
import pytest

import safesep

from safesep.io.formats import ccsds, opm
from safesep.cli import main
from safesep.constants import DEG_RAD, MU_EARTH_M3_S2
from safesep.mission.design import design_separation
from safesep.errors import InputError
from safesep.io.export import (MODEL_NOTES, carrier_epoch_state, ccsds_texts, mission_sha256, nominal_segments,
                            propagator, release_plan, resolve_carrier, rocket_delta_mass_kg, write_ccsds)
from safesep.physics.kepler import wrap_pi
from safesep.mission.files import default_mission
from safesep.dynamics.propagation import argument_of_latitude
from safesep.dynamics.propagation import force_model
from safesep.physics.timescales import utc_iso_to_tai_s

pytest.importorskip("orekit_jpype")
from orekit_ccsds import context, from_seconds_tai, parse, propagate_opm, to_seconds_tai  # noqa: E402
from missionfile import write_mission

one_micrometre = 1e-6
one_millimetre = 1e-3
one_centimetre = 1e-2
one_metre = 1.0
one_microsecond = 1e-6
one_nanometre_per_second = 1e-9
CREATION_TAI_S = utc_iso_to_tai_s("2026-12-14T06:00:00")


@pytest.fixture(scope="module")
def plan():
    return release_plan(default_mission())


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    """The default mission's files, KVN and XML, written once by the library call the CLI uses."""
    d = tmp_path_factory.mktemp("ccsds")
    write_ccsds(default_mission(), d, xml=True, sha256=mission_sha256(None), creation_tai_s=CREATION_TAI_S,
                operations=False)  # the release plan alone (tests/test_operations.py: with the operations plan)
    return d


def _vec(v):
    return np.array([v.getX(), v.getY(), v.getZ()])


def _pv(tpv):
    return _vec(tpv.getPosition()), _vec(tpv.getVelocity())


# --- the plan -----------------------------------------------------------------------------------------

def test_release_and_burn2_by_mean_argument_of_latitude(plan):
    """Release within one revolution after the epoch, where the carrier's MEAN argument of latitude
    is u1; burn 2 where it is u1 + k pi (SPEC: not at k pi / n, which misses u2 under J2)."""
    n = plan.design.n_rad_s
    assert 0.0 <= plan.release_tai_s - plan.epoch_tai_s < 2 * math.pi / n
    u_release = float(argument_of_latitude(plan.r0_carrier_m, plan.v0_carrier_m_s, kind="mean"))
    assert float(wrap_pi(u_release - plan.design.u1_rad)) == pytest.approx(0.0, abs=1e-8)  # 1e-6 s x n
    forces = force_model(default_mission())
    states = _propagate(plan, np.array([plan.t2_s - 1e-3]), forces)  # 1 ms before the burn: u2 - n x 1 ms
    u2 = float(argument_of_latitude(states[0][:, 0, 0], states[1][:, 0, 0], kind="mean")) + n * 1e-3
    assert float(wrap_pi(u2 - plan.design.u1_rad - 3 * math.pi)) == pytest.approx(0.0, abs=2e-8)
    assert abs(plan.t2_s - 3 * math.pi / n) > 5.0  # J2: the mean u does not advance at n
    assert plan.t_e24_s - plan.t2_s == 24 * 3600.0


def test_epoch_state_has_the_missions_mean_elements():
    m = default_mission().replace(carrier={"u_epoch_deg": 45.0})
    r, v = carrier_epoch_state(m)
    from safesep.dynamics.meanelements import mean_elements_from_cartesian
    kep = mean_elements_from_cartesian(r, v)
    assert kep[0] == pytest.approx(6378137.0 + 515e3, abs=one_millimetre)
    assert kep[2] == pytest.approx(97.4 * DEG_RAD, abs=1e-10)
    assert float(wrap_pi(kep[4] + kep[5] - 45.0 * DEG_RAD)) == pytest.approx(0.0, abs=1e-10)


def _propagate(plan, t, forces):
    propagate, _, _ = propagator(plan.mission)
    return propagate(plan.r0_carrier_m[:, None], plan.v0_carrier_m_s[:, None], plan.dv1_rtn_m_s[:, None],
                     np.array([plan.t2_s]), plan.dv2_carrier_rtn_m_s[:, None], t, forces)


def test_burn2_is_the_negative_of_the_relative_dv2_with_p(plan):
    dv2 = np.array(plan.design.dv2_relative_rtn_m_s)
    p = default_mission().montecarlo.p_m_s
    assert plan.dv2_carrier_rtn_m_s == pytest.approx(-(dv2 - np.array([0.0, p, 0.0])), abs=1e-15)


def test_delta_mass_from_isp():
    m = default_mission().replace(carrier={"isp_s": 220.0})
    plan = release_plan(m)
    dv = np.linalg.norm(plan.dv2_carrier_rtn_m_s)
    # Tsiolkovsky, by hand: 140 kg (1 - exp(-|dv| / (220 s * 9.80665 m/s^2))).
    assert plan.burn2_delta_mass_kg == pytest.approx(140.0 * (1 - math.exp(-dv / (220.0 * 9.80665))), rel=1e-12)
    text = ccsds_texts(plan, "0" * 64, creation_tai_s=CREATION_TAI_S)["carrier.opm"]
    assert opm.read_opm_text(text).maneuvers[0].delta_mass_kg == pytest.approx(-plan.burn2_delta_mass_kg,
                                                                                  rel=1e-12)
    assert rocket_delta_mass_kg(np.array([[140.0, 70.0]]), 1.0, 300.0).shape == (1, 2)


# --- Orekit reads every output ----------------------------------------------------------------------------

@pytest.mark.parametrize("suffix", ["", ".xml"])
def test_orekit_reads_the_opms(out_dir, plan, suffix):
    m = default_mission()
    c = parse(out_dir / f"carrier.opm{suffix}", "opm")
    d = parse(out_dir / f"deployed.opm{suffix}", "opm")
    assert c.getHeader().getOriginator() == m.ccsds.originator
    comments = list(c.getHeader().getComments())
    assert comments[0].startswith(f"written by safesep {safesep.__version__}")
    assert f"mission file SHA-256: {mission_sha256(None)}" in comments
    for opm, obj in ((c, m.carrier), (d, m.deployed)):
        meta = opm.getSegments().get(0).getMetadata()
        # Orekit reads KVN text values in upper case (its lexical analyser), XML as written.
        assert (meta.getObjectName().upper(), meta.getObjectID()) == (obj.name.upper(), obj.object_id)
        assert str(meta.getTimeSystem()) == "UTC" and meta.getFrame().getName() == "EME2000"
    r, v = _pv(c.getSegments().get(0).getData().getStateVectorBlock().toTimeStampedPVCoordinates())
    assert np.max(np.abs(r - plan.r0_carrier_m)) < one_micrometre
    assert np.max(np.abs(v - plan.v0_carrier_m_s)) < one_nanometre_per_second
    sv = c.getSegments().get(0).getData().getStateVectorBlock()
    assert to_seconds_tai(sv.getEpoch()) == pytest.approx(plan.release_tai_s, abs=one_microsecond)
    burn = c.getManeuvers().get(0)
    assert to_seconds_tai(burn.getEpochIgnition()) == pytest.approx(plan.release_tai_s + plan.t2_s,
                                                                   abs=one_microsecond)
    assert burn.getDuration() == 0.0
    assert _vec(burn.getDV()) == pytest.approx(plan.dv2_carrier_rtn_m_s, abs=one_nanometre_per_second)
    assert str(burn.getReferenceFrame().asOrbitRelativeFrame()) == "RTN"
    # The deployed satellite: the carrier's state plus dv1 in the carrier's RTN frame.
    rd, vd = _pv(d.getSegments().get(0).getData().getStateVectorBlock().toTimeStampedPVCoordinates())
    e_r, e_t, e_n = (u / np.linalg.norm(u) for u in (r, np.cross(np.cross(r, v), r), np.cross(r, v)))
    assert np.max(np.abs(rd - r)) == 0.0
    assert np.array([e_r @ (vd - v), e_t @ (vd - v), e_n @ (vd - v)]) == pytest.approx(plan.dv1_rtn_m_s, abs=1e-9)
    # No maneuver block: the state holds dv1 (a reader applying OPM maneuvers would apply it twice).
    assert d.getManeuvers().size() == 0


@pytest.mark.parametrize("suffix", ["", ".xml"])
def test_orekit_reads_the_oem(out_dir, plan, suffix):
    oem = parse(out_dir / f"nominal.oem{suffix}", "oem")
    sats = oem.getSatellites()
    assert sorted(sats.keySet()) == ["CARRIER", "DEPLOYED"]
    carrier, deployed = sats.get("CARRIER").getSegments(), sats.get("DEPLOYED").getSegments()
    assert (carrier.size(), deployed.size()) == (2, 1)  # the carrier's ephemeris is split at burn 2
    t0 = plan.release_tai_s
    spans = [(to_seconds_tai(s.getStart()) - t0, to_seconds_tai(s.getStop()) - t0) for s in carrier]
    assert spans[0] == pytest.approx((0.0, plan.t2_s), abs=one_microsecond)
    assert spans[1] == pytest.approx((plan.t2_s, plan.t_e24_s), abs=one_microsecond)
    assert to_seconds_tai(deployed.get(0).getStop()) - t0 == pytest.approx(plan.t_e24_s, abs=one_microsecond)
    meta = carrier.get(0).getMetadata()
    assert (str(meta.getInterpolationMethod()), meta.getInterpolationDegree()) == ("HERMITE", 7)
    # Burn 2 is the jump between the two carrier segments: same position, velocity changed by dv2 in RTN.
    before, after = carrier.get(0).getCoordinates(), carrier.get(1).getCoordinates()
    r1, v1 = _pv(before.get(before.size() - 1))
    r2, v2 = _pv(after.get(0))
    assert np.max(np.abs(r2 - r1)) < one_micrometre
    e_r, e_n = r1 / np.linalg.norm(r1), np.cross(r1, v1) / np.linalg.norm(np.cross(r1, v1))
    dv_rtn = np.array([e_r @ (v2 - v1), np.cross(e_n, e_r) @ (v2 - v1), e_n @ (v2 - v1)])
    assert dv_rtn == pytest.approx(plan.dv2_carrier_rtn_m_s, abs=1e-9)


@pytest.mark.parametrize("stem", ["carrier.opm", "deployed.opm", "nominal.oem"])
def test_xml_equal_in_content_to_kvn(out_dir, stem):
    """Both forms parse (ccsds-ndm) to the same message object, and Orekit reads the same numbers."""
    from ccsds_ndm.ndm_io import NdmIo

    assert NdmIo().from_path(out_dir / stem) == NdmIo().from_path(out_dir / f"{stem}.xml")
    kind = stem.split(".")[1]
    k, x = parse(out_dir / stem, kind), parse(out_dir / f"{stem}.xml", kind)
    if kind == "opm":
        pair = [m.getSegments().get(0).getData().getStateVectorBlock().toTimeStampedPVCoordinates() for m in (k, x)]
    else:
        pair = [m.getSegments().get(2).getCoordinates().get(100) for m in (k, x)]
    assert pair[0].getDate().equals(pair[1].getDate())
    assert np.array_equal(np.concatenate(_pv(pair[0])), np.concatenate(_pv(pair[1])))


def _worst_interpolation_error_m(oem_path, plan, step_s, every=7):
    """Largest distance between Orekit's interpolation of the OEM (its Hermite method, degree 7) at
    midpoints between samples and safesep's propagator at those instants."""
    oem = parse(oem_path, "oem")
    t = np.arange(0.5, plan.t_e24_s / step_s - 1, every) * step_s
    states = _propagate(plan, t, force_model(default_mission()))
    frame = oem.getSegments().get(0).getMetadata().getFrame()
    worst = 0.0
    for name, r_ref in (("CARRIER", states[0][:, 0]), ("DEPLOYED", states[2][:, 0])):
        ephemeris = oem.getSatellites().get(name).getPropagator()
        for j, tj in enumerate(t):
            pos = _vec(ephemeris.propagate(from_seconds_tai(plan.release_tai_s + tj)).getPosition(frame))
            worst = max(worst, float(np.linalg.norm(pos - r_ref[:, j])))
    return worst


def test_oem_interpolation_error_below_one_centimetre(out_dir, plan, tmp_path):
    """At the mission's OEM step (60 s) the interpolation error is below 1 cm (measured: 0.03 mm, the
    floor of the epochs' float representation); at a 600 s step the same measure exceeds 1 cm."""
    assert default_mission().ccsds.oem_step_s == 60.0
    assert 0.0 < _worst_interpolation_error_m(out_dir / "nominal.oem", plan, 60.0) < one_centimetre
    coarse = default_mission().replace(ccsds={"oem_step_s": 600.0})
    _, coarse_plan = write_ccsds(coarse, tmp_path, creation_tai_s=CREATION_TAI_S, operations=False)
    assert _worst_interpolation_error_m(tmp_path / "nominal.oem", coarse_plan, 600.0, every=1) > one_centimetre


def test_orekit_propagation_from_the_opms_matches_the_oem_at_e24(out_dir, plan):
    """Orekit propagates both OPMs (J2 + drag, constant density, atmosphere not rotating, the same
    constants), applying burn 2 from carrier.opm itself; at E24 it agrees with safesep's OEM to <= 1 m."""
    forces = force_model(default_mission())
    assert forces.zonal_degree == 2 and forces.drag  # the force model
    oem = parse(out_dir / "nominal.oem", "oem")
    for name, stem in (("CARRIER", "carrier.opm"), ("DEPLOYED", "deployed.opm")):
        segs = oem.getSatellites().get(name).getSegments()
        last = segs.get(segs.size() - 1).getCoordinates()
        final = last.get(last.size() - 1)
        assert to_seconds_tai(final.getDate()) - plan.release_tai_s == pytest.approx(plan.t_e24_s, abs=one_microsecond)
        r, _ = propagate_opm(parse(out_dir / stem, "opm"), final.getDate(), zonal_degree=2, drag=True,
                             rho_kg_m3=forces.rho_ref_kg_m3)
        assert np.linalg.norm(np.array(r) - _vec(final.getPosition())) <= one_metre


def test_files_name_their_model_and_what_is_pending(out_dir):
    text = (out_dir / "nominal.oem").read_text()
    assert ("COMMENT ephemerides: safesep.dynamics.propagation, point mass + J2, drag rho = 1e-12 kg/m^3 constant, "
            "atmosphere not rotating") in text
    for note in MODEL_NOTES:
        assert f"COMMENT {note}" in text


# --- a carrier given as an OPM -----------------------------------------------------------------------------

def _orekit_opm_text(mission):
    """An OPM that Orekit writes (KVN) for the carrier of ``mission``: its osculating state at the epoch."""
    ctx = context()
    from java.lang import StringBuilder
    from java.util import ArrayList
    from org.orekit.files.ccsds.definitions import BodyFacade, CenterName, FrameFacade, TimeSystem
    from org.orekit.files.ccsds.ndm import WriterBuilder
    from org.orekit.files.ccsds.ndm.odm import OdmCommonMetadata, OdmHeader, StateVector
    from org.orekit.files.ccsds.ndm.odm.opm import Opm, OpmData, OpmWriter
    from org.orekit.files.ccsds.section import Segment
    from org.orekit.files.ccsds.utils.generation import KvnGenerator
    from org.orekit.utils import IERSConventions

    c = mission.carrier
    date = from_seconds_tai(utc_iso_to_tai_s(mission.epoch))
    frame = ctx.getFrames().getEME2000()
    r, v = carrier_epoch_state(mission)
    header = OdmHeader()
    header.setFormatVersion(3.0)
    header.setCreationDate(date)
    header.setOriginator("OREKIT")
    meta = OdmCommonMetadata()
    meta.setObjectName(c.name)
    meta.setObjectID(c.object_id)
    meta.setCenter(BodyFacade.create(CenterName.EARTH, ctx))
    meta.setReferenceFrame(FrameFacade.map(frame))
    meta.setTimeSystem(TimeSystem.UTC)
    sv = StateVector()
    sv.setEpoch(date)
    for i in range(3):
        sv.setP(i, float(r[i]))
        sv.setV(i, float(v[i]))
    segments = ArrayList()
    segments.add(Segment(meta, OpmData(sv, None, None, None, ArrayList(), None, c.mass_kg)))
    opm = Opm(header, segments, IERSConventions.IERS_2010, ctx, MU_EARTH_M3_S2)
    sb = StringBuilder()
    WriterBuilder(ctx).buildOpmWriter().writeMessage(KvnGenerator(sb, OpmWriter.KVN_PADDING_WIDTH, "carrier.opm",
                                                                  86400.0, 0), opm)
    return str(sb.toString())


def test_round_trip_orekit_opm_gives_the_same_design(tmp_path):
    """An OPM that Orekit writes for the carrier (the osculating state of mean elements), read by
    safesep (osculating -> mean), gives the design and plan of those mean elements in a mission file."""
    elements = default_mission().replace(carrier={"u_epoch_deg": 30.0, "inclination_deg": 97.4, "raan_deg": 40.0},
                                         epoch="2026-06-01T12:00:00.000")
    path = tmp_path / "carrier.opm"
    path.write_text(_orekit_opm_text(elements))
    from_opm, notes = resolve_carrier(default_mission(), carrier_opm=path)
    assert "osculating state converted to mean elements" in notes[0]
    a, b = design_separation(elements), design_separation(from_opm)
    assert b.a_m == pytest.approx(a.a_m, abs=one_millimetre)
    assert b.dv1_rtn_m_s == pytest.approx(a.dv1_rtn_m_s, abs=one_nanometre_per_second)
    assert b.dv2_relative_rtn_m_s == pytest.approx(a.dv2_relative_rtn_m_s, abs=one_nanometre_per_second)
    assert (b.k, b.k_admissible) == (a.k, a.k_admissible)
    assert b.adlambda_f_m[b.k] == pytest.approx(a.adlambda_f_m[a.k], abs=one_millimetre)
    pa, pb = release_plan(elements), release_plan(from_opm)
    assert pb.release_tai_s == pytest.approx(pa.release_tai_s, abs=one_microsecond)
    assert np.max(np.abs(pb.r0_carrier_m - pa.r0_carrier_m)) < one_millimetre
    assert from_opm.carrier.object_id == "CARRIER" and from_opm.carrier.name == "BIROS"


def test_mission_key_carrier_opm_is_relative_to_the_mission_file(tmp_path):
    mission_dir = tmp_path / "m"
    mission_dir.mkdir()
    (mission_dir / "state.opm").write_text(_orekit_opm_text(default_mission().replace(carrier={"u_epoch_deg": 10.0})))
    write_mission((mission_dir / "mission.toml"), 'carrier_opm = "state.opm"\n')
    assert main(["design", str(mission_dir / "mission.toml")]) == 0
    from safesep.mission.files import load_mission
    m, _ = resolve_carrier(load_mission(mission_dir / "mission.toml"), mission_dir / "mission.toml")
    assert m.carrier.u_epoch_deg == pytest.approx(10.0, abs=1e-9)


# --- malformed OPMs: one line naming the file, the line or keyword and what was expected --------------------

GOOD_KVN = """CCSDS_OPM_VERS = 3.0
CREATION_DATE = 2026-12-14T00:00:00.000
ORIGINATOR = TEST
OBJECT_NAME = BIROS
OBJECT_ID = CARRIER
CENTER_NAME = EARTH
REF_FRAME = EME2000
TIME_SYSTEM = UTC
EPOCH = 2026-12-14T01:00:00.000
X = 6893.137 [km]
Y = 0.0 [km]
Z = 0.0 [km]
X_DOT = 0.0 [km/s]
Y_DOT = -0.98 [km/s]
Z_DOT = 7.54 [km/s]
"""


def _bad(tmp_path, text, name="bad.opm"):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ccsds.OpmError) as e:
        opm.read_opm(path)
    assert "\n" not in str(e.value)
    return str(e.value).replace(str(path), name)


def test_good_kvn_reads(tmp_path):
    path = tmp_path / "good.opm"
    path.write_text(GOOD_KVN)
    s = opm.read_opm(path)
    assert s.r_m.tolist() == [6893137.0, 0.0, 0.0] and s.v_m_s.tolist() == [0.0, -980.0, 7540.0]


def test_missing_mandatory_keyword(tmp_path):
    assert _bad(tmp_path, GOOD_KVN.replace("Z_DOT = 7.54 [km/s]\n", "")) == \
        "bad.opm: missing mandatory keyword Z_DOT (expected 'Z_DOT = <value> [km/s]')"


def test_wrong_unit(tmp_path):
    assert _bad(tmp_path, GOOD_KVN.replace("X = 6893.137 [km]", "X = 6893137.0 [s]")) == \
        "bad.opm: line 10: X in [s], expected a length ([km] or another unit of it)"


UNKNOWN_FRAME = ("line 7: REF_FRAME = ZZRF, expected a frame safesep can rotate into its inertial one (EME2000, GCRF, "
                 "ICRF, TOD, MOD, TEME, GTOD, TDR, ITRF; ITRF realisations such as ITRF2000)")


def test_unknown_frame(tmp_path):
    assert _bad(tmp_path, GOOD_KVN.replace("REF_FRAME = EME2000", "REF_FRAME = ZZRF")) == "bad.opm: " + UNKNOWN_FRAME


def test_epoch_in_an_unknown_time_scale(tmp_path):
    assert _bad(tmp_path, GOOD_KVN.replace("TIME_SYSTEM = UTC", "TIME_SYSTEM = MET")) == \
        "bad.opm: line 8: TIME_SYSTEM = MET, expected one of UTC, TAI, TT, GPS"


def test_unreadable_epoch(tmp_path):
    assert _bad(tmp_path, GOOD_KVN.replace("EPOCH = 2026-12-14T01:00:00.000", "EPOCH = 14/12/2026")) == (
        "bad.opm: line 9: EPOCH = 14/12/2026, expected an ISO 8601 epoch in UTC (epoch = '14/12/2026' UTC: "
        "must be an ISO 8601 date and time, e.g. 2026-12-14T06:00:00.000)")


def test_truncated_xml(tmp_path, out_dir):
    text = (out_dir / "carrier.opm.xml").read_text()
    cut = text[:text.index("<Z_DOT")]
    line = cut.count("\n") + 1
    assert line == 31  # the file cut in the state vector, after Y_DOT
    assert _bad(tmp_path, cut, "bad.opm.xml") == (
        "bad.opm.xml: line 31: not well-formed XML, expected a complete <opm> document "
        "(Premature end of data in tag stateVector line 24, line 31, column 11)")  # lxml 6.2.1's text


def test_cli_design_with_a_bad_opm_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.opm"
    path.write_text(GOOD_KVN.replace("REF_FRAME = EME2000", "REF_FRAME = ZZRF"))
    assert main(["design", "--carrier-opm", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == f"safesep: error: {path}: {UNKNOWN_FRAME}\n"


def test_cli_design_with_an_opm(tmp_path, capsys):
    path = tmp_path / "good.opm"
    path.write_text(GOOD_KVN)
    assert main(["design", "--carrier-opm", str(path)]) == 0
    captured = capsys.readouterr()
    assert "osculating state converted to mean elements" in captured.err
    assert "carrier orbit: a = " in captured.out and "Table 1 and Eq. (22) checks" in captured.out


# --- safesep export ----------------------------------------------------------------------------------------

def test_cli_export_writes_refuses_to_overwrite_and_forces(tmp_path, capsys):
    out = tmp_path / "plan"
    assert main(["export", "-o", str(out)]) == 0
    plan = release_plan(default_mission())
    assert capsys.readouterr().out.splitlines()[:4] == [
        f"release {plan.release_epoch_utc} UTC, burn 2 {plan.burn2_epoch_utc} UTC, E24 {plan.e24_epoch_utc} UTC",
        f"written {out / 'carrier.opm'}", f"written {out / 'deployed.opm'}", f"written {out / 'nominal.oem'}"]
    assert sorted(p.name for p in out.iterdir()) == ["carrier.opm", "deployed.opm", "nominal.oem"]
    first = (out / "carrier.opm").read_text()
    assert main(["export", "-o", str(out)]) == 2
    assert capsys.readouterr().err == (f"safesep: error: --output = '{out / 'carrier.opm'}': must be a file that "
                                       "does not exist yet (use --force to replace it)\n")
    assert (out / "carrier.opm").read_text() == first
    assert main(["export", "-o", str(out), "--xml", "--force"]) == 0
    assert len(list(out.iterdir())) == 6 and not list(out.glob(".*"))  # no temporary file left


def test_cli_export_bad_output_paths(tmp_path, capsys):
    a_file = tmp_path / "x"
    a_file.write_text("mine")
    assert main(["export", "-o", str(a_file)]) == 2
    assert capsys.readouterr().err == f"safesep: error: --output = '{a_file}': must be a folder (a file of that name exists)\n"
    assert main(["export", "-o", str(a_file / "sub")]) == 2
    assert "must be a folder" in capsys.readouterr().err
    assert a_file.read_text() == "mine"


def test_same_object_id_for_both_bodies_is_refused(tmp_path):
    m = default_mission().replace(deployed={"object_id": "CARRIER"})
    with pytest.raises(InputError) as e:
        write_ccsds(m, tmp_path)
    assert str(e.value) == ("deployed.object_id = 'CARRIER': must be different from carrier.object_id "
                            "(one OEM holds both bodies, told apart by OBJECT_ID)")


def test_segments_cover_release_to_e24(plan):
    segs = nominal_segments(plan, step_s=600.0)
    assert [s[0] for s in segs] == ["carrier", "carrier", "deployed"]
    assert (segs[0][1][0], segs[0][1][-1], segs[1][1][0], segs[1][1][-1]) == (0.0, plan.t2_s, plan.t2_s, plan.t_e24_s)
    for _, t, r, v in segs:
        assert r.shape == v.shape == (3, t.size) and np.all(np.diff(t) > 0)


def test_opm_in_tai_and_in_xml_read_the_same(tmp_path, out_dir):
    utc = opm.read_opm_text(GOOD_KVN)
    tai = opm.read_opm_text(GOOD_KVN.replace("TIME_SYSTEM = UTC", "TIME_SYSTEM = TAI")
                              .replace("EPOCH = 2026-12-14T01:00:00.000", "EPOCH = 2026-12-14T01:00:37.000"))
    assert tai.epoch_tai_s == utc.epoch_tai_s  # TAI - UTC = 37 s in 2026 (IERS Bulletin C)
    k, x = opm.read_opm(out_dir / "carrier.opm"), opm.read_opm(out_dir / "carrier.opm.xml")
    assert (k.epoch_tai_s, k.r_m.tolist(), k.v_m_s.tolist(), k.maneuvers) == \
        (x.epoch_tai_s, x.r_m.tolist(), x.v_m_s.tolist(), x.maneuvers)


def test_opm_orbit_outside_the_model(tmp_path):
    path = tmp_path / "eccentric.opm"
    path.write_text(GOOD_KVN.replace("Z_DOT = 7.54 [km/s]", "Z_DOT = 7.8 [km/s]"))
    with pytest.raises(ccsds.OpmError) as e:
        resolve_carrier(default_mission(), carrier_opm=path)
    assert str(e.value).startswith(f"{path}: the OPM's carrier orbit is outside the model: carrier.eccentricity = ")
    assert str(e.value).endswith(": must be in [0, 0.01)")
