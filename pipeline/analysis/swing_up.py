"""How many swings the energy control of Åström & Furuta (2000) needs, against the bound ``n g``
on the pivot acceleration (:mod:`pipeline.model.controllers.energy_swing_up`).

The paper's result, checked here: from hanging at rest, one swing suffices when ``n >= 4/3``.
Why 4/3 (docs/swing-up.md): with ``u = -n g sign(theta_dot cos(theta))`` the energy grows by
``n |sin(theta)|`` per quarter turn, and in the quarter before the upright the kinetic energy
``-1 + 2n - n sin(theta) - cos(theta)`` stays positive iff ``2n - 1 >= sqrt(n^2 + 1)``, i.e. ``n >= 4/3``.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from pipeline.core.validation import choice
from pipeline.model.controllers.energy_swing_up import energy_control, pendulum_energy, pivot_pendulum_acceleration

#: scipy solve_ivp's methods (``method`` of conf/report/swing_up.yaml)
METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")


def swings(n: float, s: Mapping) -> int | None:
    """Swings (1 + reversals of theta_dot) from hanging at rest until the upright energy is reached,
    with ``u_max = n g``; None when it is not reached within ``s['t_max']``."""
    g, l = s["g"], s["l"]
    omega0, ml_over_J, u_max = math.sqrt(g / l), 1.0 / l, n * g   # a point mass: J_p = m l^2

    def rhs(t, y):
        th, w = y
        u = energy_control(pendulum_energy(th, w, omega0), 0.0, s["k"], u_max, w, math.cos(th))
        return [w, pivot_pendulum_acceleration(th, u, omega0, ml_over_J)]

    def reached(t, y):
        return pendulum_energy(y[0], y[1], omega0) + s["reach_below"]
    reached.terminal, reached.direction = True, 1

    def reversal(t, y):
        return y[1]

    method = choice("conf/report/swing_up.yaml: method", s["method"], METHODS)
    sol = solve_ivp(rhs, (0.0, s["t_max"]), [math.pi, 0.0], method=method, events=(reached, reversal),
                    rtol=s["rtol"], atol=s["atol"], max_step=s["max_step"])
    if not sol.t_events[0].size:
        return None
    return 1 + int(np.sum(sol.t_events[1] > 0.0))


def staircase(s: Mapping) -> pd.DataFrame:
    """Swings against n over ``s['n_grid']`` (start, stop, num)."""
    grid = np.linspace(*(s["n_grid"][k] for k in ("start", "stop")), s["n_grid"]["num"])
    return pd.DataFrame({"n": grid, "swings": [swings(float(n), s) for n in grid]})


def one_swing_boundary(s: Mapping) -> float:
    """The smallest n (to ``s['boundary']['tol']``) with one swing, by bisection in its bracket."""
    lo, hi = s["boundary"]["bracket"]
    if swings(hi, s) != 1 or swings(lo, s) == 1:
        raise ValueError(f"the one-swing boundary is not inside the bracket [{lo}, {hi}]")
    while hi - lo > s["boundary"]["tol"]:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if swings(mid, s) == 1 else (mid, hi)
    return 0.5 * (lo + hi)
