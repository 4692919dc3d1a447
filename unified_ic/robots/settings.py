"""Robot settings files (robots/<name>.toml), parsed and validated."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeGuard

from unified_ic.exceptions import InvalidParameterError, UnifiedICError, UnknownNameError

__all__ = ["RobotSettings", "SettingsFileError", "ToolSettings", "parse_robot_settings"]


class SettingsFileError(UnifiedICError, ValueError):
    """A settings or scenario file cannot be read or has the wrong structure."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{path}: {problem}")

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:  # picklable across processes
        return (type(self), (self.path, self.problem))


@dataclass(frozen=True)
class ToolSettings:
    """A spherical probe rigidly mounted on a robot link.

    Attributes:
        name: Name of the tool link and of its frame.
        parent: Link the tool is mounted on.
        position: Sphere centre in the parent link frame [m].
        radius: Sphere radius [m].
        mass: Tool mass [kg] (a solid sphere for its inertia).
    """

    name: str
    parent: str
    position: tuple[float, float, float]
    radius: float
    mass: float


@dataclass(frozen=True)
class RobotSettings:
    """Everything unified_ic needs to know about a robot beyond its URDF.

    Attributes:
        name: Robot name (the settings file's stem).
        description: One line for listings.
        urdf_package: Installed distribution that ships the URDF ("" for a URDF by path).
        urdf_file: URDF path inside that distribution's ``share/<package>`` folder (or, for a
            distribution without one, among its installed files), or (without a package)
            the URDF's path, absolute or relative to the settings file's folder.
        arm_joints: Actuated joints, in order.
        locked_joints: Joints welded at a fixed position [m or rad].
        home: Home posture of the arm joints [rad].
        torque_limit: |tau| limits [N m].
        torque_rate_limit: |d tau / dt| limits [N m/s].
        velocity_limit: |dq| limits [rad/s].
        coulomb_friction: Coulomb friction torque of each arm joint [N m].
        viscous_friction: Viscous friction of each arm joint [N m s/rad].
        tool: The probe.
        task_frame: Name of the controlled frame.
        source: The file the settings came from.
    """

    name: str
    description: str
    urdf_package: str
    urdf_file: str
    arm_joints: tuple[str, ...]
    locked_joints: tuple[tuple[str, float], ...]
    home: tuple[float, ...]
    torque_limit: tuple[float, ...]
    torque_rate_limit: tuple[float, ...]
    velocity_limit: tuple[float, ...]
    coulomb_friction: tuple[float, ...]
    viscous_friction: tuple[float, ...]
    tool: ToolSettings
    task_frame: str
    source: str = ""

    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return len(self.arm_joints)


_SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "urdf", "joints", "friction", "tool", "task"),
    "urdf": ("package", "file", "path"),
    "joints": ("arm", "home", "torque_limit", "torque_rate_limit", "velocity_limit", "locked"),
    "friction": ("coulomb", "viscous"),
    "tool": ("name", "parent", "position", "radius", "mass"),
    "task": ("frame",),
}


def _section(path: Path, data: dict[str, Any], name: str) -> dict[str, Any]:
    table = data if name == "" else data.get(name)
    if not isinstance(table, dict):
        raise SettingsFileError(path, f"missing table [{name}]")
    for key in table:
        if key not in _SCHEMA[name]:
            where = f"[{name}]" if name else "the top level"
            raise UnknownNameError(f"key in {where} of {path.name}", key, _SCHEMA[name])
    return table


def _string(path: Path, table: dict[str, Any], key: str, where: str) -> str:
    value = table.get(key)
    if not isinstance(value, str) or not value:
        raise SettingsFileError(path, f"{where}.{key} must be a non-empty string, got {value!r}")
    return value


def _is_finite_number(value: object) -> TypeGuard[int | float]:
    """An int or float (not a bool) that is finite."""
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def _numbers(
    path: Path, table: dict[str, Any], key: str, where: str, length: int, *, minimum: float | None
) -> tuple[float, ...]:
    value = table.get(key)
    if not isinstance(value, list) or len(value) != length:
        raise SettingsFileError(path, f"{where}.{key} must be a list of {length} numbers")
    numbers = []
    for item in value:
        if not _is_finite_number(item):
            raise InvalidParameterError(
                f"{where}.{key} of {path.name}", value, f"{length} finite numbers"
            )
        if minimum is not None and item < minimum:
            raise InvalidParameterError(
                f"{where}.{key} of {path.name}", value, f"numbers >= {minimum:g}"
            )
        numbers.append(float(item))
    return tuple(numbers)


def _positive(path: Path, table: dict[str, Any], key: str, where: str) -> float:
    value = table.get(key)
    if not _is_finite_number(value) or not value > 0:
        raise InvalidParameterError(f"{where}.{key} of {path.name}", value, "a finite number > 0")
    return float(value)


def _joint_names(path: Path, joints: dict[str, Any]) -> tuple[str, ...]:
    arm = joints.get("arm")
    if not isinstance(arm, list) or not arm or not all(isinstance(j, str) and j for j in arm):
        raise SettingsFileError(path, "joints.arm must be a non-empty list of joint names")
    repeated = sorted({name for name in arm if arm.count(name) > 1})
    if repeated:
        raise InvalidParameterError(
            f"joints.arm of {path.name}", arm, f"each joint once ({', '.join(repeated)} repeated)"
        )
    return tuple(arm)


def _locked_joints(
    path: Path, joints: dict[str, Any], arm: tuple[str, ...]
) -> tuple[tuple[str, float], ...]:
    locked = joints.get("locked", {})
    if not isinstance(locked, dict):
        raise SettingsFileError(path, "[joints.locked] must map joint names to positions")
    for name, value in locked.items():
        if not _is_finite_number(value):
            raise InvalidParameterError(
                f"joints.locked.{name} of {path.name}", value, "a finite position [m or rad]"
            )
        if name in arm:
            raise InvalidParameterError(
                f"joints.locked.{name} of {path.name}", value,
                "a joint that is not in joints.arm (a joint is either actuated or locked)",
            )  # fmt: skip
    return tuple((str(k), float(v)) for k, v in locked.items())


def parse_robot_settings(path: Path) -> RobotSettings:
    """Read and validate a robot settings file.

    Raises:
        SettingsFileError: The file is unreadable, not TOML, or lacks a required entry.
        UnknownNameError: An unknown key (the message lists the known ones).
        InvalidParameterError: A value out of range (negative friction or limit...).
    """
    path = path.resolve()  # the URDF's path is relative to the file's real folder
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))  # a BOM is no error
    except OSError as error:
        raise SettingsFileError(path, f"cannot be read ({error.strerror})") from None
    except tomllib.TOMLDecodeError as error:
        raise SettingsFileError(path, f"is not valid TOML ({error})") from None
    top = _section(path, data, "")
    urdf = _section(path, data, "urdf")
    joints = _section(path, data, "joints")
    friction = _section(path, data, "friction")
    tool = _section(path, data, "tool")
    task = _section(path, data, "task")
    arm = _joint_names(path, joints)
    dof = len(arm)
    locked = _locked_joints(path, joints, arm)
    description = top.get("description", "")
    if not isinstance(description, str):
        raise SettingsFileError(path, f"description must be a string, got {description!r}")
    position = _numbers(path, tool, "position", "tool", 3, minimum=None)
    if ("path" in urdf) == ("package" in urdf or "file" in urdf):
        raise SettingsFileError(
            path, "[urdf] needs either package and file (an installed URDF) or path (a file)"
        )
    if "path" in urdf:
        package, urdf_file = "", str(path.parent / _string(path, urdf, "path", "urdf"))
    else:
        package = _string(path, urdf, "package", "urdf")
        urdf_file = _string(path, urdf, "file", "urdf")
    return RobotSettings(
        name=_string(path, top, "name", "robot"),
        description=description,
        urdf_package=package,
        urdf_file=urdf_file,
        arm_joints=arm,
        locked_joints=locked,
        home=_numbers(path, joints, "home", "joints", dof, minimum=None),
        torque_limit=_numbers(path, joints, "torque_limit", "joints", dof, minimum=1e-12),
        torque_rate_limit=_numbers(path, joints, "torque_rate_limit", "joints", dof, minimum=1e-12),
        velocity_limit=_numbers(path, joints, "velocity_limit", "joints", dof, minimum=1e-12),
        coulomb_friction=_numbers(path, friction, "coulomb", "friction", dof, minimum=0.0),
        viscous_friction=_numbers(path, friction, "viscous", "friction", dof, minimum=0.0),
        tool=ToolSettings(
            name=_string(path, tool, "name", "tool"),
            parent=_string(path, tool, "parent", "tool"),
            position=(position[0], position[1], position[2]),
            radius=_positive(path, tool, "radius", "tool"),
            mass=_positive(path, tool, "mass", "tool"),
        ),
        task_frame=_string(path, task, "frame", "task"),
        source=str(path),
    )
