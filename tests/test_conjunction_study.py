"""The release study's conjunctions (issue 32): the nominal plan's predicted close approaches on
the truth model, each with the mission's orbit-determination covariances, assessed against NASA
CARA's 1e-4, and written as CDMs that Orekit reads back."""

from __future__ import annotations

import numpy as np
import pytest

import safesep.api as api
from safesep.mission.files import default_mission, mission_from_dict
from safesep.report.conjunctions import _curve, approach_cdms, figure_pc_against_scale
from safesep.studies.risk.conjunctions import conjunction_study, nominal_states
from safesep.truth.nonlinear import NonlinearModel

a_millimetre = 1e-3
one_second = 1.0


@pytest.fixture(scope="module")
def study():
    m = default_mission()
    nm = NonlinearModel.from_mission(m, "j2+drag")
    return conjunction_study(m, nm=nm), nm


def test_the_approaches_are_the_minima_of_the_sampled_distance(study):
    """An independent scan: the nominal release on the truth model every 0.5 s within a minute of
    each approach; its smallest distance is the approach's miss, at its time."""
    cs, nm = study
    assert len(cs.approaches) >= 10
    for ap in cs.approaches[:4]:
        t = ap.t_s + np.arange(-60.0, 60.5, 0.5)
        (rc, _, rd, _), _ = nominal_states(nm, np.concatenate([[0.0], t]))
        d = np.linalg.norm(rd - rc, axis=0)[1:]
        assert d.min() >= ap.miss_m - a_millimetre and d.min() - ap.miss_m < 1e-2
        assert abs(t[np.argmin(d)] - ap.t_s) <= one_second


def test_the_windows_tile_the_horizon(study):
    cs, nm = study
    aps = cs.approaches
    assert aps[0].t_s + aps[0].window_s[0] == pytest.approx(0.5 * nm.period_s)
    assert aps[-1].t_s + aps[-1].window_s[1] == pytest.approx(nm.te24_s)
    for a, b in zip(aps, aps[1:]):
        assert a.t_s + a.window_s[1] == pytest.approx(b.t_s + b.window_s[0])
        assert a.window_s[0] < 0.0 < a.window_s[1]


def test_every_approach_is_assessed_below_cara_threshold_with_a_valid_method(study):
    cs, _ = study
    d = cs.to_dict()
    assert d["threshold"] == api.CARA_PC_THRESHOLD == 1e-4 and "NASA CARA" in d["threshold_source"]
    assert d["covariance_sources"]["deployed"] == default_mission().conjunction.deployed_source
    assert not d["any_above_threshold"]
    for r in d["approaches"]:
        assert r["recommended_method"] in r["valid_methods"] and r["recommended_pc"] < 1e-4
    first = cs.assessments[0]      # one revolution after the release, 2.8 km: a slow encounter
    assert not first.validity.valid and first.pc_mc is not None and first.pc_3d is not None


def test_the_monte_carlo_holds_the_3d_nc_of_the_closest_approach(study):
    """Two independent valid methods on the plan's largest Pc: the 3-D Nc inside the Monte Carlo's 95 % interval."""
    cs, _ = study
    a = cs.assessments[cs.worst()]
    assert a.pc_mc.hits > 0 and a.pc_mc.ci95[0] <= a.pc_3d <= a.pc_mc.ci95[1]


@pytest.mark.parametrize("xml", [False])
def test_the_report_cdms_are_read_back_by_safesep_and_orekit(study, tmp_path, xml):
    pytest.importorskip("orekit_jpype")
    from orekit_ccsds import parse, to_seconds_tai

    cs, _ = study
    texts = approach_cdms(cs, creation_tai_s=cs.release_tai_s)
    assert len(texts) == len(cs.approaches)
    for (name, text), ap, a in list(zip(texts.items(), cs.approaches, cs.assessments))[:3]:
        path = tmp_path / name
        path.write_text(text)
        back = api.read_cdm(path)
        assert back.hbr_m == pytest.approx(a.hbr_m) and back.collision_probability == a.recommended_pc
        o = parse(path, "cdm")
        assert abs(to_seconds_tai(o.getRelativeMetadata().getTca()) - (cs.release_tai_s + ap.t_s)) < 1e-6
        for seg, r, cov in zip(o.getSegments(), (ap.r_carrier_m, ap.r_deployed_m), ("carrier", "deployed")):
            p = seg.getData().getStateVectorBlock().getPositionVector()
            np.testing.assert_allclose([p.getX(), p.getY(), p.getZ()], r, rtol=0, atol=1e-6)
            m = seg.getData().getRTNCovarianceBlock().getRTNCovarianceMatrix()
            got = np.array([[m.getEntry(i, j) for j in range(6)] for i in range(6)])
            np.testing.assert_allclose(got, cs.mission.conjunction.covariance_rtn(cov), rtol=1e-12)


def test_the_pc_against_covariance_scale_figure(study):
    cs, _ = study
    curve = _curve(cs, cs.worst())
    assert len(curve["pc_2d"]) == 81 and curve["max_pc"] >= max(curve["pc_2d"]) * (1 - 1e-9)
    assert curve["pc_3d"] and curve["pc_3d"][curve["nc_scales"].index(1.0)] == pytest.approx(
        cs.assessments[cs.worst()].pc_3d, rel=1e-9)
    fig = figure_pc_against_scale(curve)
    lo, hi = fig.axes[0].get_ylim()
    assert 1e-30 <= lo < 1e-9 and hi >= 1.0


def test_bad_od_sigmas_give_one_line():
    data = default_mission().model_dump()
    data["conjunction"]["deployed_sigma_rtn_m"] = [0.0, 500.0, 50.0]
    with pytest.raises(api.InputError) as err:
        mission_from_dict(data)
    assert "conjunction.deployed_sigma_rtn_m = [0, 500, 50] m: must be three sigmas in (0, 100000] m" in str(err.value)


def test_a_plan_without_close_approaches_gets_an_empty_section(tmp_path):
    """No approach (say, a drift that never brings the bodies back): a table without rows, no
    figure, no CDM, and the page still renders (the report's Jinja2 is strict about undefined names)."""
    from safesep.report.conjunctions import write_cdms
    from safesep.report.htmlreport import environment
    from safesep.studies.risk.conjunctions import ConjunctionStudy

    cs = ConjunctionStudy(default_mission(), [], [], release_tai_s=0.0)
    d = {**cs.to_dict(), "title": "t", "_cdm_texts": {}, "scale_curve": None}
    assert write_cdms(tmp_path, d) == [] and d["cdm_files"] == [] and not (tmp_path / "cdm").exists()
    html = environment().get_template("section_conjunctions.html").render(sec=d, figure=lambda stem: "")
    assert "below the threshold" in html and "<td class=\"num\">" not in html
