"""Plant registry: config ``plant.name`` -> parameter dataclass and model class.

``build_model`` gives the nonlinear physics model from ``plant.params``;
``build_sim_plant`` gives what is actually integrated -- that model, or, with
``plant.model=linear``, its linearization named by ``plant.linear_model``
(``printed``: the matrices as the source prints them; ``recomputed``: the
analytic Jacobian at the upright equilibrium from the current parameters).
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pipeline.plants.base import LinearPlant, Plant
from pipeline.plants.cart_pendulum import PRINTED_A, PRINTED_B, CartPendulum, CartPendulumParams
from pipeline.plants.dc_motor import DCMotor, DCMotorParams
from pipeline.plants.two_wheel import TwoWheel, TwoWheelParams
from pipeline.validation import ConfigError, choice, params_from_config

#: name -> (parameter dataclass, model class, printed linearization or None)
PLANTS: dict[str, tuple[type, type, tuple[np.ndarray, np.ndarray] | None]] = {
    "cart_pendulum": (CartPendulumParams, CartPendulum, (PRINTED_A, PRINTED_B)),
    "dc_motor": (DCMotorParams, DCMotor, None),
    # Rocha (2019) prints no numeric linear model; both parameter sets share the name.
    "two_wheel": (TwoWheelParams, TwoWheel, None),
}

LINEAR_MODELS = ("printed", "recomputed")


def register(name: str, params_cls: type, model_cls: type, printed=None) -> None:
    """Add a plant family (used by plant modules beyond the cart)."""
    PLANTS[name] = (params_cls, model_cls, printed)


def _entry(plant_cfg: Mapping[str, Any]):
    name = plant_cfg.get("name")
    if name not in PLANTS:
        raise ConfigError(f"plant.name must be one of {', '.join(PLANTS)}; got {name!r}")
    return PLANTS[name]


def build_model(plant_cfg: Mapping[str, Any]) -> Plant:
    """The nonlinear model with validated ``plant.params``."""
    params_cls, model_cls, _ = _entry(plant_cfg)
    params = params_from_config(params_cls, dict(plant_cfg.get("params") or {}), "plant.params")
    return model_cls(params)


def linear_matrices(plant_cfg: Mapping[str, Any], model: Plant, which: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` at the upright equilibrium: as printed by the source, or recomputed."""
    choice(key, which, LINEAR_MODELS)
    if which == "recomputed":
        return model.jacobian()
    printed = _entry(plant_cfg)[2]
    if printed is None:
        raise ConfigError(f"{key}=printed: the source prints no linear model for plant {model.name}")
    return printed[0].copy(), printed[1].copy()


def build_sim_plant(plant_cfg: Mapping[str, Any], model: Plant) -> Plant:
    """The plant the simulator integrates (``plant.model``: nonlinear or linear)."""
    kind = choice("plant.model", plant_cfg.get("model", "nonlinear"), ("nonlinear", "linear"))
    if kind == "nonlinear":
        return model
    which = plant_cfg.get("linear_model", "recomputed")
    A, B = linear_matrices(plant_cfg, model, which, "plant.linear_model")
    return LinearPlant(model, A, B, which)
