"""Admittance control: the filter (6) tracked by the PD position loop (4)."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.base import ADMITTANCE, InteractionController, checked_space
from unified_ic.exceptions import DimensionError
from unified_ic.gains import InertiaShapedGains, PositionLoopGains, TargetImpedance
from unified_ic.kernels import admittance_force_into as _admittance_force_into
from unified_ic.kernels import admittance_point_into as _admittance_point_into
from unified_ic.kernels import switch_point_into as _switch_point_into
from unified_ic.spaces import PoseSpace, TaskSpace
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["AdmittanceController"]


class AdmittanceController(InteractionController):
    r"""Admittance causality: the measured force drives a virtual motion, tracked stiffly.

    .. math::
        M_d \ddot e_d + D_d \dot e_d + K_d e_d = F_{ext}, \qquad
        F = K_p (e_d - e) - K_v \dot e                                         \quad (4), (6)

    The filter keeps :math:`x_d` as a point of the task space and its velocity. Each sample
    forms :math:`(e_d, \dot e_d) = (x_d \ominus x_0, \dot x_d - \dot x_0)`, commands the
    position loop's force, advances (6) over one sample with :math:`F_{ext}` held, and places
    :math:`x_d` again relative to where :math:`x_0` will be after the sample. With a fixed
    :math:`M_d` the advance is the exact zero-order-hold solution (one matrix exponential at
    construction); with ``target.inertia is None`` (:math:`M_d = \Lambda`, which varies with
    the posture) it is the trapezoidal rule with the :math:`\Lambda` of the sample. One call
    per sample (:func:`~unified_ic.kernels.admittance_point_into`, the recipe
    :func:`~unified_ic.kernels.admittance_sample` that the analysis evaluates too).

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
        self.space = checked_space(space, target.dimension)
        #: the packed position-loop and filter gains the kernels read
        self.loop_record = position_gains.loop_record
        self.filter_record = target.filter_record(self.dt)
        shape = (3, 4) if isinstance(self.space, PoseSpace) else (self.dimension,)
        self._position = np.zeros(shape)  # x_d, a point of the space
        self._velocity = np.zeros(self.dimension)  # dx_d
        self._no_blend = target.impedance_record  # not read with a weight of 0
        self.mode = ADMITTANCE
        self.duty_cycle = 1.0
        self._started = False

    @property
    def filter_position(self) -> FloatArray:
        """:math:`x_d`, a point of the task space (a copy)."""
        return self._position.copy()

    @property
    def filter_velocity(self) -> FloatArray:
        r""":math:`\dot x_d` (a copy)."""
        return self._velocity.copy()

    def filter_error(self, reference: TaskReference) -> tuple[FloatArray, FloatArray]:
        r""":math:`(e_d, \dot e_d)` relative to ``reference``."""
        return (
            self.space.difference(self._position, reference.position),
            self._velocity - reference.velocity,
        )

    def reset(self) -> None:
        """Restart the filter from the measured motion at the next sample."""
        self._started = False

    def start_at_motion(self, state: TaskState) -> None:
        r"""Set :math:`x_d = x`, :math:`\dot x_d = \dot x` (force :math:`-K_v \dot e` next)."""
        self._position[:] = state.position
        self._velocity[:] = state.velocity
        self._started = True

    def sample(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        impedance_record: FloatArray | None = None,
        weight: float = 0.0,
    ) -> FloatArray:
        r"""The position loop's force [N] of this sample, then the filter advances; with
        ``weight`` :math:`\alpha > 0`, :math:`(1 - \alpha) F + \alpha F_i` with the
        impedance force (3) of the law whose packed gains are ``impedance_record`` (a
        handover's sample before the switch back)."""
        force = np.empty(self.dimension)
        _admittance_point_into(
            state.position,
            state.velocity,
            self._position,
            self._velocity,
            reference.position,
            reference.velocity,
            reference.acceleration,
            measurement.wrench,
            state.inertia,
            self.loop_record,
            self.filter_record,
            self._no_blend if impedance_record is None else impedance_record,
            weight,
            self.dt,
            force,
        )
        return force

    def switch(
        self,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
        wrench_rate: FloatArray,
        impedance_record: FloatArray,
        inverse_inertia: FloatArray,
    ) -> FloatArray:
        r"""The first sample after a switch from the impedance law whose packed gains are
        ``impedance_record``: the reset :math:`S_{ai}` (11) continues that law's force and
        its rate (``wrench_rate`` :math:`\dot F_{ext}` is read with a fixed :math:`M_d`;
        ``inverse_inertia`` is the model's :math:`\Lambda^{-1}`), then this sample's
        admittance law, in one call (:func:`~unified_ic.kernels.switch_point_into`)."""
        force = np.empty(self.dimension)
        _switch_point_into(
            state.position,
            state.velocity,
            reference.position,
            reference.velocity,
            reference.acceleration,
            measurement.wrench,
            wrench_rate,
            state.inertia,
            inverse_inertia,
            impedance_record,
            self.loop_record,
            self.filter_record,
            self.dt,
            self._position,
            self._velocity,
            force,
        )
        self._started = True
        return force

    def hold_force(self, state: TaskState, reference: TaskReference) -> FloatArray:
        """The position loop's force (4) [N] at the filter's present state, which does not
        advance (what a handover holds at the switch back)."""
        force = np.empty(self.dimension)
        _admittance_force_into(
            state.position, state.velocity, self._position, self._velocity, reference.position,
            reference.velocity, state.inertia, self.loop_record, force,
        )  # fmt: skip
        return force

    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N]; then the filter advances one sample."""
        if not self._started:
            self.start_at_motion(state)
        return self.sample(state, reference, measurement)
