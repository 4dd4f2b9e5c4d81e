"""Runs never lost or mixed (docs/runs.md): unique directories, no overwrite, complete or absent,
one line for every failure, a multirun that runs every valid job."""
from __future__ import annotations

import json
import os
import re
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from pipeline.analysis.sweep import collect
from pipeline.cli.common import MARKER, STAGING, run_stamp
from pipeline.core.io import write_atomic
from tests.conftest import in_process, one_line, terminal_sigint

ROOT = Path(__file__).resolve().parent.parent
# (4.19), no LQR design: a run process that does not import python-control (CONCURRENT of them below)
FAST = ["scenario=fig09_step_reference", "sim.t_end=0.5"]
RUN_FILES = {"config.yaml", "overrides.yaml", "trajectory.csv", "metrics.json", MARKER}


def _umask(mask):
    return lambda: os.umask(mask)


def cli(module: str, *args: str, cwd=ROOT, env=None, timeout=240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})}, preexec_fn=_umask(0o022))


def crashing(tmp_path: Path, body: str, *args: str, env=None) -> subprocess.CompletedProcess:
    """``python -m pipeline.run <args>`` with ``body`` patched in first: an unforeseen failure."""
    script = tmp_path / "crash.py"
    script.write_text(textwrap.dedent(body) + textwrap.dedent(f"""
        sys.argv = ["pipeline.cli.run", *{list(args)!r}]
        r.main()
        """))
    return subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, timeout=240,
                          env={**os.environ, **(env or {})})


def visible(d: Path) -> set[str]:
    return {p.name for p in d.iterdir() if not p.name.startswith(STAGING)}


# -- unique default directories ----------------------------------------------------------

def test_run_stamp_is_microseconds_and_pid_fixed_per_process():
    stamp = run_stamp()
    assert re.fullmatch(r"\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d\.\d{6}_\d+", stamp)
    assert stamp.endswith(f"_{os.getpid()}") and run_stamp() == stamp


def test_default_directories_use_the_unique_stamp():
    for name in ("config.yaml", "linearize.yaml"):
        text = (ROOT / "conf" / name).read_text()
        assert "${run_stamp:}" in text and "${now:" not in text, name
    for path in (ROOT / "conf" / "sweep").glob("*.yaml"):
        assert "${now:" not in path.read_text(), path.name


#: concurrent runs in the test below: two per core of a 2-core machine, so both cores run a run at every moment
#: and each run overlaps the others' start-up (6 pairs); any colliding pair fails it (the old ``${now:}`` stamp,
#: to the second, gave two of four the same directory: docs/testing.md). Eight cost twice the CPU for the same race.
CONCURRENT = 4


def test_concurrent_runs_get_a_complete_directory_each(tmp_path):
    procs = [subprocess.Popen([sys.executable, "-m", "pipeline.cli.run", *FAST], cwd=tmp_path, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_umask(0o022))
             for _ in range(CONCURRENT)]
    outs = [p.communicate(timeout=400) for p in procs]
    assert [p.returncode for p in procs] == [0] * CONCURRENT, [e[-500:] for _, e in outs]
    dirs = sorted((tmp_path / "outputs" / "runs" / "fig09_step_reference").iterdir())
    assert len(dirs) == CONCURRENT
    printed = {line.rsplit("-> ", 1)[1] for o, _ in outs for line in o.splitlines() if "-> " in line}
    assert printed == {str(d) for d in dirs}
    for d in dirs:
        assert visible(d) == RUN_FILES
        # (f) the umask decides the mode, not mkstemp's 0600
        assert {stat.S_IMODE((d / f).stat().st_mode) for f in RUN_FILES} == {0o644}


# -- nothing mixed -----------------------------------------------------------------------

def test_a_non_empty_run_dir_is_refused_and_run_overwrite_replaces_the_run(tmp_path):
    out = tmp_path / "one"
    assert in_process("pipeline.cli.linearize", f"hydra.run.dir={out}").returncode == 0
    lin = json.loads((out / MARKER).read_text())
    assert set(lin["files"]) == {"config.yaml", "overrides.yaml", "linearization.json"} and lin["complete"]
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    refused = in_process("pipeline.cli.run", *FAST, f"hydra.run.dir={out}")
    one_line(refused, "hydra.run.dir", "not empty", "run.overwrite=true")
    assert refused.stdout == ""  # before the simulation
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before

    (out / "notes.txt").write_text("mine")
    done = in_process("pipeline.cli.run", *FAST, "run.overwrite=true", f"hydra.run.dir={out}")
    assert done.returncode == 0, done.stderr
    assert visible(out) == RUN_FILES | {"notes.txt"}  # the linearization is gone, the user's file kept
    assert (out / "notes.txt").read_text() == "mine"
    assert set(json.loads((out / MARKER).read_text())["files"]) == RUN_FILES - {MARKER}


# -- only what the run created is removed; complete or absent -----------------------------

def test_bad_input_keeps_a_users_empty_directory(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    one_line(in_process("pipeline.cli.run", "plant.params.m=-1", f"hydra.run.dir={mine}"), "plant.params.m")
    assert mine.is_dir() and not any(mine.iterdir())


def test_a_crash_after_config_yaml_leaves_no_file_and_a_users_dir_in_place(tmp_path, monkeypatch):
    import pipeline.cli.run as r

    real = r.write_atomic

    def write_atomic(path, text):  # an unforeseen failure after config.yaml was written
        if path.name == "trajectory.csv":
            raise OSError(28, "No space left on device")
        real(path, text)

    monkeypatch.setattr(r, "write_atomic", write_atomic)
    monkeypatch.delenv("PENDULUM_TRACEBACK", raising=False)
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    mine = tmp_path / "mine"
    mine.mkdir()
    proc = in_process("pipeline.cli.run", *FAST, f"hydra.run.dir={mine}")
    one_line(proc, "error: internal: OSError: ", "No space left on device", "PENDULUM_TRACEBACK=1")
    assert "Traceback" not in proc.stderr and "HYDRA_FULL_ERROR" not in proc.stderr
    assert mine.is_dir() and not any(mine.iterdir())  # no config.yaml / overrides.yaml without trajectory


def test_internal_error_with_the_trace_asked_for_removes_only_the_dirs_it_made(tmp_path, monkeypatch):
    import pipeline.cli.run as r

    def run_record(cfg):  # an unforeseen failure inside the task
        raise ZeroDivisionError("float division by zero")

    # in this process, as the crash above: the trace and the clean-up are the command's, not the interpreter's
    monkeypatch.setattr(r, "run_record", run_record)
    monkeypatch.setenv("PENDULUM_TRACEBACK", "1")
    out = tmp_path / "new" / "a" / "b"
    proc = in_process("pipeline.cli.run", f"hydra.run.dir={out}")
    assert proc.returncode == 2
    assert "Traceback" in proc.stderr and "ZeroDivisionError" in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("error: internal: ZeroDivisionError: float division")
    assert not (tmp_path / "new").exists()


def _wait_for_staging(out: Path, proc, timeout=200.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if out.is_dir() and any(p.name.startswith(STAGING) for p in out.iterdir()):
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    raise AssertionError("the run never started")


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT], ids=lambda s: s.name)
def test_a_killed_run_leaves_no_partial_file_set(tmp_path, sig):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli.run", "scenario=fig12_noise_x_square",
                             # scipy: the interpreter runs between pieces, so the signal lands mid-run; the compiled
                             # engine finishes a 600 s run in seconds and handles a signal only when it returns
                             "sim.t_end=600", "sim.engine=scipy", f"hydra.run.dir={out}"], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=terminal_sigint)
    try:
        _wait_for_staging(out, proc)
        time.sleep(0.5)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and err.strip() == "error: interrupted; nothing written", err[-2000:]
    if sig != signal.SIGKILL:  # unwinds: the staging directory and the directory it created go
        assert not out.exists()
    else:  # SIGKILL: at most the hidden staging directory stays, no file of the run is visible
        assert visible(out) == set()
        assert collect(out).empty


def test_an_uncreatable_run_dir_is_one_line_before_the_simulation(tmp_path):
    (tmp_path / "file").write_text("")
    proc = in_process("pipeline.cli.run", *FAST, f"hydra.run.dir={tmp_path / 'file' / 'run'}")
    one_line(proc, "hydra.run.dir", "cannot create")
    assert proc.stdout == ""


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only directory")
def test_a_read_only_run_dir_is_one_line_before_the_simulation(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        proc = in_process("pipeline.cli.run", *FAST, f"hydra.run.dir={ro}")
    finally:
        ro.chmod(0o755)
    one_line(proc, "hydra.run.dir", "cannot write")
    assert proc.stdout == "" and not any(ro.iterdir())


@pytest.mark.parametrize("mask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)], ids=["022", "077", "002"])
def test_write_atomic_uses_the_umask(tmp_path, mask, mode):
    old = os.umask(mask)
    try:
        write_atomic(tmp_path / "f.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "f.txt").stat().st_mode) == mode


def test_collect_skips_staging_directories(tmp_path):
    (tmp_path / "0").mkdir()
    (tmp_path / "0" / "metrics.json").write_text('{"outcome": "ok"}')
    (tmp_path / "1" / f"{STAGING}1-abc").mkdir(parents=True)
    (tmp_path / "1" / f"{STAGING}1-abc" / "metrics.json").write_text('{"outcome": "ok"}')
    assert list(collect(tmp_path).job) == ["0"]


# -- a multirun runs every valid job -----------------------------------------------------

@pytest.mark.parametrize("launcher", ["basic", "joblib"])
def test_a_multirun_runs_every_valid_job_and_lists_the_failed(tmp_path, launcher):
    sweep = tmp_path / "mr"
    command = cli if launcher == "joblib" else in_process  # a multirun's exit status from a real process too
    proc = command("pipeline.cli.run", "-m", f"hydra/launcher={launcher}", "scenario=fig11_release_10deg",
               "controller.c1=-5,10", "sim.t_end=0.5", f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and "HYDRA_FULL_ERROR" not in proc.stderr
    assert visible(sweep / "1") == RUN_FILES  # the good job ran after the bad one
    assert not (sweep / "0").exists()         # the bad job left nothing
    tail = proc.stderr.strip().splitlines()[-2:]
    assert tail[0].startswith("error: 1 job(s) of the multirun failed")
    assert tail[1].strip().startswith("#0 ") and "controller.c1=-5" in tail[1] and "controller.c1 must be" in tail[1]
    failures = (sweep / "failures.yaml").read_text()
    assert "job: 0" in failures and "controller.c1" in failures
    assert list(collect(sweep).job) == ["1"]


@pytest.mark.parametrize("override,words", [("nosuchkey=1", "nosuchkey"), ("scenario=fig99_nothing", "fig99_nothing")])
def test_hydra_composition_errors_keep_hydras_message_in_one_line(tmp_path, override, words):
    proc = in_process("pipeline.cli.run", override, f"hydra.run.dir={tmp_path / 'x'}")
    one_line(proc, words)  # exit 2, as any bad input (was Hydra's exit 1 over several lines)
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "x").exists()


# -- the staging contract in-process (no subprocess: fast) -------------------------------

def _writes(name: str):
    def task(cfg, out, overrides):
        write_atomic(out / name, "new")
        return name
    return task


def test_an_unwritable_run_dir_is_refused_before_the_task(tmp_path, monkeypatch):
    from omegaconf import OmegaConf

    from pipeline.cli import common as runs
    from pipeline.core.validation import ConfigError

    def no(self, *a, **k):
        raise PermissionError(13, "Permission denied")

    ran = []
    monkeypatch.setattr(Path, "mkdir", no)
    with pytest.raises(ConfigError, match=r"hydra\.run\.dir: cannot write to .*Permission denied"):
        runs.into_run_dir(lambda *a: ran.append(1), OmegaConf.create({}), tmp_path, [])
    assert ran == []


def test_a_directory_filled_meanwhile_is_not_mixed_into(tmp_path):
    from omegaconf import OmegaConf

    from pipeline.cli import common as runs
    from pipeline.core.validation import ConfigError

    def task(cfg, out, overrides):
        (tmp_path / "other.csv").write_text("another run's")  # lands while this one computes
        write_atomic(out / "mine.csv", "x")

    with pytest.raises(ConfigError, match="filled by another run meanwhile"):
        runs.into_run_dir(task, OmegaConf.create({}), tmp_path, [])
    assert visible(tmp_path) == {"other.csv"}


def test_overwrite_replaces_exactly_the_earlier_runs_files(tmp_path):
    from omegaconf import OmegaConf

    from pipeline.cli import common as runs
    from pipeline.core.validation import ConfigError

    cfg = OmegaConf.create({"run": {"overwrite": False}})
    runs.into_run_dir(_writes("a.csv"), cfg, tmp_path, [])
    (tmp_path / "yours.txt").write_text("kept")
    with pytest.raises(ConfigError, match="run.overwrite=true"):
        runs.into_run_dir(_writes("b.csv"), cfg, tmp_path, [])
    with pytest.raises(ConfigError, match="run.overwrite must be true or false"):
        runs.into_run_dir(_writes("b.csv"), OmegaConf.create({"run": {"overwrite": "yes"}}), tmp_path, [])
    runs.into_run_dir(_writes("b.csv"), OmegaConf.create({"run": {"overwrite": True}}), tmp_path, [])
    assert visible(tmp_path) == {"b.csv", "yours.txt", MARKER}
    assert json.loads((tmp_path / MARKER).read_text())["files"] == ["b.csv"]
