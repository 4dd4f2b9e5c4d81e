"""A computation on top of runs (a bisection, a region of attraction, ...) stored like a run: keyed
on its kind, its full payload and the science it depends on, verified when read (docs/cache.md)."""
from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pipeline.core.io import _jsonable, write_atomic
from pipeline.store.entries import CorruptEntry, error_line, warn
from pipeline.store.keys import FORMAT, science_version, sha


def memo_key(kind: str, payload: Any) -> str:
    """sha256 of a memo's kind, its full payload (canonical JSON) and :func:`science_version`."""
    return sha(json.dumps({"format": FORMAT, "kind": kind, "payload": payload, "science": science_version()},
                           sort_keys=True, default=str))


def memo_path(cache_dir: Path, kind: str, payload: Any) -> Path:
    return Path(cache_dir) / "memo" / f"{kind}-{memo_key(kind, payload)[:24]}.json"


def canonical(value: Any) -> str:
    """The JSON text a memo's checksum is taken over (key order kept: it is part of the value)."""
    return json.dumps(value, allow_nan=False)


def read_memo(path: Path, key: str) -> Any:
    """The value of the memo file ``path`` (``{"key", "sha256", "value", ...}``), checked against
    its key and checksum; :class:`CorruptEntry` if it does not verify."""
    try:
        doc = json.loads(path.read_text())
        value, ok = doc["value"], doc["key"] == key and doc["sha256"] == sha(canonical(doc["value"]))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CorruptEntry(f"is unreadable ({error_line(exc)})") from None
    if not ok:
        raise CorruptEntry("failed its checksum")
    return value


def memo_ok(cache_dir: Path, kind: str, payload: Any) -> bool:
    """Whether the memo is stored and verifies (what a prefetch asks before scheduling its task)."""
    try:
        read_memo(memo_path(cache_dir, kind, payload), memo_key(kind, payload))
        return True
    except CorruptEntry:
        return False


def memo_json(cache_dir: Path, kind: str, payload: Any, compute: Callable[[], Any]) -> Any:
    """A JSON-able computation (e.g. a stability boundary) cached like a run: keyed by
    :func:`memo_key`, stored with its checksum, verified when read; a bad memo is computed
    again with a one-line warning."""
    key = memo_key(kind, payload)
    path = Path(cache_dir) / "memo" / f"{kind}-{key[:24]}.json"
    if path.exists():
        try:
            return read_memo(path, key)
        except CorruptEntry as exc:
            warn(f"cache memo {path.name} {exc}; recomputed")
    value = json.loads(canonical(_jsonable(compute())))  # as JSON gives it back: the same on every read
    doc = {"format": FORMAT, "kind": kind, "key": key, "payload": payload, "sha256": sha(canonical(value)),
           "value": value}
    write_atomic(path, json.dumps(_jsonable(doc), indent=1, default=str, allow_nan=False) + "\n")
    return value
