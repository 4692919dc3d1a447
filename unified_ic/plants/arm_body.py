"""The arm's body in PyBullet: its derived URDF loaded and prepared for torque control."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from unified_ic.models.robot import RobotModel
from unified_ic.plants._pybullet import pybullet, stdout_to_stderr
from unified_ic.validation import FloatArray

__all__ = ["ArmBody", "load_arm", "wrist_wrench"]


class ArmBody(NamedTuple):
    """PyBullet's handles of a loaded arm.

    Attributes:
        body: The multibody's id.
        arm_indices: PyBullet's joint index of each of the robot's arm joints, in its order.
        tool_link: The probe's link index (its joint is the wrist sensor's mount).
        link_names: Each link's name by PyBullet's link index (-1: the base).
    """

    body: int
    arm_indices: list[int]
    tool_link: int
    link_names: dict[int, str]


def load_arm(
    client: int,
    robot: RobotModel,
    *,
    coulomb: FloatArray,
    payload_mass: float = 0.0,
    visual: bool = False,
) -> ArmBody:
    r"""Load ``robot``'s derived URDF with the file's inertias, fixed base, and prepare it:
    PyBullet's default joint and link damping zeroed, the probe's friction neutral (PyBullet
    multiplies the two bodies' coefficients), ``payload_mass`` [kg] added to the probe, the
    velocity motors turned into Coulomb friction (target 0, maximum force ``coulomb``
    [N m], a constraint, so the arm truly sticks), and the probe mount's force/torque sensor
    on. Its visual meshes are loaded only when ``visual`` (for PyBullet's own window): they
    do not take part in the physics and cost most of the loading time."""
    settings = robot.settings
    flags = pybullet.URDF_USE_INERTIA_FROM_FILE
    if not visual:
        flags |= pybullet.URDF_IGNORE_VISUAL_SHAPES
    with stdout_to_stderr():  # PyBullet's loader warnings never mix with the output
        body = pybullet.loadURDF(
            str(robot.urdf_path), useFixedBase=True, flags=flags, physicsClientId=client
        )
    joints: dict[str, int] = {}
    links: dict[str, int] = {pybullet.getBodyInfo(body, physicsClientId=client)[0].decode(): -1}
    for index in range(pybullet.getNumJoints(body, physicsClientId=client)):
        info = pybullet.getJointInfo(body, index, physicsClientId=client)
        joints[info[1].decode()] = index
        links[info[12].decode()] = index
    arm_indices = [joints[name] for name in settings.arm_joints]
    tool_link = links[settings.tool.name]
    for link in range(-1, len(joints)):
        pybullet.changeDynamics(
            body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
            physicsClientId=client,
        )  # fmt: skip
    pybullet.changeDynamics(body, tool_link, lateralFriction=1.0, physicsClientId=client)
    if payload_mass > 0.0:
        pybullet.changeDynamics(
            body, tool_link, mass=settings.tool.mass + payload_mass, physicsClientId=client
        )
    pybullet.setJointMotorControlArray(
        body, arm_indices, pybullet.VELOCITY_CONTROL, targetVelocities=[0.0] * len(arm_indices),
        forces=[float(f) for f in coulomb], physicsClientId=client,
    )  # fmt: skip
    pybullet.enableJointForceTorqueSensor(body, tool_link, True, physicsClientId=client)
    return ArmBody(body, arm_indices, tool_link, {index: name for name, index in links.items()})


def wrist_wrench(
    reaction: tuple[float, ...], orientation: tuple[float, ...], tool_weight: float
) -> FloatArray:
    """The environment's wrench on the probe (world frame, at its centre) [N, N m] from the
    mount's ``reaction`` (PyBullet's joint reaction: the hand's wrench on the probe, in the
    probe's frame) and the probe's ``orientation`` (quaternion), tared for the probe's weight
    ``tool_weight`` (its z component [N]): at rest the environment's wrench balances the
    hand's and the weight, so it is :math:`-R f - m g` and :math:`-R m`."""
    r = pybullet.getMatrixFromQuaternion(orientation)  # row-major, world from probe
    fx, fy, fz, mx, my, mz = reaction
    return np.array(  # in plain floats: faster than numpy on 3-vectors
        [
            -(r[0] * fx + r[1] * fy + r[2] * fz),
            -(r[3] * fx + r[4] * fy + r[5] * fz),
            -(r[6] * fx + r[7] * fy + r[8] * fz) - tool_weight,
            -(r[0] * mx + r[1] * my + r[2] * mz),
            -(r[3] * mx + r[4] * my + r[5] * mz),
            -(r[6] * mx + r[7] * my + r[8] * mz),
        ]
    )
