"""Two-wheeled inverted pendulum of Rocha (2019), *Equações do pêndulo de duas rodas*.

State ``x = [theta, psi, theta_dot, psi_dot]``: ``theta`` the mean wheel angle
(rad, absolute), ``psi`` the body pitch from the upright (rad, positive when the
body's centre of mass moves towards +theta). Inputs ``u = [v_l, v_r]``, the two
motor voltages (V). Outputs ``y = [theta, theta_dot, psi_dot]`` (34): wheel
encoder and gyro.

The document gives no numbers and writes ``c1`` without the wheels' own inertia.
Defaults are the NXTway-GS robot's (Yamamoto 2008, see SPEC sec. 4); its model
adds ``2 Jw`` to ``c1``, exposed here as ``Jw`` (``Jw = 0``: the document's form).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.core.validation import param_meta
from pipeline.model.plants.base import MIN_RELATIVE_DET, CompiledPlant, Plant, finite_and_positive, sin_cos


@dataclass(frozen=True)
class TwoWheelParams:
    """Physical parameters, with the document's symbols (NXTway-GS values in conf/plant)."""

    m: float = field(metadata=param_meta("mass of one wheel", "kg", "positive"))
    R: float = field(metadata=param_meta("wheel radius", "m", "positive"))
    M: float = field(metadata=param_meta("body mass", "kg", "positive"))
    L: float = field(metadata=param_meta("wheel axle to body centre of mass", "m", "positive"))
    Jpsi: float = field(metadata=param_meta("body pitch inertia about its centre of mass", "kg m^2", "nonnegative"))
    Jm: float = field(metadata=param_meta("DC motor rotor inertia", "kg m^2", "nonnegative"))
    Jw: float = field(metadata=param_meta("wheel inertia (0 in the document; m R^2/2 in NXTway-GS)", "kg m^2",
                                  "nonnegative"))
    Rm: float = field(metadata=param_meta("DC motor armature resistance", "ohm", "positive"))
    Kb: float = field(metadata=param_meta("DC motor back-EMF constant", "V s/rad", "nonnegative"))
    Kt: float = field(metadata=param_meta("DC motor torque constant", "N m/A", "nonnegative"))
    n: float = field(metadata=param_meta("gear ratio", "-", "positive"))
    fm: float = field(metadata=param_meta("friction between body and motor", "N m s/rad", "nonnegative"))
    fw: float = field(metadata=param_meta("friction between wheel and floor", "N m s/rad", "nonnegative"))
    g: float = field(metadata=param_meta("gravity", "m/s^2", "nonnegative"))


def coefficients(p: TwoWheelParams) -> dict[str, float]:
    """``c1..c5`` (10)-(14) and ``alpha, beta`` (5)-(6).

    ``c1 = (2m + M) R^2 + 2 n^2 Jm`` (10) plus ``2 Jw``, the wheels' inertia the
    document leaves out (NXTway-GS); ``Jw = 0`` gives (10) exactly.
    """
    two_n2_jm = 2 * p.n ** 2 * p.Jm
    return {
        "c1": (2 * p.m + p.M) * p.R ** 2 + two_n2_jm + 2 * p.Jw,   # (10) + 2 Jw
        "c2": p.M * p.L * p.R,                                     # (11)
        "c3": two_n2_jm,                                           # (12)
        "c4": p.M * p.g * p.L,                                     # (13)
        "c5": p.M * p.L ** 2 + p.Jpsi + two_n2_jm,                 # (14)
        "alpha": p.n * p.Kt / p.Rm,                                # (5)
        "beta": p.n * p.Kt * p.Kb / p.Rm + p.fm,                   # (6)
    }


def h_terms(co, c1, c2, c3, c5):
    """``(c2 cos(psi) - c3, h1, h2)`` of (21)-(22) (also (16), (19)), from ``co = cos(psi)``."""
    b = c2 * co - c3
    return b, b / c5, b / c1


def state_derivative(s, b, h1, h2, x3, x4, us, c1, c2, c4, c5, alpha, beta, fw):
    """(25)-(28), exactly as the document writes them: ``(x3, x4, x3_dot, x4_dot)``.

    ``s = sin(psi)``, ``(b, h1, h2)`` from :func:`h_terms`, ``us = v_l + v_r``. Plain
    arithmetic: one state, a batch of runs (arrays) and the compiled engine
    (:mod:`pipeline.sim.compiled`) use this one function.
    """
    x3_dot = (-2 * (beta * (1 + h1) + fw) * x3 + 2 * beta * (1 + h1) * x4
              + (c2 * x4 ** 2 - h1 * c4) * s + alpha * (1 + h1) * us) / (c1 - h1 * b)   # (27)
    x4_dot = (2 * (beta + h2 * (beta + fw)) * x3 - 2 * beta * (1 + h2) * x4
              + (c4 - h2 * c2 * x4 ** 2) * s - alpha * (1 + h2) * us) / (c5 - h2 * b)   # (28)
    return x3, x4, x3_dot, x4_dot


def derivative(x, u0, u1, p):
    """(21)-(28) of the state ``x`` under the voltages ``u0, u1``, ``p = (c1..c5, alpha, beta, fw)``:
    the compiled engines' form (:class:`~pipeline.model.plants.base.CompiledPlant`)."""
    b, h1, h2 = h_terms(math.cos(x[1]), p[0], p[1], p[2], p[4])
    return state_derivative(math.sin(x[1]), b, h1, h2, x[2], x[3], u0 + u1, p[0], p[1], p[3], p[4], p[5], p[6],
                            p[7])


class TwoWheel(Plant):
    """The nonlinear state-space model (21)-(28) of the two-wheeled pendulum."""

    name = "two_wheel"
    state_names = ("theta", "psi", "theta_dot", "psi_dot")
    input_names = ("v_l", "v_r")
    output_names = ("theta", "theta_dot", "psi_dot")
    angle_state = "psi"
    reference_state = "theta"
    #: parameters that scale the motors' torque per volt, alpha = n Kt / Rm (5): Kt = 0 leaves no input
    input_gain_params = ("Kt",)
    #: y = [theta, theta_dot, psi_dot]: wheel encoder and gyro (34)
    C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])

    def __init__(self, params: TwoWheelParams):
        self.params = params
        self.c = coefficients(params)
        c = self.c
        #: the arguments of state_derivative after the input: c1, c2, c4, c5, alpha, beta, fw
        self.derivative_coefficients = (c["c1"], c["c2"], c["c4"], c["c5"], c["alpha"], c["beta"], params.fw)

    def compiled_plant(self):
        k = self.c
        return CompiledPlant(derivative, (k["c1"], k["c2"], k["c3"], k["c4"], k["c5"], k["alpha"], k["beta"],
                                          self.params.fw), 4)

    def degeneracy(self):
        """Overflowed ``c1..c5``, or a mass matrix :meth:`mass_matrix` singular to working precision
        at psi = 0 or pi (``det / (c1 c5) = 1 - h1 h2``, what (27)-(28) divide by)."""
        keys = ("m", "R", "M", "L", "Jpsi", "Jm", "Jw", "n")
        c = self.c
        with np.errstate(all="ignore"):
            why = finite_and_positive({"c1": c["c1"], "c5": c["c5"], "c4 + 1": c["c4"] + 1.0})
            why = why or next((f"the derived quantity {k} overflows" for k in ("c2", "c3", "alpha", "beta")
                               if not math.isfinite(c[k])), None)
            if why is None:
                rel = min(1.0 - (b / c["c1"]) * (b / c["c5"]) for b in (c["c2"] - c["c3"], -c["c2"] - c["c3"]))
                if not rel >= MIN_RELATIVE_DET:
                    why = (f"the mass matrix is singular to working precision (det / (c1 c5) = {rel:.3g} "
                           f"< {MIN_RELATIVE_DET:g})")
        return None if why is None else (keys, why)

    def h_terms(self, psi: float) -> tuple[float, float, float]:
        """``(c2 cos(psi) - c3, h1, h2)`` of (21)-(22) (also (16), (19))."""
        c = self.c
        return h_terms(sin_cos(psi)[1], c["c1"], c["c2"], c["c3"], c["c5"])

    def torques(self, x, u) -> tuple[float, float]:
        """Generalized torques ``(T_theta, T_psi)`` from the voltages, (3)-(4)."""
        a, be, fw = self.c["alpha"], self.c["beta"], self.params.fw
        vs = u[0] + u[1]
        return (a * vs - 2 * (be + fw) * x[2] + 2 * be * x[3],
                -a * vs + 2 * be * x[2] - 2 * be * x[3])

    def dynamics(self, t, x, u) -> np.ndarray:
        """State derivative (25)-(28), exactly as the document writes it."""
        _, psi, x3, x4 = x  # one state, or (4, N): a batch of runs (pipeline.sim.batch)
        return np.array(state_derivative(sin_cos(psi)[0], *self.h_terms(psi), x3, x4, u[0] + u[1],
                                         *self.derivative_coefficients))

    def jacobian(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """Analytic ``A = df/dx``, ``B = df/du`` of (25)-(28) at ``(x0, u0)`` -- (33).

        Quotient rule on ``f3 = N3/D1``, ``f4 = N4/D2`` with ``D1 = c1 - h1 b``,
        ``D2 = c5 - h2 b``, ``b = c2 cos(psi) - c3``; valid at any state. At the
        upright equilibrium (``x0 = u0 = 0``, the document's choice) ``N3 = N4 = 0``
        and ``sin(psi) = 0``, so only the numerators' derivatives remain.
        """
        c, be, fw, a = self.c, self.c["beta"], self.params.fw, self.c["alpha"]
        x0 = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)
        u0 = np.zeros(2) if u0 is None else np.asarray(u0, dtype=float)
        _, psi, x3, x4 = x0
        us = float(u0[0] + u0[1])
        s, co = math.sin(psi), math.cos(psi)
        b, h1, h2 = self.h_terms(psi)
        db = -c["c2"] * s                     # d b / d psi
        dh1, dh2 = db / c["c5"], db / c["c1"]
        d1, d2 = c["c1"] - h1 * b, c["c5"] - h2 * b
        dd1, dd2 = -(dh1 * b + h1 * db), -(dh2 * b + h2 * db)
        n3 = (-2 * (be * (1 + h1) + fw) * x3 + 2 * be * (1 + h1) * x4
              + (c["c2"] * x4 ** 2 - h1 * c["c4"]) * s + a * (1 + h1) * us)
        n4 = (2 * (be + h2 * (be + fw)) * x3 - 2 * be * (1 + h2) * x4
              + (c["c4"] - h2 * c["c2"] * x4 ** 2) * s - a * (1 + h2) * us)
        n3_psi = (-2 * be * dh1 * x3 + 2 * be * dh1 * x4 - dh1 * c["c4"] * s
                  + (c["c2"] * x4 ** 2 - h1 * c["c4"]) * co + a * dh1 * us)
        n4_psi = (2 * dh2 * (be + fw) * x3 - 2 * be * dh2 * x4 - dh2 * c["c2"] * x4 ** 2 * s
                  + (c["c4"] - h2 * c["c2"] * x4 ** 2) * co - a * dh2 * us)
        A = np.zeros((4, 4))
        A[0, 2] = A[1, 3] = 1.0
        A[2, 1] = (n3_psi * d1 - n3 * dd1) / d1 ** 2
        A[2, 2] = -2 * (be * (1 + h1) + fw) / d1
        A[2, 3] = (2 * be * (1 + h1) + 2 * c["c2"] * x4 * s) / d1
        A[3, 1] = (n4_psi * d2 - n4 * dd2) / d2 ** 2
        A[3, 2] = 2 * (be + h2 * (be + fw)) / d2
        A[3, 3] = (-2 * be * (1 + h2) - 2 * h2 * c["c2"] * x4 * s) / d2
        B = np.zeros((4, 2))
        B[2, :] = a * (1 + h1) / d1
        B[3, :] = -a * (1 + h2) / d2
        return A, B

    def mass_matrix(self, psi: float) -> np.ndarray:
        """Inertia matrix of (1)-(2): ``[[c1, c2 cos(psi) - c3], [c2 cos(psi) - c3, c5]]``."""
        b = self.h_terms(psi)[0]
        return np.array([[self.c["c1"], b], [b, self.c["c5"]]])

    def energy(self, x) -> float:
        """Kinetic + potential energy, summed from the bodies (not from ``c1..c5``).

        Wheels ``(m R^2 + Jw) theta_dot^2`` (two of them), body translation
        ``M |v_b|^2 / 2`` with ``v_b = (R theta_dot + L cos(psi) psi_dot, -L sin(psi) psi_dot)``,
        body rotation ``Jpsi psi_dot^2 / 2``, the two motors' rotors
        ``n^2 Jm (theta_dot - psi_dot)^2`` (each turns at ``n`` times the wheel's
        speed relative to the body), and ``M g L cos(psi)`` (axle height as zero).
        """
        p = self.params
        _, psi, w, v = x
        wheels = (p.m * p.R ** 2 + p.Jw) * w ** 2
        vx, vz = p.R * w + p.L * math.cos(psi) * v, -p.L * math.sin(psi) * v
        body = 0.5 * p.M * (vx ** 2 + vz ** 2) + 0.5 * p.Jpsi * v ** 2
        rotors = p.n ** 2 * p.Jm * (w - v) ** 2
        return wheels + body + rotors + p.M * p.g * p.L * math.cos(psi)

    def push_velocity(self, impulse: float, psi: float = 0.0) -> np.ndarray:
        """``[theta_dot, psi_dot]`` right after a horizontal impulse (N s) on the body's centre of mass.

        The impulse's generalized components are ``(R, L cos(psi)) * impulse``
        (the centre of mass moves ``R dtheta + L cos(psi) dpsi`` horizontally), and
        the velocity jump solves ``M(psi) dq_dot = that`` -- a short push from rest.
        """
        return np.linalg.solve(self.mass_matrix(psi),
                               np.array([self.params.R, self.params.L * math.cos(psi)]) * impulse)


def pwm_voltage(duty: float, mu: float, Vb: float, Vo: float) -> float:
    """(7): the motor voltage ``Gu (mu Vb - Vo)`` for a PWM duty ``Gu`` in [-1, 1].

    ``mu Vb - Vo`` (battery reading ``Vb`` in mV, NXTway-GS firmware constants
    ``mu = 0.001089``, ``Vo = 0.625 V``) is the largest voltage the driver can give,
    so ``duty = +-1`` is the voltage limit.
    """
    return duty * (mu * Vb - Vo)
