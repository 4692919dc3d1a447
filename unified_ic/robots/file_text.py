"""The text of a new robot file (``unified-ic robots --new``): every entry with a comment
saying where it comes from, the URDF's values apart from the assumed ones."""

from __future__ import annotations

import json
import textwrap
from collections.abc import Sequence
from pathlib import Path

from unified_ic.robots.new_robot import (
    ASSUMED_COULOMB_FRACTION,
    ASSUMED_TORQUE_RATE,
    ASSUMED_VISCOUS,
    urdf_joints,
)
from unified_ic.robots.settings import RobotSettings

__all__ = ["friction_from_urdf", "robot_file_text"]


def _numbers(values: Sequence[float]) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _string(text: str) -> str:
    return json.dumps(text)  # a JSON string is a TOML basic string


def _names(values: Sequence[str]) -> str:
    return "[" + ", ".join(_string(v) for v in values) + "]"


def _comment(text: str) -> str:
    return "\n".join("# " + line for line in textwrap.wrap(text, 94))


def friction_from_urdf(urdf: Path, arm: Sequence[str]) -> list[str]:
    """The joints of ``arm`` whose Coulomb friction the URDF gives (``<dynamics friction>``)."""
    joints, _ = urdf_joints(urdf)
    return [name for name in arm if joints[name].friction > 0.0]


def robot_file_text(
    settings: RobotSettings,
    command: str,
    home_note: str,
    tool_note: str,
    friction_given: Sequence[str] = (),
) -> str:
    """The robot file of ``settings`` with its comments: how it was made (``command``), how
    the home was found (``home_note``) and the probe placed (``tool_note``);
    ``friction_given`` are the joints whose Coulomb friction is the URDF's."""
    if friction_given:
        coulomb = (
            f"Coulomb: the URDF's <dynamics friction> for {', '.join(friction_given)}, else "
            f"assumed: {ASSUMED_COULOMB_FRACTION:.1%} of the joint's effort limit."
        )
    else:
        coulomb = (
            f"Coulomb: assumed (the URDF gives none), {ASSUMED_COULOMB_FRACTION:.1%} of each "
            "joint's effort limit."
        )
    if settings.urdf_package:
        urdf = f"package = {_string(settings.urdf_package)}\nfile = {_string(settings.urdf_file)}"
    else:
        urdf = f"path = {_string(settings.urdf_file)}"
    locked = "".join(f"{_string(name)} = {value!r}\n" for name, value in settings.locked_joints)
    tool = settings.tool
    return f"""\
{_comment(settings.description + ".")}
{_comment(f"Written by `{command}`.")}
# Units: SI (m, kg, rad, N m, N m s/rad). Check it with `unified-ic robots --check FILE`.

name = {_string(settings.name)}
description = {_string(settings.description)}

[urdf]
{urdf}

[joints]
arm = {_names(settings.arm_joints)}
{_comment(home_note)}
home = {_numbers(settings.home)}
# Effort and velocity limits as in the URDF.
torque_limit = {_numbers(settings.torque_limit)}
velocity_limit = {_numbers(settings.velocity_limit)}
# Assumed (a URDF gives no torque-rate limit): the Panda's {ASSUMED_TORQUE_RATE:g} N m/s.
torque_rate_limit = {_numbers(settings.torque_rate_limit)}

[joints.locked]
# The movable joints off the arm, welded at 0 (or the limit nearest to it).
{locked}
[friction]
# Joint friction of the simulated arm (the controller's model does not know it).
{_comment(coulomb + f" Viscous: assumed {ASSUMED_VISCOUS:g} N m s/rad.")}
coulomb = {_numbers(settings.coulomb_friction)}
viscous = {_numbers(settings.viscous_friction)}

[tool]
{_comment(tool_note)}
name = {_string(tool.name)}
parent = {_string(tool.parent)}
position = {_numbers(tool.position)}
radius = {tool.radius!r}
mass = {tool.mass!r}

[task]
# The controlled frame: the centre of the probe.
frame = {_string(settings.task_frame)}
"""
