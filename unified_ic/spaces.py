r"""Task spaces: where the task lives and how its errors are formed.

The controllers never subtract positions themselves; they ask the task space for the error
coordinates :math:`e = x \ominus x_0` and, for the admittance filter, for the point
:math:`x_0 \oplus e`. Two spaces cover the project:

- :class:`EuclideanSpace`: :math:`\mathbb{R}^d` with :math:`x \ominus x_0 = x - x_0` (the
  paper's 1-DoF mass is ``EuclideanSpace(1)``);
- :class:`PoseSpace`: a frame pose :math:`(R, p)` stored as a 3 x 4 array ``[R | p]``, with
  the 6-D error :math:`(p - p_0,\; \log(R R_0^T))`: translation and rotation vector, both in
  world axes. Velocities are twists :math:`(v, \omega)` in world axes (the
  ``LOCAL_WORLD_ALIGNED`` Jacobian's); the error rate is taken as :math:`\dot e = V - V_0`,
  exact for the translation and to first order in the rotation error. The SO(3) maps are
  compiled kernels (:func:`~unified_ic.kernels.pose_difference`,
  :func:`~unified_ic.kernels.pose_retract`); the tests check them against Pinocchio's
  ``log3`` and ``exp3``.

These two hold no state: spaces of the same kind and dimension are equal, so that a controller
may form an error once per sample and hand it to another controller on an equal space.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from unified_ic.exceptions import DimensionError
from unified_ic.kernels import pose_difference as _pose_difference
from unified_ic.kernels import pose_retract as _pose_retract
from unified_ic.validation import FloatArray

if TYPE_CHECKING:
    from unified_ic.task import TaskReference, TaskState

__all__ = ["EuclideanSpace", "PoseSpace", "TaskSpace", "pose_array"]

_POSE_SHAPE = (3, 4)


class TaskSpace(ABC):
    """A task manifold with error coordinates of size :attr:`dimension`."""

    dimension: int

    @abstractmethod
    def difference(self, position: FloatArray, reference: FloatArray) -> FloatArray:
        """Error coordinates :math:`x \\ominus x_0`, shape (dimension,)."""

    @abstractmethod
    def retract(self, reference: FloatArray, error: FloatArray) -> FloatArray:
        """The point :math:`x_0 \\oplus e` (inverse of :meth:`difference`)."""

    @abstractmethod
    def translation(self, position: FloatArray) -> FloatArray:
        """The Cartesian point of ``position`` (used along a contact normal) [m]."""

    def errors(self, state: TaskState, reference: TaskReference) -> tuple[FloatArray, FloatArray]:
        r"""The error coordinates of a sample: :math:`(e, \dot e) = (x \ominus x_0,\;
        \dot x - \dot x_0)`."""
        return self.difference(state.position, reference.position), (
            state.velocity - reference.velocity
        )


class EuclideanSpace(TaskSpace):
    """:math:`\\mathbb{R}^d`: positions are vectors and errors are differences."""

    def __init__(self, dimension: int = 1) -> None:
        self.dimension = int(dimension)

    def difference(self, position: FloatArray, reference: FloatArray) -> FloatArray:
        return position - reference

    def retract(self, reference: FloatArray, error: FloatArray) -> FloatArray:
        return reference + error

    def translation(self, position: FloatArray) -> FloatArray:
        return position

    def __eq__(self, other: object) -> bool:
        """No state: equal to any Euclidean space of the same dimension."""
        return (
            isinstance(other, EuclideanSpace)  # for the type checker; the next test decides
            and type(other) is type(self)
            and other.dimension == self.dimension
        )

    def __hash__(self) -> int:
        return hash((type(self), self.dimension))

    def __repr__(self) -> str:
        return f"EuclideanSpace({self.dimension})"


def pose_array(rotation: FloatArray, translation: FloatArray) -> FloatArray:
    """The 3 x 4 array ``[R | p]`` that :class:`PoseSpace` uses for a pose."""
    pose = np.empty((3, 4))
    pose[:, :3] = rotation
    pose[:, 3] = translation
    return pose


class PoseSpace(TaskSpace):
    """Poses of a frame in the world; errors (translation, rotation vector) in world axes."""

    dimension = 6

    def difference(self, position: FloatArray, reference: FloatArray) -> FloatArray:
        if position.shape != _POSE_SHAPE or reference.shape != _POSE_SHAPE:
            raise DimensionError("pose", position.shape, "(3, 4) arrays [R | p]")
        return _pose_difference(position, reference)

    def retract(self, reference: FloatArray, error: FloatArray) -> FloatArray:
        return _pose_retract(reference, error)

    def translation(self, position: FloatArray) -> FloatArray:
        return position[:, 3]

    def __eq__(self, other: object) -> bool:
        """No state: all pose spaces are equal."""
        return type(other) is type(self)

    def __hash__(self) -> int:
        return hash(type(self))

    def __repr__(self) -> str:
        return "PoseSpace()"
