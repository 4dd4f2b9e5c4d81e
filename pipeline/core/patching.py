"""A library's internal replaced for the length of a block, with a fallback where it is missing.

The pipeline reaches into a few internals of a pinned library (constraints.txt) where its public
API cannot do what the engine needs: numba's, to answer its import-time BLAS probe without
importing scipy.linalg and to read a damaged cache entry as a miss (pipeline/sim/compiled.py).
Each goes through :func:`replaced`, which restores the original on the way out and, where another
version of the library has moved or renamed the internal, runs the block with nothing replaced --
the library then behaves as it always does. Every one is listed in docs/architecture.md ("Library
internals") with the reason no public way does it, and tests/test_patching.py fails when a new
pinned version changes one.
"""
from __future__ import annotations

import contextlib
import importlib
from collections.abc import Callable, Iterator


@contextlib.contextmanager
def replaced(module: str, owner: str, name: str, make: Callable) -> Iterator[bool]:
    """Within the block ``<module>.<owner>.<name>`` (``owner`` a class or a submodule) is
    ``make(original)``; yields whether it was replaced (False: the internal is missing, nothing was
    touched)."""
    try:
        cls = getattr(importlib.import_module(module), owner)
    except (ImportError, AttributeError):
        yield False
        return
    original = cls.__dict__.get(name)
    if original is None:
        yield False
        return
    setattr(cls, name, make(original))
    try:
        yield True
    finally:
        setattr(cls, name, original)
