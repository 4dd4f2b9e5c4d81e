"""pipeline.core.patching.replaced: a library internal swapped for a block, restored after, and left
alone where it is missing."""
from __future__ import annotations

import sys
import types

import pytest

from pipeline.core.patching import replaced


@pytest.fixture
def library(monkeypatch):
    class Owner:
        def method(self):
            return "original"

    module = types.ModuleType("fake_library")
    module.Owner = Owner
    monkeypatch.setitem(sys.modules, "fake_library", module)
    return Owner


def test_the_internal_is_replaced_inside_and_restored_after_even_on_an_exception(library):
    original = library.__dict__["method"]
    with replaced("fake_library", "Owner", "method", lambda fn: lambda self: "new " + fn(self)) as done:
        assert done and library().method() == "new original"
    assert library.__dict__["method"] is original
    with pytest.raises(SystemExit):
        with replaced("fake_library", "Owner", "method", lambda fn: lambda self: "new"):
            raise SystemExit(2)  # what a one-line error does inside the block
    assert library.__dict__["method"] is original


@pytest.mark.parametrize("where", [("no_such_library", "Owner", "method"), ("fake_library", "Moved", "method"),
                                   ("fake_library", "Owner", "renamed")])
def test_a_missing_internal_runs_the_block_with_nothing_replaced(library, where):
    original = library.__dict__["method"]
    with replaced(*where, lambda fn: pytest.fail("nothing to replace")) as done:
        assert not done and library().method() == "original"
    assert library.__dict__["method"] is original


#: every library internal the package still replaces (pipeline.core.patching.replaced), or calls where
#: the library has no public way (docs/architecture.md, "Library internals"), and the sha256 (first 16
#: hex digits) of its source under the version constraints.txt pins. A new pinned version that
#: changes one fails here: read the new source, check the replacement still does what it says, and
#: record the new digest (or replace the internal with a public way and drop its line).
INTERNALS = {
    ("hydra._internal.utils", "get_args_parser"): "04b75c232e40bb4e",  # called, not replaced
    # replaced by the test suite only (tests/conftest.py: _conf_files_read_once), not by the package
    ("hydra._internal.config_repository", "ConfigRepository.load_config"): "f89f498120b5f750",
    # read, not replaced: savefig(dpi="figure") takes Figure._original_dpi, which plots/style.py: styled sets
    ("matplotlib.backend_bases", "FigureCanvasBase.print_figure"): "42dfc3e1bb65835c",
    ("numba.np.linalg", "ensure_blas"): "ec3c83c81a9d3c53",
    ("numba.core.caching", "Cache.load_overload"): "ac6e3d6ab0ac1e8e",
    ("numba.core.caching", "IndexDataCacheFile._load_index"): "27048a88ba1d8308",
}


def _source_digest(module: str, name: str) -> str:
    """The digest of ``name``'s definition as the library's file holds it (read from the file, so a
    replacement in force in this process does not count)."""
    import ast
    import hashlib
    import importlib.util

    path = importlib.util.find_spec(module).origin
    text = open(path, encoding="utf-8").read()
    body = ast.parse(text).body
    for part in name.split("."):
        node = next(n for n in body if isinstance(n, (ast.ClassDef, ast.FunctionDef)) and n.name == part)
        body = node.body
    return hashlib.sha256(ast.get_source_segment(text, node).encode()).hexdigest()[:16]


@pytest.mark.parametrize("module, name", sorted(INTERNALS), ids=lambda v: v)
def test_each_internal_is_the_pinned_versions(module, name):
    assert _source_digest(module, name) == INTERNALS[(module, name)], (
        f"{module}.{name} changed with the installed version: check its replacement (docs/architecture.md)")


def test_the_internals_listed_are_the_ones_replaced():
    """Every ``replaced(...)`` in the package names an internal listed above (and so in the docs)."""
    import re
    from pathlib import Path

    pkg = Path(__file__).resolve().parent.parent / "pipeline"
    found = set()
    for p in pkg.rglob("*.py"):
        for module, owner, name in re.findall(r'replaced\("([\w.]+)", "(\w+)", "(\w+)"', p.read_text()):
            # the owner a class of the module, or a submodule (numba.np's linalg: its function ensure_blas)
            found.add((module, f"{owner}.{name}") if owner[0].isupper() else (f"{module}.{owner}", name))
    assert found <= set(INTERNALS), sorted(found - set(INTERNALS))
    # Hydra, its launchers and argparse only through their public ways (docs/architecture.md)
    assert found and not [m for m, _ in found if m.split(".")[0] in ("hydra", "hydra_plugins", "argparse")], found
    assert not [p for p in pkg.rglob("*.py") if "ArgumentParser.error =" in p.read_text()]
    imported = {m for p in pkg.rglob("*.py") for m in re.findall(r"from (hydra\w*\._internal[\w.]*) import", p.read_text())}
    assert imported <= {m for m, _ in INTERNALS}, imported  # an internal called is listed (and pinned) too
    doc = (pkg.parent / "docs" / "architecture.md").read_text()
    assert all(name.split(".")[-1] in doc for _, name in INTERNALS), "docs/architecture.md lists every internal"
