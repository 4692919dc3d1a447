r"""The unified (hybrid) impedance/admittance controller of eq. (7)."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.admittance import AdmittanceController
from unified_ic.controllers.base import ADMITTANCE, IMPEDANCE, InteractionController
from unified_ic.controllers.clock import (
    Phase,
    SampleStep,
    SwitchingClock,
    handover_samples,
    handover_split,
    handover_weight,
    impedance_samples,
)
from unified_ic.controllers.defaults import DEFAULT_HANDOVER_TIME
from unified_ic.controllers.impedance import ImpedanceController
from unified_ic.controllers.schedules import ConstantDutyCycle, DutyCycleSchedule
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.gains import TargetImpedance
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, samples_in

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
    ``handover_time = 0`` the law is the paper's; the default is the scenarios' 15 ms
    (:data:`DEFAULT_HANDOVER_TIME`). The sampled analysis carries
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

    Each sample is one call of its law's one implementation (:mod:`unified_ic.kernels.points`:
    the impedance sample, the admittance sample, the switch with (11)); which law a sample runs
    is the clock's (:class:`~unified_ic.controllers.clock.SwitchingClock`, which the analysis
    asks too).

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
        handover_time: float = DEFAULT_HANDOVER_TIME,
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
        if impedance.space != admittance.space:
            raise InvalidParameterError(
                "admittance.space", admittance.space, f"the impedance law's {impedance.space}"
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
        #: which law each sample runs (the analysis asks the same clock)
        self.clock = SwitchingClock(
            self.samples_per_period, self.handover_samples, self._request, self.dt
        )
        # with M_d = Lambda the reset reads no wrench rate: no wrench need be kept for it
        self._needs_rate = impedance.target.inertia is not None
        self.reset()

    @property
    def duty_cycle(self) -> float:  # type: ignore[override]
        """The effective admittance fraction :math:`(N - N_i)/N` of the current period."""
        return self.clock.duty_cycle

    @property
    def requested_duty_cycle(self) -> float:
        """The ``n`` the schedule gave for the current period."""
        return self.clock.requested_duty_cycle

    def reset(self) -> None:
        self.impedance.reset()
        self.admittance.reset()
        self.schedule.reset()
        self.clock.reset()
        self.mode = IMPEDANCE
        self.switched = False
        self._previous_wrench: FloatArray | None = None
        self._previous_time = float("nan")  # the time of _previous_wrench
        self._held_force: FloatArray = np.zeros(self.dimension)  # F_a at the switch back
        #: what the clock said of the last sample (its law, the handover's weight)
        self.last_step: SampleStep | None = None

    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N] for the sample at ``t`` [s]."""
        self.schedule.observe(t, state, measurement)
        step = self.last_step = self.clock.tick(t)
        impedance, admittance = self.impedance, self.admittance
        self.switched = step.phase == Phase.SWITCH
        if step.phase == Phase.IMPEDANCE:
            self.mode = IMPEDANCE
            if step.hold:  # a handover's switch back: the admittance force, held
                self._held_force = admittance.hold_force(state, reference)
            force = impedance.force(state, reference, measurement, self._held_force, step.weight)
        elif step.phase == Phase.ADMITTANCE:
            self.mode = ADMITTANCE
            force = admittance.sample(state, reference, measurement, impedance.record, step.weight)
        else:
            self.mode = ADMITTANCE
            force = self._switch(t, state, reference, measurement)
        if self._needs_rate and step.before_switch:  # for the backward difference at a switch
            self._previous_wrench = np.array(measurement.wrench, dtype=float)
            self._previous_time = t
        return force

    def _switch(
        self, t: float, state: TaskState, reference: TaskReference, measurement: WrenchMeasurement
    ) -> FloatArray:
        """The switch to admittance by the reset map."""
        admittance = self.admittance
        if self.reset_map != "continuous":
            admittance.start_at_motion(state)
            return admittance.sample(state, reference, measurement)
        wrench_rate = measurement.rate
        if wrench_rate is None:  # backward difference (0 without the sample before)
            previous = self._previous_wrench
            if previous is None or abs(t - self._previous_time - self.dt) > 1e-6 * self.dt:
                previous = measurement.wrench
            wrench_rate = (measurement.wrench - previous) / self.dt
        inverse = state.inverse_inertia
        if inverse is None:
            inverse = np.linalg.inv(state.inertia)
        return admittance.switch(
            state, reference, measurement, wrench_rate, self.impedance.record, inverse
        )

    def _request(self, t: float) -> float:
        """The schedule's duty cycle at ``t``, checked."""
        requested = self.schedule.duty_cycle(t)
        if not 0.0 <= requested <= 1.0:  # also rejects nan
            raise InvalidParameterError(
                "n", requested, f"0 <= n <= 1 from the schedule at t = {t:g} s"
            )
        return requested


def _same_target(first: TargetImpedance, second: TargetImpedance) -> bool:
    if first is second:
        return True
    if (first.inertia is None) != (second.inertia is None):
        return False
    pairs = [(first.damping, second.damping), (first.stiffness, second.stiffness)]
    if first.inertia is not None and second.inertia is not None:
        pairs.append((first.inertia, second.inertia))
    return all(a.shape == b.shape and np.allclose(a, b, rtol=1e-12, atol=0.0) for a, b in pairs)
