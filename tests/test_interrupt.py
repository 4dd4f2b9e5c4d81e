"""A signal stops a long compiled run within a few steps, with or without a wall-clock budget: the
kernel reads the clock through the interpreter every 32 steps (``pipeline.sim.compiled._now``), where
the pending handler runs, and the handler's exception comes out of ``simulate`` as itself (numba
wraps it in a ``SystemError``). It reads the clock with ``sim.max_wall_s=null`` too: without a read,
a Ctrl-C would wait for the end of the integration. A compiled batch goes in slices of bounded work
(``compiled_batch.SLICE_RUN_STEPS``), and the handler runs between two, with or without progress: in
one call, a Ctrl-C would wait for the whole grid. The command's side (exit 130, nothing written) is
tests/test_runs.py's killed-run test."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup
from pipeline.sim.simulate import simulate
from tests.conftest import terminal_sigint


class Stop(BaseException):
    """What this test's SIGINT handler raises (not KeyboardInterrupt, which would end pytest)."""


HANDLED: list[float] = []


def _stop(signum, frame):
    HANDLED.append(time.monotonic())
    raise Stop


def _interrupted(call):
    """Seconds from a SIGINT, sent 0.5 s after ``call()`` starts, to its handler; ``call`` must end
    in the handler's exception."""
    old = signal.signal(signal.SIGINT, _stop)
    HANDLED.clear()
    try:
        # from another process, as a Ctrl-C comes: a thread of this one would need the GIL the kernel holds
        killer = subprocess.Popen(["sh", "-c", f"sleep 0.5; kill -INT {os.getpid()}"])
        t0 = time.monotonic()
        with pytest.raises(Stop):
            call()
        killer.wait()
        return HANDLED[0] - t0 - 0.5
    finally:
        signal.signal(signal.SIGINT, old)


@pytest.mark.parametrize("budget", ["600", "null"])
def test_sigint_stops_a_long_compiled_run(budget):
    warm = build_setup(compose(["scenario=fig09_step_reference", "sim.t_end=0.1", "sim.engine=compiled"])).setup
    simulate(warm)  # the engine loaded: what follows is the integration
    # 1e7 solver steps (max_step 0.1 ms over 1000 s, 1001 rows; sim.limits.steps allows it): many seconds
    # of integration inside the kernel, which a handler run only when the kernel returns would wait for
    s = build_setup(compose(["scenario=fig09_step_reference", "sim.t_end=1000", "sim.max_step=1e-4", "sim.dt_out=1",
                             f"sim.max_wall_s={budget}", "sim.engine=compiled"])).setup
    assert _interrupted(lambda: simulate(s)) < 2.0  # within 32 steps of the signal, not at the integration's end


def _release(t_end: float):
    return build_setup(compose(["scenario=fig11_release_10deg", f"sim.t_end={t_end}"])).setup


def test_sigint_stops_a_large_compiled_batch_without_progress():
    from pipeline.sim.batch import Runs, simulate_batch

    s = _release(100)
    simulate_batch(_release(0.1), Runs(np.array([s.x0] * 4)), engine="compiled")  # the kernel loaded
    # 20,000 starts that stay up, 20,000 steps each: 4e8 run-steps, about a minute of kernel time,
    # as the report and `make bench` call it (no progress)
    x0 = np.array([s.x0 * f for f in np.linspace(0.0, 1.0, 20_000)])
    assert _interrupted(lambda: simulate_batch(s, Runs(x0), engine="compiled", n_jobs=-1)) < 5.0


@pytest.mark.parametrize("progress", [False, True])
def test_slicing_a_compiled_batch_changes_nothing(monkeypatch, progress):
    """However many slices a batch goes in, each run is integrated alone: the same result bit for bit."""
    from pipeline.sim import compiled_batch
    from pipeline.sim.batch import Runs, simulate_batch

    s = _release(2)
    x0 = np.array([s.x0 * f for f in np.linspace(0.0, 9.0, 23)])  # up to 90 deg: some fall
    whole = simulate_batch(s, Runs(x0), record=True, engine="compiled")
    monkeypatch.setattr(compiled_batch, "SLICE_RUN_STEPS", 400)  # one run of 400 steps a slice
    assert compiled_batch.slices(len(x0), 400, 1, progress) == 23
    sliced = simulate_batch(s, Runs(x0), record=True, engine="compiled", n_jobs=1, progress=progress)
    assert len(set(whole.outcome)) > 1 and list(sliced.outcome) == list(whole.outcome)
    for a, b in ((sliced.z_final, whole.z_final), (sliced.t_event, whole.t_event), (sliced.rec, whole.rec)):
        np.testing.assert_array_equal(a, b)


def test_slice_counts():
    from pipeline.sim.compiled_batch import PROGRESS_CHUNKS, SLICE_RUN_STEPS, slices

    assert slices(10, 100, 2, False) == 1  # a small batch is one call
    assert slices(10, 100, 2, True) == PROGRESS_CHUNKS
    n_runs = 1_000_000  # the 10^6-start grid, 4000 steps each
    k = slices(n_runs, 4000, 2, False)
    assert n_runs * 4000 / k <= SLICE_RUN_STEPS < n_runs * 4000 / (k - 1)
    assert slices(3, 10**9, 2, False) == 1  # never fewer runs in a slice than threads


INTERRUPTED_IN_EXEC = """
from pipeline.core import interrupt
try:  # what a Ctrl-C inside a lazy import's generated code (dataclasses, namedtuple, numpy) does
    exec("interrupt.raise_interrupted(2, None)")
except KeyboardInterrupt:
    interrupt.exit_interrupted("nothing written")
"""


def test_a_ctrl_c_inside_exec_generated_code_still_exits_130(tmp_path):
    # CPython remembers a KeyboardInterrupt (the exact type) that escapes exec'd code and, under
    # `python -m`, kills the process by SIGINT after sys.exit(130): exit -2. The run's handler raises
    # its own subclass (pipeline.core.interrupt.Interrupted). A signal landing there made
    # test_runs.py's SIGINT case fail one time in two once a run imported scipy lazily.
    (tmp_path / "ctrl_c_in_exec.py").write_text(INTERRUPTED_IN_EXEC)
    root = Path(__file__).resolve().parent.parent
    done = subprocess.run([sys.executable, "-m", "ctrl_c_in_exec"], cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(root)}, timeout=120)
    assert done.returncode == 130 and done.stderr.strip() == "error: interrupted; nothing written", done.stderr


def test_one_line_turns_an_interrupt_into_exit_130_and_lets_other_errors_pass(capsys):
    from pipeline.core import interrupt

    before = signal.getsignal(signal.SIGINT)
    for raised in (KeyboardInterrupt, interrupt.Interrupted):
        with pytest.raises(SystemExit) as info:
            with interrupt.one_line("what is left"):
                assert signal.getsignal(signal.SIGINT) is interrupt.raise_interrupted
                raise raised
        assert info.value.code == 130
        assert capsys.readouterr().err == "error: interrupted; what is left\n"
    with pytest.raises(SystemExit) as info:  # the signal came out of an extension's init as an ImportError
        with interrupt.one_line("x"):
            interrupt.SIGNALLED.append(signal.SIGINT)
            raise ImportError("interrupted import")
    assert info.value.code == 130
    with pytest.raises(ValueError):  # no signal: an error is itself
        with interrupt.one_line("x"):
            raise ValueError("bad")
    assert signal.getsignal(signal.SIGINT) is before
    capsys.readouterr()
    with pytest.raises(SystemExit) as info:  # turned into an error on its way, caught and recorded: still ends
        with interrupt.one_line("x"):
            try:
                interrupt.raise_interrupted(signal.SIGINT, None)
            except KeyboardInterrupt:
                pass
    assert info.value.code == 130 and capsys.readouterr().err == "error: interrupted; x\n"


def _task_swallowing_an_interrupt(cache_dir) -> str:
    """A task in which Ctrl-C landed inside a package that made it an ordinary error, recorded."""
    from pipeline.core import interrupt

    try:
        interrupt.raise_interrupted(signal.SIGINT, None)
    except KeyboardInterrupt:
        return "FAILED: interrupted inside a library"
    return "done"


def test_the_runner_stops_at_an_interrupt_a_job_recorded_as_its_failure(tmp_path):
    # a worker ended by Ctrl-C (or an interrupt turned into a job's error) must not let the report go on
    # and finish with failures and exit 1 (seen once in CI, SIGINT during the report's first seconds)
    from pipeline.core import interrupt
    from pipeline.store.pool import Runner
    from pipeline.store.runs import Task

    interrupt.SIGNALLED.clear()
    with Runner(tmp_path, n_jobs=1, progress=None) as runner:
        with pytest.raises(interrupt.Interrupted):
            runner.run_all([], [Task("swallows", 1.0, _task_swallowing_an_interrupt)])
    interrupt.SIGNALLED.clear()


IGNORING_WORKER = """
import os, signal
from pipeline.store import pool
before = signal.getsignal(signal.SIGINT)
pool._worker_init(os.getppid(), False)
print(before is signal.SIG_IGN, signal.getsignal(signal.SIGINT) is signal.SIG_IGN)
"""


def test_a_pool_worker_ignores_sigint_where_the_report_does():
    # seen in CI: the report started with SIGINT ignored, its workers died of the group's SIGINT, and
    # the report went on to finish with their jobs failed (exit 1); now all of it ignores the signal
    root = Path(__file__).resolve().parent.parent
    for preexec, expected in ((lambda: signal.signal(signal.SIGINT, signal.SIG_IGN), "True True"),
                              (terminal_sigint, "False False")):
        done = subprocess.run([sys.executable, "-c", IGNORING_WORKER], cwd=root, capture_output=True, text=True,
                              preexec_fn=preexec, timeout=120)
        assert done.returncode == 0 and done.stdout.strip() == expected, done.stderr


def test_ctrl_c_on_the_report_is_one_line_and_exit_130(tmp_path):
    # as a terminal's Ctrl-C: the whole process group, the report's pool workers too
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.report", "--out", str(tmp_path / "out"), "--cache",
                             str(tmp_path / "cache")], cwd=root, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True, preexec_fn=terminal_sigint)
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "cache").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)  # the build has started
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err[-2000:]
    assert err.strip().splitlines()[-1].startswith("error: interrupted; ") and "Traceback" not in err, err[-2000:]
    assert not (tmp_path / "out" / "index.html").exists()


@pytest.mark.parametrize("t_ends, finished, mode", [("600", 0, "-m"), ("1,600", 1, "-m"),
                                                    ("600", 0, "hydra.mode=MULTIRUN")])
def test_ctrl_c_on_a_multirun_keeps_the_finished_jobs_and_nothing_else(tmp_path, t_ends, finished, mode):
    # scipy: the interpreter runs between pieces, so the signal lands mid-job
    sweep = tmp_path / "sweep"
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.run", mode, "scenario=fig12_noise_x_square",
                             f"sim.t_end={t_ends}", "sim.engine=scipy", f"hydra.sweep.dir={sweep}"], cwd=root,
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=terminal_sigint)
    try:
        target = sweep / "0" / "run.json" if finished else sweep
        deadline = time.monotonic() + 120
        while not target.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.5)  # into the long job
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130 and "Traceback" not in err, err[-2000:]
    assert err.strip().splitlines()[-1] == "error: interrupted; the jobs that finished are kept, the one interrupted removed"
    if not finished:  # nothing it made: not even Hydra's multirun.yaml or the sweep directory
        assert not sweep.exists(), sorted(p.name for p in sweep.iterdir())
    else:
        assert sorted(p.name for p in sweep.iterdir()) == ["0", "multirun.yaml"]
        assert (sweep / "0" / "run.json").is_file()
