r"""The unified (hybrid) impedance/admittance controller of eq. (7)."""

from __future__ import annotations

import math

import numpy as np

from unified_ic.controllers.admittance import AdmittanceController
from unified_ic.controllers.base import ADMITTANCE, IMPEDANCE, InteractionController
from unified_ic.controllers.impedance import ImpedanceController
from unified_ic.controllers.schedules import ConstantDutyCycle, DutyCycleSchedule
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.gains import TargetImpedance
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, samples_in

__all__ = ["RESET_MAPS", "HybridController", "impedance_samples"]

#: Reset maps on an impedance -> admittance switch: ``"continuous"`` is the paper's
#: :math:`S_{ai}` (force and its derivative continuous); ``"position"`` is the naive
#: :math:`x_d = x, \dot x_d = \dot x` kept for comparison.
RESET_MAPS = ("continuous", "position")


def impedance_samples(n: float, samples_per_period: int) -> int:
    r"""Impedance samples at the start of a period of ``samples_per_period`` samples:
    :math:`\lfloor (1-n) N + 1/2 \rfloor`, halves rounding up (toward impedance)."""
    return math.floor((1.0 - n) * samples_per_period + 0.5 + 1e-9)


class HybridController(InteractionController):
    r"""Switch periodically between impedance and admittance causality, eq. (7).

    Each period of length :math:`\delta` starts at :math:`t_0 + k\delta` with impedance control
    for :math:`(1 - n)\delta`, then admittance control for :math:`n\delta`. On the switch to
    admittance the filter state is set by the reset map :math:`S_{ai}` (11), so that the
    commanded force and its derivative continue those of the impedance law; on the switch
    back the filter state is dropped (:math:`S_{ia} = [I\; 0]`, eq. (14)).

    Sampling: with :math:`N = \delta / \Delta t` samples per period (a whole number), the
    first :math:`N_i = \lfloor (1 - n) N + 1/2 \rfloor` samples of a period are impedance
    samples and the other :math:`N - N_i` admittance samples; ``n`` is read from the schedule
    once per period, at its first sample, and :attr:`duty_cycle` is the effective
    :math:`(N - N_i)/N`. The first admittance sample is the reset sample, whose force equals
    the impedance force by construction (that is what the reset is for), so an admittance
    phase of one sample acts like impedance control: with ``n = 0.5`` and ``delta = 2 dt``
    the hybrid *is* impedance control. (Resetting from the previous sample and advancing the
    filter instead makes every admittance sample count, but its sampled stability is farther
    from the paper's continuous analysis; see :mod:`unified_ic.analysis.sampled_system`.)
    With ``n = 1`` the filter is still reset at every period start, as in the analysis.

    The reset needs :math:`\dot F_{ext}`: taken from the measurement if it carries a rate,
    otherwise a backward difference of the measured force over one sample (0 if the
    controller did not see the previous sample, as at the first). (With
    :math:`M_d = \Lambda` its coefficient vanishes and the estimate does not matter.)

    On the pose space with :math:`M_d = \Lambda` and inertia-shaped gains (the arm's
    default) the switch sample is one compiled call
    (:func:`~unified_ic.kernels.hybrid_pose_switch_into`), which needs the model's
    :math:`\Lambda^{-1}` in the task state; elsewhere the NumPy laws of
    :mod:`unified_ic.controllers.laws` do it.

    Args:
        impedance: The impedance law used in impedance phases and for the reset.
        admittance: The admittance controller used in admittance phases.
        period: Switching period :math:`\delta` [s], a whole number of samples.
        schedule: Duty-cycle schedule, or a constant ``n`` in [0, 1].
        reset_map: One of :data:`RESET_MAPS`.
    """

    def __init__(
        self,
        impedance: ImpedanceController,
        admittance: AdmittanceController,
        period: float,
        schedule: DutyCycleSchedule | float,
        *,
        reset_map: str = "continuous",
    ) -> None:
        if abs(impedance.dt - admittance.dt) > 1e-12 * impedance.dt:
            raise InvalidParameterError(
                "admittance.dt", admittance.dt, f"the impedance controller's dt = {impedance.dt}"
            )
        if impedance.dimension != admittance.dimension:
            raise InvalidParameterError(
                "admittance.dimension",
                admittance.dimension,
                f"the impedance controller's dimension {impedance.dimension}",
            )
        if reset_map not in RESET_MAPS:
            raise UnknownNameError("reset map", reset_map, RESET_MAPS)
        if not _same_target(impedance.target, admittance.target):
            raise InvalidParameterError(
                "admittance.target", "a different target impedance",
                "the impedance controller's target (M_d, D_d, K_d): the reset map assumes one",
            )  # fmt: skip
        super().__init__(impedance.dt, impedance.dimension)
        self.impedance = impedance
        self.admittance = admittance
        self.samples_per_period = samples_in("delta", period, self.dt)
        self.period = self.samples_per_period * self.dt
        self.schedule = (
            schedule if isinstance(schedule, DutyCycleSchedule) else ConstantDutyCycle(schedule)
        )
        self.reset_map = reset_map
        # at a switch one error serves both laws when they form errors alike
        self._shared_space = impedance.space == admittance.space
        # on a pose space with M_d = Lambda and inertia-shaped gains (the arm's default) one
        # compiled call does the switch: errors, impedance force and rate, reset, first sample
        #: the switch in one call (AdmittanceController.switch_from_impedance)
        self.compiled_switch = (
            reset_map == "continuous"
            and self._shared_space
            and impedance.compiled_pose_force
            and admittance.compiled_step
        )
        self.reset()

    def reset(self) -> None:
        self.impedance.reset()
        self.admittance.reset()
        self.schedule.reset()
        self.mode = IMPEDANCE
        self.duty_cycle = float("nan")
        self.requested_duty_cycle = float("nan")
        self.switched = False
        self._start_time: float | None = None
        self._period_index = -1
        self._impedance_samples = self.samples_per_period
        self._previous_wrench: FloatArray | None = None
        self._previous_sample = -2  # the sample of _previous_wrench

    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N] for the sample at ``t`` [s]."""
        if self._start_time is None:
            self._start_time = t
        sample = round((t - self._start_time) / self.dt)
        period_index, phase = divmod(sample, self.samples_per_period)
        self.schedule.observe(t, state, measurement)
        if period_index != self._period_index:
            self._period_index = period_index
            requested = self.schedule.duty_cycle(t)
            if not 0.0 <= requested <= 1.0:  # also rejects nan
                raise InvalidParameterError(
                    "n", requested, f"0 <= n <= 1 from the schedule at t = {t:g} s"
                )
            self.requested_duty_cycle = requested
            self._impedance_samples = impedance_samples(requested, self.samples_per_period)
            self.duty_cycle = 1.0 - self._impedance_samples / self.samples_per_period

        wrench = measurement.wrench
        # the wrench of the previous sample, for the backward difference at a switch: kept
        # (copied) only where the next sample can be a switch, the last impedance sample of a
        # period or its last sample (the next period's n may be 1)
        previous = self._previous_wrench if self._previous_sample == sample - 1 else None
        if not self.compiled_switch and phase + 1 in (
            self._impedance_samples,
            self.samples_per_period,
        ):
            self._previous_wrench = np.array(wrench, dtype=float)
            self._previous_sample = sample
        impedance, admittance = self.impedance, self.admittance
        self.switched = False
        if phase < self._impedance_samples:
            self.mode = IMPEDANCE
            return impedance.step(t, state, reference, measurement)
        self.mode = ADMITTANCE
        if phase != self._impedance_samples:
            return admittance.step(t, state, reference, measurement)
        # the switch to admittance: the reset map, with the errors of this sample formed once
        # (e = x - x_0 on the space, de = V - V_0) for both laws
        self.switched = True
        if (
            self.compiled_switch
            and self.reset_map == "continuous"  # (the attribute may change after __init__)
            and state.inverse_inertia is not None
        ):
            return self._compiled_switch_sample(state, reference, measurement)
        error, error_rate = impedance.space.errors(state, reference)
        admittance_error = (
            error
            if self._shared_space
            else admittance.space.difference(state.position, reference.position)
        )
        if self.reset_map == "continuous":
            wrench_rate = measurement.rate
            if wrench_rate is None:  # backward difference (0 at the first sample)
                wrench_rate = (wrench - (wrench if previous is None else previous)) / self.dt
            force = impedance.force_from_errors(state, reference, measurement, error, error_rate)
            force_rate = impedance.force_rate(
                state, reference, measurement, force, wrench_rate, error_rate
            )
            admittance.start_at_force(
                state, reference, measurement, force, force_rate, admittance_error, error_rate
            )
        else:
            admittance.start_at_motion(state)
        return admittance.step_from_errors(
            state, reference, measurement, admittance_error, error_rate
        )

    def _compiled_switch_sample(
        self, state: TaskState, reference: TaskReference, measurement: WrenchMeasurement
    ) -> FloatArray:
        """The switch sample in one compiled call (with M_d = Lambda the measured force's rate
        is not needed)."""
        return self.admittance.switch_from_impedance(
            state, reference, measurement, self.impedance.target
        )


def _same_target(first: TargetImpedance, second: TargetImpedance) -> bool:
    if first is second:
        return True
    if (first.inertia is None) != (second.inertia is None):
        return False
    pairs = [(first.damping, second.damping), (first.stiffness, second.stiffness)]
    if first.inertia is not None and second.inertia is not None:
        pairs.append((first.inertia, second.inertia))
    return all(a.shape == b.shape and np.allclose(a, b, rtol=1e-12, atol=0.0) for a, b in pairs)
