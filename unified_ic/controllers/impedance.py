"""Impedance control, eq. (3), in task-space error coordinates."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.base import IMPEDANCE, InteractionController
from unified_ic.controllers.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
)
from unified_ic.gains import TargetImpedance
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["ImpedanceController"]


class ImpedanceController(InteractionController):
    r"""Impedance causality: a static law from the measured motion (and force) to the force.

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    With :math:`M_d = \Lambda` (``target.inertia is None``, or equal to the model's inertia as
    in the paper's case study, :math:`M_d = \hat m`) the measured force drops out.

    Args:
        target: Desired impedance (2).
        dt: Sampling period [s].
    """

    def __init__(self, target: TargetImpedance, dt: float) -> None:
        super().__init__(dt, target.dimension)
        self.target = target
        self._inverse_inertia = None if target.inertia is None else np.linalg.inv(target.inertia)
        self.mode = IMPEDANCE
        self.duty_cycle = 0.0

    def reset(self) -> None:
        """The law is static: nothing to forget."""

    def inertia_ratio(self, task_inertia: FloatArray) -> FloatArray:
        r""":math:`\Lambda M_d^{-1}` for the model inertia ``task_inertia``."""
        if self._inverse_inertia is None:
            return np.eye(self.dimension)
        return task_inertia @ self._inverse_inertia

    def force(
        self, state: TaskState, reference: TaskReference, measurement: WrenchMeasurement
    ) -> FloatArray:
        """The impedance force (3) [N] for this sample."""
        return impedance_force(
            state.position - reference.position,
            state.velocity - reference.velocity,
            measurement.wrench,
            self.inertia_ratio(state.inertia),
            state.inertia,
            reference.acceleration,
            self.target.damping,
            self.target.stiffness,
        )

    def force_rate(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        force: FloatArray,
        wrench_rate: FloatArray,
    ) -> FloatArray:
        """Derivative [N/s] of the impedance force along the motion (model-predicted)."""
        error_accel = error_acceleration(
            force, measurement.wrench, state.inertia, reference.acceleration
        )
        return impedance_force_rate(
            state.velocity - reference.velocity,
            error_accel,
            wrench_rate,
            self.inertia_ratio(state.inertia),
            self.target.damping,
            self.target.stiffness,
        )

    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N]."""
        return self.force(state, reference, measurement)
