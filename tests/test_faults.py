"""Faults a user's own files and machine bring (docs/runs.md, docs/bad-input.md, docs/cache.md):
a full disk during a run's commit, empty or foreign output paths, malformed scenario files, Hydra's
own errors, worker counts, modes of written files."""
from __future__ import annotations

import errno
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.cli.common import MARKER, STAGING
from tests.conftest import in_process, one_line

ROOT = Path(__file__).resolve().parent.parent
FAST = ["scenario=fig09_step_reference", "sim.t_end=0.5"]
RUN_FILES = {"config.yaml", "overrides.yaml", "trajectory.csv", "metrics.json", MARKER}


def snapshot(d: Path) -> dict[str, bytes]:
    """Every entry of ``d`` (hidden ones too) and the bytes of its files."""
    return {p.name: (p.read_bytes() if p.is_file() else b"<dir>") for p in d.iterdir()}


def enospc(path=None, *_, **__):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), *([str(path)] if path is not None else []))


# -- a full disk during the commit -------------------------------------------------------

def test_a_full_disk_at_run_json_leaves_nothing_and_prints_no_ok(tmp_path, monkeypatch):
    from pipeline.cli import common

    real = common.write_json

    def write_json(path, obj):  # the staged files fit, run.json does not
        if Path(path).name == MARKER:
            enospc(path)
        real(path, obj)

    monkeypatch.setattr(common, "write_json", write_json)
    out = tmp_path / "run3"
    proc = in_process("pipeline.cli.run", *FAST, f"hydra.run.dir={out}")
    one_line(proc, "hydra.run.dir", "run.json", "No space left on device", "nothing written")
    assert "->" not in proc.stdout and " ok" not in proc.stdout  # success is said only after the commit
    assert not out.exists()  # the run made the directory: it goes


def test_overwrite_keeps_the_old_run_until_the_new_one_is_complete(tmp_path, monkeypatch):
    from pipeline.cli import common

    out = tmp_path / "run"
    assert in_process("pipeline.cli.run", *FAST, f"hydra.run.dir={out}").returncode == 0
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    real_json, real_replace = common.write_json, os.replace
    # fail at run.json, and at every rename of the commit in turn: the earlier run survives each
    renames = [None, *range(12)]
    for fail_at in renames:
        calls = []

        def replace(src, dst, *, _fail=fail_at, _calls=calls):
            if not str(src).endswith(".tmp"):  # a rename of the commit, not of a file being written
                _calls.append(1)
                if _fail is not None and len(_calls) == _fail + 1:
                    enospc(dst)
            return real_replace(src, dst)

        def write_json(path, obj, *, _fail=fail_at):
            if _fail is None and Path(path).name == MARKER:
                enospc(path)
            real_json(path, obj)

        monkeypatch.setattr(common, "write_json", write_json)
        monkeypatch.setattr(common.os, "replace", replace)
        proc = in_process("pipeline.cli.run", *FAST, "controller.c1=11", "run.overwrite=true", f"hydra.run.dir={out}")
        monkeypatch.setattr(common.os, "replace", real_replace)
        if proc.returncode == 0:  # this rename index is past the commit's last one
            assert fail_at is not None and fail_at >= 5
            break
        one_line(proc, "hydra.run.dir", "No space left on device")
        assert "->" not in proc.stdout
        assert snapshot(out) == before, fail_at
    else:
        pytest.fail("the commit never completed")
    # and without the fault the new run replaces the old one, the user's file kept
    assert {p.name for p in out.iterdir()} == RUN_FILES | {"notes.txt"}
    assert "controller.c1=11" in json.loads((out / MARKER).read_text())["overrides"]


def test_concurrent_runs_into_one_directory_only_the_committed_one_says_ok(tmp_path):
    out = tmp_path / "shared"
    procs = [subprocess.Popen([sys.executable, "-m", "pipeline.cli.run", *FAST, f"hydra.run.dir={out}"], cwd=ROOT,
                              text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(4)]
    outs = [p.communicate(timeout=400) for p in procs]
    said_ok = [i for i, (o, _) in enumerate(outs) if "-> " in o]
    succeeded = [i for i, p in enumerate(procs) if p.returncode == 0]
    assert said_ok == succeeded and len(succeeded) == 1, outs
    for i, p in enumerate(procs):
        if i not in succeeded:
            assert p.returncode == 2 and outs[i][1].startswith("error: hydra.run.dir"), outs[i]
    assert {p.name for p in out.iterdir() if not p.name.startswith(STAGING)} == RUN_FILES
    assert json.loads((out / MARKER).read_text())["pid"] == procs[succeeded[0]].pid


# -- empty and foreign output paths ------------------------------------------------------

@pytest.mark.parametrize("module,args", [
    ("pipeline.report.__main__", ["--out", ""]),
    ("pipeline.report.__main__", ["--cache", ""]),
    ("pipeline.report.__main__", ["--out", " "]),
    ("pipeline.cli.supply_voltage", ["--out", ""]),
    ("pipeline.cli.sweep", [""]),
    ("pipeline.cli.collect", [""]),
], ids=["report-out", "report-cache", "report-out-blank", "supply-out", "sweep", "collect"])
def test_an_empty_path_is_refused_in_one_line(tmp_path, module, args, monkeypatch):
    monkeypatch.chdir(tmp_path)
    from pipeline.core.arguments import path_arg

    with pytest.raises(Exception, match="empty path"):
        path_arg("")
    main = __import__(module, fromlist=["main"]).main
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    lines = err.getvalue().strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "empty path" in lines[0], lines
    assert list(tmp_path.iterdir()) == []


def _report(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "pipeline.report", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def test_report_out_refuses_a_users_folder_and_an_unusable_path_before_the_build(tmp_path):
    mine = tmp_path / "site"
    mine.mkdir()
    (mine / "index.html").write_text("<p>my page</p>")
    cache = tmp_path / "cache"
    proc = _report("--out", str(mine), "--cache", str(cache))
    one_line(proc, "--out", str(mine), "not empty", "index.html", "--replace-foreign")
    assert (mine / "index.html").read_text() == "<p>my page</p>" and snapshot(mine).keys() == {"index.html"}
    assert not cache.exists()
    for bad in ("/proc/pendulum-report", str(mine / "index.html" / "sub")):
        proc = _report("--out", bad, "--cache", str(cache))
        one_line(proc, "--out", "cannot write")
        assert "report:" not in proc.stdout  # refused before the build
    assert not cache.exists()


def test_report_dir_check_accepts_its_own_report(tmp_path):
    from pipeline.core.validation import ConfigError
    from pipeline.report.__main__ import MARK, check_out

    check_out(tmp_path / "new", False)
    check_out(tmp_path, False)  # empty
    (tmp_path / "index.html").write_text("x")
    with pytest.raises(ConfigError, match="holds no report"):
        check_out(tmp_path, False)
    check_out(tmp_path, True)
    (tmp_path / "report.json").write_text('{"claims": []}')  # not the report's: refused still
    with pytest.raises(ConfigError, match="holds no report"):
        check_out(tmp_path, False)
    (tmp_path / "report.json").write_text('{"environment": {}, "claims": [], "figures": {}}')  # an older build's
    check_out(tmp_path, False)
    (tmp_path / "report.json").unlink()
    (tmp_path / MARK).write_text("")
    check_out(tmp_path, False)


def test_a_full_disk_under_report_out_is_one_line(tmp_path, monkeypatch):
    import pipeline.report.__main__ as rm
    import pipeline.report.report as rr

    monkeypatch.setattr(rr, "build", lambda *a, **k: enospc())
    monkeypatch.setattr(rm.stamp, "up_to_date", lambda *a: False)
    monkeypatch.setattr(rm.stamp, "input_key", lambda: "k")
    proc = in_process("pipeline.report.__main__", "--out", str(tmp_path / "rep"), "--cache", str(tmp_path / "c"))
    one_line(proc, "--out", "No space left on device")


def test_jobs_beyond_the_cores_are_capped_and_said(capsys):
    from pipeline.core.arguments import capped_jobs, usable_cores

    assert capped_jobs(1) == 1 and capsys.readouterr().err == ""
    assert capped_jobs(10 ** 20) == usable_cores()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("note: --jobs") and "digits" in err[0]


# -- malformed scenario files and Hydra's own errors: one line ---------------------------

MALFORMED = {
    "duplicate": ("# @package _global_\nsim:\n  t_end: 1\n  t_end: 2\n", "duplicate key t_end"),
    "tag": ('# @package _global_\nsim: !!python/object/apply:os.system ["touch {canary}"]\n', "constructor"),
    "syntax": ("# @package _global_\nsim: [\n", "line 3"),
}


@pytest.fixture
def malformed(request, tmp_path, monkeypatch):
    """A copy of the package and conf/ with one malformed scenario file (the real conf/ is not
    touched: tests running alongside read it). The commands run from the copy (PYTHONPATH); the
    API in this process reads the copy's conf/ (``CONF_DIR``)."""
    import shutil

    from pipeline.setup import config

    text, words = MALFORMED[request.param]
    name = f"zz_malformed_{request.param}"
    repo = tmp_path / "repo"
    for part in ("pipeline", "conf", "report_templates"):
        shutil.copytree(ROOT / part, repo / part, ignore=shutil.ignore_patterns("__pycache__"))
    for f in ("pyproject.toml", "constraints.txt"):
        shutil.copy(ROOT / f, repo / f)
    (repo / "conf" / "scenario" / f"{name}.yaml").write_text(text.format(canary=tmp_path / "canary"))
    monkeypatch.setattr(config, "CONF_DIR", repo / "conf")
    config.thesis_figures.cache_clear()
    try:
        yield name, words, tmp_path / "canary", repo
    finally:
        config.thesis_figures.cache_clear()


def _from(repo: Path, module: str, *args: str, cwd: Path):
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, env={**os.environ, "PYTHONPATH": str(repo),
                                            "NUMBA_CACHE_DIR": str(cwd / "numba")})


@pytest.mark.parametrize("malformed", list(MALFORMED), indirect=True)
def test_a_malformed_scenario_file_is_one_line_in_run_roa_and_the_api(malformed, tmp_path):
    import pipeline
    from pipeline.setup.config import thesis_figures

    name, words, canary, repo = malformed
    work = tmp_path / "work"
    work.mkdir()
    for module in ("pipeline.cli.run", "pipeline.cli.roa"):
        out = work / module
        one_line(_from(repo, module, f"scenario={name}", f"hydra.run.dir={out}", cwd=work),
                 f"conf/scenario/{name}.yaml", words)
        assert not out.exists()
    with pytest.raises(pipeline.ConfigError, match=f"{name}.yaml"):
        pipeline.run(name)
    # the report reads only the thesis's scenarios (conf/report/thesis.yaml names them), so a user's
    # malformed file beside them does not stop it
    assert name not in thesis_figures().values() and len(thesis_figures()) == 10
    assert not canary.exists()  # the tag ran nothing


@pytest.mark.parametrize("args,words", [
    (["-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=0", "controller.c1=9,10"], ["hydra.launcher.n_jobs=0"]),
    (["-m", "controller.c1=interval(1,2)"], ["controller.c1=interval(1,2)", "sweep type"]),
    (["--shell-completion"], ["--shell-completion"]),
], ids=["n_jobs=0", "interval", "shell-completion"])
def test_hydras_own_errors_are_one_line_and_leave_nothing(tmp_path, args, words):
    sweep = tmp_path / "sweep"
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli.run", *args, *FAST, f"hydra.sweep.dir={sweep}"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    one_line(proc, *words)
    assert not sweep.exists()  # no multirun.yaml left behind
    assert not (tmp_path / "outputs").exists()


# -- the mode of every written file ------------------------------------------------------

@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_figures_gifs_and_heatmaps_get_the_umasks_mode(tmp_path, mask):
    """style.save (report figures), plots.roa.save_figure (ROA heatmaps, robustness distributions)
    and plots.animation.save_gif all write through pipeline.core.io.replacing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipeline.plots.animation import Frames, save_gif
    from pipeline.plots.roa import save_figure
    from pipeline.plots.style import save

    old = os.umask(mask)
    try:
        fig, ax = plt.subplots()
        ax.plot([0, 1])
        written = list(save(fig, tmp_path / "fig").values())
        fig, ax = plt.subplots()
        ax.plot([0, 1])
        save_figure(fig, tmp_path / "heatmap")
        written += [tmp_path / "heatmap.png", tmp_path / "heatmap.svg"]
        fig, ax = plt.subplots()
        (line,) = ax.plot([0, 1], animated=True)
        written.append(save_gif(Frames(fig=fig, artists=(line,), update=lambda k: None, count=2, fps=5,
                                       colors=("#000000", "#ffffff")), tmp_path / "anim.gif"))
    finally:
        os.umask(old)
    assert {p.name: stat.S_IMODE(p.stat().st_mode) for p in written} == {p.name: 0o666 & ~mask for p in written}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)  # no temporary left


def test_roa_heatmap_svg_is_byte_identical_between_saves(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipeline.plots.roa import save_figure

    data = []
    for k in range(2):
        fig, ax = plt.subplots()
        ax.pcolormesh([[0, 1], [1, 0]])
        ax.plot([0, 1], [1, 0], clip_on=True)
        save_figure(fig, tmp_path / f"h{k}")
        data.append((tmp_path / f"h{k}.svg").read_bytes())
    assert data[0] == data[1]
    assert b"<dc:date>" not in data[0]


# -- the compiled engines' cache is executable: only a private one is loaded --------------

SHOW_CACHE = "import pipeline.sim.compiled as c; print(c.CACHE_DIR)"


class _Plant:  # a pickle that, loaded, leaves a file: what a planted numba index could do
    def __init__(self, canary):
        self.canary = canary

    def __reduce__(self):
        return (Path.touch, (Path(self.canary),))


def test_the_numba_cache_is_executable_code(tmp_path):
    """What docs/cache.md says: numba reads its index with pickle, so a planted index runs code."""
    import pickle

    from numba.core.caching import IndexDataCacheFile

    index = IndexDataCacheFile(str(tmp_path), "f", "stamp")
    Path(index._index_path).write_bytes(pickle.dumps(_Plant(tmp_path / "canary")))
    index._load_index()
    assert (tmp_path / "canary").exists()


@pytest.mark.parametrize("mode", [0o777, 0o775, 0o757, 0o700, 0o755], ids=oct)
def test_a_cache_dir_others_can_write_is_not_used(tmp_path, mode):
    from pipeline.sim import compiled

    base = tmp_path / "cache"
    (base / compiled.CACHE_DIR.name).mkdir(parents=True)
    base.chmod(mode)
    done = subprocess.run([sys.executable, "-c", SHOW_CACHE], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path, env={**os.environ, "NUMBA_CACHE_DIR": str(base)})
    assert done.returncode == 0, done.stderr[-2000:]
    used = Path(done.stdout.split()[-1])
    notes = [ln for ln in done.stderr.splitlines() if ln.startswith("note: compiled-code cache not used")]
    if mode & 0o022:
        assert base not in used.parents and used.name == compiled.CACHE_DIR.name
        assert len(notes) == 1 and "writable by others" in notes[0] and str(base) in notes[0], done.stderr
    else:
        assert used == base / compiled.CACHE_DIR.name and notes == []


def test_the_cache_location_outside_a_checkout_is_the_users_cache_dir(tmp_path, monkeypatch):
    from pipeline.core import code_cache

    wheel = tmp_path / "venv" / "lib" / "python3.11" / "site-packages"
    (wheel / "pipeline").mkdir(parents=True)
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert code_cache.default_base(wheel) == tmp_path / "xdg" / "pendulum-repro" / "numba"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    assert code_cache.default_base(wheel) == Path.home() / ".cache" / "pendulum-repro" / "numba"
    assert code_cache.default_base(ROOT) == ROOT / ".cache" / "numba"  # this checkout
    made = code_cache.safe_cache_dir(tmp_path / "fresh" / "key", note=pytest.fail)
    assert made == tmp_path / "fresh" / "key"
    assert stat.S_IMODE(made.stat().st_mode) == stat.S_IMODE(made.parent.stat().st_mode) == 0o700


# -- a killed multirun leaves no process -------------------------------------------------

def _group(pgid: int) -> list[tuple[int, bytes]]:
    """The live processes of process group ``pgid`` (a sweep started in its own session), from /proc."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            cmd = (d / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append((int(d.name), cmd.replace(b"\0", b" ")[:120]))
    return out


def _leaf_dirs(root: Path) -> list[Path]:
    return [d for d in root.rglob("*") if d.is_dir() and not any(c.is_dir() for c in d.iterdir())]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", ["SIGKILL", "SIGTERM"])
def test_killing_a_joblib_multirun_ends_its_workers(tmp_path, sig):
    import signal
    import time

    sweep = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli.robustness", "-m", "robustness.n=400",
                             f"hydra.sweep.dir={sweep}"], cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 240:  # until the launcher's workers are up
            group = _group(proc.pid)
            if sum(b"loky" in c for _, c in group) >= 2:
                break
            assert proc.poll() is None, "the sweep ended before its workers started"
            time.sleep(0.2)
        else:
            pytest.fail(f"no loky workers: {group}")
        # until Hydra has made two jobs' directories (sweep/parameters/<scenario>/<plant>/<actuator>/<controller>,
        # the leaves of the sweep's tree): their workers are at their jobs
        while len(_leaf_dirs(sweep)) < 2 and time.monotonic() - t0 < 240:
            assert proc.poll() is None, "the sweep ended before two of its jobs had started"
            time.sleep(0.2)
        time.sleep(1.0)
        assert proc.poll() is None, "the sweep ended before it was killed: nothing of its workers was tested"
        os.kill(proc.pid, getattr(signal, sig))
        proc.wait(timeout=30)
        t1 = time.monotonic()
        while _group(proc.pid) and time.monotonic() - t1 < 10:
            time.sleep(0.1)
        assert _group(proc.pid) == []
        written = {p.name for p in sweep.rglob("*") if p.is_file()}
        time.sleep(1.0)
        assert {p.name for p in sweep.rglob("*") if p.is_file()} == written  # nothing writes on
    finally:
        for pid, _ in _group(proc.pid):
            with __import__("contextlib").suppress(ProcessLookupError):
                os.kill(pid, 9)


# -- rejected commands leave nothing, and no folder outside the one named -----------------

@pytest.mark.parametrize("module,args,words", [
    ("pipeline.cli.run", [*FAST, "hydra.output_subdir=.hydra"], ["hydra.output_subdir"]),
    ("pipeline.cli.run", [*FAST, "hydra/job_logging=default"], ["hydra/job_logging", "log file"]),
    ("pipeline.cli.roa", ["roa.shards=2", "roa.shard=../../../../../../escaped"], ["roa.shard must be a plain name"]),
    ("pipeline.cli.robustness", ["robustness.study=../../../../../../../escaped"], ["robustness.study must be a plain name"]),
], ids=["output_subdir", "job_logging", "roa.shard", "robustness.study"])
def test_settings_that_would_leave_files_or_escape_are_refused_before_any_directory(tmp_path, module, args, words):
    proc = subprocess.run([sys.executable, "-m", module, *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    one_line(proc, *words)
    assert list(tmp_path.iterdir()) == []  # no outputs/ made, nothing written
    assert not (tmp_path.parent / "escaped").exists() and not Path("/escaped").exists()


def test_a_sweep_job_whose_value_names_a_folder_outside_is_refused_before_any_job(tmp_path):
    sweep = tmp_path / "sweep"
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli.run", "-m", *FAST, f"hydra.sweep.dir={sweep}",
                           "hydra.sweep.subdir=${scenario.name}", "scenario.name=fine,../../escaped"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    one_line(proc, "scenario.name='../../escaped'", "hydra.sweep.subdir")
    assert list(tmp_path.iterdir()) == []


# -- a batch command's whole budget -------------------------------------------------------

@pytest.mark.parametrize("engine,batch_engine", [("batch", "compiled"), ("batch", "numpy"), ("single", "compiled")])
def test_a_batch_stops_at_its_deadline_and_records_the_rest_as_solver_failed(engine, batch_engine):
    import time

    import numpy as np

    from pipeline.analysis.roa import run_starts
    from pipeline.setup.config import compose
    from pipeline.setup.scenario import build_setup
    from pipeline.sim.batch import Runs

    cfg = compose(["scenario=fig11_release_10deg", "controller=io_lyapunov", "sim.t_end=2",
                   f"sim.batch_engine={batch_engine}"])
    setup = build_setup(cfg).setup
    x0 = np.zeros((40, len(setup.plant.state_names)))
    x0[:, setup.plant.index("theta")] = np.linspace(-0.3, 0.3, 40)
    whole, _ = run_starts(setup, Runs(x0), engine, 0.005, 1, False)
    assert whole.attrs["unfinished"] == 0 and set(whole["outcome"]) == {"ok"}
    spent, _ = run_starts(setup, Runs(x0), engine, 0.005, 1, False, deadline=time.monotonic() - 1.0)
    assert spent.attrs["unfinished"] == 40 and set(spent["outcome"]) == {"solver_failed"}
    assert np.allclose(spent["theta_final"], x0[:, setup.plant.index("theta")])  # ended at the start: nothing ran


def test_roa_honours_its_whole_command_budget(tmp_path):
    import time

    out = tmp_path / "roa"
    t0 = time.monotonic()
    proc = in_process("pipeline.cli.roa", "roa.grid.theta.n=301", "roa.grid.theta_dot.n=301", "roa.max_wall_s=0.5",
                      "roa.progress=false", f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert time.monotonic() - t0 < 120
    summary = json.loads((out / "summary.json").read_text())
    assert summary["budget"]["max_wall_s"] == 0.5 and summary["budget"]["unfinished"] > 0
    assert summary["outcomes"]["solver_failed"] > 0  # (the unfinished count holds the line starts too)
    assert "roa.max_wall_s=0.5 s ran out" in proc.stdout
    one_line(in_process("pipeline.cli.roa", "roa.max_wall_s=0", f"hydra.run.dir={tmp_path / 'x'}"), "roa.max_wall_s")


# -- a single run's memory, checked before it runs -----------------------------------------

@pytest.mark.parametrize("scenario", ["fig09_step_reference", "fig13_noise_x_theta_square", "tw_balance_tilt5_zoh",
                                      "tw_push"])
def test_column_count_is_the_trajectorys(scenario):
    from pipeline.setup.config import compose
    from pipeline.setup.scenario import run
    from pipeline.sim.simulate import column_count

    res, _, built = run(compose([f"scenario={scenario}", "sim.t_end=0.2"]))
    assert column_count(built.setup) == len(res.trajectory.columns)


def test_a_run_past_the_memory_budget_is_refused_before_it_runs(tmp_path):
    out = tmp_path / "big"
    proc = in_process("pipeline.cli.run", "scenario=fig09_step_reference", "sim.dt_out=4e-5", "sim.t_end=200",
                      f"hydra.run.dir={out}")
    one_line(proc, "sim.limits.memory", "sim.dt_out=4e-05", "7 columns")
    assert proc.stdout == "" and not out.exists()
    ok = in_process("pipeline.cli.run", *FAST, "sim.limits.memory=1e5", f"hydra.run.dir={out}")  # 51 rows x 7 x 100 B
    assert ok.returncode == 0, ok.stderr
    one_line(in_process("pipeline.cli.run", *FAST, "sim.limits.memory=3e4", f"hydra.run.dir={tmp_path / 'b'}"),
             "sim.limits.memory")


PEAK = """
import sys
from pathlib import Path
from pipeline.cli import run
dt, out = sys.argv[1], sys.argv[2]
for k, args in enumerate((["sim.t_end=1"], ["sim.t_end=100", "sim.dt_out=" + dt])):
    if k:  # after a small run (imports, compiled engine loaded or compiled): the peak from here on
        Path("/proc/self/clear_refs").write_text("5")
    sys.argv = ["pipeline.cli.run", "scenario=fig09_step_reference", *args, f"hydra.run.dir={out}/{k}"]
    assert run.main() == 0
hwm = next(ln for ln in Path("/proc/self/status").read_text().splitlines() if ln.startswith("VmHWM"))
print("PEAK", int(hwm.split()[1]) * 1024)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads and resets the peak in /proc/self")
def test_the_memory_per_trajectory_value_is_within_the_budgets_figure(tmp_path):
    """BYTES_PER_VALUE is what the check multiplies by: a run's peak memory grows by no more than it
    per row and column (measured here from 1e5 to 5e5 rows of the cart's 7 columns)."""
    from pipeline.setup.scenario import BYTES_PER_VALUE

    peaks = {}
    for dt in ("1e-3", "2e-4"):
        done = subprocess.run([sys.executable, "-c", PEAK, dt, str(tmp_path / dt)], capture_output=True, text=True,
                              timeout=300, cwd=ROOT)
        assert done.returncode == 0, done.stderr[-2000:]
        peaks[dt] = int(done.stdout.split("PEAK")[-1])
    per_value = (peaks["2e-4"] - peaks["1e-3"]) / ((500001 - 100001) * 7)
    assert 30 < per_value <= BYTES_PER_VALUE, per_value  # the lower bound: the measurement measures something


# -- notes that say only what was run ------------------------------------------------------

def _metrics(outcome="ok", va=10.0):
    return {"outcome": outcome, "t_event": None, "peak_abs_Va": va, "peak_abs_ia": 1.0, "peak_abs_F_delivered": 1.0,
            "segments": []}


@pytest.mark.parametrize("tol,falls_below,words", [
    (1e308, 0.0, ["holds at 10.00 V", "no lower voltage tried"]),
    (0.5, 0.0, ["no voltage tried fell"]),
    (0.5, 4.0, ["falls at 3."]),
])
def test_the_supply_voltage_note_names_only_voltages_that_ran(tol, falls_below, words):
    from pipeline.analysis.supply_voltage import table_rows

    tried = []

    def evaluate(todo):
        out = []
        for _, _, v in todo:
            tried.append(v)
            out.append(_metrics() if v is None or v >= falls_below else _metrics("fallen"))
        return out

    (row,) = table_rows([("fig09_step_reference", "dc_motor_lqr")], evaluate, tol)
    for w in words:
        assert w in row["note"], row["note"]
    if 0.0 not in tried:
        assert "falls at 0.00" not in row["note"]


def test_the_input_hint_names_kt_only_when_it_is_zero():
    from pipeline.core.validation import ConfigError
    from pipeline.setup.config import compose
    from pipeline.setup.scenario import build_setup

    for override in ("plant.params.R=1e30", "plant.params.g=0", "plant.params.Jpsi=1e29"):
        with pytest.raises(ConfigError) as exc:
            build_setup(compose(["scenario=tw_balance_tilt5", override]))
        assert "Kt" not in str(exc.value), (override, str(exc.value))
    with pytest.raises(ConfigError, match=r"check plant\.params\.Kt=0"):
        build_setup(compose(["scenario=tw_balance_tilt5", "plant.params.Kt=0"]))


def test_identical_roa_runs_write_identical_summaries_and_figures(tmp_path):
    args = ["roa.grid.theta.n=7", "roa.grid.theta_dot.n=5", "roa.line.step=${deg:10}", "sim.t_end=2",
            "roa.progress=false"]
    for k in range(2):
        proc = in_process("pipeline.cli.roa", *args, f"hydra.run.dir={tmp_path / str(k)}")
        assert proc.returncode == 0, proc.stderr
    for name in ("summary.json", "roa.csv", "roa_line.csv", "heatmap.svg", "heatmap.png"):
        assert (tmp_path / "0" / name).read_bytes() == (tmp_path / "1" / name).read_bytes(), name
    timing = json.loads((tmp_path / "0" / "timing.json").read_text())
    assert timing["seconds"] > 0
    from pipeline.core.io import read_case_summary

    assert read_case_summary(tmp_path / "0")["seconds"] == timing["seconds"]  # read back with the summary
