"""The compiled closed-loop engine (``sim.engine: compiled``): numba, cached on disk.

The controller, the plant and the actuator are the model's own: each hands the engine plain functions
and a flat parameter tuple (``compiled_law()``, ``compiled_plant()``, ``compiled_actuator()``: the
protocols :class:`~pipeline.model.controllers.base.CompiledLaw`,
:class:`~pipeline.model.plants.base.CompiledPlant`, :class:`~pipeline.model.actuators.CompiledActuator`),
and the engine compiles one kernel per law, plant and actuator (:mod:`pipeline.sim.kernels`), which
calls them directly. It imports no model module and names no model class.

The machine code is cached on disk (``.cache/numba`` in the project, or ``$NUMBA_CACHE_DIR``): a
fresh clone compiles each law's kernel once.

Single run (:func:`simulate_compiled`): adaptive Dormand-Prince 5(4) with scipy's RK45
error norm, step control and 4th-order dense output, carried across the held pieces of
the signals (steps, square waves, noise samples, a sampled controller's periods) without
a restart: a step is clipped to the piece's end, the right-hand side re-evaluated with the
next piece's signals, the step size kept. Events (fall, blow-up, controller singularity)
are sign changes of their margins between step ends, located by bisection on the dense
output, as solve_ivp locates them. Outcomes and messages are those of
:func:`pipeline.sim.simulate.simulate_scipy` (the reference, ``sim.engine: scipy``).

Batches: :mod:`pipeline.sim.compiled_batch` (the same model functions, on tuples of floats).
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from pipeline.core.code_cache import default_base, safe_cache_dir
from pipeline.core.patching import replaced
from pipeline.sim.loop import (
    BLOWUP,
    FR_SIZE,
    OUTCOMES,
    ClosedLoop,
    SimResult,
    coulomb_of,
    crossed,
    engine_array,
    event_code,
    filtered_difference,
    frame,
    narrow_pulses,
    quantize,
)

_SIM = Path(__file__).resolve().parent
#: every file whose code ends up in the engines' machine code under numba's own names: the kernel
#: modules, and the two model files whose functions make bench's reference kernel inlines
#: (batch_reference; tests/test_compiled.py checks that every jitted function's file is here). The
#: kernels of a law, plant and actuator are named after a digest of their own files instead
#: (:func:`pipeline.sim.kernels.tree_key`).
SOURCES = tuple(sorted({_SIM / "compiled.py", _SIM / "compiled_batch.py", _SIM / "batch_reference.py",
                        _SIM / "kernels.py", _SIM.parent / "model" / "plants" / "cart_pendulum.py",
                        _SIM.parent / "model" / "sensors.py", _SIM.parent / "model" / "friction.py",
                        _SIM.parent / "model" / "controllers" / "feedback_linearization.py"}))


def source_key(files=SOURCES) -> str:
    """A digest of ``files``' contents: the name of the engines' cache directory.

    numba keys a cached function on its own file only, and a kernel's machine code holds the model
    functions it calls (inlined or linked in): under numba's key alone, an edited equation in
    ``pipeline/model`` would still run from the old machine code, while the scipy engine ran the new
    one (docs/engines.md)."""
    h = hashlib.sha256()
    for f in files:
        h.update(Path(f).name.encode() + b"\0" + Path(f).read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> Path:
    """``$NUMBA_CACHE_DIR`` (default ``.cache/numba`` in a checkout, the user's cache directory for an
    installed package: :func:`pipeline.core.code_cache.default_base`), one directory down per
    :func:`source_key`; a process started by one that set it inherits the keyed directory itself."""
    key = source_key()
    base = Path(os.environ.get("NUMBA_CACHE_DIR") or default_base(Path(__file__).resolve().parents[2]))
    return base if base.name == key else base / key


# numba reads the cache directory when it is imported (and again at each compilation): set it first.
# The cache is executable (pickles): used only if no one else can write it (pipeline/core/code_cache.py)
CACHE_DIR = safe_cache_dir(_cache_dir())
os.environ["NUMBA_CACHE_DIR"] = str(CACHE_DIR)

import numba  # noqa: E402
from numba.cpython.unsafe.tuple import tuple_setitem  # noqa: E402

if numba.config.CACHE_DIR != str(CACHE_DIR):  # numba was imported before this module: read it again
    numba.config.reload_config()


def _typing_registries_without_blas_check() -> None:
    """Import the one numba registry that, on import, checks that scipy's BLAS can be imported
    (``numba.np.arraymath._HAVE_BLAS``), with the check answered "yes" instead of importing it.

    numba loads its registries at a process's first compile or cache load; that check imports all of
    scipy.linalg (a large part of a compiled run's start-up, docs/performance.md) for kernels that
    call no BLAS. scipy is a pinned dependency of the project, so the answer is known. A kernel that does
    call BLAS (np.dot, np.linalg) still runs numba's real check when it is compiled: only the
    import-time probe is answered."""
    import numba.np.linalg

    with replaced("numba.np", "linalg", "ensure_blas", lambda check: lambda: None) as answered:
        import numba.np.arraymath as arraymath
    if answered:
        arraymath.ensure_blas = numba.np.linalg.ensure_blas  # the real check, for any later caller


_typing_registries_without_blas_check()

from pipeline.sim import kernels  # noqa: E402 - imports numba, after its cache directory is set

_jit = numba.njit(cache=True, error_model="numpy")  # float division: IEEE inf/NaN, no Python check

# ints layout (I_SING: the law has a singularity margin; I_NEXTRA: the actuator's outputs; I_CART: the
# cart's position state where the track has end stops, else -1)
I_SING, I_NP, I_NA, I_NC, I_M, I_ANGLE, I_NEXTRA, I_CART = range(8)
#: the most plant inputs a compiled law commands (CompiledLaw.output's two values), the most actuator
#: states and outputs a CompiledActuator has
MAX_INPUTS, MAX_ACTUATOR_STATES, MAX_OUTPUTS = 2, 2, 3
#: how many of :func:`pack`'s entries are numbers (the friction's arrays, when there, follow them)
N_NUMBERS = 6


class Unsupported(Exception):
    """The setup has a part the compiled engine does not know: integrate it with scipy."""


def parts(s) -> tuple:
    """``(law, plant, actuator)``: the setup's :class:`~pipeline.model.controllers.base.CompiledLaw`,
    :class:`~pipeline.model.plants.base.CompiledPlant` and :class:`~pipeline.model.actuators.CompiledActuator`,
    or :class:`Unsupported` naming the part that has none."""
    plant, a, m = s.plant, s.actuator, s.plant.n_inputs
    if m > MAX_INPUTS:
        raise Unsupported(f"plant {plant.name} with {m} inputs (a compiled law commands {MAX_INPUTS})")
    fp = plant.compiled_plant()
    if fp is None or fp.n_states != plant.n_states:
        raise Unsupported(f"plant {plant.name}")
    fa = a.compiled_actuator(m)
    if fa is None or fa.n_states != a.n_states or a.n_states > MAX_ACTUATOR_STATES \
            or len(a.output_names) > MAX_OUTPUTS:
        raise Unsupported(f"actuator {a.name}")
    return law_of(s.controller), fp, fa


def pack(s, found=None) -> tuple:
    """``(ints, pp, ap, cpar, track, resolution[, fr, switches])`` of a :class:`~pipeline.sim.loop.Setup`: the
    layout ``I_*``, the plant's and the actuator's parameter tuples, the law's parameters (``found``: its
    :func:`parts`), the end stops' half-length (inf: none), the encoders' step per plant state (0: exact);
    with stick-slip friction (``plant.coulomb``, pipeline/model/friction.py) also its array ``fr`` (levels,
    modes, last forces, the count of switches logged) and the log of switches ``(t, code)`` the run fills
    (one row past ``sim.limits.switches``).

    Numbers, not arrays, where the kernels only read them, and no array at all without friction: the
    kernels pass this tuple to every closed-loop evaluation, and each array in it is reference-counted
    there, at a cost that showed in a run's time (docs/performance.md)."""
    law, fp, fa = parts(s) if found is None else found
    plant, c = s.plant, s.controller
    angle = plant.index(plant.angle_state) if plant.angle_state else -1
    cart = plant.index(plant.cart_state) if math.isfinite(s.track) else -1
    ints = (int(law.margin is not None), plant.n_states, fa.n_states, c.n_states, plant.n_inputs, angle,
            len(s.actuator.output_names), cart)
    res = tuple(float(v) for v in s.resolution) + (0.0,) * (plant.n_states - len(s.resolution))
    M = (ints, fp.params or (0.0,), fa.params or (0.0,), tuple(float(v) for v in law.params or (0.0,)),
         float(s.track), res)
    if s.coulomb is None:
        return M
    fr = np.zeros(FR_SIZE)
    fr[:] = engine_array(s.coulomb)
    return (*M, fr, np.zeros((int(min(s.max_switches, 1e7)) + 1, 2)))


def law_of(c):
    """The controller's :class:`~pipeline.model.controllers.base.CompiledLaw`, or :class:`Unsupported`."""
    law = c.compiled_law()
    if law is None:
        raise Unsupported(f"controller {c.name}")
    if (c.n_states > 1 and not law.vector) or (c.n_states and law.update is None):
        raise Unsupported(f"controller {c.name} with {c.n_states} internal states (a compiled law has one, "
                          f"or several with vector=True, and its update)")
    return law


def supports(s) -> str | None:
    """None if :func:`simulate_compiled` integrates ``s``; else why not (then scipy does)."""
    # auto's LSODA (a stiff actuator) is the engine's to replace; a method asked for by name is not
    if s.method not in ("RK45", "LSODA") or (s.method == "LSODA" and s.method_explicit):
        return f"sim.method={s.method} (the compiled engine integrates Dormand-Prince 5(4) only)"
    if narrow_pulses(s):
        return "an impulse narrower than MIN_PULSE_WIDTH (delivered as a jump by the scipy path)"
    try:
        parts(s)
    except Unsupported as exc:
        return f"{exc} has no compiled form"
    return None


# --- the closed loop -----------------------------------------------------------------------

# The law's, plant's and actuator's functions, compile-time constants of each copy of the templates
# below (kernels_for); None here: the templates are never compiled as they are. VECTOR: the law's
# CompiledLaw.vector.
LAW = MARGIN = UPDATE = DERIV = APPLY = None
VECTOR = False
# The stick-slip friction's functions (``plant.coulomb``: its compiled form) and the plant states of its two
# velocities, constants of the kernels of a run with friction (COULOMB true); the others never call them
COULOMB = False
FRICTION = SWITCH = FMARGINS = None
POS_C, VEL_C, VEL_P = 0, 1, 3


_quantize = _jit(quantize)
_crossed = _jit(crossed)
_event_code = _jit(event_code)
_differenced = _jit(filtered_difference)


@_jit
def _measure(z, off, res, n_p, y):
    """The measured plant state into ``y``: ``z + off`` quantized where ``res`` has a step
    (pipeline.sim.loop.ClosedLoop.measure)."""
    for i in range(n_p):
        v = z[i] + off[i]
        y[i] = v if res[i] == 0.0 else _quantize(v, res[i])


def _xc(z, at, nc):
    """The controller's state as its law reads it: the ``nc`` states from ``z[at]`` (a view) for a
    vector law, else the one float (0.0 without a state)."""
    if VECTOR:
        return z[at:at + nc]
    return z[at] if nc else 0.0


def _command(y, xc, r, M, m, u):
    """The law's command into ``u`` (``y`` the measured plant state, ``xc`` the controller's state)."""
    u0, u1 = LAW(y, xc, r, M[3])
    u[0] = u0
    if m > 1:
        u[1] = u1


def _loop(t, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra):
    """Closed-loop derivative into ``dz``; also the measured state, command, applied input, outputs."""
    ints, pp, ap = M[0], M[1], M[2]
    n_p, na, nc, m = ints[I_NP], ints[I_NA], ints[I_NC], ints[I_M]
    _measure(z, off, M[5], n_p, y)
    xc = _xc(z, n_p + na, nc)
    if held:
        for i in range(m):
            u_cmd[i] = u_held[i]
    else:
        _command(y, xc, r, M, m, u_cmd)
    for i in range(m):
        u_cmd[i] += u_in
    f0, f1, da0, da1, e0, e1, e2 = APPLY(z, z[n_p] if na else 0.0, z[n_p + 1] if na > 1 else 0.0, u_cmd[0],
                                         u_cmd[1] if m > 1 else 0.0, ap)
    u_app[0] = f0
    if m > 1:
        u_app[1] = f1
    if na:
        dz[n_p] = da0
    if na > 1:
        dz[n_p + 1] = da1
    ne = ints[I_NEXTRA]
    if ne:
        extra[0] = e0
    if ne > 1:
        extra[1] = e1
    if ne > 2:
        extra[2] = e2
    if COULOMB:  # the plant's equations in the elements' present modes (M[6]: pipeline.model.friction)
        fr = M[6]
        dc = FRICTION(z, f0, pp, fr, fr[4], fr[5])
        for i in range(n_p):
            dz[i] = dc[i]
        fr[6], fr[7] = dc[4], dc[5]
    else:
        d = DERIV(z, f0, f1, pp)
        for i in range(n_p):
            dz[i] = d[i]
    if nc:  # the controller's internal state(s)
        if VECTOR:
            dxc = UPDATE(y, xc, r, M[3])
            for i in range(nc):
                dz[n_p + na + i] = dxc[i]
        else:
            dz[n_p + na] = UPDATE(y, xc, r, M[3])


def _margins(z, off, M, fall_angle, y):
    """``(fall margin, blow-up margin, singularity margin, end-stop margin)`` of one state."""
    ints = M[0]
    n_p = ints[I_NP]
    fall = 1.0 if ints[I_ANGLE] < 0 else fall_angle - abs(z[ints[I_ANGLE]])
    big = 0.0
    for v in z:
        big = max(big, abs(v))
    _measure(z, off, M[5], n_p, y)
    stop = 1.0 if ints[I_CART] < 0 else M[4] - abs(z[ints[I_CART]])  # pipeline.model.track.track_margin
    return fall, BLOWUP - big, MARGIN(y, M[3]) if ints[I_SING] else 1.0, stop


def _switch(t, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra, which, log):
    """A stick-slip switch of element ``which`` at ``(t, z)`` (-1: the modes made consistent at a start or
    a piece's start): the modes in ``M[6]`` and the velocities in ``z`` switched
    (pipeline.model.friction.coulomb_switch), each change logged in ``M[7]`` when ``log``. False: the
    log is full (more than ``sim.limits.switches``)."""
    fr, book = M[6], M[7]
    _loop(t, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra)
    pos, v, w, mc, mp, held = SWITCH(z, u_app[0], M[1], fr, fr[4], fr[5], which)
    z[POS_C], z[VEL_C], z[VEL_P] = pos, v, w
    moved = held != fr[10]  # the stop's impact or release: the cart's own mode change is part of it
    for el in range(3):
        if el < 2 and (fr[1 + 2 * el] == 0.0 or (el == 0 and moved)):  # an element that is off: not logged
            continue
        before = fr[10] if el == 2 else fr[4 + el]
        code = _event_code(el, before, held if el == 2 else (mc if el == 0 else mp))
        if log and code >= 0:
            n = int(fr[8])
            if n >= book.shape[0]:
                return False
            book[n, 0], book[n, 1] = t, code
            fr[8] = n + 1
    fr[4], fr[5], fr[10] = mc, mp, held
    return True


def _fmargins(z, M):
    """The friction's switch margins ``(cart, pivot, inelastic stop)`` at ``z``, from the forces of the last :func:`_loop` there."""
    fr = M[6]
    return FMARGINS(z, fr[6], fr[7], fr, fr[4], fr[5])


@_jit
def _beyond_guard(z):
    for v in z:
        if not math.isfinite(v) or abs(v) >= BLOWUP:
            return True
    return False


@_jit
def _now():
    """The clock, read through the interpreter: a signal handler pending there runs now, so a
    Ctrl-C (or SIGTERM) stops a long run within 32 steps; see :func:`_interruptible`."""
    with numba.objmode(out="float64"):
        out = time.monotonic()
    return out


# Dormand-Prince 5(4) (scipy.integrate.RK45's tableau, error estimate and dense output)
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([[0.0, 0.0, 0.0, 0.0, 0.0],
               [1 / 5, 0.0, 0.0, 0.0, 0.0],
               [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
               [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
               [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
               [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([[1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
               [0.0, 0.0, 0.0, 0.0],
               [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
               [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
               [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
               [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
               [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

# outcome codes (pipeline.sim.simulate.OUTCOMES order) and message codes (MESSAGES)
OK, FALLEN, SINGULAR, FAILED, TRACK = 0, 1, 2, 3, 4
MESSAGES = {1: "budget_start", 2: "guard", 3: "controller singular at start of piece", 4: "start_fall",
            5: "pendulum past the fall angle (on a sample)", 6: "Required step size is less than spacing "
            "between numbers.", 7: "pendulum passed the fall angle", 8: "state diverged",
            9: "cos(theta) reached the controller's guard", 10: "budget_event", 11: "non-finite state",
            12: "pendulum passed the fall angle (run continued)", 13: "cart reached the track's end stop",
            14: "start_track", 15: "switches"}


@_jit
def _dense(t0, h, y0, Kst, tq, out):
    """scipy RK45's 4th-order dense output at ``tq`` in the step ``[t0, t0 + h]``."""
    x = (tq - t0) / h
    n = y0.size
    for i in range(n):
        acc = 0.0
        for j in range(4):
            q = 0.0
            for k in range(7):
                q += Kst[k, i] * _P[k, j]
            acc += q * x ** (j + 1)
        out[i] = y0[i] + h * acc


@_jit
def _put(dst, src):
    """``dst[:] = src`` element by element. A slice assignment would also compile numba's
    shape-mismatch error message and its string formatting: much of this module's compile time
    (docs/performance.md)."""
    for i in range(src.size):
        dst[i] = src[i]


@_jit
def _row(rows_t, rows_z, rows_u, rows_p, n_rows, t, z, u_held, held, piece):
    if n_rows >= rows_t.size:
        return n_rows
    rows_t[n_rows] = t
    _put(rows_z[n_rows], z)
    rows_p[n_rows] = piece
    for i in range(rows_u.shape[1]):
        rows_u[n_rows, i] = u_held[i] if held else np.nan
    return n_rows + 1


def _integrate(z0, edges, offs, rs, uins, t_out, first_out, end_out, sampled, rtol, atol, max_step, fall_angle,
               stop_on_fall, wall_s, M, rows_t, rows_z, rows_u, rows_p, res, latest, acting, outs, vel_idx, vel_par,
               vel_state):
    """The single run; see :func:`simulate_compiled`. Piece ``k``'s output samples are
    ``t_out[first_out[k]:end_out[k]]`` (:func:`out_ranges`). ``res`` gets
    ``[n_rows, outcome, message, t_event, fall_time (NaN: none), steps]``. With a delay
    (``latest`` not empty: the delay's schedule, pipeline/model/delay.py), the output read at each grid
    instant goes into ``outs`` and piece ``k`` is held at ``outs[acting[k]]`` (0 before the first); there the
    velocities ``vel_idx[q, 1]`` are read as the filtered differences of the positions ``vel_idx[q, 0]``
    (``vel_par``: period and alpha; ``vel_state``: the last reading and estimate of each)."""
    ints = M[0]
    n_p, m = ints[I_NP], ints[I_M]
    n = z0.size
    z = z0.copy()
    Kst = np.zeros((7, n))
    y = np.zeros(n_p)
    ytmp = np.zeros(n)
    z_new = np.zeros(n)
    u_cmd, u_app = np.zeros(m), np.zeros(m)
    extra = np.zeros(max(ints[I_NEXTRA], 1))
    u_held = np.zeros(m)
    xq = np.zeros(n)
    dz = np.zeros(n)
    angle = ints[I_ANGLE]
    has_sing = ints[I_SING] != 0
    has_stop = ints[I_CART] >= 0
    g_fc = g_fp = g_fs = 1.0
    outcome, msg, t_event, fall_time = OK, 0, np.nan, np.nan
    n_rows = 0
    steps = 0
    deadline = _now() + wall_s if math.isfinite(wall_s) else np.inf
    h_abs = -1.0
    done = False
    delayed = latest.size > 0
    read = -1  # the delay's last grid instant read
    for k in range(edges.size - 1):
        a, b = edges[k], edges[k + 1]
        if b - a < 1e-12:
            continue
        if k % 32 == 0 and _now() >= deadline:  # also with no budget: entering Python lets Ctrl-C through
            outcome, msg, t_event = FAILED, 1, a
            break
        off, r, u_in = offs[k], rs[k], uins[k]
        held = False
        if not _beyond_guard(z):
            if delayed:
                if latest[k] > read:
                    _measure(z, off, M[5], n_p, y)
                    for q in range(vel_idx.shape[0]):  # sensors.velocity=difference
                        pos = y[vel_idx[q, 0]]
                        if read < 0:
                            vel_state[q, 0], vel_state[q, 1] = pos, 0.0
                        v = _differenced(pos, vel_state[q, 0], vel_state[q, 1], vel_par[0], vel_par[1])
                        vel_state[q, 0], vel_state[q, 1] = pos, v
                        y[vel_idx[q, 1]] = v
                    read = latest[k]
                    _command(y, _xc(z, n_p + ints[I_NA], ints[I_NC]), r, M, m, outs[read])
                for i in range(m):
                    u_held[i] = outs[acting[k], i] if acting[k] >= 0 else 0.0
                held = True
            elif sampled:
                _measure(z, off, M[5], n_p, y)
                _command(y, _xc(z, n_p + ints[I_NA], ints[I_NC]), r, M, m, u_held)
                held = True
        if _beyond_guard(z):
            outcome, msg, t_event = FAILED, 2, a
            n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, a, z, u_held, held, k)
            break
        g_fall, g_big, g_sing, g_stop = _margins(z, off, M, fall_angle, y)
        if has_sing and g_sing <= 0:
            outcome, msg, t_event = SINGULAR, 3, a
            break
        if math.isnan(fall_time) and g_fall <= 0:
            fall_time = a
            if stop_on_fall:
                outcome, msg, t_event = FALLEN, 4, a
                n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, a, z, u_held, held, k)
                break
        if has_stop and g_stop <= 0:
            outcome, msg, t_event = TRACK, 14, a
            n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, a, z, u_held, held, k)
            break
        if COULOMB and not _switch(a, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra, -1, a > edges[0]):
            outcome, msg, t_event = FAILED, 15, a
            n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, a, z, u_held, held, k)
            break
        j, i1 = first_out[k], end_out[k]
        if j < i1 and t_out[j] <= a:
            n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, a, z, u_held, held, k)
            j += 1
        _loop(a, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra)
        _put(Kst[0], dz)
        if COULOMB:
            g_fc, g_fp, g_fs = _fmargins(z, M)
        t = a
        if h_abs < 0:  # scipy's select_initial_step (order 4), once per run
            d0 = d1 = 0.0
            for i in range(n):
                sc = atol + abs(z[i]) * rtol
                d0 += (z[i] / sc) ** 2
                d1 += (dz[i] / sc) ** 2
            d0, d1 = math.sqrt(d0 / n), math.sqrt(d1 / n)
            h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
            h0 = min(h0, b - a)
            for i in range(n):
                ytmp[i] = z[i] + h0 * dz[i]
            _loop(a + h0, ytmp, off, r, u_in, held, u_held, M, xq, y, u_cmd, u_app, extra)
            d2 = 0.0
            for i in range(n):
                sc = atol + abs(z[i]) * rtol
                d2 += ((xq[i] - dz[i]) / sc) ** 2
            d2 = math.sqrt(d2 / n) / h0
            if d1 <= 1e-15 and d2 <= 1e-15:
                h1 = max(1e-6, h0 * 1e-3)
            else:
                h1 = (0.01 / max(d1, d2)) ** 0.2
            h_abs = min(100 * h0, h1, b - a, max_step)
        rejected = False
        while t < b:
            if steps % 32 == 0 and _now() >= deadline:  # _now() runs Python: a pending SIGINT is raised
                outcome, msg, t_event = FAILED, 10, t
                n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, t, z, u_held, held, k)
                done = True
                break
            min_step = 10 * max(abs(t) * 2.220446049250313e-16, 5e-324)  # 10 spacings of t (scipy's floor)
            h = min(h_abs, max_step)
            t_new = t + h
            clipped = t_new >= b
            if clipped:
                t_new = b
                h = b - t
            if h < min_step:
                outcome, msg, t_event = FAILED, 6, t
                done = True
                break
            for s_ in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for q in range(s_):
                        acc += _A[s_, q] * Kst[q, i]
                    ytmp[i] = z[i] + h * acc
                _loop(t + _C[s_] * h, ytmp, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra)
                _put(Kst[s_], dz)
            for i in range(n):
                acc = 0.0
                for q in range(6):
                    acc += _B[q] * Kst[q, i]
                z_new[i] = z[i] + h * acc
            _loop(t_new, z_new, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra)
            _put(Kst[6], dz)
            err = 0.0
            for i in range(n):
                e = 0.0
                for q in range(7):
                    e += Kst[q, i] * _E[q]
                sc = atol + max(abs(z[i]), abs(z_new[i])) * rtol
                err += (h * e / sc) ** 2
            err = math.sqrt(err / n)
            if not err < 1.0:  # NaN too: rejected, smaller step
                fac = MIN_FACTOR if not math.isfinite(err) else max(MIN_FACTOR, SAFETY * err ** -0.2)
                h_abs = h * fac
                rejected = True
                continue
            fac = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** -0.2)
            if rejected:
                fac = min(1.0, fac)
            rejected = False
            h_abs = max(h_abs, h * fac) if clipped else h * fac
            steps += 1
            # events: a sign change of a margin between the step's ends (solve_ivp's rule)
            n_fall, n_big, n_sing, n_stop = _margins(z_new, off, M, fall_angle, y)
            t_stop = np.inf
            kind = 0
            t_fall_root = np.inf
            for ev in range(4):
                if ev == 0:
                    g0, g1 = g_fall, n_fall
                    if angle < 0:
                        continue
                elif ev == 1:
                    g0, g1 = g_big, n_big
                elif ev == 2:
                    g0, g1 = g_sing, n_sing
                    if not has_sing:
                        continue
                else:
                    g0, g1 = g_stop, n_stop
                    if not has_stop:
                        continue
                if not ((g0 <= 0 and g1 >= 0) or (g0 >= 0 and g1 <= 0)):
                    continue
                lo, hi, glo = t, t_new, g0
                for _ in range(200):  # bisection to scipy's brentq tolerance (4 eps)
                    if hi - lo <= 4 * 2.220446049250313e-16 * max(abs(lo), 1.0):
                        break
                    mid = 0.5 * (lo + hi)
                    _dense(t, h, z, Kst, mid, xq)
                    gm = _margins(xq, off, M, fall_angle, y)[ev]
                    if (glo <= 0 and gm >= 0) or (glo >= 0 and gm <= 0):
                        hi = mid
                    else:
                        lo, glo = mid, gm
                root = hi
                if ev == 0:
                    t_fall_root = root
                    if not stop_on_fall:
                        continue
                if root < t_stop:
                    t_stop, kind = root, ev + 1
            # a stick-slip switch (plant.coulomb): the first of the elements' margins to cross
            t_sw, which = np.inf, -1
            if COULOMB:
                n_fc, n_fp, n_fs = _fmargins(z_new, M)  # _loop ran last at (t_new, z_new), for Kst[6]
                for el in range(3):
                    g0 = g_fc if el == 0 else (g_fp if el == 1 else g_fs)
                    if not _crossed(g0, n_fc if el == 0 else (n_fp if el == 1 else n_fs)):
                        continue
                    lo, hi = t, t_new
                    for _ in range(200):  # bisection, as for the events above
                        if hi - lo <= 4 * 2.220446049250313e-16 * max(abs(lo), 1.0):
                            break
                        mid = 0.5 * (lo + hi)
                        _dense(t, h, z, Kst, mid, xq)
                        _loop(mid, xq, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra)
                        if _crossed(g0, _fmargins(xq, M)[el]):
                            hi = mid
                        else:
                            lo = mid
                    if hi < t_sw:
                        t_sw, which = hi, el
            # output samples in (t, t_new], before a terminal event's or a switch's time (inclusive)
            t_lim = min(t_new, min(t_stop, t_sw))
            while j < i1 and t_out[j] <= t_lim:
                if t_out[j] >= t_new:
                    _put(xq, z_new)
                else:
                    _dense(t, h, z, Kst, t_out[j], xq)
                n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, t_out[j], xq, u_held, held, k)
                if math.isnan(fall_time) and angle >= 0 and fall_angle - abs(xq[angle]) < 0 \
                        and t_out[j] < t_fall_root:
                    fall_time = t_out[j]  # out and back within a step: past the fall angle on a sample
                    if stop_on_fall:
                        outcome, msg, t_event = FALLEN, 5, t_out[j]
                        done = True
                        break
                j += 1
            if done:
                break
            if math.isnan(fall_time) and t_fall_root < np.inf and t_fall_root <= t_sw:
                fall_time = t_fall_root
            if kind > 0 and t_stop <= t_sw:
                _dense(t, h, z, Kst, t_stop, xq)
                t_event = t_stop
                if kind == 1:
                    outcome, msg = FALLEN, 7
                elif kind == 2:
                    outcome, msg = FAILED, 8
                elif kind == 3:
                    outcome, msg = SINGULAR, 9
                else:
                    outcome, msg = TRACK, 13
                n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, t_stop, xq, u_held, held, k)
                done = True
                break
            if COULOMB and t_sw < np.inf:  # switch the modes there and go on from it: a new step starts at the switch
                _dense(t, h, z, Kst, t_sw, xq)
                _put(z, xq)
                t = t_sw
                if not _switch(t, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra, which, True):
                    outcome, msg, t_event = FAILED, 15, t
                    n_rows = _row(rows_t, rows_z, rows_u, rows_p, n_rows, t, z, u_held, held, k)
                    done = True
                    break
                g_fall, g_big, g_sing, g_stop = _margins(z, off, M, fall_angle, y)
                _loop(t, z, off, r, u_in, held, u_held, M, dz, y, u_cmd, u_app, extra)
                _put(Kst[0], dz)
                g_fc, g_fp, g_fs = _fmargins(z, M)
                continue
            if COULOMB:
                g_fc, g_fp, g_fs = n_fc, n_fp, n_fs
            _put(z, z_new)
            g_fall, g_big, g_sing, g_stop = n_fall, n_big, n_sing, n_stop
            t = t_new
            _put(Kst[0], Kst[6])
        if done:
            break
        for v in z:
            if not math.isfinite(v):
                outcome, msg, t_event = FAILED, 11, b
                done = True
                break
        if done:
            break
    if outcome == OK and not math.isnan(fall_time):
        outcome, msg, t_event = FALLEN, 12, fall_time
    res[0], res[1], res[2], res[3], res[4], res[5] = n_rows, outcome, msg, t_event, fall_time, steps


#: the row kernel's sizes, compile-time constants of each copy (_row_kernel): plant states, actuator
#: states, controller states, inputs, actuator outputs; zeros of the whole state's length, the plant's
#: and a vector law's states
ROW = (0, 0, 0, 1, 0)
Z0 = YP0 = XC0 = ()


def _row_signals(rows_z, offs, rs, uins, rows_u, M, y_out, ucmd_out, extra_out):
    """Measured state, command and actuator outputs at every row (what ClosedLoop.signals gives): what
    :func:`_loop` computes besides the derivative, on tuples of the row's numbers. The sizes (:data:`ROW`)
    are constants of the kernel, so nothing in a row is an array and nothing is reference-counted there,
    which a row through :func:`_loop`'s buffers was, at several times the cost of its arithmetic
    (docs/performance.md)."""
    n_p, na, nc, m, ne = ROW
    res, ap, cp = M[5], M[2], M[3]
    for k in range(rows_z.shape[0]):
        z = Z0
        for i in range(len(Z0)):
            z = tuple_setitem(z, i, rows_z[k, i])
        y = YP0  # the measured plant state, as _measure gives it
        for i in range(n_p):
            v = z[i] + offs[k, i]
            y = tuple_setitem(y, i, v if res[i] == 0.0 else _quantize(v, res[i]))
        if VECTOR:
            xc = XC0
            for i in range(len(XC0)):
                xc = tuple_setitem(xc, i, z[n_p + na + i])
        else:
            xc = z[n_p + na] if nc else 0.0
        if math.isnan(rows_u[k, 0]):
            u0, u1 = LAW(y, xc, rs[k], cp)
        else:  # held
            u0, u1 = rows_u[k, 0], rows_u[k, 1] if m > 1 else 0.0
        u0 += uins[k]
        u1 = u1 + uins[k] if m > 1 else 0.0
        f0, f1, da0, da1, e0, e1, e2 = APPLY(z, z[n_p] if na else 0.0, z[n_p + 1] if na > 1 else 0.0, u0, u1, ap)
        for i in range(n_p):
            y_out[k, i] = y[i]
        ucmd_out[k, 0] = u0
        if m > 1:
            ucmd_out[k, 1] = u1
        if ne:
            extra_out[k, 0] = e0
        if ne > 1:
            extra_out[k, 1] = e1
        if ne > 2:
            extra_out[k, 2] = e2


_TEMPLATES = {"_xc": (_xc, {"inline": "always"}), "_command": (_command, {"inline": "always"}),
              "_loop": (_loop, {}), "_margins": (_margins, {}), "_switch": (_switch, {}),
              "_fmargins": (_fmargins, {"inline": "always"}),
              "_integrate": (_integrate, {})}


def row_sizes(s, ints=None) -> tuple:
    """The row kernel's sizes (:data:`ROW`) of a setup (``ints``: its :func:`pack`'s layout)."""
    ints = pack(s)[0] if ints is None else ints
    return tuple(int(ints[i]) for i in (I_NP, I_NA, I_NC, I_M, I_NEXTRA))


def kernels_for(law, plant, actuator, sizes, coulomb=None) -> tuple:
    """``(integrate, row_signals)``: the engine's kernels with ``law``'s, ``plant``'s and ``actuator``'s
    functions (their :func:`parts`) compiled in, and ``coulomb``'s (a
    friction's compiled form, ``plant.coulomb``) when the run has stick-slip friction; made once
    per law, plant, actuator, friction and process; the row kernel once per law, plant, actuator and
    the loop's sizes (:func:`row_sizes`)."""
    fns = (law.output, law.margin, law.update, plant.derivative, actuator.apply)
    key = kernels.tree_key(*fns)
    rows = _row_kernel(fns, key, law.vector, tuple(sizes))
    if coulomb is None:
        return _kernels(fns, key, law.vector), rows
    fric = (coulomb.derivative, coulomb.switch, coulomb.margins)
    return _kernels(fns, kernels.tree_key(*fns, *fric), law.vector, fric, coulomb.states), rows


def _jitted_parts(fns, key):
    output, margin, update, deriv, apply = (kernels.jit_tree(f, key, False) for f in kernels.with_defaults(fns))
    return {"LAW": output, "MARGIN": margin, "UPDATE": update, "DERIV": deriv, "APPLY": apply}


@functools.cache
def _row_kernel(fns, key, vector, sizes):
    n_p, na, nc = sizes[:3]
    constants = {**_jitted_parts(fns, key), "VECTOR": vector, "ROW": sizes, "Z0": (0.0,) * (n_p + na + nc),
                 "YP0": (0.0,) * n_p, "XC0": (0.0,) * (nc if vector else 0)}
    tag = f"{key}_{'_'.join(map(str, sizes))}" + ("_vector" if vector else "")
    return kernels.specialise({"_row_signals": (_row_signals, {})}, constants, tag)["_row_signals"]


@functools.cache
def _kernels(fns, key, vector, fric=None, states=(0, 1, 3)):
    constants = {**_jitted_parts(fns, key), "VECTOR": vector}
    name = key + ("_vector" if vector else "")
    if fric is not None:
        friction, switch, fmargins = (kernels.jit_tree(f, key, False) for f in fric)
        constants.update(COULOMB=True, FRICTION=friction, SWITCH=switch, FMARGINS=fmargins,
                         POS_C=states[0], VEL_C=states[1], VEL_P=states[2])
        name += "_coulomb"
    return kernels.specialise(_TEMPLATES, constants, name)["_integrate"]


def velocity_pack(s) -> tuple[np.ndarray, np.ndarray]:
    """``sensors.velocity=difference`` for the kernels: (position, velocity) index pairs (none: an empty
    array) and ``[period, alpha]``."""
    v = s.velocity
    if v is None:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(2)
    return np.array(v.pairs, dtype=np.int64).reshape(-1, 2), np.array([v.period, v.alpha])


def pieces(loop, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per piece ``[edges[k], edges[k+1])``: measurement offsets, reference and input at its midpoint."""
    s = loop.s
    P = max(edges.size - 1, 1)
    offs = np.zeros((P, loop.np_))
    mids = 0.5 * (edges[:-1] + edges[1:]) if edges.size > 1 else edges[:1]
    rs = s.reference.at(mids)
    us = s.input.at(mids)
    for i, noise in loop.noise_idx:
        offs[:, i] = [noise(t) for t in mids]
    return offs, rs, us


def out_ranges(t_out: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per piece ``[edges[k], edges[k+1])``, its output samples ``t_out[first[k]:end[k]]``; the last
    piece also holds the end time. Computed here, not in the kernel: numba's ``searchsorted`` cost
    compile time for a lookup done once per piece."""
    first = np.searchsorted(t_out, edges[:-1])
    end = np.searchsorted(t_out, edges[1:])
    last = edges[1:] >= edges[-1]
    end[last] = np.searchsorted(t_out, edges[1:][last], side="right")
    return first, end


def near_edges(t: np.ndarray, edges: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the rows ``t`` within ``tol`` of a breakpoint (``edges`` sorted, as
    ``ClosedLoop.breakpoints`` gives them): the nearest edge on either side by ``searchsorted``, not
    a rows x edges distance matrix, whose size is the product of the two (a long noisy run has both
    large)."""
    if not t.size or not edges.size:
        return np.zeros(0, dtype=np.int64)
    i = np.searchsorted(edges, t)
    below, above = edges[np.maximum(i - 1, 0)], edges[np.minimum(i, edges.size - 1)]
    return np.flatnonzero(np.minimum(np.abs(t - below), np.abs(t - above)) < tol)


def _or_miss(miss):
    """``make`` for :func:`~pipeline.core.patching.replaced`: a cache read that fails returns ``miss()``."""
    def make(read):
        def read_or_miss(self, *args):
            try:
                return read(self, *args)
            except Exception:  # noqa: BLE001 - whatever the damage, the compilation that follows rewrites it
                return miss()
        return read_or_miss
    return make


def _damaged_entries_recompiled() -> contextlib.ExitStack:
    """Within the block, an entry of numba's disk cache that cannot be read back (its data or its
    index truncated, overwritten or damaged on disk) is a miss: the function is compiled again and the
    entry rewritten. numba itself raises (an ``UnpicklingError``), and every compiled run would fail
    the same way until someone removed the cache by hand. numba writes its files atomically, so such
    damage comes from outside it."""
    stack = contextlib.ExitStack()
    stack.enter_context(replaced("numba.core.caching", "Cache", "load_overload", _or_miss(lambda: None)))
    stack.enter_context(replaced("numba.core.caching", "IndexDataCacheFile", "_load_index", _or_miss(dict)))
    return stack


@contextlib.contextmanager
def kernel_call(kernel=None, what: str = ""):
    """Around a call into the engines' machine code: IEEE arithmetic without warnings, a signal's
    exception as itself (:func:`_interruptible`), and a damaged cache entry compiled again
    (:func:`_damaged_entries_recompiled`); ``kernel``'s first compilation announced (:func:`announce_compile`)."""
    if kernel is not None:
        announce_compile(kernel, what)
    with np.errstate(all="ignore"), _interruptible(), _damaged_entries_recompiled():
        yield


#: the kernels this process has looked up in the cache (each is announced once at most)
_LOOKED_UP: set[str] = set()


def announce_compile(kernel, what: str) -> None:
    """One line on stderr before ``kernel`` (a numba dispatcher) is compiled: its first call after an
    install, or after an edit to a file the cache is keyed on (:func:`source_key`), is silent for a
    long while otherwise. It happens once: afterwards every process reads the machine code from
    :data:`CACHE_DIR`. Nothing when this process holds it already or the cache has its index."""
    name = kernel.py_func.__qualname__
    if name in _LOOKED_UP or kernel.signatures:  # the set first: the signatures are built at each read
        return
    _LOOKED_UP.add(name)
    module = kernel.py_func.__module__.rsplit(".", 1)[-1]
    if any(CACHE_DIR.glob(f"*/{module}.{name}-*.nbi")):
        return
    print(f"compiling {what} (numba; once after an install, then read from {CACHE_DIR}) ...",
          file=sys.stderr, flush=True)


@contextlib.contextmanager
def _interruptible():
    """A signal handler's exception raised inside the kernel (in :func:`_now`) leaves numba as a
    ``SystemError`` ("returned a result with an exception set") whose context is the
    ``KeyboardInterrupt``/``SystemExit``: the caller gets that exception itself."""
    try:
        yield
    except SystemError as exc:
        cause = exc.__cause__ or exc.__context__
        if isinstance(cause, BaseException) and not isinstance(cause, Exception):
            raise cause from None
        raise


def simulate_compiled(s):
    """:func:`pipeline.sim.simulate.simulate_scipy`'s run, integrated by the compiled engine."""
    found = parts(s)
    M = pack(s, found)
    integrate, row_signals = kernels_for(*found, row_sizes(s, M[0]), None if s.coulomb is None else coulomb_of(s.plant))
    loop = ClosedLoop(s)
    z0 = np.concatenate((s.x0, s.actuator.initial_state(s.x0), np.zeros(loop.nc))).astype(float)
    t_out = np.round(np.arange(0.0, s.t_end + 0.5 * s.dt_out, s.dt_out), 12)
    t_out = t_out[t_out <= s.t_end]
    if not t_out.size or t_out[-1] < s.t_end:  # the run's end is always a row, as in simulate_scipy
        t_out = np.append(t_out, s.t_end)
    edges = loop.breakpoints()
    offs, rs, us = pieces(loop, edges)
    cap = t_out.size + 2
    rows_t, rows_z = np.zeros(cap), np.zeros((cap, z0.size))
    rows_u, rows_p = np.zeros((cap, loop.s.plant.n_inputs)), np.zeros(cap, dtype=np.int64)
    res = np.zeros(6)
    wall = float(s.max_wall_s)
    latest, acting = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    outs = np.zeros((1, s.plant.n_inputs))
    if s.delay is not None:
        latest, acting = s.delay.schedule(edges)
        outs = np.zeros((s.delay.count(s.t_end), s.plant.n_inputs))
    vel_idx, vel_par = velocity_pack(s)
    with kernel_call(integrate, "the simulation engine"):
        integrate(z0, edges, offs, rs, us, t_out, *out_ranges(t_out, edges), bool(s.controller.sample_time),
                   float(s.rtol), float(s.atol), float(s.max_step), float(s.fall_angle), bool(s.stop_on_fall), wall,
                   M, rows_t, rows_z, rows_u, rows_p, res, latest, acting, outs, vel_idx, vel_par,
                   np.zeros((max(vel_idx.shape[0], 1), 2)))
    n = int(res[0])
    outcome = OUTCOMES[int(res[1])]
    t_event = None if outcome == "ok" else float(res[3])
    code = int(res[2])
    budget = f"wall-clock budget sim.max_wall_s = {s.max_wall_s:g} s spent"
    if code == 1 or code == 10:
        message = f"{budget} at t = {t_event:g} s"
    elif code == 2:
        message = (f"state beyond the blow-up guard (|state| >= {BLOWUP:g}) at "
                   f"{'the start' if t_event == 0 else f't = {t_event:g} s'}")
    elif code == 4:
        message = "the start is already past the fall angle" if t_event == 0 else "pendulum past the fall angle"
    elif code == 14:
        message = "the start is beyond the track's end stop" if t_event == 0 else "cart at the track's end stop"
    elif code == 15:
        message = f"more than sim.limits.switches={s.max_switches:g} stick-slip switches (the friction chatters)"
    else:
        message = MESSAGES.get(code, "")
    t, z, held, piece_of = rows_t[:n], rows_z[:n], rows_u[:n], rows_p[:n]
    # the signals at each row, as ClosedLoop.piece gives them at the row's time: the piece's
    # values, except on a breakpoint (within rounding), where piece(t) itself decides
    r_row, u_row, off_row = rs[piece_of], us[piece_of], offs[piece_of]
    near = near_edges(t, edges, 1e-9)
    for i in near:
        o, r_row[i], u_row[i] = loop.piece(float(t[i]))
        if o is not None:
            off_row[i] = o
    y = np.zeros((n, loop.np_))
    u_cmd = np.zeros((n, s.plant.n_inputs))
    ne = int(M[0][I_NEXTRA])
    extra = np.zeros((n, ne))
    with kernel_call():
        row_signals(z, off_row, r_row, u_row, held, M[:N_NUMBERS], y, u_cmd, extra)  # without friction's arrays: one signature
    traj = frame(loop, t, z, y.T, r_row[None, :], u_cmd.T, extra.T)
    result = SimResult(traj, outcome, t_event, message, [], engine="compiled")
    result.steps = int(res[5])
    if s.coulomb is not None:
        book = M[7][:int(M[6][8])]
        result.switches = [(float(t_), int(c_)) for t_, c_ in book]
    return result
