"""Checking every wrench sample, and falling back to impedance control when the sensor fails.

The unified law makes the fallback natural: its impedance phase needs no force sensor. A
sample is *good* when it is finite, fresh (its stamp is larger than the last good one's),
within the sensor's range and plausible: its force differs from the last good one's by no
more than the contact can make it change (:class:`SensorChecks`). A bad sample is replaced
by the last good one; when bad samples last longer than the hold time, the controller falls
back to impedance control, and it returns to its scheduled law once the sensor has been good
for the recovery time.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from unified_ic.controllers.defaults import (
    DEFAULT_FORCE_RANGE,
    DEFAULT_HOLD_TIME,
    DEFAULT_RECOVERY_TIME,
    DEFAULT_TORQUE_RANGE,
)
from unified_ic.plants.table import default_damping
from unified_ic.task import WrenchMeasurement
from unified_ic.validation import check_nonnegative, check_positive

__all__ = [
    "NOISE_SIGMAS",
    "RATE_MARGIN",
    "FaultState",
    "ForceChangeCheck",
    "SensorChecks",
    "SensorMonitor",
]

#: The noise band of the force-change check, in standard deviations of the difference of two
#: noisy samples: the norm of that difference over three axes exceeds it with a probability
#: of about 1e-13 a sample.
NOISE_SIGMAS = 8.0
#: The contact's stiffness and damping terms of the force-change check, times this.
RATE_MARGIN = 2.0
_SPEED_HISTORY = 256  # samples of probe speed kept (the data of a delayed sample is older)


class FaultState(IntEnum):
    """What the monitor made of a sample (the log's ``fault`` column)."""

    OK = 0  #: a good sample, used as it is
    HOLD = 1  #: a bad sample, replaced by the last good one
    FALLBACK = 2  #: the controller runs its impedance fallback


@dataclass(frozen=True)
class SensorChecks:
    r"""The checks of every wrench sample and the fallback's timing.

    The force-change check (on with a ``contact_stiffness``): the force a contact exerts can
    fall to nothing at once (lift-off, a softer patch, the table's edge) or turn (friction
    reversing), but it grows only as fast as the probe moves into the surface, by its
    stiffness :math:`k` and damping :math:`c`. A sample :math:`F_k` is implausible when

    .. math::  \|F_k - F_g\| > 8 \sqrt 2\, \sigma + 2 \|F_g\| + 2 (c v + k d)

    with :math:`F_g` the last good sample's force, :math:`d` the distance the probe moved
    between their data, :math:`v` its largest speed in that time, :math:`\sigma` the noise's
    standard deviation (:data:`NOISE_SIGMAS`, :data:`RATE_MARGIN`). Such a sample is held
    until the force is again within what the contact allows from the last good one, which
    grows as the probe moves (a step that stays, the arm at rest, keeps the fallback on).

    Attributes:
        force_range: Largest |force| on any axis the sensor can report [N].
        torque_range: Largest |moment| on any axis [N m].
        hold_time: How long bad samples are replaced by the last good one before the
            fallback [s] (0: at the first bad sample).
        recovery_time: How long the sensor must be good before the scheduled law returns [s].
        contact_stiffness: The stiffest contact the probe may touch [N/m]; ``None``: the
            force's change is not checked.
        contact_damping: Its damping [N s/m] (``None``: the world's rule,
            :func:`~unified_ic.plants.table.default_damping`).
        noise_std: The standard deviation of the sensor's noise on a force axis [N] (the
            largest).
    """

    force_range: float = DEFAULT_FORCE_RANGE
    torque_range: float = DEFAULT_TORQUE_RANGE
    hold_time: float = DEFAULT_HOLD_TIME
    recovery_time: float = DEFAULT_RECOVERY_TIME
    contact_stiffness: float | None = None
    contact_damping: float | None = None
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        check_positive("force_range", self.force_range)
        check_positive("torque_range", self.torque_range)
        check_nonnegative("hold_time", self.hold_time)
        check_nonnegative("recovery_time", self.recovery_time)
        if self.contact_stiffness is not None:
            check_positive("contact_stiffness", self.contact_stiffness)
        if self.contact_damping is not None:
            check_nonnegative("contact_damping", self.contact_damping)
        check_nonnegative("noise_std", self.noise_std)


class ForceChangeCheck:
    """The force-change check of :class:`SensorChecks` at sampling period ``dt`` [s]: the
    largest change of the force a sample may show from a reference sample."""

    def __init__(self, checks: SensorChecks, dt: float) -> None:
        stiffness = checks.contact_stiffness or 0.0
        damping = checks.contact_damping
        damping = default_damping(stiffness) if damping is None else damping
        self._band = NOISE_SIGMAS * math.sqrt(2.0) * checks.noise_std + 1e-9 * checks.force_range
        self._damping, self._stiffness = RATE_MARGIN * damping, RATE_MARGIN * stiffness

    def allowed(self, reference: list[float], distance: float, speed: float) -> float:
        """The largest plausible ``|F - reference|`` [N] once the probe has moved
        ``distance`` [m] since the reference's data, no faster than ``speed`` [m/s]."""
        return (
            self._band
            + 2.0 * math.hypot(*reference)
            + self._damping * speed
            + self._stiffness * distance
        )


class SensorMonitor:
    """Checks the samples of a wrench sensor for :class:`~unified_ic.controllers.arm.ArmController`.

    Args:
        checks: The ranges, times and the force-change check.
        dt: The sampling period [s].
    """

    def __init__(self, checks: SensorChecks, dt: float) -> None:
        self.checks = checks
        self.dt = check_positive("dt", dt)
        self._hold = math.floor(checks.hold_time / dt + 1e-9)
        self._recovery = max(1, math.ceil(checks.recovery_time / dt - 1e-9))
        self._force_range, self._torque_range = checks.force_range, checks.torque_range
        self._change = None if checks.contact_stiffness is None else ForceChangeCheck(checks, dt)
        self.reset()

    def reset(self) -> None:
        """Forget the samples seen."""
        self.state = FaultState.OK
        self.bad_samples = 0  #: bad samples seen since the reset
        self.implausible_samples = 0  #: those of them bad for their force change alone
        self.fallback_samples = 0  #: samples spent in the fallback
        #: the largest force change of a plausible sample, as a fraction of what the check
        #: allowed it (how close genuine changes came to the check)
        self.largest_change = 0.0
        self.first_bad: float | None = None  #: time of the first bad sample [s]
        self._last_good: WrenchMeasurement | None = None
        self._last_stamp: int | None = None
        self._bad_run = 0
        self._good_run = 0
        self._speeds: deque[float] = deque(maxlen=_SPEED_HISTORY)
        self._travels: deque[float] = deque(maxlen=_SPEED_HISTORY)  # the path so far [m]
        self._good_travel = 0.0  # the path when the last good sample's data was taken [m]
        self._since_good = 0  # samples since the last good one
        self._good_forces: list[float] | None = None  # the last good sample's forces
        self._count = -1  # the index of the sample checked

    def good(self, measurement: WrenchMeasurement) -> bool:
        """Whether ``measurement`` is finite, fresh, within range and plausible."""
        values = measurement.wrench.tolist()
        return self._valid(values, measurement.stamp) and self._plausible(values, measurement.stamp)

    def _valid(self, values: list[float], stamp: int | None) -> bool:
        """The wrench ``values`` (a list: a fraction of numpy's cost on six values, every
        sample) finite, fresh and within range."""
        if not math.isfinite(sum(values)):  # a nan or inf anywhere makes the sum non-finite
            return False
        last = self._last_stamp
        if stamp is not None and last is not None and stamp <= last:
            return False
        return max(map(abs, values[:3])) <= self._force_range and (
            len(values) <= 3 or max(map(abs, values[3:])) <= self._torque_range
        )

    def _plausible(self, values: list[float], stamp: int | None) -> bool:
        """The force changed from the last good sample's no more than the contact allows
        (always, without the check or a speed or a good sample before)."""
        reference = self._good_forces
        if self._change is None or reference is None or not self._speeds:
            return True
        last = self._last_stamp
        # the speeds since the older data (all those kept when the stamps say nothing)
        window = self._count - last + 1 if stamp is not None and last is not None else 0
        distance = self._travels[-1] - self._good_travel
        fraction = math.dist(values[:3], reference) / self._change.allowed(
            reference, distance, self._top_speed(window or self._since_good + 1)
        )
        if fraction <= 1.0:
            self.largest_change = max(self.largest_change, fraction)
        return fraction <= 1.0

    def _top_speed(self, samples: int) -> float:
        """The largest probe speed over the last ``samples`` samples [m/s] (over all those
        kept when ``samples`` is not a count of them)."""
        count = len(self._speeds)
        window = count if not 1 <= samples <= count else samples
        return max(itertools.islice(reversed(self._speeds), window))

    def check(
        self, t: float, measurement: WrenchMeasurement, speed: float | None = None
    ) -> WrenchMeasurement:
        """The measurement the controller may use at time ``t`` [s] (the sample itself, or the
        last good one); :attr:`state` tells which, and whether the fallback runs. ``speed``
        is the probe's speed at this sample [m/s] (the force-change check needs it)."""
        if speed is not None:
            self._speeds.append(speed)
            self._travels.append((self._travels[-1] if self._travels else 0.0) + speed * self.dt)
        self._count += 1
        values, stamp = measurement.wrench.tolist(), measurement.stamp
        valid = self._valid(values, stamp)
        if valid and self._plausible(values, stamp):
            self._accept(measurement, values)
        else:
            self.bad_samples += 1
            if valid:  # bad for its change alone
                self.implausible_samples += 1
            if self.first_bad is None:
                self.first_bad = t
            self._good_run = 0
            self._bad_run += 1
            self._since_good += 1
            if self.state != FaultState.FALLBACK:
                self.state = FaultState.HOLD if self._bad_run <= self._hold else FaultState.FALLBACK
            measurement = self._held(measurement)
        if self.state == FaultState.FALLBACK:
            self.fallback_samples += 1
        return measurement

    def _accept(self, measurement: WrenchMeasurement, values: list[float]) -> None:
        self._last_good = measurement
        self._last_stamp = measurement.stamp
        self._good_forces = values[:3]
        self._since_good = 1
        if self._travels:  # the path a sample before its data (it is older by its lag)
            lag = 0 if measurement.stamp is None else self._count - measurement.stamp
            back = min(max(lag, 0) + 2, len(self._travels))
            self._good_travel = self._travels[-back] if back < len(self._travels) else 0.0
        self._bad_run = 0
        if self.state == FaultState.FALLBACK:
            self._good_run += 1
            if self._good_run >= self._recovery:
                self.state = FaultState.OK
        else:
            self.state = FaultState.OK

    def _held(self, measurement: WrenchMeasurement) -> WrenchMeasurement:
        if self._last_good is not None:
            return self._last_good
        size = np.asarray(measurement.wrench).shape
        return WrenchMeasurement(np.zeros(size))  # none seen yet: no force
