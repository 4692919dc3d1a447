"""Measure the environment stiffness the probe feels: press with known forces, fit."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.gains import damping_for_ratio
from unified_ic.plants.base import ArmWorld
from unified_ic.validation import FloatArray, check_positive

__all__ = ["StiffnessMeasurement", "measure_probe_stiffness"]


@dataclass(frozen=True)
class StiffnessMeasurement:
    """Result of :func:`measure_probe_stiffness`.

    Attributes:
        stiffness: Slope of the least-squares line force = k * penetration + b [N/m] (NaN,
            as the intercept, if there is no line: a contact force or depth not finite, or
            every press at the same depth, as when the probe does not reach the table).
        intercept: Its intercept b [N].
        forces: Measured normal contact forces at rest [N].
        penetrations: Probe penetrations at rest [m].
        sensor_forces: The wrist sensor's normal force at rest [N].
    """

    stiffness: float
    intercept: float
    forces: FloatArray
    penetrations: FloatArray
    sensor_forces: FloatArray


def measure_probe_stiffness(
    world: ArmWorld,
    forces: Sequence[float],
    *,
    settle_time: float = 2.0,
    lateral_stiffness: float = 2000.0,
    rotational_stiffness: float = 50.0,
) -> StiffnessMeasurement:
    """Press the probe down on the surface below it with each force and fit the stiffness.

    The arm is gravity compensated with the world's robot model and pushes with
    :math:`\\tau = g + J^T w`, where :math:`w` is the vertical push plus a PD hold of the
    probe's horizontal position and orientation. The hold's damping is derived from the
    robot's task inertia :math:`\\Lambda` at the start (critical damping of
    :math:`(\\Lambda, K)` with ``lateral_stiffness`` on the three forces and
    ``rotational_stiffness`` on the three moments), so that it suits a heavy arm and a light
    wrist alike. After ``settle_time`` [s] at each force
    the contact force (summed contact points), the penetration and the sensor are read.
    Note that joint friction makes the contact force differ from the commanded push; the
    fit uses the measured contact force.

    Args:
        world: A world with a table under the probe.
        forces: Vertical pushes [N], each > 0.
        settle_time: Time at each force [s].
        lateral_stiffness: PD stiffness holding x, y [N/m].
        rotational_stiffness: PD stiffness holding the orientation [N m/rad].
    """
    if world.table is None:
        raise InvalidParameterError("world.table", None, "a table to press on")
    pushes = [check_positive("force", f) for f in forces]
    if len(pushes) < 2:
        raise InvalidParameterError("forces", list(forces), "at least two forces")
    model = world.robot
    steps = round(check_positive("settle_time", settle_time) / world.dt)
    q, v = world.read_state()
    start = model.compute(q, v)
    if start.rotation is None:
        raise InvalidParameterError("world.robot", model, "a model with an oriented task frame")
    target_xy, target_rotation = start.position[:2].copy(), start.rotation
    lateral = check_positive("lateral_stiffness", lateral_stiffness)
    rotational = check_positive("rotational_stiffness", rotational_stiffness)
    design = np.diag([lateral] * 3 + [rotational] * 3)
    damping = damping_for_ratio(start.task_inertia, design, 1.0)
    stiffness = design.copy()
    stiffness[2, 2] = 0.0  # the push sets the vertical force, the table the position
    measured, depth, sensed = [], [], []
    for push in pushes:
        for _ in range(steps):
            q, v = world.read_state()
            dynamics = model.compute(q, v)
            error = np.zeros(6)
            error[:2] = dynamics.position[:2] - target_xy
            error[3:] = pin.log3(np.asarray(dynamics.rotation) @ target_rotation.T)
            wrench = -stiffness @ error - damping @ (dynamics.jacobian @ v)
            wrench[2] -= push
            world.step(dynamics.gravity + dynamics.jacobian.T @ wrench)
        measured.append(float(world.contact_wrench()[2]))
        depth.append(world.penetration())
        sensed.append(float(world.read_sensor().wrench[2]))
    if not np.all(np.isfinite([*depth, *measured])) or np.ptp(depth) == 0.0:
        slope = intercept = float("nan")  # the press diverged, or never reached the table
    else:
        slope, intercept = np.polyfit(depth, measured, 1)
    return StiffnessMeasurement(
        float(slope), float(intercept), np.array(measured), np.array(depth), np.array(sensed)
    )
