"""The table in PyBullet and the contact forces read from it (summed over contact points)."""

from __future__ import annotations

import numpy as np

from unified_ic.plants._pybullet import pybullet
from unified_ic.plants.table import Table
from unified_ic.validation import FloatArray

__all__ = ["probe_wrench", "table_body", "table_forces"]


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


def table_forces(
    client: int, body: int, table: int, tool_link: int
) -> tuple[FloatArray, dict[int, float]]:
    """From one query of the contact points between the robot and the table: the table's
    force on the probe link (world frame) [N], normal and both friction forces of every point
    (in plain floats: a fraction of the array form's cost, in its order of operations), and
    its normal force [N] on each other link that touches it (by link index; -1: the base)."""
    fx = fy = fz = 0.0
    others: dict[int, float] = {}
    for contact in pybullet.getContactPoints(body, table, physicsClientId=client):
        link, normal = contact[3], contact[9]
        if link != tool_link:
            others[link] = others.get(link, 0.0) + normal
            continue
        nx, ny, nz = contact[7]
        first, (ax, ay, az) = contact[10], contact[11]
        second, (bx, by, bz) = contact[12], contact[13]
        fx = (fx + normal * nx) + (first * ax + second * bx)
        fy = (fy + normal * ny) + (first * ay + second * by)
        fz = (fz + normal * nz) + (first * az + second * bz)
    return np.array([fx, fy, fz]), others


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
