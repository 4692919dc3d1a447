r"""The unified (hybrid) impedance/admittance controller of eq. (7)."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.admittance import AdmittanceController
from unified_ic.controllers.base import ADMITTANCE, IMPEDANCE, InteractionController
from unified_ic.controllers.impedance import ImpedanceController
from unified_ic.controllers.schedules import ConstantDutyCycle, DutyCycleSchedule
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, samples_in

__all__ = ["RESET_MAPS", "HybridController"]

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
    back the filter state is dropped (:math:`S_{ia} = [I\; 0]`, eq. (14)).

    Sampling: with :math:`N = \delta / \Delta t` samples per period (a whole number), the
    first :math:`\mathrm{round}((1 - n) N)` samples of a period are impedance samples. The
    effective duty cycle is therefore quantized to :math:`1/N`; ``n`` is read from the
    schedule once per period, at its first sample. With ``n = 1`` the admittance filter is
    still reset at every period start, as in the paper's analysis.

    The reset needs :math:`\dot F_{ext}`: taken from the measurement if it carries a rate,
    otherwise a backward difference of the measured force over one sample. (With
    :math:`M_d = \Lambda` its coefficient vanishes and the estimate does not matter.)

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
        super().__init__(impedance.dt, impedance.dimension)
        self.impedance = impedance
        self.admittance = admittance
        self.samples_per_period = samples_in("delta", period, self.dt)
        self.period = self.samples_per_period * self.dt
        self.schedule = (
            schedule if isinstance(schedule, DutyCycleSchedule) else ConstantDutyCycle(schedule)
        )
        self.reset_map = reset_map
        self.reset()

    def reset(self) -> None:
        self.impedance.reset()
        self.admittance.reset()
        self.schedule.reset()
        self.mode = IMPEDANCE
        self.duty_cycle = float("nan")
        self.switched = False
        self._start_time: float | None = None
        self._period_index = -1
        self._impedance_samples = self.samples_per_period
        self._previous_wrench: FloatArray | None = None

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
            self.duty_cycle = self.schedule.duty_cycle(t)
            self._impedance_samples = round((1.0 - self.duty_cycle) * self.samples_per_period)

        wrench_rate = measurement.rate
        if wrench_rate is None:
            previous = (
                measurement.wrench if self._previous_wrench is None else self._previous_wrench
            )
            wrench_rate = (measurement.wrench - previous) / self.dt
        self._previous_wrench = np.array(measurement.wrench, dtype=float)

        self.switched = False
        if phase < self._impedance_samples:
            self.mode = IMPEDANCE
            return self.impedance.force(state, reference, measurement)
        if phase == self._impedance_samples:
            self.switched = True
            if self.reset_map == "continuous":
                force = self.impedance.force(state, reference, measurement)
                force_rate = self.impedance.force_rate(
                    state, reference, measurement, force, wrench_rate
                )
                self.admittance.start_at_force(state, reference, measurement, force, force_rate)
            else:
                self.admittance.start_at_motion(state)
        self.mode = ADMITTANCE
        return self.admittance.step(t, state, reference, measurement)
