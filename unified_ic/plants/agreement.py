"""How far the simulated arm is from the controller's model of it, and what the probe feels.

PyBullet and Pinocchio load the same derived URDF (:mod:`unified_ic.robots.urdf`), so their
mass matrices, gravity torques and accelerations agree to rounding; these checks measure it
for any robot (a new robot file is checked before it is trusted), and measure the contact
stiffness the probe feels on a table.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from unified_ic.models.robot import RobotModel
from unified_ic.plants._pybullet import pybullet
from unified_ic.plants.arm_world import ArmTableWorld
from unified_ic.plants.calibration import StiffnessMeasurement, measure_probe_stiffness
from unified_ic.plants.table import Table
from unified_ic.validation import check_positive

__all__ = ["ModelAgreement", "felt_stiffness", "model_agreement"]


@dataclass(frozen=True)
class ModelAgreement:
    """Largest relative errors of PyBullet against Pinocchio over the sampled postures.

    Attributes:
        postures: How many postures were compared.
        mass_matrix: max |M_bullet - M| / max |M|.
        gravity: max |g_bullet - g| / max |g|.
        one_step: max |(v1 - v0) / dt - aba(q, v, tau)| / max |aba|: one step without
            friction from a random velocity with random torques, against Pinocchio's forward
            dynamics (PyBullet's step is semi-implicit Euler: its velocity change is exact).
    """

    postures: int
    mass_matrix: float
    gravity: float
    one_step: float


def _relative(measured: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(measured - expected).max() / max(np.abs(expected).max(), 1e-300))


def model_agreement(
    robot: RobotModel, *, postures: int = 20, spread: float = 0.5, seed: int = 0
) -> ModelAgreement:
    """Compare PyBullet's mass matrix, gravity and one step with Pinocchio's at ``postures``
    random postures within ``spread`` [rad] of the home posture (inside the joint limits)."""
    rng = np.random.default_rng(seed)
    world = ArmTableWorld(robot, None, friction=False)
    data = robot.model.createData()
    client, nv = world.client, robot.nv
    low = np.maximum(robot.lower_limits, robot.home - spread)
    high = np.minimum(robot.upper_limits, robot.home + spread)
    mass_error = gravity_error = step_error = 0.0
    try:
        for _ in range(postures):
            q = low + (high - low) * rng.uniform(size=nv)
            mass, gravity = robot.joint_terms(q)
            bullet_mass = np.array(
                pybullet.calculateMassMatrix(world.body, q.tolist(), physicsClientId=client)
            )
            bullet_gravity = np.array(
                pybullet.calculateInverseDynamics(
                    world.body, q.tolist(), [0.0] * nv, [0.0] * nv, physicsClientId=client
                )
            )
            mass_error = max(mass_error, _relative(bullet_mass, mass))
            gravity_error = max(gravity_error, _relative(bullet_gravity, gravity))
            v = rng.normal(size=nv)
            torque = gravity + 0.05 * np.asarray(robot.settings.torque_limit) * rng.normal(size=nv)
            world.reset(q, v)
            world.step(torque)
            expected = pin.aba(robot.model, data, robot.configuration(q), v, torque)
            step_error = max(
                step_error, _relative((world.read_state()[1] - v) / world.dt, expected)
            )
    finally:
        world.close()
    return ModelAgreement(postures, mass_error, gravity_error, step_error)


def felt_stiffness(
    robot: RobotModel, stiffness: float, forces: Sequence[float]
) -> StiffnessMeasurement:
    """The stiffness the probe feels when it presses with ``forces`` [N] on a table of contact
    stiffness ``stiffness`` [N/m] whose top touches the probe at the home posture (friction
    off; :func:`~unified_ic.plants.calibration.measure_probe_stiffness`)."""
    check_positive("stiffness", stiffness)
    center = robot.frame_pose(robot.home).translation
    table = Table(
        height=float(center[2]) - robot.settings.tool.radius,
        center=(float(center[0]), float(center[1])), size=(0.3, 0.3), stiffness=stiffness,
    )  # fmt: skip
    world = ArmTableWorld(robot, table, friction=False)
    try:
        return measure_probe_stiffness(world, forces)
    finally:
        world.close()
