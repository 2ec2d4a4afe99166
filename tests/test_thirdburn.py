"""The third maneuver (issue 23): it removes the along-track drift of the nominal release, its
plan reaches its target in the linear model, and Orekit applying the same burns to the same
states gives the same mean ROE."""

import numpy as np
import pytest

from safesep.mission.files import default_mission
from safesep.truth.nonlinear import ROE_NAMES, NonlinearModel, mean_aroe_m
from safesep.dynamics.propagation import rtn_to_inertial
from safesep.studies.failures.thirdburn import third_maneuver

#: Mean ROE of two propagators from the same states through the same burns (issue 23).
ONE_METRE = 1.0


@pytest.fixture(scope="module")
def result():
    m = default_mission().replace(failure_modes={"window_days": 2.0}, third_maneuver={"samples": 4})
    nm = NonlinearModel.from_mission(m)
    return m, nm, third_maneuver(m, model=nm)


def test_third_maneuver_removes_the_drift_of_the_nominal_release(result):
    m, _, r = result
    d = r.to_dict()
    limit = m.third_maneuver.drift_limit_m_rev  # 30 m per orbit
    assert abs(d["drift_before_m_rev"]) > 1000.0  # E24 without it: the drag-built drift, 1.6 km per orbit
    assert abs(d["drift_after_m_rev"]) < limit
    # The e and i vectors stay (the tangential halves cancel in e, Eq. 3 at u and u + pi).
    for k in ("adex", "adey", "adix", "adiy"):
        assert abs(d["formation_after_m"][k] - d["true_mean_roe_m"][k]) < 5.0
    assert d["dv_total_m_s_dispersion"]["std"] > 0.0 and d["samples"] == 4
    assert d["with"]["first_below_limit_s"] is None or d["without"]["first_below_limit_s"] is None or \
        d["with"]["first_below_limit_s"] > d["without"]["first_below_limit_s"]


def test_orekit_applying_the_same_burns_gives_the_same_mean_roe(result):
    from orekit_env import orekit
    if orekit() is None:
        pytest.skip("orekit-jpype is not installed")
    from orekit_oracle import orekit_propagate_release

    m, nm, r = result
    r_c, v_c, r_d, v_d = (np.asarray(x, dtype=float) for x in r.state_at_burn)
    dv_a, dv_b = r.dv_nominal
    v_c = v_c + rtn_to_inertial(-dv_a, r_c, v_c)  # the carrier's first burn (it commands -dv)
    t3 = r.data["time_after_release_s"]
    t_rel = r.t_formation_s - t3
    lin = nm.linear
    b = np.array([nm.b_carrier_m2_kg, nm.b_carrier_m2_kg + lin.delta_b_nom_m2_kg])
    # Each body is the "carrier" of its own lane; only the carrier's lane has the second burn.
    out = orekit_propagate_release(np.stack([r_c, r_d], 1), np.stack([v_c, v_d], 1), np.zeros((3, 2)),
                                   np.array([r.data["burn_b_after_s"], np.inf]), np.stack([-dv_b, np.zeros(3)], 1),
                                   t_rel, nm.force_model(b[1]), b_carrier_m2_kg=b, b_deployed_m2_kg=b)
    rc, vc = out[0], out[1]
    theirs = mean_aroe_m(rc[:, 1], vc[:, 1], rc[:, 0], vc[:, 0]).mean(axis=1)
    ours = np.array([r.data["formation_after_m"][k] for k in ROE_NAMES])
    assert np.max(np.abs(theirs - ours)) < ONE_METRE, (theirs - ours)
