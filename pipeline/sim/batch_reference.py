"""The yardstick of the compiled batch engine: a hand-specialised compiled RK4 of one loop.

Issue 13 measures the batch engine (:func:`pipeline.sim.compiled.batch_compiled`) against "the
compiled fixed-step reference": the region-of-attraction grid of the nonlinear cart-pendulum under
(4.19), fixed-step RK4 at the batch step, both cores. :func:`reference_batch` is that reference,
written as the fastest honest kernel of exactly this loop -- the state in four local floats, the
parameters unpacked once, no dispatch, no arrays in the step -- so ``make bench`` can time it next
to the engine in the same process and report their ratio on the same machine at the same moment.

It is not a second model: it calls the model's own functions (``cart_pendulum.affine_terms``,
``state_derivative``, ``feedback_linearization.new_input``, ``linearizing_input``,
``lyapunov_term``, ``cos_margin``), compiled inline. It stops a run at the step where the fall
or the singularity margin reaches 0 or the state leaves the blow-up guard (a start already at a
limit takes no step), as the engine does (the engine then also
refines the event time, once per run, which does not matter for the timing), and returns the
outcome codes so the bench can check it integrates the same runs as the engine.
"""
from __future__ import annotations

import math
import time

import numba
import numpy as np

from pipeline.model.controllers import feedback_linearization as fl
from pipeline.model.plants import cart_pendulum as cp
from pipeline.sim import compiled
from pipeline.sim.runs import batch_steps

_inline = numba.njit(inline="always", cache=True, error_model="numpy")
_affine = _inline(cp.affine_terms)
_deriv = _inline(cp.state_derivative)
_nu = _inline(fl.new_input)
_lin = _inline(fl.linearizing_input)
_lyap = _inline(fl.lyapunov_term)
_cos_margin = _inline(fl.cos_margin)


@numba.njit(inline="always", cache=True, error_model="numpy")
def _f(x, xd, th, thd, r, P, C):
    """The closed loop's derivative: plant (3.29) under (4.19), the same model functions."""
    s, c = math.sin(th), math.cos(th)
    f2, g2, f4, g4 = _affine(s, c, xd, thd, P[0], P[1], P[2], P[3], P[4], P[5], P[6])
    nu = _nu(th, thd, C[0], C[1])
    u = _lin(nu, f4, g4) + C[6] * _lyap(x - r, xd, nu, f2, g2, f4, g4, C[3], C[4], C[5])
    return _deriv(xd, thd, f2, g2, f4, g4, u)


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _kernel(z0, P, C, rs, dt, fall_angle, blowup, code, steps):
    h2, h6 = 0.5 * dt, dt / 6.0
    guard = C[2]
    for i in numba.prange(z0.shape[0]):
        x, xd, th, thd = z0[i, 0], z0[i, 1], z0[i, 2], z0[i, 3]
        c = 0
        if _cos_margin(math.cos(th), guard) <= 0.0:  # a start already at a limit: no step
            c = 2
        elif fall_angle - abs(th) <= 0.0:
            c = 1
        k = 0
        while c == 0 and k < rs.size:
            r = rs[k]
            a1, b1, c1, d1 = _f(x, xd, th, thd, r, P, C)
            a2, b2, c2, d2 = _f(x + h2 * a1, xd + h2 * b1, th + h2 * c1, thd + h2 * d1, r, P, C)
            a3, b3, c3, d3 = _f(x + h2 * a2, xd + h2 * b2, th + h2 * c2, thd + h2 * d2, r, P, C)
            a4, b4, c4, d4 = _f(x + dt * a3, xd + dt * b3, th + dt * c3, thd + dt * d3, r, P, C)
            x += h6 * (a1 + 2.0 * (a2 + a3) + a4)
            xd += h6 * (b1 + 2.0 * (b2 + b3) + b4)
            th += h6 * (c1 + 2.0 * (c2 + c3) + c4)
            thd += h6 * (d1 + 2.0 * (d2 + d3) + d4)
            k += 1
            if not (abs(x) < blowup and abs(xd) < blowup and abs(th) < blowup and abs(thd) < blowup):  # or NaN
                c = 3
                break
            if _cos_margin(math.cos(th), guard) <= 0.0:
                c = 2
                break
            if fall_angle - abs(th) <= 0.0:
                c = 1
                break
        code[i], steps[i] = c, k


def reference_batch(setup, x0: np.ndarray, dt: float, n_jobs: int) -> dict:
    """Integrate the starts ``x0`` (``(N, 4)``) of a cart-pendulum + ideal actuator + (4.19)
    ``setup`` with the reference kernel on ``n_jobs`` threads: wall and CPU seconds, run-steps
    and the outcome code of every run (``pipeline.sim.batch.EVENTS`` order)."""
    law, plant, actuator = compiled.parts(setup)
    if (plant.derivative, setup.actuator.name, setup.controller.name) != (cp.derivative, "ideal", "io_lyapunov") \
            or actuator.params[0] != math.inf or setup.noise:
        raise ValueError("the reference kernel is the cart-pendulum under (4.19), ideal actuator, no noise")
    pp, cpar = plant.params, law.params
    n_steps = batch_steps(setup.t_end, dt)
    rs = np.array([setup.reference((k + 0.5) * dt) for k in range(n_steps)], dtype=float)
    z0 = np.ascontiguousarray(x0, dtype=float)
    code, steps = np.zeros(len(z0), dtype=np.int64), np.zeros(len(z0), dtype=np.int64)
    P, C = tuple(float(v) for v in pp[:7]), tuple(float(v) for v in cpar[:7])
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS if n_jobs < 0 else
                          max(1, min(n_jobs, numba.config.NUMBA_NUM_THREADS)))
    with compiled.kernel_call(_kernel, "the benchmark's reference kernel"):  # load (or compile), outside the timing
        _kernel(z0[:1], P, C, rs[:1], dt, float(setup.fall_angle), compiled.BLOWUP, code[:1], steps[:1])
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    with np.errstate(all="ignore"):
        _kernel(z0, P, C, rs, float(dt), float(setup.fall_angle), compiled.BLOWUP, code, steps)
    return {"wall_seconds": time.perf_counter() - t_wall, "cpu_seconds": time.process_time() - t_cpu,
            "run_steps": int(steps.sum()), "code": code}
