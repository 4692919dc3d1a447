"""The momentum observer: its closed-form response on the simulated arm (PyBullet), the
wrench it recovers, its checks."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.exceptions import InvalidParameterError
from unified_ic.franka.observer import MomentumObserver
from unified_ic.models import load_robot
from unified_ic.plants.engines import arm_world

DT = 1e-3


def _held_run(robot, applied_extra, samples: int, observer: MomentumObserver):
    """The Panda PD-held at home in PyBullet without friction; the world gets the torque
    plus ``applied_extra(q)`` (the external torque), the observer the torque alone."""
    world = arm_world("pybullet", robot, None, dt=DT, friction=False)
    try:
        world.reset()
        residuals, wrenches, applied = [], [], None
        for _ in range(samples):
            q, v = world.read_state()
            residuals.append(observer.update(q, v, applied).copy())
            wrenches.append(observer.wrench(q))
            gravity = robot.joint_terms(q)[1]
            applied = gravity + 100.0 * (robot.home - q) - 10.0 * v
            world.step(applied + applied_extra(q))
        return np.array(residuals), np.array(wrenches)
    finally:
        world.close()


def test_a_constant_external_torque_is_observed_as_the_discrete_first_order_response():
    """r_k = tau_ext (1 - (1 - K_O dt)^k) (the observer's closed form), to 2e-4 N m (PyBullet
    integrates the momentum semi-implicitly, the observer explicitly: measured 1.1e-4)."""
    robot = load_robot("panda")
    external = np.array([1.0, -2.0, 0.5, 1.5, 0.3, -0.2, 0.1])
    residuals, _ = _held_run(robot, lambda q: external, 400, MomentumObserver(robot, DT, 50.0))
    k = np.arange(len(residuals))[:, None]
    expected = external * (1.0 - (1.0 - 50.0 * DT) ** k)
    assert np.abs(residuals - expected).max() < 2e-4
    assert np.abs(residuals[-1] - external).max() < 1e-4


def test_a_wrench_on_the_probe_is_recovered():
    """A wrench F at the probe (as J^T F on the joints, in world axes at the probe centre):
    the observer's wrench converges to F within 1e-3 (relative) after 10 time constants."""
    robot = load_robot("panda")
    wrench = np.array([3.0, -2.0, 12.0, 0.3, -0.2, 0.1])

    def on_the_probe(q):
        return robot.compute(q, np.zeros(robot.nv)).jacobian.T @ wrench

    _, wrenches = _held_run(robot, on_the_probe, 1500, MomentumObserver(robot, DT, 50.0))
    assert np.linalg.norm(wrenches[-1] - wrench) < 1e-3 * np.linalg.norm(wrench)
    assert np.linalg.norm(wrenches[10]) < 0.5 * np.linalg.norm(wrench)  # a low pass


def test_no_external_torque_no_residual():
    robot = load_robot("panda")
    residuals, _ = _held_run(robot, lambda q: np.zeros(7), 200, MomentumObserver(robot, DT))
    assert np.abs(residuals).max() < 1e-6


def test_the_gain_is_checked():
    robot = load_robot("panda")
    for gain in (0.0, -1.0, 1000.0, [50.0] * 6):
        with pytest.raises((InvalidParameterError, ValueError)):
            MomentumObserver(robot, DT, gain)
    observer = MomentumObserver(robot, DT, [50.0] * 7)
    assert observer.gain.shape == (7,)
