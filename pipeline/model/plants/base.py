"""What every plant offers the rest of the pipeline.

A controller, an actuator and the simulator see a plant only through this
interface (names of states and inputs, ``dynamics``, ``jacobian``), so any
controller runs on any plant that provides what it needs.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CompiledPlant:
    """A plant's equations as the compiled engines run them (docs/extending.md), like a controller's
    :class:`~pipeline.model.controllers.base.CompiledLaw`.

    - ``derivative(x, u0, u1, p) -> tuple``: ``dx/dt``, one float per plant state. ``x`` holds the
      plant state in its first entries (indexable: an array in the single-run engine, a tuple in the
      batch kernel; read only ``x[0] .. x[n_states - 1]``), ``u0, u1`` the applied inputs (``u1 = 0.0``
      for a one-input plant), ``p``: :attr:`params` as a tuple. A plain module-level Python function
      of floats, calling module-level functions by name: the engines compile it (and them) with
      numba into one kernel per plant, law and actuator (:mod:`pipeline.sim.kernels`).
    - ``params``: the plant's numbers, flat.
    - ``n_states``: the length of the tuple ``derivative`` returns.
    """

    derivative: Callable
    params: tuple[float, ...]
    n_states: int

    def __post_init__(self):
        object.__setattr__(self, "params", tuple(float(v) for v in self.params))


def sin_cos(angle):
    """``(sin, cos)`` of one angle with :mod:`math` (a tenth of numpy's cost on a scalar,
    the same values), or of an array of angles (a batch of runs) with numpy."""
    if isinstance(angle, float):  # np.float64 too
        return math.sin(angle), math.cos(angle)
    return np.sin(angle), np.cos(angle)


class Plant:
    """Base of the plant models: ``x_dot = dynamics(t, x, u)``."""

    name: str = "plant"
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    #: state whose magnitude past ``fall_angle`` means the pendulum has fallen
    angle_state: str | None = None
    #: state that the reference signal commands (its column is ``<name>_ref``)
    reference_state: str | None = None
    #: the cart's position state (metres), which a recovered run must also bring to rest at its
    #: reference (pipeline.analysis.roa.recovered); None for plants without a cart
    cart_state: str | None = None
    #: velocity states a drive (wheel, motor) may turn with (``actuator.speed_state``)
    drive_speed_states: tuple[str, ...] = ()
    C: np.ndarray

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    def index(self, state: str) -> int:
        return self.state_names.index(state)

    def dynamics(self, t: float, x, u) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def jacobian(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def degeneracy(self) -> tuple[tuple[str, ...], str] | None:
        """``(parameter names, why)`` if the parameters give a model that cannot be integrated
        (a derived quantity overflowed, a singular mass matrix); None if it is usable."""
        return None

    def compiled_plant(self) -> CompiledPlant | None:
        """The equations for the compiled engines (:class:`CompiledPlant`); None: it has none, and
        its runs are integrated by scipy (single runs) or the numpy batch, with a note saying so."""
        return None

    def fall_margin(self, x, fall_angle: float) -> float:
        """Positive while ``|angle| < fall_angle``; its zero crossing is the fall."""
        if self.angle_state is None:
            return 1.0
        return fall_angle - abs(x[self.index(self.angle_state)])


#: a mass matrix whose determinant is below this fraction of the product of its diagonal
#: (1 / condition number, roughly) is singular to working precision: the accelerations
#: would be dominated by rounding (rtol 1e-7 leaves nothing at a condition number of 1e10)
MIN_RELATIVE_DET = 1e-10


def finite_and_positive(values: dict[str, float]) -> str | None:
    """The first of ``values`` (derived model quantities) that overflowed or vanished, as a phrase."""
    for name, v in values.items():
        if not math.isfinite(v):
            return f"the derived quantity {name} overflows ({v})"
        if not v > 0:
            return f"the derived quantity {name} underflows to {v:g}"
    return None


class LinearPlant(Plant):
    """``x_dot = A x + B u`` in deviation variables (2.1), standing in for a nonlinear plant.

    Carries the names of the plant it approximates so its trajectory has the same columns.
    """

    def __init__(self, like: Plant, A, B, label: str):
        self.A = np.asarray(A, dtype=float)
        self.B = np.asarray(B, dtype=float).reshape(self.A.shape[0], -1)
        self.name = f"{like.name}_linear_{label}"
        self.label = label
        self.state_names, self.input_names = like.state_names, like.input_names
        self.output_names, self.C = like.output_names, like.C
        self.angle_state, self.reference_state = like.angle_state, like.reference_state
        self.cart_state = like.cart_state
        self.drive_speed_states = like.drive_speed_states
        self.params = getattr(like, "params", None)

    def dynamics(self, t, x, u) -> np.ndarray:
        return self.A @ np.asarray(x, dtype=float) + self.B @ np.atleast_1d(u)

    def jacobian(self, x0=None, u0=None):
        return self.A.copy(), self.B.copy()

    def compiled_plant(self):
        return linear_compiled(self.A, self.B)


def _linear_row(x, u0, u1, p, i, n, m):
    """Row ``i`` of ``A x + B u`` (2.1); ``p`` holds A (n x n) then B (n x m), row by row."""
    acc = 0.0
    for j in range(n):
        acc += p[i * n + j] * x[j]
    acc += p[n * n + i * m] * u0
    if m > 1:
        acc += p[n * n + i * m + 1] * u1
    return acc


def linear_derivative2(x, u0, u1, p):
    """``x_dot = A x + B u`` (2.1) of two states (the DC motor (3.36)), one or two inputs."""
    m = (len(p) - 4) // 2
    return _linear_row(x, u0, u1, p, 0, 2, m), _linear_row(x, u0, u1, p, 1, 2, m)


def linear_derivative4(x, u0, u1, p):
    """``x_dot = A x + B u`` (2.1) of four states (the linearized pendulums), one or two inputs."""
    m = (len(p) - 16) // 4
    return (_linear_row(x, u0, u1, p, 0, 4, m), _linear_row(x, u0, u1, p, 1, 4, m),
            _linear_row(x, u0, u1, p, 2, 4, m), _linear_row(x, u0, u1, p, 3, 4, m))


#: the linear plants' compiled equations by number of states (a tuple's length is fixed when compiled)
LINEAR_DERIVATIVES = {2: linear_derivative2, 4: linear_derivative4}


def linear_compiled(A, B) -> CompiledPlant | None:
    """:class:`CompiledPlant` of ``x_dot = A x + B u``: A and B flat, row by row (None: a size the
    engines have no function for, or more than two inputs)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n = A.shape[0]
    B = B.reshape(n, -1)
    if n not in LINEAR_DERIVATIVES or B.shape[1] > 2:
        return None
    return CompiledPlant(LINEAR_DERIVATIVES[n], (*A.ravel(), *B.ravel()), n)
