"""Computational delay (config group ``delay``, docs/hardware.md): the controller's output acts late.

The controller reads the measurement at the instants ``t_k = k T`` of its grid, computes ``u_k`` and the
actuator receives it ``tau`` seconds later: ``u(t) = u_k`` on ``[t_k + tau, t_{k+1} + tau)``, and 0
before the first output arrives (``t < tau``). ``T`` is ``controller.sample_time`` for a sampled
controller; a continuous law with a delay is read on the grid ``delay.hold`` and held there (a
zero-order hold, which lags a continuous signal by ``T / 2`` on average). ``tau`` is
``delay.samples * T`` or ``delay.seconds``, one of them. The controller's internal states (an
estimator, an integral) are integrated undelayed; only its output waits.

Off (``delay=none``): no key set, the run is exactly the one before the switch existed. Every engine
reads the same :class:`Delay` (its breakpoints and, per held piece, :func:`schedule`); the batches
step on a grid that must hold ``T`` and ``tau`` (:func:`on_grid`).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, integer, mapping, setting

KEYS = ("samples", "seconds", "hold")


@dataclass(frozen=True)
class Delay:
    """A delay of ``shift`` seconds on an output sampled every ``period`` seconds (module docstring)."""

    period: float
    shift: float
    #: how it was given, for messages and metrics: ``delay.samples=2`` or ``delay.seconds=0.05``
    given: str

    def count(self, t_end: float) -> int:
        """How many grid instants ``k T`` lie in ``[0, t_end]``."""
        return int(math.floor(t_end / self.period + 1e-9)) + 1

    def breakpoints(self, t_end: float) -> np.ndarray:
        """The grid instants and the instants their outputs arrive, within ``[0, t_end]``."""
        pts = np.arange(self.count(t_end)) * self.period
        arrive = pts + self.shift
        return np.concatenate((pts, arrive[arrive <= t_end]))

    def schedule(self, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per held piece ``[edges[k], edges[k+1])``: ``latest[k]``, the last grid instant at or before
        its start (the engine reads the measurement there, once per instant), and ``acting[k]``, the
        instant whose output acts on the piece (-1: none yet, the input is 0)."""
        a = np.asarray(edges[:-1], dtype=float)
        mid = 0.5 * (a + np.asarray(edges[1:], dtype=float))
        latest = np.floor(a / self.period + 1e-9).astype(np.int64)
        acting = np.floor((mid - self.shift) / self.period).astype(np.int64)
        return latest, np.where(mid >= self.shift, np.minimum(acting, latest), -1)

    def steps(self, dt: float) -> tuple[int, int]:
        """``(period, shift)`` in batch steps of ``dt``; :class:`ValueError` unless both are whole."""
        q, p = self.period / dt, self.shift / dt
        if abs(q - round(q)) > 1e-6 or abs(p - round(p)) > 1e-6:
            raise ValueError(f"batch dt = {dt:g} s does not divide the delay's grid {self.period:g} s and "
                             f"delay {self.shift:g} s ({self.given})")
        return int(round(q)), int(round(p))


def from_config(cfg: Mapping[str, Any] | None, sample_time: float | None) -> Delay | None:
    """``delay.*`` checked against the controller's ``sample_time`` (None: a continuous law);
    None when no delay is set."""
    cfg = mapping("delay", cfg, KEYS)
    samples, seconds = cfg.get("samples"), cfg.get("seconds")
    if samples is not None and seconds is not None:
        raise ConfigError(f"delay.samples={samples!r} and delay.seconds={seconds!r}: give one of them")
    if samples is None and seconds is None:
        return None
    if samples is not None:
        samples = integer("delay.samples", samples, 0)
        if not sample_time:
            raise ConfigError(f"delay.samples={samples!r} needs a sampled controller (controller.sample_time); "
                              f"for a continuous law give delay.seconds")
        return Delay(float(sample_time), samples * float(sample_time), f"delay.samples={samples}")
    tau = checked("delay.seconds", seconds, "nonnegative")
    period = float(sample_time) if sample_time else checked("delay.hold", setting(cfg, "hold", "delay"), "positive")
    return Delay(period, tau, f"delay.seconds={tau:g}")
