"""Impedance control, eq. (3), in task-space error coordinates."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.base import IMPEDANCE, InteractionController, checked_space
from unified_ic.gains import TargetImpedance
from unified_ic.kernels import impedance_point_into as _impedance_point_into
from unified_ic.spaces import TaskSpace
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["ImpedanceController"]


class ImpedanceController(InteractionController):
    r"""Impedance causality: a static law from the measured motion (and force) to the force.

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    With :math:`M_d = \Lambda` (``target.inertia is None``) the measured force drops out, and
    the law is :math:`\Lambda \ddot x_0 - D_d \dot e - K_d e`. Each sample is one call of the
    law's one implementation (:func:`~unified_ic.kernels.impedance_point_into`, which forms
    the errors on the task space and evaluates :func:`~unified_ic.kernels.impedance_force`;
    the analysis evaluates the same function).

    Args:
        target: Desired impedance (2).
        dt: Sampling period [s].
        space: Task space that forms the errors (default Euclidean).
    """

    def __init__(self, target: TargetImpedance, dt: float, space: TaskSpace | None = None) -> None:
        super().__init__(dt, target.dimension)
        self.target = target
        self.space = checked_space(space, target.dimension)
        self.record = target.impedance_record  #: the packed gains the kernel reads
        self._no_force = np.zeros(self.dimension)
        self.mode = IMPEDANCE
        self.duty_cycle = 0.0

    def reset(self) -> None:
        """The law is static: nothing to forget."""

    def force(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        held: FloatArray | None = None,
        weight: float = 1.0,
    ) -> FloatArray:
        r"""The impedance force (3) [N] for this sample; with ``weight`` :math:`\alpha < 1`,
        :math:`\alpha F + (1 - \alpha)` ``held`` (a handover's sample)."""
        force = np.empty(self.dimension)
        _impedance_point_into(
            state.position,
            state.velocity,
            reference.position,
            reference.velocity,
            reference.acceleration,
            measurement.wrench,
            state.inertia,
            self.record,
            self._no_force if held is None else held,
            weight,
            force,
        )
        return force

    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N]."""
        return self.force(state, reference, measurement)
