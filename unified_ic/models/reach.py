r"""Where an arm's tool can go from a posture: inverse kinematics along a motion, and the
Jacobian's conditioning there.

The conditioning of a posture is the smallest singular value of the task Jacobian with its
units made comparable,

.. math::
    \sigma(q) = \sigma_{min}\big(\mathrm{diag}(I_3 / L,\; I_3)\, J(q)\big),

:math:`J` the probe frame's Jacobian in world axes (``LOCAL_WORLD_ALIGNED``), its linear
rows divided by the arm's length :math:`L` (:func:`arm_length`: the sum of the distances
between consecutive joint origins and from the last one to the probe), so that both parts
are radians of tool motion (its rotation, and its displacement in arm lengths) per radian
of joint motion: 0 at a singular posture, about 1 for an arm stretched out at right angles.
A motion is a list of probe offsets from the home position [m] reached in order, the tool
keeping its home orientation (as the scenarios' motions do).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from unified_ic.models.coordinates import JointCoordinates
from unified_ic.robots.collision_shapes import LinkBox
from unified_ic.validation import FloatArray

__all__ = [
    "CONDITIONING_WARNING",
    "Reach",
    "arm_length",
    "conditioning",
    "follow_motion",
    "solve_pose",
]

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The largest position [m] and rotation [rad] error of a reached pose.
POSE_TOLERANCE = 1e-7
#: The conditioning below which a posture is near a singularity: the home search keeps the
#: scenarios' motions above it and the check warns below it (the shipped arms' homes and
#: motions stay above 0.09).
CONDITIONING_WARNING = 0.05
#: Newton steps without halving the error after which :func:`solve_pose` gives up.
STALLED_STEPS = 6
#: The largest step [m] between two postures of a followed motion.
MOTION_STEP_M = 0.02


def arm_length(model: pin.Model, frame: int, configuration: FloatArray) -> float:
    """:math:`L` [m]: the sum of the distances between consecutive joint origins of the
    chain to ``frame`` and from the last joint's origin to the frame (at ``configuration``;
    constant for revolute joints)."""
    data = model.createData()
    pin.forwardKinematics(model, data, configuration)
    points = [data.oMi[j].translation for j in _chain(model, frame)]
    points.append(pin.updateFramePlacement(model, data, frame).translation)
    steps = [np.linalg.norm(b - a) for a, b in itertools.pairwise(points)]
    return float(max(sum(steps), 1e-9))


def _chain(model: pin.Model, frame: int) -> list[int]:
    """The joints from the root to ``frame``'s joint, in order."""
    joint, chain = model.frames[frame].parentJoint, []
    while joint > 0:
        chain.append(joint)
        joint = model.parents[joint]
    return chain[::-1]


def scaled_jacobian(
    model: pin.Model, data: pin.Data, configuration: FloatArray, frame: int, length: float
) -> FloatArray:
    """:math:`\\mathrm{diag}(I_3/L, I_3) J` at ``configuration`` (kinematics updated in
    ``data``)."""
    jacobian = pin.computeFrameJacobian(model, data, configuration, frame, _WORLD_ALIGNED)
    jacobian[:3] /= length
    return jacobian


def conditioning(
    model: pin.Model, data: pin.Data, configuration: FloatArray, frame: int, length: float
) -> float:
    """:math:`\\sigma(q)` of the module docstring (dimensionless)."""
    jacobian = scaled_jacobian(model, data, configuration, frame, length)
    return float(np.linalg.svd(jacobian, compute_uv=False)[-1])


def solve_pose(
    model: pin.Model,
    coordinates: JointCoordinates,
    frame: int,
    target: pin.SE3,
    start: FloatArray,
    limits: tuple[FloatArray, FloatArray],
    length: float,
    iterations: int = 60,
) -> FloatArray | None:
    """The joint angles near ``start`` that put ``frame`` at ``target`` within ``limits``
    (damped Newton steps, clamped to the limits), or ``None`` if they do not converge (or stop
    closing in: a limit or a singularity in the way)."""
    data = model.createData()
    q = np.clip(np.array(start, dtype=float), *limits)
    damping = 1e-8 * np.eye(6)
    best, since = np.inf, 0
    for _ in range(iterations):
        configuration = coordinates.configuration(q)
        pin.computeJointJacobians(model, data, configuration)
        pose = pin.updateFramePlacement(model, data, frame)
        error = np.concatenate(
            [pose.translation - target.translation, pin.log3(pose.rotation @ target.rotation.T)]
        )
        size = np.abs(error).max()
        if size < POSE_TOLERANCE:
            return q
        best, since = (size, 0) if size < 0.5 * best else (best, since + 1)
        if since >= STALLED_STEPS:
            return None
        jacobian = pin.getFrameJacobian(model, data, frame, _WORLD_ALIGNED)
        jacobian[:3] /= length
        error[:3] /= length
        q = np.clip(
            q - jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping, error), *limits
        )
    return None


@dataclass(frozen=True)
class Reach:
    """How a posture follows a motion (:func:`follow_motion`).

    Attributes:
        postures: The joint angles at each step of the motion, the start first [rad].
        conditioning: :math:`\\sigma` at each of them.
        reached: Whether every step was reached within the limits.
        lowest_joint_clearance: The least height [m] of a link (or a joint origin) above
            the floor at any step (``inf`` without a floor).
    """

    postures: tuple[FloatArray, ...]
    conditioning: tuple[float, ...]
    reached: bool
    lowest_joint_clearance: float = float("inf")

    @property
    def worst(self) -> float:
        """The smallest :math:`\\sigma` along the motion (0 if it was not reached)."""
        return min(self.conditioning) if self.reached else 0.0


def motion_steps(offsets: Sequence[Sequence[float]]) -> list[FloatArray]:
    """The probe offsets of a motion from the home position (0, 0, 0) through ``offsets``,
    in steps of at most :data:`MOTION_STEP_M`."""
    last = np.zeros(3)
    points: list[FloatArray] = [last]
    for offset in offsets:
        target = np.asarray(offset, dtype=float)
        count = max(1, int(np.ceil(np.linalg.norm(target - last) / MOTION_STEP_M)))
        points += [last + (target - last) * (i / count) for i in range(1, count + 1)]
        last = target
    return points


def follow_motion(
    model: pin.Model,
    frame: int,
    home: FloatArray,
    offsets: Sequence[Sequence[float]],
    limits: tuple[FloatArray, FloatArray],
    length: float,
    floor: tuple[float, tuple[float, float, float, float]] | None = None,
    bodies: Sequence[LinkBox] | None = None,
) -> Reach:
    """Follow ``offsets`` (:func:`motion_steps`) from the posture ``home`` with the tool's
    home orientation, each step from the last one's posture, within ``limits``; with
    ``floor`` = (height, (x_min, x_max, y_min, y_max)) [m], offsets from the probe at
    ``home`` (a table), also measure how high the links over that rectangle stay above it:
    the lowest corners of the ``bodies`` (boxes around the links' collision shapes), or
    without them the joint origins."""
    coordinates = JointCoordinates(model)
    data = model.createData()
    pin.forwardKinematics(model, data, coordinates.configuration(np.asarray(home, float)))
    start = pin.updateFramePlacement(model, data, frame).copy()
    postures: list[FloatArray] = []
    values: list[float] = []
    q = np.asarray(home, dtype=float)
    clearance = float("inf")
    for offset in motion_steps(offsets):
        target = pin.SE3(start.rotation, start.translation + offset)
        solved = solve_pose(model, coordinates, frame, target, q, limits, length)
        if solved is None:
            return Reach(tuple(postures), tuple(values), False, clearance)
        q = solved
        configuration = coordinates.configuration(q)
        postures.append(q)
        values.append(conditioning(model, data, configuration, frame, length))
        if floor is not None:
            clearance = min(clearance, _clearance(model, data, start.translation, floor, bodies))
    return Reach(tuple(postures), tuple(values), True, clearance)


def _clearance(
    model: pin.Model,
    data: pin.Data,
    origin: FloatArray,
    floor: tuple[float, tuple[float, float, float, float]],
    bodies: Sequence[LinkBox] | None,
) -> float:
    """The least height above the floor of a body over its rectangle (a box's lowest
    corner, or a joint origin without boxes; the kinematics of ``data``, the floor given
    from ``origin``; ``inf`` if none is over it)."""
    height, (x_min, x_max, y_min, y_max) = floor
    if bodies is None:
        point_sets = [data.oMi[j].translation[None, None, :] for j in range(1, model.njoints)]
    else:
        point_sets = [
            b.corners @ data.oMi[b.joint].rotation.T + data.oMi[b.joint].translation for b in bodies
        ]
    lowest = float("inf")
    for points in point_sets:  # (slices, corners, 3)
        low, high = points.min(axis=1) - origin, points.max(axis=1) - origin
        over = (low[:, 0] <= x_max) & (high[:, 0] >= x_min)
        over &= (low[:, 1] <= y_max) & (high[:, 1] >= y_min)
        if over.any():
            lowest = min(lowest, float(low[over, 2].min()) - height)
    return lowest
