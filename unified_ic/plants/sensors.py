r"""Force sensor model: delay line, band-limited white noise, bias, and injected faults."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from unified_ic.exceptions import InvalidParameterError
from unified_ic.task import FAULT_KINDS, FAULT_MAGNITUDES, WrenchMeasurement
from unified_ic.validation import FloatArray, as_vector, check_nonnegative, check_positive

__all__ = ["FAULT_KINDS", "SensorFault", "WrenchSensor"]


@dataclass(frozen=True)
class SensorFault:
    """A fault of the sensor over ``[start, start + duration)`` [s]:

    - ``nan``: every axis reads NaN;
    - ``dropout``: the data stops coming: the last sample is repeated, stamp included;
    - ``spike``: ``magnitude`` [N] is added to the three forces;
    - ``bias_step``: ``magnitude`` [N] is added to the three forces (a long fault: a drift);
    - ``delay_spike``: the data is ``magnitude`` [s] older (a whole number of samples), as a
      congested bus delivers it; its stamps go back, then repeat.
    """

    kind: str
    start: float
    duration: float
    magnitude: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise InvalidParameterError("fault kind", self.kind, f"one of {', '.join(FAULT_KINDS)}")
        check_nonnegative("fault start", self.start)
        check_positive("fault duration", self.duration)
        meaning = FAULT_MAGNITUDES.get(self.kind)
        if (meaning is None) != (self.magnitude == 0.0):  # one would be ignored, or add nothing
            allowed = "0: it has none" if meaning is None else f"{meaning} other than 0"
            raise InvalidParameterError(f"{self.kind} fault magnitude", self.magnitude, allowed)

    def active(self, t: float) -> bool:
        """Whether the fault acts at time ``t`` [s]."""
        return self.start - 1e-12 <= t < self.start + self.duration - 1e-12


_NOISE_BLOCK = 1024  # noise values drawn at a time (the same stream as one by one)


class WrenchSensor:
    r"""A sampled force/torque sensor.

    The measurement at sample :math:`k` is

    .. math::  \tilde F_k = F_{k - N_d} + b + w_k

    with :math:`N_d = T_d / \Delta t` samples of delay, a constant bias :math:`b` and
    band-limited white noise :math:`w` as Simulink's "Band-Limited White Noise" block makes
    it: a zero-mean Gaussian of variance ``noise_power / noise_sample_time`` per axis, drawn
    every ``noise_sample_time`` and held in between. The generator is seeded, so a run is
    reproducible. Before the first sample the delay line holds the first true value (the
    sensor has been at rest).

    Args:
        dt: Sampling period [s].
        dimension: Number of axes.
        delay: :math:`T_d` [s], a whole number of samples.
        noise_power: Noise power [N^2 s] per axis (scalar or per axis); 0 for none.
        noise_sample_time: Sample time of the noise [s], a whole number of samples
            (default ``dt``).
        bias: Constant offset [N] (scalar or per axis).
        seed: Seed of the noise generator.
        provide_rate: Also report the (delayed) true force rate. Only an ideal,
            noise-free sensor can do this; it is meant for checks of the reset map.
        faults: Faults to inject (:class:`SensorFault`); their forces act on the first three
            axes.
    """

    def __init__(
        self,
        dt: float,
        dimension: int = 1,
        *,
        delay: float = 0.0,
        noise_power: npt.ArrayLike = 0.0,
        noise_sample_time: float | None = None,
        bias: npt.ArrayLike = 0.0,
        seed: int | None = 0,
        provide_rate: bool = False,
        faults: tuple[SensorFault, ...] = (),
    ) -> None:
        self.dt = check_positive("dt", dt)
        self.faults = tuple(faults)
        extra = [round(f.magnitude / dt) for f in self.faults if f.kind == "delay_spike"]
        if any(n < 1 or abs(n * dt - f.magnitude) > 1e-9 * max(f.magnitude, dt)
               for n, f in zip(extra, [f for f in self.faults if f.kind == "delay_spike"],
                               strict=True)):  # fmt: skip
            raise InvalidParameterError(
                "delay_spike magnitude", [f.magnitude for f in self.faults],
                f"a whole number of samples of {dt:g} s, at least one",
            )  # fmt: skip
        self._history = max(extra, default=0)
        self.dimension = dimension
        check_nonnegative("delay", delay)
        self.delay_samples = round(delay / self.dt)
        if abs(self.delay_samples * self.dt - delay) > 1e-9 * max(delay, self.dt):
            raise InvalidParameterError(
                "delay", delay, f"a whole number of samples of {self.dt:g} s"
            )
        self.noise_power = as_vector("noise_power", noise_power, dimension)
        if np.any(self.noise_power < 0.0):
            raise InvalidParameterError("noise_power", noise_power, "values >= 0")
        sample_time = self.dt if noise_sample_time is None else noise_sample_time
        check_positive("noise_sample_time", sample_time)
        self.noise_hold = round(sample_time / self.dt)
        if self.noise_hold < 1 or abs(self.noise_hold * self.dt - sample_time) > 1e-9 * sample_time:
            raise InvalidParameterError(
                "noise_sample_time", sample_time, f"a whole number of samples of {self.dt:g} s"
            )
        self.noise_sample_time = self.noise_hold * self.dt
        self.noise_std: FloatArray = np.sqrt(self.noise_power / self.noise_sample_time)
        self.bias = as_vector("bias", bias, dimension)
        if provide_rate and np.any(self.noise_power > 0.0):
            raise InvalidParameterError(
                "provide_rate", provide_rate, "False for a noisy sensor (its rate is unknown)"
            )
        self.provide_rate = provide_rate
        self.seed = seed
        self._noisy = bool(np.any(self.noise_std > 0.0))
        self._biased = bool(np.any(self.bias != 0.0))
        self.reset()

    @property
    def is_ideal(self) -> bool:
        """No delay, no noise and no bias."""
        return (
            self.delay_samples == 0
            and not np.any(self.noise_power > 0.0)
            and not np.any(self.bias != 0.0)
        )

    def reset(self) -> None:
        """Empty the delay line and restart the noise generator from its seed."""
        self._rng = np.random.default_rng(self.seed)
        self._buffer: deque[tuple[FloatArray, FloatArray | None]] = deque(
            maxlen=self.delay_samples + 1 + self._history
        )
        self._last: WrenchMeasurement | None = None
        self._noise = np.zeros(self.dimension)
        self._count = 0
        self._block = np.zeros((0, self.dimension))
        self._block_index = 0

    def measure(self, wrench: FloatArray, rate: FloatArray | None = None) -> WrenchMeasurement:
        """Take the sample of this instant; call exactly once per sample.

        The sensor keeps ``wrench`` (and ``rate``) in its delay line: pass arrays that the
        caller does not modify afterwards.
        """
        k = self._count
        if self.faults:
            return self._faulty(k, wrench, rate)
        if self.delay_samples:
            if not self._buffer:
                self._buffer.extend([(wrench, rate)] * (self.delay_samples + 1))
            else:
                self._buffer.append((wrench, rate))
            wrench, rate = self._buffer[0]
        return self._deliver(k, wrench, rate, k - self.delay_samples)

    def _faulty(self, k: int, wrench: FloatArray, rate: FloatArray | None) -> WrenchMeasurement:
        """:meth:`measure` with the faults acting at sample ``k``."""
        depth = self.delay_samples + self._history
        if not self._buffer:
            self._buffer.extend([(wrench, rate)] * (depth + 1))
        else:
            self._buffer.append((wrench, rate))
        t = k * self.dt
        active = [fault for fault in self.faults if fault.active(t)]
        if any(fault.kind == "dropout" for fault in active) and self._last is not None:
            self._count += 1
            return self._last  # the same sample again
        extra = sum(round(f.magnitude / self.dt) for f in active if f.kind == "delay_spike")
        lag = min(self.delay_samples + extra, depth)
        wrench, rate = self._buffer[depth - lag]
        offset = sum(f.magnitude for f in active if f.kind in ("spike", "bias_step"))
        if offset:
            wrench = wrench.copy()
            wrench[:3] += offset
        if any(fault.kind == "nan" for fault in active):
            wrench = np.full_like(wrench, np.nan)
        measurement = self._deliver(k, wrench, rate, k - lag)
        self._last = measurement
        return measurement

    def _deliver(
        self, k: int, wrench: FloatArray, rate: FloatArray | None, stamp: int
    ) -> WrenchMeasurement:
        """The measurement of sample ``k`` of the data of sample ``stamp``: noise and bias."""
        measured = wrench
        if self._noisy:
            if self._count % self.noise_hold == 0:
                if self._block_index == len(self._block):  # draws in blocks: the same stream
                    self._block = self.noise_std * self._rng.standard_normal(
                        (_NOISE_BLOCK, self.dimension)
                    )
                    self._block_index = 0
                self._noise = self._block[self._block_index]
                self._block_index += 1
            measured = measured + self._noise
        if self._biased:
            measured = measured + self.bias
        self._count += 1
        return WrenchMeasurement(measured, rate if self.provide_rate else None, stamp)
