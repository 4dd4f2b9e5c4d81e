"""The compiled batch engine: :mod:`pipeline.sim.batch`'s fixed-step RK4, one run per thread iteration.

Same step, held signals (at the step's midpoint), event rules and sub-step refinement as the numpy
batch, the runs spread over ``n_jobs`` threads by ``numba.prange``; outcomes agree run by run.

Why it is written on tuples of floats, not arrays: in a jitted function every array argument is
reference-counted on entry and exit (an atomic increment/decrement of its meminfo), and a packed
setup of a handful of arrays passed through ~40 small calls per RK4 step spent most of the step
on that bookkeeping -- on the *same* meminfos from every thread. Here the setup's numbers are
unpacked once per run into tuples (plant ``P``, actuator ``AP``, controller ``C``; the loop's
sizes ``KD`` are compile-time constants), the closed-loop state is a ``NZ``-tuple, and every
per-step function takes and returns only floats and tuples: nothing is counted, nothing allocated, and LLVM sees plain
arithmetic. The controller's law, the plant's equations and the actuator (their ``compiled_law``,
``compiled_plant``, ``compiled_actuator``) are compiled into the kernel, one kernel per law, plant
and actuator (:mod:`pipeline.sim.kernels`), and so are the loop's sizes (the layout ``K_*``): the
compiler sees the one loop the kernel integrates, nothing to dispatch on (docs/engines.md).

The equations are the model's own module-level functions, compiled inline: no second copy.
Supported: any plant of 4 states, actuator of at most 2 states and controller with a compiled law of
one internal state, or up to :data:`MAX_VECTOR` with ``CompiledLaw.vector`` (an estimator's states, handed to
the law as a tuple); anything else runs on the numpy batch (:func:`batch_supports` says why).
"""
from __future__ import annotations

import functools
import hashlib
import math
import sys
import time

import numba
import numpy as np
from numba.cpython.unsafe.tuple import tuple_setitem

from pipeline.sim import compiled as cm
from pipeline.sim import kernels
from pipeline.sim.loop import BLOWUP, ClosedLoop
from pipeline.sim.runs import EVENTS, BatchNoise, BatchResult, batch_steps, breakpoints_on_grid, record_buffer

_inline = numba.njit(cache=True, error_model="numpy", inline="always")

#: the closed-loop state tuple: 4 plant states + 2 actuator states + 1 controller state; a vector law's
#: kernel is longer, 4 + the actuator's + the law's states (:func:`tuple_width`)
NZ = 7
#: the most internal states of a vector law (CompiledLaw.vector) the kernel holds
MAX_VECTOR = 8
# the loop's sizes (KD, a compile-time constant of each kernel; K_SING: the law has a singularity margin)
K_SING, K_NA, K_NC, K_M, K_ANGLE, K_CART = range(6)
#: with a progress label, a batch goes in at least this many slices of its runs, a line after each
PROGRESS_CHUNKS = 10
#: a batch goes in slices of its runs of at most about this many run-steps, with or without progress:
#: the kernel holds the interpreter, so a signal's handler (Ctrl-C) runs only between two slices, and
#: a slice of this size takes a fraction of a second (docs/performance.md: wall µs per run-step)
SLICE_RUN_STEPS = 2_000_000
#: the shared-terms kernel (see _kernels_for): compile-time constants of its copies
SHARED, MODEL_AT, MODEL_LEN = False, 0, 0
#: zeros of the plant's parameter count (a compile-time constant of each kernel: the tuple's length)
P0 = ()


# --- the closed loop on tuples -----------------------------------------------------------------

# The law's, plant's and actuator's functions and the loop's sizes, compile-time constants of each
# copy of the templates below (_kernels_for); None here: the templates are never compiled as they are.
LAW = MARGIN = UPDATE = DERIV = APPLY = KD = None
#: the encoders' steps of the four plant states (0.0: exact), constants of a kernel that quantizes (QUANT)
QUANT, RES = False, (0.0, 0.0, 0.0, 0.0)
#: the kernel reads its outputs into a delay ring (pipeline.model.delay): a constant, so that a loop
#: without a delay carries none of the ring's code (what the ring cost the ROA grid: docs/performance.md)
DELAYED = False


def _meas(z, off):
    """The measured plant state: ``z + off``, quantized where ``RES`` has a step (as
    :func:`pipeline.sim.compiled._measure`, by the same :func:`pipeline.model.sensors.quantize`)."""
    y = (z[0] + off[0], z[1] + off[1], z[2] + off[2], z[3] + off[3])
    if QUANT:
        for q in range(4):
            if RES[q] != 0.0:
                y = tuple_setitem(y, q, cm._quantize(y[q], RES[q]))
    return y


#: zeros of the kernel's state tuple (its length the kernel's NZ) and of a vector law's states
Z0 = (0.0,) * NZ
XC0 = ()
#: the slots of the state tuple the loop uses (4 + the actuator's + the law's states); the others stay
#: 0.0 and are neither integrated nor checked, so the compiler drops their arithmetic
NUSED = NZ


def _xc_one(z, at):
    """The controller's state as a scalar law reads it: the float at ``at`` (0.0 without a state)."""
    return z[at] if KD[K_NC] else 0.0


def _xc_all(z, at):
    """A vector law's states (CompiledLaw.vector): the tuple of ``len(XC0)`` floats from ``at``."""
    xc = XC0
    for q in range(len(XC0)):
        xc = tuple_setitem(xc, q, z[at + q])
    return xc


def _dxc_one(dz, at, d):
    """``dz`` with a scalar law's state derivative ``d`` at ``at`` (none without a state)."""
    return tuple_setitem(dz, at, d) if KD[K_NC] else dz


def _dxc_all(dz, at, d):
    """``dz`` with a vector law's state derivatives (the tuple ``d``) from ``at``."""
    for q in range(len(XC0)):
        dz = tuple_setitem(dz, at + q, d[q])
    return dz


_xc, _dxc = _xc_one, _dxc_one  # each kernel's copy sees the pair of its law (_STATE)


def _rhs(z, off, r, u_in, held, uh, P, AP, C):
    """The closed loop's derivative (an ``NZ``-tuple): :func:`pipeline.sim.compiled._loop` on tuples."""
    y = (z[0], z[1], z[2], z[3]) if SHARED else _meas(z, off)
    na = KD[K_NA]
    xc = _xc(z, 4 + na)
    if held:
        u0, u1 = uh
    else:
        u0, u1 = LAW(y, xc, r, C)
    u0 += u_in
    u1 += u_in
    f0, f1, a0, a1, _, _, _ = APPLY(z, z[4], z[5], u0, u1, AP)
    d0, d1, d2, d3 = DERIV(z, f0, f1, P)
    dz = tuple_setitem(tuple_setitem(tuple_setitem(tuple_setitem(Z0, 0, d0), 1, d1), 2, d2), 3, d3)
    if na:
        dz = tuple_setitem(dz, 4, a0)
    if na == 2:
        dz = tuple_setitem(dz, 5, a1)
    return _dxc(dz, 4 + na, UPDATE(y, xc, r, C))  # the controller's internal state(s)


def _axpy(z, a, k):
    """``z + a k`` on the used slots (a template: ``NUSED`` is its kernel's)."""
    out = z
    for q in range(NUSED):
        out = tuple_setitem(out, q, z[q] + a * k[q])
    return out


def _rk4(z, h, off, r, u_in, held, uh, P, AP, C):
    """One classical RK4 step (pipeline.sim.batch._rk4, the same operations in the same order) with
    the signals held over it. The four stages are written out, each its own inlined copy of
    :func:`_rhs`: the kernel compiles slower than with one loop around a single call, and integrates
    faster (the compiler schedules across the stages); both measured in docs/performance.md."""
    k1 = _rhs(z, off, r, u_in, held, uh, P, AP, C)
    k2 = _rhs(_axpy(z, 0.5 * h, k1), off, r, u_in, held, uh, P, AP, C)
    k3 = _rhs(_axpy(z, 0.5 * h, k2), off, r, u_in, held, uh, P, AP, C)
    k4 = _rhs(_axpy(z, h, k3), off, r, u_in, held, uh, P, AP, C)
    w = h / 6.0
    out = z
    for q in range(NUSED):
        out = tuple_setitem(out, q, z[q] + w * (k1[q] + 2.0 * (k2[q] + k3[q]) + k4[q]))
    return out


def _margins(z, off, C, fall_angle, track):
    """``(fall margin, singularity margin, end-stop margin)`` of one state (pipeline.sim.batch._margins)."""
    angle, cart = KD[K_ANGLE], KD[K_CART]
    fall = 1.0 if angle < 0 else fall_angle - abs(z[angle])
    stop = 1.0 if cart < 0 else track - abs(z[cart])  # pipeline.model.track.track_margin
    if KD[K_SING]:
        return fall, MARGIN(_meas(z, off), C), stop
    return fall, 1.0, stop


@_inline
def _crossing(m0, m1):
    """pipeline.sim.batch._crossing for one run."""
    f = m0 / (m0 - m1) if m0 > m1 else 1.0
    return min(max(f, 0.0), 1.0)


def _events(m0_fall, m0_sing, m0_stop, z1, off, C, fall_angle, track):
    """pipeline.sim.batch._events for one run: ``(code, fraction, fall, singularity and end-stop margins)``."""
    m1_fall, m1_sing, m1_stop = _margins(z1, off, C, fall_angle, track)
    for q in range(NUSED):
        if not abs(z1[q]) < BLOWUP:  # also NaN
            return 3, 1.0, m1_fall, m1_sing, m1_stop
    has_sing = KD[K_SING] != 0
    f_fall = _crossing(m0_fall, m1_fall) if m1_fall <= 0 else np.inf
    f_sing = _crossing(m0_sing, m1_sing) if has_sing and m1_sing <= 0 else np.inf
    f_stop = _crossing(m0_stop, m1_stop) if KD[K_CART] >= 0 and m1_stop <= 0 else np.inf
    if f_stop < min(f_fall, f_sing):  # the end stop strictly first
        return 4, f_stop, m1_fall, m1_sing, m1_stop
    if f_sing < f_fall:
        return 2, f_sing, m1_fall, m1_sing, m1_stop
    if math.isfinite(f_fall):
        return 1, f_fall, m1_fall, m1_sing, m1_stop
    return 0, min(min(f_fall, f_sing), f_stop), m1_fall, m1_sing, m1_stop


def _batch(i0, i1, z0, pp_runs, AP, C, dt, n_steps, rs, us, noise_idx, noise_ts, noise, sample_every,
           fall_angle, track, n_sub, depth, rec_every, rec, out_code, out_t, out_z, out_peak, out_steps,
           delay_every, delay_shift, vel_idx, vel_par):
    """Runs ``i0 .. i1 - 1`` of a batch (see :func:`batch_compiled`), in parallel."""
    for i in numba.prange(i0, i1):
        _run(i, z0, pp_runs, AP, C, dt, n_steps, rs, us, noise_idx, noise_ts, noise, sample_every, fall_angle, track,
             n_sub, depth, rec_every, rec, out_code, out_t, out_z, out_peak, out_steps, delay_every, delay_shift,
             vel_idx, vel_par)


def _run(i, z0, pp_runs, AP, C, dt, n_steps, rs, us, noise_idx, noise_ts, noise, sample_every, fall_angle, track,
         n_sub, depth, rec_every, rec, out_code, out_t, out_z, out_peak, out_steps, delay_every, delay_shift,
         vel_idx, vel_par):
    """Run ``i`` of :func:`_batch` (a function of its own: the parallel loop's analysis stays out of it).

    One call site of the step (:func:`_rk4`, inlined): the run's loop either takes its next step
    (``lvl < 0``) or re-takes the step that had an event in ``n_sub`` sub-steps, the one holding
    the first event again, ``depth`` levels (``lvl`` the level, ``j`` the sub-step), as
    pipeline.sim.batch._refine does -- so the step is compiled once.
    """
    angle = KD[K_ANGLE]
    has_sing = KD[K_SING] != 0
    nz = out_z.shape[1]
    n_noise, width = (0 if SHARED else noise_idx.size), noise.shape[2]
    held = sample_every > 0 or delay_every > 0
    # the delay (pipeline.model.delay): the outputs read every delay_every steps, in flight for delay_shift
    # steps, in a ring of the run's own
    n_ring = delay_shift // delay_every + 2 if delay_every > 0 else 1
    ring = np.zeros((n_ring, 2))
    vel = np.zeros((max(vel_idx.shape[0], 1), 2))  # sensors.velocity=difference: last reading, estimate
    pr = pp_runs[i]
    P = P0  # the run's plant parameters, as a tuple of P0's length
    for q in range(len(P0)):
        P = tuple_setitem(P, q, pr[q])
    if SHARED:  # the law's model is this plant: its numbers the plant's own, so LLVM computes their terms once
        for q in range(MODEL_LEN):
            C = tuple_setitem(C, MODEL_AT + q, P[q])
    z = Z0
    for q in range(len(Z0)):
        z = tuple_setitem(z, q, z0[i, q])
    uh = (0.0, 0.0)
    peak = abs(z[angle]) if angle >= 0 else 0.0
    off = (0.0, 0.0, 0.0, 0.0)
    code, t_ev, steps = 0, np.nan, 0
    mf, ms, mt = 1.0, 1.0, 1.0
    r, u_in, t = 0.0, 0.0, 0.0
    # the step taken: from zin (margins a_f, a_s, a_t) by hh; refinement state: the event so far
    zin, a_f, a_s, a_t, hh = z, 1.0, 1.0, 1.0, dt
    c, f, z_at, base, scale = 0, 0.0, z, 0.0, 1.0
    lvl, j = -1, 0
    k = -1  # -1: the start, checked with the first step's signals
    while True:
        if lvl < 0:
            if k >= n_steps:
                break
            t = max(k, 0) * dt
            if n_noise:  # the measurement offsets held over this step (no list: nothing allocated)
                o0 = o1 = o2 = o3 = 0.0
                for q in range(n_noise):
                    kq = min(int((t + 0.5 * dt) / noise_ts[q]), width - 1)
                    v, at = noise[i, q, max(kq, 0)], noise_idx[q]
                    if at == 0:
                        o0 = v
                    elif at == 1:
                        o1 = v
                    elif at == 2:
                        o2 = v
                    else:
                        o3 = v
                off = (o0, o1, o2, o3)
            if k < 0:
                mf, ms, mt = _margins(z, off, C, fall_angle, track)
                if has_sing and ms <= 0:
                    code, t_ev = 2, 0.0
                    break
                if mf <= 0:
                    code, t_ev = 1, 0.0
                    break
                if KD[K_CART] >= 0 and mt <= 0:  # a start beyond an end stop
                    code, t_ev = 4, 0.0
                    break
                k = 0
                continue
            r, u_in = rs[k], us[k]
            if DELAYED:
                if k % delay_every == 0:
                    y = _meas(z, off)
                    for q in range(vel_idx.shape[0]):
                        pos = y[vel_idx[q, 0]]
                        if k == 0:
                            vel[q, 0], vel[q, 1] = pos, 0.0
                        v = cm._differenced(pos, vel[q, 0], vel[q, 1], vel_par[0], vel_par[1])
                        vel[q, 0], vel[q, 1] = pos, v
                        y = tuple_setitem(y, vel_idx[q, 1], v)
                    u0, u1 = LAW(y, _xc(z, 4 + KD[K_NA]), r, C)
                    slot = (k // delay_every) % n_ring
                    ring[slot, 0], ring[slot, 1] = u0, u1
                if k >= delay_shift:
                    slot = ((k - delay_shift) // delay_every) % n_ring
                    uh = (ring[slot, 0], ring[slot, 1])
                else:
                    uh = (0.0, 0.0)
            elif held and k % sample_every == 0:
                y = _meas(z, off)
                uh = LAW(y, _xc(z, 4 + KD[K_NA]), r, C)
            zin, a_f, a_s, a_t, hh = z, mf, ms, mt, dt
        z1 = _rk4(zin, hh, off, r, u_in, held, uh, P, AP, C)
        c1, f1, b_f, b_s, b_t = _events(a_f, a_s, a_t, z1, off, C, fall_angle, track)
        if lvl < 0:
            steps += 1
            if c1 == 0:
                z, mf, ms, mt = z1, b_f, b_s, b_t
                if angle >= 0:
                    peak = max(peak, abs(z[angle]))
                if rec_every > 0 and (k + 1) % rec_every == 0:
                    row = (k + 1) // rec_every
                    for q in range(nz):
                        rec[row, q, i] = z[q]
                k += 1
                continue
            c, f, z_at, base, scale = c1, f1, z1, 0.0, 1.0
            if depth > 0:  # refine: level 0 starts where this step started
                lvl, j, hh = 0, 0, dt / n_sub
                continue
        elif c1 > 0:  # the event is in sub-step j: refine that one, one level down
            c, f, z_at = c1, base + scale * (j + f1) / n_sub, z1
            base += scale * j / n_sub
            scale /= n_sub
            lvl += 1
            if lvl < depth:  # zin and its margins are the sub-step's start
                j, hh = 0, hh / n_sub
                continue
        else:
            zin, a_f, a_s, a_t = z1, b_f, b_s, b_t
            j += 1
            if j < n_sub:
                continue
        # the event: at t + dt f, the state where it was found
        code, t_ev, z = c, t + dt * f, z_at
        if angle >= 0:
            peak = max(peak, min(abs(z[angle]), fall_angle))
        break
    out_code[i], out_t[i], out_peak[i], out_steps[i] = code, t_ev, peak, steps
    for q in range(nz):
        out_z[i, q] = z[q]


_INLINE, _PARALLEL = {"inline": "always"}, {"parallel": True}
_TEMPLATES = {"_meas": (_meas, _INLINE), "_rhs": (_rhs, _INLINE), "_axpy": (_axpy, _INLINE), "_rk4": (_rk4, _INLINE),
              "_margins": (_margins, _INLINE), "_events": (_events, _INLINE), "_run": (_run, {})}
#: a scalar and a vector law's reading and writing of its state (CompiledLaw.vector), compiled before _rhs
_STATE = {False: {"_xc": (_xc_one, _INLINE), "_dxc": (_dxc_one, _INLINE)},
          True: {"_xc": (_xc_all, _INLINE), "_dxc": (_dxc_all, _INLINE)}}


def tuple_width(kd: tuple) -> int:
    """The length of a kernel's state tuple: :data:`NZ`, or 4 + the actuator's + a vector law's states."""
    return max(NZ, 4 + kd[K_NA] + kd[K_NC])


def kernels_for(law, plant, actuator, kd: tuple, shared: bool = False, resolution: tuple = (),
                delayed: bool = False):
    """The batch kernel with ``law``'s, ``plant``'s and ``actuator``'s functions (their
    :func:`pipeline.sim.compiled.parts`) and the loop's sizes ``kd`` (layout ``K_*``, :func:`pack_kinds`)
    compiled in, made once per such loop and process.

    ``shared``: for a law whose model is the simulated plant (``law.model_at``, its numbers equal
    the plant's) measuring the true state. The law is then handed the plant's own numbers and state,
    so that the compiler computes the model terms the law and the plant both evaluate once
    (``affine_terms`` (4.4) in (4.7), (4.19)): the same values, one evaluation fewer per step.
    ``delayed``: the loop has an input delay (a kernel of its own, :data:`DELAYED`)."""
    fns = (law.output, law.margin, law.update, plant.derivative, actuator.apply)
    return _kernels(fns, kernels.tree_key(*fns), tuple(kd), len(plant.params),
                    law.model_at if shared else None, bool(law.vector), tuple(float(v) for v in resolution),
                    bool(delayed))


@functools.cache
def _kernels(fns, key, kd, n_params, model_at, vector=False, resolution=(), delayed=False):
    output, margin, update, deriv, apply = (kernels.jit_tree(f, key, True) for f in kernels.with_defaults(fns))
    constants = {"LAW": output, "MARGIN": margin, "UPDATE": update, "DERIV": deriv,
                 "APPLY": apply, "KD": kd, "P0": (0.0,) * n_params, "Z0": (0.0,) * tuple_width(kd),
                 "NUSED": 4 + kd[K_NA] + kd[K_NC],
                 "XC0": (0.0,) * (kd[K_NC] if vector else 0)}
    tag = f"{key}_{''.join(str(k + 1) for k in kd)}_{n_params}"  # the sizes, one digit each (-1: none, as 0)
    if model_at is not None:
        constants.update(SHARED=True, MODEL_AT=model_at, MODEL_LEN=n_params)
        tag += f"_shared{model_at}"
    if any(resolution):  # the encoders' steps compiled in: a kernel of their own
        constants.update(QUANT=True, RES=tuple(resolution))
        tag += "_q" + hashlib.sha256(repr(resolution).encode()).hexdigest()[:8]
    if vector:
        tag += "_vector"
    if delayed:
        constants["DELAYED"] = True
        tag += "_delayed"
    return kernels.specialise({**_STATE[vector], **_TEMPLATES, "_batch": (_batch, _PARALLEL)}, constants,
                              tag)["_batch"]


def pack_kinds(setup, ints=None) -> tuple:
    """The loop's sizes (layout ``K_*``) of a setup (``ints``: its :func:`pipeline.sim.compiled.pack`)."""
    ints = cm.pack(setup)[0] if ints is None else ints
    return tuple(int(ints[i]) for i in (cm.I_SING, cm.I_NA, cm.I_NC, cm.I_M, cm.I_ANGLE, cm.I_CART))


def batch_supports(setup, runs) -> str | None:
    """None if :func:`batch_compiled` integrates these runs; else why not (the numpy batch does)."""
    why = cm.supports(setup)
    if why:
        return why
    if setup.coulomb is not None:
        return ("stick-slip friction or an inelastic end stop (plant.coulomb, track.stop) switches modes at events, "
                "which the batch kernel does not")
    ints = cm.pack(setup)[0]
    vector = cm.law_of(setup.controller).vector
    if ints[cm.I_NP] != 4 or ints[cm.I_NC] > (MAX_VECTOR if vector else 1):
        return (f"a closed loop larger than the batch kernel's state (4 plant states, a law's one state or "
                f"up to {MAX_VECTOR} with CompiledLaw.vector)")
    return None


def slices(n_runs: int, n_steps: int, threads: int, progress: bool) -> int:
    """How many slices :func:`batch_compiled` cuts ``n_runs`` runs of ``n_steps`` steps into: enough for
    at most :data:`SLICE_RUN_STEPS` run-steps each, but not so many that a slice has fewer runs than
    threads; with progress at least :data:`PROGRESS_CHUNKS`."""
    by_work = min(-(-n_runs * max(n_steps, 1) // SLICE_RUN_STEPS), n_runs // max(threads, 1))
    return max(by_work, PROGRESS_CHUNKS if progress else 1, 1)


def batch_compiled(setup, runs, dt: float, record: bool, substeps: tuple[int, int], n_jobs: int,
                   progress: str | None = None, deadline: float | None = None):
    """:func:`pipeline.sim.batch.simulate_batch`'s fixed-step RK4 batch, compiled and parallel over runs
    (``n_jobs`` threads; -1: every core). The runs go in slices of at most :data:`SLICE_RUN_STEPS`
    run-steps, so that a signal is handled within a slice; with a ``progress`` label in at least
    :data:`PROGRESS_CHUNKS` slices, a line on stderr after each (the kernel cannot print). Past
    ``deadline`` (``time.monotonic()``) the slices not started end ``solver_failed`` at their start."""
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    n_runs = len(runs)
    x0 = runs.x0
    n_steps = batch_steps(setup.t_end, dt)
    loop = ClosedLoop(setup)
    breakpoints_on_grid(loop, dt)
    s = loop.s
    sample_every = 0
    if s.controller.sample_time:
        q = s.controller.sample_time / dt
        if abs(q - round(q)) > 1e-6:
            raise ValueError(f"batch dt = {dt:g} s does not divide the controller's sample time")
        sample_every = int(round(q))
    delay_every, delay_shift = s.delay.steps(dt) if s.delay is not None else (0, 0)
    found = cm.parts(setup)
    law, plant, actuator = found
    ints, pp, ap = cm.pack(setup, found)[:3]
    kd = pack_kinds(setup, ints)
    if runs.params is not None:
        pp_runs = np.array([runs.make_plant(p).compiled_plant().params for p in runs.params], dtype=float)
    else:
        pp_runs = np.repeat(np.array(pp, dtype=float)[None, :], n_runs, axis=0)
    mids = (np.arange(n_steps) + 0.5) * dt
    rs = s.reference.at(mids)
    us = s.input.at(mids)
    names = list(setup.noise)
    noise_idx = np.array([s.plant.index(k) for k in names], dtype=np.int64)
    noise_ts = np.array([setup.noise[k].sample_time for k in names], dtype=float)
    rows = []
    for k in names:
        if k in runs.noise_seeds:
            rows.append(BatchNoise.from_seeds(setup.noise[k], runs.noise_seeds[k], setup.t_end).samples)
        else:
            rows.append(np.repeat(setup.noise[k].samples[None, :], n_runs, axis=0))
    width = max([r.shape[1] for r in rows], default=1)
    noise = np.zeros((n_runs, len(names), width))
    for j, r in enumerate(rows):
        noise[:, j, :r.shape[1]] = r
        noise[:, j, r.shape[1]:] = r[:, -1:]
    xa0 = np.asarray(s.actuator.initial_state(x0.T), dtype=float)
    if xa0.ndim == 1:
        xa0 = np.repeat(xa0[:, None], n_runs, axis=1)
    z0 = np.vstack((x0.T, xa0.reshape(loop.na, n_runs), np.zeros((loop.nc, n_runs)))).T
    nz = z0.shape[1]
    z0 = np.ascontiguousarray(np.hstack((z0, np.zeros((n_runs, tuple_width(kd) - nz)))))
    rec_every, t_rec, rec = 0, None, np.zeros((1, nz, 1))
    if record:
        rec_every, t_rec, rec = record_buffer(s.dt_out, dt, n_steps, nz, n_runs)
        rec[0] = z0[:, :nz].T
    code = np.zeros(n_runs, dtype=np.int64)
    t_event, peak = np.full(n_runs, np.nan), np.zeros(n_runs)
    z_final = np.zeros((n_runs, nz))
    steps = np.zeros(n_runs, dtype=np.int64)
    threads = numba.config.NUMBA_NUM_THREADS if n_jobs < 0 else max(1, min(n_jobs, numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(threads)
    # the law's parameters as the law gave them (its functions see the same p on both engines)
    pp_runs, cpar = np.ascontiguousarray(pp_runs, dtype=float), tuple(law.params or (0.0,))
    n_model = len(plant.params)
    shared = bool(law.model_at is not None and not names and not s.resolution and np.all(pp_runs[:, :n_model] == np.array(
        law.params[law.model_at:law.model_at + n_model])))
    kernel = kernels_for(law, plant, actuator, kd, shared, s.resolution, delay_every > 0)
    cuts = np.linspace(0, n_runs, slices(n_runs, n_steps, threads, bool(progress)) + 1).round().astype(int)
    unfinished = 0
    for i0, i1 in zip(cuts[:-1], cuts[1:]):
        if deadline is not None and time.monotonic() > deadline:  # the command's budget is spent
            unfinished = n_runs - int(i0)
            code[i0:], t_event[i0:], z_final[i0:] = EVENTS.index("solver_failed"), 0.0, z0[i0:, :nz]
            if s.plant.angle_state:
                peak[i0:] = np.abs(x0[i0:, s.plant.index(s.plant.angle_state)])
            if record:
                rec[1:, :, i0:] = np.nan  # not integrated: as after an event
            break
        with cm.kernel_call(kernel, f"the batch engine for {setup.plant.name} + {setup.actuator.name} + "
                                    f"{setup.controller.name} (regions of attraction, Monte Carlo)"):
            kernel(int(i0), int(i1), z0, pp_runs, ap, cpar, float(dt), n_steps, rs, us, noise_idx, noise_ts,
                   noise, sample_every, float(s.fall_angle), float(s.track), int(substeps[0]), int(substeps[1]), rec_every, rec, code,
                   t_event, z_final, peak, steps, delay_every, delay_shift, *cm.velocity_pack(s))
        if progress:
            print(f"{progress}: {i1}/{n_runs} runs done, {time.perf_counter() - t_wall:5.1f} s",
                  file=sys.stderr, flush=True)
    return BatchResult(outcome=np.array(EVENTS, dtype=object)[code], t_event=t_event, z_final=z_final,
                       peak_abs_angle=peak, state_names=tuple(setup.plant.state_names), x0=x0, dt=dt,
                       t_end=setup.t_end, wall_seconds=time.perf_counter() - t_wall, steps=n_steps,
                       run_steps=int(steps.sum()), cpu_seconds=time.process_time() - t_cpu, t_rec=t_rec,
                       rec=rec if record else None, engine="compiled", unfinished=unfinished)
