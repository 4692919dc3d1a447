"""The table in PyBullet and the contact forces read from it (summed over contact points)."""

from __future__ import annotations

import numpy as np

from unified_ic.plants._pybullet import pybullet
from unified_ic.plants.table import Table
from unified_ic.validation import FloatArray

__all__ = ["other_link_forces", "probe_force", "probe_wrench", "table_body"]


def table_body(client: int, table: Table) -> int:
    """A static box whose top face is the table's surface; returns its body id."""
    half = [0.5 * table.size[0], 0.5 * table.size[1], 0.5 * table.thickness]
    shape = pybullet.createCollisionShape(
        pybullet.GEOM_BOX, halfExtents=half, physicsClientId=client
    )
    return int(
        pybullet.createMultiBody(
            baseMass=0.0, baseCollisionShapeIndex=shape,
            basePosition=[table.center[0], table.center[1], table.height - half[2]],
            physicsClientId=client,
        )
    )  # fmt: skip


def probe_force(client: int, body: int, table: int, tool_link: int) -> FloatArray:
    """The table's force on the probe link (world frame) [N]: normal and both friction forces
    of every contact point, in plain floats (three values: a fraction of the array form's
    cost), in the element-wise array form's order of operations."""
    fx = fy = fz = 0.0
    for contact in pybullet.getContactPoints(body, table, tool_link, -1, physicsClientId=client):
        normal, (nx, ny, nz) = contact[9], contact[7]
        first, (ax, ay, az) = contact[10], contact[11]
        second, (bx, by, bz) = contact[12], contact[13]
        fx = (fx + normal * nx) + (first * ax + second * bx)
        fy = (fy + normal * ny) + (first * ay + second * by)
        fz = (fz + normal * nz) + (first * az + second * bz)
    return np.array([fx, fy, fz])


def probe_wrench(
    client: int, body: int, table: int, tool_link: int, center: FloatArray
) -> FloatArray:
    """The table's wrench on the probe link (world frame, about ``center``) [N, N m]."""
    wrench = np.zeros(6)
    for contact in pybullet.getContactPoints(body, table, tool_link, -1, physicsClientId=client):
        force = contact[9] * np.array(contact[7])
        force += contact[10] * np.array(contact[11]) + contact[12] * np.array(contact[13])
        wrench[:3] += force
        wrench[3:] += np.cross(np.array(contact[5]) - center, force)
    return wrench


def other_link_forces(client: int, body: int, table: int, tool_link: int) -> dict[int, float]:
    """The table's normal force [N] on each of the robot's links other than ``tool_link``
    that touches it (by link index; -1 is the base), summed over its contact points."""
    forces: dict[int, float] = {}
    for point in pybullet.getContactPoints(body, table, physicsClientId=client):
        link = point[3]
        if link != tool_link:
            forces[link] = forces.get(link, 0.0) + point[9]
    return forces
