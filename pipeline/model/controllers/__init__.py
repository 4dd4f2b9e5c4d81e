"""Controller registry: ``controller.name`` -> a built, validated controller."""
from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, choice, integer, number, params_from_config, setting, weight_matrix
from pipeline.model.controllers import lqg, sliding_mode, swing_up_catch
from pipeline.model.controllers.base import Controller, OpenLoop
from pipeline.model.controllers.feedback_linearization import IOLinearization, IOLyapunov
from pipeline.model.controllers.lqr import LQR, design_lqr
from pipeline.model.controllers.servo_lqr import DISCRETIZATIONS, ServoLQR, design_servo_lqr
from pipeline.model.plants import linear_matrices
from pipeline.model.plants.base import Plant

Builder = Callable[[Mapping[str, Any], Mapping[str, Any], Plant], Controller]
CONTROLLERS: dict[str, Builder] = {}
#: the keys each controller reads besides ``name`` (its conf/controller/*.yaml sets them)
KEYS: dict[str, frozenset[str]] = {}


def register(name: str, keys: tuple[str, ...] = ()):
    def deco(fn: Builder) -> Builder:
        CONTROLLERS[name], KEYS[name] = fn, frozenset(keys)
        return fn
    return deco


def build_controller(ctrl_cfg: Mapping[str, Any], plant_cfg: Mapping[str, Any], model: Plant) -> Controller:
    """Build ``controller.*`` against ``model`` (the nominal plant model): the registered builder
    ``controller.name`` names, or the one ``controller._target_`` names (``module.function``, a
    controller outside the package, docs/extending.md), called with the other keys."""
    if ctrl_cfg.get("_target_") is not None:
        return _external(ctrl_cfg, plant_cfg, model)
    name = choice("controller.name", ctrl_cfg.get("name"), list(CONTROLLERS))  # a list: unhashable in a dict
    # a key the law does not read (a typo, a gain of another controller) would be ignored in silence
    unknown = set(map(str, ctrl_cfg)) - KEYS[name] - {"name"}
    if unknown:
        raise ConfigError(f"controller has unknown key(s) for controller.name={name}: {', '.join(sorted(unknown))}"
                          f" (it reads {', '.join(sorted(KEYS[name])) or 'none'})")
    return CONTROLLERS[name](ctrl_cfg, plant_cfg, model)


def _external(ctrl_cfg, plant_cfg, model) -> Controller:
    target = str(ctrl_cfg.get("_target_"))
    module, _, attr = target.rpartition(".")
    try:
        builder = getattr(importlib.import_module(module), attr) if module else None
    except ImportError as exc:
        raise ConfigError(f"controller._target_={target}: cannot import {module} ({exc}); is its folder on "
                          f"PYTHONPATH?") from None
    except AttributeError:
        builder = None
    if not callable(builder):
        raise ConfigError(f"controller._target_={target}: {module or target} has no function {attr or target}")
    controller = builder({k: v for k, v in ctrl_cfg.items() if k != "_target_"}, plant_cfg, model)
    if not isinstance(controller, Controller):
        raise ConfigError(f"controller._target_={target} returned {type(controller).__name__}, not a "
                          f"pipeline.model.controllers.base.Controller")
    return controller


def input_hint(model: Plant) -> str:
    """The parameters that make the plant's input ineffective (for a 'not stabilisable' error):
    those of its ``input_gain_params`` that are 0 -- only those; a mode the input cannot move for
    another reason (a wheel radius of 1e30, g = 0) gets no hint that would point at the wrong key."""
    keys = [k for k in getattr(model, "input_gain_params", ()) if getattr(model.params, k) == 0]
    if not keys:
        return ""
    return "check " + ", ".join(f"plant.params.{k}={getattr(model.params, k):g}" for k in keys)


def _cart_only(model: Plant, name: str) -> None:
    if not hasattr(model, "affine_terms"):
        raise ConfigError(f"controller={name} needs the cart-pendulum's control-affine model; "
                          f"plant {model.name} does not provide it")


@register("none")
def _none(cfg, plant_cfg, model):
    return OpenLoop(model.n_inputs)


def lqr_design(cfg, plant_cfg, model) -> dict:
    """K, P and poles for ``controller=lqr`` on the model ``controller.linear_model`` names."""
    which = setting(cfg, "linear_model", "controller")
    A, B = linear_matrices(plant_cfg, model, which, "controller.linear_model")
    Q = weight_matrix("controller.Q", cfg.get("Q"), A.shape[0])
    R = weight_matrix("controller.R", cfg.get("R"), B.shape[1], positive_definite=True)
    K, P, poles = design_lqr(A, B, Q, R, "controller.Q, controller.R", hint=input_hint(model))
    return {"A": A, "B": B, "Q": Q, "R": R, "K": K, "P": P, "poles": poles, "linear_model": which}


@register("lqr", keys=("linear_model", "Q", "R"))
def _lqr(cfg, plant_cfg, model):
    d = lqr_design(cfg, plant_cfg, model)
    ref = model.index(model.reference_state) if model.reference_state else None
    A, B = model.jacobian()
    linear = {"design_model": d["linear_model"], "K": d["K"],
              "poles_closed": np.linalg.eigvals(A - B @ d["K"]),   # that K on the recomputed model
              "poles_closed_design": d["poles"], "riccati_P": d["P"]}
    return LQR(d["K"], ref, {"linear_model": d["linear_model"], "Q": d["Q"].diagonal().tolist(),
                             "R": d["R"].tolist()}, linear)


@register("servo_lqr", keys=("linear_model", "Q", "R", "sample_time", "discretization"))
def _servo_lqr(cfg, plant_cfg, model):
    """Servo LQR (NXTway-GS): K on the plant's linear model augmented with int(x_ref - r)."""
    if not model.reference_state:
        raise ConfigError(f"controller=servo_lqr needs a reference state; plant {model.name} has none")
    which = setting(cfg, "linear_model", "controller")
    A, B = linear_matrices(plant_cfg, model, which, "controller.linear_model")
    n = A.shape[0] + 1
    Q = weight_matrix("controller.Q", cfg.get("Q"), n)
    R = weight_matrix("controller.R", cfg.get("R"), B.shape[1], positive_definite=True)
    ts = cfg.get("sample_time")
    ts = None if ts is None else checked("controller.sample_time", ts, "positive")
    disc = choice("controller.discretization", setting(cfg, "discretization", "controller"), DISCRETIZATIONS)
    ref = model.index(model.reference_state)
    d = design_servo_lqr(A, B, ref, Q, R, ts, disc, hint=input_hint(model))
    states = [*model.state_names, f"int_{model.reference_state}_err"]
    linear = {"design_model": which, "K": d["K"], "K_states": states,
              "poles_closed": d["poles_closed_design"], "poles_closed_design": d["poles_closed_design"],
              "riccati_P": d["riccati_P"], "A_aug": d["A_aug"], "B_aug": d["B_aug"]}
    if ts:
        linear.update({k: d[k] for k in ("poles_closed_discrete", "poles_closed_discrete_s",
                                         "max_abs_pole_discrete")},
                      sample_time=ts, discretization=disc)
    design = {"linear_model": which, "K_states": states, "Q": Q.diagonal().tolist(), "R": R.diagonal().tolist(),
              "discretization": disc if ts else None}
    return ServoLQR(d["K"], ref, model.reference_state, ts, design, linear)


def _cos_guard(cfg) -> float:
    guard = checked("controller.cos_guard", setting(cfg, "cos_guard", "controller"), "positive")
    if guard >= 1:
        raise ConfigError(f"controller.cos_guard must be < 1, got {guard:g}")
    return guard


@register("io_linearization", keys=("k3", "k4", "cos_guard"))
def _io(cfg, plant_cfg, model):
    _cart_only(model, "io_linearization")
    return IOLinearization(model, number("controller.k3", cfg.get("k3")), number("controller.k4", cfg.get("k4")),
                           _cos_guard(cfg))


@register("io_lyapunov", keys=("variant", "k3", "k4", "c1", "c2", "c3", "cos_guard"))
def _io_lyapunov(cfg, plant_cfg, model):
    _cart_only(model, "io_lyapunov")
    gains = {k: number(f"controller.{k}", cfg.get(k)) for k in ("k3", "k4")}
    gains.update({k: checked(f"controller.{k}", cfg.get(k), "positive") for k in ("c1", "c2", "c3")})
    variant = choice("controller.variant", str(setting(cfg, "variant", "controller")), IOLyapunov.VARIANTS)
    return IOLyapunov(model, variant=variant, cos_guard=_cos_guard(cfg), **gains)


@register("sliding_mode", keys=("sliding_poles", "eta", "boundary_layer", "b_guard"))
def _sliding_mode(cfg, plant_cfg, model):
    """Sliding mode on an Ackermann-Utkin surface (:mod:`~pipeline.model.controllers.sliding_mode`)."""
    _cart_only(model, "sliding_mode")
    raw = setting(cfg, "sliding_poles", "controller")
    if isinstance(raw, (str, bytes)) or not hasattr(raw, "__len__"):
        raise ConfigError(f"controller.sliding_poles must be a list of numbers, got {raw!r}")
    poles = [number(f"controller.sliding_poles[{i}]", v) for i, v in enumerate(raw)]
    guard = checked("controller.b_guard", setting(cfg, "b_guard", "controller"), "positive")
    if guard >= 1:
        raise ConfigError(f"controller.b_guard must be < 1, got {guard:g}")
    return sliding_mode.build(cfg, model, poles,
                              checked("controller.eta", setting(cfg, "eta", "controller"), "positive"),
                              checked("controller.boundary_layer", setting(cfg, "boundary_layer", "controller"),
                                      "positive"), guard)


@register("lqg", keys=("linear_model", "Q", "R", "process_noise", "measurement_noise"))
def _lqg(cfg, plant_cfg, model):
    """The LQR of ``lqr_design`` on a Kalman-Bucy estimate from ``y = [x, theta]`` (:mod:`.lqg`)."""
    _cart_only(model, "lqg")
    d = lqr_design(cfg, plant_cfg, model)
    A, B, C = d["A"], d["B"], model.C
    qn = checked("controller.process_noise", setting(cfg, "process_noise", "controller"), "positive")
    raw = setting(cfg, "measurement_noise", "controller")
    if isinstance(raw, (str, bytes)) or not hasattr(raw, "__len__") or len(raw) != C.shape[0]:
        raise ConfigError(f"controller.measurement_noise: {C.shape[0]} intensities (one per measured output "
                          f"{', '.join(model.output_names)}), got {raw!r}")
    rn = [checked(f"controller.measurement_noise[{i}]", v, "positive") for i, v in enumerate(raw)]
    L, est_poles = lqg.design_estimator(A, B, C, qn, rn)
    measured = tuple(model.index(n) for n in model.output_names)
    ref = model.index(model.reference_state)
    design = {"linear_model": d["linear_model"], "Q": d["Q"].diagonal().tolist(), "R": d["R"].tolist(),
              "process_noise": qn, "measurement_noise": rn}
    linear = {"design_model": d["linear_model"], "K": d["K"], "L": L, "poles_controller": d["poles"],
              "poles_estimator": est_poles, "poles_closed_design": lqg.separation_poles(A, B, C, d["K"], L)}
    return lqg.LQG(A, B, C, d["K"], L, ref, measured, design, linear)


@register("mpc", keys=("linear_model", "Q", "R", "sample_time", "horizon", "u_max", "x_max", "tol", "va_max",
                        "motor"))
def _mpc(cfg, plant_cfg, model):
    """Linear MPC with force, track and armature-voltage limits, OSQP (:mod:`.mpc`)."""
    from pipeline.model.controllers import mpc  # osqp: imported by a run that uses it only

    _cart_only(model, "mpc")
    which = setting(cfg, "linear_model", "controller")
    A, B = linear_matrices(plant_cfg, model, which, "controller.linear_model")
    Q = weight_matrix("controller.Q", cfg.get("Q"), A.shape[0])
    R = weight_matrix("controller.R", cfg.get("R"), B.shape[1], positive_definite=True)
    ts = checked("controller.sample_time", setting(cfg, "sample_time", "controller"), "positive")
    N = integer("controller.horizon", setting(cfg, "horizon", "controller"), 1)
    if N > 1000:
        raise ConfigError(f"controller.horizon must be <= 1000 samples (a dense QP of N^2 entries), got {N}")
    u_max, x_max, tol = (checked(f"controller.{k}", setting(cfg, k, "controller"), "positive")
                         for k in ("u_max", "x_max", "tol"))
    voltage = None
    if cfg.get("va_max") is not None:
        from pipeline.model.plants.dc_motor import DCMotorParams

        va_max = checked("controller.va_max", cfg.get("va_max"), "positive")
        if not cfg.get("motor"):
            raise ConfigError("controller.va_max: an armature-voltage bound needs the motor's constants "
                              "(controller.motor; by default actuator.motor, an actuator with a motor: "
                              "actuator=dc_motor_lqr)")
        p = params_from_config(DCMotorParams, cfg.get("motor"), "controller.motor")
        voltage = (*mpc.armature_voltage(p.Ra, p.Kt, p.Kg, p.drive_ratio), model.index("x_dot"), va_max)
    design = {"linear_model": which, "Q": Q.diagonal().tolist(), "R": R.tolist(), "sample_time": ts,
              "horizon": N, "u_max": u_max, "x_max": x_max, "tol": tol,
              "va_max": None if voltage is None else voltage[3]}
    return mpc.build(A, B, Q, R, ts, N, u_max, x_max, model.index(model.reference_state), tol, design,
                     hint=input_hint(model), voltage=voltage)


SWING_KEYS = ("force_max", "n", "k", "k_x", "k_v", "catch_angle", "catch_rate", "release_angle", "release_rate",
              "gamma")


@register("swing_up_catch", keys=("Q", "R", *SWING_KEYS))
def _swing_up_catch(cfg, plant_cfg, model):
    """Energy swing-up through collocated PFL, caught by the LQR with hysteresis (:mod:`.swing_up_catch`)."""
    _cart_only(model, "swing_up_catch")
    d = lqr_design({**cfg, "linear_model": "recomputed"}, plant_cfg, model)
    s = {k: checked(f"controller.{k}", setting(cfg, k, "controller"), "positive") for k in SWING_KEYS}
    if not (s["catch_angle"] < s["release_angle"] and s["catch_rate"] < s["release_rate"]):
        raise ConfigError("controller.catch_angle, controller.catch_rate must be below controller.release_angle, "
                          "controller.release_rate (the hysteresis)")
    return swing_up_catch.SwingUpCatch(model, d["K"], s)
