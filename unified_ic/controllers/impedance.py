"""Impedance control, eq. (3), in task-space error coordinates."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.base import IMPEDANCE, InteractionController
from unified_ic.controllers.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
)
from unified_ic.exceptions import DimensionError
from unified_ic.gains import TargetImpedance
from unified_ic.kernels import impedance_pose_force_into as _impedance_pose_force_into
from unified_ic.spaces import EuclideanSpace, PoseSpace, TaskSpace
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["ImpedanceController"]


class ImpedanceController(InteractionController):
    r"""Impedance causality: a static law from the measured motion (and force) to the force.

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    With :math:`M_d = \Lambda` (``target.inertia is None``, or equal to the model's inertia as
    in the paper's case study, :math:`M_d = \hat m`) the measured force drops out, and the
    law is :math:`\Lambda \ddot x_0 - D_d \dot e - K_d e` (the one implementation of (3) is
    :func:`~unified_ic.kernels.impedance_force`, which :mod:`~unified_ic.controllers.laws` and
    the analysis call too).

    Args:
        target: Desired impedance (2).
        dt: Sampling period [s].
        space: Task space that forms the errors (default Euclidean).
    """

    def __init__(self, target: TargetImpedance, dt: float, space: TaskSpace | None = None) -> None:
        super().__init__(dt, target.dimension)
        self.target = target
        self.space = space if space is not None else EuclideanSpace(target.dimension)
        if self.space.dimension != target.dimension:
            raise DimensionError("space", (self.space.dimension,), f"({target.dimension},)")
        self._inverse_inertia = None if target.inertia is None else np.linalg.inv(target.inertia)
        self._identity = np.eye(self.dimension)
        # on a pose space with M_d = Lambda (the arm's default) one compiled call forms the
        # errors and evaluates the law
        #: one compiled call per sample, errors included (a pose space and M_d = Lambda)
        self.compiled_pose_force = isinstance(self.space, PoseSpace) and target.inertia is None
        self.mode = IMPEDANCE
        self.duty_cycle = 0.0

    def reset(self) -> None:
        """The law is static: nothing to forget."""

    def inertia_ratio(self, task_inertia: FloatArray) -> FloatArray:
        r""":math:`\Lambda M_d^{-1}` for the model inertia ``task_inertia``."""
        ratio = self._ratio(task_inertia)
        return self._identity.copy() if ratio is None else ratio

    def _ratio(self, task_inertia: FloatArray) -> FloatArray | None:
        r""":math:`\Lambda M_d^{-1}` for the laws, ``None`` for :math:`M_d = \Lambda`."""
        return None if self._inverse_inertia is None else task_inertia @ self._inverse_inertia

    def force(
        self, state: TaskState, reference: TaskReference, measurement: WrenchMeasurement
    ) -> FloatArray:
        """The impedance force (3) [N] for this sample."""
        if self.compiled_pose_force:
            target, force = self.target, np.empty(self.dimension)
            _impedance_pose_force_into(
                state.inertia,
                state.position,
                state.velocity,
                reference.position,
                reference.velocity,
                reference.acceleration,
                target.damping,
                target.stiffness,
                force,
            )
            return force
        return self.force_from_errors(
            state, reference, measurement, *self.space.errors(state, reference)
        )

    def force_from_errors(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        error: FloatArray,
        error_rate: FloatArray,
    ) -> FloatArray:
        r"""The impedance force (3) [N] for errors the caller has formed already:
        ``error`` :math:`= x \ominus x_0` and ``error_rate`` :math:`= \dot x - \dot x_0` on
        this controller's space (the hybrid controller forms them once at a switch)."""
        # M_d = Lambda (no ratio): (3) reads no measured force
        return impedance_force(
            error,
            error_rate,
            measurement.wrench,
            self._ratio(state.inertia),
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
        error_rate: FloatArray | None = None,
    ) -> FloatArray:
        r"""Derivative [N/s] of the impedance force along the motion (model-predicted);
        ``error_rate`` is :math:`\dot x - \dot x_0` if the caller has it already."""
        error_accel = error_acceleration(
            force, measurement.wrench, state.inertia, reference.acceleration, state.inverse_inertia
        )
        return impedance_force_rate(
            state.velocity - reference.velocity if error_rate is None else error_rate,
            error_accel,
            wrench_rate,
            self._ratio(state.inertia),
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
