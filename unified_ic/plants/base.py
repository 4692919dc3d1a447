"""The interface of simulated plants (the 1-DoF mass here, the arm in PyBullet later)."""

from __future__ import annotations

from abc import ABC, abstractmethod

from unified_ic.task import WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["Plant"]


class Plant(ABC):
    """A simulated system stepped at the controller's sampling period.

    The command is held over one sample (zero-order hold). The sensor is read once per
    sample: :meth:`read_sensor` returns the measurement taken at the current time.

    Attributes:
        dt: Sampling period [s].
    """

    dt: float

    @property
    @abstractmethod
    def time(self) -> float:
        """Simulated time [s]."""

    @abstractmethod
    def reset(self) -> None:
        """Return to the initial state and time 0."""

    @abstractmethod
    def step(self, command: FloatArray) -> None:
        """Advance one sample with ``command`` held."""

    @abstractmethod
    def read_state(self) -> tuple[FloatArray, FloatArray]:
        """Measured (position, velocity) of the plant."""

    @abstractmethod
    def read_sensor(self) -> WrenchMeasurement:
        """The force sensor's measurement at the current sample."""
