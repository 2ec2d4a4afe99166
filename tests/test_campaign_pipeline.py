"""Release campaigns on the shared pipeline (issue 29 item 5) and the campaign's defects of the
third hostile probe (issue 36): the mission of every command (no silent defaults, the carrier's
notes, u1 = "contact", release_revolution), the run's checks (samples, seed, chunk size,
workers), outputs that are never lost (--oem, --report, --json), the events of the one table,
a one-satellite campaign that is the single-satellite study, and the trajectory's R-N minimum."""

import contextlib
import copy
import errno
import io
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from missionfile import BUILT_IN, to_toml
from safesep.cli import main

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGNS = ROOT / "examples" / "campaigns"
OTV = CAMPAIGNS / "otv_4x3u.toml"

#: Samples of a campaign run in these tests (its checks come before any computation).
FEW = "200"


def run_cli(*argv, stdout=None):
    out, err = io.StringIO() if stdout is None else stdout, io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue() if stdout is None else "", err.getvalue()


def otv_data():
    return tomllib.loads(OTV.read_text(encoding="utf-8"))


def write(tmp_path, data, name="c.toml"):
    path = tmp_path / name
    path.write_text(to_toml(data), encoding="utf-8")
    return path


def one_line_error(code, out, err):
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and err.startswith("safesep: error: "), err
    return err[len("safesep: error: "):-1]


# --- no silent defaults (issue 36, 1) ------------------------------------------------------------

@pytest.mark.parametrize("change, message", [
    (lambda d: d["deployer"].pop("dv_m_s"),
     "missing [deployer] dv_m_s: impulse magnitude δv [m/s]; give it, or dv_m_s in every [[deployed]] entry (no "
     "value of the built-in mission is filled in)"),
    (lambda d: d["carrier"].pop("mass_kg"),
     "missing [carrier] mass_kg: mass [kg]; a campaign file gives every physical parameter it uses (only numerical "
     "settings default)"),
    (lambda d: d["deployed"][1].pop("mass_kg"),
     "missing [[deployed]] entry 2 (CubeSat-2) mass_kg: mass [kg]; every satellite of a campaign gives its own body"),
    (lambda d: d["deployed"][2].pop("area_m2"),
     "missing [[deployed]] entry 3 (CubeSat-3) area_m2: drag cross-section [m^2]; every satellite of a campaign "
     "gives its own body"),
    (lambda d: d["deployed"][0].pop("drag_coefficient"),
     "missing [[deployed]] entry 1 (CubeSat-1) drag_coefficient: drag coefficient c_D; every satellite of a "
     "campaign gives its own body"),
    (lambda d: d["hard_body"].pop("deployed_m"),
     "missing [hard_body] deployed_m: deployed hard-body radius, or its box edges [m]; give it, or hard_body_m in "
     "every [[deployed]] entry (no value of the built-in mission is filled in)"),
])
def test_a_campaign_file_gives_every_physical_field_it_uses(tmp_path, change, message):
    data = otv_data()
    change(data)
    path = write(tmp_path, data)
    assert one_line_error(*run_cli("campaign", path, "--samples", FEW)) == f"{path}: {message}"


def test_entries_may_give_their_own_speed_and_hard_body_instead(tmp_path):
    data = otv_data()
    data["deployer"].pop("dv_m_s")
    data["hard_body"].pop("deployed_m")
    for e in data["deployed"]:
        e.update(dv_m_s=1.0, hard_body_m=[0.1, 0.1, 0.34])
    a = json.loads(run_cli("campaign", write(tmp_path, data), "--samples", FEW, "--json")[1])
    b = json.loads(run_cli("campaign", OTV, "--samples", FEW, "--json")[1])
    assert a["pairs"] == b["pairs"] and a["campaign"] == b["campaign"]


# --- hard bodies and directions (issue 36, 3 and 4) ----------------------------------------------

@pytest.mark.parametrize("value, shown", [(math.nan, "nan m"), (-1.0, "-1 m"), ([0.1, 0.1], "[0.1, 0.1] m"),
                                          (1e6, "1e+06 m")])
def test_a_hard_body_out_of_range_is_refused(tmp_path, value, shown):
    data = otv_data()
    data["deployed"][0]["hard_body_m"] = value
    path = write(tmp_path, data)
    assert one_line_error(*run_cli("campaign", path, "--samples", FEW)) == (
        f"{path}: [[deployed]] entry 1: deployed 'CubeSat-1' hard_body_m = {shown}: must be a radius in (0, 1000] m "
        "or three box edges in (0, 1000] m")


def test_a_direction_whose_norm_overflows_is_refused(tmp_path):
    data = otv_data()
    data["deployed"][0]["direction_rtn"] = [1e300, 1e300, 0.0]
    path = write(tmp_path, data)
    assert one_line_error(*run_cli("campaign", path, "--samples", FEW)) == (
        f"{path}: [[deployed]] entry 1: deployed 'CubeSat-1' direction_rtn = [1e+300, 1e+300, 0.0]: must be three "
        "finite numbers (R, T, N) of norm in [1e-09, 1e+09] (a direction, normalised)")


# --- the run's checks are every Monte Carlo's (issue 36: seeds, samples, chunks, workers) -----------

@pytest.mark.parametrize("option, value", [
    ("--samples", "0"), ("--samples", "-3"), ("--samples", "100000000000"), ("--chunk-size", "0"),
    ("--chunk-size", "-5"), ("--seed", "18446744073709551616"), ("--seed", "-1"), ("--workers", "0"),
    ("--workers", "-2"), ("--workers", "1000")])
def test_campaign_options_are_checked_as_montecarlo_checks_them(option, value):
    campaign = one_line_error(*run_cli("campaign", OTV, option, value))
    montecarlo = one_line_error(*run_cli("montecarlo", option, value))
    assert campaign == montecarlo and campaign.startswith(f"{option} = {value}: must be in [")


def test_the_seed_is_the_seed_that_is_used():
    s = json.loads(run_cli("campaign", OTV, "--samples", FEW, "--seed", str(2**63 - 1), "--json")[1])
    assert s["monte_carlo"]["seed"] == 2**63 - 1
    zero = json.loads(run_cli("campaign", OTV, "--samples", FEW, "--seed", "0", "--json")[1])
    assert s["campaign"] != zero["campaign"] or s["pairs"] != zero["pairs"]


# --- outputs are never lost (issue 36, "Data lost", full disk) -------------------------------------

def test_oem_and_report_must_be_two_files(tmp_path):
    same = tmp_path / "same.oem"
    err = one_line_error(*run_cli("campaign", OTV, "--samples", FEW, "--oem", same, "--report", same))
    assert err == f"--report = '{same}': must be a file other than --oem's (both would write it)"
    assert not same.exists()


def test_an_existing_output_is_replaced_only_with_force(tmp_path):
    page = tmp_path / "page.html"
    page.write_text("the user's", encoding="utf-8")
    err = one_line_error(*run_cli("campaign", OTV, "--samples", FEW, "--report", page))
    assert err == f"--report = '{page}': must be a file that does not exist yet (use --force to replace it)"
    assert page.read_text(encoding="utf-8") == "the user's"
    code, _, err = run_cli("campaign", OTV, "--samples", FEW, "--report", page, "--force")
    assert code == 0, err
    assert "CubeSat-4" in page.read_text(encoding="utf-8")


def test_a_file_written_by_another_run_meanwhile_is_not_overwritten(tmp_path, monkeypatch):
    """Two campaigns writing the same --report: the later one finds the file there at the end
    (here: made while its Monte Carlo runs) and refuses, as ``run -o`` does; nothing is replaced."""
    import safesep.campaign.summary as summary

    page = tmp_path / "page.html"
    real = summary.run_campaign_mc

    def meanwhile(*a, **k):
        page.write_text("the other run's", encoding="utf-8")
        return real(*a, **k)

    monkeypatch.setattr(summary, "run_campaign_mc", meanwhile)
    err = one_line_error(*run_cli("campaign", OTV, "--samples", FEW, "--report", page))
    assert err == (f"--report = '{page}': must be a file that does not exist when it is written, and one was made "
                   "during the run (by another run?); it was left as it is and nothing was written (use --force to "
                   "replace it)")
    assert page.read_text(encoding="utf-8") == "the other run's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html"]  # no partial file left


@pytest.mark.parametrize("option", ["--report", "--oem"])
def test_a_full_disk_is_one_line_and_leaves_no_file(tmp_path, monkeypatch, option):
    import safesep.io.outdir as outdir

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outdir.os, "fsync", full)
    target = tmp_path / "out.file"
    err = one_line_error(*run_cli("campaign", OTV, "--samples", FEW, option, target))
    assert err == (f"{option} = '{target}': no space left on the device while writing it (No space left on device); "
                   "nothing was kept")
    assert list(tmp_path.iterdir()) == []


def test_json_on_a_full_disk_is_one_line(capsys):
    with open("/dev/full", "w") as full:  # every write fails with ENOSPC
        with contextlib.redirect_stdout(full):
            code = main(["campaign", str(OTV), "--samples", FEW, "--json"])
        with contextlib.suppress(OSError):  # the buffer it could not write
            full.close()
    assert (code, capsys.readouterr().err) == (2, "safesep: error: stdout: no space left on device: the output was "
                                                  "not written in full\n")


def test_oem_without_the_ccsds_extra_and_a_bad_carrier_are_refused_before_the_monte_carlo(tmp_path, monkeypatch):
    import safesep.campaign.summary as summary
    import safesep.io.formats.ccsds

    monkeypatch.setattr(safesep.io.formats.ccsds, "ndm_available", lambda: False)
    monkeypatch.setattr(summary, "run_campaign_mc", lambda *a, **k: pytest.fail("the Monte Carlo ran"))
    err = one_line_error(*run_cli("campaign", OTV, "--oem", tmp_path / "x.oem"))
    assert err == "campaign --oem needs ccsds-ndm, which is not installed: pip install 'safesep[ccsds]' (ccsds-ndm, GPL-3.0)"
    # the carrier's OPM is read without the extra (safesep.io.formats.opm), and before the Monte Carlo too
    err = one_line_error(*run_cli("campaign", OTV, "--carrier-opm", tmp_path / "carrier.opm"))
    assert err == f"{tmp_path / 'carrier.opm'}: no such OPM file"
    assert list(tmp_path.iterdir()) == []


# --- the mission of every command: carrier notes, u1 = "contact", release_revolution ---------------

def test_campaign_prints_the_carrier_notes_the_other_commands_print():
    omm = ROOT / "examples" / "carriers" / "tle_carrier.omm"
    _, _, design_err = run_cli("design", BUILT_IN, "--carrier-omm", omm)
    code, _, err = run_cli("campaign", OTV, "--samples", FEW, "--carrier-omm", omm)
    assert code == 0, err
    notes = [line for line in design_err.splitlines() if line.startswith("safesep: note: carrier")]
    assert len(notes) >= 3 and all(n in err.splitlines() for n in notes[:3])


def _mothership(**deployer):
    data = tomllib.loads((CAMPAIGNS / "mothership.toml").read_text(encoding="utf-8"))
    data["deployer"].update(deployer)
    return data


def test_release_revolution_is_honoured(tmp_path):
    from safesep.physics.timescales import utc_iso_to_tai_s

    def first_release(path, oem):
        code, out, err = run_cli("campaign", path, "--samples", FEW, "--json", "--oem", oem)
        assert code == 0, err
        s = json.loads(out)
        start = [line.split("=", 1)[1].strip() for line in oem.read_text().splitlines()
                 if line.startswith("START_TIME")][0]
        assert math.isclose(utc_iso_to_tai_s(start), utc_iso_to_tai_s(s["schedule"]["first_release_epoch_utc"]),
                            abs_tol=1e-6)
        return s

    a = first_release(write(tmp_path, _mothership(), "a.toml"), tmp_path / "a.oem")
    b = first_release(write(tmp_path, _mothership(release_revolution=2), "b.toml"), tmp_path / "b.oem")
    dt = utc_iso_to_tai_s(b["schedule"]["first_release_epoch_utc"]) - utc_iso_to_tai_s(
        a["schedule"]["first_release_epoch_utc"])
    period_s = 2 * math.pi / math.sqrt(3.986004418e14 / (6378137.0 + 515e3) ** 3)
    assert b["schedule"]["release_revolution"] == 2 and abs(dt - 2 * period_s) < 30.0  # two revolutions (J2 rate)
    assert a["pairs"] == b["pairs"]  # the linear model is the same a revolution later


def test_contact_with_a_given_revolution_is_refused_not_replaced(tmp_path):
    data = _mothership(u1_deg="contact", release_revolution=3)
    data["ground_station"] = [{"name": "Svalbard", "latitude_deg": 78.2297, "longitude_deg": 15.4077,
                               "altitude_m": 500.0, "min_elevation_deg": 3.0}]
    path = write(tmp_path, data)
    assert one_line_error(*run_cli("campaign", path, "--samples", FEW)) == (
        f"{path}: deployer.release_revolution = 3: must be 0 (or left out) with deployer.u1_deg = \"contact\" (the "
        "contact search gives the release's revolution)")


def test_a_campaign_released_in_a_ground_contact(tmp_path):
    """u1 = "contact" goes through every command's steps: the same u1 and revolution as `design`."""
    data = _mothership(u1_deg="contact")
    station = tomllib.loads(BUILT_IN.read_text(encoding="utf-8"))["ground_station"]
    data["ground_station"], data["contact"] = station, {"release_margin_s": 27.0}
    code, out, err = run_cli("campaign", write(tmp_path, data), "--samples", FEW, "--json")
    assert code == 0, err
    s = json.loads(out)
    assert "safesep: note: release in the contact with Svalbard" in err
    assert math.isclose(s["schedule"]["first_release_u_deg"], 88.0, abs_tol=0.05)  # the built-in's contact (README)


# --- the events are entries of the one table -------------------------------------------------------

def test_campaign_events_are_the_table_entries():
    from safesep.campaign.montecarlo import EVENTS
    from safesep.mission.events import EVENT, PAIR_TABLE

    assert tuple(EVENTS) == tuple(e.key for e in PAIR_TABLE)
    # the 3-D distance events share one release's margins
    assert EVENT["pair_close_approach"].margin is EVENT["d3_below_min"].margin
    assert EVENT["pair_recontact"].margin is EVENT["recontact"].margin


def test_an_event_added_to_a_test_table_is_counted():
    from safesep.campaign.montecarlo import pair_rows, draw_inputs, run_campaign_mc
    from safesep.campaign.plan import load_campaign
    from safesep.mission.events import PAIR_TABLE, Event

    c = load_campaign(OTV)
    near = Event("pair_within_1km", "Within 1 km (test event)", "within 1 km", "minimum 3-D distance below 1 km",
                 "a test event", "the pair's window", "pair", ("d3_min_m",), lambda rows, th: 1000.0 - rows["d3_min_m"],
                 engine_key="within_1km", not_judged="a test event")
    r = run_campaign_mc(c, samples=300, seed=3, table=PAIR_TABLE + (near,))
    rows = pair_rows(c, draw_inputs(c, 3, 0, 300))
    counts = [int(np.count_nonzero(x["d3_min_m"] < 1000.0)) for x in rows]
    assert [p["probabilities"]["within_1km"].count for p in r.pairs] == counts and sum(counts) > 0
    assert r.to_dict()["event_definitions"]["within_1km"] == "minimum 3-D distance below 1 km"


# --- a one-satellite campaign is the single-satellite study ----------------------------------------

def built_in_as_one_entry(tmp_path):
    data = tomllib.loads(BUILT_IN.read_text(encoding="utf-8"))
    data["deployed"] = [data["deployed"]]
    return write(tmp_path, data, "one.toml")


def test_the_built_in_mission_as_one_entry_is_the_built_in_mission(tmp_path):
    path = built_in_as_one_entry(tmp_path)
    for argv in (("design", "--json"), ("montecarlo", "--samples", "3000", "--json")):
        code, out, err = run_cli(argv[0], path, *argv[1:])
        assert code == 0, err
        assert out == run_cli(*argv)[1]
    code, out, err = run_cli("campaign", path, "--samples", "3000", "--json")
    assert code == 0, err
    assert out == run_cli("campaign", "--samples", "3000", "--json")[1]


def test_a_one_satellite_campaign_gives_the_single_satellite_answers(tmp_path):
    one = json.loads(run_cli("campaign", built_in_as_one_entry(tmp_path), "--samples", "3000", "--seed", "9",
                             "--json")[1])
    montecarlo = json.loads(run_cli("montecarlo", "--samples", "3000", "--seed", "9", "--json")[1])
    assert one["single_release"] == montecarlo and "campaign" not in one
    assert [p["pair"] for p in one["pairs"]] == [["BIROS", "picosatellite"]]
    code, out, err = run_cli("campaign", "--samples", "3000", "--seed", "9")
    assert code == 0 and "the single-satellite study" in out and "approach_e2" in out, err


def test_the_random_streams_of_a_campaign():
    """Several satellites draw the counter streams only; one is the single-satellite study, whose
    --rng is montecarlo's."""
    assert one_line_error(*run_cli("campaign", OTV, "--samples", FEW, "--rng", "numpy-blocks")) == (
        "--rng = 'numpy-blocks': must be counter (a campaign of several satellites draws the counter streams only)")
    one = json.loads(run_cli("campaign", "--samples", "2000", "--rng", "numpy-blocks", "--json")[1])
    assert one["single_release"] == json.loads(run_cli("montecarlo", "--samples", "2000", "--rng", "numpy-blocks",
                                                       "--json")[1])


def test_a_one_satellite_campaign_report_and_refused_pair_options(tmp_path):
    page = tmp_path / "one.html"
    code, _, err = run_cli("campaign", "--samples", FEW, "--report", page)
    assert code == 0, err
    html = page.read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") == 1 and "single-satellite study" in html  # no satellite pair
    assert one_line_error(*run_cli("campaign", "--samples", FEW, "--design")) == (
        "--design = True: must be left out for a campaign of one satellite on the paper's design (the "
        "single-satellite design is `safesep design`, its search `safesep optimize`)")


# --- the R-N distance of a pair is the trajectory's ------------------------------------------------

#: The trajectory minimum against a scan of the closed form at 20 000 points a revolution, refined
#: by a second scan around its smallest point at 1e-8 rad: the scan's own error there (|r_R| at a
#: root of r_R changes by a few hundred metres per radian) is below 0.1 mm [m].
scan_tolerance_m = 1e-4


def test_min_rn_distance_is_the_trajectorys_and_eq26_is_named_for_what_it_is():
    from safesep.campaign.geometry import pair_geometry
    from safesep.campaign.pairs import nominal_inputs, pair_segments
    from safesep.campaign.plan import load_campaign
    from safesep.physics.drag import relative_rtn
    from safesep.physics.safety import min_rn_distance

    c = load_campaign(CAMPAIGNS / "snet.toml")
    geometry = pair_geometry(c)
    for g in geometry:
        seg = pair_segments(c.plan, nominal_inputs(c), *g["bodies"])
        scan = np.inf
        for m in range(seg.u_rad.size):
            # after a common release the distance grows from 0 for half a revolution: not a closest approach
            lo = seg.u_rad[m] + (np.pi if (m == 0 and seg.guard) else 0.0)
            u = np.linspace(lo, seg.u_end_rad[m], int((seg.u_end_rad[m] - lo) / (2 * np.pi) * 20000) + 2)
            for _ in range(2):  # the scan, then around its smallest point
                r = relative_rtn(seg.roe_m[:, m, 0], seg.u_rad[m], u, c.plan.n_rad_s, seg.c_m[0])[0]
                d = np.hypot(r[0], r[2])
                k = int(np.argmin(d))
                u = np.linspace(u[max(k - 1, 0)], u[min(k + 1, u.size - 1)], 40001)
            scan = min(scan, float(np.min(d)))
        assert abs(g["min_rn_distance_m"] - scan) < scan_tolerance_m
        assert g["min_rn_distance_eq26_final_m"] == pytest.approx(float(min_rn_distance(np.array(
            g["relative_roe_final_m"]))), rel=0, abs=1e-9)
    # the stage and S-NET A: Eq. (26) says 460 m, the trajectory returns to the stage every orbit
    stage_a = geometry[0]
    assert stage_a["min_rn_distance_eq26_final_m"] > 450.0 and stage_a["min_rn_distance_m"] < 1.0
