"""Linear model-predictive control of the cart-pendulum with the limits a rig has, solved by OSQP.

Every ``sample_time`` s (held in between, ZOH) the first input of

    min  sum_{k<N} (e_k' Q e_k + u_k' R u_k) + e_N' P e_N
    s.t. e_{k+1} = Phi e_k + Gamma u_k,  |u_k| <= u_max,  |x_k| <= x_max (k = 1..N),  e_0 = y - r e_x

on the ZOH sampling ``(Phi, Gamma)`` of the linear model ``controller.linear_model`` names ((4.1)
printed, or the recomputed Jacobian), ``e = x - r e_x`` (any cart position is an equilibrium), and
``P`` the discrete Riccati equation's solution (python-control's ``dlqr``): with no constraint active
the input is ``-K_dlqr e`` (the finite horizon with the infinite horizon's cost-to-go).

Condensed: ``e_k = Phi^k e_0 + sum_j Phi^(k-1-j) Gamma u_j``, so the QP is over ``u`` alone (``N``
variables), set up once and updated with ``e_0`` each sample. Where the track rows make it infeasible
(a state already past what the force can stop) the input bounds alone are solved, and the run goes on.

A QP per sample cannot run inside numba: the controller has no compiled form, and its runs go on the
scipy engine (noted on the console); its batches are single runs.
"""
from __future__ import annotations

import numpy as np

from pipeline.core.validation import ConfigError
from pipeline.model.controllers.base import Controller


def prediction(Phi, Gamma, N: int) -> tuple[np.ndarray, np.ndarray]:
    """``(S, T)``: the stacked states ``[e_1; ...; e_N] = S e_0 + T u``."""
    n, m = Gamma.shape
    S = np.zeros((N * n, n))
    T = np.zeros((N * n, N * m))
    powers = [np.eye(n)]
    for _ in range(N):
        powers.append(Phi @ powers[-1])
    for k in range(N):
        S[k * n:(k + 1) * n] = powers[k + 1]
        for j in range(k + 1):
            T[k * n:(k + 1) * n, j * m:(j + 1) * m] = powers[k - j] @ Gamma
    return S, T


class MPC(Controller):
    """The first input of the constrained QP (module docstring), held for ``sample_time``."""

    name = "mpc"

    def __init__(self, Phi, Gamma, Q, R, P, K, N: int, u_max: float, x_max: float, ref: int, sample_time: float,
                 tol: float, design: dict, linear: dict):
        import osqp
        import scipy.sparse as sp

        self.Phi, self.Gamma, self.K = Phi, Gamma, np.atleast_2d(K)
        self.N, self.u_max, self.x_max, self.ref, self.sample_time = N, u_max, x_max, ref, sample_time
        self.design, self._linear = design, linear
        n = Phi.shape[0]
        S, T = prediction(Phi, Gamma, N)
        Qbar = np.kron(np.eye(N), Q)
        Qbar[-n:, -n:] = P                                   # the terminal cost
        Rbar = np.kron(np.eye(N), np.atleast_2d(R))
        H = T.T @ Qbar @ T + Rbar
        self._H, self._F = 0.5 * (H + H.T), T.T @ Qbar @ S   # cost 1/2 u'H u + (F e0)' u
        self._S_x, self._T_x = S[ref::n], T[ref::n]          # the cart positions x_1..x_N
        A_in = sp.csc_matrix(np.vstack((np.eye(N), self._T_x)))
        self._solvers = []
        for rows in (A_in, sp.csc_matrix(np.eye(N))):        # with the track, and the input bounds alone
            s = osqp.OSQP()
            s.setup(P=sp.triu(sp.csc_matrix(self._H), format="csc"), q=np.zeros(N), A=rows,
                    l=-np.full(rows.shape[0], np.inf), u=np.full(rows.shape[0], np.inf), eps_abs=tol,
                    eps_rel=tol, eps_prim_inf=1e-9, eps_dual_inf=1e-9, polishing=False, max_iter=200000,
                    verbose=False)
            self._solvers.append(s)
        #: samples whose QP was solved without the track rows (infeasible with them), and unsolved ones
        self.relaxed = self.failed = 0

    def first_input(self, e0: np.ndarray, r: float) -> float:
        """The QP's first input for the error state ``e0`` and reference ``r``."""
        q = self._F @ e0
        ub = np.full(self.N, self.u_max)
        x_free = self._S_x @ e0 + r                          # the positions with u = 0
        bounds = [(np.concatenate((-ub, -self.x_max - x_free)), np.concatenate((ub, self.x_max - x_free))),
                  (-ub, ub)]
        for i, (s, (lo, hi)) in enumerate(zip(self._solvers, bounds)):
            s.update(q=q, l=lo, u=hi)
            res = s.solve(raise_error=False)   # an infeasible QP is a status here, not an exception
            if res.info.status_val in (1, 2):                # solved, solved inaccurate
                self.relaxed += i
                return float(np.clip(res.x[0], -self.u_max, self.u_max))
        self.failed += 1
        return float(np.clip(-(self.K @ e0)[0], -self.u_max, self.u_max))

    def output(self, t, xc, y, r):
        e0 = np.array(y, dtype=float)
        if e0.ndim != 1:
            raise TypeError("the MPC solves one QP per state: it does not broadcast over a batch")
        e0[self.ref] -= r
        return np.array([self.first_input(e0, r)])

    def describe(self):
        return {"name": self.name, **self.design}

    def linear_design(self):
        return dict(self._linear)


def build(A, B, Q, R, sample_time: float, N: int, u_max: float, x_max: float, ref: int, tol: float,
          design: dict, hint: str = "") -> MPC:
    """The MPC on ``(A, B)`` sampled at ``sample_time`` (ZOH), ``P``, ``K`` from ``dlqr``."""
    from pipeline.model.controllers.lqr import design_dlqr
    from pipeline.model.controllers.servo_lqr import _zoh

    Phi, Gamma = _zoh(A, B, sample_time)
    K, P = design_dlqr(Phi, Gamma, Q, R, "controller.Q, controller.R, controller.sample_time", hint=hint)
    if x_max <= 0 or u_max <= 0:  # pragma: no cover - the builder checks them positive
        raise ConfigError("controller.u_max, controller.x_max must be > 0")
    linear = {"design_model": design["linear_model"], "K_dlqr": K, "riccati_P": P, "Phi": Phi, "Gamma": Gamma,
              "poles_closed_discrete": np.linalg.eigvals(Phi - Gamma @ K)}
    return MPC(Phi, Gamma, Q, R, P, K, N, u_max, x_max, ref, sample_time, tol, design, linear)
