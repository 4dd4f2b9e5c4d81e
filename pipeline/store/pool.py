"""Runs executed through the store, and tasks and other jobs (figures) in one process pool kept for
a whole report: :class:`Runner`. Its workers die with the process that started them
(:func:`pipeline.core.lifetime.die_with_parent`) and load the compiled engines once between them
(:func:`_compiled_once`)."""
from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from pipeline.core import interrupt
from pipeline.core.lifetime import die_with_parent
from pipeline.store.compose import flush_configs, resolved_config, use_cache_dir
from pipeline.store.entries import CorruptEntry, discard_entry, error_line, load_entry, read_entry, simulate_entry, warn
from pipeline.store.keys import code_version, config_hash, sha
from pipeline.store.paths import CACHE_DIR
from pipeline.store.runs import Run, RunResult, Task

#: the engines a pool worker has still to load (set by :func:`_worker_init`); the main process
#: (``n_jobs=1``: tests) compiles on first use
_WARMED: dict = {"pending": set()}
#: the warm-ups (pipeline/setup/warmup.py) a worker runs, each before its first job that needs it
_WORKER_WARMUPS = ("single", "batch")


def _compiled_once(engines: tuple[str, ...]) -> None:
    """Before a pool worker's first simulation (``single``) or task (``single``, ``batch``): the
    compiled engine (pipeline/sim/compiled.py) and the batch kernel (compiled_batch.py) loaded, each
    compiled by one worker only (:func:`pipeline.setup.warmup.built_once`). numba's disk cache helps
    only a process that starts after its files were written, so on a fresh clone the report's workers
    would compile the same code at the same time (twice the CPU). A warm-up that already succeeded
    for this cache is skipped: the worker's runs and tasks load only the kernels they use. The batch
    kernel only before a task: a plain run never starts numba's parallel threads, which a worker
    forked from a process that already ran them must not (tests). The report's runs, supply rows, cart regions and Monte Carlo need no
    other compilation (its one two-wheel region compiles that kernel in its task)."""
    todo = [e for e in engines if e in _WARMED["pending"]]
    if not todo:
        return
    _WARMED["pending"] -= set(todo)
    try:
        from pipeline.setup.warmup import built_once  # numba and the models: only in a worker that warms

        built_once(todo, "report-")
    except Exception as exc:  # noqa: BLE001 - the job then compiles on its own, or reports what fails
        warn(f"compiled engines not warmed: {error_line(exc)}")


def _simulate_job(plain, key, cache_dir):
    if (Path(cache_dir) / key).is_dir():  # a task in another worker simulated it meanwhile
        try:
            read_entry(Path(cache_dir), key)
            return 0.0, None
        except CorruptEntry as exc:
            warn(f"cache entry {key[:16]} {exc}; recomputed")
            discard_entry(Path(cache_dir), key)
    _compiled_once(("single",))
    return simulate_entry(plain, key, Path(cache_dir))


def _task_job(task: Task, cache_dir: str) -> tuple[str, float, float]:
    """``(progress line, wall seconds, CPU seconds)`` of one task in a worker."""
    t0, c0 = time.perf_counter(), time.process_time()
    _compiled_once(("single", "batch"))  # in the task's seconds: its first use of an engine paid it before
    try:
        line = task.fn(cache_dir, *task.args)
    except Exception as exc:  # noqa: BLE001 - the item that needs it reports the failure when built
        line = f"FAILED {task.label}: {error_line(exc)}"
    wall = time.perf_counter() - t0
    return f"{line} ({wall:.2f} s)", wall, time.process_time() - c0


Progress = Callable[[str], None]


def _print(line: str) -> None:
    print(line, flush=True)


class _Inline:
    """An executor that runs each job at once in this process (``n_jobs=1``; tests)."""

    def submit(self, fn, *args) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller, as a pool would
            fut.set_exception(exc)
        return fut

    def shutdown(self, wait=True, cancel_futures=False) -> None:
        pass


def _pool_context():
    """``fork`` where it is safe (Linux): a worker starts with every module this process has
    imported, where a spawned one re-imports scipy, python-control, pandas and matplotlib
    (~2.5 CPU s each)."""
    import multiprocessing

    return multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")


def _worker_init(parent: int, pdeathsig: bool) -> None:
    """Pool initializer: a worker dies with the report, even when the report is killed with
    ``kill -9`` (:func:`pipeline.core.lifetime.die_with_parent`; the kernel's death signal only
    when the pool is started from the main thread, since it fires when the forking *thread* ends)."""
    die_with_parent(parent, pdeathsig)
    # Ctrl-C reaches the whole process group: the report says the one line and ends; a worker just
    # ends. Raised inside numba's compiler (LLVM's callbacks) an interrupt would be lost with an
    # "Exception ignored ... Traceback" on stderr, and the worker would go on compiling. Where the
    # report ignores SIGINT (started as a shell's background job), so do its workers: else they would
    # die and the report, not interrupted, would finish with every job they held failed.
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _end_worker)
    _WARMED["pending"] = set(_WORKER_WARMUPS)


def _end_worker(signum, frame) -> None:
    """A pool worker's SIGINT: exit at once, as the kill that follows the report's own exit would."""
    os._exit(128 + signum)


class Runner:
    """Executes runs through the cache, and tasks and other jobs (figures) in one process pool
    kept for the whole report; one line of progress per run. Use as a context manager (or call
    :meth:`close`) so the pool's workers are stopped."""

    def __init__(self, cache_dir: Path | str = CACHE_DIR, n_jobs: int | None = None,
                 progress: Progress | None = _print):
        self.cache_dir = Path(cache_dir)
        use_cache_dir(self.cache_dir)
        self.n_jobs = n_jobs or os.cpu_count() or 1
        self.progress = progress or (lambda line: None)
        self.results: dict[Run, RunResult] = {}
        self._count = 0
        self._pool = None
        self._tasks: dict[Future, Task] = {}  # started, not yet reported
        #: each finished task's wall and CPU seconds in its worker (``report.json``'s ``timing``)
        self.task_seconds: dict[str, dict] = {}

    # -- the pool

    def executor(self):
        """The process pool (created on first use), or an inline executor when ``n_jobs=1``."""
        if self.n_jobs == 1:
            return _Inline()
        if self._pool is None:
            from pipeline.setup.warmup import preload

            preload()  # once here, not once per worker after the fork
            main = threading.current_thread() is threading.main_thread()
            self._pool = ProcessPoolExecutor(self.n_jobs, mp_context=_pool_context(), initializer=_worker_init,
                                             initargs=(os.getpid(), main))
        return self._pool

    def submit(self, fn, *args) -> Future:
        """Run ``fn(*args)`` (picklable, module-level) in the pool; a crashed pool is replaced."""
        try:
            return self.executor().submit(fn, *args)
        except BrokenProcessPool:
            self.close()
            return self.executor().submit(fn, *args)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self, tasks: Iterable[Task]) -> None:
        """Start ``tasks`` now, longest first (their lines are printed by the next :meth:`run_all`,
        which also waits for them): the report starts them before composing its runs."""
        started = set(self._tasks.values())
        for t in sorted(dict.fromkeys(tasks), key=lambda t: t.cost, reverse=True):
            if t not in started:
                self._tasks[self.submit(_task_job, t, str(self.cache_dir))] = t

    # -- runs

    def _prepare(self, run: Run) -> RunResult:
        res = RunResult(run)
        try:
            res.config = resolved_config(run.overrides)
        except Exception as exc:  # a malformed override or an unknown choice
            res.error = error_line(exc)
            return res
        res.config_hash = config_hash(res.config)
        res.key = sha(res.config_hash + code_version())
        return res

    def _load(self, res: RunResult) -> bool:
        """Load a cached entry; a bad one is discarded (to be simulated again) with one warning."""
        try:
            load_entry(res, self.cache_dir)
            return True
        except CorruptEntry as exc:
            warn(f"cache entry {res.key[:16]} {exc}; recomputed")
            discard_entry(self.cache_dir, res.key)
            return False

    def _report(self, res: RunResult, total: int) -> None:
        self._count += 1
        state = "error" if res.error else ("hit " if res.cached else "miss")
        tail = f"  {res.error}" if res.error else f"  {res.outcome}  {res.seconds:5.2f} s"
        label = res.run.label or res.run.overrides[0]
        self.progress(f"[{self._count:3d}/{total}] {state} {label:34s} {' '.join(res.run.overrides[1:])}{tail}")

    def run_all(self, runs: Iterable[Run], tasks: Iterable[Task] = ()) -> dict[Run, RunResult]:
        """Execute every run not yet done: cache hits are loaded, misses simulated in the pool,
        and wait for them and for every started task (``tasks`` are started here if they were not
        yet). Each miss is submitted as soon as its config is composed, so the pool simulates
        while the rest are composed here (a cold report's compositions take longer than its tasks)."""
        self.start(tasks)
        runs = list(runs)
        todo = [r for r in dict.fromkeys(runs) if r not in self.results]
        total = self._count + len(todo)
        # several runs may share one config (same key): simulate each key once
        by_key: dict[str, list[RunResult]] = {}
        futures: dict[Future, str] = {}
        for run in todo:
            res = self._prepare(run)
            self.results[run] = res
            if res.error:
                self._report(res, total)
            elif res.key in by_key:
                by_key[res.key].append(res)
            elif (self.cache_dir / res.key).is_dir() and self._load(res):
                res.cached = True
                self._report(res, total)
            else:
                by_key[res.key] = [res]
                futures[self.submit(_simulate_job, res.config, res.key, str(self.cache_dir))] = res.key
        flush_configs()
        if len(todo) >= 10:  # composing a cold report's runs takes a while: say where it stands
            self.progress(f"[runs] {len(todo)} composed: {len(by_key)} to simulate, "
                          f"{sum(self.results[r].cached for r in todo)} cached, {len(self._tasks)} task(s) not yet "
                          f"reported")
        for fut in as_completed(list(futures) + list(self._tasks)):
            interrupt.check()  # a worker ended by Ctrl-C is the interrupt, not a failed job
            if fut in self._tasks:
                task = self._tasks.pop(fut)
                try:
                    line, wall, cpu = fut.result()
                    self.task_seconds[task.label] = {"wall": round(wall, 3), "cpu": round(cpu, 3)}
                except Exception as exc:  # the pool itself failed (a worker died)
                    line = f"FAILED {task.label}: {error_line(exc)}"
                self.progress(f"[task] {task.label}: {line}")
                continue
            try:
                seconds, error = fut.result()
            except Exception as exc:  # the pool itself failed (a worker died)
                seconds, error = 0.0, error_line(exc)
            for res in by_key[futures[fut]]:
                res.seconds, res.error = seconds, error
                if not error:
                    try:
                        load_entry(res, self.cache_dir)
                    except CorruptEntry as exc:  # changed between its writing and now: not used
                        res.error = f"cache entry {res.key[:16]} {exc} right after it was written"
                self._report(res, total)
        return {r: self.results[r] for r in runs}

    def get(self, run: Run) -> RunResult:
        if run not in self.results:
            self.run_all([run])
        return self.results[run]

