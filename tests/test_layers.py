"""The package's layers import only downward (docs/architecture.md), and the report computes no science."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "pipeline"
#: bottom to top; a module may import its own layer and the ones below. ``store`` (the run store: runs,
#: keys, entries, memos, the pool) sits below every reader of many runs; ``testing`` (the figure
#: regression's tooling) on top, imported by no other layer (test_nothing_imports_the_test_tooling)
LAYERS = ("core", "model", "sim", "setup", "store", "analysis", "plots", "report", "testing", "cli")


def layer_of(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "pipeline" or len(parts) < 2:
        return None
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else len(LAYERS)  # entry modules: the top


def imports(path: Path) -> list[tuple[int, str]]:
    """Every module ``path`` imports, at any depth (function-local imports included)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.append((node.lineno, node.module))
            out += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return out


MODULES = sorted(p for p in PKG.rglob("*.py") if p.relative_to(PKG).parts[0] in LAYERS)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_only_downward(path):
    own = LAYERS.index(path.relative_to(PKG).parts[0])
    bad = [f"line {n}: {m}" for n, m in imports(path)
           if (lay := layer_of(m)) is not None and lay > own and (m.count(".") >= 1)]
    # "from pipeline.model import plants" names a module of the same package: judge the package
    bad = [b for b in bad if layer_of(b.split(": ")[1]) > own]
    assert not bad, f"{path.relative_to(PKG)} imports upward: " + ", ".join(bad)


def test_nothing_imports_the_test_tooling():
    """pipeline/testing is the tests' (and make baselines'): no other module of the package imports it."""
    bad = [f"{p.relative_to(PKG)} line {n}" for p in PKG.rglob("*.py") if p.relative_to(PKG).parts[0] != "testing"
           for n, m in imports(p) if m == "pipeline.testing" or m.startswith("pipeline.testing.")]
    assert not bad, f"the package imports its test tooling: {bad}"


SCIENCE = ("scipy", "control", "numpy.linalg")


@pytest.mark.parametrize("path", sorted((PKG / "report").rglob("*.py")), ids=lambda p: p.name)
def test_report_computes_no_science(path):
    """The report shows results; eigenvalues, designs and integration live in analysis/ and below."""
    text = path.read_text()
    bad = [m for _, m in imports(path) if m.split(".")[0] in ("scipy", "control") or m.startswith("numpy.linalg")]
    bad += [w for w in ("np.linalg", "solve_ivp", "eigvals") if w in text]
    assert not bad, f"report/{path.name} computes science: {sorted(set(bad))}"


@pytest.mark.parametrize("path", sorted(p for d in ("report", "store", "analysis", "sim", "model", "setup", "core")
                                        for p in (PKG / d).rglob("*.py")), ids=lambda p: str(p.relative_to(PKG)))
def test_matplotlib_only_in_plots(path):
    """Every drawing lives in pipeline/plots/ (and the commands that save figures)."""
    bad = [m for _, m in imports(path) if m.split(".")[0] == "matplotlib"]
    assert not bad, f"{path.relative_to(PKG)} draws: {sorted(set(bad))}"


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    """module -> the package modules it imports, at any depth (function-local imports included):
    ``from pipeline.a import b`` is an edge to ``pipeline.a.b`` if that is a module, else to ``pipeline.a``."""
    paths = {_module_name(p): p for p in PKG.rglob("*.py")}
    graph = {}
    for name, path in paths.items():
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name in paths}
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level and node.module in paths:
                subs = {f"{node.module}.{a.name}" for a in node.names} & paths.keys()
                edges |= subs or {node.module}
                if len(subs) < len(node.names):  # names that are not modules come from the module itself
                    edges.add(node.module)
        graph[name] = edges - {name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_function_local_circle():
    """A circle hidden in function-local imports is one (the check below is not vacuous)."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    tree = ast.parse("def f():\n    from pipeline.sim import compiled\n")
    assert any(isinstance(n, ast.ImportFrom) for n in ast.walk(tree))


def test_no_import_circle():
    """No two modules of the package import each other, directly or through others, at any depth
    (function-local imports included): each can be read without the other."""
    assert not cycles(import_graph()), f"import circles: {cycles(import_graph())}"
