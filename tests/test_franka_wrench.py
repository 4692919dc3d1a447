"""The robot's wrench estimate as the controller takes it: libfranka's sign and frame."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.exceptions import UnknownNameError
from unified_ic.franka.wrench import RobotWrench, robot_wrench, wrench_source
from unified_ic.models import load_robot


def _transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = rotation, translation
    return matrix


def test_the_robot_s_estimate_is_turned_into_the_wrench_on_the_robot_at_the_probe():
    """O_F_ext_hat_K is positive for forces the robot applies: pressing down 10 N on a table
    reads +10 N down, i.e. F_z = +10 N on the robot (up); its moment about K moves to the
    probe: m = m_K + (p_K - p) x f."""
    estimate = np.array([0.0, 0.0, -10.0, 0.1, 0.0, 0.0])  # the robot pushes down 10 N
    ee = _transform(np.eye(3), np.array([0.4, 0.0, 0.5]))
    ee_to_k = _transform(np.eye(3), np.array([0.0, 0.0, 0.1]))  # K 0.1 m along z of EE
    probe = np.array([0.4, 0.0, 0.4])
    wrench = robot_wrench(estimate, ee, ee_to_k, probe)
    np.testing.assert_allclose(wrench[:3], [0.0, 0.0, 10.0])
    # K at z = 0.6, the probe 0.2 m below: (0, 0, 0.2) x (0, 0, 10) = 0
    np.testing.assert_allclose(wrench[3:], [-0.1, 0.0, 0.0], atol=1e-15)
    lateral = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # the robot pushes +x
    moment = robot_wrench(lateral, ee, ee_to_k, probe)[3:]
    # f = (-5, 0, 0) on the robot at K, 0.2 m above the probe: (0, 0, 0.2) x (-5, 0, 0)
    np.testing.assert_allclose(moment, np.cross([0.0, 0.0, 0.2], [-5.0, 0.0, 0.0]))


class _State:
    def __init__(self, q, estimate, ee, ee_to_k):
        self.q, self.dq, self.tau_J = list(q), [0.0] * 7, [0.0] * 7
        self.O_F_ext_hat_K = list(estimate)
        self.O_T_EE = ee.T.ravel().tolist()  # libfranka: column-major
        self.EE_T_K = ee_to_k.T.ravel().tolist()


def test_the_robot_source_reads_column_major_transforms_and_the_model_s_probe():
    robot = load_robot("panda")
    probe = robot.frame_pose(robot.home).translation
    ee = _transform(np.eye(3), probe + np.array([0.0, 0.0, 0.1]))
    state = _State(robot.home, [1.0, 2.0, 3.0, 0.0, 0.0, 0.0], ee, np.eye(4))
    measurement = RobotWrench(robot).measure(state, 42)
    np.testing.assert_allclose(measurement.wrench[:3], [-1.0, -2.0, -3.0])
    np.testing.assert_allclose(measurement.wrench[3:], np.cross([0, 0, 0.1], [-1, -2, -3]),
                               atol=1e-12)  # fmt: skip
    assert measurement.stamp == 42 and measurement.rate is None


def test_an_unknown_source_is_named():
    with pytest.raises(UnknownNameError, match=r"available are observer, robot"):
        wrench_source("sensor", load_robot("panda"), 1e-3)
