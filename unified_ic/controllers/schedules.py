r"""Duty-cycle schedules: the admittance fraction ``n`` of each switching period."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

from unified_ic.controllers.stiffness import StiffnessSource
from unified_ic.exceptions import InvalidParameterError
from unified_ic.task import TaskState, WrenchMeasurement
from unified_ic.validation import check_fraction, check_positive

__all__ = [
    "ConstantDutyCycle",
    "DutyCycleSchedule",
    "StiffnessAdaptiveDutyCycle",
    "TimeVaryingDutyCycle",
]


class DutyCycleSchedule(ABC):
    """Chooses the duty cycle ``n`` in [0, 1]; the hybrid controller asks once per period."""

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Forget what was observed."""

    def observe(self, t: float, state: TaskState, measurement: WrenchMeasurement) -> None:  # noqa: B027
        """Take one sample of measured motion and force into account."""

    @abstractmethod
    def duty_cycle(self, t: float) -> float:
        """The duty cycle ``n`` for the period starting at ``t`` [s]."""


class ConstantDutyCycle(DutyCycleSchedule):
    """A fixed ``n``: 0 is impedance control, 1 is admittance control reset every period."""

    def __init__(self, n: float) -> None:
        self.n = check_fraction("n", n)

    def duty_cycle(self, t: float) -> float:
        return self.n

    def __repr__(self) -> str:
        return f"ConstantDutyCycle(n={self.n})"


class TimeVaryingDutyCycle(DutyCycleSchedule):
    """``n`` as a given function of time; values outside [0, 1] raise."""

    def __init__(self, function: Callable[[float], float]) -> None:
        self.function = function

    def duty_cycle(self, t: float) -> float:
        return check_fraction("n", self.function(t))


class StiffnessAdaptiveDutyCycle(DutyCycleSchedule):
    r"""``n`` adapted to the environment stiffness, generalizing the law of Fig. 15.

    .. math::  n = \mathrm{clip}\left(1 - \hat k_e / k_{ref},\; n_{min},\; n_{max}\right)

    The paper uses :math:`k_{ref} = 2500` N/m with a known :math:`k_e(t)`.

    Args:
        stiffness: Where :math:`\hat k_e` comes from (known profile or online estimate).
        reference_stiffness: :math:`k_{ref}` [N/m], the stiffness at which ``n`` reaches 0.
        n_min: Lower bound on ``n``.
        n_max: Upper bound on ``n``.
    """

    def __init__(
        self,
        stiffness: StiffnessSource,
        reference_stiffness: float = 2500.0,
        *,
        n_min: float = 0.0,
        n_max: float = 1.0,
    ) -> None:
        self.stiffness = stiffness
        self.reference_stiffness = check_positive("reference_stiffness", reference_stiffness)
        self.n_min = check_fraction("n_min", n_min)
        self.n_max = check_fraction("n_max", n_max)
        if self.n_min > self.n_max:
            raise InvalidParameterError("n_min", n_min, f"n_min <= n_max = {n_max}")

    def reset(self) -> None:
        self.stiffness.reset()

    def observe(self, t: float, state: TaskState, measurement: WrenchMeasurement) -> None:
        self.stiffness.observe(t, state, measurement)

    def duty_cycle(self, t: float) -> float:
        n = 1.0 - self.stiffness.estimate(t) / self.reference_stiffness
        return min(max(n, self.n_min), self.n_max)
