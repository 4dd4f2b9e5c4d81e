"""Writing results without ever leaving a half-written file behind, and reading them back
checked (a damaged file is one ``ValueError`` naming it, never a ``KeyError`` further on)."""
from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np


def _jsonable(obj: Any):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    return obj


def read_summary(path: Path, required: tuple[str, ...] = ()) -> dict:
    """A JSON object with the ``required`` keys, as a command wrote it; else ``ValueError`` naming the file."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError; nested too deep
        raise ValueError(f"{Path(path).name} is unreadable ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{Path(path).name} is not a JSON object")
    missing = [k for k in required if k not in data]
    if missing:
        raise ValueError(f"{Path(path).name} lacks {', '.join(missing)}")
    return data


#: a batch command's summary keys that differ between identical runs (wall seconds): written to
#: ``timing.json`` beside ``summary.json``, so that ``summary.json`` is byte-identical for identical runs
TIMING_FILE = "timing.json"


def write_case_summary(out: Path, summary: dict) -> None:
    """``summary.json`` without its timings, and ``timing.json`` with them (``seconds``, ``verify.seconds``)."""
    plain = {k: v for k, v in summary.items() if k != "seconds"}
    timing = {"seconds": summary.get("seconds")}
    if isinstance(plain.get("verify"), dict):
        plain["verify"] = {k: v for k, v in plain["verify"].items() if k != "seconds"}
        timing["verify_seconds"] = summary["verify"].get("seconds")
    write_json(Path(out) / "summary.json", plain)
    write_json(Path(out) / TIMING_FILE, timing)


def read_case_summary(d: Path, required: tuple[str, ...] = ()) -> dict:
    """:func:`read_summary` of ``d/summary.json`` with ``d/timing.json``'s seconds put back (NaN if it is missing)."""
    summ = read_summary(Path(d) / "summary.json", required)
    timing = {}
    if (Path(d) / TIMING_FILE).is_file():
        try:
            timing = read_summary(Path(d) / TIMING_FILE)
        except ValueError:
            timing = {}
    summ.setdefault("seconds", timing.get("seconds", math.nan))
    if isinstance(summ.get("verify"), dict):
        summ["verify"].setdefault("seconds", timing.get("verify_seconds", math.nan))
    return summ


def read_table(path: Path, columns, rows: int | None = None):
    """A CSV table (pandas) with ``columns`` and, if given, ``rows`` rows; else ``ValueError`` naming the file."""
    import pandas as pd

    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:  # ParserError, EmptyDataError, UnicodeDecodeError
        raise ValueError(f"{Path(path).name} is unreadable ({str(exc).splitlines()[0] if str(exc) else exc})") from None
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"{Path(path).name} lacks column(s) {', '.join(missing)}")
    if rows is not None and len(table) != rows:
        raise ValueError(f"{Path(path).name} has {len(table)} rows, its summary.json says {rows}")
    return table


def writable_dir(path: Path | str, key: str) -> Path:
    """``path`` as a directory a command can make and write into, checked before anything is
    computed (nothing is left behind here): it is a directory, or its nearest existing ancestor is
    one, and a directory can really be made in it (a probe made and removed at once: permission
    bits say nothing for root, nor for ``/proc`` or a read-only mount). Otherwise a
    ``ConfigError`` naming ``key`` (``--out``)."""
    from pipeline.core.validation import ConfigError

    path = Path(path)
    if not str(path).strip():
        raise ConfigError(f"{key}: an empty path names no directory")
    probe = path
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(f"{key}: cannot write to {path}: {probe} is not a directory")
    try:
        os.rmdir(tempfile.mkdtemp(dir=probe, prefix=".probe-"))
    except OSError as exc:
        raise ConfigError(f"{key}: cannot write to {path}: {probe}: {exc.strerror or exc}") from None
    return path


def _umask() -> int:
    """The process's umask, read without changing it where the OS allows (Linux)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore (not thread-safe, but only there)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode a plain ``open(path, "w")`` gives a new file: 0666 less the umask (0644 with 022)."""
    return 0o666 & ~_umask()


@contextlib.contextmanager
def replacing(path: Path | str, suffix: str = ".tmp") -> Iterator[Path]:
    """A unique temporary name beside ``path`` to write to; renamed onto ``path`` when the block
    ends, removed when it raises. The file gets :func:`file_mode`, not the 0600 of
    :func:`tempfile.mkstemp` -- every output file of the project (tables, JSON, figures, GIFs) is
    written through here, so all get the umask's mode (docs/runs.md)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    try:
        os.fchmod(fd, file_mode())
        os.close(fd)
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and an atomic rename (:func:`replacing`)."""
    with replacing(path) as tmp:
        tmp.write_text(text)


def write_failure(root: Path, exc: OSError) -> str:
    """A failed write under ``root`` as the rest of an error line: the file that could not be
    written (not :func:`write_atomic`'s temporary name) and why."""
    name = Path(exc.filename2 or exc.filename or root).name
    if name.startswith(".") and name.endswith(".tmp"):  # write_atomic's .<name>.<random>.tmp
        name = name[1:].rsplit(".", 2)[0]
    return f"cannot write {name} in {root}: {exc.strerror or exc}"


def write_json(path: Path, obj: Any) -> None:
    write_atomic(path, json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n")


def complex_list(values) -> list[dict]:
    """Poles as ``[{"re": .., "im": ..}]`` (JSON has no complex numbers)."""
    return [{"re": float(np.real(v)), "im": float(np.imag(v))} for v in np.atleast_1d(values)]


def write_generated_block(path: Path, begin: str, end: str, block: str, heading: str) -> None:
    """``path`` with the text between the markers ``begin`` and ``end`` replaced by ``block`` (which holds
    both markers), the rest kept; without the markers, ``block`` appended under ``## heading``."""
    path = Path(path)
    text = path.read_text() if path.exists() else ""
    if begin in text and end in text:
        text = text[:text.index(begin)] + block + text[text.index(end) + len(end):]
    else:
        text = (text.rstrip() + "\n\n" if text.strip() else "") + f"## {heading}\n\n" + block + "\n"
    write_atomic(path, text)
