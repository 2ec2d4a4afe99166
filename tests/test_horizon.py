"""The safety horizon (safesep.studies.envelopes.horizon): the crossing search, the nominal horizon against an
independent root of Eq. (26) for a rotating e vector, sample statistics and the errors."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from safesep.constants import DEG_RAD, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M, SECONDS_PER_DAY
from safesep.mission.design import design_separation
from safesep.errors import InputError
from safesep.report.figures_sections import figure_rn_distance_history
from safesep.studies.envelopes.horizon import camera_margin_m, first_time_below, j2_arc, rn_distance_history, safety_horizon
from safesep.physics.safety import min_rn_distance
from safesep.io.text.textout_studies import horizon_text, j2_design_text
from safesep.dynamics.stm import j2_secular_rates

one_minute_s = 60.0
one_second = 1.0


def test_first_time_below_known_roots():
    grid = np.linspace(0.0, 100.0, 11)
    roots = np.array([0.0, 3.0, 42.0, 99.0, 150.0])  # a line through zero at each root

    t, st = first_time_below(lambda tt: 10.0 * (roots[:, None] - tt), grid, 0.0)
    np.testing.assert_allclose(t[:4], roots[:4], atol=1e-6)
    assert t[4] == np.inf  # beyond the window
    assert st.tolist() == [0] * 5
    # Non-finite at the start: NaN and NON_FINITE, never an exception.
    t, st = first_time_below(lambda tt: np.array([[np.nan], [5.0]]) - tt, grid, 0.0)
    assert math.isnan(t[0]) and st[0] == 3 and t[1] == pytest.approx(5.0, abs=1e-6)


def test_nominal_horizon_against_a_rotating_e_vector(mission):
    """Without drag and with a circular carrier, J2 turns the relative e vector at dw/dt while
    the i vector barely moves (its y component drifts by 2 kappa sin^2 i dix per second):
    the nominal horizon is where Eq. (26) of the rotated e vector meets the minimum."""
    m = mission.replace(drag={"enabled": False})
    d = design_separation(m)
    h = safety_horizon(m, samples=50, seed=1, design=d)
    arc = j2_arc(m, d)
    dv2 = np.array(d.dv2_relative_rtn_m_s) - np.array([0.0, m.montecarlo.p_m_s, 0.0])
    e2 = arc.roe_m(np.array(d.dv1_rtn_m_s), dv2)[0]
    a, i = d.a_m, m.carrier.inclination_deg * DEG_RAD
    _, wdot, _ = j2_secular_rates(a, 0.0, i)
    # d(diy)/dt = sin i d(raan_dot) = (7/2 kappa sin 2i da + 2 kappa sin^2 i dix), with
    # raan_dot = -(3/2) n J2 (R_E/a)^2 cos i = -2 kappa cos i (Vallado Eq. 9-41).
    kappa = 0.75 * J2_EARTH * R_EARTH_M ** 2 * math.sqrt(MU_EARTH_M3_S2) / a ** 3.5
    diy_rate = 3.5 * kappa * math.sin(2 * i) * e2[0] + 2.0 * kappa * math.sin(i) ** 2 * e2[4]

    def eq26_minus_limit(t):
        c, s = math.cos(wdot * t), math.sin(wdot * t)
        x = np.array([e2[0], 0.0, c * e2[2] - s * e2[3], s * e2[2] + c * e2[3], e2[4], e2[5] + diy_rate * t])
        return float(min_rn_distance(x)) - m.constraints.min_rn_distance_m

    t_ref = brentq(eq26_minus_limit, 5 * SECONDS_PER_DAY, 25 * SECONDS_PER_DAY, xtol=1e-3)
    print(f"\nnominal safety horizon {h.nominal_safety_s / SECONDS_PER_DAY:.3f} d, "
          f"independent root {t_ref / SECONDS_PER_DAY:.3f} d")
    assert abs(h.nominal_safety_s - t_ref) < one_minute_s


def test_horizon_does_not_depend_on_the_grid(mission):
    coarse = safety_horizon(mission, samples=300, seed=4)
    fine = safety_horizon(mission, samples=300, seed=4, step_s=3600.0)
    assert coarse.nominal_safety_s == pytest.approx(fine.nominal_safety_s, abs=one_second)
    assert coarse.nominal_camera_s == pytest.approx(fine.nominal_camera_s, abs=one_second)
    for q in ("min", "p01", "p50"):
        assert coarse.safety_quantiles_s[q] == pytest.approx(fine.safety_quantiles_s[q], abs=one_second)
        assert coarse.camera_quantiles_s[q] == pytest.approx(fine.camera_quantiles_s[q], abs=one_second)


def test_horizon_statistics_and_outputs(mission):
    h = safety_horizon(mission, samples=2000, seed=2015)
    q = h.safety_quantiles_s
    assert q["min"] <= q["p01"] <= q["p50"]
    # The paper's design is passively safe for days after burn 2, far beyond E24 ...
    assert h.nominal_safety_s > 10 * SECONDS_PER_DAY
    assert q["p50"] == pytest.approx(h.nominal_safety_s, rel=0.05)
    # ... and the e vector turns by about -3.5 deg/day at 515 km, 97.4 deg (issue 10).
    assert h.e_vector_rotation_deg_day == pytest.approx(-3.48, abs=0.01)
    # At |p| = 0.055 m/s a da ~ -2p/n = -100 m: the along-track drift leaves the 10 km camera
    # window within hours (1.5 n 100 m = 14 km/day, plus drag).
    assert 0.01 * SECONDS_PER_DAY < h.nominal_camera_s < 0.5 * SECONDS_PER_DAY
    assert h.nominal_rn_m.shape == h.times_s.shape and h.band_rn_m.shape == (3,) + h.times_s.shape
    d = h.to_dict()
    assert d["nominal_safety_days"] == pytest.approx(h.nominal_safety_s / SECONDS_PER_DAY)
    fig = figure_rn_distance_history(h)
    assert fig.axes[0].get_ylabel().startswith("minimum R-N distance")
    assert "Safety horizon under J2" in horizon_text(h)


def test_beyond_the_window_is_inf_and_none_in_json(mission):
    h = safety_horizon(mission, samples=100, seed=1, t_max_s=2 * SECONDS_PER_DAY)
    assert h.nominal_safety_s == math.inf
    assert h.to_dict()["nominal_safety_days"] is None
    assert "> 2 d" in horizon_text(h)


def test_camera_margin_and_shapes(mission):
    aroe = np.array([[0.0, 0.0, 0.0], [9500.0, 12000.0, 8000.0], [100.0, 100.0, 900.0], [0.0, 0.0, 0.0],
                     [0.0, 0.0, 0.0], [300.0, 300.0, 300.0]])
    margin = camera_margin_m(aroe, mission)
    assert margin.shape == (3,)
    assert margin[0] == pytest.approx(500.0)  # 10 km - 9.5 km (the FOV margins are larger)
    assert margin[1] == pytest.approx(-2000.0)  # beyond the 10 km window
    assert margin[2] == pytest.approx(math.tan(6.8 * DEG_RAD) * 8000.0 - 900.0)  # Eq. (12), radial FOV
    d = design_separation(mission)
    arc = j2_arc(mission, d)
    assert rn_distance_history(arc, np.ones((6, 4, 2)), np.linspace(0, 1e5, 7), 0.01).shape == (4, 2, 7)


def test_bad_input(mission):
    with pytest.raises(InputError, match=r"^horizon\.samples = 0: must be in \[1, 1e7\]"):
        safety_horizon(mission, samples=0)
    with pytest.raises(InputError, match=r"^horizon\.step_s = -1 s: must be in"):
        safety_horizon(mission, samples=10, step_s=-1.0)


def test_phased_design_turns_the_e_vector_only(mission):
    """The phase offset turns the final e vector by exactly the offset (Eq. 3 with du = 3 pi),
    keeping a de_F, a di_F, da_F = 0 and the deployer magnitude."""
    from safesep.studies.design.j2design import phased_design
    from safesep.dynamics.fastdynamics import KEPLERIAN
    from safesep.dynamics.releasearc import mission_arc

    d = design_separation(mission)
    arc = mission_arc(mission.replace(drag={"enabled": False}), d, KEPLERIAN)
    base = arc.roe_m(np.array(d.dv1_rtn_m_s), np.array(d.dv2_relative_rtn_m_s))[0]
    for off_deg in (-25.0, 10.0):
        p = phased_design(d, math.radians(off_deg))
        assert math.sqrt(sum(x * x for x in p.dv1_rtn_m_s)) == pytest.approx(mission.deployer.dv_m_s, rel=1e-12)
        e2 = arc.roe_m(np.array(p.dv1_rtn_m_s), np.array(p.dv2_relative_rtn_m_s))[0]
        turn = math.degrees(math.atan2(e2[3], e2[2]) - math.atan2(base[3], base[2]))
        assert (turn + 180.0) % 360.0 - 180.0 == pytest.approx(off_deg, abs=1e-9)
        assert math.hypot(e2[2], e2[3]) == pytest.approx(d.ade_f_m, rel=1e-12)
        np.testing.assert_allclose(e2[[0, 4, 5]], base[[0, 4, 5]], atol=1e-9)


def test_design_under_j2_never_worse_than_the_papers_phase(mission):
    """On the same samples the search keeps the paper's design (mission u1, offset 0) among its
    candidates, so the chosen one has a p01 horizon at least as long; turning the e vector
    against the J2 rotation lengthens it."""
    from safesep.studies.design.j2design import design_under_j2

    r = design_under_j2(mission, u1_step_deg=360.0, offsets_deg=[-12.0, 0.0, 12.0, 24.0], samples=200,
                        search_samples=200, seed=5)
    assert r.best.safety_quantiles_s["p01"] >= r.paper.safety_quantiles_s["p01"]
    assert r.phase_offset_deg > 0.0  # J2 turns the e vector by -3.5 deg/day: start ahead of it
    assert r.to_dict()["gain_p01_days"] > 0.5
    assert "Design under J2" in j2_design_text(r)


def test_design_cli_shows_the_dynamics_and_the_horizon(capsys):
    import json

    from safesep.cli import main

    assert main(["design", "--dynamics", "j2", "--horizon", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dynamics"] == "j2"
    h = out["safety_horizon"]
    assert h["nominal_safety_days"] > 10.0 and set(h["safety_days"]) == {"min", "p01", "p50"}
    assert main(["design", "--horizon"]) == 0
    text = capsys.readouterr().out
    assert "relative dynamics of the fast models: keplerian" in text and "Safety horizon under J2" in text
    assert main(["design"]) == 0  # the quick command: the horizon on request only (it loads the engine)
    assert "safesep design --horizon" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["design", "--dynamics", "j3"])
    assert exc.value.code == 2
    assert "invalid choice: 'j3'" in capsys.readouterr().err
