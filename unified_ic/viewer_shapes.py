"""Geometry of the Meshcat scene: the colours of the table's patches and the force arrow."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from unified_ic.validation import FloatArray

__all__ = ["FORCE_SCALE", "arrow_transform", "place_arrow", "stiffness_color", "translation"]

#: Length of the force arrow per newton [m/N].
FORCE_SCALE = 0.01


def stiffness_color(stiffness: float) -> int:
    """A colour for a contact stiffness: red (100 N/m) to blue (1e5 N/m), log scale."""
    fraction = min(max((math.log10(max(stiffness, 1e-9)) - 2.0) / 3.0, 0.0), 1.0)
    red, green, blue = 0.85 - 0.6 * fraction, 0.3 + 0.15 * fraction, 0.25 + 0.6 * fraction
    return (int(red * 255) << 16) | (int(green * 255) << 8) | int(blue * 255)


def arrow_transform(origin: FloatArray, force: FloatArray) -> tuple[FloatArray, float]:
    """The rigid transform of meshcat's unit cylinder (along y, centred) onto the force
    arrow, and the arrow's length (applied as the cylinder's y scale) [m]."""
    length = float(np.linalg.norm(force)) * FORCE_SCALE
    transform = np.eye(4)
    if length < 1e-6:
        transform[:3, 3] = origin
        return transform, 1e-6
    direction = force / np.linalg.norm(force)
    y_axis = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y_axis, direction)
    sine, cosine = float(np.linalg.norm(axis)), float(y_axis @ direction)
    if sine < 1e-9:
        rotation = np.eye(3) if cosine > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = axis / sine
        skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        angle = math.atan2(sine, cosine)
        rotation = np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew
    transform[:3, :3] = rotation
    transform[:3, 3] = origin + 0.5 * length * direction
    return transform, length


def place_arrow(target: Any, transform: FloatArray, length: float) -> None:
    """Put the unit cylinder onto the arrow. Live, the length goes into the transform matrix
    (the server keeps transforms for clients that connect later, not scale properties); in
    an animation frame, which records only position and rotation, into a scale track."""
    if hasattr(target, "current_frame"):
        target.set_transform(transform)
        target.set_property("scale", "vector3", [1.0, length, 1.0])
    else:
        scaled = transform.copy()
        scaled[:3, :3] = transform[:3, :3] @ np.diag([1.0, length, 1.0])
        target.set_transform(scaled)


def translation(x: float, y: float, z: float) -> FloatArray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform
