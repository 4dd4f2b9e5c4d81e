"""The report's build stamp: a ``python -m pipeline.report`` whose inputs did not change rebuilds nothing.

After a build without failures, ``<out>/.build-stamp.json`` records

- ``key``: sha256 over every input the report's content depends on, taken *before* that build
  started (:func:`input_key`): the files of ``pipeline/`` (every ``.py``), ``conf/`` and
  ``report_templates/``, ``constraints.txt`` and ``pyproject.toml``, the installed distributions (name and version
  of each), the interpreter and platform, and the git revision, branch and dirty flag the
  provenance section states;
- ``files``: the sha256 of every file the build left under ``<out>``;
- ``sha256``: over the two above, so a damaged stamp is detected.

The next build recomputes the key and re-hashes the files; when both match, the report is
what a fresh build would write and nothing is composed, simulated or rendered. A changed input,
a missing, added or altered output file, or a damaged stamp means a full build (a damaged stamp
with one warning line). Standard library only: the check runs before numpy, pandas or Hydra are
imported. See ``docs/cache.md``.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STAMP = ".build-stamp.json"
#: the stamp's layout (part of the key)
FORMAT = "1"
#: directories under ROOT whose files the report's content depends on
INPUT_DIRS = ("pipeline", "conf", "report_templates")
#: single files under ROOT (docs/performance.md, which the provenance page links, is not read)
INPUT_FILES = ("constraints.txt", "pyproject.toml")


def _files(top: Path):
    for dirpath, dirnames, filenames in os.walk(top):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__" and not d.startswith("."))
        for name in sorted(filenames):
            if not name.startswith(".") and not name.endswith((".pyc", ".pyo")):
                yield Path(dirpath) / name


def _file_sha(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def git(*args: str) -> str | None:
    """``git <args>``'s output in the project's checkout, None outside one (the provenance
    section states the same revision this key covers). An installed wheel is no checkout, even in
    a virtual environment inside some git repository (``pipeline.setup.config.CHECKOUT``'s test)."""
    if not ((ROOT / "pyproject.toml").is_file() and (ROOT / "conf").is_dir()):
        return None
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _distributions() -> list[str]:
    """``<name>-<version>`` of every installed distribution (their metadata directory names)."""
    found = set()
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        found.update(n for n in names if n.endswith((".dist-info", ".egg-info")))
    return sorted(found)


def input_key() -> str:
    """sha256 over everything the report's content depends on (see the module docstring)."""
    h = hashlib.sha256(f"{FORMAT}\0{sys.version}\0{platform.platform()}\0".encode())
    paths = [p for d in INPUT_DIRS for p in _files(ROOT / d)] + [ROOT / f for f in INPUT_FILES]
    for p in paths:
        if p.is_file():
            h.update(str(p.relative_to(ROOT)).encode() + b"\0" + p.read_bytes() + b"\0")
    h.update("\n".join(_distributions()).encode() + b"\0")
    status = git("status", "--porcelain", "--untracked-files=no")
    h.update(json.dumps([git("rev-parse", "HEAD"), git("rev-parse", "--abbrev-ref", "HEAD"),
                         None if status is None else bool(status)]).encode())
    return h.hexdigest()


def output_files(out: Path) -> dict[str, str]:
    """sha256 of every file under ``out`` but the stamp, by relative path."""
    out = Path(out)
    return {p.relative_to(out).as_posix(): _file_sha(p) for p in _files(out)}


def _seal(key: str, files: dict[str, str]) -> str:
    return hashlib.sha256(json.dumps({"key": key, "files": files}, sort_keys=True).encode()).hexdigest()


def up_to_date(out: Path, key: str) -> bool:
    """True if ``out`` holds a build stamped with ``key`` whose files are all as that build left them."""
    path = Path(out) / STAMP
    if not path.is_file():
        return False
    try:
        doc = json.loads(path.read_text())
        stamped, files = doc["key"], doc["files"]
        if doc["sha256"] != _seal(stamped, files):
            raise ValueError("failed its checksum")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"warning: build stamp {path} unreadable ({type(exc).__name__}: {exc}); rebuilt", file=sys.stderr)
        return False
    return stamped == key and output_files(out) == files


def clear(out: Path) -> None:
    """Remove the stamp (before a build: an interrupted build leaves no stamp behind)."""
    (Path(out) / STAMP).unlink(missing_ok=True)


def write(out: Path, key: str) -> None:
    """Stamp the build now in ``out`` with the input ``key`` taken before it started."""
    from pipeline.core.io import write_json

    files = output_files(out)
    write_json(Path(out) / STAMP, {"format": FORMAT, "key": key, "files": files, "sha256": _seal(key, files)})
