"""The operations plan (issue 33): the timeline in the contacts, formation keeping on the truth
model inside Table 2's band, its Δv per day against the differential drag's closed form, the
CCSDS plan with every maneuver checked by Orekit, the command line and the report's section.

One plan of the built-in mission is shared (module fixture): formation keeping for DAYS, long
enough for a formation-keeping maneuver after the third maneuver, short for the tests."""

import contextlib
import io
import json
import math

import numpy as np
import pytest

from safesep.cli import main
from safesep.constants import MU_EARTH_M3_S2, R_EARTH_M
from safesep.dynamics.freeflight import propagate_burns, propagate_states
from safesep.dynamics.propagation import ForceModel, rtn_to_inertial
from safesep.errors import InputError
from safesep.mission.files import default_mission
from safesep.mission.operations import Operations, check_plan_inputs
from safesep.operations.guidance import AIM_KINDS, aim_ada_m, drag_compensation_dv_m_s_per_day
from safesep.operations.plan import operations_plan
from safesep.operations.timeline import DEADLINE_PENDING, failure_recovery_deadline, in_contact
from safesep.physics.drag import drag_terms_m
from safesep.physics.kepler import keplerian_to_cartesian
from safesep.studies.failures.failuremodes import ROE_EVERY

from missionfile import write_mission

DAYS = 1.5
one_metre = 1.0
one_millimetre = 1e-3
one_microsecond = 1e-6
one_percent = 0.01
#: SPEC (Conventions, Monte Carlo): v = sqrt(mu / a) at 515 km, rho = 1 g/km^3, and dB of the paper's bodies
#: (c_D = 2.3; picosatellite 0.01 m^2, 1 kg; BIROS 0.48 m^2, 140 kg), 0.0151 m^2/kg to the SPEC's digits.
SPEC_V_M_S, SPEC_RHO_KG_M3 = 7604.32, 1e-12
SPEC_DB_M2_KG = 2.3 * 0.01 / 1.0 - 2.3 * 0.48 / 140.0


def _cli_json(*argv):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(list(argv))
    return code, json.loads(out.getvalue())


@pytest.fixture(scope="module")
def plan():
    return operations_plan(default_mission(), DAYS)


@pytest.fixture(scope="module")
def plan_json():
    code, d = _cli_json("plan", "--days", str(DAYS), "--json")
    assert code == 0
    return d


# --- the guidance law ------------------------------------------------------------------------------------

def test_a_bounce_puts_the_parabola_vertex_on_the_far_edge():
    """Eqs. (2), (24)-(25): after the aim, a dlambda(w) = l0 - 1.5 a w + (3/4) c w^2 is smallest at
    w* = a / c, on the band's lower edge (leading), or on its upper edge mirrored (c < 0)."""
    lo, hi, c = 5900.0, 8100.0, 0.718
    lam = np.array([8100.0, 7000.0, 5900.0])
    a, kind = aim_ada_m(lam, lo, hi, c, 100.0)
    assert [AIM_KINDS[k] for k in kind] == ["bounce"] * 3
    w = a / c
    vertex = lam - 1.5 * a * w + drag_terms_m(c, w)[1]
    assert np.allclose(vertex, lo, atol=one_millimetre)
    a_m, _ = aim_ada_m(-lam, -hi, -lo, -c, 100.0)  # the mirror image: the deployed satellite decays slower
    assert np.allclose(a_m, -a, atol=1e-12)


def test_a_return_reaches_the_near_edge_in_the_time_allowed():
    lo, hi, c, w = 5900.0, 8100.0, 0.718, 95.0
    a, kind = aim_ada_m(29455.0, lo, hi, c, w)
    assert AIM_KINDS[int(kind)] == "return"
    assert 29455.0 - 1.5 * a * w + drag_terms_m(c, w)[1] == pytest.approx(hi, abs=one_millimetre)
    assert AIM_KINDS[int(aim_ada_m(29455.0, lo, hi, c, 2.0 * w)[1])] == "drag turn"  # drag turns it in time


def test_the_drag_compensation_is_the_differential_drag_acceleration():
    """0.5 c n^2 per second = 0.5 rho dB v^2 (c = rho dB v^2 / n^2, Eq. 25): with the SPEC's numbers
    rho a^2 dB = 0.718 m/rad (the issue) and 0.0378 m/s a day."""
    a = MU_EARTH_M3_S2 / SPEC_V_M_S ** 2
    n = SPEC_V_M_S / a
    c = SPEC_RHO_KG_M3 * a * a * SPEC_DB_M2_KG
    assert round(SPEC_DB_M2_KG, 4) == 0.0151 and round(c, 3) == 0.718
    assert float(drag_compensation_dv_m_s_per_day(c, n)) == pytest.approx(
        0.5 * SPEC_RHO_KG_M3 * SPEC_DB_M2_KG * SPEC_V_M_S ** 2 * 86400.0, rel=1e-12)


# --- the propagation through burns ----------------------------------------------------------------------

def test_propagate_burns_is_the_chain_of_arcs():
    """Two burns (one at the start, one at the same time as an output) equal the arcs propagated one
    after the other by hand; an output at a burn's time is the state just after it."""
    r, v = keplerian_to_cartesian(np.array([R_EARTH_M + 515e3, 0.0, 1.7, 0.0, 0.0, 0.0]))
    r, v = r[:, None], v[:, None]
    f = ForceModel(zonal_degree=2)
    dv_a, dv_b = np.array([0.0, 0.02, 0.0]), np.array([0.01, -0.02, 0.003])
    t = np.array([10.0, 400.0, 1000.0, 1500.0])
    got = propagate_burns(r, v, r + 50.0, v, 10.0, [(10.0, dv_a), (1000.0, dv_b)], t, f)
    v1 = v + rtn_to_inertial(dv_a[:, None], r, v)
    a1 = propagate_states(r, v1, r + 50.0, v, np.array([0.0, 390.0, 990.0]), f)
    rc, vc, rd, vd = (x[:, :, -1] for x in a1[:4])
    a2 = propagate_states(rc, vc + rtn_to_inertial(dv_b[:, None], rc, vc), rd, vd, np.array([0.0, 500.0]), f)
    want_rc = np.concatenate([a1[0][:, :, :2], a2[0]], axis=2)
    assert np.max(np.abs(got[0] - want_rc)) < one_millimetre
    assert np.linalg.norm(got[1][:, 0, 2] - a2[1][:, 0, 0]) < 1e-9  # after the burn at 1000 s


# --- the plan --------------------------------------------------------------------------------------------

def test_plan_json_has_the_issues_keys(plan_json):
    d = plan_json
    assert d["days"] == DAYS and d["timeline"]
    for e in d["timeline"]:
        assert {"event", "start", "end", "contact", "commanded"} <= set(e)
        assert e["commanded"] in ("ground", "time-tagged")
        assert e["contact"] is None or {"station", "start", "end"} <= set(e["contact"])
    for fk in [d["formation_keeping"]] + d["solar_scenarios"]:
        assert {"maneuvers", "dv_per_day_m_s", "adlambda_min_m", "adlambda_max_m"} <= set(fk)
        for m in fk["maneuvers"]:
            assert m["start"] and m["burns"] and m["dv_m_s"] > 0.0
    assert [s["name"] for s in d["solar_scenarios"]] == ["low", "mean", "high"]  # the built-in's envelope (ECSS)
    assert d["solar_scenarios_source"] == "the mission's [solar_scenarios]"


def test_the_formation_stays_in_table2s_band_on_the_truth_model(plan):
    """Table 2 (SPEC): a dlambda 5000-10000 m; the camera's 10 km; passive safety 150 m (Table 1)."""
    fk = plan.to_dict()["formation_keeping"]
    phase = plan.run.phase()
    assert plan.run.t_end_s - plan.run.t_in_s == pytest.approx(DAYS * 86400.0, abs=one_microsecond)
    lam = plan.run.roe_m[1, phase]
    assert 5000.0 <= lam.min() and lam.max() <= 10000.0
    assert (fk["adlambda_min_m"], fk["adlambda_max_m"]) == (lam.min(), lam.max())
    assert plan.run.distance_m[phase].max() <= 10000.0
    assert fk["min_rn_distance_m"] >= 150.0
    assert fk["holds"] and len(plan.run.maneuvers) >= 2  # the third maneuver and formation keeping


def test_the_dv_per_day_is_the_differential_drag(plan):
    """The truth model's a da decays at rho a^2 dB (Eq. 25) within 0.2 %; each burn pair changes a da by
    2 dv_T / n (Eq. 3): from before it to its aim, and what drag takes between its burns (c pi, Eq. 25);
    over a full bounce cycle (31 h: three days of formation keeping hold one) the Δv per day is the closed form."""
    fk = plan.to_dict()["formation_keeping"]
    assert fk["drag_decay_measured_m_per_rad"] == pytest.approx(fk["drag_scale_m_per_rad"], rel=0.002)
    assert fk["dv_per_day_drag_measured_m_s"] == pytest.approx(fk["dv_per_day_closed_form_m_s"], rel=0.002)
    n, c = plan.nm.linear.n_rad_s, plan.run.c_m
    for m in plan.run.maneuvers:
        assert m.dv_m_s == pytest.approx(abs(m.ada_target_m - m.roe_before_m[0] + c * math.pi) * n / 2.0,
                                         rel=one_percent)
    from safesep.operations.formation import fly_formation
    from safesep.operations.plan import formation_dict

    longer = formation_dict(plan, fly_formation(plan.nm, plan.mission, plan.run.maneuvers[0].t_a_s, 3.0), plan.nm)
    assert longer["dv_per_day_cycle_m_s"] == pytest.approx(longer["dv_per_day_closed_form_m_s"], rel=one_percent)
    assert all(s["holds"] for s in plan.scenarios)


def test_the_timeline_is_in_the_contacts(plan):
    """The release in the Svalbard contact 00:22:47-00:28:10 UTC (issue 33), commanded from the ground;
    burn 2 outside any contact, time-tagged; the third maneuver after the orbit determination and the
    lead time; every time-tagged command uplinked before its burn, after it is ready."""
    lead = plan.mission.operations.command_lead_time_s
    by = {e.event: e for e in plan.timeline}
    rel = by["release"]
    assert (rel.contact.start[11:19], rel.contact.end[11:19], rel.commanded) == ("00:22:47", "00:28:10", "ground")
    b2 = by["burn 2"]
    assert in_contact(b2.start_s, plan.contacts) is None and b2.commanded == "time-tagged"
    od = by["orbit determination"]
    m3 = by["third maneuver"]
    assert m3.start_s >= od.end_s + lead
    for e in plan.timeline:
        if e.commanded == "time-tagged":
            assert e.uplink.start_s <= e.start_s and e.uplink.end_s >= e.ready_s
    d = plan.run.distance_m[np.searchsorted(plan.run.t_s, by["first tracking"].start_s - plan.t_release_s)]
    assert d >= plan.mission.constraints.adlambda_min_m  # TIRA tells the bodies apart from 5 km


def test_deadlines(plan):
    """The release's and burn 2's deadlines are the failure modes' shortest recovery deadlines (issue 30's
    recovery on the undispersed release, the cases of safesep contingency), pending without them; a missed
    third maneuver loses the formation when the third-maneuver study says (its 'without' horizon, the same
    truth model, within a node of each); formation keeping names its limit."""
    by = {e.event: e for e in plan.timeline}
    for event, modes in (("release", ("deployer_weak", "deployer_late", "deployer_tipoff")),
                         ("burn 2", ("burn2_missed", "burn2_timing", "burn2_direction", "burn2_partial"))):
        mine = [(r["deadline_s"], label) for mode, r, label in plan.recoveries if mode in modes and r
                and r["deadline_s"] is not None]
        assert by[event].deadline_s == min(mine)[0] and by[event].deadline_what == f"failure modes: {min(mine)[1]}"
        assert set(by[event].no_recovery) == {label for mode, r, label in plan.recoveries
                                              if mode in modes and r and r["deadline_s"] is None}
        assert by[event].reaction_s is not None
    assert failure_recovery_deadline("burn 2") == (None, DEADLINE_PENDING, [])
    pending = plan.with_recoveries([])
    assert {e.event: e.deadline_what for e in pending.timeline}["burn 2"] == DEADLINE_PENDING
    from safesep.studies.failures.thirdburn import third_maneuver

    m3 = by["third maneuver"]
    without = third_maneuver(plan.mission, samples=0, window_days=2.5).data["without"]
    node = ROE_EVERY * plan.nm.period_s / 64 + plan.nm.period_s / plan.mission.operations.nodes_per_rev
    assert without["formation_lost"] == "evaporation" and m3.deadline_what == "formation lost (evaporation)"
    assert m3.start_s - plan.t_release_s + m3.deadline_s == pytest.approx(without["t_formation_lost_s"], abs=node)
    for e in plan.timeline:
        if e.kind == "maneuver" and e.event != "third maneuver":
            assert e.deadline_s > 0.0 and e.deadline_what in ("camera range", "along-track window of Table 2",
                                                             "passive safety (R-N distance below the minimum)")
            assert e.reaction_s is not None


def test_a_tipoff_recovery_starts_from_the_worst_azimuth(plan):
    """The plan's recovery of a tip-off case is safesep contingency's: propagated from the worst of the
    four tip-off azimuths the case found (the built-in mission's 15 deg case: 180 deg), not from azimuth 0
    (the plan once passed the case as configured, whose parameters name no worst azimuth)."""
    from safesep.studies.failures.failuremodes import mode_cases, propagate_case
    from safesep.studies.failures.recovery import recovery

    case = next(c for c in mode_cases(plan.mission, plan.nm) if c.mode == "deployer_tipoff"
                and c.parameters["angle_deg"] == 15.0)
    result = propagate_case(plan.mission, plan.nm, case, 0, plan.mission.montecarlo.seed, plan.nm.p_m_s)
    assert result.case.parameters["worst_azimuth_deg"] == 180.0
    mine = next(r for mode, r, label in plan.recoveries if label == case.label)
    starts = [c.start_s - plan.t_release_s for c in plan.contacts if c.start_s >= plan.t_release_s]
    t3 = next(e for e in plan.timeline if e.event == "third maneuver").start_s - plan.t_release_s
    assert mine == recovery(plan.mission, plan.nm, result.case, result, starts, t3)
    assert mine != recovery(plan.mission, plan.nm, case, result, starts, t3)


def test_the_drag_alternative_is_stated(plan):
    alt = plan.drag_alternative
    assert alt["assessed"] and not alt["drag_only_feasible"]  # the carrier cannot out-drag the picosatellite
    assert alt["carrier_area_for_delta_b_zero_m2"] == pytest.approx(0.023 * 140.0 / 2.3)
    h = alt["hybrid"]
    ratio = alt["delta_b_m2_kg"][1] / alt["delta_b_m2_kg"][0]
    assert h["dv_per_day_closed_form_m_s"] == pytest.approx(ratio * alt["thrust_only"]["dv_per_day_closed_form_m_s"])
    assert h["holds"] and alt["cheaper"].startswith("hybrid")


# --- the CCSDS plan, checked by Orekit ---------------------------------------------------------------------

def test_orekit_given_the_opm_with_every_maneuver_meets_the_oem_at_the_plan_end(plan, tmp_path):
    """carrier.opm holds burn 2 and every planned burn (one maneuver block each); Orekit propagates
    both OPMs (J2 + drag, constant density, the same constants), applying the maneuvers itself, to
    the OEM's last epoch, the plan's end: within 1 m of safesep's OEM."""
    pytest.importorskip("ccsds_ndm")
    pytest.importorskip("orekit_jpype")
    from orekit_ccsds import parse, propagate_opm, to_seconds_tai
    from safesep.dynamics.propagation import force_model
    from safesep.io.export import write_ccsds

    coarse = plan.mission.replace(ccsds={"oem_step_s": 600.0})  # the same plan, fewer lines to write and read
    _, rp = write_ccsds(coarse, tmp_path, operations=plan, creation_tai_s=8.5e8)
    text = (tmp_path / "carrier.opm").read_text()
    assert text.count("MAN_EPOCH_IGNITION") == 1 + 2 * len(plan.run.maneuvers)
    oem = parse(tmp_path / "nominal.oem", "oem")
    forces = force_model(plan.mission)
    for name, stem in (("CARRIER", "carrier.opm"), ("DEPLOYED", "deployed.opm")):
        segs = oem.getSatellites().get(name).getSegments()
        assert segs.size() == (2 + 2 * len(plan.run.maneuvers) if name == "CARRIER" else 1)
        last = segs.get(segs.size() - 1).getCoordinates()
        final = last.get(last.size() - 1)
        assert to_seconds_tai(final.getDate()) - rp.release_tai_s == pytest.approx(plan.end_s, abs=one_microsecond)
        r, _ = propagate_opm(parse(tmp_path / stem, "opm"), final.getDate(), zonal_degree=2, drag=True,
                             rho_kg_m3=forces.rho_ref_kg_m3)
        p = final.getPosition()
        assert np.linalg.norm(np.array(r) - np.array([p.getX(), p.getY(), p.getZ()])) <= one_metre


# --- the command line and the inputs ------------------------------------------------------------------------

def test_plan_text_names_the_timeline_and_the_budget(plan, capsys):
    assert main(["plan", "--days", str(DAYS)]) == 0
    out = " ".join(capsys.readouterr().out.split())  # the prose is wrapped at 110 columns
    for words in ("Timeline (UTC", "third maneuver", "formation keeping 1", "0.5 rho dB v^2", "Per solar scenario",
                  "Differential drag by the carrier's attitude", "the plan holds"):
        assert words in out


@pytest.mark.parametrize("days", ["0", "21", "nan"])
def test_bad_days_give_one_line(capsys, days):
    assert main(["plan", "--days", days]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.startswith("safesep: error: --days = ")
    assert captured.err.endswith("d: must be in (0, 20] d (days of formation keeping)\n")


def test_a_mission_without_an_operations_plan_is_refused_in_one_line(capsys):
    assert main(["plan", "examples/cubesat_sso.toml"]) == 2
    assert capsys.readouterr().err == (
        "safesep: error: operations.tracking_station = None: must be given in the mission file with "
        "operations.tracking_source: the radar that tracks the deployed satellite ([operations.tracking_station])\n")


def test_an_operational_value_needs_its_source(tmp_path, capsys):
    path = write_mission(tmp_path / "m.toml", drop=("operations.od_source",))
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert "operations.od_source: must be given with operations.od_passes (where the value comes from)" in err
    assert err.count("\n") == 1


def test_plan_inputs_are_complete_in_the_built_in_mission():
    assert check_plan_inputs(default_mission()) is None and default_mission().operations.planned
    assert not Operations().planned
    with pytest.raises(InputError, match="operations.tracking_station = None"):
        check_plan_inputs(default_mission().replace(operations={"tracking_station": None}))


# --- the report's section -----------------------------------------------------------------------------------

def test_the_report_section_renders(plan):
    from safesep.report.htmlreport import environment
    from safesep.report.operations import not_planned_section, operations_section

    data, figs = operations_section(plan)
    assert set(figs) == {"operations_gantt", "operations_adlambda"}
    assert data["planned"] and not data["problems"] and len(data["series"]["t_h"]) == len(data["series"]["adlambda_m"])
    json.dumps(data)  # plain JSON (summary.json)
    env = environment()
    page = "{% macro figure(stem) %}[figure {{ stem }}]{% endmacro %}{% include 'section_operations.html' %}"
    html = env.from_string(page).render(sec=data)
    for words in ("formation keeping 1", "[figure operations_gantt]", "[figure operations_adlambda]", "0.5 ρ ΔB v²",
                  "time-tagged", "Svalbard 00:22:47–00:28:10"):
        assert words in html
    html = env.from_string(page).render(sec=not_planned_section("operations.command_lead_time_s = None s"))
    assert "No operations plan: operations.command_lead_time_s = None s" in html
    for fig in figs.values():
        fig[0].clf()


def test_the_plan_is_made_once_per_mission(plan):
    assert operations_plan(default_mission(), DAYS) is plan
    assert math.isfinite(plan.end_s)


def test_the_report_flies_each_solar_scenario_at_the_envelopes_scheduled_p(plan, monkeypatch):
    """One answer (the review of issue 33): the report's budget per solar scenario is flown at the
    |p| the envelope schedules for that scenario, on the envelope's own truth model where it is at
    that p (no model built again) and on one built at the scheduled p where the band moved it."""
    from types import SimpleNamespace

    import safesep.operations.plan as plan_mod
    from safesep.mission.solar import Scenario
    from safesep.studies.envelopes.solar import scenario_mission
    from safesep.truth.nonlinear import NonlinearModel

    m = plan.mission
    scen = []
    for name, rho, p_ref, p_s in (("low", 4e-14, 0.071, 0.071), ("high", 2e-12, 0.046, 0.040)):
        s = Scenario(name=name, f107_sfu=100.0, f107a_sfu=100.0, ap=10.0, kind="custom")
        ms = scenario_mission(m, s, rho)
        nm = NonlinearModel.from_mission(ms, "j2+drag", p_ref)
        scen.append(SimpleNamespace(scenario=s, density_kg_m3=rho, case=SimpleNamespace(mission=ms, design=None),
                                    p_m_s=p_s, truth_model=nm))
    built = []
    real = NonlinearModel.from_mission.__func__

    def counted(cls, mission, *args, **kwargs):
        built.append(args[1] if len(args) > 1 else kwargs.get("p_m_s"))
        return real(cls, mission, *args, **kwargs)

    monkeypatch.setattr(plan_mod.NonlinearModel, "from_mission", classmethod(counted))
    flown = plan.with_envelope(SimpleNamespace(scenarios=scen))
    assert [r["p_m_s"] for r in flown.scenarios] == [0.071, 0.040]
    assert built == [0.040]  # only where the scheduled p is not the envelope model's
    assert flown.scenarios_source.startswith("the solar envelope's scenarios")
    assert flown.scenarios[0]["density_kg_m3"] == 4e-14 and plan.scenarios != flown.scenarios
