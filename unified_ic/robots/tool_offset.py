"""Where a new robot file puts its probe when ``--offset`` is not given: out along the tool
link's approach axis, beyond everything the link carries.

The approach axis is the axis of the tool link's frame (``+-x``, ``+-y`` or ``+-z``) toward
the farthest link it carries (a hand, a gripper, a sensor), or, when it carries none, the
last arm joint's axis pointing away from the joint before it (a bare flange). The probe's
centre goes so far out along it that its lowest point is :data:`PROBE_GAP` beyond every
collision shape rigidly attached to the tool link (its meshes read with trimesh; a mesh that
cannot be read counts by its link's origin), so that the probe is the arm's lowest point
when the tool points down.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from unified_ic.robots.collision_shapes import origin, support
from unified_ic.validation import FloatArray

__all__ = ["PROBE_GAP", "default_offset"]

#: How far the probe's lowest point reaches beyond the tool's other collision shapes [m].
PROBE_GAP = 0.05
_AXES = ("x", "y", "z")


def _link_frames(model: pin.Model) -> dict[str, int]:
    return {f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY}


def _carried(root: ET.Element, tool: str) -> list[str]:
    """The links below ``tool`` in the URDF's tree (every joint of the derived URDF that
    remains between them is fixed or welded)."""
    children: dict[str, list[str]] = {}
    for joint in root.iter("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(str(parent.get("link")), []).append(str(child.get("link")))
    found, stack = [], list(children.get(tool, []))
    while stack:
        link = stack.pop()
        found.append(link)
        stack += children.get(link, [])
    return found


def _direction(
    model: pin.Model, tool_frame: int, carried: list[tuple[str, pin.SE3]]
) -> tuple[FloatArray, str]:
    """The approach axis in the tool frame, and how it was chosen."""
    if carried:
        name, placement = max(carried, key=lambda item: np.linalg.norm(item[1].translation))
        position = placement.translation
        if np.linalg.norm(position) > 1e-6:
            along = int(np.argmax(np.abs(position)))
            toward = np.zeros(3)
            toward[along] = np.sign(position[along])
            mark = "+" if position[along] > 0 else "-"
            return toward, f"its {mark}{_AXES[along]} axis, toward {name}"
    joint = model.frames[tool_frame].parentJoint
    tool_in_joint = model.frames[tool_frame].placement
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    motion = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL)
    column = motion[:, model.joints[joint].idx_v]
    axis = column[3:] if np.linalg.norm(column[3:]) > 0.0 else column[:3]  # revolute or prismatic
    axis = axis / np.linalg.norm(axis)
    # the side of the joint away from the joint before it: along the axis, the tool's origin
    # is farther out than the previous joint's (a projection no rotation about it changes)
    before = model.jointPlacements[joint].actInv(pin.SE3.Identity()).translation
    sign = 1.0 if float(axis @ (tool_in_joint.translation - before)) >= 0.0 else -1.0
    direction = tool_in_joint.rotation.T @ (sign * axis)
    index = int(np.argmax(np.abs(direction)))
    letter = "+" if direction[index] > 0 else "-"
    return direction, f"the axis of {model.names[joint]} ({letter}{_AXES[index]} of the link)"


def default_offset(
    model: pin.Model, urdf: Path, tool: str, radius: float, probe: str
) -> tuple[tuple[float, float, float], str]:
    """The probe's centre in ``tool``'s frame [m] (see the module docstring) on the model of
    the derived URDF ``urdf`` (whose probe link ``probe`` is left out), and a note of how it
    was chosen."""
    root = ET.parse(urdf).getroot()
    frames = _link_frames(model)
    tool_frame = frames[tool]
    joint = model.frames[tool_frame].parentJoint
    tool_placement = model.frames[tool_frame].placement
    rigid = {
        name: tool_placement.actInv(model.frames[index].placement)
        for name, index in frames.items()
        if model.frames[index].parentJoint == joint and name != probe
    }
    carried = [(name, rigid[name]) for name in _carried(root, tool) if name in rigid]
    direction, how = _direction(model, tool_frame, carried)
    reach = max([0.0] + [float(p.translation @ direction) for p in rigid.values()])
    for link in root.findall("link"):
        name = str(link.get("name"))
        if name not in rigid:
            continue
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            if geometry is None:
                continue
            placement = rigid[name] * origin(collision)
            extent = support(geometry, placement, direction)
            reach = max(
                reach, float(placement.translation @ direction) if extent is None else extent
            )
    distance = reach + PROBE_GAP - radius
    offset = tuple(round(float(v), 6) + 0.0 for v in distance * direction)
    note = (
        f"{distance:.3g} m out along {how}: its lowest point {PROBE_GAP * 100:g} cm beyond "
        f"the collision shapes {tool} carries"
    )
    return (offset[0], offset[1], offset[2]), note
