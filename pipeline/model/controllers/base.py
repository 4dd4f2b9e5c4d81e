"""What a controller offers the simulator.

A controller maps the *measured* state ``y`` (true state plus any measurement
noise), its own internal state ``xc`` and the reference ``r`` to the plant input.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CompiledLaw:
    """A controller's law as the compiled engines run it (docs/extending.md).

    The functions are plain module-level Python functions of floats, which the engines compile
    with numba (anything they call must be a module-level function of the same kind, called by its
    name, or already jitted); each engine builds one kernel per distinct law, so the law is inlined
    into the integrator and cached on disk like the built-in ones:

    - ``output(y, xc, r, p) -> (u0, u1)``: the command, one value per plant input (a one-input
      plant reads ``u0``; return ``0.0`` for ``u1``). ``y``: the measured plant state (indexable;
      an array in the single-run engine, a tuple in the batch kernel), ``xc``: the controller's
      internal state (a float, ``0.0`` without one), ``r``: the reference, ``p``: :attr:`params`
      (the same numbers on both engines: an array in one, a tuple in the other);
    - ``margin(y, p) -> float``: a value whose zero crossing means the law is undefined (the run
      ends ``singular``), or None;
    - ``update(y, xc, r, p) -> float``: ``d xc / dt`` of a controller with one internal state, or None;
    - ``vector``: True for a controller with several internal states (``n_states > 1``): ``xc`` is then
      all of them (indexable, an array view in the single-run engine) and ``update`` returns a tuple of
      their derivatives, one per state (the batch kernel hands ``xc`` as a tuple: index it, do not
      use array operations on it);
    - ``model_at``: for a law built on a model of the plant, where in ``params`` that model's
      parameters start (the plant's ``compiled_plant().params``, in order); where they are the
      simulated plant's and nothing is measured with noise, the batch kernel hands the law the
      plant's own numbers, and the compiler computes the terms both evaluate once. None: no model.
    """

    output: Callable
    params: tuple[float, ...]
    margin: Callable | None = None
    update: Callable | None = None
    model_at: int | None = None
    vector: bool = False

    def __post_init__(self):
        object.__setattr__(self, "params", tuple(float(v) for v in self.params))


class Controller:
    name = "controller"
    #: number of internal (integrator) states integrated with the plant
    n_states = 0
    #: None: continuous-time law; a number: evaluated every ``sample_time`` s and held (ZOH)
    sample_time: float | None = None

    def output(self, t: float, xc: np.ndarray, y: np.ndarray, r: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def update(self, t: float, xc: np.ndarray, y: np.ndarray, r: float) -> np.ndarray:
        return np.zeros(self.n_states)

    def singularity_margin(self, y: np.ndarray) -> float | None:
        """A value whose zero crossing means the law is undefined (None: never)."""
        return None

    def describe(self) -> dict:
        """Gains and settings, for metrics and the report."""
        return {"name": self.name}

    def compiled_law(self) -> CompiledLaw | None:
        """The law for the compiled engines (:class:`CompiledLaw`); None: it has none, and its runs
        are integrated by scipy (single runs) or the numpy batch, with a note saying so."""
        return None

    def linear_design(self) -> dict | None:
        """A linear design's numbers for ``linearization.json`` (``K``, poles, ...); None: none."""
        return None


class OpenLoop(Controller):
    """``controller=none``: no feedback; the plant sees only ``signals.input``."""

    name = "none"

    def __init__(self, n_inputs: int):
        self._zero = np.zeros(n_inputs)

    def output(self, t, xc, y, r):
        return self._zero

    def compiled_law(self):
        return CompiledLaw(no_output, (0.0,))


def no_output(y, xc, r, p):
    """Open loop: no command."""
    return 0.0, 0.0
