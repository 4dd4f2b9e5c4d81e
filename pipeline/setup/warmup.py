"""The numba engines compiled (or loaded from ``.cache/numba``) ahead of their first real use:
one small run through each, for each built-in controller law (each law has kernels of its own,
pipeline/sim/kernels.py). numba's disk cache only helps a process that starts after its files
were written, so processes that start together (the report's pool workers, pytest-xdist workers)
run these under a lock each, one process per engine, before their work (pipeline/store/pool.py,
tests/conftest.py)."""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from pipeline.core.io import write_atomic
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup, run
from pipeline.sim.batch import Runs, simulate_batch

#: a scenario (and overrides) per built-in law: (4.19), open loop, LQR, servo LQR, (4.7), the league's sliding
#: mode, LQG and swing-up + catch (MPC has no compiled form)
SINGLE_LAWS = (("fig09_step_reference",), ("fig04_impulse",), ("fig06_lqr_linear_theta5",), ("tw_balance_tilt5",),
               ("fig11_release_10deg", "controller=io_linearization"),
               ("fig11_release_10deg", "controller=sliding_mode"), ("fig11_release_10deg", "controller=lqg"),
               ("fig05_release_5deg", "controller=swing_up_catch"))
#: the cart kernel's laws (the report's regions and Monte Carlo: (4.19), LQR, (4.7), the league's sliding mode;
#: open loop). LQG's four states do not fit the kernel: its batches run on numpy
CART_LAWS = (("fig05_release_5deg",), ("fig11_release_10deg",), ("fig11_release_10deg", "controller=lqr"),
             ("fig11_release_10deg", "controller=io_linearization"),
             ("fig11_release_10deg", "controller=sliding_mode"))


def single() -> None:
    """A short run of each built-in law through the compiled single-run engine (pipeline/sim/compiled.py)."""
    for scenario, *more in SINGLE_LAWS:
        run(compose([f"scenario={scenario}", *more, "sim.t_end=0.1", "sim.engine=compiled"]))


def _batch(scenario: str, *more: str) -> None:
    """Two starts of ``scenario`` through the compiled batch kernel, recorded and not (two
    specialisations)."""
    from pipeline.sim import compiled_batch  # numba: only when a warm-up runs

    s = build_setup(compose([f"scenario={scenario}", *more, "sim.t_end=0.1"])).setup
    runs = Runs(np.array([s.x0, s.x0]))
    if compiled_batch.batch_supports(s, runs) is not None:
        raise RuntimeError(f"warm-up {scenario} no longer reaches the kernel it stands for")
    for record in (False, True):
        simulate_batch(s, runs, record=record, engine="compiled")


def batch() -> None:
    """The cart-pendulum's batch kernel of each cart law (every cart ROA and Monte Carlo)."""
    for scenario, *more in CART_LAWS:
        _batch(scenario, *more)


def batch_generic() -> None:
    """The batch kernel of the two-wheel loop (servo LQR, PWM driver)."""
    _batch("tw_balance_tilt5")


def reference() -> None:
    """``make bench``'s yardstick kernel (``batch_reference._kernel``), which only the benchmark and its
    test run: one start of the ROA's (4.19) loop."""
    from pipeline.sim.batch_reference import reference_batch

    cfg = compose(["controller=io_lyapunov", "sim.t_end=0.1"], config_name="roa")
    s = build_setup(cfg).setup
    reference_batch(s, np.array([s.x0]), cfg.roa.dt, 1)


def preload() -> None:
    """Import what every worker of the report's pool imports for its first run or task -- numba and
    the compiled engines' modules (the warm-ups), python-control (an LQR design) -- in the parent,
    before it forks them: each worker then starts with them instead of importing them itself.
    Importing compiles nothing and starts no numba thread (pipeline/store/pool.py)."""
    import control  # noqa: F401  (the report's own process imports it later anyway, for its claims)

    from pipeline.sim import compiled, compiled_batch  # noqa: F401


_PIPELINE = Path(__file__).resolve().parents[1]

#: name -> warm-up (each compiles what the others do not)
WARMUPS = {"single": single, "batch": batch, "batch-generic": batch_generic, "reference": reference}


def built_once(names, lock_prefix: str, warmups=WARMUPS, cache_dir: Path | None = None) -> None:
    """Run the warm-ups ``names`` of ``warmups`` (:data:`WARMUPS`), each under its own file lock in the
    engines' cache directory ``cache_dir`` (``pipeline.sim.compiled.CACHE_DIR``;
    ``<lock_prefix><name>.lock``), so that processes started together compile each engine once
    between them: a process takes the first warm-up that no other one holds, and when every one left
    is held, waits for the first. A warm-up that succeeded for this directory and engine code
    (:func:`_marker`) is skipped: its kernels are on disk, and a process loads only those it uses.
    Without ``fcntl`` (not POSIX) each runs as it comes."""
    if cache_dir is None:
        from pipeline.sim.compiled import CACHE_DIR as cache_dir
    todo = [n for n in names if not _marker(cache_dir, n).exists()]
    try:
        import fcntl
    except ImportError:
        for name in todo:
            _warm(warmups[name], _marker(cache_dir, name))
        return
    if not todo:
        return
    cache_dir.mkdir(parents=True, exist_ok=True)
    handles = {name: open(cache_dir / f"{lock_prefix}{name}.lock", "w") for name in todo}
    try:
        while todo:
            name = next((n for n in todo if _lock_free(handles[n])), None)
            if name is None:  # every one taken: wait for the first
                name = todo[0]
                fcntl.flock(handles[name], fcntl.LOCK_EX)
            try:
                todo.remove(name)
                marker = _marker(cache_dir, name)
                if not marker.exists():  # not built by the process that held the lock meanwhile
                    _warm(warmups[name], marker)
            finally:
                fcntl.flock(handles[name], fcntl.LOCK_UN)
    finally:
        for fh in handles.values():
            fh.close()


def _warm(warmup, marker: Path) -> None:
    warmup()
    try:
        write_atomic(marker, "")
    except OSError:  # a read-only cache: warmed again next time
        pass


def _marker(cache_dir: Path, name: str) -> Path:
    """The file that says warm-up ``name`` succeeded in ``cache_dir``: named after a digest of
    pipeline/sim and pipeline/model, since a law's kernels are named after their own files
    (``pipeline.sim.kernels.tree_key``) within a directory keyed on the engines' code only."""
    return Path(cache_dir) / f"warmed-{name}-{_engine_code()}"


@functools.cache
def _engine_code() -> str:
    from pipeline.sim.compiled import source_key

    return source_key(sorted(f for d in ("sim", "model") for f in (_PIPELINE / d).rglob("*.py")))


def _lock_free(fh) -> bool:
    import fcntl

    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
