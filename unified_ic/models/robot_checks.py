"""The checks of a robot file against the model Pinocchio builds of its URDF: the arm's joints,
enough of them for the pose task, the home posture inside the joint limits."""

from __future__ import annotations

from typing import TYPE_CHECKING

import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.robots.settings import SettingsFileError
from unified_ic.validation import FloatArray

if TYPE_CHECKING:
    from unified_ic.robots.settings import RobotSettings

__all__ = ["check_home", "check_joints"]


def check_joints(model: pin.Model, settings: RobotSettings, where: str, dimension: int) -> None:
    """``joints.arm`` names the movable joints the model keeps, in order, and at least the
    ``dimension`` the task needs; ``where`` names the robot file in the messages."""
    given = list(settings.arm_joints)
    names = [model.names[i] for i in range(1, model.njoints)]
    if names != given:  # name the first that differs: a long list is cut in the message
        index = next(
            (i for i, (a, b) in enumerate(zip(given, names, strict=False)) if a != b),
            min(len(given), len(names)),
        )
        wanted = repr(names[index]) if index < len(names) else "no more joints"
        raise InvalidParameterError(
            f"joints.arm[{index}]", given[index] if index < len(given) else None,
            f"{wanted}: the movable joints the model keeps are {names}",
        )  # fmt: skip
    if model.nv < dimension:
        raise SettingsFileError(
            where, f"the pose task needs {dimension} joints, this arm has {model.nv} "
            f"(joints.arm: {', '.join(given)})",
        )  # fmt: skip


def check_home(settings: RobotSettings, lower: FloatArray, upper: FloatArray, where: str) -> None:
    """The home posture inside the joint limits ``lower`` and ``upper`` (a continuous joint
    has none: infinite limits)."""
    for index, angle in enumerate(settings.home):
        if not lower[index] <= angle <= upper[index]:
            raise InvalidParameterError(
                f"joints.home[{index}] of {where}", angle,
                f"a position within the limits of {settings.arm_joints[index]}, "
                f"{lower[index]:.6g} to {upper[index]:.6g}",
            )  # fmt: skip
