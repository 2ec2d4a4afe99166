"""Shared fixtures: numpy floating-point errors raise instead of warning or passing silently;
Hypothesis profiles: ``default`` (short, for ``make test``) and ``ci`` (longer, derandomized so
that CI is reproducible), chosen by HYPOTHESIS_PROFILE or, without it, by the CI variable."""

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("default", max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=100, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "default"))

from safesep.cli import main
from safesep.mission.design import design_separation
from safesep.mission.files import default_mission

from missionfile import run_exit_status


@pytest.fixture(autouse=True)
def numpy_errors_raise():
    """Every test runs with np.seterr(all="raise"); the previous settings are restored after."""
    old = np.seterr(all="raise")
    try:
        yield
    finally:
        np.seterr(**old)


@pytest.fixture
def mission():
    """The built-in BIROS/AVANTI mission of the paper."""
    return default_mission()


@pytest.fixture
def design(mission):
    """The paper's baseline design (Eqs. 16-17, k = 3)."""
    return design_separation(mission)


@pytest.fixture(scope="session")
def report_for_browser(tmp_path_factory):
    """`safesep run -o DIR --samples 5000` of the built-in mission, once per test run: the
    report.html that tests/test_report_browser.py opens, tests/test_report_print.py prints and
    tests/test_one_answer.py reads. Under pytest-xdist the workers share one run (the first one
    to take the lock makes it, in the run's common temporary folder; read-only for the tests)."""
    import fcntl

    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent  # the folder every worker's basetemp is in
    out = shared / "browser" / "report"
    with open(shared / "browser.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (out / "report.html").exists():
            assert main(["run", "-o", str(out), "--samples", "5000"]) == run_exit_status(out)
    return out / "report.html"


@pytest.fixture
def rng():
    """A fixed-seed generator, fresh in each test."""
    return np.random.default_rng(20150501)


@pytest.fixture
def local_cluster(monkeypatch):
    """Dask's ``LocalCluster`` class for a test, with distributed's GC diagnosis left off.

    Its gc callback (``distributed.gc.GCDiagnosis``) asserts that each full collection's "start"
    and "stop" come in pairs; with the scheduler's threads in the test process a collection can
    break that, and the AssertionError, raised inside a gc callback, reaches pytest as an
    unraisable-exception warning, an error here (seen once in CI, in a test that had passed).
    The diagnosis only logs slow collections; the results do not depend on it.
    """
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr("distributed.scheduler.enable_gc_diagnosis", lambda: None)
    monkeypatch.setattr("distributed.worker.enable_gc_diagnosis", lambda: None)
    return distributed.LocalCluster


#: What each of the slowest scopes costs, in seconds of one worker: the junit times (setup + call +
#: teardown) of a whole run at commit ea5f00c, summed per scope, at load 4 to 18 (the ratios are
#: what count; the run took 74 min 42 s). A scope is what goes to one
#: worker (:func:`scope_of`). Under pytest-xdist the scheduler below hands the scopes out most
#: costly first (longest-processing-time-first), so that both workers finish together; the
#: others follow in collection order.
SCOPE_COST_S = {
    "tests/test_study.py": 755, "report_for_browser": 652, "tests/test_report.py[solar_scenarios]": 471,
    "tests/test_report.py::test_above_the_per_sample_limit_the_report_says_what_it_left_out": 459,
    "tests/test_report.py[tle_carrier]": 388, "tests/test_warmup.py": 388, "tests/test_solar_scenarios.py": 372,
    "tests/test_report.py::test_parquet_comes_from_the_reports_own_run": 360,
    "tests/test_report.py[smallsat_following]": 283, "tests/test_cli_properties.py": 277,
    "tests/test_optimize_confirm.py": 248, "tests/test_report.py[biros_avanti]": 242,
    "tests/test_cli_run.py::test_overlapping_events_give_a_report_and_an_any_event_interval": 241,
    "tests/test_cli_run.py::test_a_file_written_into_the_target_during_the_run_survives[empty-folder]": 240,
    "tests/test_report.py[cubesat_sso]": 215, "tests/test_optimize.py": 213, "tests/test_cli_run.py": 212,
    "tests/test_compiled.py": 201, "tests/test_safety_case.py": 190, "tests/test_shapes.py": 186,
    "tests/test_report.py": 168, "tests/test_rideshare.py": 160, "tests/test_ccsds.py": 148,
    "tests/test_orekit_oracle.py": 147, "tests/test_trade.py": 137, "tests/test_engine.py": 119,
}

#: Tests that are a scope of their own: a whole report run each, in a file whose module fixtures
#: they do not use; with the rest of their file on one worker they would keep it busy while the
#: other one waits at the end.
OWN_SCOPE = ("tests/test_report.py::test_above_the_per_sample_limit_the_report_says_what_it_left_out",
             "tests/test_report.py::test_parquet_comes_from_the_reports_own_run",
             "tests/test_cli_run.py::test_overlapping_events_give_a_report_and_an_any_event_interval",
             "tests/test_cli_run.py::test_a_file_written_into_the_target_during_the_run_survives[empty-folder]")

#: The files whose tests read the session's one browser report (``report_for_browser``): one
#: scope, so that the report is made once and no worker waits on the other's lock meanwhile.
BROWSER_REPORT_FILES = ("tests/test_one_answer.py", "tests/test_report_print.py", "tests/test_report_browser.py")

#: tests/test_report.py's module fixture ``example_run`` is one report per example mission: the
#: tests of one example are a scope (the fixture made once per example, on one worker).
EXAMPLE_STEMS = tuple(p.stem for p in (Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


def scope_of(nodeid):
    """The unit of work that goes to one worker: the test file (as ``--dist loadfile``), except a
    test of :data:`OWN_SCOPE` alone, tests/test_report.py's tests of one example mission together,
    and the files of :data:`BROWSER_REPORT_FILES` together.

    >>> scope_of("tests/test_report.py::test_summary_holds_the_libraries_numbers[cubesat_sso]")
    'tests/test_report.py[cubesat_sso]'
    >>> scope_of("tests/test_report.py::test_run_refuses_a_file_in_the_way")
    'tests/test_report.py'
    >>> scope_of("tests/test_report_print.py::test_no_figure_is_split_across_pages[a4]")
    'report_for_browser'
    """
    path, _, name = nodeid.partition("::")
    if nodeid in OWN_SCOPE:
        return nodeid
    if path in BROWSER_REPORT_FILES:
        return "report_for_browser"
    if path == "tests/test_report.py" and name.endswith("]") and name[name.rindex("[") + 1:-1] in EXAMPLE_STEMS:
        return f"{path}[{name[name.rindex('[') + 1:-1]}]"
    return path


def pytest_collection_modifyitems(session, config, items):
    """The costliest scopes' tests first (in :data:`SCOPE_COST_S`'s order), every scope's own order kept."""
    items.sort(key=lambda item: -SCOPE_COST_S.get(scope_of(item.nodeid), 0.0))  # a stable sort


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """pytest-xdist's ``loadfile`` scheduling over :func:`scope_of`'s scopes, handed out in the
    collection's order (which :func:`pytest_collection_modifyitems` made costliest first).
    xdist's own default (``--loadscope-reorder``) would hand out the files with the most tests
    first, whatever they cost: measured, the costliest files then started last."""
    if config.getvalue("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class CostliestFirst(LoadFileScheduling):
        def _split_scope(self, nodeid):
            return scope_of(nodeid)

    config.option.loadscopereorder = False
    return CostliestFirst(config, log)
