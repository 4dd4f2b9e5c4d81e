"""Time signals: references, open-loop inputs and measurement noise.

Every signal is piecewise smooth; ``breakpoints`` lists where it jumps so the
simulator can integrate each smooth piece on its own (no step-size collapse at
a discontinuity, and the jump lands exactly on the instant).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, choice, integer, setting

KINDS = ("none", "constant", "step", "square", "impulse")


@dataclass(frozen=True)
class Signal:
    """A deterministic signal ``s(t)``.

    kinds: ``none`` (0), ``constant`` (``offset``), ``step`` (``offset`` then
    ``offset + amplitude`` from ``t0``), ``square`` (``offset +/- amplitude``, high
    first, switching every ``period/2`` from ``t0``; before ``t0`` it is ``offset``),
    ``impulse`` (a pulse of height ``area/width`` on ``[t0, t0 + width)``).
    """

    kind: str = "none"
    amplitude: float = 0.0
    offset: float = 0.0
    t0: float = 0.0
    period: float = 1.0
    area: float = 0.0
    width: float = 1.0

    def __call__(self, t: float) -> float:
        if self.kind in ("none",):
            return 0.0
        if self.kind == "constant":
            return self.offset
        if t < self.t0:
            return self.offset if self.kind != "impulse" else 0.0
        if self.kind == "step":
            return self.offset + self.amplitude
        if self.kind == "square":
            half = math.floor((t - self.t0) / (0.5 * self.period))
            return self.offset + (self.amplitude if half % 2 == 0 else -self.amplitude)
        # impulse: a short rectangular pulse with the given area (N s for a force)
        return self.area / self.width if t < self.t0 + self.width else 0.0

    def at(self, ts) -> np.ndarray:
        """``s(t)`` at each instant of ``ts``: the values of calling it at each one (filled, for the
        kinds whose value takes no arithmetic on ``t``; called one by one for the others, whose
        arithmetic on ``t`` is then exactly :meth:`__call__`'s)."""
        ts = np.asarray(ts, dtype=float)
        if self.kind in ("none", "constant"):
            return np.full(ts.shape, self(0.0))
        if self.kind == "step":
            return np.where(ts < self.t0, self.offset, self.offset + self.amplitude)
        return np.array([self(t) for t in ts], dtype=float).reshape(ts.shape)

    def breakpoints(self, t_end: float) -> list[float]:
        if self.kind in ("step",):
            return [self.t0]
        if self.kind == "impulse":
            return [self.t0, self.t0 + self.width]
        if self.kind == "square":
            n = int(math.ceil((t_end - self.t0) / (0.5 * self.period)))
            return [self.t0 + 0.5 * self.period * k for k in range(max(n, 0) + 1)]
        return []

    def n_breakpoints(self, t_end: float) -> float:
        """How many :meth:`breakpoints` over ``[0, t_end]`` (a float: counted, never listed)."""
        if self.kind == "square":
            return max(ceil_count((t_end - self.t0) / (0.5 * self.period)), 0.0) + 1.0
        return float(len(self.breakpoints(t_end)))

    def integral(self, t_end: float) -> float:
        """Area under an impulse (the push's impulse in N s); used by physics checks."""
        if self.kind == "impulse" and t_end >= self.t0:
            return self.area * min(1.0, (t_end - self.t0) / self.width)
        raise NotImplementedError(self.kind)


def ceil_count(x: float) -> float:
    """``ceil`` of a count of pieces that may have overflowed to inf (``sim.t_end=1e308``): inf stays
    inf, to be refused by the ``sim.limits`` it exceeds (``math.ceil(inf)`` raises)."""
    return float(math.ceil(x)) if math.isfinite(x) else x


def signal_from_config(cfg: Mapping[str, Any] | None, key: str) -> Signal:
    if cfg is None:
        return Signal()
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{key} must be a mapping (kind, amplitude, offset, t0, period, area, width), got {cfg!r}")
    kind = choice(f"{key}.kind", setting(cfg, "kind", key), KINDS)
    values = {}
    for name, rule in (("amplitude", None), ("offset", None), ("t0", "nonnegative"),
                       ("period", "positive"), ("area", None), ("width", "positive")):
        if name in cfg:  # null is refused, not read as the default (amplitude=null dropped the step)
            values[name] = checked(f"{key}.{name}", cfg[name], rule)
    unknown = set(cfg) - set(values) - {"kind", "amplitude", "offset", "t0", "period", "area", "width", "reason"}
    if unknown:
        raise ConfigError(f"{key} has unknown key(s): {', '.join(sorted(unknown))}")
    return Signal(kind=kind, **values)


class BandLimitedWhiteNoise:
    """Simulink's *Band-Limited White Noise* block: ``N(0, power/Ts)`` held over each ``Ts``.

    The samples come from numpy's PCG64 seeded with ``seed``, so a seed gives the
    same realization on every machine -- not Simulink's realization for that seed.
    """

    def __init__(self, power: float, sample_time: float, seed: int, t_end: float):
        self.power, self.sample_time, self.seed = power, sample_time, seed
        n = int(math.ceil(t_end / sample_time)) + 2
        self.samples = np.random.default_rng(seed).standard_normal(n) * math.sqrt(power / sample_time)

    def __call__(self, t: float) -> float:
        k = min(int(t / self.sample_time), len(self.samples) - 1)
        return float(self.samples[max(k, 0)])

    def breakpoints(self, t_end: float) -> list[float]:
        n = int(math.ceil(t_end / self.sample_time))
        return [k * self.sample_time for k in range(n + 1)]


def noise_from_config(cfg: Mapping[str, Any], key: str, t_end: float) -> BandLimitedWhiteNoise:
    """The noise of ``signals.noise.<state>``; its ``ceil(t_end / sample_time) + 2`` samples are
    drawn here, so :func:`pipeline.setup.scenario.check_work` bounds that count first."""
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{key} must be a mapping {{power, sample_time, seed}}, got {cfg!r}")
    unknown = set(cfg) - {"power", "sample_time", "seed"}
    if unknown:
        raise ConfigError(f"{key} has unknown key(s): {', '.join(sorted(map(str, unknown)))}")
    power = checked(f"{key}.power", cfg.get("power"), "nonnegative")
    ts = checked(f"{key}.sample_time", cfg.get("sample_time"), "positive")
    seed = integer(f"{key}.seed", cfg.get("seed"))
    return BandLimitedWhiteNoise(power, ts, seed, t_end)
