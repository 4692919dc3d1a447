"""Task-space models: a robot arm through Pinocchio, and the paper's point mass."""

from unified_ic.models.base import (
    TaskModel,
    TaskSpaceDynamics,
    regularized_task_inertia,
    symmetrize_upper,
)
from unified_ic.models.point_mass import PointMassModel
from unified_ic.models.robot import RobotModel

__all__ = [
    "PointMassModel",
    "RobotModel",
    "TaskModel",
    "TaskSpaceDynamics",
    "regularized_task_inertia",
    "symmetrize_upper",
]
