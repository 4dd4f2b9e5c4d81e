"""One integration path for every scenario: plant + actuator + controller + signals.

The closed loop's state is ``z = [plant state, actuator state, controller state]``.
All signals of the project are piecewise constant (steps, square waves, pulses,
held noise samples, a sampled controller's held output), so the horizon is cut at
their breakpoints and each smooth piece is integrated by ``scipy.integrate.solve_ivp``
on its own; inside a piece the signals are constants.

A run that falls, reaches the controller's singularity or makes the solver fail
is a *result*: the trajectory up to that instant is returned with the outcome.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import replace

import numpy as np

from pipeline.model.signals import Signal
from pipeline.model.track import track_margin
from pipeline.sim.loop import (  # noqa: F401  (re-exported: the names callers import from here)
    BLOWUP,
    MIN_PULSE_WIDTH,
    OUTCOMES,
    ClosedLoop,
    DifferencedVelocities,
    Setup,
    SimResult,
    column_count,
    frame,
    narrow_pulses,
)
from pipeline.sim.trajectory import Trajectory


def _event(fn, terminal: bool):
    fn.terminal = terminal
    return fn


class WallClock:
    """``sim.max_wall_s`` as a terminal event: positive until the budget is spent, then
    ``t_stop - t`` with ``t_stop`` the step it noticed it at -- a sign change the solver
    locates at that step's end, so even one long piece stops (checked once per step)."""

    terminal = True

    def __init__(self, budget: float):
        self.deadline = time.monotonic() + budget
        self.t_stop: float | None = None

    def spent(self) -> bool:
        return time.monotonic() >= self.deadline

    def __call__(self, t, zz, *args):
        if self.t_stop is None:
            if time.monotonic() < self.deadline:
                return 1.0
            self.t_stop = t
        return self.t_stop - t


def _beyond_guard(z) -> bool:
    return not np.all(np.isfinite(z)) or max(map(abs, z.tolist())) >= BLOWUP


def _pulse_jump(loop: ClosedLoop, t: float, z, piece, u_held, role: str, sig: Signal) -> np.ndarray:
    """The jump of the closed loop's state a pulse of zero width and area ``sig.area`` causes:
    ``width * (f(z, pulse) - f(z, no pulse))``, exact for the loop's part affine in the signal
    (``M(q)^-1`` times the impulse for a mechanical plant), the zero-width limit otherwise."""
    h = sig.area / sig.width
    with_pulse = (piece[0], piece[1] + (h if role == "reference" else 0.0), piece[2] + (h if role == "input" else 0.0))
    with np.errstate(all="ignore"):
        return sig.width * (np.asarray(loop.rhs(t, z, with_pulse, u_held), dtype=float)
                            - np.asarray(loop.rhs(t, z, piece, u_held), dtype=float))


ENGINES = ("compiled", "scipy")
BATCH_ENGINES = ("compiled", "numpy")


def simulate(s: Setup) -> SimResult:
    """Integrate ``s`` with the engine ``s.engine`` names (``sim.engine``).

    ``compiled``: :func:`pipeline.sim.compiled.simulate_compiled`, when every part of the
    setup has a compiled form; otherwise the run falls back to :func:`simulate_scipy` and a
    note says why. ``scipy``: :func:`simulate_scipy`, the reference.
    """
    if s.engine == "compiled":
        from pipeline.sim import compiled  # here: a scipy run does not import numba

        why = compiled.supports(s)
        if why is None:
            return compiled.simulate_compiled(s)
        res = simulate_scipy(s)
        res.notes.append(f"sim.engine=compiled: {why}; integrated by scipy solve_ivp instead")
        fallback_note("sim.engine=compiled", why, "integrated by scipy solve_ivp instead, many times slower "
                      "(docs/performance.md)")
        return res
    return simulate_scipy(s)


_NOTED: set[str] = set()


def fallback_note(setting: str, why: str, cost: str) -> None:
    """One line on stderr, once per process and reason, when a setup cannot run on the engine its
    ``setting`` asks for: which part, why, what it costs (``metrics.json``'s notes say it too)."""
    line = f"note: {setting}: {why}; {cost}"
    if line not in _NOTED:
        _NOTED.add(line)
        print(line, file=sys.stderr, flush=True)


def simulate_scipy(s: Setup) -> SimResult:
    """Integrate ``s`` from ``t=0`` to ``s.t_end``; sample the result every ``s.dt_out``.

    Checked at the start of every piece, so a start (or a jump) already past a limit is
    caught, not only a crossing: a state beyond :data:`BLOWUP` or not finite ends the run
    ``solver_failed``, a measured state past the controller's guard ``singular``, an angle
    with ``|angle| >= fall_angle`` ``fallen`` (at ``t = 0`` for such a start: the trajectory
    is the one initial row when ``stop_on_fall``). The samples of each piece are checked
    too (``|angle| > fall_angle`` on a sample is a fall even without a crossing event). An
    impulse narrower than :data:`MIN_PULSE_WIDTH` is delivered as a jump at its ``t0``.
    The wall-clock budget ``s.max_wall_s`` ends the run ``solver_failed``.
    """
    from scipy.integrate import solve_ivp  # here: a compiled run (the default) never pays its import

    notes: list[str] = []
    kicks = narrow_pulses(s)
    if kicks:  # delivered as jumps (below); the pieces see no pulse
        s = replace(s, **{role: Signal() for role, _ in kicks})
        for role, sig in kicks:
            notes.append(f"signals.{role}: the impulse of width {sig.width:g} s (< {MIN_PULSE_WIDTH:g} s) was "
                         f"delivered at t0 = {sig.t0:g} s as the jump of the state its area {sig.area:g} causes "
                         f"(zero-width limit); the {role} column does not show it")
    loop = ClosedLoop(s)
    z = np.concatenate((s.x0, s.actuator.initial_state(s.x0), np.zeros(loop.nc)))
    t_out = np.round(np.arange(0.0, s.t_end + 0.5 * s.dt_out, s.dt_out), 12)
    t_out = t_out[t_out <= s.t_end]
    edges = loop.breakpoints()
    if kicks:
        edges = np.unique(np.concatenate((edges, np.round([sig.t0 for _, sig in kicks], 12))))
    times, states, held = [], [], []
    switches: list = []  # Coulomb friction's (t, code) of each stick-slip switch
    outcome, t_event, message = "ok", None, ""
    fall_time = None
    clock = WallClock(s.max_wall_s) if math.isfinite(s.max_wall_s) else None
    budget_msg = f"wall-clock budget sim.max_wall_s = {s.max_wall_s:g} s spent"

    def fall(t, zz, *args):
        return s.plant.fall_margin(zz[:loop.np_], s.fall_angle)

    def blowup(t, zz, *args):
        return BLOWUP - max(map(abs, zz.tolist()))  # np.max(np.abs()) costs ~5x more on a short vector

    def stop_here(t: float, state, u):
        times.append(np.array([t]))
        states.append(np.asarray(state, dtype=float)[None, :])
        held.append(u)

    cart = s.plant.index(s.plant.cart_state) if math.isfinite(s.track) else None

    def stop(t, zz, *args):
        return track_margin(zz[cart], s.track)

    events = [_event(fall, s.stop_on_fall), _event(blowup, True)] + ([clock] if clock else [])
    kinds = ["fallen", "solver_failed"] + (["wall"] if clock else [])
    if cart is not None:
        events.append(_event(stop, True))
        kinds.append("track_limit")

    delayed = DelayedOutput(loop, edges) if s.delay is not None else None
    for k_piece, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        if b - a < 1e-12:
            continue
        if clock is not None and clock.spent():
            outcome, t_event, message = "solver_failed", float(a), f"{budget_msg} at t = {a:g} s"
            break
        piece = loop.piece(0.5 * (a + b))  # midpoint: clear of both jumps
        u_held = None
        skip_first = False
        try:
            if not _beyond_guard(z):
                if delayed is not None:
                    u_held = delayed.output(k_piece, a, z, piece)
                elif s.controller.sample_time:
                    xp, _, xc = loop.split(z)
                    u_held = s.controller.output(a, xc, loop.measure(xp, piece), piece[1])
                for role, sig in kicks:
                    if abs(sig.t0 - a) < 1e-12:
                        i = np.searchsorted(t_out, a)
                        if i < t_out.size and abs(t_out[i] - a) < 1e-12:
                            stop_here(float(a), z, u_held)  # the sample at t0 is the state before the pulse
                            skip_first = True
                        z = z + _pulse_jump(loop, a, z, piece, u_held, role, sig)
        except ArithmeticError as exc:  # Python floats overflow (x ** 2) where numpy would give inf
            outcome, t_event, message = "solver_failed", float(a), f"{type(exc).__name__}: {exc}"
            break
        # a start (or a state after a jump) already past a limit: no crossing for an event to see
        if _beyond_guard(z):
            outcome, t_event = "solver_failed", float(a)
            message = (f"state beyond the blow-up guard (|state| >= {BLOWUP:g}) at "
                       f"{'the start' if a == 0 else f't = {a:g} s'}")
            if not skip_first:
                stop_here(float(a), z, u_held)
            break
        y_now = loop.measure(z[:loop.np_], piece)
        margin = s.controller.singularity_margin(y_now)
        piece_events = list(events)
        piece_kinds = list(kinds)
        if margin is not None:
            if margin <= 0:
                outcome, t_event, message = "singular", float(a), "controller singular at start of piece"
                break
            piece_events.append(_event(
                lambda t, zz, *args: s.controller.singularity_margin(loop.measure(zz[:loop.np_], piece)), True))
            piece_kinds.append("singular")
        if fall_time is None and s.plant.fall_margin(z[:loop.np_], s.fall_angle) <= 0:
            fall_time = float(a)
            if s.stop_on_fall:
                outcome, t_event = "fallen", float(a)
                message = ("the start is already past the fall angle" if a == 0
                           else "pendulum past the fall angle")
                stop_here(float(a), z, u_held)
                break
        if cart is not None and track_margin(z[cart], s.track) <= 0:
            outcome, t_event = "track_limit", float(a)
            message = "the start is beyond the track's end stop" if a == 0 else "cart at the track's end stop"
            stop_here(float(a), z, u_held)
            break
        if loop.coulomb is not None:  # the signals changed: a stuck element may break away
            z = loop.switch(float(a), z, piece, u_held, -1, switches if a > 0 else None)
        last = b >= s.t_end
        # the samples in [a, b) -- [a, b] on the last piece -- of the sorted output grid
        t_eval = t_out[np.searchsorted(t_out, a):np.searchsorted(t_out, b, "right" if last else "left")]
        if skip_first:
            t_eval = t_eval[1:]
        record = np.ones(t_eval.size, dtype=bool)
        if not t_eval.size or t_eval[-1] < b:  # always land on b to carry the state on
            # the run's end is always a row, even when t_end is no multiple of dt_out
            t_eval, record = np.append(t_eval, b), np.append(record, last)
        try:
            # an overflow becomes inf/NaN, which the blow-up event and the finiteness check catch
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                solve = dict(method=s.method, args=(piece, u_held), rtol=s.rtol, atol=s.atol, max_step=s.max_step)
                if loop.coulomb is None:
                    sol = solve_ivp(loop.rhs, (a, b), z, t_eval=t_eval, events=piece_events, **solve)
                else:
                    sol = _solve_with_switches(loop, solve_ivp, a, b, z, t_eval, piece_events, solve, switches)
        except (FloatingPointError, ZeroDivisionError, OverflowError, ValueError) as exc:
            outcome, t_event, message = "solver_failed", float(a), f"{type(exc).__name__}: {exc}"
            break
        # solve_ivp leaves t and y as empty lists when a terminal event comes before the first t_eval
        t_sol = np.asarray(sol.t, dtype=float)
        y_sol = np.asarray(sol.y, dtype=float).reshape(z.size, t_sol.size)
        keep = record[:t_sol.size]
        t_keep, y_keep = t_sol[keep], y_sol.T[keep]
        if fall_time is None and loop.s.plant.angle_state is not None and t_keep.size:
            # |angle| past the fall angle on a sample, whatever the event saw (out and back within a step)
            outside = np.flatnonzero(s.plant.fall_margin(y_keep[:, :loop.np_].T, s.fall_angle) < 0)
            first_event = sol.t_events[0][0] if sol.t_events[0].size else math.inf
            if outside.size and t_keep[outside[0]] < first_event:
                fall_time = float(t_keep[outside[0]])
                if s.stop_on_fall:
                    n_keep = outside[0] + 1
                    times.append(t_keep[:n_keep])
                    states.append(y_keep[:n_keep])
                    held.extend([u_held] * int(n_keep))
                    outcome, t_event, message = "fallen", fall_time, "pendulum past the fall angle (on a sample)"
                    break
        times.append(t_keep)
        states.append(y_keep)
        held.extend([u_held] * int(keep.sum()))
        if fall_time is None and sol.t_events[0].size:
            fall_time = float(sol.t_events[0][0])
        if sol.status == -1:
            outcome, t_event, message = "solver_failed", float(t_sol[-1] if t_sol.size else a), sol.message
            break
        if sol.status == 1:  # a terminal event
            which = next(i for i, te in enumerate(sol.t_events) if te.size and piece_events[i].terminal)
            t_event = float(sol.t_events[which][0])
            kind = piece_kinds[which]
            outcome = "solver_failed" if kind == "wall" else kind
            message = {"fallen": "pendulum passed the fall angle", "solver_failed": "state diverged",
                       "singular": "cos(theta) reached the controller's guard",
                       "track_limit": "cart reached the track's end stop",
                       "wall": f"{budget_msg} at t = {t_event:g} s"}[kind]
            stop_here(t_event, sol.y_events[which][0], u_held)
            break
        z = y_sol[:, -1]
        if not np.all(np.isfinite(z)):
            outcome, t_event, message = "solver_failed", float(b), "non-finite state"
            break
    if outcome == "ok" and fall_time is not None:
        outcome, t_event, message = "fallen", fall_time, "pendulum passed the fall angle (run continued)"
    t_all = np.concatenate(times) if times else np.zeros(0)
    z_all = np.vstack(states) if states else np.zeros((0, z.size))
    return SimResult(_trajectory(loop, t_all, z_all, held), outcome, t_event, message, notes, switches=switches)


def _solve_with_switches(loop: ClosedLoop, solve_ivp, a: float, b: float, z, t_eval, events, solve: dict,
                         switches: list):
    """``solve_ivp`` over the piece ``[a, b]`` with Coulomb friction or an inelastic end stop: each switch
    (pipeline.model.friction.coulomb_margins falling through zero) is a terminal event, after which
    the modes and velocities are switched (:meth:`ClosedLoop.switch`) and the piece goes on from there.
    Returns what ``solve_ivp`` does for the whole piece: the samples ``t_eval`` reached, the other
    events' times and states of every stretch, the last stretch's status."""
    from types import SimpleNamespace

    piece, u_held = solve["args"]

    def margin(k):
        def g(t, zz, *args):
            f, ff, tf = loop.friction(t, zz, piece, u_held)
            return loop.coulomb.margins(zz, ff, tf, loop.fr, *loop.modes)[k]
        g.terminal, g.direction = True, -1.0
        return g

    n_ev = len(events)
    all_events = list(events) + [margin(0), margin(1), margin(2)]
    ts, ys = [], []
    t_events = [[] for _ in range(n_ev)]
    y_events = [[] for _ in range(n_ev)]
    t0, zz, todo = float(a), np.asarray(z, dtype=float), np.asarray(t_eval, dtype=float)
    limit, stretches = loop.s.max_switches, 0
    while True:
        if b - t0 < 1e-12:  # a switch at the piece's end: its remaining samples are that state
            sol = SimpleNamespace(t=todo, y=np.repeat(zz[:, None], todo.size, axis=1), status=0, message="",
                                  t_events=[np.zeros(0)] * len(all_events), y_events=[np.zeros((0, zz.size))] * len(all_events))
        else:
            sol = solve_ivp(loop.rhs, (t0, b), zz, t_eval=todo, events=all_events, **solve)
        t_sol = np.asarray(sol.t, dtype=float)
        ts.append(t_sol)
        ys.append(np.asarray(sol.y, dtype=float).reshape(zz.size, t_sol.size))
        for i in range(n_ev):
            t_events[i].extend(np.asarray(sol.t_events[i]).tolist())
            y_events[i].extend(list(np.asarray(sol.y_events[i]).reshape(-1, zz.size)))
        fired = [k for k in (0, 1, 2) if sol.status == 1 and np.size(sol.t_events[n_ev + k])]
        other = sol.status == 1 and any(np.size(sol.t_events[i]) and events[i].terminal for i in range(n_ev))
        if not fired or other or sol.status == -1:
            status, message = sol.status, sol.message
            break
        k = fired[0]
        t0 = float(sol.t_events[n_ev + k][0])
        zz = loop.switch(t0, sol.y_events[n_ev + k][0], piece, u_held, k, switches)
        todo = todo[t_sol.size:]
        stretches += 1
        if len(switches) > limit or stretches > limit:  # a switch changing no mode counts too: no endless loop
            status, message = -1, (f"more than sim.limits.switches={limit:g} stick-slip switches (the friction "
                                   f"chatters)")
            break
    return SimpleNamespace(t=np.concatenate(ts), y=np.concatenate(ys, axis=1), status=status, message=message,
                           t_events=[np.array(v) for v in t_events],
                           y_events=[np.array(v).reshape(-1, zz.size) for v in y_events])


class DelayedOutput:
    """The delay's buffer on the scipy path (:mod:`pipeline.model.delay`): the controller's output at
    each grid instant, kept for the whole run; a piece gets the one acting on it (zeros before the first)."""

    def __init__(self, loop: ClosedLoop, edges: np.ndarray):
        self.loop = loop
        self.latest, self.acting = loop.s.delay.schedule(edges)
        self.outputs = np.zeros((loop.s.delay.count(loop.s.t_end), loop.s.plant.n_inputs))
        self.read = -1  # the last grid instant read
        v = loop.s.velocity
        self.velocities = DifferencedVelocities(v) if v is not None else None

    def output(self, k: int, t: float, z, piece) -> np.ndarray:
        if self.latest[k] > self.read:
            self.read = int(self.latest[k])
            xp, _, xc = self.loop.split(z)
            y = self.loop.measure(xp, piece)
            if self.velocities is not None:
                y = self.velocities(y)
            self.outputs[self.read] = self.loop.s.controller.output(t, xc, y, piece[1])
        j = self.acting[k]
        return self.outputs[j].copy() if j >= 0 else np.zeros(self.outputs.shape[1])


def _sample_signals(loop: ClosedLoop, t: np.ndarray, z: np.ndarray, held) -> tuple[np.ndarray, ...]:
    """:meth:`ClosedLoop.signals` at every sample: ``(y, r, u_cmd, extra)`` as 2-D arrays, one
    column per sample (``r`` one row, ``extra`` a row per actuator output).

    All samples in one call when the closed loop broadcasts over a trailing axis (as
    :mod:`pipeline.sim.batch` evaluates many runs), checked against the first and last
    sample; otherwise (``math`` functions, ``min``/``max`` clipping) sample by sample.
    """
    s, n = loop.s, t.size
    sizes = (loop.np_, 1, s.plant.n_inputs, len(s.actuator.output_names))

    def at(k):
        try:
            with np.errstate(all="ignore"):
                return loop.signals(t[k], z[k], held[k])
        except ArithmeticError:  # a state near the blow-up guard overflows Python floats: no values
            return tuple(np.full(size, np.nan) if j in (0, 1, 2, 5) else None
                         for j, size in zip(range(6), (sizes[0], sizes[1], sizes[2], 0, 0, sizes[3])))

    def one_by_one(idx) -> tuple[np.ndarray, ...]:
        rows = [at(k) for k in idx]
        return tuple(np.array([row[j] for row in rows], dtype=float).reshape(len(rows), size).T
                     for j, size in zip((0, 1, 2, 5), sizes))

    if n:
        try:
            pieces = [loop.piece(tk) for tk in t]  # at the sample itself, as one_by_one
            offset = None if pieces[0][0] is None else np.column_stack([p[0] for p in pieces])
            piece = (offset, np.array([p[1] for p in pieces]), np.array([p[2] for p in pieces]))
            u_held = None if held[0] is None else np.column_stack(held)
            with np.errstate(all="ignore"):
                y, r, u_cmd, _, _, extra = loop.signals(t, z.T, u_held, piece)
            out = tuple(np.array(np.broadcast_to(np.asarray(v, dtype=float), (size, n))) if size
                        else np.zeros((0, n)) for v, size in zip((y, r, u_cmd, extra), sizes))
            if all(np.allclose(v[:, [0, -1]], w, rtol=1e-9, atol=1e-12, equal_nan=True)
                   for v, w in zip(out, one_by_one([0, n - 1]))):
                return out
        except (TypeError, ValueError, IndexError, ArithmeticError):  # scalar-only code
            pass
    return one_by_one(range(n))


def _trajectory(loop: ClosedLoop, t: np.ndarray, z: np.ndarray, held) -> Trajectory:
    """The trajectory table: states, inputs, reference, measurements, actuator signals."""
    return frame(loop, t, z, *_sample_signals(loop, t, z, held))
