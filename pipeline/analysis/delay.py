"""The largest input delay a linear state-feedback loop survives: from its frequency response
(the delay margin ``PM / omega_c``) and by simulating the delayed loop itself.

``x' = A x + B u(t)``, ``u(t) = -K x(t - tau)``, the state held at ``x0`` before ``t = 0``. The
simulation is a fixed-step RK4 with ``tau`` a whole number of steps, the delayed state at a
half step the mean of its two neighbours on the stored grid (second order, as RK4's stages need).
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from pipeline.analysis.frequency import loop_transfer, margins


def delay_margin(A, B, K) -> dict:
    """``{'pm_deg', 'w_c', 'tau'}``: the phase margin at the gain crossover and ``tau = PM / omega_c``."""
    m = margins(loop_transfer(A, B, K))
    return {"pm_deg": m["pm_deg"], "w_c": m["w_gain_crossover"], "tau": math.radians(m["pm_deg"]) / m["w_gain_crossover"]}


def _rk4(A, BK, h, x, d0, dh, d1):
    """One RK4 step of ``x' = A x - BK d(t)`` given the delayed state at the step's start, middle and end."""
    k1 = A @ x - BK @ d0
    k2 = A @ (x + 0.5 * h * k1) - BK @ dh
    k3 = A @ (x + 0.5 * h * k2) - BK @ dh
    k4 = A @ (x + h * k3) - BK @ d1
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def delayed_response(A, B, K, tau: float, x0, t_end: float, steps_per_delay: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t, x)`` of the loop with the input delayed by ``tau`` (> 0), ``steps_per_delay`` RK4 steps per delay."""
    A, B, K = (np.asarray(v, float) for v in (A, B, np.atleast_2d(K)))
    BK, n_x = B @ K, A.shape[0]
    N = int(steps_per_delay)
    h = tau / N
    # RK4 on a linear system is linear in (x, d0, dh, d1): its four matrices, from the identity's columns;
    # with dh = (d0 + d1) / 2, a step is x+ = P x + Q0 d0 + Q1 d1
    eye, zero = np.eye(n_x), np.zeros((n_x, n_x))
    P, Q0, Qh, Q1 = (_rk4(A, BK, h, *(eye if j == i else zero for j in range(4))) for i in range(4))
    Q0, Q1 = Q0 + 0.5 * Qh, Q1 + 0.5 * Qh
    n = int(math.ceil(t_end / h))
    x = np.empty((n + N + 1, n_x))
    x[: N + 1] = np.asarray(x0, float)       # the history: held at x0 for t <= 0
    for k in range(N, N + n):
        x[k + 1] = P @ x[k] + Q0 @ x[k - N] + Q1 @ x[k - N + 1]
    return h * np.arange(n + 1), x[N:]


def decays(A, B, K, tau: float, s: Mapping) -> bool:
    """Whether the delayed loop's response shrinks: the largest |state| over the last window of
    ``s['window']`` seconds against the window before it."""
    t, x = delayed_response(A, B, K, tau, s["x0"], s["t_end"], s["steps_per_delay"])
    size = np.max(np.abs(x), axis=1)
    last, before = size[t > t[-1] - s["window"]], size[(t > t[-1] - 2 * s["window"]) & (t <= t[-1] - s["window"])]
    return bool(last.max() < before.max())


def critical_delay(A, B, K, s: Mapping) -> float:
    """The delay where the simulated loop stops decaying, bisected to ``s['tol']`` in ``s['bracket']``."""
    lo, hi = s["bracket"]
    if not decays(A, B, K, lo, s) or decays(A, B, K, hi, s):
        raise ValueError(f"the critical delay is not inside the bracket [{lo}, {hi}] s")
    while hi - lo > s["tol"]:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if decays(A, B, K, mid, s) else (lo, mid)
    return 0.5 * (lo + hi)


def grows(trajectory, states, window: float) -> bool:
    """The rule of :func:`decays` on a run's trajectory: the largest |state| (over ``states``) of the
    last ``window`` seconds is not below that of the window before."""
    t = np.asarray(trajectory["t"], float)
    size = np.max(np.abs(np.column_stack([np.asarray(trajectory[k], float) for k in states])), axis=1)
    last, before = size[t > t[-1] - window], size[(t > t[-1] - 2 * window) & (t <= t[-1] - window)]
    return not bool(last.max() < before.max())


def largest_delay(setup, survives, bracket, tol: float, hold: float) -> dict:
    """The largest ``delay.seconds`` in ``bracket`` with which the run of ``setup`` (its output held on
    the grid ``hold``) ``survives(result)``, bisected to ``tol`` (assuming one threshold):
    ``{'tau', 'runs', 'engine', 'bound'}``, ``bound`` ``'lower'`` when even ``bracket[1]`` is survived
    (``tau`` is then that end), ``'none'`` when ``bracket[0]`` is not (``tau`` NaN), else ``''``."""
    from dataclasses import replace

    from pipeline.model.delay import from_config
    from pipeline.sim.simulate import simulate

    engines: set[str] = set()
    count = [0]

    def ok(tau: float) -> bool:
        result = simulate(replace(setup, delay=from_config({"seconds": tau, "hold": hold}, setup.controller.sample_time)))
        count[0] += 1
        engines.add(result.engine)
        return bool(survives(result))

    lo, hi = (float(v) for v in bracket)
    out = {"runs": 0, "engine": ""}
    if not ok(lo):
        out.update(tau=math.nan, bound="none")
    elif ok(hi):
        out.update(tau=hi, bound="lower")
    else:
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        out.update(tau=0.5 * (lo + hi), bound="")
    out.update(runs=count[0], engine="+".join(sorted(engines)))
    return out


def engine_critical_delay(setup, s: Mapping, hold: float) -> dict:
    """The critical delay of the closed loop ``setup`` (a :class:`~pipeline.sim.loop.Setup`, its
    controller continuous) simulated by the project's engine with ``delay.seconds`` (the output held
    on the grid ``hold``), over ``s['t_end']``: :func:`largest_delay` in ``s['bracket']`` to ``s['tol']`` on
    the rule of :func:`decays`, a run that falls or fails counting as not decaying.
    ``{'tau', 'runs', 'engine'}``."""
    from dataclasses import replace

    out = largest_delay(replace(setup, t_end=float(s["t_end"])), lambda r: r.outcome == "ok" and not grows(
        r.columns, setup.plant.state_names, s["window"]), s["bracket"], s["tol"], hold)
    if out["bound"]:
        raise ValueError(f"the engine's critical delay is not inside the bracket {list(s['bracket'])} s")
    return out
