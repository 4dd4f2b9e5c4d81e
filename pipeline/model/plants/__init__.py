"""Plant registry: config ``plant.name`` -> parameter dataclass and model class.

``build_model`` gives the nonlinear physics model from ``plant.params``;
``build_sim_plant`` gives what is actually integrated -- that model, or, with
``plant.model=linear``, its linearization named by ``plant.linear_model``
(``printed``: the matrices as the source prints them; ``recomputed``: the
analytic Jacobian at the upright equilibrium from the current parameters).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import fields, replace
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, choice, integer, mapping, params_from_config, setting
from pipeline.model.plants.base import LinearPlant, Plant
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B, CartPendulum, CartPendulumParams
from pipeline.model.plants.dc_motor import DCMotor, DCMotorParams
from pipeline.model.plants.two_wheel import TwoWheel, TwoWheelParams

#: name -> (parameter dataclass, model class, printed linearization or None)
PLANTS: dict[str, tuple[type, type, tuple[np.ndarray, np.ndarray] | None]] = {
    "cart_pendulum": (CartPendulumParams, CartPendulum, (PRINTED_A, PRINTED_B)),
    "dc_motor": (DCMotorParams, DCMotor, None),
    # Rocha (2019) prints no numeric linear model; both parameter sets share the name.
    "two_wheel": (TwoWheelParams, TwoWheel, None),
}

LINEAR_MODELS = ("printed", "recomputed")


def _entry(plant_cfg: Mapping[str, Any]):
    name = plant_cfg.get("name")
    if name not in PLANTS:
        raise ConfigError(f"plant.name is the model (its equations), one of {', '.join(PLANTS)}; got {name!r}"
                          f" (a parameter set's own name goes in plant.param_set)")
    return PLANTS[name]


def build_model(plant_cfg: Mapping[str, Any]) -> Plant:
    """The nonlinear model with validated ``plant.params`` (see :func:`checked_model`)."""
    params_cls, model_cls, _ = _entry(plant_cfg)
    params = params_from_config(params_cls, mapping("plant.params", plant_cfg.get("params")), "plant.params")
    return checked_model(model_cls, params, "plant.params")


def _param_list(params, keys, prefix: str) -> str:
    """``prefix.k=v`` for the keys with an extreme magnitude (outside 1e-30..1e30), the likely
    culprits; if none is extreme, every key in ``keys`` with its value."""
    values = {k: getattr(params, k) for k in keys}
    extreme = [k for k, v in values.items() if v != 0 and not 1e-30 <= abs(v) <= 1e30]
    return ", ".join(f"{prefix}.{k}={values[k]:g}" for k in (extreme or keys))


def checked_model(model_cls: type, params, prefix: str) -> Plant:
    """``model_cls(params)``, refused -- naming the parameters -- when each value is fine on its
    own but together they overflow or make the model degenerate: a derived quantity (``l^2``,
    ``c1..c5``) not finite, a mass matrix singular to working precision
    (:meth:`~pipeline.model.plants.base.Plant.degeneracy`), or a Jacobian at the upright that is not finite."""
    try:
        with np.errstate(all="ignore"):
            model = model_cls(params)
    except (OverflowError, ZeroDivisionError, FloatingPointError) as exc:
        keys = [f.name for f in fields(params)]
        raise ConfigError(f"{_param_list(params, keys, prefix)}: the parameters overflow the model's derived "
                          f"quantities ({type(exc).__name__}: {exc})") from None
    bad = model.degeneracy()
    if bad is not None:
        raise ConfigError(f"{_param_list(params, bad[0], prefix)}: {bad[1]}")
    try:
        with np.errstate(all="ignore"):
            A, B = model.jacobian()
        ok = bool(np.all(np.isfinite(A)) and np.all(np.isfinite(B)))
    except (OverflowError, ZeroDivisionError, FloatingPointError):
        ok = False
    if not ok:
        keys = [f.name for f in fields(params)]
        raise ConfigError(f"{_param_list(params, keys, prefix)}: the linearization at the upright (A, B) "
                          f"is not finite (overflow)")
    return model


def linear_matrices(plant_cfg: Mapping[str, Any], model: Plant, which: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` at the upright equilibrium: as printed by the source, or recomputed."""
    choice(key, which, LINEAR_MODELS)
    if which == "recomputed":
        return model.jacobian()
    printed = _entry(plant_cfg)[2]
    if printed is None:
        raise ConfigError(f"{key}=printed: the source prints no linear model for plant {model.name}")
    return printed[0].copy(), printed[1].copy()


def perturbed_params(params, fraction: float, seed: int, keys: Sequence[str]):
    """``params`` with each of ``keys`` scaled by its own factor, uniform in ``[1 - f, 1 + f]``.

    The factors come from ``numpy.random.default_rng(seed)``, drawn in the order of
    ``keys``: one seed is one perturbed plant, reproducible on any machine.
    """
    factors = perturbation_factors(fraction, seed, len(keys))
    return replace(params, **{k: float(getattr(params, k) * f) for k, f in zip(keys, factors)})


def perturbation_factors(fraction: float, seed: int, n: int) -> np.ndarray:
    """The ``n`` factors :func:`perturbed_params` scales by (its keys in order), as drawn: a
    parameter whose nominal value is 0 (the two-wheel ``Jw``, ``fw``) stays 0 whatever its factor."""
    return np.random.default_rng(seed).uniform(1.0 - fraction, 1.0 + fraction, n)


def perturbation(plant_cfg: Mapping[str, Any]) -> tuple[float, int, tuple[str, ...]] | None:
    """``plant.perturbation`` as ``(fraction, seed, keys)``, or None when absent or zero.

    ``{fraction, seed, params}``: the *true* (simulated) plant's ``params`` are each
    scaled by a factor uniform in ``[1 - fraction, 1 + fraction]``; the controller
    is still built on the nominal model (see :func:`build_sim_plant`).
    """
    spec = mapping("plant.perturbation", plant_cfg.get("perturbation"), ("fraction", "seed", "params"))
    if not spec:
        return None
    fraction = checked("plant.perturbation.fraction", setting(spec, "fraction", "plant.perturbation"), "nonnegative")
    if fraction >= 1:
        raise ConfigError(f"plant.perturbation.fraction must be < 1, got {fraction:g}")
    seed = integer("plant.perturbation.seed", setting(spec, "seed", "plant.perturbation"))
    return (fraction, seed, perturbation_keys(plant_cfg)) if fraction > 0 else None


def perturbation_keys(plant_cfg: Mapping[str, Any]) -> tuple[str, ...]:
    """``plant.perturbation.params``: the parameters a perturbation scales (default: all but g)."""
    names = [f.name for f in fields(_entry(plant_cfg)[0])]
    given = (plant_cfg.get("perturbation") or {}).get("params")
    if given is not None and (isinstance(given, (str, bytes)) or not isinstance(given, (list, tuple))):
        raise ConfigError(f"plant.perturbation.params must be a list of parameter names, got {given!r}")
    if given is not None and len(given) == 0:  # `given or default` made [] mean every parameter
        raise ConfigError("plant.perturbation.params=[] perturbs nothing: name the parameters to perturb, or set "
                          "plant.perturbation.fraction=0")
    keys = tuple([n for n in names if n != "g"] if given is None else given)
    repeated = sorted({str(k) for k in keys if keys.count(k) > 1})
    if repeated:  # [M, M] kept one factor and drew two
        raise ConfigError(f"plant.perturbation.params names {', '.join(repeated)} more than once")
    unknown = [str(k) for k in keys if k not in names]
    if unknown:
        raise ConfigError(f"plant.perturbation.params: unknown parameter(s) {', '.join(unknown)}; "
                          f"parameters are {', '.join(names)}")
    return keys


def build_sim_plant(plant_cfg: Mapping[str, Any], model: Plant) -> Plant:
    """The plant the simulator integrates (``plant.model``: nonlinear or linear).

    With ``plant.perturbation`` it is built from the perturbed parameters, while
    ``model`` -- what the controller is designed on -- stays nominal.
    """
    kind = choice("plant.model", setting(plant_cfg, "model", "plant"), ("nonlinear", "linear"))
    pert = perturbation(plant_cfg)
    true = model if pert is None else checked_model(type(model), perturbed_params(model.params, *pert),
                                                    "plant.params (perturbed by plant.perturbation)")
    if kind == "nonlinear":
        return true
    which = setting(plant_cfg, "linear_model", "plant")
    if pert is not None and which == "printed":
        raise ConfigError("plant.perturbation needs plant.linear_model=recomputed: "
                          "the printed matrices have no parameters to perturb")
    A, B = linear_matrices(plant_cfg, true, which, "plant.linear_model")
    return LinearPlant(true, A, B, which)
