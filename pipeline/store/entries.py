"""A run's entry on disk, ``<cache>/<key>/``: written whole or not at all, verified when read.

``trajectory.npy`` (the float columns, loaded with ``allow_pickle=False``), ``metrics.json``,
``config.json``, ``run.json`` and ``manifest.json`` (column names and dtypes, the sha256 of every
other file). Nothing in the store is unpickled, so a planted file cannot run code. A truncated,
altered or incomplete entry is recomputed with a one-line warning on stderr. Entries are written to
a temporary directory renamed into place: an interrupted report never leaves a half-written entry
and two reports may share one cache (docs/cache.md).
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.core.io import _jsonable
from pipeline.store.keys import FORMAT, PYTHON, code_version
from pipeline.store.runs import RunResult


def warn(line: str) -> None:
    """One line on stderr: how the cache reports an entry it could not trust."""
    print(f"warning: {line}", file=sys.stderr, flush=True)



def error_line(exc: BaseException) -> str:
    """``Type: message``, first line only: how a failed run, task or item is reported."""
    return f"{type(exc).__name__}: {exc}".splitlines()[0]


class CorruptEntry(Exception):
    """A cache entry or memo that is incomplete, truncated, altered or not in the cache's format."""


def file_sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


#: an entry's files besides the trajectory; ``manifest.json`` holds their sha256 and is written last
ENTRY_FILES = ("metrics.json", "config.json", "run.json")
MANIFEST = "manifest.json"


def trajectory_bytes(df: pd.DataFrame) -> tuple[str, bytes, dict]:
    """``(file name, bytes, layout)`` of a trajectory in a format that cannot run code: one
    2-D ``.npy`` when every column has the same numeric dtype (the simulator's float64 columns;
    ~1 ms a run), else an ``.npz`` of one array per column. Column names and dtypes go to the
    manifest (``layout``); reading them back (:func:`trajectory_from`) is bit-exact."""
    if not isinstance(df.index, pd.RangeIndex) or df.index.start != 0 or df.index.step != 1:
        raise TypeError("only a trajectory with the default index can be cached")
    dtypes = [np.dtype(t) for t in df.dtypes]
    if any(t.hasobject for t in dtypes):
        raise TypeError("object columns cannot be cached without pickle")
    layout = {"columns": [str(c) for c in df.columns], "dtypes": [t.str for t in dtypes], "rows": len(df)}
    buf = io.BytesIO()
    if len(set(dtypes)) == 1:
        np.save(buf, df.to_numpy(), allow_pickle=False)
        return "trajectory.npy", buf.getvalue(), layout
    np.savez(buf, **{f"c{i}": df.iloc[:, i].to_numpy() for i in range(df.shape[1])})
    return "trajectory.npz", buf.getvalue(), layout


def trajectory_from(name: str, data: bytes, layout: dict) -> pd.DataFrame:
    """The DataFrame of :func:`trajectory_bytes`; ``ValueError`` if the file does not match its layout."""
    columns, dtypes, rows = layout["columns"], [np.dtype(t) for t in layout["dtypes"]], layout["rows"]
    if name == "trajectory.npy":
        arr = np.load(io.BytesIO(data), allow_pickle=False)
        if arr.shape != (rows, len(columns)) or any(arr.dtype != t for t in dtypes):
            raise ValueError("trajectory does not match its manifest")
        return pd.DataFrame(arr, columns=columns)
    if name == "trajectory.npz":
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            cols = [z[f"c{i}"] for i in range(len(columns))]
        if any(c.shape != (rows,) or c.dtype != t for c, t in zip(cols, dtypes)):
            raise ValueError("trajectory does not match its manifest")
        return pd.DataFrame(dict(zip(columns, cols)), columns=columns)
    raise ValueError(f"unknown trajectory file {name!r}")


def read_entry(cache_dir: Path, key: str) -> tuple[pd.DataFrame, dict, str]:
    """``(trajectory, metrics, digest)`` of the entry ``cache_dir/key``, every file checked
    against ``manifest.json`` (``digest``: the manifest's sha256, i.e. of the entry's whole
    content). Raises :class:`CorruptEntry` (reason in its message) if anything does not match."""
    d = Path(cache_dir) / key
    try:
        raw = (d / MANIFEST).read_bytes()
    except OSError:
        raise CorruptEntry("has no manifest") from None
    try:
        manifest = json.loads(raw)
        files, layout, traj = manifest["files"], manifest["trajectory"], manifest["trajectory"]["file"]
        if manifest.get("format") != FORMAT or manifest.get("key") != key:
            raise CorruptEntry("is not this key's entry")
        if set(files) != {traj, *ENTRY_FILES}:
            raise CorruptEntry("has an incomplete manifest")
    except (ValueError, KeyError, TypeError, AttributeError):
        raise CorruptEntry("has an unreadable manifest") from None
    data = {}
    for name in (traj, "metrics.json"):
        try:
            data[name] = (d / name).read_bytes()
        except OSError:
            raise CorruptEntry(f"is missing {name}") from None
        if file_sha(data[name]) != files[name]:
            raise CorruptEntry(f"failed its checksum ({name})")
    for name in ("config.json", "run.json"):  # small, read only to be checked
        try:
            ok = file_sha((d / name).read_bytes()) == files[name]
        except OSError:
            raise CorruptEntry(f"is missing {name}") from None
        if not ok:
            raise CorruptEntry(f"failed its checksum ({name})")
    try:
        trajectory = trajectory_from(traj, data[traj], layout)
        metrics = json.loads(data["metrics.json"])
    except (ValueError, KeyError, TypeError, OSError) as exc:  # a right checksum over a wrong file
        raise CorruptEntry(f"is unreadable ({error_line(exc)})") from None
    return trajectory, metrics, file_sha(raw)


def discard_entry(cache_dir: Path, key: str) -> None:
    """Move a bad entry out of the way (a rename: atomic, so a concurrent reader sees it or not)
    and delete it."""
    d = Path(cache_dir) / key
    trash = Path(cache_dir) / f".bad-{key[:12]}-{uuid.uuid4().hex[:8]}"
    try:
        os.rename(d, trash)
    except OSError:  # already gone (another report discarded it)
        return
    shutil.rmtree(trash, ignore_errors=True)


def write_entry(cache_dir: Path, key: str, trajectory: pd.DataFrame, metrics: dict, plain: dict,
                run_info: dict) -> None:
    """Store an entry: every file into a fresh temporary directory, ``manifest.json`` (the sha256
    of each) last, then one atomic rename into place. If the key exists already (another report
    or worker wrote it) the existing entry is kept when it verifies, replaced when it does not."""
    final = Path(cache_dir) / key
    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=cache_dir, prefix=f".tmp-{key[:12]}-"))
    try:
        name, data, layout = trajectory_bytes(trajectory)
        (tmp / name).write_bytes(data)
        files = {name: file_sha(data)}
        for fname, obj in (("metrics.json", metrics), ("config.json", plain), ("run.json", run_info)):
            text = json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n"
            (tmp / fname).write_text(text)
            files[fname] = file_sha(text.encode())
        manifest = {"format": FORMAT, "key": key, "trajectory": {"file": name, **layout}, "files": files}
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
        for _attempt in range(2):
            try:
                os.rename(tmp, final)  # atomic; fails if the key is there already
                return
            except OSError:
                try:
                    read_entry(cache_dir, key)
                    break  # a good entry: keep it
                except CorruptEntry:
                    discard_entry(cache_dir, key)
        shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def simulate_entry(plain: dict, key: str, cache_dir: Path) -> tuple[float, str | None]:
    """Simulate ``plain`` and store it under ``cache_dir/key``; returns (seconds, error)."""
    from pipeline.setup.scenario import run_record

    t0 = time.perf_counter()
    try:
        record = run_record(plain)  # the metrics as metrics.json holds them
    except Exception as exc:  # a failed scenario is reported, never cached
        return time.perf_counter() - t0, error_line(exc)
    seconds = time.perf_counter() - t0
    write_entry(Path(cache_dir), key, record.trajectory, record.metrics, plain,
                {"seconds": seconds, "code_version": code_version(), "python": PYTHON})
    return seconds, None


def load_entry(res: RunResult, cache_dir: Path) -> RunResult:
    """Fill ``res`` from its verified entry (raises :class:`CorruptEntry`)."""
    res.trajectory, res.metrics, res.digest = read_entry(cache_dir, res.key)
    return res
