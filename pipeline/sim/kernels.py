"""One compiled kernel per law, plant and actuator: how the engines run the model's own Python functions.

A controller, a plant and an actuator hand the engines plain Python functions
(:class:`~pipeline.model.controllers.base.CompiledLaw`, :class:`~pipeline.model.plants.base.CompiledPlant`,
:class:`~pipeline.model.actuators.CompiledActuator`). :func:`jit_tree` compiles such a function with
every module-level Python function it calls by name (recursively: ``affine_terms`` inside a law or
a plant's derivative), and :func:`specialise` compiles copies of an engine's template functions
whose globals name those compiled functions, so they are compile-time constants of their kernel --
direct calls that numba inlines, no function pointer -- and the engine imports no model module.

numba's disk cache keys a function on its own file and name only, not on its globals: every copy
made here is named after a digest of the source files of the whole tree it calls (:func:`tree_key`),
so an edited law or equation, or an edited function it calls, compiles afresh instead of running old
machine code, and two loops never share a cache entry.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import types
from pathlib import Path

import numba
from numba.core.registry import CPUDispatcher


def _calls(fn: types.FunctionType) -> dict[str, types.FunctionType]:
    """The module-level Python functions ``fn`` names (its globals that are plain functions)."""
    g = fn.__globals__
    return {n: g[n] for n in fn.__code__.co_names
            if isinstance(g.get(n), types.FunctionType) and not isinstance(g.get(n), CPUDispatcher)}


def _tree(fn: types.FunctionType) -> list[types.FunctionType]:
    seen: list = []
    todo = [fn]
    while todo:
        f = todo.pop()
        if f not in seen:
            seen.append(f)
            todo.extend(_calls(f).values())
    return seen


@functools.cache  # a process runs the code it imported: its files are read once
def tree_key(*fns) -> str:
    """A digest of the functions' names and of the source files of everything they call."""
    fns = [f.py_func if isinstance(f, CPUDispatcher) else f for f in fns if f is not None]
    h = hashlib.sha256()
    for f in fns:
        h.update(f"{f.__module__}.{f.__qualname__}\0".encode())
    for path in sorted({Path(inspect.getsourcefile(f)).resolve() for root in fns for f in _tree(root)}):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:12]


def _copy(fn: types.FunctionType, name: str, globals_: dict) -> types.FunctionType:
    f = types.FunctionType(fn.__code__, globals_, name, fn.__defaults__, fn.__closure__)
    f.__qualname__, f.__doc__, f.__module__ = name, fn.__doc__, fn.__module__
    return f


@functools.cache
def jit_tree(fn, key: str, inline: bool):
    """``fn`` compiled (``inline``: into its callers), with the Python functions it calls compiled
    the same way; an already jitted ``fn`` is returned as it is."""
    if isinstance(fn, CPUDispatcher):
        return fn
    g = dict(fn.__globals__)
    for name, callee in _calls(fn).items():
        g[name] = jit_tree(callee, key, inline)
    opts = {"inline": "always"} if inline else {}
    return numba.njit(cache=True, error_model="numpy", **opts)(_copy(fn, f"{fn.__name__}__{key}", g))


def specialise(templates: dict[str, tuple], constants: dict, key: str) -> dict:
    """Compile ``templates`` (name -> ``(python function, jit options[, its own constants])``, callees
    first) as copies named ``<name>__<key>``, each seeing ``constants`` and the copies before it under
    their names."""
    made = dict(constants)
    for name, (fn, opts, *own) in templates.items():
        g = dict(fn.__globals__, **made, **(own[0] if own else {}))
        made[name] = numba.njit(cache=True, error_model="numpy", **opts)(_copy(fn, f"{name}__{key}", g))
    return made


def no_margin(y, p):
    """The singularity margin of a law that has none (:attr:`CompiledLaw.margin` None): never crossed."""
    return 1.0


def no_update(y, xc, r, p):
    """The state derivative of a law without internal state (:attr:`CompiledLaw.update` None)."""
    return 0.0


def with_defaults(fns: tuple) -> tuple:
    """``(output, margin, update, *rest)`` with :func:`no_margin` and :func:`no_update` where the law has none."""
    output, margin, update, *rest = fns
    return (output, margin or no_margin, update or no_update, *rest)
