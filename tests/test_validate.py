"""`safesep validate` and the fidelity budget: JSON contract, agreement counts, figures, errors."""

import json

import numpy as np
import pytest

from missionfile import write_mission
from safesep.cli import main
from safesep.errors import InputError
from safesep.io.jsonout import dumps
from safesep.engine.montecarlo import EVENTS
from safesep.truth.nonlinear import ROE_NAMES
from safesep.report.figures_sections import (FIDELITY_FIGURES, fidelity_figures, figure_fidelity_nominal,
                                      figure_fidelity_scatter)
from safesep.io.text.textout_studies import budget_text
from safesep.truth.fidelity import fidelity_summary, linear_nominal_series, run_validation

#: Tolerances with physical names.
one_micrometre = 1e-6
one_millimetre = 1e-3


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def point_mass_validation():
    from safesep.mission.files import default_mission
    return run_validation(default_mission(), samples=8, seed=4, forces="point-mass",
                          allowed_forces=("point-mass",))


def check_contract(d, samples):
    """The JSON object's contract (issue 9): keys, shapes, counts that add up."""
    for ep in ("e2", "e24"):
        assert len(d["nominal"][ep]["linear_m"]) == 6 and len(d["nominal"][ep]["nonlinear_m"]) == 6
        assert set(d["difference_m"][ep]) == set(ROE_NAMES)
        for stats in d["difference_m"][ep].values():
            assert set(stats) == {"mean", "std", "max_abs"}
            assert abs(stats["mean"]) <= stats["max_abs"] + one_micrometre
    assert set(d["agreement"]) == set(EVENTS)
    for counts in d["agreement"].values():
        assert set(counts) == {"both", "linear_only", "nonlinear_only", "neither"}
        assert sum(counts.values()) == samples
    for e, p in d["probabilities_nonlinear"].items():
        assert set(p) >= {"estimate", "count", "samples", "ci95"}
        a = d["agreement"][e]
        assert p["count"] == a["both"] + a["nonlinear_only"]
        assert p["ci95"][0] <= p["estimate"] <= p["ci95"][1]
    m = d["min_distance_3d_m"]
    assert m["min"] <= m["p01"] <= m["p50"]


def test_budget_contract_and_linear_limit(point_mass_validation):
    """Point mass, no drag: the budget holds only the second-order terms (well below 10 m at
    the paper's impulses) and both models flag the same events."""
    v = point_mass_validation
    d = json.loads(dumps(v.to_dict()))
    check_contract(d, 8)
    for ep in ("e2", "e24"):
        lin, non = np.array(d["nominal"][ep]["linear_m"]), np.array(d["nominal"][ep]["nonlinear_m"])
        assert np.all(np.abs(non - lin) < 10.0)
        # The nominal in-plane geometry of the paper's design (Eq. 16: a de_F = 590 m was aimed
        # before the p reduction moves it): a de within tens of metres of it.
        assert abs(np.hypot(lin[2], lin[3]) - 490.0) < 10.0
    for e, a in d["agreement"].items():
        assert a["linear_only"] == 0 and a["nonlinear_only"] == 0, e
    text = budget_text(v)
    assert "nominal release" in text and "adlambda" in text and "minimum 3-D distance" in text


def test_nominal_series_matches_the_epochs(point_mass_validation):
    """The linear nominal series at E2 and E24 (the linear model's own u) equals the linear
    engine's nominal ROE there; the nonlinear series at its last node is its E24 value."""
    v = point_mass_validation
    m = v.model.linear
    t_lin = np.array([(m.u2_rad - m.u1_rad) / m.n_rad_s, (m.ue_rad - m.u1_rad) / m.n_rad_s])
    s = linear_nominal_series(v.model, t_lin)
    assert np.allclose(s[:, 0], v.nominal["e2"]["linear_m"], atol=one_millimetre)
    assert np.allclose(s[:, 1], v.nominal["e24"]["linear_m"], atol=one_millimetre)
    assert np.allclose(v.nominal["nonlinear_series_m"][:, -1], v.nominal["e24"]["nonlinear_m"], atol=one_micrometre)


def test_fidelity_summary_and_figures(point_mass_validation):
    d = fidelity_summary(validation=point_mass_validation)
    assert [row["component"] for row in d["table"]] == list(ROE_NAMES)
    assert d["table"][1]["e24_max_abs_m"] == d["difference_m"]["e24"]["adlambda"]["max_abs"]
    json.loads(dumps(d))  # valid strict JSON
    assert len(figure_fidelity_nominal(point_mass_validation).axes) == 6
    assert len(figure_fidelity_scatter(point_mass_validation).axes) == 6
    figs = fidelity_figures(point_mass_validation)
    assert set(figs) == set(FIDELITY_FIGURES)


@pytest.mark.parametrize("argv, message", [
    (["--forces", "kepler"], "--forces = 'kepler': must be one of j2, j2+drag"),
    (["--samples", "0"], "--samples = 0: must be a whole number in [1, 1000000]"),
    (["--seed", "-1"], "--seed = -1: must be a whole number in [0, 2**63 - 1]"),
    (["--workers", "0"], "--workers = 0: must be a whole number in [1, 256]"),
])
def test_cli_bad_input_one_line_exit_2(capsys, argv, message):
    code, out, err = run_cli(capsys, "validate", *argv)
    assert code == 2 and out == ""
    assert err.strip() == f"safesep: error: {message}"


def test_carrier_too_low_for_the_horizon(capsys, tmp_path):
    """A dense atmosphere: the deployed satellite would re-enter long before E24."""
    f = tmp_path / "low.toml"
    write_mission(f, "[carrier]\naltitude_m = 200000.0\n[drag]\ndensity_kg_m3 = 1e-7\n")
    code, out, err = run_cli(capsys, "validate", str(f), "--samples", "2")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert err == ("safesep: error: carrier.altitude_m = 200000 m: must be high enough for the bodies to stay above "
                   "100 km until E24 (26.2 h after the release, with a margin of 1.5): the deployed satellite at 3 sigma "
                   "of dB (B = 0.03207 m^2/kg) re-enters in about 0.2 h under the mission's atmosphere\n")
    with pytest.raises(InputError, match="re-enters in about 0.2 h"):  # the one circular-decay check
        from safesep.mission.files import load_mission
        run_validation(load_mission(f), samples=2)


def test_cli_json_j2(capsys):
    """The J2 budget of the paper's mission: the contract, and the size of J2's effect on the
    nominal release (tens of metres at most at E2, SPEC)."""
    code, out, err = run_cli(capsys, "validate", "--samples", "4", "--seed", "2", "--forces", "j2", "--json")
    assert code == 0, err
    d = json.loads(out)
    check_contract(d, 4)
    lin, non = np.array(d["nominal"]["e2"]["linear_m"]), np.array(d["nominal"]["e2"]["nonlinear_m"])
    assert np.all(np.abs(non - lin)[[0, 2, 3, 4, 5]] < 50.0)


def test_exponential_atmosphere_too_low_for_the_horizon(capsys, tmp_path):
    """The mission's exponential atmosphere (Vallado's 150 km values): the orbit decays in hours."""
    f = tmp_path / "low.toml"
    write_mission(f, "[carrier]\naltitude_m = 150000.0\n[dynamics]\ndensity_model = \"exponential\"\n"
                 "rho_ref_kg_m3 = 2.07e-9\nh_ref_m = 150000.0\nscale_height_m = 22523.0\n")
    code, out, err = run_cli(capsys, "validate", str(f), "--samples", "2", "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert err.startswith("safesep: error: carrier.altitude_m = 150000 m: must be high enough for the bodies to stay "
                          "above 100 km until E24") and err.endswith("re-enters in about 1.6 h under the mission's "
                                                                     "atmosphere\n")


def test_paper_atmosphere_by_default(mission):
    """Without an exponential model the nonlinear run uses the paper's constant density, at rest."""
    from safesep.truth.nonlinear import NonlinearModel
    nm = NonlinearModel.from_mission(mission, "point-mass")
    f = nm.forces  # one typed force model (safesep.dynamics.forces.ForceModel)
    assert (f.rho_ref_kg_m3, f.scale_height_m, f.rotating_atmosphere) == (1e-12, float("inf"), False)


def test_probabilities_have_the_montecarlo_json_shape(point_mass_validation):
    """`probabilities_nonlinear` has the shape of `safesep montecarlo --json`'s `probabilities`."""
    from safesep.engine.montecarlo import run_montecarlo
    lin = json.loads(dumps(run_montecarlo(samples=1000, seed=4).to_dict()))["probabilities"]
    non = json.loads(dumps(point_mass_validation.to_dict()))["probabilities_nonlinear"]
    assert list(non) == list(lin)
    for e in lin:
        assert set(non[e]) == set(lin[e]) and non[e]["samples"] == 8
