"""How the controller's command reaches the plant (config group ``actuator``).

``ideal``: the commanded input is applied unchanged -- what the thesis's
cart-pendulum simulations assume.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from pipeline.plants.base import Plant
from pipeline.validation import ConfigError


class Actuator:
    name = "actuator"
    #: internal states integrated with the plant (e.g. motor current, integrator)
    n_states = 0
    #: extra trajectory columns this actuator reports at each sample
    output_names: tuple[str, ...] = ()

    def plant_for(self, plant: Plant) -> Plant:
        """The plant as the actuator loads it (e.g. with reflected motor inertia)."""
        return plant

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(self.n_states)

    def apply(self, t: float, xa: np.ndarray, u_cmd: np.ndarray, x: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, tuple[float, ...]]:
        """``(u applied to the plant, d xa/dt, values of output_names)``."""
        raise NotImplementedError  # pragma: no cover

    def describe(self) -> dict:
        return {"name": self.name}


class Ideal(Actuator):
    name = "ideal"
    _none = np.zeros(0)

    def apply(self, t, xa, u_cmd, x):
        return u_cmd, self._none, ()


Builder = Callable[[Mapping[str, Any], Plant], Actuator]
ACTUATORS: dict[str, Builder] = {"ideal": lambda cfg, model: Ideal()}


def register(name: str):
    def deco(fn: Builder) -> Builder:
        ACTUATORS[name] = fn
        return fn
    return deco


def build_actuator(cfg: Mapping[str, Any] | None, model: Plant) -> Actuator:
    name = (cfg or {}).get("name", "ideal")
    if name not in ACTUATORS:
        raise ConfigError(f"actuator.name must be one of {', '.join(ACTUATORS)}; got {name!r}")
    return ACTUATORS[name](cfg or {}, model)
