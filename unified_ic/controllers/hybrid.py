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
from unified_ic.validation import FloatArray, check_nonnegative, samples_in

__all__ = [
    "RESET_MAPS",
    "HybridController",
    "handover_samples",
    "handover_split",
    "handover_weight",
    "impedance_samples",
]

#: Reset maps on an impedance -> admittance switch: ``"continuous"`` is the paper's
#: :math:`S_{ai}` (force and its derivative continuous); ``"position"`` is the naive
#: :math:`x_d = x, \dot x_d = \dot x` kept for comparison.
RESET_MAPS = ("continuous", "position")


def impedance_samples(n: float, samples_per_period: int) -> int:
    r"""Impedance samples at the start of a period of ``samples_per_period`` samples:
    :math:`\lfloor (1-n) N + 1/2 \rfloor`, halves rounding up (toward impedance)."""
    return math.floor((1.0 - n) * samples_per_period + 0.5 + 1e-9)


def handover_samples(handover_time: float, dt: float) -> int:
    """The samples :math:`N_h` of a handover of ``handover_time`` [s] (to the nearest)."""
    return math.floor(check_nonnegative("handover_time", handover_time) / dt + 0.5 + 1e-9)


def handover_split(samples: int, impedance: int, admittance: int) -> tuple[int, int]:
    r"""Where a handover of ``samples`` samples lies around a switch back, for phases of
    ``impedance`` and ``admittance`` samples: ``(before, after)`` samples, centred on the
    switch (``after = samples // 2``) as far as the phases allow. It ends before the next
    reset (at least one impedance sample of the law alone, so the reset continues the
    impedance force) and starts after this phase's reset sample."""
    if admittance == 0:  # no switch back
        return 0, 0
    after = min(samples // 2, max(impedance - 1, 0))
    before = min(samples - after, admittance - 1)
    return before, after


def handover_weight(sample: int, length: int) -> float:
    r"""The impedance law's weight :math:`\alpha = j / (L + 1)` in the ``sample``-th
    (:math:`j` = 1 .. :math:`L`) sample of a handover of ``length`` samples."""
    return sample / (length + 1)


class HybridController(InteractionController):
    r"""Switch periodically between impedance and admittance causality, eq. (7).

    Each period of length :math:`\delta` starts at :math:`t_0 + k\delta` with impedance control
    for :math:`(1 - n)\delta`, then admittance control for :math:`n\delta`. On the switch to
    admittance the filter state is set by the reset map :math:`S_{ai}` (11), so that the
    commanded force and its derivative continue those of the impedance law; on the switch
    back the filter state is dropped (:math:`S_{ia} = [I\; 0]`, eq. (14)), and the force jumps
    from the admittance law's to the impedance law's.

    **Handover** (``handover_time`` :math:`> 0`, :math:`N_h` samples): the switch back is
    made continuous too. The impedance law has no state a reset could set, so the two laws
    cross-fade instead, over :math:`L` samples centred on each switch back: the last
    admittance samples command :math:`(1 - \alpha) F_a + \alpha F_i`, the admittance force
    (4) and the impedance force (3) of the same sample, with the filter running; at the switch
    back the filter is dropped as in the paper, and the first impedance samples command
    :math:`\alpha F_i + (1 - \alpha) h`, with :math:`h` the admittance force (4) of the
    switch-back sample, held. The weight :math:`\alpha = j/(L+1)` rises linearly over the
    handover's samples :math:`j = 1 .. L` (:func:`handover_weight`). The force so moves between
    the laws in :math:`L + 1` steps instead of one jump. Where both phases are long enough half
    of the handover is taken from each, so the duty cycle keeps its meaning; a short phase
    gives less (at n = 0.9 and 20 ms, 1 of 15 samples after the switch). The handover fits
    inside the phases
    (:func:`handover_split`: it starts after the admittance phase's reset sample and ends one
    sample before the next reset, which so continues the impedance force), so
    :math:`L \le N_h` is shorter where a phase is short, and the reset (11) stays the paper's.
    To plan it, the next period's ``n`` is read from the schedule :math:`\min(N_h, N - 1)`
    samples before that period starts (at its first sample without a handover). With
    ``handover_time = 0`` (the default) the law is the paper's. The sampled analysis carries
    the same handover (:attr:`~unified_ic.analysis.SampledHybridSystem.handover_samples`).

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
        handover_time: :math:`N_h \Delta t`, how long [s] the force takes to go from the
            admittance law to the impedance law at a switch back (rounded to whole samples);
            0 for the paper's :math:`S_{ia}` (a force jump).
    """

    def __init__(
        self,
        impedance: ImpedanceController,
        admittance: AdmittanceController,
        period: float,
        schedule: DutyCycleSchedule | float,
        *,
        reset_map: str = "continuous",
        handover_time: float = 0.0,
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
        #: :math:`N_h`, the samples of the handover around each switch back (at most)
        self.handover_samples = handover_samples(handover_time, self.dt)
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
        self._last_sample = -2  # the sample of the last step, whose law self.mode names
        # the handover (see the class): (before, after) samples planned around the coming
        # switch back; of the one under way, the samples still to come after the switch, the
        # index j of the first of them and its length L
        self._handover_plan = (0, 0)
        self._handover_after = 0
        self._handover_first = (1, 0)
        self._next_request: float | None = None  # the next period's n, read early
        self._held_force: FloatArray = np.zeros(self.dimension)  # F_a at the switch back, held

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
        period = self.samples_per_period
        if period_index != self._period_index:
            self._period_index = period_index
            requested = self._next_request
            if requested is None or self._last_sample != sample - 1:
                requested = self._request(t)
            self._next_request = None
            self.requested_duty_cycle = requested
            self._impedance_samples = impedance_samples(requested, period)
            self.duty_cycle = 1.0 - self._impedance_samples / period
            # the part of the handover after this switch back, if the last period ended in
            # admittance; the next switch back's plan once the next n is known
            before, after = self._handover_plan
            ended_in_admittance = self.mode == ADMITTANCE and self._last_sample == sample - 1
            self._handover_after = after if ended_in_admittance else 0
            self._handover_first = (before + 1, before + after)
            self._handover_plan = (0, 0)
        lead = min(self.handover_samples, period - 1)
        if lead and phase == period - lead:  # the next period's n, early enough to plan
            self._next_request = self._request(t)
            self._handover_plan = handover_split(
                self.handover_samples,
                impedance_samples(self._next_request, period),
                period - self._impedance_samples,
            )
        self._last_sample = sample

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
            force = impedance.step(t, state, reference, measurement)
            if phase < self._handover_after:  # the handover's part after the switch back
                if phase == 0:  # the admittance force of this sample, held
                    self._held_force = admittance.force(state, reference)
                first, length = self._handover_first
                weight = handover_weight(first + phase, length)
                return self._blend(force, self._held_force, weight)
            return force
        self.mode = ADMITTANCE
        if phase != self._impedance_samples:
            force = admittance.step(t, state, reference, measurement)
            before, after = self._handover_plan
            remaining = self.samples_per_period - phase
            if remaining > before:
                return force
            # the handover's part before the switch back
            weight = handover_weight(before - remaining + 1, before + after)
            return self._blend(impedance.force(state, reference, measurement), force, weight)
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

    def _request(self, t: float) -> float:
        """The schedule's duty cycle at ``t``, checked."""
        requested = self.schedule.duty_cycle(t)
        if not 0.0 <= requested <= 1.0:  # also rejects nan
            raise InvalidParameterError(
                "n", requested, f"0 <= n <= 1 from the schedule at t = {t:g} s"
            )
        return requested

    @staticmethod
    def _blend(impedance: FloatArray, admittance: FloatArray, weight: float) -> FloatArray:
        """:math:`\\alpha F_i + (1 - \\alpha) F_a` (in ``impedance``'s array)."""
        impedance *= weight
        impedance += (1.0 - weight) * admittance
        return impedance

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
