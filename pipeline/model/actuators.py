"""How the controller's command reaches the plant (config group ``actuator``).

``ideal``: the commanded input is applied unchanged -- what the thesis's
cart-pendulum simulations assume. ``pwm_driver``: motor voltages through the
two-wheel robot's PWM driver (7), optionally limited to the battery's voltage.


``dc_motor_lqr``: the DC motor (3.36) drives the cart under the motor LQR of
sec. 4.3 / Appendix C (see :class:`DCMotorLQR` for the coupling, which the thesis
leaves in a lost Simulink diagram).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pipeline.core.io import complex_list
from pipeline.core.validation import (
    ConfigError,
    checked,
    choice,
    flag,
    mapping,
    params_from_config,
    setting,
    weight_matrix,
)
from pipeline.model.controllers.lqr import design_lqr
from pipeline.model.plants import checked_model
from pipeline.model.plants.base import LinearPlant, Plant
from pipeline.model.plants.dc_motor import DCMotor, DCMotorParams, torque_integrator_system, torque_output
from pipeline.model.plants.two_wheel import pwm_voltage


@dataclass(frozen=True)
class CompiledActuator:
    """An actuator as the compiled engines run it (docs/extending.md), like a controller's
    :class:`~pipeline.model.controllers.base.CompiledLaw` and a plant's
    :class:`~pipeline.model.plants.base.CompiledPlant`.

    - ``apply(x, xa0, xa1, u0, u1, p) -> (f0, f1, dxa0, dxa1, out0, out1, out2)``: the inputs applied
      to the plant (``f1 = 0.0`` for a one-input plant), the derivatives of the actuator's own states,
      and the values of its ``output_names`` (as many as it has, the rest 0.0). ``x``: the plant state
      in its first entries (indexable), ``xa0, xa1``: the actuator's states (0.0 where it has none),
      ``u0, u1``: the command (``u1 = 0.0`` for one input), ``p``: :attr:`params` as a tuple. A plain
      module-level Python function of floats, compiled with numba like a law.
    - ``params``: its numbers, flat; ``n_states``: 0, 1 or 2.
    """

    apply: Callable
    params: tuple[float, ...]
    n_states: int = 0

    def __post_init__(self):
        object.__setattr__(self, "params", tuple(float(v) for v in self.params))


class Actuator:
    name = "actuator"
    #: internal states integrated with the plant (e.g. motor current, integrator)
    n_states = 0
    #: extra trajectory columns this actuator reports at each sample
    output_names: tuple[str, ...] = ()
    #: a fast internal loop: ``sim.method=auto`` integrates it with LSODA instead of RK45
    stiff = False

    def plant_for(self, plant: Plant) -> Plant:
        """The plant as the actuator loads it (e.g. with reflected motor inertia)."""
        return plant

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(self.n_states)

    def apply(self, t: float, xa: np.ndarray, u_cmd: np.ndarray, x: np.ndarray
              ) -> tuple[Sequence, Sequence, tuple[float, ...]]:
        """``(u applied to the plant, d xa/dt, values of output_names)``; arrays or (for one
        state, given as lists of floats by the simulator) plain sequences."""
        raise NotImplementedError  # pragma: no cover

    def describe(self) -> dict:
        return {"name": self.name}

    def compiled_actuator(self, n_inputs: int) -> CompiledActuator | None:
        """The actuator for the compiled engines (:class:`CompiledActuator`) driving a plant of
        ``n_inputs`` inputs; None: it has none, and its runs are integrated by scipy (single runs) or
        the numpy batch, with a note saying so."""
        return None

    def linearization(self) -> dict | None:
        """The actuator's own linear design data for ``linearization.json`` (None: nothing)."""
        return None


def force_clip(u, limit):
    """The command ``u`` clipped to ``+/- limit`` (``inf``: unchanged, also inf and NaN, bit for bit)."""
    return np.minimum(np.maximum(u, -limit), limit)


class Ideal(Actuator):
    """``actuator=ideal``: the command reaches the plant unchanged, or clipped to ``+/- force_limit``
    on each input (in the input's unit: N for the cart's ``F``); with a limit the applied input is
    reported as ``<input>_applied``."""

    name = "ideal"
    _none = np.zeros(0)

    def __init__(self, force_limit: float | None = None, input_names: tuple[str, ...] = ()):
        self.force_limit = force_limit
        if force_limit is not None:
            self.output_names = tuple(f"{n}_applied" for n in input_names)

    def apply(self, t, xa, u_cmd, x):
        if self.force_limit is None:
            return u_cmd, self._none, ()
        u = force_clip(np.asarray(u_cmd, dtype=float), self.force_limit)
        return u, self._none, u  # the applied inputs are also the reported outputs

    def describe(self):
        return {"name": self.name, "force_limit": self.force_limit}

    def compiled_actuator(self, n_inputs):
        if self.force_limit is None:
            return CompiledActuator(ideal_unlimited, (math.inf,))
        return CompiledActuator(ideal_apply, (self.force_limit,))


def ideal_unlimited(x, xa0, xa1, u0, u1, p):
    """The ideal actuator without a limit: the command unchanged, which is what :func:`ideal_apply`
    gives with ``p[0] = inf``, bit for bit. A function of its own because the kernels compile the
    clip's NaN-aware minimum and maximum even when the limit is infinite, and on the batch kernel's
    step they cost measurably (docs/performance.md)."""
    return u0, u1, 0.0, 0.0, u0, u1, 0.0


def ideal_apply(x, xa0, xa1, u0, u1, p):
    """The ideal actuator's :class:`CompiledActuator` form: the command clipped to ``+/- p[0]``."""
    f0, f1 = force_clip(u0, p[0]), force_clip(u1, p[0])
    return f0, f1, 0.0, 0.0, f0, f1, 0.0


Builder = Callable[[Mapping[str, Any], Plant], Actuator]


def _ideal(cfg, model):
    unknown = set(map(str, cfg)) - {"name", "force_limit"}
    if unknown:  # +actuator.v_max=5 on the ideal force would be ignored
        raise ConfigError(f"actuator has unknown key(s) for actuator.name=ideal: {', '.join(sorted(unknown))} "
                          f"(it reads force_limit; a motor is actuator=dc_motor_lqr)")
    limit = setting(cfg, "force_limit", "actuator")  # conf/actuator/ideal.yaml
    return Ideal(None if limit is None else checked("actuator.force_limit", limit, "positive"), model.input_names)


ACTUATORS: dict[str, Builder] = {"ideal": _ideal}


def register(name: str):
    def deco(fn: Builder) -> Builder:
        ACTUATORS[name] = fn
        return fn
    return deco


def build_actuator(cfg: Mapping[str, Any] | None, model: Plant) -> Actuator:
    cfg = mapping("actuator", cfg)
    name = setting(cfg, "name", "actuator")
    if name not in ACTUATORS:
        raise ConfigError(f"actuator.name must be one of {', '.join(ACTUATORS)}; got {name!r}")
    return ACTUATORS[name](cfg or {}, model)


def pwm_duty(u, v_max, limit):
    """The duty ``Gu = u / (mu Vb - Vo)`` of a command ``u`` (V), clipped to [-1, 1] with ``limit``
    (np.clip's dispatch costs more than the right-hand side itself)."""
    duty = u / v_max
    if limit:
        duty = np.minimum(np.maximum(duty, -1.0), 1.0)
    return duty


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
        u = pwm_voltage(pwm_duty(np.asarray(u_cmd, dtype=float), self.v_max, self.limit), self.mu, self.Vb, self.Vo)
        return u, self._none, u  # the applied voltages are also the reported outputs

    def describe(self):
        return {"name": self.name, "mu": self.mu, "Vb": self.Vb, "Vo": self.Vo, "limit": self.limit,
                "v_max": self.v_max}

    def compiled_actuator(self, n_inputs):
        return CompiledActuator(pwm_apply, (self.v_max, float(self.limit), self.mu, self.Vb, self.Vo))


def pwm_apply(x, xa0, xa1, u0, u1, p):
    """The PWM driver's :class:`CompiledActuator` form, ``p = (v_max, limit, mu, Vb, Vo)``: (7) of each
    command's duty."""
    f0 = pwm_voltage(pwm_duty(u0, p[0], p[1] != 0.0), p[2], p[3], p[4])
    f1 = pwm_voltage(pwm_duty(u1, p[0], p[1] != 0.0), p[2], p[3], p[4])
    return f0, f1, 0.0, 0.0, f0, f1, 0.0


@register("pwm_driver")
def _pwm_driver(cfg, model):
    unknown = set(cfg) - {"name", "mu", "Vb", "Vo", "limit"}
    if unknown:
        raise ConfigError(f"actuator has unknown key(s): {', '.join(sorted(map(str, unknown)))}")
    limit = flag("actuator.limit", setting(cfg, "limit", "actuator"))
    return PWMDriver(checked("actuator.mu", cfg.get("mu"), "positive"),
                     checked("actuator.Vb", cfg.get("Vb"), "positive"),
                     checked("actuator.Vo", cfg.get("Vo"), "nonnegative"), limit, model.input_names)


# --- DC motor + motor LQR (thesis sec. 3.2, 4.3, Appendices A and C) -------------------------

def motor_lqr_design(params, Q, R) -> dict:
    """The motor LQR of Appendix C on the torque-integrator system ``(A1, B1)``.

    ``K = [K1m, K2m]`` from :func:`~pipeline.model.controllers.lqr.design_lqr` (python-control);
    ``K1m`` multiplies the torque integral, ``K2m`` the motor state ``[omega, ia]``.
    ``poles`` are those of the free motor's loop ``A1 - B1 K`` (no cart attached).
    """
    A1, B1 = torque_integrator_system(params)
    K, P, poles = design_lqr(A1, B1, Q, R, "actuator.Q, actuator.R")
    return {"A1": A1, "B1": B1, "C": torque_output(params), "Q": Q, "R": R, "K": K,
            "K1m": float(K[0, 0]), "K2m": K[0, 1:], "P": P, "poles": poles}


def motor_lqr_free_voltage(z, omega, ia, k_z, k_omega, k_ia):
    """Appendix C's motor LQR ``Va = -K [z, omega, ia]``, before the supply's limit."""
    return -(k_z * z + k_omega * omega + k_ia * ia)


def motor_lqr_voltage(z, omega, ia, k_z, k_omega, k_ia, v_max):
    """Appendix C's motor LQR ``Va = -K [z, omega, ia]``, clipped to ``+/- v_max`` (``inf``: unlimited)."""
    va = motor_lqr_free_voltage(z, omega, ia, k_z, k_omega, k_ia)
    return min(max(va, -v_max), v_max)


def conditional_integration(dz, z, omega, ia, k_z, k_omega, k_ia, v_max):
    """Anti-windup of the torque integral by conditional integration (clamping): ``dz/dt = 0`` while
    the LQR's voltage ``-K [z, omega, ia]`` lies beyond the supply's ``+/- v_max`` and integrating would
    drive it further beyond (its rate through ``z``, ``-K1m dz/dt``, has the voltage's sign)."""
    free = motor_lqr_free_voltage(z, omega, ia, k_z, k_omega, k_ia)
    if abs(free) > v_max and -k_z * dz * free > 0.0:
        return 0.0
    return dz


def motor_drive(omega, ia, va, f_cmd, n, a_omega, a_ia, b_va, Kt):
    """The cascade of :class:`DCMotorLQR` around the voltage: ``(force on the cart, dz/dt, dia/dt)``.

    ``omega = n x_dot`` and ``Va`` (:func:`motor_lqr_voltage`) given; ``tau_ref = F_cmd / n``;
    ``dia/dt = a_omega omega + a_ia ia + b_va Va`` is row 2 of (3.36) (``state_matrices``);
    ``tau = Kt ia`` (3.33b); ``F = n tau``; ``dz/dt = tau - tau_ref``.
    """
    dia = a_omega * omega + a_ia * ia + b_va * va   # (3.35); omega is the cart's
    tau = Kt * ia
    return n * tau, tau - f_cmd / n, dia


def motor_apply(x, xa0, xa1, u0, u1, p):
    """The motor LQR's :class:`CompiledActuator` form, ``p = (speed state's index,``
    :attr:`DCMotorLQR.drive_coefficients` ``, anti-windup (1: conditional integration))``: state
    ``(z, ia)``, outputs ``(Va, ia, F_delivered)``."""
    omega = p[1] * x[int(p[0])]
    va = motor_lqr_voltage(xa0, omega, xa1, p[2], p[3], p[4], p[5])
    force, dz, dia = motor_drive(omega, xa1, va, u0, p[1], p[6], p[7], p[8], p[9])
    if p[10] != 0.0:
        dz = conditional_integration(dz, xa0, omega, xa1, p[2], p[3], p[4], p[5])
    return force, 0.0, dz, dia, va, xa1, force


class DCMotorLQR(Actuator):
    """The cart driven by the DC motor under the motor LQR (cascade).

    The thesis gives the motor (3.36) and its LQR (Appendix C) but not how the motor
    drives the cart (only in the lost Simulink diagram of Appendix H). Chosen here
    (SPEC sec. 2), with ``n = Keng / r`` (gear ratio over wheel radius, rad/m):

    - rigid drive: motor speed ``omega = n x_dot``, so the motor adds no state of its own
      for speed; its rotor equation (3.34) is carried by the cart: the load torque
      ``TL`` is the wheel's reaction, and with ``reflect_inertia`` the rotor's inertia and
      friction appear on the cart as ``M + Jm n^2`` and ``Beq + Bm n^2`` (:meth:`plant_for`;
      the controller keeps its nominal model -- it does not know the motor is there);
    - force on the cart ``F_delivered = n Kt ia`` (3.33b through gear and wheel);
    - the force command becomes the torque reference ``tau_ref = F_cmd / n``;
    - armature current (3.35) with back-EMF ``Kg n x_dot``;
    - motor LQR ``Va = -K1m z - K2m [omega, ia]`` with ``dz/dt = Kt ia - tau_ref``:
      Appendix C's ``A1`` integrates ``+tau`` (``dz/dt = C x``), so the reference enters
      with a minus sign and the integral action drives ``tau`` to ``tau_ref``;
    - ``v_max``: ``Va`` is clipped to ``+/- v_max`` (None: unlimited); the integrator
      keeps integrating while clipped (no anti-windup: the thesis shows none), or, with
      ``anti_windup="conditional"``, holds while clipped and integrating would clip further
      (:func:`conditional_integration`).

    Actuator state ``[z, ia]``; trajectory columns ``Va``, ``ia``, ``F_delivered``.
    """

    name = "dc_motor_lqr"
    n_states = 2
    stiff = True  # electrical pole ~ -2.9e3 rad/s: RK45 would need ~1e5 steps per run
    output_names = ("Va", "ia", "F_delivered")

    def __init__(self, params, design: dict, *, variant: str, speed_index: int,
                 reflect_inertia: bool, v_max: float | None, source: str | None = None, anti_windup: str = "none"):
        self.motor = DCMotor(params)
        self.params, self.design, self.variant, self.source = params, design, variant, source
        self.K = np.asarray(design["K"], dtype=float).reshape(-1)
        self._k = tuple(self.K.tolist())  # Python floats: numpy scalars cost more in the right-hand side
        self.n = params.drive_ratio
        self.speed_index = speed_index
        self.reflect_inertia, self.v_max = reflect_inertia, v_max
        self.anti_windup = anti_windup
        A, B = self.motor.jacobian()
        self._row = (float(A[1, 0]), float(A[1, 1]), float(B[1, 0]), float(params.Kt))  # row 2 of (3.36), Kt

    @property
    def drive_coefficients(self) -> tuple[float, ...]:
        """``(n, K1m, K2m..., v_max (inf: none), row 2 of (3.36), Kt)``: what :func:`motor_lqr_voltage`
        and :func:`motor_drive` take after the state (from ``_k``, so a refreshed gain counts)."""
        return (self.n, *self._k, math.inf if self.v_max is None else float(self.v_max), *self._row)

    def compiled_actuator(self, n_inputs):
        if n_inputs != 1:
            return None
        return CompiledActuator(motor_apply, (self.speed_index, *self.drive_coefficients,
                                              float(self.anti_windup == "conditional")), 2)

    def plant_for(self, plant: Plant) -> Plant:
        if not self.reflect_inertia:
            return plant
        fields = getattr(getattr(plant, "params", None), "__dataclass_fields__", {})
        if isinstance(plant, LinearPlant) or not {"M", "Beq"} <= set(fields):
            raise ConfigError(f"actuator.reflect_inertia=true needs a nonlinear plant with cart mass M and "
                              f"damping Beq; {plant.name} has none (set actuator.reflect_inertia=false)")
        p, n2 = plant.params, self.n ** 2
        return type(plant)(replace(p, M=p.M + self.params.Jm * n2, Beq=p.Beq + self.params.Bm * n2))

    def voltage(self, z: float, omega: float, ia: float) -> float:
        """The motor LQR's armature voltage, clipped to the supply."""
        k = self._k
        return motor_lqr_voltage(z, omega, ia, k[0], k[1], k[2], self.drive_coefficients[4])

    def apply(self, t, xa, u_cmd, x):
        n, k_z, k_omega, k_ia, v_max, *row = self.drive_coefficients
        omega = n * x[self.speed_index]
        va = motor_lqr_voltage(xa[0], omega, xa[1], k_z, k_omega, k_ia, v_max)
        force, dz, dia = motor_drive(omega, xa[1], va, u_cmd[0], n, *row)
        if self.anti_windup == "conditional":
            dz = conditional_integration(dz, xa[0], omega, xa[1], k_z, k_omega, k_ia, v_max)
        # sequences, not arrays: one run's right-hand side concatenates them anyway
        return (force,), (dz, dia), (va, xa[1], force)

    def describe(self) -> dict:
        d = self.design
        out = {"name": self.name, "variant": self.variant, "source": self.source,
               "Q": np.diag(d["Q"]).tolist(), "R": float(np.asarray(d["R"]).reshape(-1)[0]),
               "K": self.K.tolist(), "K1m": d["K1m"], "K2m": list(d["K2m"]),
               "reflect_inertia": self.reflect_inertia, "v_max": self.v_max,
               "drive_ratio": self.n, "params": dict(vars(self.params)),
               "reflected_mass": self.params.Jm * self.n ** 2,
               "reflected_damping": self.params.Bm * self.n ** 2}
        if self.anti_windup != "none":  # only where switched on: the thesis's motor describes itself as before
            out["anti_windup"] = self.anti_windup
        return out

    def linearization(self) -> dict:
        d = self.design
        return {"name": self.name, "variant": self.variant, "state_names": ["z", "omega", "ia"],
                "A1": d["A1"], "B1": d["B1"], "C": d["C"], "Q": d["Q"], "R": d["R"],
                "K": d["K"].reshape(-1), "K1m": d["K1m"], "K2m": d["K2m"], "riccati_P": d["P"],
                "poles_motor_loop": complex_list(d["poles"]),
                "coupling": "omega = (Keng/r) x_dot, F = (Keng/r) Kt ia, tau_ref = F_cmd r / Keng, "
                            "dz/dt = Kt ia - tau_ref, Va = -K [z, omega, ia]"}


ACTUATOR_KEYS = {"name", "variant", "source", "motor", "Q", "R", "reflect_inertia", "v_max", "speed_state",
                 "anti_windup"}
#: ``actuator.anti_windup``: none (the thesis), or conditional integration of the torque integral
ANTI_WINDUP = ("none", "conditional")


@register("dc_motor_lqr")
def _dc_motor_lqr(cfg, model):
    unknown = set(cfg) - ACTUATOR_KEYS
    if unknown:
        raise ConfigError(f"actuator has unknown key(s): {', '.join(sorted(unknown))}")
    params = params_from_config(DCMotorParams, mapping("actuator.motor", cfg.get("motor")), "actuator.motor")
    checked_model(DCMotor, params, "actuator.motor")  # the state matrices (3.36) must be finite
    Q = weight_matrix("actuator.Q", cfg.get("Q"), 3)
    R = weight_matrix("actuator.R", cfg.get("R"), 1, positive_definite=True)
    if model.n_inputs != 1 or not model.drive_speed_states:
        raise ConfigError(f"actuator.speed_state: actuator={cfg.get('name')} drives one force input through a "
                          f"speed state; plant "
                          f"{model.name} has {model.n_inputs} input(s) and no drive speed state")
    # the wheel turns with a velocity of the plant, never an angle or a position
    speed = choice("actuator.speed_state", setting(cfg, "speed_state", "actuator"), model.drive_speed_states)
    v_max = cfg.get("v_max")
    v_max = None if v_max is None else checked("actuator.v_max", v_max, "positive")
    reflect = flag("actuator.reflect_inertia", setting(cfg, "reflect_inertia", "actuator"))  # conf/actuator/
    anti_windup = choice("actuator.anti_windup", setting(cfg, "anti_windup", "actuator"), ANTI_WINDUP)
    if anti_windup != "none" and v_max is None:  # nothing clips: the setting would change nothing
        raise ConfigError(f"actuator.anti_windup={anti_windup} needs a supply limit actuator.v_max (it is null: "
                          f"the voltage never clips)")
    design = motor_lqr_design(params, Q, R)  # ConfigError naming actuator.Q, actuator.R if no stabilising K
    return DCMotorLQR(params, design, variant=str(setting(cfg, "variant", "actuator")), speed_index=model.index(speed),
                      reflect_inertia=reflect, v_max=v_max, source=cfg.get("source"), anti_windup=anti_windup)
