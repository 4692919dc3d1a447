"""Checking every wrench sample, and falling back to impedance control when the sensor fails.

The unified law makes the fallback natural: its impedance phase needs no force sensor. A
sample is *good* when it is finite, fresh (its stamp is larger than the last good one's) and
within the sensor's range. A bad sample is replaced by the last good one; when bad samples
last longer than the hold time, the controller falls back to impedance control, and it
returns to its scheduled law once the sensor has been good for the recovery time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from unified_ic.task import WrenchMeasurement
from unified_ic.validation import check_nonnegative, check_positive

__all__ = ["FaultState", "SensorChecks", "SensorMonitor"]


class FaultState(IntEnum):
    """What the monitor made of a sample (the log's ``fault`` column)."""

    OK = 0  #: a good sample, used as it is
    HOLD = 1  #: a bad sample, replaced by the last good one
    FALLBACK = 2  #: the controller runs its impedance fallback


@dataclass(frozen=True)
class SensorChecks:
    """The checks of every wrench sample and the fallback's timing.

    Attributes:
        force_range: Largest |force| on any axis the sensor can report [N].
        torque_range: Largest |moment| on any axis [N m].
        hold_time: How long bad samples are replaced by the last good one before the
            fallback [s] (0: at the first bad sample).
        recovery_time: How long the sensor must be good before the scheduled law returns [s].
    """

    force_range: float = 1e4
    torque_range: float = 1e3
    hold_time: float = 0.005
    recovery_time: float = 0.05

    def __post_init__(self) -> None:
        check_positive("force_range", self.force_range)
        check_positive("torque_range", self.torque_range)
        check_nonnegative("hold_time", self.hold_time)
        check_nonnegative("recovery_time", self.recovery_time)


class SensorMonitor:
    """Checks the samples of a wrench sensor for :class:`~unified_ic.controllers.arm.ArmController`.

    Args:
        checks: The ranges and times.
        dt: The sampling period [s].
    """

    def __init__(self, checks: SensorChecks, dt: float) -> None:
        self.checks = checks
        self.dt = check_positive("dt", dt)
        self._hold = math.floor(checks.hold_time / dt + 1e-9)
        self._recovery = max(1, math.ceil(checks.recovery_time / dt - 1e-9))
        self._force_range, self._torque_range = checks.force_range, checks.torque_range
        self.reset()

    def reset(self) -> None:
        """Forget the samples seen."""
        self.state = FaultState.OK
        self.bad_samples = 0  #: bad samples seen since the reset
        self.fallback_samples = 0  #: samples spent in the fallback
        self.first_bad: float | None = None  #: time of the first bad sample [s]
        self._last_good: WrenchMeasurement | None = None
        self._last_stamp: int | None = None
        self._bad_run = 0
        self._good_run = 0

    def good(self, measurement: WrenchMeasurement) -> bool:
        """Whether ``measurement`` is finite, fresh and within range."""
        # on a list of floats: a fraction of numpy's cost on six values, every sample
        values = measurement.wrench.tolist()
        if not math.isfinite(sum(values)):  # a nan or inf anywhere makes the sum non-finite
            return False
        stamp, last = measurement.stamp, self._last_stamp
        if stamp is not None and last is not None and stamp <= last:
            return False
        return max(map(abs, values[:3])) <= self._force_range and (
            len(values) <= 3 or max(map(abs, values[3:])) <= self._torque_range
        )

    def check(self, t: float, measurement: WrenchMeasurement) -> WrenchMeasurement:
        """The measurement the controller may use at time ``t`` [s] (the sample itself, or the
        last good one); :attr:`state` tells which, and whether the fallback runs."""
        if self.good(measurement):
            self._last_good = measurement
            self._last_stamp = measurement.stamp
            self._bad_run = 0
            if self.state == FaultState.FALLBACK:
                self._good_run += 1
                if self._good_run >= self._recovery:
                    self.state = FaultState.OK
            else:
                self.state = FaultState.OK
        else:
            self.bad_samples += 1
            if self.first_bad is None:
                self.first_bad = t
            self._good_run = 0
            self._bad_run += 1
            if self.state != FaultState.FALLBACK:
                self.state = FaultState.HOLD if self._bad_run <= self._hold else FaultState.FALLBACK
            measurement = self._held(measurement)
        if self.state == FaultState.FALLBACK:
            self.fallback_samples += 1
        return measurement

    def _held(self, measurement: WrenchMeasurement) -> WrenchMeasurement:
        if self._last_good is not None:
            return self._last_good
        size = np.asarray(measurement.wrench).shape
        return WrenchMeasurement(np.zeros(size))  # none seen yet: no force
