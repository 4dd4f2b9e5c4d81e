"""Linear model-predictive control of the cart-pendulum with the limits a rig has, solved by OSQP.

Every ``sample_time`` s (held in between, ZOH) the first input of

    min  sum_{k<N} (e_k' Q e_k + u_k' R u_k) + e_N' P e_N
    s.t. e_{k+1} = Phi e_k + Gamma u_k,  |u_k| <= u_max,  |x_k| <= x_max (k = 1..N),  e_0 = y - r e_x
         [driving a DC motor, ``controller.va_max`` set:]  |a u_k + b v_k| <= va_max (k = 0..N-1)

on the ZOH sampling ``(Phi, Gamma)`` of the linear model ``controller.linear_model`` names ((4.1)
printed, or the recomputed Jacobian), ``e = x - r e_x`` (any cart position is an equilibrium), and
``P`` the discrete Riccati equation's solution (python-control's ``dlqr``): with no constraint active
the input is ``-K_dlqr e`` (the finite horizon with the infinite horizon's cost-to-go).

The armature-voltage rows (:func:`armature_voltage`) bound the voltage the force asks of the motor
that delivers it, ``Va = (Ra / (n Kt)) F + Kg n x_dot`` ((3.31) with ``L_a di_a/dt`` left out, the
drive ``F = n Kt ia``, ``omega = n x_dot``), on the predicted cart speeds ``v_k``: moving, the back-EMF
leaves less force than the stall force ``u_max`` stands for. The motor's own loop (its LQR of
Appendix C, the clip at ``actuator.v_max``) still acts: the rows shape the command, they do not
replace the clip.

Condensed: ``e_k = Phi^k e_0 + sum_j Phi^(k-1-j) Gamma u_j``, so the QP is over ``u`` alone (``N``
variables), set up once and updated with ``e_0`` each sample. Where the track rows make it infeasible
(a state already past what the force can stop) the input (and voltage) bounds alone are solved, and where
those are too, the input bounds alone; the run goes on.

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


def armature_voltage(Ra: float, Kt: float, Kg: float, n: float) -> tuple[float, float]:
    """``(a, b)`` of the quasi-static armature voltage ``Va = a F + b x_dot`` ((3.31) at constant current:
    ``Va = Ra ia + Kg omega``, with ``ia = F / (n Kt)`` (3.33b through the drive) and ``omega = n x_dot``)."""
    return Ra / (n * Kt), Kg * n


class MPC(Controller):
    """The first input of the constrained QP (module docstring), held for ``sample_time``."""

    name = "mpc"

    def __init__(self, Phi, Gamma, Q, R, P, K, N: int, u_max: float, x_max: float, ref: int, sample_time: float,
                 tol: float, design: dict, linear: dict, voltage: tuple | None = None):
        """``voltage``: ``(a, b, speed index, va_max)`` of the armature-voltage rows, or None."""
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
        self.voltage = voltage
        rows_u, rows_v = [np.eye(N)], []
        if voltage is not None:                              # Va_k = a u_k + b v_k, v_0 measured
            a, b, iv, _ = voltage
            Sv, Tv = np.zeros((N, n)), np.zeros((N, N))
            Sv[0, iv] = 1.0
            Sv[1:], Tv[1:] = S[iv::n][:N - 1], T[iv::n][:N - 1]
            self._Sv_b = b * Sv
            rows_v = [a * np.eye(N) + b * Tv]
        # with the track, without it, and (with voltage rows) the input bounds alone
        self._layouts = [(True, True), (False, True)] + ([(False, False)] if voltage is not None else [])
        self._solvers = []
        for track, volts in self._layouts:
            rows = sp.csc_matrix(np.vstack(rows_u + ([self._T_x] if track else []) + (rows_v if volts else [])))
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
        if self.voltage is not None:
            vb, v_free = np.full(self.N, self.voltage[3]), self._Sv_b @ e0   # b v_k with u = 0
        for i, (s, (track, volts)) in enumerate(zip(self._solvers, self._layouts)):
            lo, hi = [-ub], [ub]
            if track:
                lo.append(-self.x_max - x_free)
                hi.append(self.x_max - x_free)
            if volts and self.voltage is not None:
                lo.append(-vb - v_free)
                hi.append(vb - v_free)
            s.update(q=q, l=np.concatenate(lo), u=np.concatenate(hi))
            res = s.solve(raise_error=False)   # an infeasible QP is a status here, not an exception
            if res.info.status_val in (1, 2):                # solved, solved inaccurate
                self.relaxed += i > 0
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
          design: dict, hint: str = "", voltage: tuple | None = None) -> MPC:
    """The MPC on ``(A, B)`` sampled at ``sample_time`` (ZOH), ``P``, ``K`` from ``dlqr``; ``voltage``
    as :class:`MPC`'s."""
    from pipeline.model.controllers.lqr import design_dlqr
    from pipeline.model.controllers.servo_lqr import _zoh

    Phi, Gamma = _zoh(A, B, sample_time)
    K, P = design_dlqr(Phi, Gamma, Q, R, "controller.Q, controller.R, controller.sample_time", hint=hint)
    if x_max <= 0 or u_max <= 0:  # pragma: no cover - the builder checks them positive
        raise ConfigError("controller.u_max, controller.x_max must be > 0")
    linear = {"design_model": design["linear_model"], "K_dlqr": K, "riccati_P": P, "Phi": Phi, "Gamma": Gamma,
              "poles_closed_discrete": np.linalg.eigvals(Phi - Gamma @ K)}
    return MPC(Phi, Gamma, Q, R, P, K, N, u_max, x_max, ref, sample_time, tol, design, linear, voltage)
