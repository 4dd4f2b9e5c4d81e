"""Nonlinear cart-pendulum of the thesis (Alves 2018, ch. 3).

State ``x = [x, x_dot, theta, theta_dot]`` (m, m/s, rad, rad/s); ``theta`` is measured
from the upright, positive counter-clockwise, with the pendulum's centre of mass at
``x - l sin(theta)`` (3.5). Input ``u = F``, the horizontal force on the cart (N).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.core.validation import param_meta
from pipeline.model.plants.base import MIN_RELATIVE_DET, CompiledPlant, Plant, finite_and_positive, sin_cos


@dataclass(frozen=True)
class CartPendulumParams:
    """Physical parameters, with the thesis's symbols (Table 1 / Appendix A)."""

    M: float = field(metadata=param_meta("cart mass", "kg", "positive"))
    m: float = field(metadata=param_meta("pendulum mass", "kg", "positive"))
    l: float = field(metadata=param_meta("pivot to pendulum centre of mass", "m", "positive"))
    J: float = field(metadata=param_meta("pendulum inertia about its centre of mass", "kg m^2", "nonnegative"))
    Beq: float = field(metadata=param_meta("cart viscous damping", "N s/m", "nonnegative"))
    Bp: float = field(metadata=param_meta("pivot viscous damping", "N m s/rad", "nonnegative"))
    g: float = field(metadata=param_meta("gravity", "m/s^2", "nonnegative"))


def rod_inertia(m: float, l: float) -> float:
    """The pendulum as a thin uniform rod of length ``L = 2 l`` about its centre of mass, Appendix A
    (``Setup`` lines 5-7: ``l = L/2; J = 1/12*m*L^2``), evaluated in that order."""
    return 1 / 12 * m * (2.0 * l) ** 2


#: The linear model exactly as printed in (4.1); it matches neither parameter set.
PRINTED_A = np.array([[0.0, 1.0, 0.0, 0.0],
                      [0.0, -5.74, 2.4, -0.00773],
                      [0.0, 0.0, 0.0, 1.0],
                      [0.0, -17.4, 37.0, -0.119]])
PRINTED_B = np.array([[0.0], [1.06], [0.0], [3.22]])


def affine_terms(s, c, x_dot, theta_dot, alpha, beta, mu, d0, mgl, Beq, Bp):
    """``(f2, g2, f4, g4)`` of the control-affine form (3.30)/(4.4), from ``sin``/``cos`` of theta.

    ``alpha = m l``, ``beta = m l^2 + J``, ``mu = m + M``, ``d0 = m M l^2 + J (m+M)``,
    ``mgl = m g l`` (:func:`derived`); ``d = d0 + m^2 l^2 sin^2(theta)``. Plain arithmetic:
    the same function serves one state (floats), a batch (arrays of runs) and the
    compiled engine (:mod:`pipeline.sim.compiled` compiles it with numba).
    """
    d = d0 + (alpha * s) ** 2
    grav = mgl * s - Bp * theta_dot                  # m g l sin(th) - Bp th_dot
    fric = Beq * x_dot + alpha * s * theta_dot ** 2  # Beq x_dot + m l sin(th) th_dot^2
    f2 = (alpha * c * grav - beta * fric) / d
    f4 = (mu * grav - alpha * c * fric) / d
    return f2, beta / d, f4, alpha * c / d


def state_derivative(x_dot, theta_dot, f2, g2, f4, g4, force):
    """(3.29): ``[x2, f2 + g2 F, x4, f4 + g4 F]`` as a tuple."""
    return x_dot, f2 + g2 * force, theta_dot, f4 + g4 * force


def derivative(x, u0, u1, p):
    """(3.29) of the state ``x`` under the force ``u0``, ``p`` = :func:`derived`'s coefficients: the
    compiled engines' form (:class:`~pipeline.model.plants.base.CompiledPlant`)."""
    s, c = math.sin(x[2]), math.cos(x[2])
    f2, g2, f4, g4 = affine_terms(s, c, x[1], x[3], p[0], p[1], p[2], p[3], p[4], p[5], p[6])
    return state_derivative(x[1], x[3], f2, g2, f4, g4, u0)


def derived(p: CartPendulumParams) -> tuple:
    """``(alpha, beta, mu, d0, mgl, Beq, Bp)``: the parameters :func:`affine_terms` takes."""
    alpha, beta, mu = p.m * p.l, p.m * p.l ** 2 + p.J, p.m + p.M
    return alpha, beta, mu, p.m * p.M * p.l ** 2 + p.J * mu, p.m * p.g * p.l, p.Beq, p.Bp


class CartPendulum(Plant):
    """The cart-pendulum equations of motion, (3.22)-(3.30)."""

    name = "cart_pendulum"
    state_names = ("x", "x_dot", "theta", "theta_dot")
    input_names = ("F",)
    output_names = ("x", "theta")
    angle_state = "theta"
    reference_state = "x"
    cart_state = "x"
    drive_speed_states = ("x_dot",)
    #: y = [x, theta] (3.30)
    C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])

    def __init__(self, params: CartPendulumParams):
        self.params = params
        #: the arguments of affine_terms after theta's state: alpha, beta, mu, d0, mgl, Beq, Bp
        self.coefficients = derived(params)
        self._alpha, self._beta, self._mu, self._d0 = self.coefficients[:4]

    def compiled_plant(self):
        return CompiledPlant(derivative, self.coefficients, 4)

    def degeneracy(self):
        """Overflowed derived quantities, or a mass matrix ``[[m+M, -m l cos], [-m l cos, m l^2+J]]``
        singular to working precision (its determinant ``d`` is smallest at theta = 0)."""
        keys = ("M", "m", "l", "J")
        with np.errstate(all="ignore"):
            why = finite_and_positive({"m l": self._alpha, "m l^2 + J": self._beta, "m + M": self._mu,
                                       "m M l^2 + J (m + M)": self._d0})
            if why is None:
                rel = self._d0 / self._mu / self._beta
                if not rel >= MIN_RELATIVE_DET:
                    why = (f"the mass matrix is singular to working precision (det / (m+M)(m l^2+J) = "
                           f"{rel:.3g} < {MIN_RELATIVE_DET:g})")
        return None if why is None else (keys, why)

    def affine_terms(self, x) -> tuple[float, float, float, float]:
        """``(f2, g2, f4, g4)`` of the control-affine form (3.30)/(4.4).

        ``d = m M l^2 + J (m+M) + m^2 l^2 sin^2(theta)`` is never zero for physical
        parameters, so these are defined everywhere.

        ``x`` is one state (shape ``(4,)``) or many (shape ``(4, N)``, one column per
        run, as :mod:`pipeline.sim.batch` integrates them); the parameters may likewise be
        arrays of shape ``(N,)`` (one plant per run). numpy ufuncs make one code path
        serve both (:func:`~pipeline.model.plants.base.sin_cos` picks math's or numpy's).
        """
        s, c = sin_cos(x[2])
        return affine_terms(s, c, x[1], x[3], *self.coefficients)

    def dynamics(self, t, x, u) -> np.ndarray:
        """State derivative (3.29): ``[x2, f2 + g2 F, x4, f4 + g4 F]`` (also for ``x`` of shape ``(4, N)``)."""
        return np.array(state_derivative(x[1], x[3], *self.affine_terms(x), u[0]))

    def jacobian(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """Analytic Jacobians ``A = df/dx``, ``B = df/du`` of (3.29) at ``(x0, u0)``.

        Differentiates the numerators ``N2, N4`` and the denominator ``d`` of (3.29)
        by hand (quotient rule), valid at any state, not only at equilibria (2.2-2.3).
        """
        p = self.params
        x0 = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)
        force = 0.0 if u0 is None else float(np.atleast_1d(u0)[0])
        _, v, th, w = x0
        s, c = math.sin(th), math.cos(th)
        a_, b_, mu = self._alpha, self._beta, self._mu
        mgl = p.m * p.g * p.l
        grav = mgl * s - p.Bp * w
        fric = p.Beq * v + a_ * s * w ** 2
        d = self._d0 + (a_ * s) ** 2
        d_th = 2 * a_ ** 2 * s * c
        n2 = a_ * c * grav - b_ * fric + b_ * force
        n4 = mu * grav - a_ * c * fric + a_ * c * force
        # partial derivatives of the numerators with respect to (x_dot, theta, theta_dot)
        n2_v, n4_v = -b_ * p.Beq, -a_ * c * p.Beq
        n2_th = a_ * (-s * grav + c * mgl * c) - b_ * a_ * c * w ** 2
        n4_th = mu * mgl * c + a_ * s * fric - a_ * c * a_ * c * w ** 2 - a_ * s * force
        n2_w = -a_ * c * p.Bp - b_ * 2 * a_ * s * w
        n4_w = -mu * p.Bp - a_ * c * 2 * a_ * s * w
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[2, 3] = 1.0
        A[1, 1], A[1, 2], A[1, 3] = n2_v / d, (n2_th * d - n2 * d_th) / d ** 2, n2_w / d
        A[3, 1], A[3, 2], A[3, 3] = n4_v / d, (n4_th * d - n4 * d_th) / d ** 2, n4_w / d
        B = np.array([[0.0], [b_ / d], [0.0], [a_ * c / d]])
        return A, B

    def energy(self, x) -> float:
        """Total mechanical energy ``K + U`` from (3.10) and (3.12)."""
        p = self.params
        _, v, th, w = x
        kinetic = 0.5 * self._mu * v ** 2 - self._alpha * np.cos(th) * v * w + 0.5 * self._beta * w ** 2
        return kinetic + p.m * p.g * p.l * np.cos(th)

    def momentum(self, x) -> float:
        """Horizontal momentum ``dL/dx_dot = (M+m) x_dot - m l cos(theta) theta_dot`` (3.17).

        Its rate is ``F - Beq x_dot``: with no net impulse, the cart travels
        ``(impulse - change of momentum) / Beq`` -- a check on the open-loop figures.
        """
        return self._mu * x[1] - self._alpha * np.cos(x[2]) * x[3]
