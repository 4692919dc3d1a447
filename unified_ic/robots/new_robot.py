"""A new robot file from a URDF (``unified-ic robots --new``): the arm's joints, its limits,
the joints to weld, and the file's text.

The arm is the chain of movable joints from the URDF's root to the tool's link (or the
joints ``--arm-joints`` names, all on that chain); every other movable joint is welded at
0, or at the limit nearest to it. The torque and velocity limits are the URDF's
(``<limit effort velocity>``); the torque-rate limit and the friction are assumed (a URDF
has no rate limit, and rarely a measured friction) and the file says so. The home posture
is :func:`unified_ic.models.home.find_home`'s.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.robots.settings import RobotSettings, SettingsFileError, ToolSettings

__all__ = [
    "ASSUMED_TORQUE_RATE",
    "UrdfJoint",
    "draft_settings",
    "urdf_joints",
    "urdf_reference",
    "with_home",
]

#: The torque-rate limit [N m/s] a new robot file assumes (the Panda's: no URDF gives one).
ASSUMED_TORQUE_RATE = 1000.0
#: The Coulomb friction a new robot file assumes where the URDF gives none, as a fraction
#: of each joint's effort limit, and the viscous friction [N m s/rad] it assumes.
ASSUMED_COULOMB_FRACTION = 0.015
ASSUMED_VISCOUS = 0.1
#: The probe of a new robot file: radius [m] and mass [kg] (the shipped files').
PROBE_RADIUS = 0.015
PROBE_MASS = 0.1

_MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    """A joint of a URDF as a robot file needs it (limits 0 when the URDF has none)."""

    name: str
    kind: str
    parent: str
    child: str
    lower: float
    upper: float
    effort: float
    velocity: float
    friction: float

    @property
    def movable(self) -> bool:
        return self.kind in _MOVABLE


def _attribute(element: ET.Element | None, name: str) -> float:
    try:
        value = float(element.get(name, "0")) if element is not None else 0.0
    except ValueError:
        return math.nan
    return value


def urdf_joints(path: Path) -> tuple[dict[str, UrdfJoint], list[str]]:
    """The joints of the URDF at ``path`` by name, and its links' names."""
    try:
        root = ET.parse(path).getroot()
    except OSError as error:
        raise SettingsFileError(path, f"cannot be read ({error.strerror})") from None
    except ET.ParseError as error:
        raise SettingsFileError(path, f"is not valid URDF XML ({error})") from None
    joints = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        limit, dynamics = joint.find("limit"), joint.find("dynamics")
        joints[str(joint.get("name"))] = UrdfJoint(
            str(joint.get("name")), str(joint.get("type")),
            "" if parent is None else str(parent.get("link")),
            "" if child is None else str(child.get("link")),
            _attribute(limit, "lower"), _attribute(limit, "upper"), _attribute(limit, "effort"),
            _attribute(limit, "velocity"), _attribute(dynamics, "friction"),
        )  # fmt: skip
    return joints, [str(link.get("name")) for link in root.findall("link")]


def _chain(joints: dict[str, UrdfJoint], links: list[str], tool: str) -> list[UrdfJoint]:
    """The joints from the root to ``tool``, in order."""
    if tool not in links:
        raise UnknownNameError("tool link (--tool)", tool, links)
    by_child = {joint.child: joint for joint in joints.values()}
    chain, link = [], tool
    while link in by_child:
        chain.append(by_child[link])
        link = by_child[link].parent
    return chain[::-1]


def arm_joints(
    joints: dict[str, UrdfJoint], links: list[str], tool: str, given: Sequence[str] | None
) -> list[UrdfJoint]:
    """The arm: the movable joints on the chain to ``tool``, or the ``given`` ones of them
    in chain order; at least 6 (the pose task's)."""
    chain = [joint for joint in _chain(joints, links, tool) if joint.movable]
    names = [joint.name for joint in chain]
    if given:
        for name in given:
            if name not in names:
                raise InvalidParameterError(
                    "--arm-joints", name,
                    f"a movable joint on the chain to {tool}: {', '.join(names) or 'none'}",
                )  # fmt: skip
        chain = [joint for joint in chain if joint.name in given]
    if len(chain) < 6:
        raise InvalidParameterError(
            "--tool" if not given else "--arm-joints", tool if not given else list(given),
            f"an arm of at least 6 movable joints up to the tool (the pose task needs 6; the "
            f"chain to {tool} has {', '.join(names) or 'none'})",
        )  # fmt: skip
    for joint in chain:
        for limit in ("effort", "velocity"):
            if not getattr(joint, limit) > 0.0:
                raise InvalidParameterError(
                    f"the URDF's <limit {limit}> of {joint.name}", getattr(joint, limit),
                    f"a number > 0 (the robot file's {limit} limit; add it to the URDF)",
                )  # fmt: skip
    return chain


def _locked(
    joints: dict[str, UrdfJoint], arm: Sequence[UrdfJoint]
) -> tuple[tuple[str, float], ...]:
    """Every movable joint off the arm, at 0 or the limit nearest to it."""
    names = {joint.name for joint in arm}
    locked = []
    for joint in joints.values():
        if joint.movable and joint.name not in names:
            position = 0.0
            if joint.kind != "continuous" and joint.lower <= joint.upper:
                position = min(max(0.0, joint.lower), joint.upper)
            locked.append((joint.name, position))
    return tuple(locked)


def urdf_reference(path: Path) -> tuple[str, str]:
    """``(package, file)`` of a URDF inside an installed distribution's ``share/<package>``
    folder (so that the robot file finds it on any install), else ``("", absolute path)``."""
    from unified_ic.robots.urdf import package_share

    path = path.resolve()
    for index, part in enumerate(path.parts[:-2]):
        if part == "share":
            package = path.parts[index + 1]
            try:
                share = package_share(package)
            except SettingsFileError:
                continue
            if share.resolve() == Path(*path.parts[: index + 1]):
                return package, str(Path(*path.parts[index + 2 :]).as_posix())
    return "", str(path)


def draft_settings(
    urdf: Path,
    tool: str,
    offset: Sequence[float],
    given_joints: Sequence[str] | None,
    name: str,
    source: str,
) -> RobotSettings:
    """The robot file's settings before its home is found: the arm up to ``tool``, its
    limits, the welded joints and the probe at ``offset`` [m] in ``tool``'s frame; the home
    at 0 (or the nearest limit) for every arm joint."""
    joints, links = urdf_joints(urdf)
    arm = arm_joints(joints, links, tool, given_joints)
    package, file = urdf_reference(urdf)
    probe = "probe" if "probe" not in links else "unified_ic_probe"
    home = tuple(
        0.0 if j.kind == "continuous" else min(max(0.0, j.lower), j.upper) for j in arm
    )  # fmt: skip
    effort = tuple(joint.effort for joint in arm)
    return RobotSettings(
        name=name,
        description=f"{urdf.name} up to {tool} with a {PROBE_RADIUS * 1e3:g} mm spherical "
        "probe (unified-ic robots --new)",
        urdf_package=package,
        urdf_file=file,
        arm_joints=tuple(joint.name for joint in arm),
        locked_joints=_locked(joints, arm),
        home=home,
        torque_limit=effort,
        torque_rate_limit=tuple(ASSUMED_TORQUE_RATE for _ in arm),
        velocity_limit=tuple(joint.velocity for joint in arm),
        coulomb_friction=tuple(
            j.friction if j.friction > 0.0 else ASSUMED_COULOMB_FRACTION * j.effort for j in arm
        ),
        viscous_friction=tuple(ASSUMED_VISCOUS for _ in arm),
        tool=ToolSettings(probe, tool, (offset[0], offset[1], offset[2]), PROBE_RADIUS, PROBE_MASS),
        task_frame=probe,
        source=source,
    )


def with_home(settings: RobotSettings, home: Sequence[float]) -> RobotSettings:
    """``settings`` with the home posture ``home`` [rad]."""
    return replace(settings, home=tuple(float(v) for v in home))
