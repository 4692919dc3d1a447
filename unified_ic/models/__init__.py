"""Task-space models: a robot arm through Pinocchio (:func:`load_robot`), and the paper's
point mass."""

from unified_ic.models.base import (
    TaskInertiaBound,
    TaskModel,
    TaskSpaceDynamics,
    symmetrize_upper,
)
from unified_ic.models.loading import load_robot
from unified_ic.models.point_mass import PointMassModel
from unified_ic.models.robot import HOME_INERTIA_FACTOR, RobotModel

__all__ = [
    "HOME_INERTIA_FACTOR",
    "PointMassModel",
    "RobotModel",
    "TaskInertiaBound",
    "TaskModel",
    "TaskSpaceDynamics",
    "load_robot",
    "symmetrize_upper",
]
