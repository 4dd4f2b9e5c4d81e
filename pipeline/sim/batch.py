"""Many closed-loop runs at once: fixed-step RK4 on arrays with a trailing run axis.

The right-hand side is the simulator's own :class:`~pipeline.sim.simulate.ClosedLoop`
(the same plant, controller and actuator code as one run), evaluated on states of
shape ``(n, N)`` -- one column per run -- so no equation is typed twice. What may
differ from run to run is collected in :class:`Runs`: the initial state, the true
plant's parameters and the seeds of the measurement noise; the controller, the
actuator, the signals and the horizon are shared.

Integration: classical 4th-order Runge-Kutta with a fixed step ``dt`` (default
5 ms, ``|lambda| dt <= 0.11`` for the fastest closed-loop pole of the project's
cart controllers, -21 rad/s). Every breakpoint of the signals (steps, square
waves, held noise, a sampled controller's instants) must lie on the ``dt`` grid,
so a step never straddles a jump; inside a step the signals are held at their
value at the step's midpoint, as :func:`pipeline.sim.simulate.simulate` holds them on
a piece.

Outcomes follow :func:`pipeline.sim.simulate.simulate`: ``fallen`` when the plant's
``fall_margin`` (``fall_angle - |angle|``) reaches 0, ``singular`` when the
controller's ``singularity_margin`` reaches 0 (checked on the measured state),
``solver_failed`` when a state is non-finite or exceeds ``simulate.BLOWUP``; if two
happen within one step the earlier one (linear interpolation of the margins) wins.
A run is frozen at its event (the batch always stops a run there, as
``sim.stop_on_fall=true`` does) and dropped from the arrays, so the work shrinks as
runs end. A run with no event by ``t_end`` is ``ok``.
"""
from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from pipeline.core.validation import ConfigError
from pipeline.model.track import track_margin
from pipeline.sim.loop import BLOWUP, ClosedLoop, DifferencedVelocities, Setup
from pipeline.sim.runs import (  # noqa: F401
    EVENTS,
    BatchNoise,
    BatchResult,
    Runs,
    batch_steps,
    breakpoints_on_grid,
    record_buffer,
    stack_params,
    take_params,
)
from pipeline.sim.simulate import fallback_note, simulate

#: fewest runs worth a process of their own when ``n_jobs > 1``
MIN_CHUNK = 2000


def auto_dt(setup: Setup, dt_max: float | None = None, record: bool = False) -> float:
    """The largest step ``<= dt_max`` (None: ``setup.batch_dt_max``, ``sim.batch_dt_max``) dividing
    ``t_end``, every signal breakpoint, the sample time and, with ``record``, ``dt_out``.

    Tried: ``dt_max / k`` and ``sample_time / k`` (k = 1 ... 100), largest first.
    """
    if dt_max is None:
        dt_max = setup.batch_dt_max
    if dt_max is None:
        raise ValueError("the setup has no sim.batch_dt_max; give the batch step explicitly")
    loop = ClosedLoop(setup)
    pts = np.append(loop.breakpoints(), [setup.t_end] + ([setup.dt_out] if record else []))
    bases = [dt_max] + ([setup.controller.sample_time] if setup.controller.sample_time else []) \
        + ([setup.delay.period] if setup.delay is not None else [])
    for dt in sorted({b / k for b in bases for k in range(1, 101) if b / k <= dt_max * (1 + 1e-12)}, reverse=True):
        q = pts / dt
        if np.all(np.abs(q - np.round(q)) <= 1e-6):
            return float(dt)
    raise ValueError(f"no batch step <= {dt_max:g} s divides the signal breakpoints; give dt explicitly")


def _margins(loop: ClosedLoop, t_sig: float, z: np.ndarray):
    """``(fall margin, singularity margin or None, end-stop margin or None)`` of every run, as
    :func:`simulate` tests them."""
    s = loop.s
    xp = z[:loop.np_]
    fall = s.plant.fall_margin(xp, s.fall_angle)
    sing = s.controller.singularity_margin(loop.measured(t_sig, xp))
    stop = track_margin(xp[s.plant.index(s.plant.cart_state)], s.track) if math.isfinite(s.track) else None
    return (np.asarray(fall, float), None if sing is None else np.asarray(sing, float),
            None if stop is None else np.asarray(stop, float))


def _crossing(m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """Fraction of the step at which a margin going from ``m0 > 0`` to ``m1 <= 0`` crosses 0."""
    return np.clip(np.where(m0 > m1, m0 / (m0 - m1), 1.0), 0.0, 1.0)


def _events(loop: ClosedLoop, t_sig: float, m0, z1: np.ndarray):
    """Per run: event code (index into ``EVENTS``), fraction of the step, margins at ``z1``."""
    m1 = _margins(loop, t_sig, z1)
    blown = ~(np.all(np.isfinite(z1), axis=0) & (np.max(np.abs(z1), axis=0) < BLOWUP))
    f_fall = np.where(m1[0] <= 0, _crossing(m0[0], m1[0]), np.inf)
    f_sing = np.where(m1[1] <= 0, _crossing(m0[1], m1[1]), np.inf) if m1[1] is not None else np.inf
    f_stop = np.where(m1[2] <= 0, _crossing(m0[2], m1[2]), np.inf) if m1[2] is not None else np.inf
    code = np.where(blown, 3, np.where(f_sing < f_fall, 2, np.where(np.isfinite(f_fall), 1, 0)))
    code = np.where(~blown & (f_stop < np.minimum(f_fall, f_sing)), 4, code)  # the end stop strictly first
    frac = np.where(blown, 1.0, np.minimum(np.minimum(f_fall, f_sing), f_stop))
    return code, frac, m1


def _rk4(loop: ClosedLoop, z, t, h, t_sig, u_held):
    piece = loop.piece(t_sig)  # the signals held over the step, as simulate holds them on a piece
    k1 = loop.rhs(t, z, piece, u_held)
    k2 = loop.rhs(t + 0.5 * h, z + (0.5 * h) * k1, piece, u_held)
    k3 = loop.rhs(t + 0.5 * h, z + (0.5 * h) * k2, piece, u_held)
    k4 = loop.rhs(t + h, z + h * k3, piece, u_held)
    return z + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def _refine(make_loop, idx, z, m0, t, dt, t_sig, u_held, n: int, depth: int):
    """Re-take one step of the runs ``idx`` that had an event, in ``n`` sub-steps, ``depth`` times nested.

    Which event came first matters and is decided by these sub-steps: a margin that
    is not monotonic (``|cos theta| - guard`` past 90 deg) can be stepped over, and
    near the singularity a run can swing at tens of rad/s. The sub-step holding the
    first event is itself re-taken in ``n`` sub-steps, ``depth`` levels deep
    (resolution ``dt / n**depth``). Returns code, fraction of ``dt`` and state at the event.
    """
    loop = make_loop(idx)
    h = dt / n
    k = z.shape[1]
    code, frac, j_at = np.zeros(k, dtype=int), np.ones(k), np.zeros(k, dtype=int)
    z_at, z_from = z.copy(), z.copy()
    m_from = _sub(m0, slice(None), copy=True)
    for j in range(n):
        z1 = _rk4(loop, z, t + j * h, h, t_sig, u_held)
        c, f, m1 = _events(loop, t_sig, m0, z1)
        new = (code == 0) & (c > 0)
        code[new], frac[new], j_at[new], z_at[:, new], z_from[:, new] = c[new], (j + f[new]) / n, j, \
            z1[:, new], z[:, new]
        for q, v in enumerate(m_from):
            if v is not None:
                v[new] = m0[q][new]
        if (code > 0).all():
            break
        z, m0 = z1, m1
    found = np.flatnonzero(code > 0)
    if depth > 1 and found.size:
        c2, f2, z2 = _refine(make_loop, idx[found], z_from[:, found], _sub(m_from, found),
                             t, h, t_sig, None if u_held is None else u_held[:, found], n, depth - 1)
        ok = c2 > 0
        g = found[ok]
        code[g], frac[g], z_at[:, g] = c2[ok], (j_at[g] + f2[ok]) / n, z2[:, ok]
    return code, frac, z_at


def _sub(m, keep, copy: bool = False):
    """The margins ``m`` (:func:`_margins`) of the runs ``keep``."""
    return tuple(None if v is None else (v[keep].copy() if copy else v[keep]) for v in m)


def _progress_printer(label: str, stream=sys.stderr):
    def show(t, t_end, active, total, elapsed):
        print(f"{label}: t = {t:5.1f}/{t_end:g} s, {active}/{total} runs still going, "
              f"{elapsed:5.1f} s", file=stream, flush=True)
    return show


def simulate_batch(setup: Setup, runs: Runs, dt: float | None = None, *, record: bool = False,
                   progress: bool | str | Callable = False, n_jobs: int = 1,
                   substeps: tuple[int, int] = (8, 3), engine: str | None = None,
                   deadline: float | None = None) -> BatchResult:
    """Integrate all ``runs`` of ``setup`` together with RK4 at step ``dt`` (None: :func:`auto_dt`).

    ``n_jobs > 1`` (-1: every core) splits the runs into that many chunks of at
    least ``MIN_CHUNK`` runs, integrated in parallel processes (joblib). A step in which a run meets an event is re-taken for that
    run in ``substeps = (n, depth)``: ``n`` sub-steps, the one holding the event
    again in ``n``, ``depth`` levels (default resolution ``dt / 512``), to find
    which event came first and when. ``record=True``
    also keeps every run's closed-loop state every ``setup.dt_out`` (a multiple of
    ``dt``) in ``rec``, for metrics of the whole trajectory. ``progress`` prints
    the state of the batch to stderr every 10 % of the horizon (a string is the label).

    ``engine`` (None: ``setup.batch_engine``, ``sim.batch_engine`` in conf/sim/default.yaml):
    ``"compiled"`` runs the same RK4 in :func:`pipeline.sim.compiled_batch.batch_compiled` on
    ``n_jobs`` threads (``progress``: a line per tenth of the runs), when the loop has a compiled batch form
    (:func:`~pipeline.sim.compiled_batch.batch_supports`); ``"numpy"``, or a loop without that
    form, runs the arrays over runs here. Both give the same outcomes run by run (docs/engines.md).

    ``deadline`` (a ``time.monotonic()`` value; a batch command's whole budget, ``roa.max_wall_s``):
    past it the runs not yet done end ``solver_failed`` (counted in ``unfinished``), as a single run
    past ``sim.max_wall_s`` does; checked between slices (compiled) or steps (numpy).
    """
    n_runs = len(runs)
    if dt is None:
        dt = auto_dt(setup, record=record)
    if (setup.batch_engine if engine is None else engine) == "compiled":
        from pipeline.sim import compiled_batch

        why = compiled_batch.batch_supports(setup, runs)
        if why is None:
            label = (progress if isinstance(progress, str) else "batch") if progress else None
            return compiled_batch.batch_compiled(setup, runs, dt, record, substeps, n_jobs, progress=label,
                                                 deadline=deadline)
        fallback_note("sim.batch_engine=compiled", why, "integrated by the numpy batch instead, several times "
                      "slower (docs/performance.md)")
    from joblib import Parallel, cpu_count, delayed

    # a chunk below a few thousand runs is not worth a process: numpy's per-call cost dominates
    n = min(-(-n_runs // MIN_CHUNK), cpu_count() if n_jobs < 0 else n_jobs)
    if n > 1:
        t0 = time.perf_counter()
        chunks = np.array_split(np.arange(n_runs), n)
        label = progress if isinstance(progress, str) else "batch"
        parts = Parallel(n_jobs=n)(
            delayed(_simulate_batch)(setup, runs.subset(c), dt, record,
                                     f"{label}[{i + 1}/{n}]" if progress else False, substeps, deadline)
            for i, c in enumerate(chunks))
        return BatchResult.concatenate(parts, time.perf_counter() - t0)
    return _simulate_batch(setup, runs, dt, record, progress, substeps, deadline)


def _simulate_batch(setup: Setup, runs: Runs, dt: float, record: bool, progress, substeps,
                    deadline: float | None = None) -> BatchResult:
    if setup.coulomb is not None:  # never integrated without its switches
        raise ConfigError("plant.coulomb: the batch engines do not integrate Coulomb friction's stick-slip events "
                          "(nor track.stop=inelastic); such runs go one at a time (roa.engine=auto or single)")
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    n_runs = len(runs)
    x0 = runs.x0
    n_steps = batch_steps(setup.t_end, dt)

    stacked = stack_params(runs.params) if runs.params is not None else None
    noise_full = {k: BatchNoise.from_seeds(setup.noise[k], seeds, setup.t_end)
                  for k, seeds in runs.noise_seeds.items()}

    def setup_for(idx) -> Setup:
        changes: dict[str, Any] = {}
        if stacked is not None:
            changes["plant"] = runs.make_plant(take_params(stacked, idx))
        if noise_full:
            changes["noise"] = {**setup.noise, **{k: n.take(idx) for k, n in noise_full.items()}}
        return replace(setup, **changes) if changes else setup

    alive = np.arange(n_runs)
    loop = ClosedLoop(setup_for(alive))
    breakpoints_on_grid(loop, dt)
    s = loop.s
    sample_every = None
    if s.controller.sample_time:
        sample_every = s.controller.sample_time / dt
        if abs(sample_every - round(sample_every)) > 1e-6:
            raise ValueError(f"batch dt = {dt:g} s does not divide the controller's sample time")
        sample_every = int(round(sample_every))
    delayed = DelayedOutputs(s, dt) if s.delay is not None else None

    xa0 = np.asarray(s.actuator.initial_state(x0.T), dtype=float)
    if xa0.ndim == 1:
        xa0 = np.repeat(xa0[:, None], n_runs, axis=1)
    z = np.vstack((x0.T, xa0.reshape(loop.na, n_runs), np.zeros((loop.nc, n_runs))))
    nz = z.shape[0]

    outcome = np.full(n_runs, "ok", dtype=object)
    t_event = np.full(n_runs, np.nan)
    z_final = np.full((n_runs, nz), np.nan)
    angle_i = s.plant.index(s.plant.angle_state) if s.plant.angle_state else None
    peak = np.abs(x0[:, angle_i]) if angle_i is not None else np.zeros(n_runs)

    rec_every = t_rec = rec = None
    if record:
        rec_every, t_rec, rec = record_buffer(s.dt_out, dt, n_steps, nz, n_runs)
        rec[0] = z

    show = None
    if progress:
        show = progress if callable(progress) else _progress_printer(progress if isinstance(progress, str)
                                                                      else "batch")
    tick = max(1, n_steps // 10)
    run_steps = 0
    unfinished = 0
    u_held = None

    sub = _sub

    with np.errstate(all="ignore"):  # a diverging run is caught as an event and frozen, not warned about
        # a start already past the singularity or the fall angle (simulate's start-of-piece check)
        m = _margins(loop, 0.5 * dt, z)
        bad = np.zeros(n_runs, dtype=bool) if m[1] is None else m[1] <= 0
        outcome[bad] = "singular"
        outcome[~bad & (m[0] <= 0)] = "fallen"
        bad |= m[0] <= 0
        if m[2] is not None:  # a start beyond an end stop
            outcome[~bad & (m[2] <= 0)] = "track_limit"
            bad |= m[2] <= 0
        t_event[bad], z_final[bad] = 0.0, z[:, bad].T
        if bad.any():
            keep = ~bad
            alive, z, m = alive[keep], z[:, keep], sub(m, keep)
            loop = ClosedLoop(setup_for(alive))
        for k in range(n_steps):
            if not alive.size:
                break
            t = k * dt
            if deadline is not None and time.monotonic() > deadline:  # the command's budget is spent
                outcome[alive], t_event[alive], z_final[alive] = "solver_failed", t, z.T
                unfinished = int(alive.size)
                alive = alive[:0]
                break
            t_mid = t + 0.5 * dt
            if delayed is not None:
                u_held = delayed.output(k, loop, z, t, t_mid)
            elif sample_every is not None and k % sample_every == 0:
                xp, _, xc = loop.split(z)
                u_held = s.controller.output(t, xc, loop.measured(t_mid, xp), s.reference(t_mid))
            z1 = _rk4(loop, z, t, dt, t_mid, u_held)
            run_steps += alive.size
            code, frac, m1 = _events(loop, t_mid, m, z1)
            hit = code > 0
            if hit.any():
                idx = np.flatnonzero(hit)
                c2, f2, z_at = _refine(lambda j: ClosedLoop(setup_for(alive[j])), idx, z[:, idx], sub(m, idx),
                                       t, dt, t_mid, None if u_held is None else u_held[:, idx], *substeps)
                found = c2 > 0  # else keep the coarse step's verdict
                code[idx[found]], frac[idx[found]] = c2[found], f2[found]
                z_ev = z1[:, idx]
                z_ev[:, found] = z_at[:, found]
                g = alive[idx]
                outcome[g] = np.array(EVENTS, dtype=object)[code[idx]]
                t_event[g] = t + dt * frac[idx]
                z_final[g] = z_ev.T
                if angle_i is not None:
                    peak[g] = np.maximum(peak[g], np.minimum(np.abs(z_ev[angle_i]), s.fall_angle))
                keep = ~hit
                alive, z1, m1 = alive[keep], z1[:, keep], sub(m1, keep)
                if u_held is not None:
                    u_held = u_held[:, keep]
                if delayed is not None:
                    delayed.keep(keep)
                loop = ClosedLoop(setup_for(alive))
            z, m = z1, m1
            if angle_i is not None and alive.size:
                peak[alive] = np.maximum(peak[alive], np.abs(z[angle_i]))
            if rec is not None and (k + 1) % rec_every == 0:
                rec[(k + 1) // rec_every][:, alive] = z
            if show is not None and ((k + 1) % tick == 0 or k + 1 == n_steps):
                show(t + dt, setup.t_end, int(alive.size), n_runs, time.perf_counter() - t_wall)
    if alive.size:
        z_final[alive] = z.T
    return BatchResult(outcome=outcome, t_event=t_event, z_final=z_final, peak_abs_angle=peak,
                       state_names=tuple(setup.plant.state_names), x0=x0, dt=dt, t_end=setup.t_end,
                       wall_seconds=time.perf_counter() - t_wall, steps=n_steps, run_steps=run_steps,
                       cpu_seconds=time.process_time() - t_cpu, t_rec=t_rec, rec=rec, unfinished=unfinished)


class DelayedOutputs:
    """The delay's buffer on the numpy batch (:mod:`pipeline.model.delay`): the outputs read at the
    grid instants still in flight, one column per run alive; step ``k`` is held at the one acting on it."""

    def __init__(self, s: Setup, dt: float):
        self.every, self.shift = s.delay.steps(dt)
        self.m = s.plant.n_inputs
        self.outs: dict[int, np.ndarray] = {}
        self.velocities = DifferencedVelocities(s.velocity) if s.velocity is not None else None

    def output(self, k: int, loop: ClosedLoop, z, t: float, t_mid: float) -> np.ndarray:
        s = loop.s
        if k % self.every == 0:
            xp, _, xc = loop.split(z)
            y = loop.measured(t_mid, xp)
            if self.velocities is not None:
                y = self.velocities(y)
            u = np.asarray(s.controller.output(t, xc, y, s.reference(t_mid)), dtype=float)
            self.outs[k // self.every] = np.array(np.broadcast_to(u.reshape(self.m, -1), (self.m, z.shape[1])))
        j = (k - self.shift) // self.every if k >= self.shift else -1
        for old in [i for i in self.outs if i < j]:  # no later step reads them
            del self.outs[old]
        return self.outs[j] if j >= 0 else np.zeros((self.m, z.shape[1]))

    def keep(self, keep) -> None:
        """Only the runs ``keep`` go on (the others met an event)."""
        self.outs = {j: v[:, keep] for j, v in self.outs.items()}
        if self.velocities is not None:
            self.velocities.keep(keep)


def _one(setup: Setup) -> tuple[str, float, np.ndarray, float, str]:
    res = simulate(setup)
    # the columns themselves: a DataFrame per run would only be built to be read back
    states = np.column_stack([res.columns[k] for k in setup.plant.state_names])
    if not len(states):  # ended at t = 0 (a start at the singularity): the start is the end
        states = setup.x0[None, :]
    xf = states[-1]
    angle = setup.plant.angle_state
    peak = float(np.max(np.abs(states[:, setup.plant.index(angle)]))) if angle else 0.0
    return res.outcome, (math.nan if res.t_event is None else res.t_event), xf, peak, res.engine


def simulate_each(setup: Setup, runs: Runs, n_jobs: int = 1, progress: bool = False,
                  dt_out: float | None = None, deadline: float | None = None) -> pd.DataFrame:
    """The same runs one by one through :func:`pipeline.sim.simulate.simulate`, with the setup's
    ``sim.engine`` (the compiled adaptive engine by default, ``scipy`` the reference).

    The reference the batch engine is checked against, and the fallback for a
    plant, controller or actuator whose code does not broadcast over runs.
    Returns the columns of :meth:`BatchResult.frame`, with ``attrs["engine"]`` the
    single-run engine(s) that integrated them (``+``-joined). ``dt_out`` coarsens the
    trajectory each run keeps (the outcome and final state do not depend on it;
    the peak angle is then read off fewer samples).
    """
    base = setup if dt_out is None else replace(setup, dt_out=dt_out)
    n_runs = len(runs)
    given = [n_runs]  # how many runs were handed out before the deadline (``deadline``: as simulate_batch's)

    def setups():
        for i in range(n_runs):
            if deadline is not None and time.monotonic() > deadline:
                given[0] = i
                return
            yield runs.setup_for(base, i)

    if n_jobs == 1:
        out = [_one(s) for s in setups()]
    else:
        from joblib import Parallel, delayed

        out = Parallel(n_jobs=n_jobs, batch_size=32, verbose=5 if progress else 0)(
            delayed(_one)(s) for s in setups())
    unfinished = n_runs - len(out)
    angle = setup.plant.angle_state
    for i in range(len(out), n_runs):  # not started within the budget: ended at the start, solver_failed
        x0 = runs.x0[i]
        out.append(("solver_failed", 0.0, x0, abs(x0[setup.plant.index(angle)]) if angle else 0.0, setup.engine))
    cols: dict[str, Any] = {f"{k}0": runs.x0[:, i] for i, k in enumerate(setup.plant.state_names)}
    cols["outcome"] = np.array([o[0] for o in out], dtype=object)
    cols["t_event"] = np.array([o[1] for o in out])
    xf = np.array([o[2] for o in out]).reshape(len(runs), -1)
    for i, k in enumerate(setup.plant.state_names):
        cols[f"{k}_final"] = xf[:, i]
    cols["peak_abs_angle_deg"] = np.degrees([o[3] for o in out])
    frame = pd.DataFrame(cols)
    frame.attrs["engine"] = "+".join(sorted({o[4] for o in out[:n_runs - unfinished]})) or setup.engine
    frame.attrs["unfinished"] = unfinished
    return frame


def broadcasts(setup: Setup, n: int = 3, seed: int = 0) -> str | None:
    """``None`` if the closed loop of ``setup`` evaluates a batch column by column alike.

    Otherwise a one-line reason (an exception, or a column that differs) -- then
    the analyses fall back to :func:`simulate_each`. Plants, controllers and
    actuators broadcast when they index states as ``x[i]`` and use numpy ufuncs.
    """
    why = _no_fixed_step(setup)
    if why is not None:
        return why
    loop = ClosedLoop(setup)
    nz = loop.np_ + loop.na + loop.nc
    rng = np.random.default_rng(seed)
    z = 0.05 * rng.standard_normal((nz, n))
    try:
        piece = loop.piece(0.0)
        many = np.asarray(loop.rhs(0.0, z, piece, None), dtype=float)
        one = np.column_stack([loop.rhs(0.0, z[:, j], piece, None) for j in range(n)])
    except Exception as exc:  # noqa: BLE001 - any failure means "not batch-capable"
        return f"{type(exc).__name__}: {exc}"
    if many.shape != one.shape or not np.allclose(many, one, rtol=1e-12, atol=1e-12):
        return f"batched right-hand side has shape {many.shape} or values different from column-wise {one.shape}"
    return None


def _no_fixed_step(setup: Setup) -> str | None:
    """Why no fixed-step batch (numpy or compiled) integrates this loop, whatever its code; None if one may."""
    if setup.coulomb is not None:
        return ("Coulomb friction or an inelastic end stop (plant.coulomb, track.stop): their switches are events of "
                "each run, which a fixed-step batch does not locate")
    if getattr(setup.actuator, "stiff", False):
        # a fast internal loop (the motor's electrical pole, ~ -2.9e3 rad/s) is far past the fixed-step
        # RK4's stability limit at the batch step (|lambda| dt <= 2.8): it needs the implicit solver
        return (f"actuator {setup.actuator.name} is stiff: its fast pole is past the fixed-step RK4's "
                "stability limit at a batch step")
    return None


def batch_refusal(setup: Setup, runs: Runs | None = None) -> str | None:
    """``None`` if :func:`simulate_batch` runs this loop as a batch with the setup's ``sim.batch_engine``:
    the compiled batch kernel has its form (:func:`~pipeline.sim.compiled_batch.batch_supports`; a law
    need not broadcast there), or its code broadcasts over runs (:func:`broadcasts`) for the numpy
    batch; never for a loop no fixed step integrates (stick-slip events, a stiff actuator). Otherwise the
    numpy batch's reason."""
    why = _no_fixed_step(setup)
    if why is not None:
        return why
    if setup.batch_engine == "compiled":
        from pipeline.sim import compiled_batch  # numba only when the compiled engine is asked for

        if compiled_batch.batch_supports(setup, runs) is None:
            return None
    return broadcasts(setup)
