"""The run store (the report's cache): what a key covers, entries that cannot run code, checksums, concurrency, workers."""
from __future__ import annotations

import json
import multiprocessing
import os
import pickle
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.report import report as rp
from pipeline.store import compose, entries, keys, memo, runs
from pipeline.store.entries import MANIFEST, read_entry
from pipeline.store.memo import memo_json, memo_key
from pipeline.store.pool import Runner
from pipeline.store.runs import scenario_run

RUN = scenario_run("fig09_step_reference", "sim.t_end=0.5")


def _entry(tmp_path) -> tuple[Path, runs.RunResult]:
    res = Runner(tmp_path, n_jobs=1, progress=None).get(RUN)
    assert res.ok and not res.cached
    return tmp_path / res.key, res


def _again(tmp_path, capfd):
    res = Runner(tmp_path, n_jobs=1, progress=None).get(RUN)
    return res, capfd.readouterr().err


# ---------------------------------------------------------------------------- format

@pytest.mark.parametrize("frame", [
    pd.DataFrame({"t": [0.0, 0.1, 0.2], "x": [1e-300, -0.0, np.nan], "F": [np.inf, 2 / 3, -1.5]}),
    pd.DataFrame({"t": [0.0, 0.5], "n": np.array([1, 2], dtype=np.int32), "ok": [True, False],
                  "f32": np.array([0.1, 0.2], dtype=np.float32)}),
])
def test_trajectory_round_trips_bit_exactly(frame):
    name, data, layout = entries.trajectory_bytes(frame)
    back = entries.trajectory_from(name, data, layout)
    pd.testing.assert_frame_equal(back, frame, check_exact=True)
    assert list(back.columns) == list(frame.columns) and list(back.dtypes) == list(frame.dtypes)
    assert all(back[c].to_numpy().tobytes() == frame[c].to_numpy().tobytes() for c in frame)  # -0.0, nan bits


def test_entry_is_npy_and_json_with_a_manifest(tmp_path, capfd):
    d, res = _entry(tmp_path)
    assert sorted(p.name for p in d.iterdir()) == ["config.json", MANIFEST, "metrics.json", "run.json",
                                                   "trajectory.npy"]
    manifest = json.loads((d / MANIFEST).read_text())
    assert manifest["trajectory"]["columns"] == list(res.trajectory.columns)
    again, err = _again(tmp_path, capfd)
    assert again.cached and err == "" and again.digest == res.digest
    pd.testing.assert_frame_equal(again.trajectory, res.trajectory, check_exact=True)


# ---------------------------------------------------------------------------- corruption

def _one_warning(err: str, key: str, reason: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"warning: cache entry {key[:16]}") and reason in lines[0]
    assert lines[0].endswith("recomputed")


def test_truncated_entry_is_recomputed_with_one_warning(tmp_path, capfd):
    d, first = _entry(tmp_path)
    data = (d / "trajectory.npy").read_bytes()
    (d / "trajectory.npy").write_bytes(data[: len(data) // 2])
    again, err = _again(tmp_path, capfd)
    _one_warning(err, first.key, "failed its checksum (trajectory.npy)")
    assert again.ok and not again.cached
    pd.testing.assert_frame_equal(again.trajectory, first.trajectory, check_exact=True)
    read_entry(tmp_path, first.key)  # the entry was written again, and verifies
    assert _again(tmp_path, capfd)[0].cached


@pytest.mark.parametrize("damage", ["manifest_truncated", "manifest_missing", "metrics_missing", "config_changed"])
def test_any_broken_file_is_recomputed(tmp_path, capfd, damage):
    d, first = _entry(tmp_path)
    if damage == "manifest_truncated":
        (d / MANIFEST).write_text((d / MANIFEST).read_text()[:40])
    elif damage == "manifest_missing":
        (d / MANIFEST).unlink()
    elif damage == "metrics_missing":
        (d / "metrics.json").unlink()
    else:
        (d / "config.json").write_text((d / "config.json").read_text().replace("fig09", "fig10"))
    again, err = _again(tmp_path, capfd)
    _one_warning(err, first.key, "")
    assert again.ok and not again.cached


def test_altered_entry_fails_its_checksum_and_its_figure_is_redrawn(tmp_path, capfd, monkeypatch):
    """A valid but altered trajectory is not used; the figure's stamp follows the data."""
    from pipeline.report import registry as reg

    rp.load_items()
    fig = next(f for f in reg.FIGURES if f.id == "fig09")
    item = reg.FigureItem(**{**fig.__dict__, "id": "tiny", "runs": {"simulated": RUN}})
    out = tmp_path / "report"
    with Runner(tmp_path / "cache", n_jobs=1, progress=None) as runner:
        entry = rp.build_figure(rp.Context(runner), item, out)
    assert entry["error"] is None and not entry["cached"]
    stamp = (out / "figures" / "tiny.key").read_text()
    with Runner(tmp_path / "cache", n_jobs=1, progress=None) as runner:
        assert rp.build_figure(rp.Context(runner), item, out)["cached"]  # nothing changed: not redrawn
        key = runner.get(RUN).key
    # a valid npy with other numbers: the checksum catches it, the entry is recomputed
    d = tmp_path / "cache" / key
    arr = np.load(d / "trajectory.npy")
    arr[:, 1] += 1.0
    np.save(d / "trajectory.npy", arr)
    capfd.readouterr()
    with Runner(tmp_path / "cache", n_jobs=1, progress=None) as runner:
        res = runner.get(RUN)
        assert not res.cached and float(res.trajectory["x"].iloc[0]) != float(arr[0, 1])
    assert "failed its checksum (trajectory.npy)" in capfd.readouterr().err
    # an entry whose data changed *consistently* (e.g. a different simulator result under the same
    # key, manifest rewritten): the stamp is keyed on the content, so the figure is redrawn
    manifest = json.loads((d / MANIFEST).read_text())
    arr = np.load(d / "trajectory.npy")
    arr[:, 1] += 0.5
    np.save(d / "trajectory.npy", arr)
    manifest["files"]["trajectory.npy"] = entries.file_sha((d / "trajectory.npy").read_bytes())
    (d / MANIFEST).write_text(json.dumps(manifest))
    with Runner(tmp_path / "cache", n_jobs=1, progress=None) as runner:
        assert runner.get(RUN).cached
        again = rp.build_figure(rp.Context(runner), item, out)
    assert not again["cached"] and (out / "figures" / "tiny.key").read_text() != stamp


class _Bomb:
    """Unpickling this creates the marker file: the proof that a planted pickle was loaded."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def test_planted_pickles_are_never_unpickled(tmp_path, capfd):
    d, first = _entry(tmp_path)
    marker = tmp_path / "UNPICKLED"
    bomb = pickle.dumps(_Bomb(str(marker)))
    # the old entry format's file name, beside the real one
    (d / "trajectory.pkl").write_bytes(bomb)
    assert _again(tmp_path, capfd)[0].cached and not marker.exists()
    # an object-array .npy holding the pickle, with a manifest updated to match it
    obj = np.empty(1, dtype=object)
    obj[0] = _Bomb(str(marker))
    np.save(d / "trajectory.npy", obj, allow_pickle=True)
    manifest = json.loads((d / MANIFEST).read_text())
    manifest["files"]["trajectory.npy"] = entries.file_sha((d / "trajectory.npy").read_bytes())
    (d / MANIFEST).write_text(json.dumps(manifest))
    again, err = _again(tmp_path, capfd)
    assert not marker.exists()
    _one_warning(err, first.key, "unreadable")
    assert again.ok and not again.cached
    # a pickle in place of the memo
    path = memo.memo_path(tmp_path, "probe", {"a": 1})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(bomb)
    assert memo_json(tmp_path, "probe", {"a": 1}, lambda: {"v": 2}) == {"v": 2}
    assert not marker.exists()


# ---------------------------------------------------------------------------- memos

def test_memo_checksum(tmp_path, capfd):
    calls = []

    def compute():
        calls.append(1)
        return {"boundary": 84.0, "grid": [1, 2], "order": {"z": 1, "a": 2}}

    first = memo_json(tmp_path, "k", {"p": 1}, compute)
    assert memo_json(tmp_path, "k", {"p": 1}, compute) == first and len(calls) == 1
    assert list(first["order"]) == ["z", "a"]  # key order is kept
    assert memo.memo_ok(tmp_path, "k", {"p": 1}) and not memo.memo_ok(tmp_path, "k", {"p": 2})
    path = memo.memo_path(tmp_path, "k", {"p": 1})
    capfd.readouterr()
    for damage in (lambda t: t[: len(t) // 2], lambda t: t.replace("84.0", "85.0")):
        path.write_text(damage(path.read_text()))
        assert not memo.memo_ok(tmp_path, "k", {"p": 1})
        assert memo_json(tmp_path, "k", {"p": 1}, compute) == first
        err = capfd.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"warning: cache memo {path.name}") and "recomputed" in err[0]
    assert len(calls) == 3


def _versions(monkeypatch, conf: Path, root: Path):
    monkeypatch.setattr(keys, "CONF_DIR", conf)
    monkeypatch.setattr(keys, "ROOT", root)
    for f in (keys.conf_version, keys.code_version, keys.science_version, keys.report_version):
        f.cache_clear()


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A copy of conf/, pipeline/ and constraints.txt the version hashes are taken over."""
    shutil.copytree(keys.CONF_DIR, tmp_path / "conf")
    shutil.copytree(keys.ROOT / "pipeline", tmp_path / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(keys.ROOT / "constraints.txt", tmp_path)
    _versions(monkeypatch, tmp_path / "conf", tmp_path)
    yield tmp_path
    _versions(monkeypatch, keys.CONF_DIR, keys.ROOT)
    monkeypatch.undo()
    for f in (keys.conf_version, keys.code_version, keys.science_version, keys.report_version):
        f.cache_clear()


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_memo_invalidated_by_conf_change(tree, monkeypatch):
    payload = {"controller": "lqr", "overrides": ["controller=lqr"]}
    before = memo_key("roa", payload)
    code = keys.code_version()
    _edit(tree / "conf" / "plant" / "cart_pendulum.yaml", "5.4", "6.0")  # Beq 5.4 -> 6.0
    _versions(monkeypatch, tree / "conf", tree)
    assert memo_key("roa", payload) != before
    assert keys.code_version() == code  # a run's key holds its resolved config instead (next test)


def test_run_key_covers_conf_defaults(tmp_path):
    runner = Runner(tmp_path, n_jobs=1, progress=None)
    res = runner._prepare(RUN)
    assert res.config["plant"]["params"]["Beq"] == 5.4  # a conf/ default, in the resolved config
    assert runner._prepare(RUN.with_overrides("plant.params.Beq=6.0")).key != res.key


def test_memo_and_run_keys_invalidated_by_code_change(tree, monkeypatch):
    payload = {"base": ["scenario=fig11_release_10deg"], "grid": [1, 2]}
    memo, code, report = memo_key("boundary", payload), keys.code_version(), keys.report_version()
    # the science (the bisection, pipeline/analysis/) invalidates memos, not runs
    _edit(tree / "pipeline" / "analysis" / "stability.py", '"""', '"""edited ')
    _versions(monkeypatch, tree / "conf", tree)
    memo2 = memo_key("boundary", payload)
    assert memo2 != memo and keys.code_version() == code and keys.report_version() == report
    # the report's own science (its claims' rules) invalidates memos too
    _edit(tree / "pipeline" / "report" / "claims.py", '"""', '"""edited ')
    _versions(monkeypatch, tree / "conf", tree)
    assert memo_key("boundary", payload) != memo2 and keys.report_version() != report
    memo2 = memo_key("boundary", payload)
    # pure presentation: memos stay (the figures re-draw: report_version changed)
    report2 = keys.report_version()
    _edit(tree / "pipeline" / "report" / "figures.py", '"""', '"""edited ')
    _versions(monkeypatch, tree / "conf", tree)
    assert memo_key("boundary", payload) == memo2 and keys.report_version() != report2
    # a plot: the figures re-draw, memos and runs stay
    report3 = keys.report_version()
    _edit(tree / "pipeline" / "plots" / "thesis.py", '"""', '"""edited ')
    _versions(monkeypatch, tree / "conf", tree)
    assert memo_key("boundary", payload) == memo2 and keys.report_version() != report3
    assert keys.code_version() == code
    # simulation code: both
    _edit(tree / "pipeline" / "sim" / "simulate.py", '"""', '"""edited ')
    _versions(monkeypatch, tree / "conf", tree)
    assert memo_key("boundary", payload) != memo2 and keys.code_version() != code
    # the pins
    code2 = keys.code_version()
    (tree / "constraints.txt").write_text((tree / "constraints.txt").read_text() + "\n# edited\n")
    _versions(monkeypatch, tree / "conf", tree)
    assert keys.code_version() != code2


def test_keys_hold_the_python_version(monkeypatch):
    payload = {"a": 1}
    before, code = memo_key("k", payload), keys.code_version()
    monkeypatch.setattr(keys, "PYTHON", "cpython-9.9.9")
    for f in (keys.code_version, keys.science_version):
        f.cache_clear()
    try:
        assert memo_key("k", payload) != before and keys.code_version() != code
    finally:
        monkeypatch.undo()
        for f in (keys.code_version, keys.science_version):
            f.cache_clear()


def test_c1_probes_payload_holds_the_probes():
    text = (keys.ROOT / "pipeline" / "report" / "tables.py").read_text()
    call = text[text.index('ctx.memo("c1_probes"'):]
    assert '"probes"' in call[: call.index("lambda")]


def test_corrupt_composition_cache_is_recomputed(tmp_path, capfd):
    Runner(tmp_path, n_jobs=1, progress=None)  # points the composition cache at tmp_path/compose
    compose._PLAIN.table = None
    compose._group_config.cache_clear()
    want = compose.resolved_config(RUN.overrides)
    compose._PLAIN.flush()
    for p in (tmp_path / "compose").iterdir():
        p.write_text(p.read_text()[:-30])  # truncated: a YAML prefix would still parse
    compose._PLAIN.table = None
    compose._group_config.cache_clear()
    capfd.readouterr()
    assert compose.resolved_config(RUN.overrides) == want
    err = capfd.readouterr().err
    assert "failed its checksum; recomputed" in err and all(line.startswith("warning: cache file ")
                                                             for line in err.strip().splitlines())


# ---------------------------------------------------------------------------- concurrency

def _save_many(base, barrier, n):
    import matplotlib.pyplot as plt

    from pipeline.plots.roa import save_figure
    from pipeline.plots.style import save

    barrier.wait()
    for i in range(n):
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, i])
        save(fig, base)
        fig, ax = plt.subplots()
        ax.plot([0, 1], [1, i])
        save_figure(fig, base.with_name("roa_" + base.name))


def test_concurrent_figure_saves_both_succeed(tmp_path):
    ctx = multiprocessing.get_context("fork")
    barrier = ctx.Barrier(2)
    base = tmp_path / "figures" / "fig"
    procs = [ctx.Process(target=_save_many, args=(base, barrier, 8)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
    assert [p.exitcode for p in procs] == [0, 0]
    assert sorted(p.name for p in base.parent.iterdir()) == ["fig.png", "fig.svg", "roa_fig.png", "roa_fig.svg"]


def _runner_get(cache_dir, barrier, q):
    barrier.wait()
    res = Runner(cache_dir, n_jobs=1, progress=None).get(RUN)
    q.put((res.ok, res.digest))


def test_two_runners_into_one_cache_both_succeed(tmp_path):
    ctx = multiprocessing.get_context("fork")
    barrier, q = ctx.Barrier(2), ctx.Queue()
    procs = [ctx.Process(target=_runner_get, args=(tmp_path, barrier, q)) for _ in range(2)]
    for p in procs:
        p.start()
    got = [q.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(30)
    assert [p.exitcode for p in procs] == [0, 0] and got[0] == got[1] and got[0][0]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind


# ---------------------------------------------------------------------------- worker shutdown

PARENT = textwrap.dedent("""
    import sys, threading, time
    from pipeline.store.pool import Runner

    def start():
        runner = Runner(sys.argv[1], n_jobs=2, progress=None)
        for _ in range(2):
            runner.submit(time.sleep, 300)
        while len(runner._pool._processes) < 2:
            time.sleep(0.05)
        print(" ".join(map(str, runner._pool._processes)), flush=True)

    if sys.argv[2] == "thread":  # the pool started from a thread: only the getppid() watch applies
        t = threading.Thread(target=start)
        t.start()
        t.join()
    else:
        start()
    time.sleep(300)
""")


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("where", ["main", "thread"])
def test_workers_die_with_a_killed_parent(tmp_path, where):
    parent = subprocess.Popen([sys.executable, "-c", PARENT, str(tmp_path), where], stdout=subprocess.PIPE,
                              text=True, cwd=keys.ROOT)
    try:
        pids = [int(p) for p in parent.stdout.readline().split()]
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 5
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [p for p in pids if _alive(p)]
    finally:
        parent.kill()
        for p in pids if "pids" in locals() else ():
            if _alive(p):
                os.kill(p, signal.SIGKILL)
