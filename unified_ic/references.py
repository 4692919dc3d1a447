"""Motions of the virtual equilibrium :math:`x_0(t)`."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import numpy.typing as npt

from unified_ic.task import TaskReference
from unified_ic.validation import as_vector

__all__ = ["ConstantReference", "Reference", "StepReference"]


class Reference(ABC):
    """A virtual equilibrium trajectory in task coordinates."""

    dimension: int

    @abstractmethod
    def __call__(self, t: float) -> TaskReference:
        """:math:`(x_0, \\dot x_0, \\ddot x_0)` at time ``t`` [s]."""


class ConstantReference(Reference):
    """A fixed virtual equilibrium [m]."""

    def __init__(self, position: npt.ArrayLike, dimension: int = 1) -> None:
        self.dimension = dimension
        zeros = np.zeros(dimension)
        self._reference = TaskReference(as_vector("x0", position, dimension), zeros, zeros)

    def __call__(self, t: float) -> TaskReference:
        return self._reference


class StepReference(Reference):
    """A step of :math:`x_0` from ``initial`` to ``final`` [m] at ``time`` [s].

    As in the paper's case study, the step is taken with :math:`\\dot x_0 = \\ddot x_0 = 0`:
    it enters the impedance law through the stiffness term and the admittance filter
    through :math:`K_d x_0`, with no impulse.
    """

    def __init__(
        self, initial: npt.ArrayLike, final: npt.ArrayLike, time: float = 0.0, dimension: int = 1
    ) -> None:
        self.dimension = dimension
        self.time = float(time)
        zeros = np.zeros(dimension)
        self._before = TaskReference(as_vector("x0", initial, dimension), zeros, zeros)
        self._after = TaskReference(as_vector("x0", final, dimension), zeros, zeros)

    def __call__(self, t: float) -> TaskReference:
        return self._after if t >= self.time else self._before
