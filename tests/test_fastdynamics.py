"""The one fast-dynamics type (issue 29): :class:`safesep.dynamics.fastdynamics.FastDynamics`, made once
from the mission's pair of force sections ([dynamics] fast_model, [drag]) and taken by every
linear consumer; the old [fast_model] section; the J2 model's linear trajectory (its velocity the
time derivative of its position, the Keplerian arc the paper's closed form); the campaign's refusal
of a J2 fast model; the propagator's force structure by name."""

import math

import numpy as np
import pytest

from safesep.cli import main
from safesep.constants import DEG_RAD, J2_EARTH
from safesep.dynamics.fastdynamics import FAST_MODELS, J2_SECULAR, KEPLERIAN, FastDynamics, fast_dynamics
from safesep.dynamics.forces import ForceModel, ForceStructure
from safesep.dynamics.releasearc import mission_arc, release_arc
from safesep.dynamics.stm import j2_drag_stm, j2_drag_stm_rate
from safesep.engine.model import Model
from safesep.errors import InputError
from safesep.mission.design import design_separation
from safesep.mission.files import default_mission, load_mission
from safesep.mission.schema import MissionError
from safesep.physics.roe import roe_to_rtn
from safesep.studies.envelopes.horizon import j2_arc
from safesep.truth.fields import linear_epochs_s, linear_trajectory
from safesep.truth.nonlinear import executed_impulses, linear_epochs

from missionfile import write_mission

#: round-off of positions [m] of 10 km relative orbits computed two ways
round_off_m = 1e-6
#: round-off of relative velocities [m/s] (of about 10 m/s)
round_off_m_s = 1e-9
#: a dense scan (0.4 s apart) of a minimum of the distance misses it by about a millimetre
one_centimetre = 1e-2
#: a central difference over +-0.05 s of a 10 km relative orbit: n^3 r h^2 / 6 ~ 6e-9 m/s
difference_m_s = 1e-8


@pytest.fixture(scope="module")
def mission():
    return default_mission()


@pytest.fixture(scope="module")
def j2_mission(mission):
    return mission.replace(dynamics={"fast_model": "j2"})


def _releases(model, n=6, seed=4):
    """Executed impulses, ROE at E2 and dB of ``n`` of the Monte Carlo's releases."""
    dv1, dv2, _, _, db = executed_impulses(model, seed, 0, n, 0.055)
    x2, _ = linear_epochs(model, dv1, dv2, db)
    return dv1, x2, db


# --- the type, made once from the mission -----------------------------------------------------


def test_the_mission_gives_one_description(mission, j2_mission):
    f = fast_dynamics(mission)
    assert (f.j2, f.density_kg_m3, f.label) == (0.0, mission.drag.density_kg_m3, "keplerian+drag")
    assert fast_dynamics(j2_mission) == FastDynamics(j2=J2_EARTH, density_kg_m3=1e-12)
    assert fast_dynamics(j2_mission.replace(drag={"enabled": False})) == J2_SECULAR
    assert tuple(FAST_MODELS) == ("keplerian", "j2")
    with pytest.raises(InputError, match=r"^--dynamics = 'hill': must be one of keplerian, j2$"):
        FastDynamics.named("hill", field="--dynamics")


def test_every_model_of_the_engine_takes_it(mission, j2_mission):
    kep, j2 = Model.from_mission(mission), Model.from_mission(j2_mission)
    assert kep.fast == fast_dynamics(mission) and kep.arc is None and kep.epoch_maps is None
    assert j2.fast == fast_dynamics(j2_mission) and j2.arc.fast == j2.fast
    # given explicitly, the type decides (not the mission's [dynamics] fast_model)
    given = Model.from_mission(mission, fast=fast_dynamics(j2_mission))
    np.testing.assert_array_equal(given.transitions().e2_to_e24, j2.transitions().e2_to_e24)
    assert Model.from_mission(mission, fast=KEPLERIAN).drag_m_per_delta_b == 0.0
    assert j2.epochs_s() == (j2.arc.t2_s, j2.arc.te_s) == linear_epochs_s(j2)
    assert kep.epochs_s() == ((kep.u2_rad - kep.u1_rad) / kep.n_rad_s, (kep.ue_rad - kep.u1_rad) / kep.n_rad_s)


def test_the_horizon_adds_j2_to_the_missions_fast_dynamics(mission):
    d = design_separation(mission)
    arc = j2_arc(mission, d)
    assert arc.fast == fast_dynamics(mission).with_j2() and arc.drag_accel_t_per_db < 0.0
    assert j2_arc(mission, d, KEPLERIAN).fast == J2_SECULAR  # the drag term is the given dynamics'
    assert j2_arc(mission, d, KEPLERIAN).drag_accel_t_per_db == 0.0


# --- the mission file: one pair of sections, the old section read ---------------------------------


def test_the_old_fast_model_section_is_read_with_a_warning(tmp_path):
    old = write_mission(tmp_path / "old.toml", '[fast_model]\ndynamics = "j2"\n', drop=("dynamics.fast_model",))
    with pytest.warns(DeprecationWarning, match=r"\[fast_model\] dynamics is now \[dynamics\] fast_model"):
        m = load_mission(old)
    assert m.dynamics.fast_model == "j2"
    clash = write_mission(tmp_path / "clash.toml", '[fast_model]\ndynamics = "j2"\n')  # and fast_model = "keplerian"
    with pytest.raises(MissionError, match=r"clash\.toml: fast_model\.dynamics = 'j2' and dynamics\.fast_model = "
                                           r"'keplerian': give only dynamics\.fast_model"):
        load_mission(clash)
    other = write_mission(tmp_path / "other.toml", "[fast_model]\norder = 2\n")
    with pytest.raises(MissionError, match=r"other\.toml: fast_model: the section is now the key fast_model of "
                                           r"\[dynamics\]"):
        load_mission(other)


def test_the_old_key_in_a_replace_is_a_one_line_error_naming_the_new_one(mission):
    with pytest.raises(MissionError, match=r"^mission: fast_model\.dynamics = 'j2' and dynamics\.fast_model = "
                                           r"'keplerian': give only dynamics\.fast_model"):
        mission.replace(fast_model={"dynamics": "j2"})


def test_the_command_line_word_replaces_the_file_key(capsys):
    import json

    assert main(["design", "--dynamics", "j2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["dynamics"] == "j2"


# --- the STM's rate and the linear trajectories ---------------------------------------------------


@pytest.mark.parametrize("e, argp", [(0.0, 0.0), (0.004, 0.3), (0.009, 2.5)])
def test_the_stm_rate_is_the_stms_derivative(e, argp):
    a, i = 6893137.0, 97.4 * DEG_RAD
    tau = np.array([0.0, 3.3e4, 8.6e4, 5.1e5])
    h = 0.5
    diff = (j2_drag_stm(tau + h, a, e, i, argp) - j2_drag_stm(tau - h, a, e, i, argp)) / (2 * h)
    rate = j2_drag_stm_rate(tau, a, e, i, argp)
    scale = np.abs(rate).max(axis=-1, keepdims=True) + 1e-30
    np.testing.assert_allclose(rate / scale, diff / scale, rtol=0, atol=1e-9)
    assert not rate[6:].any()


def test_the_keplerian_arcs_trajectory_is_the_papers_closed_form(mission):
    """The chain rule on the Keplerian arc's STM gives the closed form of physics.drag.relative_rtn."""
    model = Model.from_mission(mission)
    d = design_separation(mission)
    arc = release_arc(d.a_m, mission.carrier.eccentricity, mission.carrier.inclination_deg * DEG_RAD, d.u1_rad,
                      d.u2_rad, mission.montecarlo.e24_hours * 3600.0, fast_dynamics(mission))
    dv1, x2, db = _releases(model)
    t2, te = linear_epochs_s(model)
    t = np.concatenate([np.linspace(0.0, t2, 40, endpoint=False), np.linspace(t2, te, 60)])
    p_arc, v_arc = arc.rtn_trajectory(dv1, x2, t, db)
    p, v = linear_trajectory(model, dv1, x2, db, t)
    assert p.shape == v.shape == (3, 6, t.size)
    np.testing.assert_allclose(p_arc, p, rtol=0, atol=round_off_m)
    np.testing.assert_allclose(v_arc, v, rtol=0, atol=round_off_m_s)


def test_the_j2_trajectorys_rate_is_its_derivative(j2_mission):
    model = Model.from_mission(j2_mission)
    dv1, x2, db = _releases(model)
    t2, te = linear_epochs_s(model)
    t = np.array([100.0, 0.5 * t2, t2 - 10.0, t2 + 10.0, t2 + 3e4, te - 1.0])
    h = 0.05
    p, v = linear_trajectory(model, dv1, x2, db, t)
    pp, _ = linear_trajectory(model, dv1, x2, db, t + h)
    pm, _ = linear_trajectory(model, dv1, x2, db, t - h)
    np.testing.assert_allclose(v, (pp - pm) / (2 * h), rtol=0, atol=difference_m_s)
    # just after burn 2 the position is the ROE at E2 through the linear map at the mean u2
    p2, _ = linear_trajectory(model, dv1, x2, db, np.array([t2]))
    np.testing.assert_allclose(p2[..., 0], roe_to_rtn(x2, model.arc.u2_rad, model.n_rad_s)[0], rtol=0,
                               atol=round_off_m)


def test_an_impulse_keeps_the_position_on_the_j2_arc(mission):
    """With Eq. (3) impulses (impulse_map "eq3") the linear position is continuous at burn 2."""
    d = design_separation(mission)
    arc = release_arc(d.a_m, 0.0, mission.carrier.inclination_deg * DEG_RAD, d.u1_rad, d.u2_rad, 86400.0,
                      FastDynamics.named("j2", 1e-12), impulse_map="eq3", drag_e_vector=False)
    dv1, dv2 = np.array(d.dv1_rtn_m_s)[:, None], np.array(d.dv2_relative_rtn_m_s)[:, None]
    db = np.array([d.delta_b_m2_kg])
    x2 = arc.roe_m(dv1, dv2, db)[0]
    eps = 1e-3
    p, v = arc.rtn_trajectory(dv1, x2, np.array([arc.t2_s - eps, arc.t2_s]), db)
    assert abs(p[:, 0, 1] - (p[:, 0, 0] + v[:, 0, 0] * eps)).max() < round_off_m  # moved on, no jump


def test_the_safety_cases_linear_fields_follow_the_j2_model(j2_mission):
    """The linear trajectory's events (Hermite on the nodes, with its exact rate) against a dense
    scan of the same trajectory; burn 2 at the J2 arc's mean u2, not at k pi / n."""
    from safesep.physics.safety import min_rn_distance  # noqa: F401  (the events' own definitions below)
    from safesep.truth.fields import linear_physical_fields

    model = Model.from_mission(j2_mission)
    f = linear_physical_fields(j2_mission, samples=4, seed=4, model=model)
    dv1, x2, db = _releases(model, n=4, seed=4)
    t2, te = linear_epochs_s(model)
    assert t2 - (model.u2_rad - model.u1_rad) / model.n_rad_s > 5.0  # J2: burn 2 some seconds later
    t = np.linspace(t2, te, 200_001)
    p, _ = linear_trajectory(model, dv1, x2, db, t)
    dense = np.hypot(p[0], p[2]).min(axis=-1)
    np.testing.assert_allclose(f["rn_min_after_burn2_m"], dense, rtol=0, atol=one_centimetre)
    assert np.all(f["rn_min_after_burn2_m"] <= dense + 1e-6)


# --- the consumers that cannot take every term, and the propagator's structure --------------------


def test_a_campaign_refuses_a_j2_fast_model():
    from safesep.campaign.plan import campaign_from_dict

    c = campaign_from_dict({"deployed": [{"name": "A"}]})
    assert c.plan.fast == fast_dynamics(c.mission)
    with pytest.raises(InputError, match=r"^dynamics\.fast_model = 'j2': must be 'keplerian' for a campaign "
                                         r"\(its linear model has no J2 term"):
        campaign_from_dict({"deployed": [{"name": "A"}], "dynamics": {"fast_model": "j2"}})


def test_the_force_structure_is_addressed_by_name():
    s = ForceModel(drag=True, scale_height_m=6e4).structure
    assert isinstance(s, ForceStructure) and s._fields == ("zonal_degree", "drag", "exponential", "field")
    assert (s.zonal_degree, s.drag, s.exponential, s.field) == (2, True, True, False)
    assert ForceModel(zonal_degree=0).structure == ForceStructure(0, False, False, False)


def test_the_mission_arc_takes_the_type(j2_mission):
    d = design_separation(j2_mission)
    arc = mission_arc(j2_mission, d)
    assert arc.fast == fast_dynamics(j2_mission) and arc.dynamics == "j2"
    assert arc.impulse_1.shape == (6, 3) and math.isfinite(arc.t2_s)


def test_the_fidelity_figures_linear_series_is_the_j2_models(j2_mission):
    """The Fidelity figure's linear curve under J2 passes through the linear model's own E2 and E24."""
    from types import SimpleNamespace

    from safesep.truth.fidelity import linear_nominal_series

    model = Model.from_mission(j2_mission)
    nm = SimpleNamespace(linear=model, p_m_s=j2_mission.montecarlo.p_m_s)
    t2, te = linear_epochs_s(model)
    series = linear_nominal_series(nm, np.array([0.0, t2, te]))
    dv1, dv2 = np.array(model.dv1_rtn_m_s)[:, None], np.array(model.commanded_dv2_m_s(nm.p_m_s))[:, None]
    x2, x24 = linear_epochs(model, dv1, dv2, np.array([model.delta_b_nom_m2_kg]))
    np.testing.assert_allclose(series[:, 1], x2[:, 0], rtol=0, atol=round_off_m)
    np.testing.assert_allclose(series[:, 2], x24[:, 0], rtol=0, atol=round_off_m)
