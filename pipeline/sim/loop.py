"""The closed loop every engine integrates: its setup (:class:`Setup`), right-hand side and signals
(:class:`ClosedLoop`), result (:class:`SimResult`) and trajectory columns (:func:`frame`).

The engines (:mod:`pipeline.sim.simulate`'s scipy path, :mod:`pipeline.sim.compiled`, the batches)
import these; the engine switch (:func:`pipeline.sim.simulate.simulate`) imports the engines.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.model.actuators import Actuator
from pipeline.model.controllers.base import Controller
from pipeline.model.delay import Delay
from pipeline.model.friction import FR_SIZE, Coulomb, crossed, engine_array, event_code  # noqa: F401 (FR_SIZE, crossed)
from pipeline.model.friction import compiled as coulomb_of
from pipeline.model.plants.base import Plant
from pipeline.model.sensors import VelocityDifference, filtered_difference, quantize
from pipeline.model.signals import BandLimitedWhiteNoise, Signal
from pipeline.sim.trajectory import Trajectory

OUTCOMES = ("ok", "fallen", "singular", "solver_failed", "track_limit")
#: a state this large means the integration has blown up
BLOWUP = 1e8
#: an impulse narrower than this (s) is delivered as the jump of the state it causes in the
#: limit of zero width (its momentum, through the closed loop's own equations) instead of being
#: integrated as a piece: the breakpoints are rounded to 1e-12 s, which would change a narrower
#: pulse's area by more than 1e-6, and drop one below 1e-12 s altogether
MIN_PULSE_WIDTH = 1e-6


@dataclass
class Setup:
    """Everything one run needs, already validated (see :mod:`pipeline.setup.scenario`)."""

    plant: Plant
    controller: Controller
    actuator: Actuator
    x0: np.ndarray
    t_end: float
    reference: Signal = field(default_factory=Signal)
    input: Signal = field(default_factory=Signal)
    #: state name -> noise added to that state's measurement
    noise: dict[str, BandLimitedWhiteNoise] = field(default_factory=dict)
    #: encoders (``sensors.resolution``): the quantization step of each plant state's measurement
    #: (0.0: exact); ``()``: none quantized (pipeline.model.sensors)
    resolution: tuple[float, ...] = ()
    #: the controller's output applied late (``delay.*``, pipeline.model.delay); None: on time
    delay: Delay | None = None
    #: ``sensors.velocity=difference``: the velocities the controller reads at its grid's instants, a filtered
    #: difference of the measured positions (pipeline.model.sensors); None: the true velocities
    velocity: VelocityDifference | None = None
    dt_out: float = 0.01
    method: str = "RK45"
    #: ``sim.method`` named a method (not ``auto``): the compiled engine then runs only RK45's pair
    method_explicit: bool = False
    rtol: float = 1e-7
    atol: float = 1e-9
    max_step: float = math.inf
    fall_angle: float = math.pi / 2
    stop_on_fall: bool = True
    #: the cart's end stops at ``+/- track`` (m, ``track.half_length``; inf: none): reaching one ends the
    #: run ``track_limit`` (pipeline.model.track)
    track: float = math.inf
    #: Coulomb friction with stick-slip (``plant.coulomb``, pipeline.model.friction); None: none
    coulomb: Coulomb | None = None
    #: with Coulomb friction, the most stick-slip switches a run may take (``sim.limits.switches``); past
    #: it the run ends ``solver_failed`` (the friction chatters)
    max_switches: float = math.inf
    #: wall-clock budget of one run, s (``sim.max_wall_s``); past it the run ends ``solver_failed``
    max_wall_s: float = math.inf
    #: ``sim.engine``: ``compiled`` (pipeline.sim.compiled) or ``scipy`` (solve_ivp, the reference)
    engine: str = "compiled"
    #: ``sim.batch_engine``: ``compiled`` (pipeline.sim.compiled_batch) or ``numpy`` (pipeline.sim.batch)
    batch_engine: str = "compiled"
    #: ``sim.batch_dt_max``, s: the largest RK4 step :func:`pipeline.sim.batch.auto_dt` fits to the
    #: signals (None: not configured, a batch needs its step given)
    batch_dt_max: float | None = None


@dataclass
class SimResult:
    #: the sampled columns (``trajectory.csv``); :attr:`trajectory` is their DataFrame
    columns: Trajectory
    outcome: str
    t_event: float | None = None
    message: str = ""
    #: remarks on how the run was carried out (e.g. an impulse delivered as a jump)
    notes: list[str] = field(default_factory=list)
    #: the engine that integrated the run: ``compiled`` or ``scipy``
    engine: str = "scipy"
    #: with Coulomb friction: ``(t, code)`` of each stick-slip switch (pipeline.model.friction.event_code)
    switches: list = field(default_factory=list)

    @property
    def trajectory(self):
        """The trajectory as a pandas DataFrame (built on first use)."""
        return self.columns.frame()


class ClosedLoop:
    """The right-hand side and the per-sample signals of one setup."""

    def __init__(self, s: Setup):
        self.s = s
        self.np_, self.na = s.plant.n_states, s.actuator.n_states
        self.nc = s.controller.n_states
        self.noise_idx = [(s.plant.index(k), n) for k, n in s.noise.items()]
        self.quant_idx = [(i, d) for i, d in enumerate(s.resolution) if d > 0]
        #: Coulomb friction: its functions, levels and the elements' modes (+1/-1 slip, 0 stick)
        self.coulomb = None if s.coulomb is None else coulomb_of(s.plant)
        self.fr = None if s.coulomb is None else engine_array(s.coulomb)
        self.modes = [1.0, 1.0]

    def split(self, z):
        return z[:self.np_], z[self.np_:self.np_ + self.na], z[self.np_ + self.na:]

    def piece(self, t: float) -> tuple[np.ndarray | None, float, float]:
        """The piecewise-constant signals at ``t``: measurement offsets (None: no noise),
        reference, input. A batch's noise gives one offset per run (a trailing run axis)."""
        s = self.s
        offset = None
        if self.noise_idx:
            values = [(i, n(t)) for i, n in self.noise_idx]
            offset = np.zeros((self.np_,) + np.shape(values[0][1]))
            for i, v in values:
                offset[i] = v
        return offset, s.reference(t), s.input(t)

    def measure(self, xp, piece) -> np.ndarray:
        """What the controller sees: the true plant state plus the piece's noise, quantized by the
        encoders (``y = q(x + noise)``, :func:`pipeline.model.sensors.quantize`)."""
        offset = piece[0]
        y = xp
        if offset is not None:
            if offset.ndim < np.ndim(xp):  # one realization shared by a batch of runs
                offset = offset[:, None]
            y = xp + offset
        if self.quant_idx:
            y = np.array(y, dtype=float)  # a copy: the state itself stays exact
            for i, delta in self.quant_idx:
                y[i] = quantize(y[i], delta)
        return y

    def measured(self, t: float, xp) -> np.ndarray:
        return self.measure(np.asarray(xp, dtype=float), self.piece(t))

    def parts(self, z, piece):
        """``(xp, xa, xc, y)``: the split state and the measured plant state.

        One state (a 1-D ``z``, as the solver passes it) comes as lists of Python
        floats: numpy's cost per operation on a scalar is most of a one-run
        right-hand side, and float arithmetic gives the same values. A batch
        (``(n, N)``, :mod:`pipeline.sim.batch`) stays arrays.
        """
        if np.ndim(z) != 1:
            xp, xa, xc = self.split(z)
            return xp, xa, xc, self.measure(xp, piece)
        xp, xa, xc = self.split(z.tolist())
        exact = piece[0] is None and not self.quant_idx
        return xp, xa, xc, xp if exact else self.measure(z[:self.np_], piece).tolist()

    def signals(self, t: float, z, u_held=None, piece=None):
        """Everything at time ``t``: measured state, reference, commanded and applied input."""
        piece = self.piece(t) if piece is None else piece
        return self._signals(t, *self.parts(z, piece), piece, u_held)

    def _signals(self, t, xp, xa, xc, y, piece, u_held):
        s = self.s
        _, r, u_in = piece
        u_fb = s.controller.output(t, xc, y, r) if u_held is None else u_held
        u_cmd = u_fb + u_in
        u_app, dxa, extra = s.actuator.apply(t, xa, u_cmd, xp)
        return y, r, u_cmd, u_app, dxa, extra

    def rhs(self, t, z, piece, u_held):
        # the signals are constant on a piece, computed once for it (see simulate)
        s = self.s
        xp, xa, xc, y = self.parts(z, piece)
        _, r, _, u_app, dxa, _ = self._signals(t, xp, xa, xc, y, piece, u_held)
        if self.coulomb is None:
            dxp = s.plant.dynamics(t, xp, u_app)
        else:
            dxp = np.array(self.coulomb.derivative(xp, u_app[0], s.plant.coefficients, self.fr, *self.modes)[:4])
        if not (self.na or self.nc):
            return dxp
        parts = [dxp] + ([dxa] if self.na else []) + ([s.controller.update(t, xc, y, r)] if self.nc else [])
        # axis 0 is the state; a batch of runs (pipeline.sim.batch) adds a trailing run axis
        return np.concatenate(parts, axis=0)

    def friction(self, t: float, z, piece, u_held) -> tuple[float, float, float]:
        """``(applied force, Ff, Tf)`` at ``(t, z)`` in the present modes (pipeline.model.friction)."""
        xp, xa, xc, y = self.parts(z, piece)
        u_app = self._signals(t, xp, xa, xc, y, piece, u_held)[3]
        f = float(u_app[0])
        d = self.coulomb.derivative(xp, f, self.s.plant.coefficients, self.fr, *self.modes)
        return f, d[4], d[5]

    def switch(self, t: float, z, piece, u_held, which: int, log: list | None) -> np.ndarray:
        """The state after a stick-slip switch of element ``which`` (-1: the modes made consistent at a
        start or a piece's start), the modes updated and each change appended to ``log`` as ``(t, code)``."""
        f = self.friction(t, z, piece, u_held)[0]
        xp = np.asarray(z[:self.np_], dtype=float)
        pos, v, w, mc, mp, held = self.coulomb.switch(xp, f, self.s.plant.coefficients, self.fr, *self.modes, which)
        z = np.array(z, dtype=float)
        for i, value in zip(self.coulomb.states, (pos, v, w)):
            z[i] = value
        if log is not None:
            moved = held != self.fr[10]  # the stop's impact or release: the cart's own mode change is part of it
            for i, (before, after) in enumerate(zip((*self.modes, self.fr[10]), (mc, mp, held))):
                code = event_code(i, before, after)
                if code >= 0 and (i == 2 or (self.fr[1 + 2 * i] > 0 and not (i == 0 and moved))):
                    log.append((float(t), code))
        self.modes = [mc, mp]
        self.fr[10] = held
        return z

    def breakpoints(self) -> np.ndarray:
        s = self.s
        pts = [np.array([0.0, s.t_end]), *(np.asarray(g.breakpoints(s.t_end), dtype=float)
                                          for g in (s.reference, s.input, *s.noise.values()))]
        if s.controller.sample_time:
            pts.append(np.arange(int(math.ceil(s.t_end / s.controller.sample_time)) + 1) * s.controller.sample_time)
        if s.delay is not None:
            pts.append(s.delay.breakpoints(s.t_end))
        pts = np.concatenate(pts)
        # + 0.0: a -0.0 is the 0.0 it equals (np.unique would keep either)
        return np.unique(np.round(pts[(pts >= 0.0) & (pts <= s.t_end)], 12) + 0.0)


class DifferencedVelocities:
    """``sensors.velocity=difference`` on the scipy path and the numpy batch: the filter's state (the last
    readings and estimates), one column per run in a batch."""

    def __init__(self, v: VelocityDifference):
        self.v = v
        self.pos, self.vel = [p for p, _ in v.pairs], [q for _, q in v.pairs]
        self.last = None

    def __call__(self, y) -> np.ndarray:
        """``y`` (a measured state, or one per run as columns) with its velocities the filtered differences."""
        y = np.array(y, dtype=float)  # a copy: the state itself stays exact
        p = y[self.pos]
        if self.last is None:
            self.last = (p, np.zeros_like(p))
        v = filtered_difference(p, self.last[0], self.last[1], self.v.period, self.v.alpha)
        self.last = (p, v)
        y[self.vel] = v
        return y

    def keep(self, keep) -> None:
        """Only the runs ``keep`` go on (a batch)."""
        if self.last is not None:
            self.last = (self.last[0][:, keep], self.last[1][:, keep])


def narrow_pulses(s: Setup) -> list[tuple[str, Signal]]:
    """``(role, signal)`` of the impulses (``signals.reference``/``input``) narrower than
    :data:`MIN_PULSE_WIDTH` that act within the run: :func:`simulate` delivers each as a jump."""
    return [(role, sig) for role in ("reference", "input") if (sig := getattr(s, role)).kind == "impulse"
            and sig.width < MIN_PULSE_WIDTH and sig.t0 < s.t_end]


def column_count(s: Setup) -> int:
    """How many columns :func:`frame` gives a run of ``s`` (before it runs: its memory is checked)."""
    return (1 + len(s.plant.state_names) + len(s.plant.input_names) + bool(s.plant.reference_state)
            + len(s.noise) + len(s.actuator.output_names) + len(getattr(s.controller, "state_names", ())))


def frame(loop: ClosedLoop, t, z, y, r, u_cmd, extra) -> Trajectory:
    """The trajectory's columns from the samples (``z`` a row per sample) and their signals
    (``y``, ``r``, ``u_cmd``, ``extra``: a row per quantity, a column per sample)."""
    s = loop.s
    cols: dict[str, list] = {"t": t}
    for i, name in enumerate(s.plant.state_names):
        cols[name] = z[:, i]
    for j, name in enumerate(s.plant.input_names):
        cols[name] = u_cmd[j]
    if s.plant.reference_state:
        cols[f"{s.plant.reference_state}_ref"] = r[0]
    for k in s.noise:
        cols[f"{k}_meas"] = y[s.plant.index(k)]
    for j, name in enumerate(s.actuator.output_names):
        cols[name] = extra[j]
    for j, name in enumerate(getattr(s.controller, "state_names", ())):
        cols[name] = z[:, loop.np_ + loop.na + j]
    return Trajectory(cols)
