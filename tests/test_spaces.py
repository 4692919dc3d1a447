"""Task spaces: Euclidean and poses; controllers on a pose space."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.controllers import AdmittanceController, HybridController, ImpedanceController
from unified_ic.gains import InertiaShapedGains, TargetImpedance
from unified_ic.spaces import EuclideanSpace, PoseSpace, pose_array
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement


def random_pose(rng):
    return pose_array(pin.exp3(rng.normal(size=3)), rng.normal(size=3))


def test_pose_difference_and_retract_are_inverse(rng):
    space = PoseSpace()
    for _ in range(20):
        reference = random_pose(rng)
        error = rng.normal(size=6) * np.array([1, 1, 1, 0.5, 0.5, 0.5])
        pose = space.retract(reference, error)
        np.testing.assert_allclose(space.difference(pose, reference), error, atol=1e-10)
        np.testing.assert_allclose(pose[:, :3] @ pose[:, :3].T, np.eye(3), atol=1e-12)


def test_pose_error_rate_is_the_twist_difference_to_first_order(rng):
    """d/dt (p - p0, log(R R0^T)) = V - V0 at zero error, where the twist is in world axes."""
    space = PoseSpace()
    reference = random_pose(rng)
    twist = rng.normal(size=6)
    h = 1e-6
    moved = pose_array(pin.exp3(twist[3:] * h) @ reference[:, :3], reference[:, 3] + twist[:3] * h)
    np.testing.assert_allclose(space.difference(moved, reference) / h, twist, rtol=1e-5, atol=1e-8)


def _controllers(space, dt=1e-3):
    stiffness = np.diag([800.0, 800.0, 800.0, 30.0, 30.0, 30.0])
    target = TargetImpedance(None, np.diag([60.0, 60.0, 60.0, 1.0, 1.0, 1.0]), stiffness)
    impedance = ImpedanceController(target, dt, space)
    admittance = AdmittanceController(target, InertiaShapedGains(100.0), dt, space)
    return HybridController(impedance, admittance, 0.02, 0.5)


def test_pose_space_controller_equals_the_euclidean_one_without_rotation(rng):
    """With the orientation at its reference, a pose-space hybrid is the 6-D Euclidean one."""
    pose_hybrid, flat_hybrid = _controllers(PoseSpace()), _controllers(EuclideanSpace(6))
    rotation = pin.exp3(np.array([0.1, -0.2, 0.3]))
    a = rng.normal(size=(6, 6))
    inertia = a @ a.T + 6 * np.eye(6)
    for k in range(60):
        t = k * 1e-3
        position = np.array([0.4, 0.0, 0.3]) + 0.01 * np.sin(0.1 * k) * np.array([1, 2, 3])
        velocity = np.zeros(6)
        velocity[:3] = 0.001 * np.cos(0.1 * k) * np.array([1, 2, 3])
        wrench = WrenchMeasurement(np.concatenate([rng.normal(size=3), np.zeros(3)]))
        reference_position = np.array([0.4, 0.0, 0.29])
        pose_force = pose_hybrid.step(
            t, TaskState(pose_array(rotation, position), velocity, inertia),
            TaskReference(pose_array(rotation, reference_position), np.zeros(6), np.zeros(6)),
            wrench,
        )  # fmt: skip
        flat_reference = np.concatenate([reference_position, np.zeros(3)])
        flat_force = flat_hybrid.step(
            t, TaskState(np.concatenate([position, np.zeros(3)]), velocity, inertia),
            TaskReference(flat_reference, np.zeros(6), np.zeros(6)), wrench,
        )  # fmt: skip
        np.testing.assert_allclose(pose_force, flat_force, rtol=1e-9, atol=1e-9)


def test_pose_space_rejects_other_shapes():
    from unified_ic.exceptions import DimensionError

    with pytest.raises(DimensionError, match="pose"):
        PoseSpace().difference(np.zeros(6), np.zeros(6))
