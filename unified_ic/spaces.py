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
  exact for the translation and to first order in the rotation error.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import DimensionError
from unified_ic.validation import FloatArray

__all__ = ["EuclideanSpace", "PoseSpace", "TaskSpace", "pose_array"]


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
        if position.shape != (3, 4) or reference.shape != (3, 4):
            raise DimensionError("pose", position.shape, "(3, 4) arrays [R | p]")
        error = np.empty(6)
        error[:3] = position[:, 3] - reference[:, 3]
        error[3:] = pin.log3(position[:, :3] @ reference[:, :3].T)
        return error

    def retract(self, reference: FloatArray, error: FloatArray) -> FloatArray:
        pose = np.empty((3, 4))
        pose[:, :3] = pin.exp3(error[3:]) @ reference[:, :3]
        pose[:, 3] = reference[:, 3] + error[:3]
        return pose

    def translation(self, position: FloatArray) -> FloatArray:
        return position[:, 3]

    def __repr__(self) -> str:
        return "PoseSpace()"
