"""`safesep run` end to end on the example missions: the report's files, its numbers against
the library's, the output folder's life cycle (refuse, --force, nothing left by a failed or
interrupted run), Parquet output, and the figures' geometry."""

import json
import math
import os
import re
import struct
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import markupsafe
import pytest
from matplotlib.figure import Figure

import safesep.report.run
from safesep.report import figures, figurestyle
from safesep.cli import main
from safesep.mission.design import design_separation
from safesep.mission.files import default_mission, load_mission
from safesep.engine.montecarlo import EVENTS, SAMPLE_FIELDS
from safesep.engine.outcomes import ENGINE_FIELDS
from safesep.studies.pipeline import run_all
from safesep.studies.study import Study
from safesep.report.run import FIGURES, fmt_ci, fmt_num, fmt_pct
from safesep.report.solar import SOLAR_FIGURES
from safesep.report.envelope import ENVELOPE_FIGURES

from missionfile import VERDICT_FAIL_LINE, run_exit_status

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))
SAMPLES = 20000
#: Samples of the safety case on the truth model (the propagation of every sample is the slow part).
TRUTH_SAMPLES = 200

#: Floats that went through JSON and back compare equal to this (shortest repr round-trips).
json_roundtrip = 0.0
#: Position continuity across an impulse, and closure of a drift-free orbit [m].
a_micrometre = 1e-6
#: Sizes of the relative orbit read off a sampled trajectory (1 degree steps) [m].
sampling_metre = 1.0


def drawn_figures(mission):
    """The report's figures of ``mission``: every one of FIGURES, with solar scenarios theirs (issue 26),
    with drag the envelope's (issue 30), with an operations plan its (issue 33)."""
    from safesep.report.operations import OPERATIONS_FIGURES

    return [*FIGURES, *(SOLAR_FIGURES if mission.solar_scenarios.given else ()),
            *(ENVELOPE_FIGURES if mission.drag.enabled else ()), *(OPERATIONS_FIGURES if mission.operations.planned else ())]


def strict_json(text):
    def reject(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=reject)


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.scripts, self.links = [], 0, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.srcs.append(a.get("src", ""))
        if tag == "script":
            self.scripts += 1
        for key in ("src", "href"):
            if a.get(key) and tag != "img":
                self.links.append(a[key])


def png_size(data):
    """(width, height) of PNG bytes; raises if they are not a PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


# --- end to end ----------------------------------------------------------------------------------

@pytest.fixture(scope="module", params=EXAMPLES, ids=lambda p: p.stem)
def example_run(request, tmp_path_factory):
    """`safesep run MISSION -o DIR --samples 20000` (with --parquet for one of them), and the
    library's own results for the same mission, samples and seed."""
    path = request.param
    out = tmp_path_factory.mktemp(path.stem) / "report"
    parquet = path.stem == "cubesat_sso"
    argv = ["run", str(path), "-o", str(out), "--samples", str(SAMPLES), "--truth-samples", str(TRUTH_SAMPLES)] + (["--parquet"] if parquet else [])
    import contextlib
    import io
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(argv)
    import argparse

    from safesep.io.invocation import command_mission

    # as the command does: the one way into a mission (carrier from a TLE, NRLMSIS density, contacts: issue 26)
    mission, _ = command_mission(argparse.Namespace(mission=str(path), command="run"))
    return {"path": path, "out": out, "code": code, "stdout": stdout.getvalue(), "stderr": stderr.getvalue(),
            "mission": mission, "bundle": run_all(mission, samples=SAMPLES), "design": design_separation(mission),
            "parquet": parquet}


def test_run_writes_the_whole_report(example_run):
    r = example_run
    assert r["code"] == run_exit_status(r["out"]), r["stderr"]
    # No progress bar when stderr is not a terminal; a FAIL verdict (exit status 1) says so in one line.
    # The notes of the mission's inputs (e.g. the NRLMSIS density) come before it.
    err = "".join(line for line in r["stderr"].splitlines(True) if not line.startswith("safesep: note: "))
    assert err == ("" if r["code"] == 0 else VERDICT_FAIL_LINE)
    assert r["stdout"] == f"report written to {r['out'] / 'report.html'} (numbers in {r['out'] / 'summary.json'})\n"
    out = r["out"]
    expected = {"report.html", "summary.json", "figures", "ccsds", "cdm"} | ({"samples.parquet"} if r["parquet"] else set())
    assert {p.name for p in out.iterdir()} == expected
    def safe(name):  # safesep.io.export.scenario_burn_texts' file name of a scenario
        return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
    scenarios = {f"carrier.{safe(e['name'])}.opm"
                 for e in strict_json((out / "summary.json").read_text())["verdict"]["envelope"]}
    # issue 11; issue 30: each envelope scenario's commanded burn 2
    assert {p.name for p in (out / "ccsds").iterdir()} == {"carrier.opm", "deployed.opm", "nominal.oem"} | scenarios
    stems = drawn_figures(r["mission"])
    assert {p.name for p in (out / "figures").iterdir()} == {f"{s}.{e}" for s in stems for e in ("png", "svg")}
    for stem in stems:
        w, h = png_size((out / "figures" / f"{stem}.png").read_bytes())
        assert w >= 600 and h >= 300
        root = ET.parse(out / "figures" / f"{stem}.svg").getroot()
        assert root.tag.endswith("svg")
    assert not list(out.parent.glob(".*"))  # no temporary folder left beside it


def test_summary_holds_the_libraries_numbers(example_run):
    r = example_run
    s = strict_json((r["out"] / "summary.json").read_text(encoding="utf-8"))
    design, bundle = r["design"], r["bundle"]
    lib = json.loads(json.dumps(design.to_dict(), default=float).replace("Infinity", "null"))
    for key in ("a_m", "n_rad_s", "ade_min_m", "adi_margin_m", "bounds_m", "dv1_rtn_m_s", "dv2_relative_rtn_m_s",
                "dv2_carrier_burn_without_p_rtn_m_s", "k", "k_admissible", "adlambda_f_m", "p_range_m_s", "p_3sigma_m_s",
                "delta_b_m2_kg", "nearest_tn_crossing_m", "nearest_tn_crossing_3sigma_m"):
        assert s["design"][key] == lib[key], key
    assert s["mission"] == json.loads(json.dumps(r["mission"].model_dump()))
    # Every check of the design (Table 1, those along the nominal trajectory, the paper's proxies,
    # both bounds of Eq. 22), in its order, with its role.
    ours = s["checks"]
    assert [(c["identifier"], c["description"], c["passed"], c["role"]) for c in ours] == [
        (c.identifier, c.description, c.passed, c.role) for c in design.checks]
    assert [c["margin"] for c in ours] == [c.margin if math.isfinite(c.margin) else None for c in design.checks]
    lower = ours[-1]
    assert lower["identifier"] == "Eq. (22)" and lower["limit"] == design.p_range_m_s[0]
    assert lower["margin"] == pytest.approx(r["mission"].montecarlo.p_m_s - design.p_range_m_s[0], abs=1e-15)
    # The trajectory's R-N separation after burn 2 (to E24): the residual a da and the drag offset
    # the R-N ellipse, which Eq. (26) leaves out, so it is at most Eq. (26)'s.
    eq26 = next(c for c in ours if c["identifier"] == "safety 5 proxy")
    along = next(c for c in ours if c["event"] == "rn_below_min")
    assert along["value"] <= eq26["value"] + sampling_metre and along["window"] == "burn 2 to E24"
    assert s["checks_passed"] == sum(c["status"] == "PASS" for c in s["checks"])
    for c in s["checks"]:
        assert c["status"] == ("PROXY" if c["role"] == "proxy" else "PASS" if c["passed"] else "ADVISORY"
                               if c["role"] == "advisory" else "WAIVED" if c["waiver"] else "FAIL")
    for name, run in bundle.runs.items():
        got = s["runs"][name]
        assert got["samples"] == SAMPLES and got["seed"] == r["mission"].montecarlo.seed
        assert got["p_m_s"] == pytest.approx(run.p_m_s, abs=json_roundtrip)
        for event in EVENTS:
            assert got["probabilities"][event]["count"] == run.probabilities[event].count, (name, event)
            assert got["probabilities"][event]["ci95"] == pytest.approx(run.probabilities[event].ci95, abs=json_roundtrip)
        assert got["summaries_m"]["ada_e2"]["mean"] == pytest.approx(run.summaries["ada_e2"]["mean"], abs=json_roundtrip)
    sw = bundle.sweep
    t3 = s["table3"]
    assert [row["p_m_s"] for row in t3["rows"]] == pytest.approx(list(sw.grid_m_s), abs=json_roundtrip)
    assert [row["approach"]["count"] for row in t3["rows"]] == [int(c) for c in sw.counts["approach_e2"]]
    assert [row["evaporation"]["count"] for row in t3["rows"]] == [int(c) for c in sw.counts["evaporation_e24"]]
    assert [row["risk"]["estimate"] for row in t3["rows"]] == pytest.approx(list(sw.risk), abs=1e-15)
    assert all(row["risk"]["ci95"] is None for row in t3["rows"])  # a sum of two probabilities: no binomial interval
    assert t3["best_p_m_s"] == sw.best_p_m_s
    assert t3["risk_definition"] == sw.to_dict()["risk_definition"]
    assert s["choice"]["configured"]["p_m_s"] == r["mission"].montecarlo.p_m_s
    assert s["choice"]["best"]["p_m_s"] == sw.best_p_m_s
    nominal = bundle.runs["nominal"]
    assert s["choice"]["configured"]["approach"]["count"] == nominal.probabilities["approach_e2"].count
    assert s["known_differences"]["visibility_fraction"]["model"]["count"] == nominal.probabilities["visibility_e2"].count
    assert set(s["figures"]) == set(drawn_figures(example_run["mission"]))


def test_the_sweep_agrees_with_the_configured_run(example_run):
    """Where the configured p lies on the sweep's grid, the exact sweep counts the same events
    as the run at that p."""
    s = strict_json((example_run["out"] / "summary.json").read_text(encoding="utf-8"))
    assert s["choice"]["configured_in_grid"]  # every example's p is a grid value
    p = s["choice"]["configured"]["p_m_s"]
    row = min(s["table3"]["rows"], key=lambda r: abs(r["p_m_s"] - p))
    assert row["approach"]["count"] == s["choice"]["configured"]["approach"]["count"]
    assert row["evaporation"]["count"] == s["choice"]["configured"]["evaporation"]["count"]


def test_the_html_shows_the_numbers_and_is_self_contained(example_run):
    r = example_run
    text = (r["out"] / "report.html").read_text(encoding="utf-8")
    s = strict_json((r["out"] / "summary.json").read_text(encoding="utf-8"))
    design, nominal = r["design"], r["bundle"].runs["nominal"]
    page = re.sub(r"<[^>]+>", " ", text)  # visible text
    page = re.sub(r"\s+", " ", page)
    assert str(markupsafe.escape(r["mission"].name)) in text
    for x in design.dv1_rtn_m_s + design.dv2_relative_rtn_m_s + design.dv2_carrier_burn_without_p_rtn_m_s:
        assert fmt_num(x) in page
    app = nominal.probabilities["approach_e2"]
    assert f"{app.count} of {app.samples}" in page
    assert fmt_ci(s["choice"]["configured"]["approach"]) in page
    assert fmt_pct(s["table3"]["best_risk"]["estimate"], SAMPLES) in page
    assert f"|p| = {fmt_num(s['table3']['best_p_m_s'])} m/s" in page
    assert s["table3"]["risk_text"] in page
    statuses = re.findall(r'<tr class="check" data-status="(\w+)"', text)
    assert statuses == [c["status"] for c in s["checks"]]
    for c in s["checks"]:
        if c["waiver"]:
            assert str(markupsafe.escape(c["waiver"])) in text
    vis = nominal.probabilities["visibility_e2"]
    # The paper's comparison and its known differences only for the paper's own mission (issue 22).
    assert (f"This model gives {vis.count} of {vis.samples}" in page) == s["paper_case"]
    assert ('id="differences"' in text) == s["paper_case"] == ('id="paper-comparison"' in text)
    assert 'id="limitations"' in text and 'id="document"' in text
    assert s["document"]["mission_sha256"] in page and s["document"]["command"] in page
    for internal in ("SPEC", "manuscript", "approach_e2", "min_rn_e2_near_zero_ada", "a dlambda", "e~"):
        assert internal not in page, internal  # identifiers only in summary.json, one notation
    parser = _Images()
    parser.feed(text)
    assert parser.scripts == 0
    assert len(parser.srcs) == len(drawn_figures(r["mission"]))
    for src in parser.srcs:
        assert src.startswith("data:image/png;base64,")
    # Links go only to this page's anchors and to the figure, CCSDS and CDM files beside it.
    assert all(link.startswith(("#", "figures/", "ccsds/", "cdm/")) for link in parser.links), parser.links
    for name in ("carrier.opm", "deployed.opm", "nominal.oem"):
        assert f"ccsds/{name}" in parser.links
    assert "http://" not in text and "https://" not in text and "url(" not in text


@pytest.mark.parametrize("example_run", [p for p in EXAMPLES if p.stem == "cubesat_sso"], indirect=True,
                         ids=lambda p: p.stem)
def test_parquet_holds_every_sample(example_run):
    r = example_run
    assert r["parquet"]
    import pyarrow.parquet as pq

    table = pq.read_table(r["out"] / "samples.parquet")
    assert table.num_rows == SAMPLES
    assert table.column_names == ["sample", *ENGINE_FIELDS]  # the p slopes stay with the samples
    assert table.schema.field("ada_e2").metadata[b"unit"] == b"m"
    nominal = r["bundle"].runs["nominal"]
    stride = nominal.subsample_stride
    for field in ("f1", "ada_e2", "adlambda_e24", "min_rn_e2"):
        column = table.column(field).to_numpy()
        np.testing.assert_array_equal(column[::stride], nominal.subsample[field])
    wanted = 1.0 if r["mission"].constraints.configuration == "leading" else -1.0
    assert int(np.count_nonzero(wanted * table.column("ada_e2").to_numpy() > 0)) == \
        nominal.probabilities["approach_e2"].count
    assert not list(r["out"].glob("*.npy")) and not list(r["out"].glob(".*"))


# --- the output folder's life cycle --------------------------------------------------------------

def _fake_report(mission, out_dir, **kwargs):
    (Path(out_dir) / "report.html").write_text("<!DOCTYPE html><title>fake</title>", encoding="utf-8")
    return {}


def _leftovers(parent, name):
    return sorted(p.name for p in parent.iterdir() if p.name.startswith(f".{name}."))


def test_run_refuses_a_non_empty_folder(capsys, tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    (out / "notes.txt").write_text("mine", encoding="utf-8")
    code = main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100"])
    _, err = capsys.readouterr()
    assert code == 2
    assert err == f"safesep: error: --output = {str(out)!r}: must be a new or empty folder (use --force to replace it)\n"
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine"
    assert _leftovers(tmp_path, "report") == []


def test_run_refuses_a_file_in_the_way(capsys, tmp_path):
    out = tmp_path / "report"
    out.write_text("x", encoding="utf-8")
    code = main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100"])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "a folder (a file of that name exists)" in err
    assert out.read_text(encoding="utf-8") == "x"


def test_run_writes_into_an_empty_folder_and_force_replaces_a_full_one(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(safesep.report.run, "run_and_write", _fake_report)
    out = tmp_path / "report"
    out.mkdir()
    assert main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["ccsds", "report.html"]  # ccsds/: issue 11
    (out / "old.txt").write_text("old", encoding="utf-8")
    assert main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100", "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["ccsds", "report.html"]  # the old content is gone
    assert _leftovers(tmp_path, "report") == []
    capsys.readouterr()


@pytest.mark.parametrize("force", [False, True])
def test_a_failed_run_leaves_nothing_behind(tmp_path, monkeypatch, force):
    def broken(mission, out_dir, **kwargs):
        (Path(out_dir) / "report.html").write_text("half", encoding="utf-8")
        raise RuntimeError("disk full")

    monkeypatch.setattr(safesep.report.run, "run_and_write", broken)
    out = tmp_path / "report"
    if force:  # an existing report survives a failed replacement
        out.mkdir()
        (out / "report.html").write_text("previous", encoding="utf-8")
    with pytest.raises(RuntimeError, match="disk full"):
        main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100"] + (["--force"] if force else []))
    if force:
        assert [p.name for p in out.iterdir()] == ["report.html"]
        assert (out / "report.html").read_text(encoding="utf-8") == "previous"
    else:
        assert not out.exists()
    assert _leftovers(tmp_path, "report") == []


def test_an_interrupted_run_leaves_nothing_behind(capsys, tmp_path, monkeypatch):
    def interrupted(mission, out_dir, **kwargs):
        (Path(out_dir) / "figures").mkdir()
        raise KeyboardInterrupt

    monkeypatch.setattr(safesep.report.run, "run_and_write", interrupted)
    out = tmp_path / "report"
    assert main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100"]) == 130
    _, err = capsys.readouterr()
    assert err == "safesep: interrupted\n"
    assert not out.exists() and _leftovers(tmp_path, "report") == []


def test_parquet_without_pyarrow_is_one_line(capsys, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow raises ImportError
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    out = tmp_path / "report"
    code = main(["run", "-o", str(out), "--samples", "2000", "--truth-samples", "100", "--parquet"])
    _, err = capsys.readouterr()
    assert code == 2
    assert err == "safesep: error: --parquet needs pyarrow, which is not installed: pip install 'safesep[parquet]'\n"
    assert not out.exists() and _leftovers(tmp_path, "report") == []


# --- the figures ---------------------------------------------------------------------------------

def test_nominal_trajectory_starts_at_the_carrier_and_is_continuous(design):
    t = figures.nominal_trajectory(design, p_m_s=0.0)
    assert np.max(np.abs(t["r_before"][:, 0])) <= a_micrometre  # released at the carrier
    # Eq. (3) changes the velocity only: the position is continuous across the 2nd impulse.
    assert np.max(np.abs(t["r_before"][:, -1] - t["r_after"][:, 0])) <= a_micrometre
    assert t["u_before"][-1] == design.u2_rad == t["u_after"][0]


def test_nominal_trajectory_after_the_second_maneuver_is_the_aimed_orbit(design):
    """With p = 0 the final orbit is the aimed one: closed (a da = 0), with radial amplitude
    a de_F and cross-track amplitude a di_F around the mean along-track separation a dlambda_F."""
    t = figures.nominal_trajectory(design, p_m_s=0.0, revolutions_after=1.0)
    r = t["r_after"]
    assert np.max(np.abs(r[:, -1] - r[:, 0])) <= a_micrometre  # one revolution later, same place
    assert np.max(np.abs(r[0])) == pytest.approx(design.ade_f_m, abs=sampling_metre)
    assert np.max(np.abs(r[2])) == pytest.approx(design.adi_f_m, abs=sampling_metre)
    assert np.mean(r[1, :-1]) == pytest.approx(design.adlambda_f_m[design.k], abs=sampling_metre)


@pytest.mark.parametrize("configuration", ["leading", "following"])
def test_drift_reduction_leaves_a_drift_away_from_the_carrier(configuration):
    mission = default_mission()
    if configuration == "following":
        mission = load_mission(ROOT / "examples" / "smallsat_following.toml")
    d = design_separation(mission)
    t = figures.nominal_trajectory(d, p_m_s=0.05, revolutions_after=2.0)
    rt = t["r_after"][1]
    away = 1.0 if configuration == "leading" else -1.0
    assert away * (rt[-1] - rt[0]) > 0.0


@pytest.mark.parametrize("configuration", ["leading", "following"])
def test_the_camera_looks_at_the_deployed_satellite(configuration):
    mission = default_mission() if configuration == "leading" else load_mission(ROOT / "examples" / "smallsat_following.toml")
    fig = figures.figure_trajectory(design_separation(mission), mission)
    assert isinstance(fig, Figure)
    ax_rt = fig.axes[1]
    fov = [line for line in ax_rt.get_lines() if line.get_label() == "camera field of view"]
    assert len(fov) == 1
    x, y = fov[0].get_data()
    sign = 1.0 if configuration == "leading" else -1.0
    assert np.all(sign * np.asarray(x) >= 0.0) and np.max(sign * np.asarray(x)) > mission.constraints.adlambda_max_m
    half = math.tan(math.radians(mission.constraints.camera_half_fov_r_deg))
    assert np.asarray(y)[-1] == pytest.approx(half * abs(np.asarray(x)[-1]))


class _FakeResult:
    """A stand-in MonteCarloResult with a given subsample."""

    def __init__(self, sub, samples, stride, p_m_s=0.055):
        from safesep.engine.stats import Probability

        self.subsample, self.samples, self.subsample_stride, self.p_m_s = sub, samples, stride, p_m_s
        self.probabilities = {e: Probability.from_counts(0, samples) for e in EVENTS}


def test_scatter_figures_say_which_samples_they_show(mission, design):
    rng = np.random.default_rng(5)
    many = {f: rng.normal(size=figurestyle.DENSITY_FROM) for f in SAMPLE_FIELDS}
    few = {f: rng.normal(size=50) for f in SAMPLE_FIELDS}
    dense = figures.figure_ade_adi(_FakeResult(many, 100 * figurestyle.DENSITY_FROM, 100), design, mission)
    assert dense.axes[0].get_title().endswith(
        f"every 100th of {100 * figurestyle.DENSITY_FROM} samples ({figurestyle.DENSITY_FROM} shown), hexbin density (log count)")
    assert dense.axes[0].collections and dense.axes[0].collections[0].get_array() is not None  # the hexbin
    sparse = figures.figure_min_rn(_FakeResult(few, 50, 1), mission)
    assert sparse.axes[0].get_title().endswith("all 50 samples, points")
    crossing = figures.figure_tn_crossing(_FakeResult(many, figurestyle.DENSITY_FROM, 1), design, mission)
    assert "small translucent points" in crossing.axes[0].get_title()


def test_figures_survive_degenerate_samples(mission, design):
    """No dispersion at all (every sample the same) or no crossing (NaN): still a figure."""
    flat = {f: np.full(5000, 1.0) for f in SAMPLE_FIELDS}
    flat["tn_crossing"] = np.full(5000, np.nan)
    result = _FakeResult(flat, 5000, 1)
    for fig in (figures.figure_ada_adlambda(result, mission), figures.figure_ade_adi(result, design, mission),
                figures.figure_min_rn(result, mission, 10.0), figures.figure_tn_crossing(result, design, mission)):
        assert isinstance(fig, Figure)
        fig.canvas.draw()
    texts = [t.get_text() for t in figures.figure_tn_crossing(result, design, mission).axes[0].texts]
    assert "no crossing of the T–N plane before the 2nd maneuver" in texts


def test_saved_figures_are_png_and_svg(tmp_path, mission, design):
    fig = figures.figure_trajectory(design, mission)
    data = figurestyle.save_figure(fig, str(tmp_path / "f"))
    assert (tmp_path / "f.png").read_bytes() == data
    w, h = png_size(data)
    assert w == round(figurestyle.FIG_WIDTH_IN * 120)
    assert ET.parse(tmp_path / "f.svg").getroot().tag.endswith("svg")


def _report_like_figures(mission, design):
    """Figures of each kind the report saves: constrained layout with a hexbin density, points,
    and one laid out once by tight_layout (the failure modes' small multiples)."""
    from types import SimpleNamespace

    from safesep.report.failuremodes import figure_separation

    rng = np.random.default_rng(31)
    sub = {f: rng.normal(size=5000) for f in SAMPLE_FIELDS}
    t = np.linspace(0.0, 2.0, 400)
    cases = [SimpleNamespace(case=SimpleNamespace(label=f"mode {k}"), status="safe",
                             series={"t_day": t, "d3_m": 1e3 * (1.0 + t), "rn_m": 300.0 + 200.0 * np.sin(40 * t + k)})
             for k in range(6)]
    return {"fig3": figures.figure_trajectory(design, mission),
            "fig5": figures.figure_ada_adlambda(_FakeResult(sub, 5000, 1), mission),
            "fig9": figures.figure_tn_crossing(_FakeResult(sub, 5000, 1), design, mission),
            "modes": figure_separation(SimpleNamespace(cases=cases, limit_m=150.0))}


def test_figures_drawn_in_two_processes_are_the_bytes_drawn_in_one(tmp_path, mission, design):
    """Issue 31: the report's figures are drawn by the parent and a worker process (pickled
    figures). Two runs give the same bytes; against one process, every PNG is byte for byte the
    same and every SVG too but for its clip-path ids (hashes of clip rectangles whose last bits
    matplotlib's layout takes from what the process drew before); the worker is gone at the end."""
    from safesep.report.figurefiles import FigureFiles

    out = {}
    for run, n in (("one", 1), ("two", 2), ("two again", 2)):
        with FigureFiles(tmp_path / run, processes=n).start() as files:
            pid = files.worker_pid()
            figs = _report_like_figures(mission, design)
            figs["lambda"] = Figure()  # a figure that does not pickle is drawn by the parent
            figs["lambda"].add_subplot().xaxis.set_major_formatter(lambda x, pos: f"{x:.1f} d")
            assert (pid is None) == (n == 1)
            if n == 2:  # the lambda figure sent to the worker: it stays with the parent
                files._split = lambda f: ([s for s in f if s not in ("lambda", "fig3")], ["lambda", "fig3"])
            pngs = files.write(figs)
        out[run] = {p.name: p.read_bytes() for p in sorted((tmp_path / run).iterdir())}
        assert list(pngs) == ["fig3", "fig5", "fig9", "modes", "lambda"]
        assert all(pngs[stem] == out[run][f"{stem}.png"] for stem in pngs)
    assert len(out["two"]) == 10 and out["two"] == out["two again"]

    def ids_out(svg):
        return re.sub(rb"(clip-path=\"url\(#|<clipPath id=\")p[0-9a-f]+", rb"\1p", svg)
    for name, data in out["one"].items():
        assert (data if name.endswith(".png") else ids_out(data)) == \
               (out["two"][name] if name.endswith(".png") else ids_out(out["two"][name])), name
    with pytest.raises(ProcessLookupError):  # the worker was stopped (and reaped) by the context's end
        os.kill(pid, 0)


def test_figures_sent_ahead_are_drawn_by_the_worker_while_the_report_computes(tmp_path, mission, design):
    """Issue 31: the report's own figures, then each section's, go to the worker as soon as they
    are made (FigureFiles.submit) and are drawn while the sections compute; write() draws the others
    here meanwhile and collects them, in the order asked: the PNGs are the one-process bytes, the same files.
    A figure that fails in the share sent ahead fails the writing, after the worker has stopped."""
    from safesep.report.figurefiles import FigureFiles

    figs = _report_like_figures(mission, design)
    with FigureFiles(tmp_path / "one", processes=1) as files:
        one = files.write(figs)
    with FigureFiles(tmp_path / "ahead", processes=2).start() as files:
        files.submit({"fig5": figs["fig5"]})  # the report's own figures, then a section's
        files.submit({"modes": figs["modes"]})
        assert files._ahead == [["fig5"], ["modes"]]
        # the rest drawn here while the worker draws the share sent ahead (no split of the rest)
        files._split = lambda f: pytest.fail("the rest was split although the worker had a share ahead")
        pngs = files.write(figs)
    assert list(pngs) == list(figs) and pngs == one
    assert sorted(p.name for p in (tmp_path / "ahead").iterdir()) == sorted(p.name for p in (tmp_path / "one").iterdir())
    bad = Figure()
    bad.add_subplot().set_title(r"$\frac{$")  # a mathtext error, raised when drawn
    with pytest.raises(ValueError), FigureFiles(tmp_path / "bad", processes=2).start() as files:
        files.submit({"bad": bad})
        pid = files.worker_pid()
        files.write({"bad": bad, "fig3": figs["fig3"]})
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_a_figure_failing_in_the_worker_fails_the_writing_after_the_worker_stops(tmp_path, mission, design):
    """The worker's error is the writer's (raised in the parent), and the writer gives up only
    once the worker has stopped: nothing is written into the folder after the error."""
    from safesep.report.figurefiles import FigureFiles

    figs = _report_like_figures(mission, design)
    bad = Figure()
    bad.add_subplot().set_title(r"$\frac{$")  # a mathtext error, raised when drawn
    figs = {"modes": figs["modes"], "bad": bad}  # the largest to the parent, the bad one to the worker
    with pytest.raises(ValueError), FigureFiles(tmp_path, processes=2).start() as files:
        assert files._split(figs) == (["modes"], ["bad"])
        pid = files.worker_pid()
        files.write(figs)
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["modes.png", "modes.svg"]


def test_parquet_comes_from_the_reports_own_run(tmp_path, monkeypatch):
    """samples.parquet is converted from the per-sample file of the nominal run that made the
    report: the runs are the three cases, each once (the paired comparison at the best p comes
    from the nominal run's own p slopes, no fourth run)."""
    import safesep.engine.montecarlo
    import safesep.studies.pipeline
    import pyarrow.parquet as pq

    calls = []
    real = safesep.engine.montecarlo.run_montecarlo

    def spy(mission=None, **kwargs):
        calls.append((kwargs.get("p_m_s"), kwargs.get("samples_path")))
        return real(mission, **kwargs)
    monkeypatch.setattr(safesep.engine.montecarlo, "run_montecarlo", spy)
    monkeypatch.setattr(safesep.studies.pipeline, "run_montecarlo", spy)
    mission = default_mission()
    out = tmp_path / "rep"
    out.mkdir()
    summary = safesep.report.run.run_and_write(Study.from_mission(mission, samples=3000), out, parquet=True,
                                           truth_samples=TRUTH_SAMPLES)
    with_samples = [p for p, path in calls if path is not None]
    assert len(calls) == 3 and with_samples == [mission.montecarlo.p_m_s]
    assert summary["choice"]["paired"]["p_b_m_s"] == summary["table3"]["best_p_m_s"]
    table = pq.read_table(out / "samples.parquet")
    any_event = (table.column("ada_e2").to_numpy() > 0) | (
        table.column("adlambda_e24").to_numpy() > mission.constraints.evaporation_m)
    assert summary["choice"]["configured"]["risk"]["any_event"]["count"] == int(np.count_nonzero(any_event))
    assert sorted(p.name for p in out.iterdir()) == ["cdm", "figures", "report.html", "samples.parquet", "summary.json"]


def test_every_mission_field_has_one_unit_and_the_inputs_table_shows_it():
    from safesep.mission.schema import Mission, SECTIONS, unit_of

    for section in SECTIONS:
        model = Mission.model_fields[section].annotation
        for key, info in model.model_fields.items():
            assert isinstance(info.json_schema_extra, dict) and "unit" in info.json_schema_extra, (section, key)
            assert "[" not in (info.description or ""), (section, key)  # no unit hidden in the text
    assert unit_of(("drag", "density_kg_m3")) == "kg/m^3" and unit_of(("montecarlo", "e24_hours")) == "h"
    schema = Mission.model_json_schema()
    assert schema["$defs"]["Deployer"]["properties"]["dv_m_s"]["unit"] == "m/s"  # in `safesep schema` too


def test_the_dispersed_release_continues_the_runs_samples(mission, design):
    """Figure 10's sample trajectories continue each sample's own state at E2 and reach, at
    E24, the a da and a dlambda the Monte Carlo computed for it (Eqs. 2, 24-25 applied
    independently here); the design case with f1 = 1 is released at the carrier."""
    from safesep.engine.montecarlo import run_montecarlo

    r = run_montecarlo(mission, samples=2000, seed=4, design=design)
    rows = r.subsample
    ue = design.u2_rad + design.n_rad_s * mission.montecarlo.e24_hours * 3600.0
    picked = figures.worst_samples(rows)
    assert len(picked) == 3
    for label, i in picked.items():
        roe = figures.sample_roe_after_e2(rows, i, design, mission, np.array([design.u2_rad, ue]))
        assert roe[0, 0] == pytest.approx(rows["ada_e2"][i], abs=a_micrometre)
        assert roe[0, 1] == pytest.approx(rows["ada_e24"][i], abs=a_micrometre), label
        assert roe[1, 1] == pytest.approx(rows["adlambda_e24"][i], abs=1e-3), label
    t, _, pos = figures.release_trajectory(design, mission)
    assert t[0] == 0.0 and np.max(np.abs(pos[:, 0])) <= a_micrometre
    fig = figures.figure_dispersed(r, design, mission)
    assert isinstance(fig, Figure) and len(fig.axes) == 2


def test_above_the_per_sample_limit_the_report_says_what_it_left_out(tmp_path, monkeypatch):
    monkeypatch.setattr(safesep.report.run, "PER_SAMPLE_MAX", 1000)
    out = tmp_path / "rep"
    out.mkdir()
    s = safesep.report.run.run_and_write(Study.from_mission(default_mission(), samples=2000), out, truth_samples=100)
    assert s["choice"]["paired"] is None and "any_event" not in s["choice"]["configured"]["risk"]
    assert s["choice"]["configured"]["risk"]["ci95"] is None  # a sum: no interval, and no crash
    page = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", (out / "report.html").read_text(encoding="utf-8")))
    assert "A paired comparison needs every sample's outcome, which this run did not keep" in page
    assert sorted(p.name for p in out.iterdir()) == ["cdm", "figures", "report.html", "summary.json"]


def test_a_section_is_added_by_its_data_and_its_template(tmp_path):
    """Another module's section (say, Fidelity): its data in summary["sections"], its body in
    templates/section_<id>.html; it is numbered, listed in the contents and autoescaped."""
    import jinja2

    from safesep.report.htmlreport import render_html

    out = tmp_path / "rep"
    out.mkdir()
    bundle = run_all(default_mission(), samples=2000)
    summary = safesep.report.run.write_report(bundle, out, sections=False)
    images = {stem: (out / "figures" / f"{stem}.png").read_bytes() for stem in safesep.report.run.make_figures(bundle, summary)}
    summary["sections"] = {"fidelity": {"title": "Fidelity", "worst_m": 12.5, "note": "<b>not bold</b>"}}
    loader = jinja2.DictLoader({"section_fidelity.html": "<p id=\"fid\">worst {{ sec.worst_m|num }} m; {{ sec.note }}</p>"})
    page = render_html(summary, images, extra_loader=loader)
    assert '<h2 id="fidelity">8. Fidelity</h2>' in page and '<a href="#fidelity">Fidelity</a>' in page
    assert '<p id="fid">worst 12.5 m; &lt;b&gt;not bold&lt;/b&gt;</p>' in page
    assert '<h2 id="limitations">9. Limitations</h2>' in page
    assert '<h2 id="differences">10. Known differences from the paper</h2>' in page


# --- the sections of issues 9, 10, 14 and 15 (safesep.report.sections) -------------------------------------

#: Section id -> a phrase its body shows (the section's own number formatted as the page does).
SECTION_IDS = ("fidelity", "horizon", "rare", "design_chart", "failure_modes", "conjunctions")


def test_every_added_section_is_in_the_summary_and_the_page(example_run):
    """Fidelity, safety horizon, rare events and the design chart: data in summary.json, a
    numbered heading and a contents entry, their figures embedded, their sample counts stated."""
    out = example_run["out"]
    s = json.loads((out / "summary.json").read_text())
    page = (out / "report.html").read_text()
    mission = example_run["mission"]
    envelope = ["envelope"] if mission.drag.enabled else []  # with drag, before the solar scenarios (issue 30)
    solar = ["solar"] if mission.solar_scenarios.given else []  # with scenarios (issue 26)
    # the safety case first (issue 21); the operations plan last (issue 33: "not planned" without [operations])
    after = [*envelope, *solar, "operations"]
    assert list(s["sections"]) == ["safety_case", *SECTION_IDS, *after]
    assert s["sections"]["operations"]["planned"] == mission.operations.planned
    sc = s["sections"]["safety_case"]
    assert f'<h2 id="safety_case">8. {markupsafe.escape(sc["title"])}</h2>' in page and 'id="events-table"' in page
    for j, key in enumerate([*SECTION_IDS, *after]):  # numbered in this order, each in the contents
        sec = s["sections"][key]
        assert f'<h2 id="{key}">{9 + j}. {markupsafe.escape(sec["title"])}</h2>' in page
        assert f'<li><a href="#{key}">{markupsafe.escape(sec["title"])}</a></li>' in page
    for key in SECTION_IDS:  # the sections sized from the report's samples
        sec = s["sections"][key]
        assert sec["report_samples"] == SAMPLES and 1 <= sec["section_samples"] <= SAMPLES
    seed = s["runs"]["nominal"]["seed"]
    if envelope:  # each scenario on the truth model's samples (--truth-samples), the verdict's seed, its figure
        env = s["sections"]["envelope"]
        assert env["samples"] == TRUTH_SAMPLES and env["seed"] == seed and env["model"] == "nonlinear"
        assert sorted(r["name"] for r in env["scenarios"]) == sorted(e["name"] for e in s["verdict"]["envelope"])
        assert '<figure id="envelope_schedule">' in page
        assert {"section": env["title"], "short": env["title"].split(":")[0], "samples": TRUTH_SAMPLES,
                "seed": seed} in s["document"]["samples_and_seeds"]
    fid, hor, rare, dc, fm, ca = (s["sections"][k] for k in SECTION_IDS)
    assert fid["samples"] == 200 and [r["component"] for r in fid["table"]] == ["ada", "adlambda", "adex", "adey", "adix", "adiy"]
    assert f"{fmt_num(fid['table'][0]['nominal_e24_nonlinear_m'], 2)}</td>" in page
    assert hor["samples"] == 10_000 and "fewer than the\nreport's 20000" in page
    assert f"{fmt_num(hor['e_vector_rotation_deg_day'], 3)}° a day" in page
    for ev, d in rare["events"].items():  # each event: its estimator and its relative error
        assert d["estimator"] in ("conditional", "importance")
        if "not_reported" in d:  # an estimate the validity check rejects is no number of the report
            assert ev == "contact" and d["estimate"] is None
            assert f"<td>{d['estimator']}</td><td colspan=\"3\">not reported: {d['not_reported']}</td>" in page
            continue
        assert f"<td>{d['estimator']}</td><td class=\"num\">{d['estimate']:.3e}</td>" in page
        assert f"{fmt_num(100 * d['relative_error'], 2)} %" in page
    assert dc["samples"] == SAMPLES and dc["rows"][0]["design"] == "mission"
    if len(dc["rows"]) > 1:  # Table 3 names the optimizer's p with the margin it found
        o, sm = dc["rows"][1], dc["optimized_smallest_margin"]
        assert f"chooses |p| = {fmt_num(o['p_m_s'], 4)} m/s" in page
        assert f"({sm['identifier']}); binding" in page
    # Issue 23: the collision estimate only with its validity check; the failure modes' table.
    chk = rare["collision"]["importance_check"]
    assert set(chk) >= {"valid", "reasons", "replicas", "bound_95"} and markupsafe.escape(rare["collision"]["statement"]) in page
    assert s["failure_modes"] == fm and {r["status"] for r in fm["modes"]} <= {"safe", "unsafe", "formation-lost"}
    for r in fm["modes"]:
        assert f"<td>{markupsafe.escape(r['label'])}</td><td class=\"num\">{fmt_num(r['min_distance_3d_m'], 1)}</td>" in page
    # Issue 32: each close approach's Pc, its method and CARA's 1e-4; one CDM per approach in cdm/.
    assert ca["threshold"] == 1e-4 and len(ca["cdm_files"]) == len(ca["approaches"]) >= 1
    assert all((out / f).is_file() for f in ca["cdm_files"]) and "_cdm_texts" not in ca
    assert "The predicted close approaches of the nominal plan and their Pc (# links" in page
    for stem in ("fidelity_nominal", "fidelity_scatter_e24", "horizon_rn_distance", "rare_min_distance", "design_chart",
                 "failure_modes_separation", "conjunction_pc_scale"):
        assert f'<figure id="{stem}">' in page
        w, _ = png_size((out / "figures" / f"{stem}.png").read_bytes())
        assert w == 1080  # the report's one width, 9 in at 120 dpi


def test_failure_mode_panels_have_one_scale_and_their_labels_on_the_outer_panels():
    """The small multiples of the failure modes (issue 31: limits set on each panel, no shared
    axes): every panel on the same time and distance scale, the time labels on the lowest panel
    of each column (also where the last row is short), the distance labels on the first column."""
    from types import SimpleNamespace

    from safesep.report.failuremodes import SEPARATION_YLIM_M, figure_separation

    t = np.linspace(0.0, 3.0, 200)
    cases = [SimpleNamespace(case=SimpleNamespace(label=f"mode {k}"), status="safe",
                             series={"t_day": t * (1.0 + k / 10), "d3_m": 1e3 + t, "rn_m": 300.0 + t})
             for k in range(6)]
    fig = figure_separation(SimpleNamespace(cases=cases, limit_m=150.0))
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(shown) == 6 and len({ax.get_xlim() for ax in shown}) == 1
    x0, x1 = t[1], 1.5 * t[-1]  # the data of every case (the longest ends last), matplotlib's 5 % margin
    assert shown[0].get_xlim() == pytest.approx((x0 - 0.05 * (x1 - x0), x1 + 0.05 * (x1 - x0)), rel=1e-12)
    assert all(ax.get_ylim() == SEPARATION_YLIM_M for ax in shown)

    def labelled(axis):
        return any(label.get_visible() and label.get_text() for label in axis.get_ticklabels())
    assert [labelled(ax.xaxis) for ax in shown] == [False, False, True, True, True, True]
    assert [labelled(ax.yaxis) for ax in shown] == [True, False, False, False, True, False]
