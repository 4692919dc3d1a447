r"""The unified controller's clock: which law a sample runs, its period's duty cycle, and the
handover around each switch back to impedance.

:class:`SwitchingClock` is the one place that decides, sample by sample, what the hybrid
controller (:class:`~unified_ic.controllers.HybridController`) runs; the sampled analysis
(:mod:`unified_ic.analysis.sampled_system`) asks the same clock for one steady period, so the
analysed sequence of samples is the controller's by construction.

Sampling: with :math:`N = \delta / \Delta t` samples per period, the first
:math:`N_i = \lfloor (1 - n) N + 1/2 \rfloor` samples of a period are impedance samples
(:func:`impedance_samples`), sample :math:`N_i` is the switch to admittance (the reset (11)
then the admittance law), the others admittance samples; ``n`` is read once per period.

The handover (:math:`N_h` samples, :func:`handover_samples`) cross-fades the two laws around
each switch back, :func:`handover_split` placing it and :func:`handover_weight` giving the
impedance law's weight in each of its samples. To plan it, the next period's ``n`` is read
:math:`\min(N_h, N - 1)` samples before that period starts.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import IntEnum
from typing import NamedTuple

from unified_ic.validation import check_nonnegative

__all__ = [
    "Phase",
    "SampleStep",
    "SwitchingClock",
    "handover_samples",
    "handover_split",
    "handover_weight",
    "impedance_samples",
]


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


class Phase(IntEnum):
    """The law of a sample."""

    IMPEDANCE = 0  #: the impedance law (3)
    SWITCH = 1  #: the switch to admittance: the reset (11), then the admittance law
    ADMITTANCE = 2  #: the admittance law (4), (6)


class SampleStep(NamedTuple):
    r"""What the clock says of one sample.

    Attributes:
        phase: The law of the sample.
        weight: The impedance law's weight :math:`\alpha` in the commanded force: 1 on an
            impedance sample, 0 on an admittance one, in between in a handover (before the
            switch back :math:`(1-\alpha) F_a + \alpha F_i`, after it
            :math:`\alpha F_i + (1-\alpha) h`).
        hold: The switch back of a handover: this sample's admittance force :math:`h` is
            held for the samples after it.
        before_switch: The next sample may be a switch (the last impedance sample of the
            period, or its last sample): the wrench is kept for the reset's rate.
    """

    phase: Phase
    weight: float
    hold: bool
    before_switch: bool


class SwitchingClock:
    """Sample by sample: the phase, the period's duty cycle and the handover.

    Args:
        samples_per_period: :math:`N`.
        handover: :math:`N_h`, the handover's samples (0: the paper's switch back).
        duty_cycle: ``duty_cycle(t)`` gives the ``n`` [0, 1] of a period starting at (or
            planned at) ``t`` [s] (the schedule, checked by the caller).
        dt: The sampling period [s].

    Attributes:
        requested_duty_cycle: The ``n`` the schedule gave for the current period.
        duty_cycle: The effective :math:`(N - N_i)/N` of the current period.
    """

    def __init__(
        self,
        samples_per_period: int,
        handover: int,
        duty_cycle: Callable[[float], float],
        dt: float,
    ) -> None:
        self.samples_per_period = samples_per_period
        self.handover = handover
        self.dt = dt
        self._duty_cycle = duty_cycle
        self.reset()

    def reset(self) -> None:
        """Start again: the next :meth:`tick` is the first sample of a period."""
        self.duty_cycle = float("nan")
        self.requested_duty_cycle = float("nan")
        self._start_time: float | None = None
        self._period_index = -1
        self._impedance = self.samples_per_period
        self._last_sample = -2  # the sample of the last tick
        self._last_admittance = False  # whether the last tick was an admittance sample
        # the handover: (before, after) samples planned around the coming switch back; of
        # the one under way, the samples still to come after the switch, the index j of
        # the first of them and its length L
        self._plan = (0, 0)
        self._after = 0
        self._first = (1, 0)
        self._next: float | None = None  # the next period's n, read early

    @property
    def impedance_samples(self) -> int:
        """:math:`N_i` of the current period."""
        return self._impedance

    def tick(self, t: float) -> SampleStep:
        """The sample at time ``t`` [s] (the first tick after :meth:`reset` starts the
        clock)."""
        if self._start_time is None:
            self._start_time = t
        sample = round((t - self._start_time) / self.dt)
        period_index, phase = divmod(sample, self.samples_per_period)
        period = self.samples_per_period
        consecutive = self._last_sample == sample - 1
        if period_index != self._period_index:
            self._start_period(period_index, consecutive, t)
        lead = min(self.handover, period - 1)
        if lead and phase == period - lead:  # the next period's n, early enough to plan
            self._next = self._duty_cycle(t)
            self._plan = handover_split(
                self.handover, impedance_samples(self._next, period), period - self._impedance
            )
        self._last_sample = sample
        before_switch = phase + 1 in (self._impedance, period)
        if phase < self._impedance:
            self._last_admittance = False
            if phase < self._after:  # the handover's part after the switch back
                first, length = self._first
                weight = handover_weight(first + phase, length)
                return SampleStep(Phase.IMPEDANCE, weight, phase == 0, before_switch)
            return SampleStep(Phase.IMPEDANCE, 1.0, False, before_switch)
        self._last_admittance = True
        if phase == self._impedance:
            return SampleStep(Phase.SWITCH, 0.0, False, before_switch)
        before, after = self._plan
        remaining = period - phase
        if remaining > before:
            return SampleStep(Phase.ADMITTANCE, 0.0, False, before_switch)
        # the handover's part before the switch back
        weight = handover_weight(before - remaining + 1, before + after)
        return SampleStep(Phase.ADMITTANCE, weight, False, before_switch)

    def _start_period(self, period_index: int, consecutive: bool, t: float) -> None:
        """A new period: its ``n`` (read early if the last tick was the sample before), and
        the part of the last handover after this period's switch back."""
        self._period_index = period_index
        requested = self._next
        if requested is None or not consecutive:
            requested = self._duty_cycle(t)
        self._next = None
        period = self.samples_per_period
        self.requested_duty_cycle = requested
        self._impedance = impedance_samples(requested, period)
        self.duty_cycle = 1.0 - self._impedance / period
        before, after = self._plan
        self._after = after if self._last_admittance and consecutive else 0
        self._first = (before + 1, before + after)
        self._plan = (0, 0)

    def steady_period(self) -> list[SampleStep]:
        """The samples of one period of a constant ``n`` in the steady state (the second
        period from a reset, which the first period's handover reaches); the clock is
        reset after."""
        self.reset()
        period = self.samples_per_period
        steps = [self.tick(k * self.dt) for k in range(2 * period)][period:]
        self.reset()
        return steps
