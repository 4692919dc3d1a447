"""The interface every interaction controller implements."""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import IntEnum

from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.spaces import EuclideanSpace, PoseSpace, TaskSpace
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, check_positive

__all__ = ["ADMITTANCE", "IMPEDANCE", "ControlMode", "InteractionController", "checked_space"]


class ControlMode(IntEnum):
    """Causality of a controller sample (logged as 0 / 1)."""

    IMPEDANCE = 0
    ADMITTANCE = 1


#: Mode of a sample with impedance causality.
IMPEDANCE = ControlMode.IMPEDANCE
#: Mode of a sample with admittance causality.
ADMITTANCE = ControlMode.ADMITTANCE


def checked_space(space: TaskSpace | None, dimension: int) -> TaskSpace:
    """``space`` (default Euclidean of ``dimension``), checked: one of the two spaces the
    laws' samples run on (:mod:`unified_ic.kernels.points`), of the laws' dimension."""
    space = space if space is not None else EuclideanSpace(dimension)
    if type(space) not in (EuclideanSpace, PoseSpace):
        raise InvalidParameterError(
            "space", type(space).__name__, "EuclideanSpace or PoseSpace (the laws' samples)"
        )
    if space.dimension != dimension:
        raise DimensionError("space", (space.dimension,), f"({dimension},) as the target")
    return space


class InteractionController(ABC):
    """A sampled task-space interaction controller.

    It is called once per sample of period ``dt`` with the measured state, the virtual
    equilibrium and the measured external force, and returns the commanded task force,
    held by the plant until the next sample (zero-order hold). Between :meth:`reset` calls
    it keeps only its own internal state (such as the admittance filter).

    Attributes:
        dt: Sampling period [s].
        dimension: Task-space dimension.
        mode: Causality of the last sample, :data:`IMPEDANCE` or :data:`ADMITTANCE`.
        duty_cycle: Admittance fraction ``n`` of the current period (0 or 1 for the pure laws).
    """

    mode: ControlMode
    duty_cycle: float
    #: True on a sample where the admittance filter was reset (hybrid controllers only).
    switched: bool = False

    def __init__(self, dt: float, dimension: int) -> None:
        self.dt = check_positive("dt", dt)
        self.dimension = dimension

    @abstractmethod
    def reset(self) -> None:
        """Forget the internal state; the next :meth:`step` starts a new run."""

    @abstractmethod
    def step(
        self,
        t: float,
        state: TaskState,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Commanded task force [N] for the sample at time ``t`` [s]."""
