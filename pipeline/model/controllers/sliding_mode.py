"""Sliding-mode control of the cart-pendulum, the surface from Ackermann's formula, with a boundary layer.

Design after J. Ackermann and V. Utkin, "Sliding mode control design based on Ackermann's formula",
IEEE Transactions on Automatic Control 43(2), 1998. Its abstract: "the discontinuity plane for sliding
mode control may be found in an explicit form using Ackermann's formula"; "static controllers are
designed to enforce sliding modes with the desired dynamic properties after a finite-time interval".

- The surface ``s = k' e``, ``e = x - r e_x``, with ``k' = e_n' P1(A)``: ``e_n'`` the last row of the
  inverse of the controllability matrix ``[B, AB, ..., A^{n-1} B]`` and ``P1(lambda) = (lambda -
  lambda_1) ... (lambda - lambda_{n-1})``. Then ``k' B = 1`` and the motion on ``s = 0`` has the
  eigenvalues ``lambda_1 .. lambda_{n-1}`` (:func:`ackermann_surface`).
- The law reaches the surface through the control-affine model (3.30)/(4.4): ``s_dot = a(x) + b(x) u``
  with ``a = k1 x2 + k2 f2 + k3 x4 + k4 f4``, ``b = k2 g2 + k4 g4``, and
  ``u = -(a + eta sat(s / phi)) / b`` (:func:`sliding_law`), so ``s_dot = -eta sat(s / phi)``: outside
  the boundary layer ``|s| <= phi`` the state reaches it in finite time (``|s| / eta``), inside it
  ``s`` decays with the rate ``eta / phi``. ``phi -> 0`` is the discontinuous law (``sign``), which
  chatters (docs/league.md measures the total variation of ``u`` against ``phi``).
- ``b`` is zero where ``k2 beta + k4 m l cos(theta) = 0``: a run whose ``b`` falls below ``b_guard``
  of its upright value ends ``singular``.
"""
from __future__ import annotations

import numpy as np

from pipeline.core.validation import ConfigError
from pipeline.model.controllers.base import CompiledLaw, Controller
from pipeline.model.plants.cart_pendulum import CartPendulum, affine_terms


def ackermann_surface(A, B, poles) -> np.ndarray:
    """``k' = e_n' P1(A)`` (Ackermann & Utkin 1998): the surface whose sliding motion has ``poles``
    (``n - 1`` of them, complex ones in conjugate pairs)."""
    A, B = np.asarray(A, float), np.asarray(B, float).reshape(-1, 1)
    n = A.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(n)])
    e_n = np.linalg.solve(ctrb.T, np.eye(n)[:, -1])    # the last row of ctrb^-1
    coeffs = np.real(np.poly(poles))                      # P1, highest power first
    P1 = sum(c * np.linalg.matrix_power(A, len(coeffs) - 1 - i) for i, c in enumerate(coeffs))
    return e_n @ P1


def saturation(v):
    """``sat(v)``: ``v`` clipped to [-1, 1], written with ``abs`` so that it also broadcasts over a batch."""
    return 0.5 * (abs(v + 1.0) - abs(v - 1.0))


def sliding_law(y, xc, r, p):
    """``u = -(a + eta sat(s / phi)) / b`` for the compiled engines: ``p = (k1..k4, eta, phi, b_guard,
    b at the upright, the model's 7 coefficients)`` (:meth:`SlidingMode.compiled_law`)."""
    sn, c = np.sin(y[2]), np.cos(y[2])   # numpy's: the same law serves the numpy batch
    f2, g2, f4, g4 = affine_terms(sn, c, y[1], y[3], p[8], p[9], p[10], p[11], p[12], p[13], p[14])
    s = p[0] * (y[0] - r) + p[1] * y[1] + p[2] * y[2] + p[3] * y[3]
    a = p[0] * y[1] + p[1] * f2 + p[2] * y[3] + p[3] * f4
    b = p[1] * g2 + p[3] * g4
    return -(a + p[4] * saturation(s / p[5])) / b, 0.0


def gain_margin(y, p):
    """``b(theta) / b(0) - b_guard``, with ``b`` at ``x_dot = theta_dot = 0``: its zero is where the law
    loses its grip on ``s`` (``d`` is the same positive number in both, so it is left out)."""
    return (p[1] * p[9] + p[3] * p[8] * np.cos(y[2])) / p[7] - p[6]


class SlidingMode(Controller):
    """``u = -(a + eta sat(s / phi)) / b`` on the surface ``s = k' (x - r e_x)`` (module docstring)."""

    name = "sliding_mode"

    def __init__(self, model: CartPendulum, k, poles, eta: float, phi: float, b_guard: float):
        self.model, self.k, self.poles = model, np.asarray(k, float), list(poles)
        self.eta, self.phi, self.b_guard = eta, phi, b_guard
        alpha, beta = model.coefficients[:2]
        b0 = self.k[1] * beta + self.k[3] * alpha   # d cancels in the margin's ratio
        self._params = (*self.k, eta, phi, b_guard, b0, *model.coefficients)

    def output(self, t, xc, y, r):
        return np.array([sliding_law(y, 0.0, r, self._params)[0]])

    def singularity_margin(self, y):
        return gain_margin(y, self._params)

    def compiled_law(self):
        return CompiledLaw(sliding_law, self._params, margin=gain_margin, model_at=8)

    def describe(self):
        return {"name": self.name, "k": self.k.tolist(), "sliding_poles": self.poles, "eta": self.eta,
                "boundary_layer": self.phi, "b_guard": self.b_guard}

    def linear_design(self):
        return {"surface_k": self.k, "sliding_poles": np.asarray(self.poles, complex),
                "boundary_layer_pole": -self.eta / self.phi}


def build(cfg, model, poles, eta, phi, b_guard) -> SlidingMode:
    """The controller on ``model``'s Jacobian at the upright (the surface) and its affine terms (the law)."""
    A, B = model.jacobian()
    if len(poles) != A.shape[0] - 1:
        raise ConfigError(f"controller.sliding_poles: {A.shape[0] - 1} numbers (the sliding motion's "
                          f"eigenvalues), got {len(poles)}")
    if not all(p < 0 for p in poles):
        raise ConfigError(f"controller.sliding_poles: every pole must be < 0, got {list(poles)}")
    with np.errstate(all="ignore"):
        k = ackermann_surface(A, B, poles)
    if not np.all(np.isfinite(k)) or not abs(float(k @ B.ravel()) - 1.0) < 1e-6:
        raise ConfigError("controller.sliding_poles: the surface from Ackermann's formula is ill-conditioned "
                          "for this plant (its controllability matrix is near singular)")
    return SlidingMode(model, k, poles, eta, phi, b_guard)
