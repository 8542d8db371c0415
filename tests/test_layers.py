"""strongarm's layers: every import goes down (or stays within its layer), and no module
imports itself back through others -- lazy imports inside functions included."""

from __future__ import annotations

import ast
from pathlib import Path

import strongarm

ROOT = Path(strongarm.__file__).parent

# lowest first; a module may import its own layer and the ones below. Each folder of
# src/strongarm/ is one layer (../shared/design/layout.md); baselines/ and display/ are
# siblings and may not import each other, and so are serve/ and cli/.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("shared", ("errors", "defaults", "progress", "_pool", "_interrupt", "_blas", "_native",
                "_deadline")),
    ("model", ("model",)),
    ("nlp", ("nlp",)),
    ("files", ("files",)),
    ("certify", ("certify",)),
    ("baselines", ("baselines",)),
    ("display", ("display",)),
    ("paths", ("paths",)),
    ("planning", ("planning",)),
    ("questions", ("questions",)),
    ("analysis", ("analysis",)),
    ("serve", ("serve",)),  # the planning service: beside cli/, neither imports the other
    ("cli", ("cli",)),
]
SIBLINGS = {frozenset({"baselines", "display"}), frozenset({"serve", "cli"})}
SHARED_TOP = {"__init__.py", "py.typed", "errors.py", "defaults.py", "progress.py", "_pool.py",
              "_interrupt.py", "_blas.py", "_native.py", "_deadline.py"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        out[".".join(["strongarm", *parts])] = path
    return out


def _layer(module: str) -> int:
    name = module.split(".")[1] if module.count(".") else ""
    for k, (_, members) in enumerate(LAYERS):
        if name in members:
            return k
    raise AssertionError(f"module {module} is in no layer: add it to LAYERS")


def _imports(module: str, path: Path, known: set[str]) -> set[str]:
    """strongarm modules that ``module`` imports anywhere in its text."""
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("strongarm")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith("strongarm"):
                target = node.module
            else:
                continue
            for a in node.names:  # "from . import x": x may be a module
                sub = f"{target}.{a.name}"
                found.add(sub if sub in known else target)
    return {m for m in found if m in known and m != module}


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    return {m: _imports(m, p, known) for m, p in mods.items()}


def test_every_module_has_a_layer():
    for m in _modules():
        if m != "strongarm":
            _layer(m)


def test_no_upward_import():
    bad = []
    for m, deps in _graph().items():
        if m == "strongarm":  # the public front door may name anything (lazily)
            continue
        for d in deps:
            pair = frozenset({LAYERS[_layer(m)][0], LAYERS[_layer(d)][0]}) \
                if d != "strongarm" else None
            if d != "strongarm" and (_layer(d) > _layer(m) or pair in SIBLINGS):
                bad.append(f"{m} ({LAYERS[_layer(m)][0]}) imports {d} "
                           f"({LAYERS[_layer(d)][0]})")
            if d == "strongarm":
                bad.append(f"{m} imports the package front door")
    assert not bad, "\n".join(sorted(bad))


def test_no_import_cycle():
    graph = {m: {d for d in deps if d != "strongarm"} for m, deps in _graph().items()
             if m != "strongarm"}
    # a package's __init__ importing its own submodules is not a cycle of modules
    for m, deps in graph.items():
        graph[m] = {d for d in deps if not d.startswith(m + ".")}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state:
                cycle = visit(d)
                if cycle:
                    return cycle
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            cycle = visit(m)
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_layer_test_sees_lazy_imports():
    # planner imports multistart inside a function: the graph must contain it
    assert "strongarm.planning.multistart" in _graph()["strongarm.planning.planner"]


def test_certify_and_paths_are_rooms_of_their_own():
    # the independent checks sit below everything that produces a plan (issue 39)
    order = [name for name, _ in LAYERS]
    assert order.index("certify") < order.index("baselines") < order.index("paths")
    assert order.index("files") < order.index("certify")
    assert order.index("paths") < order.index("planning")


def _public_api() -> dict[str, tuple[str, str]]:
    return dict(strongarm._API)


def test_cli_defines_nothing_the_package_exports():
    # the command line only parses, formats and calls: every public name lives below it
    bad = [f"{name} from {mod}" for name, (mod, _) in _public_api().items()
           if mod.split(".")[0] == "cli"]
    assert not bad, ", ".join(bad)


def test_cli_imports_no_private_name():
    bad = []
    for path in (ROOT / "cli").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level >= 2 or (
                    isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                        "strongarm.") and not (node.module or "").startswith("strongarm.cli")):
                for a in node.names:
                    if a.name.startswith("_"):
                        bad.append(f"{path.name}: {node.module}.{a.name}")
    assert not bad, "\n".join(bad)


# --------------------------------------------------------------------------- sizes
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80  # of code, the docstring not counted
LONG_REASON = "Long because"  # a docstring that says why a function is one piece


def _code_lines(node: ast.FunctionDef) -> int:
    body = node.body
    doc = (isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
           and isinstance(body[0].value.value, str))
    start = (body[1].lineno if len(body) > 1 else body[0].end_lineno) if doc else body[0].lineno
    return node.end_lineno - start + 1


def test_no_module_is_over_600_lines():
    # one file, one job (issue 39): there are no vendored Python modules to except
    big = [f"{p.relative_to(ROOT)}: {n}" for p in ROOT.rglob("*.py")
           if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    assert not big, "\n".join(sorted(big))


def test_no_function_is_over_80_lines_without_a_reason():
    long = []
    for path in ROOT.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _code_lines(node)
                if n > MAX_FUNCTION_LINES and LONG_REASON not in (ast.get_docstring(node) or ""):
                    long.append(f"{path.relative_to(ROOT)}: {node.name} ({n} lines)")
    assert not long, "\n".join(sorted(long))
