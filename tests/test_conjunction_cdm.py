"""CCSDS CDMs (issue 32): reading CARA's files as distributed, one-line errors, writing KVN and
XML, Orekit's CDM parser reading safesep's files back, and ``safesep conjunction``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import safesep.api as api
from safesep.cli import main
from safesep.io.formats.cdm import COVARIANCE_KEYS

DATA = Path(__file__).parent / "data" / "cara"
CASE1 = DATA / "AlfanoTestCase01.cdm"
#: Position [m] and covariance [m^2] differences that are round-off of a km -> m conversion.
a_micrometre = 1e-6
round_off = 1e-12


def test_cara_cdm_read_as_distributed():
    """AlfanoTestCase01.cdm (CARA_Analysis_Tools a80d016, DataFiles/SampleCDMs): states in km,
    the RTN covariance in m**2, COMMENT HBR = 15.0, its [m]-labelled relative velocities ignored."""
    c = api.read_cdm(CASE1)
    o1, o2 = c.objects
    assert c.hbr_m == 15.0 and c.message_id == "A09_case_01" and c.miss_distance_m == 5.049717
    np.testing.assert_allclose(o1.r_m, [153446.765, 41874155.870, 0.0], rtol=0, atol=a_micrometre)
    np.testing.assert_allclose(o2.v_m_s, [3066.864761, -11.363615, -0.000001], rtol=0, atol=1e-9)
    assert o1.cov_rtn[0, 0] == 1.988970273925819e+01 and o1.cov_rtn[1, 0] == o1.cov_rtn[0, 1] == -3.524140813027809e+02
    assert o1.cov_rtn[5, 5] == 3.390390010767800e-09 and np.allclose(o1.cov_rtn, o1.cov_rtn.T)


def _cdm_lines():
    return CASE1.read_text().splitlines()


@pytest.mark.parametrize("edit, message", [
    (lambda ls: [ln for ln in ls if not ln.startswith("CT_T")], "missing mandatory keyword CT_T [m**2]"),
    (lambda ls: [ln.replace("[km]", "[m]") if ln.startswith("X ") else ln for ln in ls], "X in [m], expected [km]"),
    (lambda ls: [ln.replace("153.446765", "abc") for ln in ls], "X = 'abc', expected a number in [km]"),
    (lambda ls: [ln.replace("= EME2000", "= ITRF") for ln in ls], "REF_FRAME = ITRF, expected an inertial frame"),
    (lambda ls: [ln for ln in ls if not ln.startswith("TCA")], "missing mandatory keyword TCA"),
    (lambda ls: ls + ["not a keyword line"], "expected 'KEYWORD = value [unit]'"),
    (lambda ls: [ln.replace("COMMENT HBR                        = 15.0", "COMMENT HBR = -3")
                 for ln in ls], "COMMENT HBR = -3, expected a radius >= 0 [m]"),
])
def test_a_malformed_cdm_gives_one_line_naming_the_problem(tmp_path, edit, message):
    path = tmp_path / "bad.cdm"
    path.write_text("\n".join(edit(_cdm_lines())) + "\n")
    with pytest.raises(api.CdmError) as err:
        api.read_cdm(path)
    assert message in str(err.value) and "\n" not in str(err.value) and str(path) in str(err.value)


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Case 1 written by safesep as KVN and XML, with a Pc and its method."""
    c = api.read_cdm(CASE1)
    c = api.Cdm(c.tca_tai_s, c.objects, c.hbr_m, 2e8, "SAFESEP", "A09-1-SAFESEP", None,
                collision_probability=0.2168, collision_probability_method="FOSTER-1992")
    out = tmp_path_factory.mktemp("cdm")
    paths = {}
    for xml in (False, True):
        p = out / ("case1.cdm.xml" if xml else "case1.cdm")
        p.write_text(api.cdm_text(c, xml=xml))
        paths[xml] = p
    return c, paths


@pytest.mark.parametrize("xml", [False, True])
def test_safesep_reads_back_what_it_wrote(written, xml):
    c, paths = written
    back = api.read_cdm(paths[xml])
    assert back.tca_tai_s == c.tca_tai_s and back.hbr_m == c.hbr_m and back.collision_probability == 0.2168
    for a, b in zip(c.objects, back.objects):
        np.testing.assert_allclose(b.r_m, a.r_m, rtol=0, atol=a_micrometre)
        np.testing.assert_allclose(b.v_m_s, a.v_m_s, rtol=round_off)
        np.testing.assert_array_equal(b.cov_rtn, a.cov_rtn)


@pytest.mark.parametrize("xml", [False, True])
def test_orekit_reads_safesep_cdm_with_the_same_states_and_covariances(written, xml):
    pytest.importorskip("orekit_jpype")
    from orekit_ccsds import parse, to_seconds_tai

    c, paths = written
    cdm = parse(paths[xml], "cdm")
    rel = cdm.getRelativeMetadata()
    assert abs(to_seconds_tai(rel.getTca()) - c.tca_tai_s) < 1e-6
    assert "HBR = 15.0" in list(rel.getComment())
    assert float(rel.getMissDistance()) == pytest.approx(np.linalg.norm(c.objects[1].r_m - c.objects[0].r_m), rel=1e-12)
    assert float(rel.getCollisionProbability()) == 0.2168
    for seg, obj in zip(cdm.getSegments(), c.objects):
        meta, data = seg.getMetadata(), seg.getData()
        assert str(meta.getObjectName()) == obj.object_name and str(meta.getRefFrame().getName()) == "EME2000"
        sv = data.getStateVectorBlock()
        p, v = sv.getPositionVector(), sv.getVelocityVector()
        np.testing.assert_allclose([p.getX(), p.getY(), p.getZ()], obj.r_m, rtol=0, atol=a_micrometre)
        np.testing.assert_allclose([v.getX(), v.getY(), v.getZ()], obj.v_m_s, rtol=round_off, atol=1e-12)
        m = data.getRTNCovarianceBlock().getRTNCovarianceMatrix()
        got = np.array([[m.getEntry(i, j) for j in range(6)] for i in range(6)])
        np.testing.assert_allclose(got, obj.cov_rtn, rtol=round_off, atol=0)
    assert len(COVARIANCE_KEYS) == 21


def test_safesep_conjunction_json(capsys):
    code = main(["conjunction", str(DATA / "AlfanoTestCase05.cdm"), "--window-s", "1419", "--method", "all",
                 "--samples", "300", "--json"])
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert code == 0 and err == ""
    assert set(d) >= {"pc_2d", "pc_mc", "pc_3d", "miss_distance_m", "relative_speed_m_s", "valid_methods",
                      "recommendation", "cdm"}
    assert set(d["pc_mc"]) >= {"estimate", "ci95", "samples"} and d["pc_mc"]["samples"] == 300
    assert d["valid_methods"] == ["2d", "mc", "3d"] and d["recommended_method"] == "2d"
    assert abs(d["pc_2d"] / 0.044492344523551 - 1) < 0.005 and d["cdm"]["hbr_source"] == "COMMENT HBR of the CDM"
    assert "above NASA CARA's 1e-4" in d["recommendation"]


def test_safesep_conjunction_text_flags_the_2d_method_on_a_slow_encounter(capsys):
    code = main(["conjunction", str(DATA / "AlfanoTestCase02.cdm"), "--window-s", "21600", "--method", "2d"])
    out, _ = capsys.readouterr()
    assert code == 0
    assert "2-D (Foster)    0.0062218" in out and "no: the 2-D Pc from the states" in out
    assert "compute the Monte Carlo (--method mc)" in out


@pytest.mark.parametrize("argv, message", [
    (["--samples", "0"], "--samples = 0: must be a whole number in [1, 100000000]"),
    (["--window-s", "-5"], "--window-s = -5 s: must be a half-width > 0"),
    (["--hbr-m", "nan"], "--hbr-m = nan m: must be a finite radius >= 0"),
])
def test_safesep_conjunction_bad_options_exit_2_with_one_line(capsys, argv, message):
    code = main(["conjunction", str(CASE1), *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and message in err and err.count("\n") == 1


def test_a_cdm_without_hbr_needs_the_option(capsys, tmp_path):
    path = tmp_path / "nohbr.cdm"
    path.write_text("\n".join(ln for ln in _cdm_lines() if not ln.startswith("COMMENT HBR")) + "\n")
    code = main(["conjunction", str(path), "--method", "2d"])
    _, err = capsys.readouterr()
    assert code == 2 and f"--hbr-m = None m: must be given: {path} has no COMMENT HBR line" in err
    code = main(["conjunction", str(path), "--method", "2d", "--hbr-m", "15", "--window-s", "21600"])
    out, _ = capsys.readouterr()
    assert code == 0 and "15 m (option --hbr-m)" in out


def test_a_missing_cdm_file_exits_2(capsys, tmp_path):
    code = main(["conjunction", str(tmp_path / "none.cdm")])
    _, err = capsys.readouterr()
    assert code == 2 and "no such CDM file" in err
