"""State-feedback LQR, ``u = -K (x - x_ref)`` (2.14-2.17, 4.1-4.3, Appendix B)."""
from __future__ import annotations

import numpy as np

from pipeline.core.validation import ConfigError
from pipeline.model.controllers.base import CompiledLaw, Controller

#: a rank test's singular value below this fraction of the matrix's norm counts as zero
RANK_TOL = 1e-9
#: a Riccati solution whose residual exceeds this fraction of the equation's terms is not trusted
RESIDUAL_TOL = 1e-6


def _fmt(lam: complex) -> str:
    lam = complex(lam)
    return f"{lam.real:.4g}" if abs(lam.imag) < 1e-12 * max(1.0, abs(lam)) else f"{lam.real:.4g}{lam.imag:+.4g}j"


def diagnose(A, B, Q, discrete: bool = False) -> str | None:
    """Why an LQR problem has no stabilising Riccati solution, or None if the tests find no reason.

    That solution exists iff ``(A, B)`` is stabilisable (every mode with ``Re >= 0``,
    ``|z| >= 1`` discrete, can be moved by the input) and no mode on the stability
    boundary (``Re = 0``, ``|z| = 1``) is invisible to ``Q``: PBH rank tests, on the
    balanced model (the project's models span ten orders of magnitude, e.g. the motor's
    ``Kt`` next to ``Kt / Jm``).
    """
    A, B, Q = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, Q))
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        return "the design model (A, B) is not finite"
    if not np.any(B):
        return "not stabilisable: the input has no effect on the design model (B = 0)"
    import scipy.linalg  # here: a run that designs no LQR never imports it

    n = A.shape[0]
    Ab, (t, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Bb = B / t[:, None]
    Bb = Bb / np.maximum(np.linalg.norm(Bb, axis=0), 1e-300)
    Qb = Q * np.outer(t, t)
    Qb = Qb / max(np.linalg.norm(Qb, 2), 1e-300)
    scale = max(1.0, np.linalg.norm(Ab, 2))
    for lam in np.linalg.eigvals(Ab):
        on_boundary = abs(abs(lam) - 1.0) <= 1e-9 if discrete else abs(lam.real) <= 1e-9 * scale
        unstable = abs(lam) >= 1.0 - 1e-9 if discrete else lam.real >= -1e-9 * scale
        shifted = (Ab - lam * np.eye(n)) / scale
        if unstable and np.linalg.svd(np.hstack((shifted, Bb)), compute_uv=False)[-1] <= RANK_TOL:
            return (f"not stabilisable: the {'marginal' if on_boundary else 'unstable'} mode {_fmt(lam)} "
                    f"of the design model cannot be moved by the input")
        if on_boundary and np.linalg.svd(np.vstack((shifted, Qb)), compute_uv=False)[-1] <= RANK_TOL:
            return (f"not detectable: the mode {_fmt(lam)} on the stability boundary is not weighted by Q, "
                    f"so the Riccati equation has no stabilising solution (weight the states of that mode)")
    return None


def _refuse(keys: str, A, B, Q, discrete: bool, fallback: str, hint: str = ""):
    why = diagnose(A, B, Q, discrete) or fallback
    if hint and "not stabilisable" in why:
        why += f"; {hint}"
    raise ConfigError(f"{keys}: {why}")


def check_lqr_result(A, B, Q, R, K, P, discrete: bool = False) -> str | None:
    """Why a Riccati solution is not to be used -- ``K`` or ``P`` not finite, a residual that
    is not small (ill-conditioned weights), unstable closed-loop poles -- or None."""
    A, B, Q, R, K, P = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, Q, R, K, P))
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(P))):
        return "ill-conditioned: the Riccati solution is not finite"
    with np.errstate(all="ignore"):
        if discrete:
            G = R + B.T @ P @ B
            terms = [A.T @ P @ A, P, A.T @ P @ B @ np.linalg.solve(G, B.T @ P @ A), Q]
            res = terms[0] - terms[1] - terms[2] + terms[3]
        else:
            terms = [A.T @ P, P @ A, P @ B @ np.linalg.solve(R, B.T @ P), Q]
            res = terms[0] + terms[1] - terms[2] + terms[3]
        rel = np.linalg.norm(res) / max(sum(np.linalg.norm(t) for t in terms), 1e-300)
        poles = np.linalg.eigvals(A - B @ K)
    if not rel <= RESIDUAL_TOL:
        return (f"ill-conditioned: the Riccati solution leaves a relative residual {rel:.2g} "
                f"(weights spanning too many orders of magnitude?)")
    worst = np.max(np.abs(poles)) if discrete else np.max(poles.real)
    if not (worst < 1.0 if discrete else worst < 0.0):
        return (f"the LQR gain does not stabilise the design model (closed-loop pole "
                f"{_fmt(poles[np.argmax(np.abs(poles) if discrete else poles.real)])})")
    return None


def design_lqr(A, B, Q, R, keys: str = "controller.Q, controller.R", hint: str = ""
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(K, P, closed-loop poles)`` from python-control's ``lqr``.

    ``P`` solves the algebraic Riccati equation (2.17)
    ``A'P + PA - P B R^-1 B' P + Q = 0`` and ``K = R^-1 B' P``. A problem with no
    stabilising solution, a failed or inaccurate solve and an unstable result are
    :class:`ConfigError` naming ``keys`` (:func:`check_lqr_problem`, :func:`check_lqr_result`).
    """
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.any(B)):
        _refuse(keys, A, B, Q, False, "", hint)
    problem = tuple(np.atleast_2d(np.asarray(v, float)) for v in (A, B, Q, R))
    key = tuple((v.shape, v.tobytes()) for v in problem)
    if key not in _DESIGNS:
        import control as ct  # here, not at module level: a run that designs no LQR never imports it

        try:
            with np.errstate(all="ignore"):
                K, P, poles = ct.lqr(*problem)
        except Exception as exc:  # noqa: BLE001 - slycot/scipy: no or no accurate stabilising solution
            _refuse(keys, A, B, Q, False, f"ill-conditioned: the Riccati solver failed ({_first_line(exc)})", hint)
        bad = check_lqr_result(A, B, Q, R, K, P)
        if bad:
            _refuse(keys, A, B, Q, False, bad, hint)
        if len(_DESIGNS) >= _MAX_DESIGNS:
            _DESIGNS.clear()
        _DESIGNS[key] = (np.asarray(K), np.asarray(P), np.asarray(poles))
    return tuple(v.copy() for v in _DESIGNS[key])


#: the designs of this process by their problem's exact bytes: a report's bisections and regions build the
#: same loop's setup many times (each its own Riccati solve, the largest part of building it)
_DESIGNS: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
_MAX_DESIGNS = 512


def design_dlqr(Phi, Gamma, Q, R, keys: str, hint: str = "") -> tuple[np.ndarray, np.ndarray]:
    """``(K, P)`` of python-control's ``dlqr`` on a sampled model, with the checks of :func:`design_lqr`."""
    if not (np.all(np.isfinite(Phi)) and np.all(np.isfinite(Gamma)) and np.any(Gamma)):
        _refuse(keys, Phi, Gamma, Q, True, "", hint)
    import control as ct  # deferred, as in design_lqr

    try:
        with np.errstate(all="ignore"):
            K, P, _ = ct.dlqr(Phi, Gamma, Q, R)
    except Exception as exc:  # noqa: BLE001
        _refuse(keys, Phi, Gamma, Q, True, f"ill-conditioned: the discrete Riccati solver failed "
                                           f"({_first_line(exc)})", hint)
    bad = check_lqr_result(Phi, Gamma, Q, R, K, P, discrete=True)
    if bad:
        _refuse(keys, Phi, Gamma, Q, True, bad, hint)
    return np.asarray(K), np.asarray(P)


def _first_line(exc: Exception) -> str:
    text = str(exc).strip()
    return type(exc).__name__ + (f": {text.splitlines()[0]}" if text else "")


#: the largest gain :func:`state_feedback` takes: inputs x columns (the servo LQR's 2 x 5)
FEEDBACK_SHAPE = (2, 5)


def state_feedback(y, xc, r, p):
    """``u = -K e`` for the compiled engines, ``e = [y - r e_ref; xc]`` (the integral state only if
    ``K`` has a column for it): ``p = (m, columns of K, plant states, ref (-1: none), K row by row
    padded to FEEDBACK_SHAPE)``. The loops have constant bounds, so the compiler unrolls them and
    every index is a constant (a tuple indexed at run time is copied to memory first)."""
    m, nk, n, ref = int(p[0]), int(p[1]), int(p[2]), int(p[3])
    u0 = u1 = 0.0
    for i in range(2):
        if i < m:
            acc = 0.0
            for j in range(5):
                if j < nk:
                    e = y[j] - (r if j == ref else 0.0) if j < n else xc
                    acc += p[4 + 5 * i + j] * e
            if i == 0:
                u0 = -acc
            else:
                u1 = -acc
    return u0, u1


def feedback_params(K, n_plant: int, ref: int | None) -> tuple | None:
    """:func:`state_feedback`'s parameters; None for a gain larger than :data:`FEEDBACK_SHAPE`."""
    K = np.atleast_2d(np.asarray(K, dtype=float))
    if K.shape[0] > FEEDBACK_SHAPE[0] or K.shape[1] > FEEDBACK_SHAPE[1]:
        return None
    padded = np.zeros(FEEDBACK_SHAPE)
    padded[:K.shape[0], :K.shape[1]] = K
    return (K.shape[0], K.shape[1], n_plant, -1 if ref is None else ref, *padded.ravel())


class LQR(Controller):
    """``u = -K (y - r e_ref)``: the reference ``r`` shifts the commanded state only.

    ``y`` is one state (shape ``(n,)``) or a column per run (shape ``(n, N)``).
    """

    name = "lqr"

    def __init__(self, K, reference_index: int | None, design: dict, linear: dict | None = None):
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        self.reference_index = reference_index
        self.design = design
        self._linear = linear

    def output(self, t, xc, y, r):
        err = np.array(y, dtype=float)
        if self.reference_index is not None:
            err[self.reference_index] -= r
        return -self.K @ err

    def describe(self):
        return {"name": self.name, "K": self.K.tolist(), **self.design}

    def compiled_law(self):
        params = feedback_params(self.K, self.K.shape[1], self.reference_index)
        return None if params is None else CompiledLaw(state_feedback, params)

    def linear_design(self):
        return None if self._linear is None else dict(self._linear)
