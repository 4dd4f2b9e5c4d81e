"""DC motor of the thesis (Alves 2018, sec. 3.2, Appendices A and C).

Armature circuit (3.31) ``Va = Ra ia + La dia/dt + e_m`` with back-EMF (3.33a)
``e_m = Kg omega``; rotor (3.32) ``tau = Jm domega/dt + Bm omega + TL`` with torque
(3.33b) ``tau = Kt ia``. Together, (3.34)-(3.36)::

    domega/dt = -(Bm/Jm) omega + (Kt/Jm) ia - TL/Jm
    dia/dt    = -(Kg/La) omega - (Ra/La) ia + Va/La

State ``[omega, ia]`` (rad/s at the motor shaft, A), input ``Va`` (V). As a plant
(``plant=dc_motor``) the load torque ``TL`` is zero unless the ``load_torque``
argument of :meth:`DCMotor.dynamics` says otherwise; outputs are speed and current.

The gearbox ratio ``Keng`` and the wheel diameter (Appendix A) belong to the
drive: :attr:`DCMotorParams.drive_ratio` ``= Keng / r`` converts cart speed (m/s)
to motor speed (rad/s) and motor torque (N m) to force at the wheel (N).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.core.validation import param_meta
from pipeline.model.plants.base import Plant, linear_compiled


@dataclass(frozen=True)
class DCMotorParams:
    """Motor and drive parameters; the defaults are the Appendix A (``Setup``) values."""

    Ra: float = field(default=34.2387, metadata=param_meta("armature resistance", "ohm", "positive"))
    La: float = field(default=0.0363, metadata=param_meta("armature inductance", "H", "positive"))
    Kg: float = field(default=0.0122, metadata=param_meta("back-EMF constant", "V s/rad", "nonnegative"))
    Kt: float = field(default=0.0122, metadata=param_meta("torque constant (Appendix A: Kt = Kg)", "N m/A", "positive"))
    Bm: float = field(default=9.6319e-7, metadata=param_meta("motor viscous friction", "N m s/rad", "nonnegative"))
    Jm: float = field(default=3.5428e-7, metadata=param_meta("rotor inertia", "kg m^2", "positive"))
    Keng: float = field(default=48.0, metadata=param_meta("gear ratio (motor turns per wheel turn)", "-", "positive"))
    wheel_diameter: float = field(default=6.8e-2, metadata=param_meta("wheel diameter", "m", "positive"))

    @property
    def wheel_radius(self) -> float:
        return 0.5 * self.wheel_diameter

    @property
    def drive_ratio(self) -> float:
        """``Keng / r`` (rad/m): motor rad/s per cart m/s, and N at the wheel per N m at the motor."""
        return self.Keng / self.wheel_radius


def state_matrices(p: DCMotorParams) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of (3.36) with ``TL = 0`` (Appendix C lines 7-8); ``B`` is the ``Va`` column."""
    A = np.array([[-p.Bm / p.Jm, p.Kt / p.Jm],
                  [-p.Kg / p.La, -p.Ra / p.La]])
    B = np.array([[0.0], [1.0 / p.La]])
    return A, B


def torque_output(p: DCMotorParams) -> np.ndarray:
    """``C = [0, Kt]``: the motor torque (3.33b) as an output (Appendix C line 9)."""
    return np.array([[0.0, p.Kt]])


def torque_integrator_system(p: DCMotorParams) -> tuple[np.ndarray, np.ndarray]:
    """The augmented system of Appendix C (lines 13-14): state ``[z, omega, ia]``.

    ``A1 = [[0, C], [0, A]]``, ``B1 = [0; B]``: ``dz/dt = C x = Kt ia`` integrates the
    torque; a reference enters the simulated loop as ``dz/dt = tau - tau_ref``.
    """
    A, B = state_matrices(p)
    A1 = np.block([[np.zeros((1, 1)), torque_output(p)], [np.zeros((2, 1)), A]])
    B1 = np.vstack((np.zeros((1, 1)), B))
    return A1, B1


def steady_state(p: DCMotorParams, Va: float, TL: float = 0.0) -> tuple[float, float]:
    """``(omega, ia)`` at rest of (3.36) under constant ``Va`` and ``TL`` (closed form).

    From ``0 = -Bm w + Kt i - TL`` and ``0 = -Kg w - Ra i + Va``:
    ``w = (Kt Va - Ra TL) / (Ra Bm + Kt Kg)``, ``i = (Bm Va + Kg TL) / (Ra Bm + Kt Kg)``.
    """
    den = p.Ra * p.Bm + p.Kt * p.Kg
    return (p.Kt * Va - p.Ra * TL) / den, (p.Bm * Va + p.Kg * TL) / den


class DCMotor(Plant):
    """(3.36) as a plant: voltage in, speed and current out."""

    name = "dc_motor"
    state_names = ("omega", "ia")
    input_names = ("Va",)
    output_names = ("omega", "ia")
    C = np.eye(2)

    def __init__(self, params: DCMotorParams):
        self.params = params
        self._A, self._B = state_matrices(params)
        self._b = self._B[:, 0].copy()

    def degeneracy(self):
        """State matrices (3.36) that overflowed (e.g. ``Kt / Jm`` with a tiny ``Jm``)."""
        if np.all(np.isfinite(self._A)) and np.all(np.isfinite(self._B)):
            return None
        return ("Ra", "La", "Kg", "Kt", "Bm", "Jm"), "the state matrices (3.36) overflow"

    def dynamics(self, t, x, u, load_torque: float = 0.0) -> np.ndarray:
        """(3.34)-(3.35): ``d[omega, ia]/dt`` under voltage ``u[0]`` and load torque ``TL``.

        One state only: ``float`` refuses a batch of runs, whose fixed-step RK4
        (:mod:`pipeline.sim.batch`) would be unstable on the ~-1e3 rad/s electrical pole.
        ``.dot``: the values of ``@``, at half its cost.
        """
        dx = self._A.dot(np.asarray(x, dtype=float)) + self._b * float(u[0])
        if load_torque:
            dx[0] -= load_torque / self.params.Jm
        return dx

    def compiled_plant(self):
        return linear_compiled(self._A, self._B)

    def jacobian(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        return self._A.copy(), self._B.copy()

    def torque(self, ia: float) -> float:
        """(3.33b) ``tau = Kt ia``."""
        return self.params.Kt * ia
