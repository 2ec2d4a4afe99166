"""Solar-activity scenarios (issue 26, ``[solar_scenarios]``): the section's one-line errors, the
paired runs (the same draws in every scenario, only the density differs), the monotone change of
the drift events with the density, the Gauss-Hermite mixture of a lognormal F10.7, and the
report's section in a small headless run (present with scenarios, absent without)."""

import contextlib
import io
import json
import math
from pathlib import Path

import markupsafe
import numpy as np
import pytest

import safesep.report.run
import safesep.report.sections
from safesep.cli import main
from safesep.constants import SOLAR_ACTIVITY_ECSS
from safesep.dynamics.atmosphere import orbit_averaged_density_kg_m3
from safesep.io.numfmt import fmt_num, fmt_pct
from safesep.io.formats.spaceweather import resolve_atmosphere
from safesep.report.solar import SKIPPED_NO_DRAG, SOLAR_TITLE
from safesep.mission.files import default_mission, load_mission
from safesep.mission.schema import Drag, MissionError
from safesep.mission.solar import AP_RANGE, F107_RANGE_SFU, Scenario, SolarScenarios, lognormal_nodes
from safesep.studies.envelopes.solar import run_solar_scenarios
from safesep.studies.study import Study

from missionfile import write_mission

#: Paired runs reproduce a draw bit for bit; an affine quantity is affine to round-off [m].
a_micrometre = 1e-6
#: A quadrature weight sum, a probability sum [-].
round_off = 1e-12
SAMPLES = 3000


def scenario(name, f107):
    return Scenario(name=name, f107_sfu=f107, f107a_sfu=f107, ap=15.0, kind="custom")


def density_of_f107(mission, f107_sfu, f107a_sfu, ap):
    """A stand-in density that rises with F10.7 (the physics of NRLMSIS, tested on its own)."""
    return 1e-12 * (f107_sfu / 140.0) ** 1.5


# --- the mission section ------------------------------------------------------------------------

def test_the_presets_are_ecss_table_6_3():
    # ECSS-E-ST-10-04C (15 November 2008), Table 6-3, long-term activity: (F10.7, F10.7a, Ap).
    assert SOLAR_ACTIVITY_ECSS == {"low": (65.0, 65.0, 0.0), "mean": (140.0, 140.0, 15.0),
                                   "high": (250.0, 250.0, 45.0)}
    s = SolarScenarios.model_validate({"names": ["high", "low"]}).scenarios()
    assert [(c.name, c.f107_sfu, c.f107a_sfu, c.ap) for c in s] == [("high", 250.0, 250.0, 45.0), ("low", 65.0, 65.0, 0.0)]
    assert default_mission().solar_scenarios.names == ["low", "mean", "high"]  # issue 30: the built-in envelope


def test_the_scenarios_accept_the_range_of_the_drag_indices():
    """One range for F10.7, F10.7a and Ap: the scenarios' is [drag]'s (NRLMSIS's inputs)."""
    def bounds(name):
        meta = Drag.model_fields[name].metadata
        return (next(m.ge for m in meta if hasattr(m, "ge")), next(m.le for m in meta if hasattr(m, "le")))
    assert bounds("f107_sfu") == bounds("f107a_sfu") == F107_RANGE_SFU and bounds("ap") == AP_RANGE


@pytest.mark.parametrize("changes, message", [
    ('[solar_scenarios]\nnames = ["maximum"]\n',
     "solar_scenarios.names.0 = 'maximum': must be one of 'low', 'mean' or 'high'"),
    ('[[solar_scenarios.custom]]\nname = "storm"\nf107_sfu = 30.0\nf107a_sfu = 150.0\nap = 50.0\n',
     "solar_scenarios.custom 'storm': f107_sfu = 30 sfu: must be in [50, 400] sfu"),
    ('[[solar_scenarios.custom]]\nname = "storm"\nf107_sfu = 150.0\nf107a_sfu = 150.0\nap = 500.0\n',
     "solar_scenarios.custom 'storm': ap = 500: must be in [0, 400]"),
    ('[solar_scenarios]\nnames = ["low"]\n[[solar_scenarios.custom]]\nname = "low"\nf107_sfu = 70.0\n'
     'f107a_sfu = 70.0\nap = 4.0\n',
     "solar_scenarios: the scenario name 'low' is given twice: each name once"),
    ('[solar_scenarios.f107_lognormal]\nmedian_sfu = 140.0\nsigma = 2.0\nap = 15.0\n',
     "solar_scenarios.f107_lognormal.sigma = 2: must be in [0.01, 1]"),
    ('[solar_scenarios.f107_lognormal]\nmedian_sfu = 140.0\nsigma = 0.6\nap = 15.0\nnodes = 9\n',
     "solar_scenarios.f107_lognormal: its 9 nodes span F10.7 = 9.3 to 2099.2 sfu: must lie in [50, 400] sfu "
     "(a smaller sigma, fewer nodes or another median_sfu)"),
])
def test_a_wrong_section_is_one_line(tmp_path, changes, message):
    path = write_mission(tmp_path / "m.toml", changes)
    with pytest.raises(MissionError) as exc:
        load_mission(path)
    assert str(exc.value) == f"{path}: {message}"


def test_lognormal_nodes_integrate_the_normal_moments():
    """Gauss-Hermite with n nodes is exact for polynomials of degree < 2n in ln F: the weights
    sum to 1, the nodes' ln F has the median's log as mean and sigma^2 as variance, and
    E[F] = median exp(sigma^2 / 2) (the lognormal's mean)."""
    median, sigma = 140.0, 0.3
    f, w = lognormal_nodes(median, sigma, 5)
    z = np.log(f / median)
    assert abs(w.sum() - 1.0) < round_off and abs(w @ z) < round_off and abs(w @ z**2 - sigma**2) < round_off
    assert abs(w @ f - median * math.exp(sigma**2 / 2)) < 1e-6 * median  # exp is not a polynomial: near, not exact


# --- paired runs ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paired():
    """The default mission's study at |p| = 0.04 m/s (where both drift events occur in a few
    thousand samples) under three scenarios of rising F10.7 (stand-in density)."""
    study = Study.from_mission(default_mission().replace(montecarlo={"p_m_s": 0.04}), samples=SAMPLES, seed=11)
    scen = [scenario("quiet", 70.0), scenario("moderate", 140.0), scenario("active", 280.0)]
    return study, run_solar_scenarios(study, density=density_of_f107, scenarios=scen)


def test_the_runs_are_paired_and_only_the_density_differs(paired):
    """Same seed, same samples: every draw (f1, f2, ΔB) and every drag-free quantity (the e/i
    vectors after the second maneuver) is bit-identical in every scenario, while aδa and aδλ,
    which differential drag moves (Eqs. 24-25), are affine in rho sample by sample."""
    study, sol = paired
    runs = [r.run for r in sol.runs]
    assert [r.samples for r in runs] == [SAMPLES] * 3 and [r.seed for r in runs] == [11] * 3
    assert all(r.subsample_stride == 1 for r in runs)  # every sample is in the subsample
    for key in ("f1", "f2", "delta_b", "adex_e2", "adey_e2", "adix_e2", "adiy_e2"):
        for r in runs[1:]:
            assert np.array_equal(r.subsample[key], runs[0].subsample[key]), key
    rho = np.array([r.density_kg_m3 for r in sol.runs])
    assert np.all(np.diff(rho) > 0) and sol.runs[1].density_kg_m3 == pytest.approx(1e-12)
    for key in ("ada_e2", "ada_e24", "adlambda_e24"):
        x = [r.subsample[key] for r in runs]
        slope_01 = (x[1] - x[0]) / (rho[1] - rho[0])
        slope_12 = (x[2] - x[1]) / (rho[2] - rho[1])
        assert np.max(np.abs((slope_12 - slope_01) * (rho[2] - rho[0]))) < a_micrometre, key
        assert np.max(np.abs(x[1] - x[0])) > 1.0, key  # the density does move it


def test_more_solar_activity_means_more_evaporation_and_fewer_approaches(paired):
    """Physics: the picosatellite's ballistic coefficient exceeds the carrier's (ΔB > 0 in every
    sample here), so differential drag lowers its semi-major axis relative to the carrier (aδa
    falls, Eq. 24) and makes it drift forward (aδλ grows, Eq. 25). Leading the carrier, a denser
    atmosphere therefore moves every sample away: the samples that evaporate (aδλ > 50 km at
    E24) at a lower density also evaporate at a higher one, and the samples that approach
    (aδa > 0 at E2) at a higher density also approach at a lower one. Counts follow."""
    study, sol = paired
    runs = [r.run for r in sol.runs]
    assert np.all(runs[0].subsample["delta_b"] > 0)
    evap_m = study.mission.constraints.evaporation_m
    evaporated = [r.subsample["adlambda_e24"] > evap_m for r in runs]
    approached = [r.subsample["ada_e2"] > 0 for r in runs]
    for lo, hi in ((0, 1), (1, 2)):
        assert np.all(evaporated[hi] | ~evaporated[lo]) and np.all(approached[lo] | ~approached[hi])
        assert np.all(runs[hi].subsample["adlambda_e24"] > runs[lo].subsample["adlambda_e24"])
    ev = [r.probabilities["evaporation_e24"].count for r in runs]
    ap = [r.probabilities["approach_e2"].count for r in runs]
    assert ev == sorted(ev) and ap == sorted(ap, reverse=True)
    assert ev[2] > ev[0] and ap[0] > ap[2]  # and the change is seen at these samples
    assert [e == int(x.sum()) for e, x in zip(ev, evaporated)] == [True] * 3  # the engine's own count


def test_the_mixture_is_the_weighted_sum_of_the_nodes(paired):
    study, _ = paired
    dist = SolarScenarios.model_validate({"f107_lognormal": {"median_sfu": 140.0, "sigma": 0.3, "ap": 15.0,
                                                             "nodes": 3}})
    sol = run_solar_scenarios(study, density=density_of_f107, scenarios=dist.scenarios())
    mix = sol.mixture()
    for event, p in mix.items():
        expect = sum(r.scenario.weight * r.run.probabilities[event].estimate for r in sol.runs)
        assert abs(p["estimate"] - expect) < round_off
        assert p["ci95"][0] <= p["estimate"] <= p["ci95"][1]


# --- NRLMSIS per scenario ---------------------------------------------------------------------------

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "solar_scenarios.toml"


def test_nrlmsis_density_rises_with_solar_activity():
    """Physics: solar EUV (whose proxy is F10.7) heats the thermosphere, which expands, so the
    density at 515 km rises with the activity level; low to high solar activity spans more than
    a factor of ten (the issue's "tenfold over the solar cycle")."""
    mission, _ = resolve_atmosphere(load_mission(EXAMPLE), EXAMPLE)
    rho = [orbit_averaged_density_kg_m3(mission, *SOLAR_ACTIVITY_ECSS[k]) for k in ("low", "mean", "high")]
    assert rho[0] < rho[1] < rho[2] and rho[2] / rho[0] > 10.0
    assert rho[1] == mission.drag.density_kg_m3  # the example's own indices are ECSS's moderate ones


# --- the report ---------------------------------------------------------------------------------------

def _small_run(tmp_path, monkeypatch, *args):
    """`safesep run [MISSION] --samples 2000` on the linear model, without the report's slow added
    sections (Fidelity, horizon, rare events, design chart, failure modes: tests/test_report.py)."""
    monkeypatch.setattr(safesep.report.sections, "build_sections",
                        lambda bundle, counts=None, say=None, ready=None: ({}, {}))
    out = tmp_path / "rep"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["run", *map(str, args), "-o", str(out), "--samples", "2000", "--model", "linear"])
    assert code in (0, 1), stderr.getvalue()
    return out, json.loads((out / "summary.json").read_text(encoding="utf-8")), (out / "report.html").read_text(encoding="utf-8")


def test_the_report_shows_the_risk_per_scenario(tmp_path, monkeypatch):
    out, s, page = _small_run(tmp_path, monkeypatch, EXAMPLE)
    sec = s["sections"]["solar"]
    assert [r["name"] for r in sec["scenarios"]] == ["low", "mean", "high", "storm", *(f"F10.7 node {j}/3" for j in (1, 2, 3))]
    assert sec["samples"] == 2000 and sec["seed"] == s["runs"]["nominal"]["seed"]
    mission, _ = resolve_atmosphere(load_mission(EXAMPLE), EXAMPLE)
    by_name = {r["name"]: r for r in sec["scenarios"]}
    for name, r in by_name.items():  # each scenario's density is NRLMSIS' orbit average at its indices
        assert r["density_kg_m3"] == orbit_averaged_density_kg_m3(mission, r["f107_sfu"], r["f107a_sfu"], r["ap"])
    # "mean" has the mission's own indices, so its paired run is the report's nominal run, count for count.
    def counts(probabilities):
        return {e: p["count"] for e, p in probabilities.items()}
    assert counts(by_name["mean"]["probabilities"]) == counts(sec["reference"]["probabilities"]) \
        == counts(s["runs"]["nominal"]["probabilities"])
    assert by_name["high"]["probabilities"]["evaporation_e24"]["count"] >= by_name["low"]["probabilities"]["evaporation_e24"]["count"]
    assert '<h2 id="solar">' in page and 'id="solar-table"' in page and 'id="solar_risk"' in page
    for r in sec["scenarios"]:  # the table's row: indices, density, both risks with their intervals
        a = r["probabilities"]["approach_e2"]
        assert f"<td class=\"num\">{fmt_num(r['f107_sfu'], 1)}</td>" in page and f"{r['density_kg_m3']:.3e}" in page
        assert f"{fmt_pct(a['estimate'], 2000)} <span class=\"ci\">[{fmt_pct(a['ci95'][0], 2000, unit=False)}" in page
    ln = sec["lognormal"]  # the distribution: the nodes' weighted sum, in the page
    nodes = sec["scenarios"][4:]
    a = ln["probabilities"]["approach_e2"]
    assert a["estimate"] == pytest.approx(sum(r["weight"] * r["probabilities"]["approach_e2"]["estimate"] for r in nodes),
                                          abs=round_off)
    assert f"F10.7 lognormal with median {fmt_num(ln['median_sfu'], 1)} sfu" in page
    assert f"P(approach) {fmt_pct(a['estimate'], 2000)} <span class=\"ci\">" in page
    assert (out / "figures" / "solar_risk.png").is_file() and s["figures"]["solar_risk"]["png"] == "figures/solar_risk.png"


def test_a_mission_without_scenarios_has_no_solar_section(tmp_path, monkeypatch):
    """Its envelope is its one constant density (issue 30), with the density's source."""
    path = write_mission(tmp_path / "m.toml", "[solar_scenarios]\nnames = []\n")
    out, s, page = _small_run(tmp_path, monkeypatch, path)
    assert "solar" not in s["sections"] and "solar_risk" not in s["figures"] and 'id="solar"' not in page
    assert not (out / "figures" / "solar_risk.png").exists()
    assert [e["name"] for e in s["verdict"]["envelope"]] == ["constant"]
    assert s["verdict"]["envelope"][0]["density_kg_m3"] == 1e-12 and s["verdict"]["envelope"][0]["model"] == "linear"
    assert "the paper's assumed density" in s["verdict"]["envelope_source"]


def test_without_drag_the_section_says_the_scenarios_were_not_run(tmp_path, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("solar scenarios run without drag")
    monkeypatch.setattr(safesep.report.run, "run_envelope", never)
    path = write_mission(tmp_path / "m.toml", '[drag]\nenabled = false\nmodel = "nrlmsis"\nf107_sfu = 140.0\n'
                         'f107a_sfu = 140.0\nap = 15.0\n[solar_scenarios]\nnames = ["low", "high"]\n',
                         drop=("drag.density_kg_m3",))
    out, s, page = _small_run(tmp_path, monkeypatch, path)
    assert s["sections"]["solar"] == {"title": SOLAR_TITLE, "skipped": SKIPPED_NO_DRAG}
    assert '<h2 id="solar">' in page and str(markupsafe.escape(SKIPPED_NO_DRAG)).split("(")[0] in page
