"""Encoders (config group ``sensors``, docs/hardware.md): the measured plant state quantized.

What the controller sees of a state with a resolution ``delta`` is ``q(v) = delta * round(v / delta)``
of its value ``v`` plus any ``signals.noise`` (``y = q(x + noise)``), the reading of an incremental
encoder of ``delta`` per count. Off (``sensors=none``): the measurement is exact, the thesis's runs
unchanged. :func:`quantize` is the one quantizer: the scipy path and the numpy batch call it through
:class:`pipeline.sim.loop.ClosedLoop`, the compiled engine compiles it (pipeline.sim.compiled).
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, mapping, setting


def quantize(v, delta):
    """``delta * round(v / delta)``, a half count rounded up (``floor(v / delta + 1/2)``, the same on
    every engine: numpy's and Python's ``round`` round halves to even); ``delta > 0``; ``v`` a float
    or an array."""
    return delta * np.floor(v / delta + 0.5)


def resolutions(cfg: Mapping[str, Any] | None, plant) -> tuple[float, ...]:
    """``sensors.resolution`` checked: one step per plant state (0.0: measured exactly); ``()`` when
    no state is quantized."""
    cfg = mapping("sensors", cfg, ("resolution",))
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
