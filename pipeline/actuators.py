"""How the controller's command reaches the plant (config group ``actuator``).

``ideal``: the commanded input is applied unchanged -- what the thesis's
cart-pendulum simulations assume. ``pwm_driver``: motor voltages through the
two-wheel robot's PWM driver (7), optionally limited to the battery's voltage.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from pipeline.plants.base import Plant
from pipeline.plants.two_wheel import pwm_voltage
from pipeline.validation import ConfigError, checked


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


class PWMDriver(Actuator):
    """``actuator=pwm_driver``: motor voltages through a PWM driver, Rocha (2019) eq. (7).

    The command (V) becomes a duty ``Gu = u / (mu Vb - Vo)``; with ``limit`` the duty is
    clipped to [-1, 1], so the applied voltage ``Gu (mu Vb - Vo)`` (7) never exceeds the
    battery's ``mu Vb - Vo`` -- the voltage limit. Reports ``<input>_applied`` (V).
    """

    name = "pwm_driver"
    _none = np.zeros(0)

    def __init__(self, mu: float, Vb: float, Vo: float, limit: bool, input_names: tuple[str, ...]):
        self.mu, self.Vb, self.Vo, self.limit = mu, Vb, Vo, limit
        self.v_max = pwm_voltage(1.0, mu, Vb, Vo)
        if not self.v_max > 0:
            raise ConfigError(f"actuator.mu * actuator.Vb - actuator.Vo (the largest motor voltage) must be > 0, "
                              f"got {self.v_max:g}")
        self.output_names = tuple(f"{n}_applied" for n in input_names)

    def apply(self, t, xa, u_cmd, x):
        duty = np.asarray(u_cmd, dtype=float) / self.v_max
        if self.limit:  # np.clip's dispatch costs more than the right-hand side itself
            duty = np.minimum(np.maximum(duty, -1.0), 1.0)
        u = pwm_voltage(duty, self.mu, self.Vb, self.Vo)
        return u, self._none, u  # the applied voltages are also the reported outputs

    def describe(self):
        return {"name": self.name, "mu": self.mu, "Vb": self.Vb, "Vo": self.Vo, "limit": self.limit,
                "v_max": self.v_max}


@register("pwm_driver")
def _pwm_driver(cfg, model):
    limit = cfg.get("limit", True)
    if not isinstance(limit, bool):
        raise ConfigError(f"actuator.limit must be true or false, got {limit!r}")
    return PWMDriver(checked("actuator.mu", cfg.get("mu"), "positive"),
                     checked("actuator.Vb", cfg.get("Vb"), "positive"),
                     checked("actuator.Vo", cfg.get("Vo"), "nonnegative"), limit, model.input_names)
