"""Loading a robot file as its task model: the settings, the derived URDF and Pinocchio."""

from __future__ import annotations

import pinocchio as pin

from unified_ic.models.robot import RobotModel
from unified_ic.robots import robot_settings, warn_links_without_inertia
from unified_ic.robots.urdf import derived_urdf

__all__ = ["load_robot"]


def load_robot(
    name: str,
    *,
    inertia_scale: float = 1.0,
    max_task_mass: float | None = None,
    max_task_inertia: float | None = None,
) -> RobotModel:
    """Load robot ``name`` as a :class:`RobotModel` (its ``.model`` is the pinocchio.Model).

    Args:
        name: One of :func:`~unified_ic.robots.available_robots`, or the path of a robot file.
        inertia_scale: Scale every link's mass and inertia (a controller model with
            uncertainty, like the paper's m_hat = 0.8 m).
        max_task_mass: Largest apparent mass [kg] of the task frame: the bound on the task
            inertia near singularities (default 10x the home posture's, see
            :class:`RobotModel`).
        max_task_inertia: Largest apparent rotational inertia [kg m^2] (default likewise).
    """
    settings = robot_settings(name)
    path = derived_urdf(settings)
    warn_links_without_inertia(name)
    model = pin.buildModelFromUrdf(str(path))
    return RobotModel(
        settings, model, path, inertia_scale=inertia_scale, max_task_mass=max_task_mass,
        max_task_inertia=max_task_inertia,
    )  # fmt: skip
