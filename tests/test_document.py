"""Document control (issue 22): agreement with the paper by one rule, the document's record of
the run, the inputs' origins."""

import json

import numpy as np

import pytest

from safesep.report.agreement import AGREES, DIFFERS, agreement
from safesep.cli import main
from safesep.io.document import RunContext, document_control, mission_sha256, waivers
from safesep.mission.inputs import input_rows
from safesep.mission.files import default_mission, load_mission
from safesep.report.summary import differences_text

from missionfile import write_mission


# --- agreement by rule ---------------------------------------------------------------------------

def test_a_paper_value_outside_the_interval_differs():
    """Figure 5's 'about 3.6 %' against a run whose interval is [3.263, 3.487] % (the issue's case)."""
    r = agreement("about", 0.036, 0.03375, [0.03263, 0.03487], count=3375)
    assert r["agrees"] == DIFFERS
    assert r["difference"] == pytest.approx(0.03375 - 0.036)


def test_a_paper_value_inside_the_interval_agrees():
    assert agreement("about", 0.036, 0.0355, [0.0344, 0.0367], count=3550)["agrees"] == AGREES


def test_no_sample_agrees_only_with_no_sample():
    """Figure 4's 'no sample with aδa > 0' does not agree with one sample."""
    assert agreement("none", 0.0, 0.0, [0.0, 3.8e-5], count=0)["agrees"] == AGREES
    assert agreement("none", 0.0, 1e-5, [1.8e-6, 5.7e-5], count=1)["agrees"] == DIFFERS


def test_a_lower_bound_with_a_sample_below_it_differs():
    """Figure 9's 'farther than 1600 m' against a smallest crossing of 1446 m: differs by 154 m."""
    r = agreement("above", 1600.0, 1446.0)
    assert (r["agrees"], r["difference"]) == (DIFFERS, -154.0)


def test_a_stated_tolerance_is_the_only_slack():
    assert agreement("near", 0.055, 0.064, tolerance=0.01)["agrees"] == AGREES
    assert agreement("near", 0.055, 0.066, tolerance=0.01)["agrees"] == DIFFERS


def test_the_differences_list_names_each_differing_row_with_its_amount():
    rows = [{"where": "Figure 5", "statement": "about 3.6 % with aδλ < 5 km at E24", "paper": 0.036,
             "model": 0.03375, "samples": 100000, "ci95": [0.03263, 0.03487], "unit": "probability",
             "known_difference": False, **agreement("about", 0.036, 0.03375, [0.03263, 0.03487])},
            {"where": "Figure 4", "statement": "no sample", "paper": 0.0, "model": 0.0, "samples": 100000,
             "ci95": [0.0, 3.8e-5], "unit": "probability", "known_difference": False,
             **agreement("none", 0.0, 0.0, [0.0, 3.8e-5], count=0)}]
    (line,) = differences_text(rows)
    assert line.startswith("Figure 5: the paper says about 3.6 %") and "differs by -0.225 percentage points" in line


# --- document control ----------------------------------------------------------------------------

def _summary_stub(mission):
    run = {"title": "nominal", "samples": 1000, "seed": 7}
    return {"runs": {"nominal": run}, "table3": {"samples": 1000},
            "sections": {"fidelity": {"title": "Fidelity", "section_samples": 20, "seed": 7}},
            "checks": [{"identifier": "Eq. (22)", "description": "d", "status": "WAIVED",
                        "waiver": mission.acceptance.eq22_lower_bound_waiver}]}


def test_document_control_holds_what_a_board_needs():
    m = default_mission()
    ctx = RunContext(argv=["run", "--samples", "1000"], mission_path=None)
    doc = document_control(_summary_stub(m), m, ctx)
    assert doc["command"] == "safesep run --samples 1000"
    assert doc["mission_sha256"] == mission_sha256(None) and len(doc["mission_sha256"]) == 64
    assert doc["generated_at_utc"].endswith("Z") and doc["safesep_version"]
    assert {"section": "Fidelity", "short": "Fidelity", "samples": 20, "seed": 7} in doc["samples_and_seeds"]
    (w,) = doc["waivers"]
    assert w["owner"] == m.acceptance.eq22_lower_bound_waiver_owner and w["date"] == "2015-09-01"
    assert [r["role"] for r in doc["sign_off"]] == ["Prepared", "Checked", "Approved"]
    assert any("1000 samples" in t for t in doc["limitations"])


def test_waivers_list_only_waived_checks():
    m = default_mission()
    assert waivers([{"identifier": "x", "status": "PASS", "waiver": None}], m) == []


def test_inputs_name_their_origin(tmp_path):
    path = write_mission(tmp_path / "m.toml", drop=("montecarlo.samples",))
    mission = load_mission(path)
    from safesep.mission.files import mission_file_keys

    rows = {(r["section"], r["key"]): r for r in input_rows(mission, mission_file_keys(path),
                                                            {"montecarlo.seed": 11})}
    assert rows[("montecarlo", "samples")]["origin"] == "default"
    assert rows[("montecarlo", "seed")]["origin"] == "command line" and rows[("montecarlo", "seed")]["value"] == 11
    assert rows[("hard_body", "carrier_m")]["origin"] == "file"
    assert rows[("", "epoch")]["origin"] == "file"
    assert {s for s, _ in rows} >= {"hard_body", "dynamics", ""}
    assert not any("0.8 m x 0.6 m" in r["description"] for r in rows.values())


# --- outputs that cannot be misread ---------------------------------------------------------------

#: design --json against carrier.opm's MAN_DV [m/s].
a_picometre_per_second = 1e-12


def test_design_json_gives_the_commanded_burn_of_carrier_opm(capsys, tmp_path):
    from safesep.io.formats.opm import read_opm

    assert main(["design", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert main(["export", "-o", str(tmp_path / "plan")]) == 0
    capsys.readouterr()
    burn = read_opm(tmp_path / "plan" / "carrier.opm").maneuvers[0]  # burn 2; the operations plan's follow (issue 33)
    assert d["p_m_s"] == default_mission().montecarlo.p_m_s
    assert max(abs(a - b) for a, b in zip(d["dv2_commanded_carrier_burn_rtn_m_s"], burn.dv_rtn_m_s)) \
        <= a_picometre_per_second
    # The p-free vector says so in its name, and differs by |p| in T.
    assert d["dv2_carrier_burn_without_p_rtn_m_s"][1] - d["dv2_commanded_carrier_burn_rtn_m_s"][1] == \
        pytest.approx(-d["p_m_s"], abs=a_picometre_per_second)
    # The deployed satellite's OPM holds no maneuver its state already includes.
    dep = read_opm(tmp_path / "plan" / "deployed.opm")
    assert dep.maneuvers == ()
    assert "already included in the state vector" in (tmp_path / "plan" / "deployed.opm").read_text()


# --- ccsds-ndm (GPL-3.0) is an optional extra --------------------------------------------------------

def test_export_without_the_ccsds_extra_says_how_to_enable_it(capsys, tmp_path, monkeypatch):
    import safesep.io.formats.ccsds

    monkeypatch.setattr(safesep.io.formats.ccsds, "ndm_available", lambda: False)
    assert main(["export", "-o", str(tmp_path / "plan")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == ("safesep: error: safesep export needs ccsds-ndm, which is not installed: "
                                 "pip install 'safesep[ccsds]' (ccsds-ndm, GPL-3.0)\n")
    assert not (tmp_path / "plan").exists()


def test_run_without_the_ccsds_extra_writes_the_report_and_says_so(capsys, tmp_path, monkeypatch):
    import safesep.io.formats.ccsds
    import safesep.report.run

    monkeypatch.setattr(safesep.io.formats.ccsds, "ndm_available", lambda: False)
    seen = {}

    def fake_run(mission, out_dir, **kw):
        seen["ccsds"] = (out_dir / "ccsds").exists()
        (out_dir / "report.html").write_text("report")

    monkeypatch.setattr(safesep.report.run, "run_and_write", fake_run)
    assert main(["run", "-o", str(tmp_path / "rep")]) == 0
    _, err = capsys.readouterr()
    assert seen == {"ccsds": False}
    assert "the CCSDS release plan (ccsds/) is skipped: to write it, pip install 'safesep[ccsds]'" in err


# --- one nominal: export and validate start the same way ------------------------------------------

#: Release states of export and validate [m] and [m/s]: the same function, to round-off.
a_micrometre = 1e-6
#: The release time is written to the microsecond: a state at the rounded time differs by v dt.
a_few_millimetres = 5e-3
#: Burn 2 of the two [s].
a_millisecond = 1e-3


def test_export_and_validate_start_from_one_nominal():
    from safesep.io.export import release_plan
    from safesep.dynamics.meanelements import mean_elements_from_cartesian
    from safesep.truth.nonlinear import NonlinearModel

    m = default_mission()
    plan = release_plan(m)
    nm = NonlinearModel.from_mission(m, forces="j2+drag")
    assert np.max(np.abs(plan.r0_carrier_m - np.array(nm.r0_m))) <= a_few_millimetres
    assert np.max(np.abs(plan.v0_carrier_m_s - np.array(nm.v0_m_s))) <= a_few_millimetres
    assert abs(plan.t2_s - nm.t2_s) <= a_millisecond
    # At the release the carrier's mean semi-major axis is the mission's (not 33 m off, issue 22).
    kep = mean_elements_from_cartesian(plan.r0_carrier_m, plan.v0_carrier_m_s)
    assert kep[0] - 6378137.0 == pytest.approx(m.carrier.altitude_m, abs=a_micrometre * 1e3)


def _resolved_inputs(path):
    import argparse

    from safesep.io.invocation import command_mission
    from safesep.report.summary import _inputs

    mission, _ = command_mission(argparse.Namespace(command="design", mission=str(path)))
    rows = _inputs(mission, RunContext(argv=[], mission_path=str(path)), paper_case=False)
    return {(r["section"], r["key"]): r["origin"] for r in rows}


def test_inputs_computed_from_a_tle_nrlmsis_or_a_contact_name_that_source(tmp_path):
    # issue 26: the carrier's orbit from a TLE, the density from NRLMSIS and u1 from a ground
    # contact are not the file's values nor defaults: the report's Inputs say where they came from.
    from pathlib import Path

    examples = Path(__file__).resolve().parent.parent / "examples"
    tle = _resolved_inputs(examples / "tle_carrier.toml")
    assert tle[("carrier", "altitude_m")].startswith("carrier TLE") and tle[("carrier", "raan_deg")].startswith("carrier TLE")
    assert tle[("", "epoch")] == "file" and tle[("", "carrier_tle")] == "file"
    solar = _resolved_inputs(examples / "solar_scenarios.toml")
    assert solar[("drag", "density_kg_m3")] == "NRLMSIS 2.1, orbit average at the release"
    assert solar[("drag", "f107_sfu")] == "file"
    text = (examples / "biros_avanti.toml").read_text(encoding="utf-8")
    assert "u1_deg = 88.0" in text
    contact = tmp_path / "contact.toml"
    contact.write_text(text.replace("u1_deg = 88.0", 'u1_deg = "contact"', 1), encoding="utf-8")
    rows = _resolved_inputs(contact)
    assert rows[("deployer", "u1_deg")] == rows[("deployer", "release_revolution")] == \
        'ground contact (u1_deg = "contact" in the file)'
    assert rows[("deployer", "dv_m_s")] == "file"
