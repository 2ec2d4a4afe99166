"""The package structure (issue 19): packages by concept whose imports only point down, no
import cycle between modules or packages (lazy imports inside functions included), a short
top level, and modules and functions of a readable size (docs/architecture.md)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "src" / "safesep"

#: The layers, bottom first: a module may import its own layer and the layers below it.
#: "base" are the top-level modules every layer may use; "top" the entry points.
LAYERS = ("base", "physics", "mission", "dynamics", "engine", "truth", "conjunction", "studies", "operations", "io",
          "campaign", "report",
          "top")
#: Inside a layer, its sub-packages by the same rule, bottom first ("": the layer's own modules at
#: its top): e.g. the design search may import the acceptance rule, never the other way round.
SUBLAYERS = {
    "studies": ("acceptance", "", "envelopes", "risk", "failures", "design"),
    "io": ("formats", "text", ""),
}
BASE = {"constants", "errors", "status", "__init__"}
TOP = {"api", "cli", "cliparsers", "__main__", "commands", "warmup"}

#: At most this many modules at the top level of the package.
TOP_LEVEL_MAX = 12
#: Lines of a module and of a function, at most (the compiled kernels are exempt: one loop
#: over the samples, which numba compiles as a whole).
MODULE_LINES_MAX = 450
FUNCTION_LINES_MAX = 100
EXEMPT_FUNCTIONS = {"_py_mc_kernel", "_py_mc_kernel_counter"}


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = rel.parts[:-1] if rel.parts[-1] == "__init__" else rel.parts
        yield ".".join(parts), path


MODULES = dict(_modules())


def _layer(module):
    head = module.split(".")[0]
    if head in BASE or module == "":
        return "base"
    if head in TOP:
        return "top"
    return head


def _sublayer(module):
    """The sub-package of ``module`` inside its layer ("" for the layer's own top modules)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in SUBLAYERS.get(parts[0], ()) else ""


def _upward(graph):
    """Every import of ``graph`` that points up: to a higher layer, or inside a layer of
    :data:`SUBLAYERS` to a higher sub-package."""
    order = {name: k for k, name in enumerate(LAYERS)}
    upward = []
    for m, targets in graph.items():
        for t in targets:
            lm, lt = _layer(m), _layer(t)
            assert lm in order and lt in order, (m, t)
            if order[lt] > order[lm]:
                upward.append(f"{m} -> {t}")
            elif lm == lt and lm in SUBLAYERS:
                sub = SUBLAYERS[lm]
                if sub.index(_sublayer(t)) > sub.index(_sublayer(m)):
                    upward.append(f"{m} -> {t}")
    return upward


def _imports(module, path):
    """Every safesep module ``module`` imports, at the top or inside a function."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    here = module.split(".") if module else []
    package = here if is_pkg else here[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
            elif node.module and node.module.split(".")[0] == "safesep":
                base, node_module = [], node.module.split(".", 1)[1] if "." in node.module else ""
                targets = [node_module] if node_module else []
                for alias in node.names:
                    targets.append(".".join(filter(None, (node_module, alias.name))))
                found.update(t for t in targets if t in MODULES)
                continue
            else:
                continue
            mod = ".".join(base + ([node.module] if node.module else []))
            if mod in MODULES:
                found.add(mod)
            for alias in node.names:
                sub = ".".join(filter(None, (mod, alias.name)))
                if sub in MODULES:
                    found.add(sub)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("safesep."):
                    name = alias.name.split(".", 1)[1]
                    if name in MODULES:
                        found.add(name)
    found.discard(module)
    return found


#: The package's face ("", its __init__: the version and the PEP 562 loader of safesep.api)
#: is left out: importing the version from it is no dependency on the modules it serves.
GRAPH = {m: _imports(m, p) - {""} for m, p in MODULES.items() if m}


def _cycles(graph):
    """Strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_scan_sees_lazy_imports(tmp_path):
    """The cycle checks would pass trivially if the scan missed imports inside functions: a file
    whose only imports are in a function body, and a real module's import that is only there."""
    lazy = tmp_path / "lazy.py"
    lazy.write_text("def f():\n    from .engine import montecarlo\n    import safesep.studies.pipeline\n",
                    encoding="utf-8")
    assert _imports("lazy", lazy) >= {"engine.montecarlo", "studies.pipeline"}
    tree = ast.parse(MODULES["commands"].read_text(encoding="utf-8"))
    top = {n.module for n in tree.body if isinstance(n, ast.ImportFrom) and n.module}
    assert "studies.study" not in top and "studies.study" in GRAPH["commands"]  # cmd_run's own import
    assert len(MODULES) > 50


def test_no_import_cycle_between_modules():
    assert _cycles(GRAPH) == []


def test_no_import_cycle_between_packages_and_imports_only_point_down():
    assert _upward(GRAPH) == []
    packages = {}
    for m, targets in GRAPH.items():
        packages.setdefault(_layer(m), set()).update(_layer(t) for t in targets)
    for p in packages:
        packages[p].discard(p)
    assert _cycles(packages) == []


def test_the_layer_check_sees_upward_imports():
    """The check above would pass trivially if it missed an upward import between layers or
    between the sub-packages of a layer; an import down and one inside a sub-package pass."""
    assert _upward({"physics.orbit": {"report.run"}}) == ["physics.orbit -> report.run"]
    assert _upward({"studies.acceptance.verdict": {"studies.design.optimize"},
                    "io.formats.ccsds": {"io.invocation"}}) == [
        "studies.acceptance.verdict -> studies.design.optimize", "io.formats.ccsds -> io.invocation"]
    assert _upward({"studies.design.optimize": {"studies.acceptance.chance", "studies.design.pareto",
                                                "studies.study", "engine.model"},
                    "io.export": {"io.formats.ccsds"}}) == []


def test_every_sub_package_has_its_place():
    """A new sub-package of a layer of :data:`SUBLAYERS` must be placed in its order."""
    for layer, subs in SUBLAYERS.items():
        found = {p.name for p in (ROOT / layer).iterdir() if p.is_dir() and (p / "__init__.py").exists()}
        assert found == set(subs) - {""}, layer


def _redundant_imports(text):
    """Imports inside functions of a name the module already imports at its top: ``[(line, name)]``."""
    tree = ast.parse(text)

    def keys(node):
        if isinstance(node, ast.ImportFrom):
            return [(node.level, node.module, a.name, a.asname) for a in node.names]
        if isinstance(node, ast.Import):
            return [(0, None, a.name, a.asname) for a in node.names]
        return []

    top = {k for node in tree.body for k in keys(node)}
    return sorted({(node.lineno, k[3] or k[2]) for fn in ast.walk(tree)
                   if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
                   for node in ast.walk(fn) for k in keys(node) if k in top})


def test_no_function_imports_what_its_module_has_at_the_top():
    """A function's import of a name its module imports at the top is dead weight (issue 29);
    the check sees one in a file made for it, and none where the names or modules differ."""
    made = ("from .a import x\nimport math\n\ndef f():\n    from .a import x, y\n    from .b import x as z\n"
            "    import math\n")
    assert _redundant_imports(made) == [(5, "x"), (7, "math")]
    found = {m: _redundant_imports(p.read_text(encoding="utf-8")) for m, p in MODULES.items()}
    assert {m: f for m, f in found.items() if f} == {}


def test_a_short_top_level():
    top = [p.name for p in ROOT.glob("*.py")]
    assert len(top) <= TOP_LEVEL_MAX, sorted(top)
    assert {p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").exists()} == set(LAYERS) - {"base", "top"}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_modules_and_functions_of_a_readable_size(module):
    path = MODULES[module]
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= MODULE_LINES_MAX, f"{path.name}: {text.count(chr(10))} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name not in EXEMPT_FUNCTIONS:
            length = node.end_lineno - node.lineno + 1
            assert length <= FUNCTION_LINES_MAX, f"{module}.{node.name}: {length} lines"
