"""Admittance control: the filter (6) tracked by the PD position loop (4)."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.admittance_filter import AdmittanceFilter
from unified_ic.controllers.base import ADMITTANCE, InteractionController
from unified_ic.controllers.laws import (
    error_acceleration,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.gains import InertiaShapedGains, PositionLoopGains, TargetImpedance
from unified_ic.kernels import admittance_pose_sample_into as _admittance_pose_sample_into
from unified_ic.kernels import admittance_pose_step as _admittance_pose_step
from unified_ic.kernels import hybrid_pose_switch_into as _hybrid_pose_switch_into
from unified_ic.spaces import PoseSpace, TaskSpace
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["AdmittanceController"]


class AdmittanceController(InteractionController):
    r"""Admittance causality: the measured force drives a virtual motion, tracked stiffly.

    .. math::
        M_d \ddot e_d + D_d \dot e_d + K_d e_d = F_{ext}, \qquad
        F = K_p (e_d - e) - K_v \dot e

    At the first sample after :meth:`reset` the filter starts at the measured motion,
    :math:`x_d = x`, :math:`\dot x_d = \dot x`.

    Args:
        target: Desired impedance (2); ``inertia=None`` uses the model's task inertia.
        position_gains: :math:`K_p, K_v` of the position loop (4): fixed, or shaped by the
            model's task inertia.
        dt: Sampling period [s].
        space: Task space that forms the errors (default Euclidean).
    """

    def __init__(
        self,
        target: TargetImpedance,
        position_gains: PositionLoopGains | InertiaShapedGains,
        dt: float,
        space: TaskSpace | None = None,
    ) -> None:
        super().__init__(dt, target.dimension)
        if position_gains.dimension != target.dimension:
            raise DimensionError(
                "position_gains", (position_gains.dimension,), f"({target.dimension},)"
            )
        self.target = target
        self.position_gains = position_gains
        self.filter = AdmittanceFilter(target, dt, space)
        self.space = self.filter.space
        self.mode = ADMITTANCE
        self.duty_cycle = 1.0
        self._started = False
        # on a pose space with inertia-shaped gains and M_d = Lambda (the arm's default) one
        # compiled call does the filter error, the position loop and the filter's advance
        #: one compiled call per sample (a pose space, inertia-shaped gains, M_d = Lambda);
        #: False runs the same kernels step by step
        self.compiled_step = (
            isinstance(self.space, PoseSpace)
            and isinstance(position_gains, InertiaShapedGains)
            and target.inertia is None
        )

    def reset(self) -> None:
        """Restart the filter from the measured motion at the next sample."""
        self._started = False

    def start_at_motion(self, state: TaskState) -> None:
        r"""Set :math:`x_d = x`, :math:`\dot x_d = \dot x` (force :math:`-K_v \dot e` next)."""
        self.filter.set_state(state.position, state.velocity)
        self._started = True

    def start_at_force(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        force: FloatArray,
        force_rate: FloatArray,
        error: FloatArray | None = None,
        error_rate: FloatArray | None = None,
    ) -> None:
        r"""Apply the reset map :math:`S_{ai}` (11): continue ``force`` and ``force_rate``.

        ``error`` :math:`= x \ominus x_0` and ``error_rate`` :math:`= \dot x - \dot x_0`, if
        given, are the errors the caller has formed already on this controller's space."""
        if error is None:
            error = self.space.difference(state.position, reference.position)
        if error_rate is None:
            error_rate = state.velocity - reference.velocity
        error_accel = error_acceleration(
            force, measurement.wrench, state.inertia, reference.acceleration, state.inverse_inertia
        )
        gains = self.position_gains
        stiffness, damping = gains.matrices(state.inertia)
        desired_error, desired_error_rate = reset_admittance_state(
            error,
            error_rate,
            force,
            force_rate,
            error_accel,
            stiffness,
            damping,
            gains.stiffness_inverse(state.inertia, state.inverse_inertia),
        )
        self.filter.set_state(
            self.space.retract(reference.position, desired_error),
            reference.velocity + desired_error_rate,
        )
        self._started = True

    def switch_from_impedance(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        impedance: TargetImpedance,
    ) -> FloatArray:
        r"""The first sample after a switch from impedance control with ``impedance``
        (:math:`M_d = \Lambda`), in one compiled call
        (:func:`~unified_ic.kernels.hybrid_pose_switch_into`): the errors, the impedance force
        (3) and its rate, the reset map (11), and this sample of (4) and (6). Needs
        :attr:`compiled_step` and the model's :math:`\Lambda^{-1}` in ``state``."""
        gains = self.position_gains
        if not self.compiled_step or state.inverse_inertia is None:
            raise InvalidParameterError(
                "switch_from_impedance", type(self.space).__name__,
                "a pose space, inertia-shaped gains, M_d = Lambda and the model's inverse inertia",
            )  # fmt: skip
        assert isinstance(gains, InertiaShapedGains)
        self.filter.set_state(np.empty((3, 4)), np.empty(self.dimension))
        position, velocity = self.filter.state_arrays()
        force = np.empty(self.dimension)
        _hybrid_pose_switch_into(
            state.inertia,
            state.inverse_inertia,
            state.position,
            state.velocity,
            reference.position,
            reference.velocity,
            reference.acceleration,
            measurement.wrench,
            impedance.damping,
            impedance.stiffness,
            self.filter.trapezoid,
            gains.offset_gain,
            gains.rate_gain,
            self.dt,
            position,
            velocity,
            force,
        )
        self._started = True
        return force

    def force(self, state: TaskState, reference: TaskReference) -> FloatArray:
        """The position-loop force (4) [N] for the current filter state."""
        stiffness, damping = self.position_gains.matrices(state.inertia)
        error, error_rate = self.space.errors(state, reference)
        return position_loop_force(
            error,
            error_rate,
            self.filter.error(reference)[0],
            stiffness,
            damping,
        )

    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N]; then the filter advances one sample."""
        if self.compiled_step and self._started:  # the errors too, in the same call
            gains, flt, force = self.position_gains, self.filter, np.empty(self.dimension)
            assert isinstance(gains, InertiaShapedGains)
            position, velocity = flt.state_arrays()  # x_d and dx_d: updated in place
            _admittance_pose_sample_into(
                state.inertia,
                state.position,
                state.velocity,
                position,
                velocity,
                reference.position,
                reference.velocity,
                reference.acceleration,
                measurement.wrench,
                flt.trapezoid,
                self.target.stiffness,
                gains.offset_gain,
                gains.rate_gain,
                self.dt,
                force,
            )
            return force
        return self.step_from_errors(
            state, reference, measurement, *self.space.errors(state, reference)
        )

    def step_from_errors(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        error: FloatArray,
        error_rate: FloatArray,
    ) -> FloatArray:
        r""":meth:`step` for errors the caller has formed already: ``error``
        :math:`= x \ominus x_0` and ``error_rate`` :math:`= \dot x - \dot x_0` on this
        controller's space (the hybrid controller forms them once at a switch)."""
        if not self._started:
            self.start_at_motion(state)
        if self.compiled_step:  # the three steps below in one compiled call, same kernels
            gains, flt = self.position_gains, self.filter
            assert isinstance(gains, InertiaShapedGains)
            position, velocity = flt.state_arrays()  # x_d and dx_d: updated in place
            return _admittance_pose_step(
                state.inertia,
                position,
                velocity,
                reference.position,
                reference.velocity,
                reference.acceleration,
                error,
                error_rate,
                measurement.wrench,
                flt.trapezoid,
                self.target.stiffness,
                gains.offset_gain,
                gains.rate_gain,
                self.dt,
            )
        filter_error = self.filter.error(reference)
        stiffness, damping = self.position_gains.matrices(state.inertia)
        force = position_loop_force(error, error_rate, filter_error[0], stiffness, damping)
        self.filter.advance(measurement.wrench, reference, state.inertia, filter_error)
        return force
