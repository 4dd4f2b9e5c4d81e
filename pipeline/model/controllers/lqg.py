"""LQG: the LQR gain on a Kalman-Bucy estimate of the state from the thesis's output ``y = [x, theta]``
(3.30); a real rig measures no velocity.

- ``u = -K (x_hat - r e_x)``, ``K`` the LQR of ``controller.Q``, ``controller.R`` (2.14-2.17, 4.1-4.3);
- ``x_hat' = A x_hat + B u + L (C y - C x_hat)`` (:func:`estimator_update`), ``L`` from python-control's
  ``lqe(A, B, C, QN, RN)``: the process noise a force on the cart (``G = B``) of intensity
  ``controller.process_noise``, the measurement noise of intensity ``controller.measurement_noise``
  on ``x`` and ``theta`` (the thesis's band-limited white noise of power 1e-6, sec. 5.3);
- separation: the loop on the design model has the poles ``eig(A - B K)`` and ``eig(A - L C)``
  (:func:`separation_poles`).

The estimate starts at zero (the controller's state starts at 0, as every controller's does).
"""
from __future__ import annotations

import numpy as np

from pipeline.core.validation import ConfigError
from pipeline.model.controllers.base import CompiledLaw, Controller

#: p's layout (:meth:`LQG.compiled_law`): ref index, K (4), A (16, row by row), B (4), L (8, row by row),
#: the two measured states' indices
P_K, P_A, P_B, P_L, P_MEAS = 1, 5, 21, 25, 33


def lqg_output(y, xc, r, p):
    """``u = -K (x_hat - r e_ref) = -K x_hat + K_ref r``: the command from the estimate ``xc`` alone."""
    u = p[P_K + int(p[0])] * r
    for j in range(4):
        u -= p[P_K + j] * xc[j]
    return u, 0.0


def _a_row(i, xc, p):
    """``(A x_hat)_i``, ``A`` row by row in ``p``: written out, so that ``xc`` may be the 4 states as
    an array (the single-run engine), a tuple (the batch kernel) or 4 rows of a batch (numpy)."""
    a = P_A + 4 * i
    return p[a] * xc[0] + p[a + 1] * xc[1] + p[a + 2] * xc[2] + p[a + 3] * xc[3]


def estimator_update(y, xc, r, p):
    """``x_hat' = A x_hat + B u + L (C y - C x_hat)``, ``C y = (y[i0], y[i1])`` the measured output."""
    u = lqg_output(y, xc, r, p)[0]
    i0, i1 = int(p[P_MEAS]), int(p[P_MEAS + 1])
    e0 = y[i0] - xc[i0]
    e1 = y[i1] - xc[i1]
    return (_a_row(0, xc, p) + p[P_B] * u + p[P_L] * e0 + p[P_L + 1] * e1,
            _a_row(1, xc, p) + p[P_B + 1] * u + p[P_L + 2] * e0 + p[P_L + 3] * e1,
            _a_row(2, xc, p) + p[P_B + 2] * u + p[P_L + 4] * e0 + p[P_L + 5] * e1,
            _a_row(3, xc, p) + p[P_B + 3] * u + p[P_L + 6] * e0 + p[P_L + 7] * e1)


def design_estimator(A, B, C, process_noise: float, measurement_noise) -> tuple[np.ndarray, np.ndarray]:
    """``(L, estimator poles)`` of python-control's ``lqe`` with ``G = B``, ``QN = process_noise``,
    ``RN = diag(measurement_noise)``."""
    import control as ct  # deferred, as in lqr.design_lqr

    try:
        L, _, poles = ct.lqe(A, B, C, np.atleast_2d(process_noise), np.diag(measurement_noise))
    except Exception as exc:  # noqa: BLE001 - no stabilising Riccati solution (not detectable)
        raise ConfigError(f"controller.process_noise, controller.measurement_noise: no Kalman gain "
                          f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None
    L = np.asarray(L, float)
    if not np.all(np.isfinite(L)) or not np.max(np.linalg.eigvals(A - L @ C).real) < 0:
        raise ConfigError("controller.process_noise, controller.measurement_noise: the Kalman gain does not "
                          "stabilise the estimator")
    return L, np.asarray(poles)


def separation_poles(A, B, C, K, L) -> np.ndarray:
    """The poles of plant ``(A, B, C)`` with the controller ``x_hat' = (A - B K - L C) x_hat + L y``,
    ``u = -K x_hat``, interconnected by python-control (``feedback``, positive: the controller's
    output already carries the minus sign)."""
    import control as ct

    plant = ct.ss(A, B, C, np.zeros((C.shape[0], B.shape[1])))
    ctrl = ct.ss(A - B @ K - L @ C, L, -K, np.zeros((K.shape[0], C.shape[0])))
    return np.asarray(ct.poles(ct.feedback(plant, ctrl, sign=1)))


class LQG(Controller):
    """``u = -K (x_hat - r e_x)`` with ``x_hat`` the Kalman-Bucy estimate from ``y = [x, theta]``."""

    name = "lqg"
    n_states = 4
    state_names = ("x_hat", "x_dot_hat", "theta_hat", "theta_dot_hat")

    def __init__(self, A, B, C, K, L, ref: int, measured: tuple[int, int], design: dict, linear: dict):
        self.A, self.B, self.C = (np.asarray(v, float) for v in (A, B, C))
        self.K, self.L = np.atleast_2d(np.asarray(K, float)), np.asarray(L, float)
        self.design, self._linear = design, linear
        self._params = (float(ref), *self.K.ravel(), *self.A.ravel(), *self.B.ravel(), *self.L.ravel(),
                        *map(float, measured))

    def output(self, t, xc, y, r):
        return np.array([lqg_output(y, xc, r, self._params)[0]])

    def update(self, t, xc, y, r):
        return np.array(estimator_update(y, xc, r, self._params))

    def compiled_law(self):
        return CompiledLaw(lqg_output, self._params, update=estimator_update, vector=True)

    def describe(self):
        return {"name": self.name, "K": self.K.tolist(), "L": self.L.tolist(), **self.design}

    def linear_design(self):
        return dict(self._linear)
