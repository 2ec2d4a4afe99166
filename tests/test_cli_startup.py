"""The light CLI path: the quick subcommands import none of the heavy machinery, and every
subcommand has a handler that resolves (issue 13)."""

import json
import os
import subprocess
import sys

import pytest

from safesep.cli import HANDLERS, build_parser, resolve_handler
from safesep.engine.compiled import aot_module


def aot_built():
    return aot_module() is not None

HEAVY = ("numba", "llvmlite", "matplotlib", "scipy", "jinja2", "distributed", "dask", "heyoka", "skyfield", "sgp4",
         "pymsis", "pyarrow", "pandas", "tqdm",
         "safesep.engine", "safesep.truth", "safesep.report", "safesep.studies.envelopes.horizon",
         "safesep.engine.montecarlo", "safesep.engine.kernel", "safesep.engine.chunks", "safesep.engine.executors", "safesep.report.figures",
         "safesep.report.run")

PROBE = """
import contextlib, io, json, sys
from safesep.cli import main
out = io.StringIO()
try:
    with contextlib.redirect_stdout(out):
        status = main(sys.argv[1:])
except SystemExit as exc:
    status = exc.code
import safesep
print(json.dumps({"status": status, "out": out.getvalue()[:200],
                  "heavy": [m for m in %r if m in sys.modules],
                  "modules": sorted(sys.modules), "version_read": "__version__" in vars(safesep)}))
""" % (HEAVY,)


def _probe(*argv, **extra_env):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p), **extra_env}
    proc = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [("design", "--json"), ("design",), ("schema",), ("--help",), ("--version",),
                                  ("montecarlo", "--help")])
def test_quick_commands_import_no_heavy_module(argv):
    got = _probe(*argv)
    assert got["status"] == 0
    assert got["heavy"] == [], f"safesep {' '.join(argv)} imported {got['heavy']}"


def test_design_json_reads_no_version_and_imports_no_text_machinery():
    # design --json neither parses the package's METADATA (the README: safesep.__version__ is read on
    # first use) nor imports the text output, nor any layer above the design's; design and --version do.
    got = _probe("design", "--json")
    assert got["status"] == 0 and not got["version_read"]
    assert "safesep.io.text.textout" not in got["modules"]
    above = ("engine", "dynamics", "truth", "conjunction", "operations", "campaign", "report")  # design's layers: below
    assert [m for m in got["modules"] if m.split(".")[:2] in [["safesep", a] for a in above]] == []
    text = _probe("design")
    assert text["status"] == 0 and "safesep.io.text.textout" in text["modules"]
    version = _probe("--version")
    assert version["status"] == 0 and version["version_read"] and version["out"].startswith("safesep ")


def test_the_probe_sees_heavy_imports():
    # The same probe on a command that needs the engine reports it: the check above can fail.
    # (SAFESEP_JIT=1: the just-in-time kernel, which imports numba.)
    got = _probe("montecarlo", "--samples", "1024", "--json", SAFESEP_JIT="1")
    assert got["status"] == 0 and "numba" in got["heavy"] and "safesep.engine.kernel" in got["heavy"]


@pytest.mark.skipif(not aot_built(), reason="no ahead-of-time extension (no C compiler at install)")
def test_a_monte_carlo_run_on_the_ahead_of_time_kernel_imports_no_numba():
    got = _probe("montecarlo", "--samples", "100000", "--json", SAFESEP_JIT="0")
    assert got["status"] == 0 and '"samples": 100000' in got["out"]
    assert not {"numba", "llvmlite"} & set(got["heavy"]), got["heavy"]


def test_every_subcommand_has_a_handler_that_resolves():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) == set(HANDLERS)
    for name in HANDLERS:
        assert callable(resolve_handler(name))


def _example_argvs(name):
    """The argument lists of the example lines of ``name`` (cliparsers.EXAMPLES), comments and redirections cut."""
    from safesep.cliparsers import EXAMPLES

    lines = [ln.split("#")[0].split(">")[0].split() for ln in EXAMPLES.get(name, "").splitlines()[1:]]
    return [ln[1:] for ln in lines if ln[:2] == ["safesep", name]]


@pytest.mark.parametrize("name", sorted(HANDLERS))
def test_the_parser_of_one_subcommand_is_that_of_the_whole_parser(name):
    # main() builds only the running subcommand's parser, on parent parsers that every subparser
    # shares: alone (fresh parents) its help and what it parses are those of the whole parser,
    # where the other subparsers took the same parents (none changes them).
    from safesep import cliparsers

    def subparser(parser):
        return next(a for a in parser._actions if a.dest == "command").choices[name]

    def parsed(parser, argv):
        try:
            return vars(parser.parse_args(argv))
        except SystemExit as exc:  # a required option (export -o, trade --vary): the same error
            return exc.code

    for parent in (cliparsers.mission_parent, cliparsers.dynamics_parent, cliparsers.json_parent):
        parent.cache_clear()
    examples = _example_argvs(name) or [[name]]
    one = build_parser(name)
    assert list(next(a for a in one._actions if a.dest == "command").choices) == [name]
    alone = (subparser(one).format_help(), [parsed(one, argv) for argv in examples])
    whole = build_parser()
    assert alone == (subparser(whole).format_help(), [parsed(whole, argv) for argv in examples])


def test_the_program_freezes_what_is_left_before_python_exits():
    # main() as the program (no argv) freezes the objects left (gc.freeze) before Python's exit; an
    # atexit handler still runs after it. Called with an argv (as here, in tests), it freezes nothing.
    code = ("import atexit, contextlib, gc, io, sys\n"
            "from safesep.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    main(['schema'])\n"
            "print('in-process', gc.get_freeze_count())\n"
            "atexit.register(lambda: print('at exit', gc.get_freeze_count() > 0))\n"
            "sys.argv = ['safesep', 'schema']\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    main()\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["in-process 0", "at exit True"]


BLAS_PROBE = """
import contextlib, io, json, sys
from safesep.cli import main
sys.argv = ["safesep", "design", "--json"]
with contextlib.redirect_stdout(io.StringIO()):
    status = main()
from threadpoolctl import threadpool_info
print(json.dumps({"status": status, "blas": [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]}))
"""


@pytest.mark.parametrize("given, expected", [(None, 1), ("2", 2)])
def test_the_program_runs_blas_on_one_thread_unless_the_environment_says_otherwise(given, expected):
    """The program (``main()`` without arguments) sets OPENBLAS_NUM_THREADS to 1 before numpy
    loads its BLAS (the same bits on any number of cores); a value the user gives is kept."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    out = subprocess.run([sys.executable, "-c", BLAS_PROBE], capture_output=True, text=True, env=env, check=True)
    probe = json.loads(out.stdout.strip().splitlines()[-1])
    assert probe["status"] == 0 and probe["blas"] and set(probe["blas"]) == {expected}
