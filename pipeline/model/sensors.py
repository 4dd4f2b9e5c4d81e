"""Encoders (config group ``sensors``, docs/hardware.md): the measured plant state quantized.

What the controller sees of a state with a resolution ``delta`` is ``q(v) = delta * round(v / delta)``
of its value ``v`` plus any ``signals.noise`` (``y = q(x + noise)``), the reading of an incremental
encoder of ``delta`` per count. Off (``sensors=none``): the measurement is exact, the thesis's runs
unchanged. :func:`quantize` is the one quantizer: the scipy path and the numpy batch call it through
:class:`pipeline.sim.loop.ClosedLoop`, the compiled engine compiles it (pipeline.sim.compiled).

Velocities (``sensors.velocity``): ``true``, the controller is handed the true velocities (the textbook's
full state); ``difference``, as a rig obtains them: at each instant ``t_k`` of the controller's grid the
velocity of each measured position ``p`` (a state ``s`` with a state ``s_dot``) is the backward difference
of the readings through a first-order low-pass of time constant ``tau_f`` (``sensors.velocity_filter``),
:func:`filtered_difference`; the estimate starts at 0 (the first difference is taken against the first
reading itself).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, mapping, setting

KEYS = ("resolution", "velocity", "velocity_filter")


def quantize(v, delta):
    """``delta * round(v / delta)``, a half count rounded up (``floor(v / delta + 1/2)``, the same on
    every engine: numpy's and Python's ``round`` round halves to even); ``delta > 0``; ``v`` a float
    or an array."""
    return delta * np.floor(v / delta + 0.5)


def resolutions(cfg: Mapping[str, Any] | None, plant) -> tuple[float, ...]:
    """``sensors.resolution`` checked: one step per plant state (0.0: measured exactly); ``()`` when
    no state is quantized."""
    cfg = mapping("sensors", cfg, KEYS)
    res = mapping("sensors.resolution", setting(cfg, "resolution", "sensors"))  # conf/sensors/none.yaml
    out = [0.0] * plant.n_states
    for state, value in res.items():
        key = f"sensors.resolution.{state}"
        if state not in plant.state_names:
            raise ConfigError(f"{key}: not a state of {plant.name} ({', '.join(plant.state_names)})")
        if value is None:  # null: this state measured exactly (as absent)
            continue
        out[plant.index(state)] = checked(key, value, "positive")  # a finite number > 0
    return tuple(out) if any(out) else ()


def filtered_difference(p, p_prev, v_prev, period, alpha):
    """The velocity estimate at a reading ``p``: ``v_k = v_{k-1} + alpha ((p_k - p_{k-1}) / T - v_{k-1})``,
    the backward difference through ``tau_f v' + v = p'`` discretized by backward Euler,
    ``alpha = T / (tau_f + T)`` (``alpha = 1``: the plain difference). Floats or arrays."""
    return v_prev + alpha * ((p - p_prev) / period - v_prev)


@dataclass(frozen=True)
class VelocityDifference:
    """``sensors.velocity=difference`` on a grid of ``period`` s: ``pairs`` of (position, velocity) state
    indices, ``alpha`` of :func:`filtered_difference`."""

    pairs: tuple[tuple[int, int], ...]
    period: float
    alpha: float


def differenced(cfg: Mapping[str, Any] | None, plant) -> bool:
    """``sensors.velocity`` checked: True for ``difference``, False for ``true`` (the true velocities)."""
    value = setting(mapping("sensors", cfg, KEYS), "velocity", "sensors")  # conf/sensors/none.yaml
    if value is True or value == "difference":
        return value == "difference"
    raise ConfigError(f"sensors.velocity must be true (the true velocities) or difference, got {value!r}")


def velocity_difference(cfg: Mapping[str, Any], plant, period: float) -> VelocityDifference:
    """The filtered difference of ``sensors.velocity=difference`` on the controller's grid ``period``."""
    tau = checked("sensors.velocity_filter", setting(mapping("sensors", cfg, KEYS), "velocity_filter", "sensors"),
                  "nonnegative")
    names = plant.state_names
    pairs = tuple((i, names.index(f"{n}_dot")) for i, n in enumerate(names) if f"{n}_dot" in names)
    if not pairs:
        raise ConfigError(f"sensors.velocity=difference: plant {plant.name} has no position with a velocity "
                          f"state (<state>_dot) among {', '.join(names)}")
    return VelocityDifference(pairs, float(period), float(period) / (tau + float(period)))
