"""Failure modes of the release (issue 23): each mode unsafe on one mission and safe on
another, the missed burn 2 against the single-impulse relative orbit of Eq. (3) in closed
form, recontact at release, the mission section's one-line errors and the CLI."""

import json

import numpy as np
import pytest

from missionfile import write_mission
from safesep.cli import main
from safesep.mission.failuremodes import MODE_NAMES
from safesep.physics.drag import drag_roe_m
from safesep.studies.failures.failuremodes import run_failure_modes
from safesep.physics.impulses import impulse_roe_change
from safesep.mission.files import default_mission, mission_from_dict
from safesep.truth.nonlinear import NonlinearModel
from safesep.studies.failures.recontact import release_recontact
from safesep.physics.roe import propagate_keplerian, roe_to_rtn

#: Linear against nonlinear over a revolution or two at 515 km (J2, mean vs osculating elements,
#: validate's budget): tens of metres in position; used for the 3-D distance at the return.
FIDELITY_BUDGET_M = 30.0
#: J2 moves the mean argument of latitude off n t by about 11 s over burn 2's 1.5 revolutions,
#: and the output nodes are 89 s apart (interpolated): the first time below the limit agrees to
ONE_MINUTE_S = 60.0


def _only(mode, window_days, params=None, **sections):
    fm = {k: {"enabled": k == mode} for k in MODE_NAMES}
    fm[mode].update(params or {})
    fm.update(window_days=window_days, samples=0)
    return default_mission().replace(failure_modes=fm, **sections)


# mode -> (unsafe mission, safe mission), each (window days, mode parameters, other sections).
CASES = {
    # 10x the density: drag turns a da by ~700 m a day and the R-N ellipse slides off the origin.
    "nominal_no_third_maneuver": ((0.75, None, {"drag": {"density_kg_m3": 1e-11}}), (0.5, None, {})),
    # A single impulse's relative orbit passes the R-N origin every revolution (Eq. 3): safe only
    # in a window that ends before the first return after the planned burn 2 (3.1 h).
    "burn2_missed": ((0.5, None, {}), (0.12, None, {})),
    "burn2_timing": ((0.5, {"offsets_orbits": [0.5]}, {}), (0.5, {"offsets_orbits": [0.25]}, {})),
    "burn2_direction": ((0.5, {"cases": ["reversed"]}, {}), (0.2, {"cases": ["swap_rt"]}, {})),
    "burn2_partial": ((0.5, {"f2": [0.25]}, {}), (0.5, {"f2": [0.75]}, {})),
    "deployer_weak": ((0.5, {"f1": [0.5]}, {}), (0.5, {"f1": [0.7]}, {})),
    "deployer_late": ((0.5, {"delays_orbits": [0.5]}, {}), (0.5, {"delays_orbits": [0.125]}, {})),
    "deployer_tipoff": ((0.5, {"angles_deg": [15.0]}, {}), (0.5, {"angles_deg": [5.0]}, {})),
    # dB = B_d - 40 B_c < 0: the carrier decays faster and the satellite comes back over it.
    "carrier_drag_area": ((2.0, {"area_factors": [40.0]}, {}), (0.5, {"area_factors": [2.0]}, {})),
}


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_each_mode_is_unsafe_on_one_mission_and_safe_on_another(mode):
    (w_u, p_u, s_u), (w_s, p_s, s_s) = CASES[mode]
    unsafe = run_failure_modes(_only(mode, w_u, p_u, **s_u)).cases
    safe = run_failure_modes(_only(mode, w_s, p_s, **s_s)).cases
    assert [c.case.mode for c in unsafe + safe] == [mode, mode]
    u, s = unsafe[0], safe[0]
    assert u.status == "unsafe" and u.first_below_limit_s is not None
    assert s.status == "safe" and s.first_below_limit_s is None and s.min_rn_distance_m >= 150.0


def test_missed_burn2_matches_the_single_impulse_orbit_of_eq3_in_closed_form():
    m = _only("burn2_missed", 0.5)
    nm = NonlinearModel.from_mission(m)
    case = run_failure_modes(m, model=nm).cases[0]
    lin = nm.linear
    # Eq. (3) at u1, Eq. (2) and the drag of Eqs. (24)-(25) in closed form, RTN by the linear map.
    x1 = impulse_roe_change(np.asarray(lin.dv1_rtn_m_s), lin.u1_rad, lin.n_rad_s)
    t = np.arange(0.0, 0.5 * 86400.0, 1.0)
    u = lin.u1_rad + lin.n_rad_s * t
    x = propagate_keplerian(x1, lin.u1_rad, u)
    x[:2] = x[:2] + drag_roe_m(lin.drag_m_per_delta_b * lin.delta_b_nom_m2_kg, u, lin.u1_rad)
    r, _ = roe_to_rtn(x, u, lin.n_rad_s)
    d3, rn = np.sqrt(np.sum(r * r, axis=0)), np.hypot(r[0], r[2])
    after_half = t >= 0.5 * nm.period_s
    assert abs(case.min_distance_3d_m - d3[after_half].min()) < FIDELITY_BUDGET_M  # the return, 2.78 km
    after_t2 = t >= nm.t2_s
    t_below = t[after_t2][np.argmax(rn[after_t2] < 150.0)]
    assert abs(case.first_below_limit_s - t_below) < ONE_MINUTE_S  # two revolutions after the release
    assert case.status == "unsafe"


def test_dispersed_cases_give_a_recontact_probability_with_a_wilson_bound():
    m = _only("deployer_weak", 0.3, {"f1": [0.7]})
    c = run_failure_modes(m, samples=6).cases[0]
    rec = c.dispersed["recontact"]
    assert rec["samples"] == 6 and rec["count"] == 0 and 0.0 < rec["ci95"][1] < 0.5
    assert c.dispersed["min_distance_3d_m_smallest"] > c.dispersed["hard_body_radius_m"]


def test_recontact_at_release_push_into_the_carrier_and_away_from_it():
    m = default_mission()
    nm = NonlinearModel.from_mission(m)
    dv1 = np.asarray(nm.linear.dv1_rtn_m_s)
    into = release_recontact(m.replace(deployer={"offset_rtn_m": list(-0.5 * dv1 / np.linalg.norm(dv1)
                                                                          + [0.0, 0.0, 0.05])}), nm, 2)
    away = release_recontact(m.replace(deployer={"offset_rtn_m": list(0.5 * dv1 / np.linalg.norm(dv1))}), nm, 2)
    assert into["nominal"]["push_into_carrier"] and into["nominal"]["recontact"] and into["recontacts"] == 2
    assert into["nominal"]["near_field_min_m"] == pytest.approx(0.05 * np.sqrt(1 - (dv1[2] / np.linalg.norm(dv1)) ** 2),
                                                                 abs=1e-9)
    assert not away["nominal"]["recontact"] and away["recontacts"] == 0
    assert away["nominal"]["min_distance_m"] > 2000.0  # the return one revolution later (Figure 9)


@pytest.mark.parametrize("data, message", [
    ({"failure_modes": {"window_days": 0}}, "failure_modes.window_days = 0 day: must be in (0, 60] day"),
    ({"failure_modes": {"burn2_timing": {"offsets_orbits": [1.5]}}},
     "failure_modes.burn2_timing.offsets_orbits = 1.5: must be in [-1, 1] (at most one orbit early or late)"),
    ({"failure_modes": {"deployer_weak": {"f1": [0.0]}}},
     "failure_modes.deployer_weak.f1 = 0: must be in (0, 1) (a fraction of the nominal push)"),
    ({"third_maneuver": {"od_sigma_roe_m": [1.0, -2.0, 0.0, 0.0, 0.0, 0.0]}},
     "third_maneuver.od_sigma_roe_m = -2 m: must be in [0, 1e+05] m"),
])
def test_failure_mode_fields_are_checked_with_one_line(data, message):
    with pytest.raises(ValueError) as err:
        mission_from_dict(data)
    assert str(err.value) == f"mission: {message}"


def test_cli_contingency_json_lists_each_mode(tmp_path, capsys):
    # A user's file gives every physical parameter: the built-in mission's, with these changes.
    path = write_mission(tmp_path / "m.toml",
                         '[failure_modes]\nwindow_days = 0.3\nsamples = 2\n[failure_modes.burn2_timing]\nenabled = false\n'
                    '[failure_modes.burn2_direction]\ncases = ["reversed"]\n[failure_modes.burn2_partial]\nf2 = [0.5]\n'
                    '[failure_modes.deployer_weak]\nf1 = [0.5]\n[failure_modes.deployer_late]\ndelays_orbits = [0.5]\n'
                    '[failure_modes.deployer_tipoff]\nangles_deg = [5.0]\n[failure_modes.carrier_drag_area]\n'
                    'area_factors = [2.0]\n[third_maneuver]\nsamples = 2\ntime_after_release_s = 12000.0\n')
    # issue 30: exit 1, the unsafe modes have no recovery in time (a 0.3-day window holds no
    # recovery followed by its 24 h of restored limits)
    assert main(["contingency", str(path), "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.err.startswith("safesep: 5 failure mode(s) unsafe without a recovery in time: burn 2 missed; ")
    out = json.loads(captured.out)
    rows = out["modes"]
    assert {r["mode"] for r in rows} == set(MODE_NAMES) - {"burn2_timing"}
    for r in rows:
        assert set(r) >= {"mode", "parameters", "min_distance_3d_m", "min_rn_distance_m", "first_below_limit_s",
                          "status"}
        assert r["status"] in ("safe", "unsafe", "formation-lost")
    assert next(r for r in rows if r["mode"] == "burn2_missed")["status"] == "unsafe"
    assert main(["contingency", str(path), "--samples", "-1"]) == 2
    assert "--samples = -1" in capsys.readouterr().err


def test_a_tail_shift_with_one_effective_sample_is_reported_as_a_plain_bound():
    from safesep.studies.risk.collision import collision_probability
    from safesep.studies.risk.rarecheck import check_importance, verdict_text

    c = collision_probability(None, samples=2000, seed=2015)
    chk = check_importance(None, "contact", c["importance"], c["probability"], 2015, replica_samples=1000)
    # The collision's design point is ~10 sigma out: a handful of weights carry the estimate.
    assert not chk["valid"] and any("effective sample size" in r for r in chk["reasons"])
    assert len(chk["replicas"]) == 4 and chk["bound_95"] == c["probability"]["ci95"][1]
    assert verdict_text(chk).startswith(f"below {chk['bound_95']:.2g} at 95 %")


def test_a_mode_probability_weights_its_recontact_bound():
    from safesep.report.failuremodes import _rows

    m = _only("burn2_missed", 0.2, {"probability": 0.01, "probability_source": "a test's figure"})
    r = run_failure_modes(m, samples=3)
    row = _rows(r, 1e9)[0]
    assert row["probability_of_occurrence"] == 0.01
    assert row["recontact_risk_upper_95"] == pytest.approx(0.01 * row["dispersed"]["recontact"]["ci95"][1])


def test_the_dispersed_releases_are_judged_as_when_every_formation_loss_is_searched(monkeypatch):
    """Issue 31: propagate_case searches a dispersed release's formation loss only before its first
    time below the limit (where it decides "unsafe"); its verdicts and distances are those of
    the full search, lane by lane, and the undispersed release's every number too."""
    import safesep.studies.failures.failuremodes as ff

    full_metrics, seen = ff.trajectory_metrics, []

    def both(*args, unsafe_only_from=None):
        lean = full_metrics(*args, unsafe_only_from=unsafe_only_from)
        full = full_metrics(*args)
        seen.append((lean, full, unsafe_only_from))
        return lean
    monkeypatch.setattr(ff, "trajectory_metrics", both)
    m = _only("burn2_timing", 7.0, {"offsets_orbits": [-1.0]})  # the formation lost after passive safety
    run_failure_modes(m, samples=12)
    (lean, full, n_var), = seen
    limit = m.constraints.min_rn_distance_m
    assert n_var == 1 and lean[0].keys() == full[0].keys()
    assert {k: v for k, v in lean[0].items() if k not in ("d3", "rn")} == \
           {k: v for k, v in full[0].items() if k not in ("d3", "rn")}
    decided = 0
    for a, b in zip(lean[1:], full[1:]):
        assert (ff.case_status(a, limit) == "unsafe") == (ff.case_status(b, limit) == "unsafe")
        assert a["min_distance_3d_m"] == b["min_distance_3d_m"] and a["first_below_limit_s"] == b["first_below_limit_s"]
        decided += a["first_below_limit_s"] is not None and b["formation_lost"] is not None
    assert decided > 0  # lanes whose verdict needed the (shortened) search for a formation loss
