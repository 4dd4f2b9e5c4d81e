"""A batch's types, shared by both batch engines (:mod:`pipeline.sim.batch`, the numpy one and the
switch; :mod:`pipeline.sim.compiled_batch`): what varies per run (:class:`Runs`, :class:`BatchNoise`),
the result (:class:`BatchResult`) and the fixed step grid."""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
import pandas as pd

from pipeline.model.signals import BandLimitedWhiteNoise
from pipeline.sim.loop import ClosedLoop, Setup


class BatchNoise:
    """Band-limited white noise with one realization per run: ``(N, K)`` held samples.

    Row ``i`` is exactly ``BandLimitedWhiteNoise(power, sample_time, seeds[i])``,
    so run ``i`` can be replayed alone with ``signals.noise.<state>.seed=seeds[i]``.
    """

    breakpoints = BandLimitedWhiteNoise.breakpoints

    def __init__(self, samples: np.ndarray, sample_time: float):
        self.samples, self.sample_time = samples, sample_time

    @classmethod
    def from_seeds(cls, like: BandLimitedWhiteNoise, seeds: Sequence[int], t_end: float) -> BatchNoise:
        rows = [BandLimitedWhiteNoise(like.power, like.sample_time, int(s), t_end).samples for s in seeds]
        return cls(np.vstack(rows), like.sample_time)

    def __call__(self, t: float) -> np.ndarray:
        k = min(int(t / self.sample_time), self.samples.shape[1] - 1)
        return self.samples[:, max(k, 0)]

    def take(self, idx) -> BatchNoise:
        return BatchNoise(self.samples[idx], self.sample_time)


def batch_steps(t_end: float, dt: float) -> int:
    """How many fixed steps of ``dt`` make ``t_end``; a ``dt`` that does not divide it is refused.
    Both batch engines step through it."""
    n_steps = int(round(t_end / dt))
    if abs(n_steps * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError(f"batch dt = {dt:g} s does not divide t_end = {t_end:g} s")
    return n_steps


def record_buffer(dt_out: float, dt: float, n_steps: int, nz: int, n_runs: int):
    """``(every, t_rec, rec)`` for recording every run's state each ``dt_out``: one row every
    ``every`` steps at the times ``t_rec``, into ``rec`` of shape ``(len(t_rec), nz, n_runs)``
    (NaN until written). Both batch engines record through it."""
    q = dt_out / dt
    if abs(q - round(q)) > 1e-6:
        raise ValueError(f"record needs sim.dt_out ({dt_out:g} s) to be a multiple of dt ({dt:g} s)")
    every = int(round(q))
    t_rec = np.arange(0, n_steps + 1, every) * dt
    if t_rec.size * nz * n_runs * 8 > 2e9:
        raise ValueError("record would need more than 2 GB; record fewer runs or a coarser dt_out")
    return every, t_rec, np.full((t_rec.size, nz, n_runs), np.nan)


def stack_params(params: Sequence[Any]):
    """One parameter dataclass whose fields are arrays over runs, from one per run."""
    first = params[0]
    return replace(first, **{f.name: np.array([getattr(p, f.name) for p in params], dtype=float)
                             for f in fields(first)})


def take_params(stacked, idx):
    return replace(stacked, **{f.name: getattr(stacked, f.name)[idx] for f in fields(stacked)})


@dataclass
class Runs:
    """What varies from run to run; everything else comes from the shared :class:`Setup`.

    ``x0``: ``(N, n)`` initial plant states. ``params``: one parameter dataclass per
    run for the *true* plant (the controller keeps its nominal model) with
    ``make_plant(params) -> Plant`` building the simulated plant from it (the
    plant class must accept array-valued parameters, as ``CartPendulum`` does).
    ``noise_seeds``: state -> ``N`` seeds, with power and sample time from
    ``setup.noise[state]``.
    """

    x0: np.ndarray
    params: Sequence[Any] | None = None
    make_plant: Callable[[Any], Any] | None = None
    noise_seeds: Mapping[str, Sequence[int]] = field(default_factory=dict)

    def __post_init__(self):
        self.x0 = np.atleast_2d(np.asarray(self.x0, dtype=float))
        n = len(self)
        if self.params is not None:
            if self.make_plant is None or len(self.params) != n:
                raise ValueError("Runs.params needs one entry per run and make_plant")
        for k, seeds in self.noise_seeds.items():
            if len(seeds) != n:
                raise ValueError(f"Runs.noise_seeds[{k!r}] needs one seed per run")

    def __len__(self) -> int:
        return self.x0.shape[0]

    def subset(self, idx) -> Runs:
        idx = np.asarray(idx)
        return Runs(self.x0[idx], None if self.params is None else [self.params[i] for i in idx],
                    self.make_plant, {k: np.asarray(v)[idx] for k, v in self.noise_seeds.items()})

    def setup_for(self, setup: Setup, i: int) -> Setup:
        """The single-run :class:`Setup` of run ``i`` (for :func:`pipeline.sim.simulate.simulate`)."""
        changes: dict[str, Any] = {"x0": self.x0[i].copy()}
        if self.params is not None:
            changes["plant"] = self.make_plant(self.params[i])
        if self.noise_seeds:
            noise = dict(setup.noise)
            for k, seeds in self.noise_seeds.items():
                like = setup.noise[k]
                noise[k] = BandLimitedWhiteNoise(like.power, like.sample_time, int(seeds[i]), setup.t_end)
            changes["noise"] = noise
        return replace(setup, **changes)


@dataclass
class BatchResult:
    """Per-run outcome and end state of a batch (arrays of length ``N``)."""

    outcome: np.ndarray
    t_event: np.ndarray          # s; NaN for runs without an event
    z_final: np.ndarray          # (N, nz): plant, actuator, controller states at the end or the event
    peak_abs_angle: np.ndarray   # rad; max |angle state| over the step grid up to the end/event
    state_names: tuple[str, ...]
    x0: np.ndarray
    dt: float
    t_end: float
    wall_seconds: float
    steps: int
    #: run-steps actually integrated (frozen runs cost nothing)
    run_steps: int
    #: CPU time of the integration, summed over the processes that did it
    cpu_seconds: float = math.nan
    t_rec: np.ndarray | None = None
    #: (n_samples, nz, N) states every ``dt_out`` (NaN after a run's event); with ``record=True``
    rec: np.ndarray | None = None
    #: ``compiled`` (pipeline.sim.compiled_batch.batch_compiled) or ``numpy`` (the arrays over a run axis here)
    engine: str = "numpy"
    #: runs the batch's wall-clock budget (``deadline``) ended before they were done: ``solver_failed``,
    #: as a single run past ``sim.max_wall_s`` ends
    unfinished: int = 0

    @property
    def n_runs(self) -> int:
        return self.outcome.size

    @classmethod
    def concatenate(cls, parts: Sequence[BatchResult], wall_seconds: float) -> BatchResult:
        """The result of chunks integrated apart (in order), as one batch."""
        cat = lambda name, axis=0: np.concatenate([getattr(p, name) for p in parts], axis=axis)  # noqa: E731
        first = parts[0]
        return cls(outcome=cat("outcome"), t_event=cat("t_event"), z_final=cat("z_final"),
                   peak_abs_angle=cat("peak_abs_angle"), state_names=first.state_names, x0=cat("x0"),
                   dt=first.dt, t_end=first.t_end, wall_seconds=wall_seconds, steps=first.steps,
                   run_steps=sum(p.run_steps for p in parts), cpu_seconds=sum(p.cpu_seconds for p in parts),
                   t_rec=first.t_rec, engine=first.engine, unfinished=sum(p.unfinished for p in parts),
                   rec=None if first.rec is None else cat("rec", 2))

    def frame(self) -> pd.DataFrame:
        """One row per run: start, outcome, event time, final plant state, peak angle."""
        cols: dict[str, Any] = {f"{k}0": self.x0[:, i] for i, k in enumerate(self.state_names)}
        cols.update(outcome=self.outcome, t_event=self.t_event)
        for i, k in enumerate(self.state_names):
            cols[f"{k}_final"] = self.z_final[:, i]
        cols["peak_abs_angle_deg"] = np.degrees(self.peak_abs_angle)
        frame = pd.DataFrame(cols)
        frame.attrs["unfinished"] = int(self.unfinished)
        return frame


def breakpoints_on_grid(loop: ClosedLoop, dt: float) -> None:
    """Raise unless every signal breakpoint is a multiple of ``dt`` (so no step straddles a jump)."""
    pts = loop.breakpoints()
    k = pts / dt
    bad = pts[np.abs(k - np.round(k)) > 1e-6]
    if bad.size:
        raise ValueError(f"batch dt = {dt:g} s does not divide the signal breakpoint(s) "
                         f"{', '.join(f'{b:g}' for b in bad[:3])} s; choose a dt that does")


EVENTS = ("ok", "fallen", "singular", "solver_failed", "track_limit")
