"""Checks that turn a bad configuration value into one clear line.

Every check raises :class:`ConfigError` whose message names the full config key
(``plant.params.m``), what was expected and what was given. The entry points
catch it, print it as ``error: ...`` and exit non-zero before anything is written.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np


class ConfigError(ValueError):
    """A configuration value that cannot be used; the message names the key."""


def number(key: str, value: Any) -> float:
    """Return ``value`` as a finite float, or raise naming ``key``."""
    if isinstance(value, bool) or value is None:
        raise ConfigError(f"{key} must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{key} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise ConfigError(f"{key} must be finite, got {value!r}")
    return out


def checked(key: str, value: Any, rule: str | None) -> float:
    """A number that also satisfies ``rule``: ``'positive'``, ``'nonnegative'`` or None."""
    out = number(key, value)
    if rule == "positive" and not out > 0:
        raise ConfigError(f"{key} must be > 0, got {out:g}")
    if rule == "nonnegative" and not out >= 0:
        raise ConfigError(f"{key} must be >= 0, got {out:g}")
    return out


def param_meta(doc: str, unit: str, rule: str | None) -> dict:
    """Field metadata of a physical parameter: what it is, its unit and the rule
    (``positive``/``nonnegative``) :func:`params_from_config` enforces."""
    return {"doc": doc, "unit": unit, "rule": rule}


def params_from_config(cls: type, values: Mapping[str, Any], prefix: str):
    """Build the parameter dataclass ``cls`` from a config mapping.

    Each field's ``metadata["rule"]`` (``positive``/``nonnegative``) is enforced, so
    a non-physical value fails here, naming ``<prefix>.<field>``.
    """
    kwargs = {}
    for field in dataclasses.fields(cls):
        key = f"{prefix}.{field.name}"
        if field.name not in values:  # null is refused below, not read as a default
            if field.default is not dataclasses.MISSING:
                kwargs[field.name] = field.default
                continue
            raise ConfigError(f"{key} is missing")
        kwargs[field.name] = checked(key, values[field.name], field.metadata.get("rule"))
    unknown = set(values) - {f.name for f in dataclasses.fields(cls)}
    if unknown:
        raise ConfigError(f"{prefix} has unknown key(s): {', '.join(sorted(unknown))}")
    return cls(**kwargs)


def weight_matrix(key: str, value: Any, n: int, *, positive_definite: bool = False) -> np.ndarray:
    """A symmetric ``n x n`` weight from a scalar (n=1), a diagonal list or a full matrix."""
    arr = np.atleast_1d(_numeric_array(key, value))
    if arr.ndim == 1:
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise ConfigError(f"{key} must have {n} diagonal entries or be {n}x{n}, got "
                          f"{arr.shape[0] if arr.shape[0] == arr.shape[1] else 'x'.join(map(str, arr.shape))}")
    if not np.allclose(arr, arr.T):
        raise ConfigError(f"{key} must be symmetric")
    smallest = np.linalg.eigvalsh(arr).min()
    if positive_definite and smallest <= 0:
        raise ConfigError(f"{key} must be positive definite (smallest eigenvalue {smallest:g})")
    if smallest < -1e-12 * max(1.0, np.abs(arr).max()):
        raise ConfigError(f"{key} must be positive semidefinite (smallest eigenvalue {smallest:g})")
    return arr


def _has_bool(value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)) or value is None:
        return True
    if isinstance(value, (list, tuple)):
        return any(_has_bool(v) for v in value)
    return False


def _numeric_array(key: str, value: Any) -> np.ndarray:
    if isinstance(value, (str, bytes)) or _has_bool(value):
        raise ConfigError(f"{key} must be a number, a list or a matrix, got {value!r}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{key} must be a number, a list or a matrix of numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{key} must be finite")
    return arr


def matrix(key: str, value: Any, shape: tuple[int, int]) -> np.ndarray:
    """A numeric matrix of exactly ``shape``."""
    arr = _numeric_array(key, value)
    if arr.ndim == 1 and shape[1] == 1:
        arr = arr.reshape(-1, 1)
    if arr.shape != shape:
        raise ConfigError(f"{key} must be {shape[0]}x{shape[1]}, got shape {arr.shape}")
    return arr


def choice(key: str, value: Any, options: Sequence[str]) -> str:
    """One of ``options`` exactly (a string; ``True``/``1`` never match a name)."""
    if not isinstance(value, str) or value not in options:
        raise ConfigError(f"{key} must be one of {', '.join(options)}; got {value!r}")
    return value


def plain_name(key: str, value: Any) -> str:
    """A name that is one path component (``scenario.name`` is the run directory's, in
    ``hydra.run.dir``): a non-empty string without ``/``, ``\\`` or NUL that is not ``.`` or ``..``,
    so a quoted ``"../../x"`` cannot put a run outside ``outputs/runs``."""
    if not isinstance(value, str) or not value.strip() or value in (".", "..") or any(c in value for c in "/\\\0"):
        raise ConfigError(f"{key} must be a plain name (one path component: no '/', '\\', '.' or '..'), got {value!r}")
    return value


def flag(key: str, value: Any) -> bool:
    """A real boolean (YAML/Hydra ``true``/``false``): ``'false'``, ``maybe`` or ``0`` are refused,
    so a quoted ``'false'`` is never read as true."""
    if not isinstance(value, bool):
        hint = " (a string: write true/false unquoted)" if isinstance(value, str) else ""
        raise ConfigError(f"{key} must be true or false, got {value!r}{hint}")
    return value


def mapping(key: str, value: Any, allowed: Sequence[str] | None = None) -> dict:
    """A mapping (None: empty); with ``allowed``, unknown keys are refused."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{key} must be a mapping of key: value, got {value!r}")
    out = dict(value)
    if allowed is not None:
        unknown = set(out) - set(allowed)
        if unknown:
            raise ConfigError(f"{key} has unknown key(s): {', '.join(sorted(map(str, unknown)))}; "
                              f"allowed: {', '.join(allowed)}")
    return out


def integer(key: str, value: Any, minimum: int = 0) -> int:
    """A whole number ``>= minimum`` (``3.0`` is accepted, ``3.5`` and ``true`` are not)."""
    out = number(key, value)
    if out != int(out) or out < minimum:
        kind = " (a non-negative integer)" if minimum == 0 else ""
        raise ConfigError(f"{key} must be an integer >= {minimum}{kind}, got {value!r}")
    return int(out)


def n_jobs(key: str, value: Any) -> int:
    """A worker count as joblib reads it: a whole number >= 1, or negative for "every core but
    |n| - 1" (-1: every core); 0 means nothing and is refused."""
    out = number(key, value)
    if out != int(out) or out == 0:
        raise ConfigError(f"{key} must be an integer >= 1, or -1 for every core; got {value!r}")
    return int(out)


def wall_budget(key: str, value: Any) -> float | None:
    """A wall-clock budget in seconds: a number > 0, or null (none)."""
    if value is None:
        return None
    return checked(key, value, "positive")


def setting(section: Mapping[str, Any] | None, key: str, prefix: str) -> Any:
    """``section[key]``, which ``conf/`` always sets: a missing one is an error naming
    ``<prefix>.<key>`` (code holds no second default to fall back on)."""
    if not section or key not in section:
        raise ConfigError(f"{prefix}.{key} is missing")
    return section[key]
