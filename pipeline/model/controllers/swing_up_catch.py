"""Swing-up from hanging and catch on the thesis's cart: energy control after Åström & Furuta (2000)
on the pivot acceleration, reached through collocated partial feedback linearization, then the LQR.

- Swing (mode 0): the paper's pivot acceleration ``u_p = sat_{n g}(k (E - E0) sign(theta_dot cos theta))``
  (:func:`~pipeline.model.controllers.energy_swing_up.energy_control`, ``E`` normalized by ``m g l``, with
  ``omega0^2 = m g l / (J + m l^2)``). The paper's pendulum has ``theta_ddot = omega0^2 sin - (m l / J_p)
  u_p cos``, the thesis's (3.22b) ``theta_ddot = (m g l sin + m l cos x_ddot - Bp theta_dot) / (J + m l^2)``:
  the cart's acceleration is ``x_ddot = -u_p``. A centring term ``-k_x (x - r) - k_v x_dot`` is added, and
  the force that gives ``x_ddot`` is ``F = (x_ddot - f2) / g2`` ((3.30): collocated partial feedback
  linearization, ``g2 > 0`` everywhere).
- Catch (mode 1): ``u = -K (x - r e_x)`` with the angle wrapped to (-pi, pi], ``K`` the LQR of
  ``controller.Q``, ``controller.R`` on the recomputed Jacobian.
- The mode is the controller's one internal state ``m``: ``m' = gamma (1 - m)`` inside the catch box
  (``|theta| < catch_angle``, ``|theta_dot| < catch_rate``), ``m' = -gamma m`` outside the release box
  (``release_angle``, ``release_rate``, larger), ``m' = 0`` between: hysteresis. The law catches for
  ``m > 1/2``.
- The force is bounded in the law, ``|F| <= force_max`` (the engines' ``actuator.force_limit`` is not
  there yet).
"""
from __future__ import annotations

import math

import numpy as np

from pipeline.model.controllers.base import CompiledLaw, Controller
from pipeline.model.controllers.energy_swing_up import energy_control, pendulum_energy
from pipeline.model.plants.cart_pendulum import affine_terms

#: p's layout: K (4), force_max, n g, k, omega0, k_x, k_v, catch angle, catch rate, release angle, release
#: rate, gamma, then the model's 7 coefficients
P_MODEL = 15


def wrapped(theta):
    """``theta`` in (-pi, pi]."""
    return math.atan2(math.sin(theta), math.cos(theta))


def swing_catch_law(y, xc, r, p):
    """The force of the mode ``xc`` (module docstring), bounded by ``p[4]``."""
    th = wrapped(y[2])
    if xc > 0.5:
        u = -(p[0] * (y[0] - r) + p[1] * y[1] + p[2] * th + p[3] * y[3])
    else:
        u_p = energy_control(pendulum_energy(th, y[3], p[7]), 0.0, p[6], p[5], y[3], math.cos(th))
        xdd = -u_p - p[8] * (y[0] - r) - p[9] * y[1]
        f2, g2, _, _ = affine_terms(math.sin(y[2]), math.cos(y[2]), y[1], y[3], p[P_MODEL], p[P_MODEL + 1],
                                    p[P_MODEL + 2], p[P_MODEL + 3], p[P_MODEL + 4], p[P_MODEL + 5], p[P_MODEL + 6])
        u = (xdd - f2) / g2
    return max(-p[4], min(p[4], u)), 0.0


def catch_mode(y, xc, r, p):
    """``m'``: towards 1 inside the catch box, towards 0 outside the release box, held between."""
    th, w = abs(wrapped(y[2])), abs(y[3])
    if th < p[10] and w < p[11]:
        return p[14] * (1.0 - xc)
    if th > p[12] or w > p[13]:
        return -p[14] * xc
    return 0.0


class SwingUpCatch(Controller):
    name = "swing_up_catch"
    n_states = 1
    state_names = ("mode",)

    def __init__(self, model, K, settings: dict):
        self.model, self.K, self.settings = model, np.asarray(K, float).reshape(-1), dict(settings)
        alpha, beta, _, _, mgl = model.coefficients[:5]
        omega0 = math.sqrt(mgl / beta)
        s = settings
        self._params = (*self.K, s["force_max"], s["n"] * model.params.g, s["k"], omega0, s["k_x"], s["k_v"],
                        s["catch_angle"], s["catch_rate"], s["release_angle"], s["release_rate"], s["gamma"],
                        *model.coefficients)

    def output(self, t, xc, y, r):
        return np.array([swing_catch_law(y, float(xc[0]), r, self._params)[0]])

    def update(self, t, xc, y, r):
        return np.array([catch_mode(y, float(xc[0]), r, self._params)])

    def compiled_law(self):
        return CompiledLaw(swing_catch_law, self._params, update=catch_mode, model_at=P_MODEL)

    def describe(self):
        return {"name": self.name, "K": self.K.tolist(), **self.settings}
