"""One answer everywhere (issue 35): one camera for the design checks, the figures, the optimizer
and the verdict; the design checks ask the verdict's questions over the verdict's windows; every
physical input from the mission file; waivers with an authority; the design search under the
verdict's rule; the report's words."""

import importlib.metadata
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from safesep.cli import main
from safesep.mission.camera import camera_of, nominal_events, nominal_path
from safesep.mission.design import design_separation
from safesep.mission.events import EVENT
from safesep.mission.files import default_mission
from safesep.physics.drag import relative_rtn
from safesep.physics.pathevents import event_nodes, guard_after_release_s, trajectory_events
from safesep.studies.acceptance.verdict import checks_with_status
from missionfile import to_toml, write_mission

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
one_millimetre = 1e-3
#: Fractions of the camera window: the two event definitions agree far below a millisecond of an hour.
one_millisecond_in_an_hour = 1e-3 / 3600.0


def _pathevents_of_the_nominal(design, mission, p_m_s, cam, nodes_per_rev=512):
    """The events of the nominal trajectory by the Monte Carlo's definition
    (:func:`safesep.physics.pathevents.trajectory_events`, cubic Hermite between nodes), with the
    window from the release under the one release guard, as
    :func:`safesep.truth.fields.trajectory_fields` calls it (the release itself is no minimum)."""
    path = nominal_path(design, mission, p_m_s)
    t = event_nodes(path.t2_s, path.te24_s, path.period_s, nodes_per_rev)
    u = path.u1_rad + path.n_rad_s * t
    r1, v1 = relative_rtn(path.x1[:, None], path.u1_rad, u, path.n_rad_s, path.c_m)
    r2, v2 = relative_rtn(path.x2[:, 0][:, None], path.u2_rad, u, path.n_rad_s, path.c_m)
    before = t < path.t2_s
    p, v = np.where(before, r1, r2)[:, None, :], np.where(before, v1, v2)[:, None, :]
    ev = trajectory_events(t, p, v, (0.0, path.te24_s), (path.t2_s + cam.window_s[0], path.t2_s + cam.window_s[1]),
                           cam.half_fov_r_rad, cam.half_fov_n_rad, cam.range_m, boresight=cam.boresight,
                           release_guard_s=guard_after_release_s(path.n_rad_s))
    after = trajectory_events(t, p, v, (path.t2_s, path.te24_s), None)
    ev["rn_min_after_burn2_m"] = after["rn_min_m"]
    return {k: float(np.asarray(x)[0]) for k, x in ev.items()}


@pytest.mark.parametrize("case", ["built-in", "following", "narrow field of view"])
def test_the_nominal_events_are_the_monte_carlos_events_of_the_same_trajectory(case):
    from safesep.mission.camera import CameraSetup

    m = default_mission()
    if case == "following":
        m = m.replace(constraints={"configuration": "following"})
    d = design_separation(m)
    cam = camera_of(m)
    if case == "narrow field of view":  # narrower than the design's Table 2 assumes: out of the R field of view
        cam = CameraSetup(cam.window_s, 20000.0, math.radians(3.5), cam.half_fov_n_rad, cam.boresight)
    for p in (0.0, 0.1, 0.055):
        mine, ref = nominal_events(d, m, p, cam), _pathevents_of_the_nominal(d, m, p, cam)
        for key in ("rn_min_after_burn2_m", "d3_min_m"):
            assert mine[key] == pytest.approx(ref[key], abs=one_millimetre), (p, key)
        for key in ("cam_fov_out_frac", "cam_range_out_frac", "cam_out_frac"):
            assert mine[key] == pytest.approx(ref[key], abs=one_millisecond_in_an_hour), (p, key)
    if case == "narrow field of view":
        assert mine["cam_fov_out_frac"] > 0.0 and mine["fov_r_max_deg"] > 3.5


def test_the_nominal_events_broadcast_over_p():
    m = default_mission()
    d = design_separation(m)
    grid = np.array([[0.0, 0.03], [0.055, 0.1]])
    many = nominal_events(d, m, grid)
    assert many["cam_out_frac"].shape == (2, 2)
    for i in range(2):
        for j in range(2):
            one = nominal_events(d, m, float(grid[i, j]))
            for key in ("rn_min_after_burn2_m", "d3_min_m", "cam_out_frac", "range_max_m"):
                assert many[key][i, j] == pytest.approx(one[key], abs=1e-9), key


def test_one_camera_for_the_truth_engine_and_the_checks():
    from safesep.truth.fields import camera_setup

    m = default_mission().replace(camera={"window_start_s": 100.0, "window_end_s": 2000.0, "detection_range_m": 9000.0})
    cam = camera_of(m)
    assert camera_setup(m) == cam
    assert cam.window_s == (100.0, 2000.0) and cam.range_m == 9000.0
    assert cam.half_fov_r_rad == pytest.approx(math.radians(m.constraints.camera_half_fov_r_deg))


def test_the_design_checks_ask_the_verdicts_questions_over_the_verdicts_windows():
    """Each check along the nominal trajectory names the verdict's event of the same question and
    has its window (issue 35: design PASSed safety 5 over one revolution while the event looked
    from burn 2 to E24); its value is the event's field of a release without dispersion."""
    from safesep.truth.fields import linear_physical_fields

    m = default_mission()
    checks = checks_with_status(design_separation(m), m)
    along = [c for c in checks if c["event"]]
    assert {c["identifier"]: c["event"] for c in along} == {
        "safety 5": "rn_below_min", "3-D distance": "d3_below_min", "visibility 1": "camera_range_out",
        "visibility 2": "camera_fov_out", "visibility 3": "camera_fov_out"}
    for c in along:
        assert c["window"] == EVENT[c["event"]].window
    # A mission without dispersions: every Monte Carlo sample is the nominal release.
    still = m.replace(errors={"sigma_f1": 0.0, "sigma_f2": 0.0, "attitude_sigma_arcsec": 0.0,
                              "delta_b_sigma_fraction": 0.0})
    fields = linear_physical_fields(still, samples=2, seed=1, workers=1)
    ev = nominal_events(design_separation(still), still, still.montecarlo.p_m_s)
    for key in ("rn_min_after_burn2_m", "d3_min_m"):
        assert fields[key][0] == pytest.approx(ev[key], abs=0.01), key  # the engine's 32 nodes a revolution
    assert fields["cam_out_frac"][0] == pytest.approx(ev["cam_out_frac"], abs=1e-5)
    by_id = {c["identifier"]: c for c in along}
    assert by_id["safety 5"]["value"] == pytest.approx(ev["rn_min_after_burn2_m"])


def test_the_built_in_camera_check_is_advisory_and_the_papers_bound_a_proxy():
    m = default_mission()
    checks = {c["identifier"]: c for c in checks_with_status(design_separation(m), m)}
    vis1 = checks["visibility 1"]
    assert vis1["status"] == "ADVISORY" and vis1["role"] == "advisory"
    assert vis1["value"] == pytest.approx(10291.8, abs=0.1) and vis1["limit"] == 10000.0  # beyond the 10 km range
    proxy = checks["visibility 1 proxy"]
    assert proxy["status"] == "PROXY" and proxy["value"] == pytest.approx(8990.2, abs=0.1)  # Eq. (14), k = 3
    assert checks["safety 5 proxy"]["status"] == "PROXY"
    # A hard camera ([acceptance] visibility_advisory = false) makes the same check FAIL.
    hard = m.replace(acceptance={"visibility_advisory": False})
    assert {c["identifier"]: c for c in checks_with_status(design_separation(hard), hard)}["visibility 1"]["status"] == "FAIL"


def test_the_camera_sentence_says_what_takes_the_satellite_out_and_what_would_keep_it():
    from safesep.mission.advice import camera_explanation

    m = default_mission()
    e = camera_explanation(design_separation(m), m)
    assert not e["in_view"] and e["cause"] == "range"
    assert e["first_out_s"] == pytest.approx(860.05, abs=0.1)
    assert e["adlambda_e2_m"] + e["two_ade_m"] + (e["adlambda_at_max_m"] - e["adlambda_e2_m"]) >= 10000.0
    assert "aδλ = 9038 m" in e["text"] and "2aδe = 981 m" in e["text"] and "10292 m" in e["text"]
    assert "k = 1" in e["advice"] and "a range of at least 10292 m" in e["advice"] and "ending by 860 s" in e["advice"]
    k1 = m.replace(aim={"k": 1})
    assert camera_explanation(design_separation(k1), k1)["in_view"]


# --- every physical input from the mission file ------------------------------------------------------

def _cubesat_without(tmp_path, section=None, key=None):
    data = tomllib.loads((EXAMPLES / "cubesat_sso.toml").read_text(encoding="utf-8"))
    if key is None:
        data.pop(section)
    else:
        data[section].pop(key)
    path = tmp_path / "cubesat.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    return path


@pytest.mark.parametrize("command", ["design", "run", "contingency"])
@pytest.mark.parametrize("missing, line", [
    (("camera", None), "missing [camera] window_start_s: start of the camera window, after burn 2 [s]"),
    (("deployer", "offset_rtn_m"), "missing [deployer] offset_rtn_m: the deployer's exit point from the carrier's "
                                   "centre of mass, carrier RTN axes at the release (recontact at release, issue 23) [m]"),
    (("acceptance", "passive_safety_max"), "missing [acceptance] passive_safety_max: largest acceptable probability of "
                                           "the passive safety event"),
])
def test_a_missing_physical_input_is_one_line_naming_it_and_exit_2(capsys, tmp_path, command, missing, line):
    path = _cubesat_without(tmp_path, *missing)
    out_dir = tmp_path / "out"
    argv = [command, str(path)] + (["-o", str(out_dir)] if command == "run" else [])
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err == (f"safesep: error: {path}: {line}; a mission file must give every physical parameter "
                            "(only numerical settings default)\n")
    assert not out_dir.exists()  # nothing written


def test_the_examples_state_their_own_camera_and_exit_point():
    from safesep.mission.files import load_mission

    cubesat = load_mission(EXAMPLES / "cubesat_sso.toml")
    assert cubesat.camera.detection_range_m == 12000.0  # its own camera, not the paper's 10 km
    for path in EXAMPLES.glob("*.toml"):
        m = load_mission(path)
        assert any(x != 0.0 for x in m.deployer.offset_rtn_m), path  # not the carrier's centre of mass
        assert m.document.identifier, path


# --- waivers with an authority ---------------------------------------------------------------------

@pytest.mark.parametrize("changes, line", [
    ("[document]\nwaiver_authority = []\n",
     "acceptance.eq22_lower_bound_waiver: a waiver needs an authority, and [document] waiver_authority names none "
     "(who may grant a waiver)"),
    ("[acceptance]\neq22_lower_bound_waiver_owner = \"a passer-by\"\n",
     "acceptance.eq22_lower_bound_waiver_owner = 'a passer-by': must be one of [document] waiver_authority "
     "(\"the paper (Wermuth, Gaias, D'Amico 2015), reproduced\"), who may grant a waiver"),
])
def test_a_waiver_without_its_authority_is_one_line_and_exit_2(capsys, tmp_path, changes, line):
    path = write_mission(tmp_path / "m.toml", changes)
    assert main(["design", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == f"safesep: error: {path}: {line}\n"


def test_a_waiver_needs_the_document_section(capsys, tmp_path):
    path = write_mission(tmp_path / "m.toml", drop=("document",))
    assert main(["design", str(path)]) == 2
    assert "a waiver needs an authority" in capsys.readouterr().err


def test_the_built_in_waiver_says_it_reproduces_the_paper():
    m = default_mission()
    assert m.acceptance.eq22_lower_bound_waiver.startswith("reproduces the paper, not a granted waiver")
    assert m.acceptance.eq22_lower_bound_waiver_owner in m.document.waiver_authority


def test_a_mission_without_a_waiver_needs_no_authority(tmp_path):
    from missionfile import NO_WAIVER
    from safesep.mission.files import load_mission

    path = write_mission(tmp_path / "m.toml", "[document]\nwaiver_authority = []\n", drop=NO_WAIVER)
    assert load_mission(path).acceptance.eq22_lower_bound_waiver is None


# --- the design search under the verdict's rule -----------------------------------------------------

def test_the_search_has_the_verdicts_events_and_roles():
    from safesep.studies.acceptance.chance import event_roles
    from safesep.studies.acceptance.safetycase import engine_case

    m = default_mission()
    roles = event_roles(m)
    case = engine_case({}, m.acceptance)
    assert list(roles) == [e["event"] for e in case["verdict_events"]]
    assert {e: r["hard"] for e, r in roles.items()} == {e["event"]: not e["advisory"] for e in case["verdict_events"]}


def test_too_few_samples_for_the_verdicts_thresholds_is_said():
    from safesep.studies.design.optimize import optimize_design

    r = optimize_design(default_mission(), samples=5000, candidates=10)
    assert r.best is None and "recontact" in r.binding
    assert "at least 38411 samples needed" in r.infeasible


def test_an_infeasible_baseline_keeps_its_numbers_and_says_why():
    from safesep.studies.design.candidates import design_dict
    from safesep.studies.design.optimize import optimize_design

    m = default_mission().replace(montecarlo={"p_m_s": 0.0}, acceptance={"recontact_max": 0.001})  # p = 0: approach
    r = optimize_design(m, samples=4000, candidates=10)
    base = design_dict(r.baseline)
    assert base["feasible"] is False and base["risk"]["estimate"] > 0.3  # Figure 5: > 40 % approach
    assert "approach_e2" in base["reason"] and base["verdict_rule"]
    assert base["risk"]["counts"]["camera_out"] > 0  # the verdict's events counted all the same


def test_a_knife_edge_margin_is_flagged():
    from safesep.mission.design import Check
    from safesep.studies.design.candidates import Candidate
    from safesep.studies.design.searchrule import KNIFE_EDGE_FRACTION, knife_edge, smallest_margins

    checks = [Check("safety 6", "drift direction", True, 0.1413, 0.1410, 0.0003, "m/s"),
              Check("safety 1", "radar", True, 8000.0, 5000.0, 3000.0, "m"),
              Check("visibility 1", "camera range", False, 10291.8, 10000.0, -291.8, "m", "advisory")]
    c = Candidate(590.0, 400.0, 3, 0.055, 88.0, True, 1000, checks=checks)
    rows = smallest_margins(c)
    assert [r["identifier"] for r in rows] == ["visibility 1", "safety 6", "safety 1"]
    assert rows[0]["broken"] and not rows[0]["knife_edge"]
    assert rows[1]["knife_edge"] and 0.0003 / 0.1410 <= KNIFE_EDGE_FRACTION
    assert knife_edge(c) == ["safety 6"]


# --- the words ---------------------------------------------------------------------------------------

def test_the_version_is_the_packages_and_the_changelogs():
    import safesep

    assert safesep.__version__ == importlib.metadata.version("safesep")
    changelog = (Path(__file__).resolve().parents[1] / "CHANGELOG.md").read_text(encoding="utf-8")
    assert re.search(r"^## (\S+)", changelog, re.M).group(1) == safesep.__version__


def test_the_platform_lists_every_numerical_library():
    from safesep.io.document import platform_versions

    libs = platform_versions()["libraries"]
    for name in ("numpy", "scipy", "numba", "llvmlite", "heyoka", "pymsis", "pydantic", "matplotlib"):
        assert libs[name] == importlib.metadata.version(name), name


def test_an_agreement_below_the_papers_limit_says_so():
    from safesep.report.agreement import agreement
    from safesep.report.summary import differences_text

    row = {"where": "Figure 8", "statement": "about 150 m or more", "unit": "m",
           **agreement("at_least", 150.0, 144.8, tolerance=15.0)}
    assert row["agrees"] == "agrees"
    assert differences_text([row]) == ["Figure 8: the paper says about 150 m or more; this run agrees only within the "
                                       "stated tolerance: 144.8 is below the paper's 150 by 5.2"]
    assert agreement("at_least", 150.0, 151.0, tolerance=15.0)["caveat"] is None


def test_a_clipped_minimum_is_not_printed_as_zero():
    from safesep.report.htmlreport import _distance, _sci

    assert _distance(0.0) == "0 m (the bodies meet)" and _distance(101.54) == "101.5 m"
    assert _sci(3.009e-27) == "< 1e-20"


#: A probability in the report's text: a number in scientific notation.
SCIENTIFIC = re.compile(r"\b\d+(?:\.\d+)?e-(\d+)\b")


def test_no_probability_below_1e_20_in_the_report(report_for_browser):
    """The report's text (what a reader sees, figures' captions included) prints no number the
    report itself calls meaningless: no value in scientific notation below 1e-20."""
    from html import unescape

    html = report_for_browser.read_text(encoding="utf-8")
    text = unescape(re.sub(r"<[^>]+>", " ", re.sub(r"<(style|script)\b.*?</\1>", " ", html, flags=re.S)))
    text = re.sub(r"data:image/png;base64,\S+", " ", text)
    tiny = [m.group(0) for m in SCIENTIFIC.finditer(text) if int(m.group(1)) > 20]
    assert tiny == []


def test_the_report_names_what_the_run_did(report_for_browser):
    import json

    s = json.loads((report_for_browser.parent / "summary.json").read_text(encoding="utf-8"))
    lim = " ".join(s["document"]["limitations"])
    assert "truth model" in lim and "J2" in lim and "orbit-determination" in lim and "plume" in lim
    assert "tip-off rates" in lim and "burn-timing" in lim
    assert "the paper's proxies" not in lim  # the verdict judges along each trajectory
    v = s["verdict"]
    assert v["camera"]["text"].startswith("The nominal trajectory itself is beyond the 10000 m range from 860 s")
    assert [r["field"] for r in v["smallest_distances"]] == ["rn_min_after_burn2_m", "d3_min_m"]
    assert all(r["truth"]["min_m"] > 0.0 for r in v["smallest_distances"])
    assert s["document"]["identifier"] == "SAFESEP-BIROS-AVANTI-PAPER"
    html = report_for_browser.read_text(encoding="utf-8")
    assert 'counter(page) " of " counter(pages)' in html and '"SAFESEP-BIROS-AVANTI-PAPER"' in html
    assert "3-d" not in html and "r-n (" not in html and "hermite" not in html
