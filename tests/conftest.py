"""Shared fixtures: composed configs and cached scenario runs (each scenario simulates once),
a command run in this process (:func:`in_process`), and the compiled engine's machine code built once for all
pytest-xdist workers (:func:`_compiled_engine_built_once`). docs/testing.md."""
from __future__ import annotations

import contextlib
import functools
import importlib
import inspect
import io
import logging
import os
import signal
import subprocess
import sys

import pytest

from pipeline.core.patching import replaced
from pipeline.model.plants import build_model
from pipeline.setup.config import compose
from pipeline.setup.scenario import run

# A shell's background job (`make test &`, nohup) starts with SIGINT ignored, and every process it
# starts inherits that, so the interrupt tests' Ctrl-C would reach nothing. The suite restores
# Python's own handler; a handler, unlike SIG_IGN, is reset to the default in the processes it starts.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@functools.cache
def terminal_sigint():
    """A child's ``preexec_fn``: SIGINT as a terminal's foreground job has it, whatever this test process
    inherited (a shell's background job ignores it, and a child inherits the ignoring)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_scenario(name: str, *overrides: str):
    """``(result, metrics, built)`` for ``scenario=<name> <overrides>``, memoised per session."""
    return run(compose([f"scenario={name}", *overrides]))


def one_line(proc, *words) -> str:
    """The one error line of a refused command (exit 2, one ``error:`` line holding ``words``, no traceback)."""
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr[-2000:]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert "Traceback" not in proc.stderr
    return lines[0]


def in_process(module: str, *args: str) -> subprocess.CompletedProcess:
    """``python -m <module> <args>`` as its ``main()`` in this process, without the ~2 s of a fresh
    interpreter: exit status (``main``'s return or ``sys.exit``), stdout and stderr, as
    ``subprocess.run(..., capture_output=True, text=True)`` gives them. For tests of what a
    command writes and prints; the process boundary itself (signals, real exit codes, no
    traceback at interpreter exit, concurrency) keeps its subprocess tests. What a command
    changes in the process (``sys.argv``, the environment, the SIGTERM handler, the root
    logger Hydra configures) is restored afterwards."""
    parent, _, leaf = module.rpartition(".")
    shadowed = getattr(importlib.import_module(parent), leaf, None) if parent else None
    main = importlib.import_module(module).main
    if shadowed is not None and not inspect.ismodule(shadowed):
        # importing pipeline.run binds the module over the API function pipeline.run; python -m does not
        setattr(sys.modules[parent], leaf, shadowed)
    argv, environ = sys.argv, dict(os.environ)
    sigterm = signal.getsignal(signal.SIGTERM)
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    out, err = io.StringIO(), io.StringIO()
    sys.argv = [module, *args]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main()
            except SystemExit as exc:
                code = exc.code
    finally:
        sys.argv = argv
        os.environ.clear()
        os.environ.update(environ)
        signal.signal(signal.SIGTERM, sigterm)
        root.handlers[:] = handlers
        root.setLevel(level)
    if code is None:
        code = 0
    elif not isinstance(code, int):  # sys.exit("message"): printed, status 1
        err.write(f"{code}\n")
        code = 1
    return subprocess.CompletedProcess([sys.executable, "-m", module, *args], code, out.getvalue(), err.getvalue())


def _memoized(load):
    """Hydra's ``ConfigRepository.load_config`` ``load`` as one that reads each (search path, config)
    once and hands out deep copies -- what Hydra's own per-composition ``CachingConfigRepository``
    does, kept across the session's compositions."""
    import copy

    memo: dict = {}

    def load_config(self, config_path):
        # the sources are part of the key: a search path that differs reads its own files
        key = (tuple((type(s).__name__, s.provider, s.path) for s in self.get_sources()), config_path)
        if key not in memo:
            memo[key] = load(self, config_path)
        return copy.deepcopy(memo[key])  # Hydra mutates what it loads (schema merge, defaults list)

    return load_config


@pytest.fixture(scope="session", autouse=True)
def _conf_files_read_once():
    """For the whole session, every Hydra composition in this process -- ``compose()``'s and those of the
    commands' Hydra apps run :func:`in_process` -- reads each config file once (:func:`_memoized`): test
    tooling only, the package replaces nothing of Hydra (docs/architecture.md, "Library internals").
    Measured (docs/performance.md): tests/test_overrides.py takes 65 CPU s with it, 166 without.
    ``conf/`` does not change while the suite runs; where Hydra's internal has moved (another
    hydra-core), the suite composes as Hydra does."""
    with replaced("hydra._internal.config_repository", "ConfigRepository", "load_config", _memoized):
        yield


@pytest.fixture(scope="session", autouse=True)
def _compositions_kept_on_disk():
    """The suite's test processes share their run-config compositions on disk, in the default run
    cache (``outputs/cache/compose``, an absolute path: a test may change directory), as a report over
    it would; a process that sets no run store keeps them in memory only (pipeline/store/compose.py)."""
    from pipeline.store.compose import use_cache_dir
    from pipeline.store.paths import CACHE_DIR

    use_cache_dir(CACHE_DIR.resolve())
    yield


@pytest.fixture(scope="session", autouse=True)
def _compiled_engine_built_once():
    """Under pytest-xdist, before a worker's first test: every compiled build of
    ``pipeline.setup.warmup.WARMUPS`` (the single-run engine, the two batch kernels, make bench's
    reference kernel) compiled by one worker and loaded from ``.cache/numba`` by the others
    (``warmup.built_once``: one file lock per build, a worker takes the first build no other holds).
    Without it, on a fresh clone every worker (and every CLI subprocess started meanwhile) compiles
    the same code at once, since numba's disk cache only helps a process that starts after the files
    were written; and a build left to its first test compiles inside that test. A build that succeeded
    for this cache is skipped. One process: nothing to share, so the first run compiles as usual."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        yield
        return
    from pipeline.setup.warmup import WARMUPS, built_once

    built_once(list(WARMUPS), "xdist-build-")
    yield


#: the robustness study that tests/test_robustness.py and tests/test_collect.py both merge from two shards
ROBUSTNESS_SHARDS = ["robustness.n=5", "sim.t_end=4", "robustness.progress=false", "controller=io_lyapunov"]
ROBUSTNESS_CASE = ("parameters", "fig09_step_reference", "cart_pendulum", "ideal", "io_lyapunov")


@pytest.fixture(scope="session")
def robustness_shards(tmp_path_factory):
    """``(whole, sweep)``: the study of ROBUSTNESS_SHARDS run whole into ``whole``, and as shards 0 and 1
    of 2 under ``sweep/<ROBUSTNESS_CASE>/``, not merged; each as the command writes a job (run.json last).
    Computed once: a test merges a copy (the callback's write_summary, or the collect command). Its users
    are one xdist group (``robustness_shards``)."""
    from pipeline.cli import robustness as rob_cli
    from pipeline.cli.common import into_run_dir

    root = tmp_path_factory.mktemp("robustness_shards")
    jobs = [(root / "whole", ROBUSTNESS_SHARDS)]
    jobs += [(root.joinpath("sweep", *ROBUSTNESS_CASE, f"shard-{k}-of-2"),
              [*ROBUSTNESS_SHARDS, "robustness.shards=2", f"robustness.shard={k}"]) for k in range(2)]
    for out, over in jobs:
        out.mkdir(parents=True)
        into_run_dir(rob_cli.task, compose(over, config_name="robustness"), out, over, overwrite=False)
    return root / "whole", root / "sweep"


@pytest.fixture(scope="session")
def appendix_a():
    return build_model(compose([])["plant"])


@pytest.fixture(scope="session")
def table1():
    return build_model(compose(["plant=cart_pendulum_table1"])["plant"])
