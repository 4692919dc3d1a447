"""The home search (unified_ic.models.home) and the inverse kinematics and conditioning it
stands on (unified_ic.models.reach): finite differences, closed forms, the posture's
properties."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models import load_robot
from unified_ic.models.home import HomeProblem, Motion, find_home, tool_down, tool_tilt_deg
from unified_ic.models.reach import (
    arm_length,
    conditioning,
    follow_motion,
    motion_steps,
    scaled_jacobian,
    solve_pose,
)

PRESS = Motion("press", ((0.05, 0.0, -0.04), (0.05, 0.0, -0.09)))


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


def _problem(robot, motions=(PRESS,), **options) -> HomeProblem:
    return HomeProblem(
        robot.model, robot.task_frame_id, np.array(robot.settings.tool.position), motions,
        torque_limit=np.array(robot.settings.torque_limit), **options,
    )  # fmt: skip


def _pose_error(a: pin.SE3, b: pin.SE3, length: float) -> np.ndarray:
    """(p_a - p_b) / L and log(R_a R_b^T): the scaled Jacobian's coordinates."""
    return np.concatenate(
        [(a.translation - b.translation) / length, pin.log3(a.rotation @ b.rotation.T)]
    )


def test_the_scaled_jacobian_is_the_derivative_of_the_probe_pose(ur5):
    """Each column against central differences of the probe's pose (linear part in arm
    lengths, rotation in world axes) at random postures, fixed seed."""
    rng = np.random.default_rng(3)
    length = arm_length(ur5.model, ur5.task_frame_id, ur5.configuration(ur5.home))
    data, h = ur5.model.createData(), 1e-6
    for _ in range(3):
        q = ur5.home + rng.uniform(-0.5, 0.5, ur5.nv)
        jacobian = scaled_jacobian(ur5.model, data, ur5.configuration(q), ur5.task_frame_id, length)
        for i in range(ur5.nv):
            step = np.zeros(ur5.nv)
            step[i] = h
            plus, minus = ur5.frame_pose(q + step), ur5.frame_pose(q - step)
            column = _pose_error(plus, minus, length) / (2 * h)
            np.testing.assert_allclose(jacobian[:, i], column, atol=1e-7)
        values = np.linalg.svd(jacobian, compute_uv=False)
        assert conditioning(
            ur5.model, data, ur5.configuration(q), ur5.task_frame_id, length
        ) == pytest.approx(values[-1])


def test_the_arm_length_is_the_sum_of_the_ur5_s_joint_offsets(ur5):
    """From the UR5's URDF: shoulder-lift 0.13585 m from the pan joint, the elbow (0, -0.1197,
    0.425) from it, the wrists 0.39225, 0.093, 0.09465, then tool0 0.0823 and the probe 0.05
    out along the last one's axis."""
    expected = 0.13585 + math.hypot(0.1197, 0.425) + 0.39225 + 0.093 + 0.09465 + 0.0823 + 0.05
    assert arm_length(ur5.model, ur5.task_frame_id, ur5.configuration(ur5.home)) == pytest.approx(
        expected, rel=1e-9
    )


def test_solve_pose_reaches_a_reachable_pose_and_gives_none_for_one_out_of_reach(ur5):
    limits = (ur5.lower_limits, ur5.upper_limits)
    target_q = ur5.home + np.array([0.2, -0.1, 0.15, 0.1, -0.2, 0.3])
    target = ur5.frame_pose(target_q)
    q = solve_pose(ur5.model, ur5.coordinates, ur5.task_frame_id, target, ur5.home, limits, 1.0)
    assert q is not None
    error = _pose_error(ur5.frame_pose(q), target, 1.0)
    assert np.abs(error).max() < 1e-7
    far = pin.SE3(target.rotation, target.translation + np.array([2.0, 0.0, 0.0]))
    frame = ur5.task_frame_id
    assert solve_pose(ur5.model, ur5.coordinates, frame, far, ur5.home, limits, 1.0) is None


def test_a_motion_steps_at_most_two_centimetres_and_ends_on_each_offset():
    steps = motion_steps(PRESS.offsets)
    assert np.allclose(steps[0], 0.0) and np.allclose(steps[-1], PRESS.offsets[-1])
    assert max(np.linalg.norm(b - a) for a, b in itertools.pairwise(steps)) <= 0.02 + 1e-12
    assert any(np.allclose(s, PRESS.offsets[0]) for s in steps)


def test_following_a_motion_keeps_the_tool_s_orientation_and_stops_out_of_reach(ur5):
    limits = (ur5.lower_limits, ur5.upper_limits)
    reach = follow_motion(ur5.model, ur5.task_frame_id, ur5.home, PRESS.offsets, limits, 1.0)
    start = ur5.frame_pose(ur5.home)
    assert reach.reached and len(reach.postures) == len(motion_steps(PRESS.offsets))
    end = ur5.frame_pose(reach.postures[-1])
    np.testing.assert_allclose(end.translation - start.translation, PRESS.offsets[-1], atol=1e-7)
    np.testing.assert_allclose(end.rotation, start.rotation, atol=1e-7)
    assert reach.worst == min(reach.conditioning) > 0.0
    away = follow_motion(ur5.model, ur5.task_frame_id, ur5.home, ((2.0, 0.0, 0.0),), limits, 1.0)
    assert not away.reached and away.worst == 0.0


def test_tool_down_points_the_probe_straight_down_inside_the_limits(ur5):
    problem = _problem(ur5)
    lower, upper = problem.limits
    rng = np.random.default_rng(1)
    found = 0
    for _ in range(5):
        start = lower + (upper - lower) * rng.uniform(size=ur5.nv)
        q = tool_down(problem, start)
        if q is None:
            continue
        found += 1
        assert tool_tilt_deg(problem, q) < 1e-6
        assert np.all(q >= lower) and np.all(q <= upper)
    assert found >= 3
    # the shipped home was made tool-down by hand: within the check's 5 degrees
    assert tool_tilt_deg(problem, ur5.home) < 5.0


def test_the_home_found_is_tool_down_inside_the_limits_and_better_conditioned(ur5):
    """The UR5's motion of table_press: the posture points the tool down, keeps 0.1 rad from
    every limit along the motion, and its worst conditioning beats the first plain
    inverse-kinematics solution and the hand-made shipped home's."""
    problem = _problem(ur5)
    search = find_home(problem, starts=16, steps=15)
    lower, upper = problem.limits
    assert tool_tilt_deg(problem, search.posture) < 1e-6
    reach = search.reaches["press"]
    assert reach.reached and search.unreached == ()
    for q in reach.postures:
        assert np.all(q >= lower - 1e-12) and np.all(q <= upper + 1e-12)
    assert search.conditioning == pytest.approx(reach.worst)
    assert search.conditioning > search.naive_conditioning > 0.0
    shipped = follow_motion(ur5.model, ur5.task_frame_id, ur5.home, PRESS.offsets,
                            problem.limits, search.length)  # fmt: skip
    assert search.conditioning > shipped.worst


def test_no_home_is_an_error_naming_the_tool_and_the_motions(ur5):
    """A motion no tool-down posture reaches (2 m away) is the input's error, in one line."""
    away = Motion("away", ((2.0, 0.0, 0.0),))
    with pytest.raises(InvalidParameterError, match=r"--tool = 'probe'.*\(away\).*no tool-down"):
        find_home(_problem(ur5, (away,)), starts=3, steps=0)
