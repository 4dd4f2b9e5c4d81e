"""A signal stops a long compiled run within a few steps, with or without a wall-clock budget: the
kernel reads the clock through the interpreter every 32 steps (``pipeline.sim.compiled._now``), where
the pending handler runs, and the handler's exception comes out of ``simulate`` as itself (numba
wraps it in a ``SystemError``). With ``sim.max_wall_s=null`` the kernel used to read no clock, so a
Ctrl-C waited for the end of the integration. The command's side (exit 130, nothing written) is
tests/test_runs.py's killed-run test."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup
from pipeline.sim.simulate import simulate


class Stop(BaseException):
    """What this test's SIGINT handler raises (not KeyboardInterrupt, which would end pytest)."""


HANDLED: list[float] = []


def _stop(signum, frame):
    HANDLED.append(time.monotonic())
    raise Stop


@pytest.mark.parametrize("budget", ["600", "null"])
def test_sigint_stops_a_long_compiled_run(budget):
    warm = build_setup(compose(["scenario=fig09_step_reference", "sim.t_end=0.1", "sim.engine=compiled"])).setup
    simulate(warm)  # the engine loaded: what follows is the integration
    # 1e7 solver steps (max_step 0.1 ms over 1000 s, 1001 rows; sim.limits.steps allows it): many seconds
    # of integration inside the kernel, which a handler run only when the kernel returns would wait for
    s = build_setup(compose(["scenario=fig09_step_reference", "sim.t_end=1000", "sim.max_step=1e-4", "sim.dt_out=1",
                             f"sim.max_wall_s={budget}", "sim.engine=compiled"])).setup
    old = signal.signal(signal.SIGINT, _stop)
    HANDLED.clear()
    try:
        # from another process, as a Ctrl-C comes: a thread of this one would need the GIL the kernel holds
        killer = subprocess.Popen(["sh", "-c", f"sleep 0.5; kill -INT {os.getpid()}"])
        t0 = time.monotonic()
        with pytest.raises(Stop):
            simulate(s)
        killer.wait()
        assert HANDLED[0] - t0 < 0.5 + 2.0  # within 32 steps of the signal, not at the integration's end
    finally:
        signal.signal(signal.SIGINT, old)
