"""The collision shapes of a URDF's links: how far each reaches along a direction, and a
bounding box of each moving link (what the home search keeps off the table)."""

from __future__ import annotations

import functools
import itertools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from unified_ic.validation import FloatArray

__all__ = ["LinkBox", "link_boxes", "origin", "support"]


def origin(element: ET.Element) -> pin.SE3:
    """The placement of an element's ``<origin>`` (identity without one)."""
    origin = element.find("origin")
    xyz = [
        float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()
    ]
    rpy = [
        float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()
    ]
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def support(geometry: ET.Element, placement: pin.SE3, direction: FloatArray) -> float | None:
    """The farthest point of a collision shape along ``direction`` (in the frame the shape's
    ``placement`` is given in), or ``None`` for a mesh that cannot be read."""
    rotation, center = placement.rotation, placement.translation
    base = float(center @ direction)
    local = rotation.T @ direction
    shape = next(iter(geometry), None)
    if shape is None:
        return base
    if shape.tag == "sphere":
        return base + float(shape.get("radius", "0"))
    if shape.tag == "box":
        half = 0.5 * np.array([float(v) for v in shape.get("size", "0 0 0").split()])
        return base + float(np.abs(local) @ half)
    if shape.tag == "cylinder":
        along = abs(float(local[2]))
        radius, length = float(shape.get("radius", "0")), float(shape.get("length", "0"))
        return base + 0.5 * length * along + radius * float(np.sqrt(max(0.0, 1.0 - along**2)))
    if shape.tag == "mesh":
        vertices = _vertices(Path(shape.get("filename", "")))
        if vertices is None:
            return None
        scale = np.array([float(v) for v in shape.get("scale", "1 1 1").split()])
        return base + float(((vertices * scale) @ local).max())
    return base


@functools.lru_cache(maxsize=256)
def _vertices(path: Path) -> FloatArray | None:
    try:
        import trimesh

        mesh = trimesh.load(str(path), force="mesh")
        vertices: FloatArray = np.asarray(mesh.vertices, dtype=np.float64)  # type: ignore[attr-defined]
    except Exception:  # a format or file trimesh cannot read: the link's origin counts
        return None
    return vertices if vertices.size else None


@dataclass(frozen=True)
class LinkBox:
    """A box around a link's collision shapes, in its joint's frame, cut into slices along
    its longest side (so that a long link leaning over a table's edge is not taken for one
    that lies on it).

    Attributes:
        joint: The Pinocchio joint the link moves with.
        corners: Each slice's 8 corners in that joint's frame [m], shape (slices, 8, 3).
        link: The link's name.
    """

    joint: int
    corners: FloatArray
    link: str


def link_boxes(model: pin.Model, urdf: Path, exclude: tuple[str, ...] = ()) -> list[LinkBox]:
    """A :class:`LinkBox` for each link of the (derived) URDF ``urdf`` that has collision
    shapes and moves (the links welded to the base stay out), but those of ``exclude``: the
    box, along its joint frame's axes, that bounds its shapes (a mesh that cannot be read
    counts by its origin)."""
    frames = {f.name: f for f in model.frames if f.type == pin.FrameType.BODY}
    axes = np.vstack([np.eye(3), -np.eye(3)])
    boxes = []
    for link in ET.parse(urdf).getroot().findall("link"):
        name = str(link.get("name"))
        frame = frames.get(name)
        if frame is None or frame.parentJoint == 0 or name in exclude:
            continue
        reach = np.full(6, -np.inf)
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            if geometry is None:
                continue
            placement = frame.placement * origin(collision)
            for index, axis in enumerate(axes):
                extent = support(geometry, placement, axis)
                if extent is None:
                    extent = float(placement.translation @ axis)
                reach[index] = max(reach[index], extent)
        if np.all(np.isfinite(reach)):
            boxes.append(LinkBox(frame.parentJoint, _slices(-reach[3:], reach[:3]), name))
    return boxes


#: The longest side [m] of a slice of a link's box, and the most slices of one link.
SLICE_M = 0.05
MAX_SLICES = 12


def _slices(low: FloatArray, high: FloatArray) -> FloatArray:
    """The corners, shape (slices, 8, 3), of the box ``low``..``high`` cut across its longest
    side into slices of at most :data:`SLICE_M` (at most :data:`MAX_SLICES`)."""
    axis = int(np.argmax(high - low))
    count = int(min(MAX_SLICES, max(1, np.ceil((high[axis] - low[axis]) / SLICE_M))))
    cuts = np.linspace(low[axis], high[axis], count + 1)
    slices = []
    for start, end in itertools.pairwise(cuts):
        a, b = low.copy(), high.copy()
        a[axis], b[axis] = start, end
        slices.append([[(a, b)[(i >> k) & 1][k] for k in range(3)] for i in range(8)])
    return np.array(slices)
