"""Jacobian linearization (2.1-2.3): analytic (each plant's ``jacobian``) and numeric.

The numeric one wraps the plant's equations in a python-control ``nlsys`` and calls
``control.linearize``; :func:`finite_difference` is an independent check.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pipeline.model.plants.base import Plant

if TYPE_CHECKING:  # python-control is imported by the functions that use it
    import control as ct


def as_nlsys(plant: Plant, name: str | None = None) -> ct.NonlinearIOSystem:
    """The plant's equations as a python-control ``nlsys`` (outputs ``y = C x``)."""
    import control as ct

    return ct.nlsys(
        lambda t, x, u, params: plant.dynamics(t, x, np.atleast_1d(u)),
        lambda t, x, u, params: plant.C @ x,
        states=list(plant.state_names), inputs=list(plant.input_names),
        outputs=list(plant.output_names), name=name or plant.name)


def numeric(plant: Plant, x0=None, u0=None) -> ct.StateSpace:
    """``control.linearize`` of :func:`as_nlsys` at ``(x0, u0)`` (default: the origin)."""
    x0 = np.zeros(plant.n_states) if x0 is None else np.asarray(x0, float)
    u0 = np.zeros(plant.n_inputs) if u0 is None else np.asarray(u0, float)
    import control as ct

    return ct.linearize(as_nlsys(plant), x0, u0)


def analytic(plant: Plant, x0=None, u0=None) -> ct.StateSpace:
    """``StateSpace(A, B, C, 0)`` from the plant's hand-derived Jacobian."""
    A, B = plant.jacobian(x0, u0)
    import control as ct

    return ct.ss(A, B, plant.C, np.zeros((plant.C.shape[0], B.shape[1])))


def finite_difference(f, x0, u0, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of ``f(x, u)`` -- independent of python-control and of the algebra."""
    x0, u0 = np.asarray(x0, float), np.asarray(u0, float)
    n, m = x0.size, u0.size
    A = np.column_stack([(f(x0 + e, u0) - f(x0 - e, u0)) / (2 * eps) for e in np.eye(n) * eps])
    B = np.column_stack([(f(x0, u0 + e) - f(x0, u0 - e)) / (2 * eps) for e in np.eye(m) * eps])
    return A, B


def closed_loop_poles(setup, eps: float = 1e-6) -> np.ndarray:
    """Eigenvalues of the closed loop (plant + actuator + controller) linearized at the origin.

    Differentiates the very right-hand side the simulator integrates (with the
    reference, inputs and noise set to zero), so it holds for any controller.
    """
    from dataclasses import replace

    from pipeline.model.signals import Signal
    from pipeline.sim.simulate import ClosedLoop

    loop = ClosedLoop(replace(setup, noise={}, reference=Signal(), input=Signal()))
    n = loop.np_ + loop.na + loop.nc
    if setup.controller.sample_time or setup.delay is not None:
        raise ValueError("closed_loop_poles is for continuous-time controllers without a delay")
    piece = loop.piece(0.0)
    f = lambda z, _u: loop.rhs(0.0, z, piece, None)  # noqa: E731
    A, _ = finite_difference(f, np.zeros(n), np.zeros(1), eps)
    return np.linalg.eigvals(A)
