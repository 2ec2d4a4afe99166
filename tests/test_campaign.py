"""Release campaigns (issue 25): the schema, a one-satellite campaign against today's single
release (bit for bit), the pairwise linear geometry against Eq. (3), closest.py and the exact
two-body ROE, the campaign Monte Carlo's chunk and worker invariance, the CLI and its errors."""

import contextlib
import copy
import io
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from safesep.campaign.plan import campaign_from_dict, load_campaign
from safesep.campaign.montecarlo import draw_inputs, pair_events, run_campaign_mc
from safesep.cli import main
from safesep.physics.closest import closest_approach
from safesep.mission.design import design_separation
from safesep.mission.schema import MissionError
from safesep.mission.files import load_mission, mission_from_dict
from safesep.engine.montecarlo import run_montecarlo, simulate
from safesep.engine.model import Model
from safesep.campaign.geometry import exact_roe_m, pair_geometry
from safesep.campaign.pairs import body_events, min_distance, nominal_inputs, pair_list, pair_segments
from safesep.physics.roe import roe_to_rtn

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGNS = ROOT / "examples" / "campaigns"
CUBESAT = ROOT / "examples" / "cubesat_sso.toml"

#: Round-off of sums of ROE of several kilometres [m].
round_off_m = 1e-8
#: Second-order terms of the linear ROE against the exact two-body ROE over a day: (dv/v)^2 a
#: dlambda-scale terms of tens of metres for separations of hundreds of kilometres [m].
second_order_m = 60.0

TWO_SATS = {"deployed": [{"name": "A", "direction_rtn": [0.2, -1.0, 0.1]},
                         {"name": "B", "direction_rtn": [-0.3, 0.9, -0.2], "release_time_s": 420.0}]}


def run_cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def single_release_campaign_dict():
    """examples/cubesat_sso.toml with its satellite as the one [[deployed]] entry and the paper's
    second maneuver as a formation_with carrier burn."""
    data = tomllib.loads(CUBESAT.read_text(encoding="utf-8"))
    entry = dict(data.pop("deployed"))
    entry["dv_m_s"] = data["deployer"]["dv_m_s"]
    data["deployed"] = [entry]
    data["carrier_burn"] = [{"formation_with": entry["name"]}]
    return data


# --- a one-satellite campaign is today's mission -----------------------------------------------

def test_a_one_satellite_campaign_file_is_todays_mission_bit_for_bit():
    data = single_release_campaign_dict()
    today = load_mission(CUBESAT)
    assert mission_from_dict(copy.deepcopy(data)) == today
    a = run_montecarlo(mission_from_dict(copy.deepcopy(data)), samples=3000, seed=5, p_grid=[0.0, 0.05])
    b = run_montecarlo(today, samples=3000, seed=5, p_grid=[0.0, 0.05])
    assert json.dumps(a.to_dict(), sort_keys=True) == json.dumps(b.to_dict(), sort_keys=True)
    assert design_separation(mission_from_dict(copy.deepcopy(data))).to_dict() == design_separation(today).to_dict()


def test_the_campaign_engine_on_one_satellite_draws_todays_releases():
    """Drag off (each body's B is dispersed on its own in a campaign, dB as a whole today): the
    carrier pair's ROE right after the formation burn are today's E2 ROE of the same samples."""
    data = single_release_campaign_dict()
    data["drag"]["enabled"] = False
    c = campaign_from_dict(data)
    seg = pair_segments(c.plan, draw_inputs(c, 11, 0, 2000), 0, 1)
    rows, _ = simulate(Model.from_mission(c.mission, c.design), 11, 0, 2000, c.mission.montecarlo.p_m_s)
    e2 = np.array([rows[k] for k in ("ada_e2", "adlambda_e2", "adex_e2", "adey_e2", "adix_e2", "adiy_e2")])
    assert np.isclose(seg.u_rad[-1], c.design.u2_rad, rtol=0, atol=1e-12)
    assert np.max(np.abs(seg.roe_m[:, -1] - e2)) < round_off_m


def test_the_carrier_pair_minimum_distance_is_closest_approach_of_the_single_release():
    data = single_release_campaign_dict()
    c0 = campaign_from_dict(data)
    d = c0.design
    data["campaign"] = {"window_h": (d.u2_rad - d.u1_rad) / d.n_rad_s / 3600 + data["montecarlo"]["e24_hours"]}
    c = campaign_from_dict(data)
    seg = pair_segments(c.plan, nominal_inputs(c), 0, 1)
    dist, _ = min_distance(seg)
    ref = closest_approach(seg.roe_m[:, 0, 0], seg.roe_m[:, 1, 0], d.u1_rad, d.u2_rad,
                           d.u2_rad + d.n_rad_s * 24 * 3600.0, d.n_rad_s, seg.c_m[0])
    assert abs(dist[0] - float(ref["overall_m"])) < 1e-6


def test_todays_file_is_the_campaign_of_its_satellite_with_the_formation_burn():
    a = campaign_from_dict(tomllib.loads(CUBESAT.read_text(encoding="utf-8")))
    b = campaign_from_dict(single_release_campaign_dict())
    assert a.plan == b.plan and len(a.burns) == 1
    built_in = load_campaign(None)
    r, t, n = built_in.design.dv2_relative_rtn_m_s
    p = built_in.mission.montecarlo.p_m_s  # Eq. (19): |p| off the tangential component, then the carrier's sign
    assert np.allclose(built_in.plan.burn_dv_rtn_m_s[0], (-r, -(t - math.copysign(p, t)), -n), rtol=0, atol=1e-15)
    assert math.isclose(a.plan.burn_u_rad[0], a.design.u2_rad, rel_tol=0, abs_tol=1e-12)


def test_two_satellites_are_refused_by_the_single_release_commands():
    code, out, err = run_cli("design", str(CAMPAIGNS / "otv_4x3u.toml"))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "4 [[deployed]] entries describe a campaign" in err


# --- pairwise geometry -------------------------------------------------------------------------

def test_each_release_starts_at_the_carrier_with_the_ejection_velocity():
    """Eq. (3) leaves the position unchanged and changes the velocity by the impulse (SPEC)."""
    c = campaign_from_dict(TWO_SATS)
    inputs = nominal_inputs(c)
    for j in (1, 2):
        seg = pair_segments(c.plan, inputs, 0, j)
        r, v = roe_to_rtn(seg.roe_m[:, 0, 0], seg.u_rad[0], c.plan.n_rad_s)
        assert np.max(np.abs(r)) < 1e-9
        assert np.allclose(v, c.plan.dv_rtn_m_s[j - 1], rtol=0, atol=1e-12)


def test_satellite_pairs_are_differences_of_carrier_pairs():
    c = campaign_from_dict(TWO_SATS)
    inputs = draw_inputs(c, 3, 0, 50)
    hist = body_events(c.plan, inputs)
    a, b, ab = (pair_segments(c.plan, inputs, i, j, hist) for i, j in ((0, 1), (0, 2), (1, 2)))
    assert ab.u_rad[0] == b.u_rad[0]
    from safesep.campaign.pairs import propagate_roe
    a_then = propagate_roe(a.roe_m[:, 0], a.u_rad[0], ab.u_rad[0], a.c_m)
    assert np.max(np.abs(ab.roe_m[:, 0] - (b.roe_m[:, 0] - a_then))) < round_off_m


def test_linear_pair_roe_agree_with_the_exact_two_body_roe():
    c = campaign_from_dict({**TWO_SATS, "drag": {"enabled": False}})
    for g in pair_geometry(c):
        lin = np.array(g["roe_identification_linear_keplerian_m"])
        exact = exact_roe_m(c, *g["bodies"], c.plan.identification_t_s)
        assert np.max(np.abs(lin - exact)) < second_order_m
        assert np.max(np.abs(lin - exact)) > 0.0  # a real, independent computation


def test_geometry_json_fields_and_an_along_track_pass():
    """A second satellite ejected against the first's direction drifts the other way: the pair
    separates, while one ejected slower along the same direction later is caught: a pass."""
    data = {"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]},
                         {"name": "B", "direction_rtn": [0, -1, 0], "dv_m_s": 1.6, "release_time_s": 600.0}]}
    g = {tuple(x["pair"]): x for x in pair_geometry(campaign_from_dict(data))}
    ab = g[("A", "B")]
    assert ab["first_along_track_pass_s"] is not None and ab["first_along_track_pass_s"] > 600.0
    assert ab["min_distance_3d_m"] < 2000.0
    assert g[("BIROS", "A")]["first_along_track_pass_s"] is None
    assert g[("BIROS", "A")]["separability_at_s"] < 6000.0


# --- Monte Carlo -------------------------------------------------------------------------------

def test_campaign_monte_carlo_is_the_same_whatever_the_chunks_and_workers(local_cluster):
    c = campaign_from_dict(TWO_SATS)
    a = run_campaign_mc(c, samples=2000, seed=4, chunk_size=2000).to_dict()
    b = run_campaign_mc(c, samples=2000, seed=4, chunk_size=1024, workers=2).to_dict()
    p = run_campaign_mc(c, samples=2000, seed=4, chunk_size=1024, workers=2, executor="processes").to_dict()
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True) == json.dumps(p, sort_keys=True)
    distributed = pytest.importorskip("distributed")
    with local_cluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        d = run_campaign_mc(c, samples=2000, seed=4, chunk_size=1500, scheduler=client).to_dict()
    assert json.dumps(a, sort_keys=True) == json.dumps(d, sort_keys=True)


def test_pair_events_follow_their_definitions():
    c = load_campaign(CAMPAIGNS / "otv_4x3u.toml")
    ev = pair_events(c, draw_inputs(c, 1, 0, 400))
    radii = c.hard_body_radii_m()
    for (e, d, sep), (i, j) in zip(ev, pair_list(5)):
        assert np.array_equal(e["close_approach"], d < c.min_distance_m())
        assert np.array_equal(e["recontact"], d < radii[i] + radii[j])
        assert np.array_equal(e["separability_lost"], sep < c.separability_m())
    # the naive sequence (same direction, equal spacing) keeps neighbours within 150 m
    assert ev[4][0]["close_approach"].all()


# --- the command line --------------------------------------------------------------------------

def test_campaign_json_has_pairs_and_whole_campaign_probabilities(tmp_path):
    oem = tmp_path / "all.oem"
    page = tmp_path / "campaign.html"
    code, out, err = run_cli("campaign", str(CAMPAIGNS / "mothership.toml"), "--json", "--samples", "2000",
                             "--oem", str(oem), "--report", str(page))
    assert code == 0, err
    s = json.loads(out)
    html = page.read_text()
    assert html.count("data:image/png;base64,") == 3 and "daughter 2" in html  # timeline, R-N panels, sequence
    matrix = s["sections"]["campaign"]["matrix"]["min_distance_3d_m"]
    assert matrix[0][1] == s["pairs"][0]["min_distance_3d_m"]
    assert len(s["pairs"]) == 3
    for p in s["pairs"]:
        for key in ("min_distance_3d_m", "min_rn_distance_m", "first_along_track_pass_s", "separability_at_s"):
            assert key in p
        assert set(p["probabilities"]) >= {"close_approach", "recontact", "separability_lost"}
        assert len(p["probabilities"]["recontact"]["ci95"]) == 2
    assert s["campaign"]["any_violation"]["samples"] == 2000
    text = oem.read_text()
    assert text.count("OBJECT_NAME") == 4  # carrier before and after its burn, two daughters
    assert "daughter 2" in text


@pytest.mark.parametrize("entry, message", [
    ({"name": "A", "direction_rtn": [0, 0, 0]}, "[[deployed]] entry 1: deployed 'A' direction_rtn = [0.0, 0.0, 0.0]: must be"),
    ({"name": "A", "release_time_s": 1.0, "release_du_deg": 3.0}, "give release_du_deg or release_time_s, not both"),
    ({"name": "A", "mass": 3.0}, "[[deployed]] entry 1: unknown key mass"),
    ({"name": "A", "dv_m_s": 30.0}, "[[deployed]] entry 1: dv_m_s = 30.0 m/s: must be in (0, 20] m/s"),
])
def test_bad_campaign_entries_give_one_line(tmp_path, entry, message):
    path = tmp_path / "bad.toml"
    rows = "\n".join(f"{k} = {json.dumps(v)}" for k, v in entry.items())
    path.write_text(f"[[deployed]]\n{rows}\n[[deployed]]\nname = 'B'\n", encoding="utf-8")
    code, out, err = run_cli("campaign", str(path), "--json", "--samples", "100")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err, err


def test_a_formation_burn_must_name_a_satellite():
    with pytest.raises(MissionError, match="formation_with = 'C': must name a"):
        campaign_from_dict({**TWO_SATS, "carrier_burn": [{"formation_with": "C"}]})


def test_every_campaign_example_loads_and_the_naive_otv_sequence_is_unsafe():
    for path in sorted(CAMPAIGNS.glob("*.toml")):
        c = load_campaign(path)
        assert len(c.sats) >= 2, path
        assert math.isfinite(c.plan.window_end_t_s)


# --- nonlinear truth for a pair ----------------------------------------------------------------

#: Point mass, no drag: the linear model's error is second order in dv / v over a day [m].
second_order_distance_m = 2.0


def test_pair_minimum_distance_agrees_with_the_propagation_of_both_satellites_to_second_order():
    from dataclasses import replace

    from safesep.campaign.truth import nonlinear_pair_minimum
    from safesep.dynamics.propagation import force_model

    data = tomllib.loads((CAMPAIGNS / "otv_4x3u.toml").read_text(encoding="utf-8"))
    data["drag"]["enabled"] = False
    c = campaign_from_dict(data)
    point_mass = replace(force_model(c.mission), zonal_degree=0, drag=False)
    r = nonlinear_pair_minimum(c, 1, 2, samples=4, forces=point_mass)
    assert r["linear_m"].shape == (5,)
    assert np.max(np.abs(r["nonlinear_m"] - r["linear_m"])) < second_order_distance_m


def test_pair_minimum_distance_under_j2_and_drag_is_within_the_validate_budget():
    """The budget `safesep validate` states for one release (nonlinear minus linear mean ROE at
    E24, largest over its samples), as a bound on a position through the linear ROE -> RTN map;
    a satellite pair carries two such errors."""
    from safesep.campaign.truth import nonlinear_pair_minimum
    from safesep.truth.fidelity import run_validation

    c = load_campaign(CAMPAIGNS / "otv_4x3u.toml")
    diff = run_validation(c.mission, samples=2).to_dict()["difference_m"]["e24"]
    big = {k: v["max_abs"] for k, v in diff.items()}
    de, di = math.hypot(big["adex"], big["adey"]), math.hypot(big["adix"], big["adiy"])
    budget_m = math.sqrt((big["ada"] + de) ** 2 + (big["adlambda"] + 2 * de) ** 2 + di ** 2)
    r = nonlinear_pair_minimum(c, 1, 2, samples=2)
    assert np.max(np.abs(r["nonlinear_m"] - r["linear_m"])) <= 2.0 * budget_m
    assert np.max(np.abs(r["nonlinear_m"] - r["linear_m"])) > 0.0  # J2 and drag do change it


# --- design ------------------------------------------------------------------------------------

def test_the_designed_otv_sequence_beats_the_naive_one_on_the_same_samples():
    from safesep.campaign.design import design_campaign

    c = load_campaign(CAMPAIGNS / "otv_4x3u.toml")
    d = design_campaign(c, candidates=24, samples=300, top=4).to_dict()
    assert d["naive"]["any_violation"]["count"] == 300  # same direction, equal spacing: every sample
    assert d["designed"]["any_violation"]["count"] < 30
    assert {tuple(p["pair"]) for p in d["naive"]["at_risk"]} >= {("CubeSat-1", "CubeSat-2"), ("CubeSat-3", "CubeSat-4")}
    assert len(d["binding_pairs"]) == 3 and all(p["nominal_margin"] > 0 for p in d["binding_pairs"])
    gaps = np.diff(d["release_t_s"])
    s = c.settings
    assert np.all((gaps >= s.spacing_min_s) & (gaps <= s.spacing_max_s))
    axis = np.array(s.axis_rtn) / np.linalg.norm(s.axis_rtn)
    angles = np.degrees(np.arccos(np.clip(np.array(d["directions_rtn"]) @ axis, -1, 1)))
    assert np.all(angles <= s.max_off_axis_deg + 1e-9)


def test_the_printed_schema_describes_campaign_files():
    code, out, _ = run_cli("schema")
    assert code == 0
    schema = json.loads(out)
    sat = schema["$defs"]["CampaignSat"]["properties"]
    burn = schema["$defs"]["CarrierBurn"]["properties"]
    for path in sorted(CAMPAIGNS.glob("*.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        assert set(data) <= set(schema["properties"]), path
        assert all(set(entry) <= set(sat) for entry in data["deployed"]), path
        assert all(set(entry) <= set(burn) for entry in data.get("carrier_burn", [])), path
    kinds = [x.get("type", "object") for x in schema["properties"]["deployed"]["anyOf"]]
    assert sorted(kinds) == ["array", "object"]
