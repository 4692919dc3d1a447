"""A new robot file for an arm of a URDF: its settings, a home found for it, its text
(``unified-ic robots --new``).

:func:`~unified_ic.robots.new_robot.draft_settings` reads the arm, its limits and the joints
to weld from the URDF; the probe goes where ``offset`` says or, without one,
:func:`~unified_ic.robots.tool_offset.default_offset` puts it; the home is
:func:`~unified_ic.models.home.find_home`'s on the model of the derived URDF (the one
Pinocchio and the engines load).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models.home import HomeProblem, HomeSearch, Motion, find_home
from unified_ic.robots.collision_shapes import link_boxes
from unified_ic.robots.file_text import friction_from_urdf, robot_file_text
from unified_ic.robots.new_robot import draft_settings, with_home
from unified_ic.robots.settings import RobotSettings
from unified_ic.robots.tool_offset import default_offset
from unified_ic.robots.urdf import derived_urdf

__all__ = ["NewRobotFile", "new_robot_file"]


@dataclass(frozen=True)
class NewRobotFile:
    """A robot file made from a URDF.

    Attributes:
        settings: Its settings (``source`` the file it is meant for).
        text: The file's text, with comments saying how each entry was found.
        search: How its home was found.
    """

    settings: RobotSettings
    text: str
    search: HomeSearch


def _model(settings: RobotSettings) -> tuple[pin.Model, Path]:
    path = derived_urdf(settings)
    return pin.buildModelFromUrdf(str(path)), path


def new_robot_file(
    urdf: Path,
    tool: str,
    motions: Sequence[Motion],
    *,
    out: Path,
    offset: Sequence[float] | None = None,
    arm_joints: Sequence[str] | None = None,
    command: str = "unified-ic robots --new",
) -> NewRobotFile:
    """The robot file for the arm of ``urdf`` up to the link ``tool``, meant to be written at
    ``out`` (its stem is the robot's name), whose home reaches ``motions``.

    Raises:
        SettingsFileError, UnknownNameError, InvalidParameterError: A URDF that cannot be
            read, a link it does not have, an arm of fewer than 6 joints, a joint off the
            chain to the tool, limits the URDF lacks, or no tool-down home found.
    """
    if offset is not None and not np.linalg.norm(np.asarray(offset, float)) > 0.0:
        raise InvalidParameterError(
            "--offset", list(offset), "a probe away from the link's origin (its direction from "
            "the link is the tool axis that points down)",
        )  # fmt: skip
    settings = draft_settings(urdf, tool, offset or (0.0, 0.0, 0.0), arm_joints, out.stem, str(out))
    tool_note = "The probe at --offset, in the frame of its parent link."
    if offset is None:
        model, path = _model(settings)
        position, how = default_offset(model, path, tool, settings.tool.radius, settings.tool.name)
        settings = dataclasses.replace(
            settings, tool=dataclasses.replace(settings.tool, position=position)
        )
        tool_note = f"A rigid spherical probe {how} (robots --new; give --offset to choose)."
    model, path = _model(settings)
    frame = next(
        i for i, f in enumerate(model.frames)
        if f.name == settings.tool.name and f.type == pin.FrameType.BODY
    )  # fmt: skip
    problem = HomeProblem(
        model, frame, np.asarray(settings.tool.position), tuple(motions),
        torque_limit=np.asarray(settings.torque_limit),
        bodies=tuple(link_boxes(model, path, exclude=(settings.tool.name,))),
        friction=np.asarray(settings.coulomb_friction), probe_radius=settings.tool.radius,
    )  # fmt: skip
    search = find_home(problem)
    settings = with_home(settings, [float(v) for v in search.posture])
    data = model.createData()
    pin.forwardKinematics(model, data, problem.configuration(search.posture))
    x, y, z = pin.updateFramePlacement(model, data, frame).translation
    unreached = (
        f"; it does not reach the motion of {', '.join(search.unreached)}" if search.unreached
        else ""
    )  # fmt: skip
    home_note = (
        f"Tool down, found by robots --new (unified_ic.models.home): the probe at ({x:.3f}, "
        f"{y:.3f}, {z:.3f}) m, the Jacobian's conditioning at least {search.conditioning:.3f} "
        f"along the scenarios' motions (a plain inverse kinematics: "
        f"{search.naive_conditioning:.3f}){unreached}."
    )
    friction = friction_from_urdf(urdf, settings.arm_joints)
    text = robot_file_text(settings, command, home_note, tool_note, friction)
    return NewRobotFile(settings, text, search)
