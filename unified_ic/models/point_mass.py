"""The paper's 1-DoF mass (or a d-dimensional point mass) as a task model."""

from __future__ import annotations

import numpy as np

from unified_ic.models.base import TaskModel, TaskSpaceDynamics
from unified_ic.validation import FloatArray, check_positive

__all__ = ["PointMassModel"]


class PointMassModel(TaskModel):
    """A point mass whose configuration is its task position: J = I, Lambda = m I.

    There is no gravity along the task (the paper's case study) and no null space.

    Args:
        mass: :math:`m` [kg].
        dimension: Number of axes.
    """

    def __init__(self, mass: float, dimension: int = 1) -> None:
        self.mass = check_positive("mass", mass)
        self.nq = self.nv = self.dimension = int(dimension)
        eye = np.eye(self.dimension)
        self._jacobian = eye
        self._inertia = self.mass * eye
        self._inverse = eye / self.mass
        self._zeros = np.zeros(self.dimension)

    def joint_terms(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:math:`(M, g) = (m I, 0)` at any ``q``."""
        return self._inertia, self._zeros

    def compute(self, q: FloatArray, v: FloatArray) -> TaskSpaceDynamics:
        position = np.array(q, dtype=float).reshape(self.dimension)
        return TaskSpaceDynamics(
            position,
            None,
            self._jacobian,
            self._zeros,
            self._inverse,
            self._zeros,
            self._inertia,
            self._inverse,
            self.joint_terms,
            position,
        )
