"""The structure and the physical values of a URDF, checked before a model is built from it.

urdfdom (which Pinocchio and PyBullet read URDFs with) drops a link whose mass does not
parse, prints its own errors and builds a different arm; a negative mass or an inertia
tensor no rigid body has gives a model whose mass matrix is not positive definite. Each
such value is named here in one line, with its link or joint: the links and joints one
tree (:func:`check_urdf_tree`: urdfdom builds a different arm from a repeated name or a link
with two parents), every link's ``<inertial>``
(every number finite; on a link that moves, the mass > 0, or exactly 0 with a zero tensor:
a massless link, as the shipped arms have, and the tensor positive semi-definite and
satisfying the triangle inequalities of a physical body), every joint's origin, axis and
limits (finite), and a locked joint's position against its limits. A link welded to the
fixed base (the root, and what fixed or locked joints hold to it) plays no part in the
dynamics: its numbers need only parse.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Collection
from pathlib import Path

import numpy as np

from unified_ic.exceptions import InvalidParameterError
from unified_ic.robots.settings import SettingsFileError

__all__ = [
    "INERTIA_TOLERANCE",
    "check_locked_position",
    "check_urdf_tree",
    "check_urdf_values",
    "moving_links",
]

#: Relative tolerance of the inertia checks (of the tensor's trace): URDF values are
#: rounded, so a body on the border (a rod, a thin plate) may miss it by a rounding error.
INERTIA_TOLERANCE = 1e-6

#: An inertia [kg m^2] below any link's (a 1 g sphere of 1 mm radius has 4e-10): a tensor's
#: rounding noise of this size is no error.
_NEGLIGIBLE_INERTIA = 1e-12

_TENSOR = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _number(where: str, text: str | None) -> float:
    try:
        value = float(text) if text is not None else math.nan
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise InvalidParameterError(where, text, "a finite number")
    return value


def _triple(where: str, text: str | None) -> list[float]:
    """The three numbers of an ``xyz`` or ``rpy`` attribute (absent: zeros)."""
    if text is None:
        return [0.0, 0.0, 0.0]
    parts = text.split()
    values = []
    for part in parts:
        try:
            values.append(float(part))
        except ValueError:
            values.append(math.nan)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InvalidParameterError(where, text, "three finite numbers")
    return values


def _check_origin(where: str, element: ET.Element) -> None:
    origin = element.find("origin")
    if origin is not None:
        for attribute in ("xyz", "rpy"):
            _triple(f"{where} origin {attribute}", origin.get(attribute))


def _check_inertial(where: str, inertial: ET.Element, *, physical: bool) -> None:
    _check_origin(f"{where} <inertial>", inertial)
    mass_element = inertial.find("mass")
    if mass_element is None:
        raise InvalidParameterError(f"{where} <inertial>", "no <mass>", "a <mass value=...>")
    mass = _number(f"{where} mass", mass_element.get("value"))
    tensor_element = inertial.find("inertia")
    if tensor_element is None:
        raise InvalidParameterError(f"{where} <inertial>", "no <inertia>", "an <inertia .../>")
    xx, xy, xz, yy, yz, zz = (
        _number(f"{where} inertia {name}", tensor_element.get(name)) for name in _TENSOR
    )
    tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if not physical:
        return
    shown = {name: tensor_element.get(name) for name in _TENSOR}
    if mass < 0.0 or (mass == 0.0 and np.any(tensor != 0.0)):
        raise InvalidParameterError(
            f"{where} mass", mass, "> 0 (or 0 with a zero inertia tensor: a massless link)"
        )
    scale = max(INERTIA_TOLERANCE * float(np.trace(tensor)), _NEGLIGIBLE_INERTIA)
    moments = np.linalg.eigvalsh(tensor)  # ascending principal moments
    if moments[0] < -scale:
        raise InvalidParameterError(
            f"{where} inertia", shown,
            f"a positive semi-definite tensor (its principal moments are {_moments(moments)})",
        )  # fmt: skip
    if moments[0] + moments[1] < moments[2] - scale:
        raise InvalidParameterError(
            f"{where} inertia", shown,
            "a rigid body's tensor: each principal moment at most the sum of the other two "
            f"(they are {_moments(moments)})",
        )  # fmt: skip


def _moments(moments: np.ndarray) -> str:
    return ", ".join(f"{value:.6g}" for value in moments)


def _check_joint(where: str, joint: ET.Element) -> None:
    _check_origin(where, joint)
    kind = joint.get("type")
    axis = joint.find("axis")
    if axis is not None and kind != "fixed":
        values = _triple(f"{where} axis xyz", axis.get("xyz"))
        if not any(values):
            raise InvalidParameterError(f"{where} axis xyz", axis.get("xyz"), "a non-zero axis")
    limit = joint.find("limit")
    if limit is not None and kind in ("revolute", "prismatic"):
        lower = _number(f"{where} limit lower", limit.get("lower", "0"))
        upper = _number(f"{where} limit upper", limit.get("upper", "0"))
        if lower > upper:
            raise InvalidParameterError(f"{where} limit upper", upper, f">= lower = {lower:g}")
        for name in ("effort", "velocity"):
            if limit.get(name) is not None:
                _number(f"{where} limit {name}", limit.get(name))


def moving_links(root: ET.Element, locked: Collection[str] = ()) -> set[str]:
    """The links of the URDF ``root`` that move on a fixed base: those below a joint that is
    neither fixed nor in ``locked`` (the others are welded to the base, where their inertia
    plays no part)."""
    parent_of = {
        child.get("link"): (parent.get("link"), joint)
        for joint in root.findall("joint")
        for child, parent in [(joint.find("child"), joint.find("parent"))]
        if child is not None and parent is not None
    }
    moving: set[str] = set()
    for link in root.findall("link"):
        name, seen = link.get("name"), set()
        while name in parent_of and name not in seen:  # (a loop is urdfdom's error)
            seen.add(name)
            name, joint = parent_of[name]
            if joint.get("type") != "fixed" and joint.get("name") not in locked:
                moving.add(str(link.get("name")))
                break
    return moving


def check_urdf_tree(root: ET.Element, source: Path) -> None:
    """The links and joints of the URDF ``root`` form one tree: names used once, every joint
    between two links of the file, every link the child of at most one joint, one root.

    Raises:
        SettingsFileError: The first link or joint that breaks it, named.
    """
    for tag in ("link", "joint"):
        names = [element.get("name") for element in root.findall(tag)]
        repeated = sorted({str(name) for name in names if names.count(name) > 1})
        if repeated:
            raise SettingsFileError(source, f"{tag} name {repeated[0]!r} is used more than once")
    links = {link.get("name") for link in root.findall("link")}
    if not links:
        raise SettingsFileError(source, "has no <link>: expected a robot's links and joints")
    parents: dict[str, str] = {}
    for joint in root.findall("joint"):
        ends = [joint.find(end) for end in ("parent", "child")]
        named = [end.get("link") if end is not None else None for end in ends]
        if not all(name in links for name in named):
            raise SettingsFileError(
                source, f"joint {joint.get('name')!r} joins {named[0]!r} to {named[1]!r}: "
                "expected two links of the file",
            )  # fmt: skip
        parent, child = str(named[0]), str(named[1])
        if child in parents:
            raise SettingsFileError(source, f"link {child!r} is the child of two joints")
        parents[child] = parent
    roots = sorted(str(name) for name in links - set(parents))
    if len(roots) != 1:  # none: a loop; several: parts not joined
        raise SettingsFileError(
            source, f"the links form no single tree: its roots would be {roots or 'none'}"
        )
    reached, frontier = set(roots), list(roots)
    while frontier:
        parent = frontier.pop()
        children = [child for child, above in parents.items() if above == parent]
        reached.update(children)
        frontier.extend(children)
    if reached != links:  # a loop apart from the root's tree
        loop = sorted(str(name) for name in links - reached)
        raise SettingsFileError(
            source, f"the links {', '.join(loop)} hang in a loop, not from the root {roots[0]!r}"
        )


def check_urdf_values(root: ET.Element, source: Path, locked: Collection[str] = ()) -> None:
    """Check the values of the URDF ``root`` (read from ``source``, with the joints
    ``locked`` to be welded): see the module's docstring. Every number must be finite; the
    physical checks of an inertial apply to the links that move (:func:`moving_links`).

    Raises:
        InvalidParameterError: The first bad value, named with its link or joint.
    """
    moving = moving_links(root, locked)
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            name = link.get("name")
            _check_inertial(f"{source.name}: link {name!r}", inertial, physical=name in moving)
    for joint in root.findall("joint"):
        _check_joint(f"{source.name}: joint {joint.get('name')!r}", joint)


def check_locked_position(joint: ET.Element, name: str, position: float, where: str) -> None:
    """A locked revolute or prismatic ``joint`` (the URDF element) held at ``position``
    [rad or m] inside its limits (a continuous joint has none); ``where`` names the robot
    file in the message."""
    limit = joint.find("limit")
    if joint.get("type") not in ("revolute", "prismatic") or limit is None:
        return
    lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
    if not lower <= position <= upper:
        raise InvalidParameterError(
            f"joints.locked.{name} of {where}", position,
            f"a position within the joint's limits {lower:g} to {upper:g}",
        )  # fmt: skip
