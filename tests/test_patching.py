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
