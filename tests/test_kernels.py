"""The compiled kernels against the NumPy (and Pinocchio) forms of their formulas."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from unified_ic import kernels
from unified_ic.controllers import AdmittanceController, HybridController, ImpedanceController
from unified_ic.gains import InertiaShapedGains, PositionLoopGains, TargetImpedance
from unified_ic.spaces import EuclideanSpace, PoseSpace, pose_array
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement


def spd(rng, size, floor=1.0):
    a = rng.normal(size=(size, size))
    return a @ a.T + floor * np.eye(size)


@pytest.mark.parametrize("size", [1, 3, 6])
def test_task_inertia_terms_is_the_inverse_of_j_minv_jt(rng, size):
    jacobian = rng.normal(size=(size, 7))
    inverse_mass = spd(rng, 7)
    velocity = rng.normal(size=7)
    inverse_inertia, inertia, twist, regular = kernels.task_inertia_terms(
        jacobian, inverse_mass, velocity, np.full(size, 1e-6)
    )
    expected = jacobian @ inverse_mass @ jacobian.T
    assert regular
    np.testing.assert_allclose(inverse_inertia, expected, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(inverse_inertia, inverse_inertia.T)
    np.testing.assert_allclose(inertia @ expected, np.eye(size), atol=1e-11)
    np.testing.assert_array_equal(inertia, inertia.T)
    np.testing.assert_allclose(twist, jacobian @ velocity, rtol=1e-14, atol=1e-14)


def test_regular_task_inertia_is_regular_exactly_below_the_bound(rng):
    """Regular iff A - B^-1 > 0, i.e. every eigenvalue of B^1/2 A B^1/2 above 1."""
    bound = np.array([2.0, 2.0, 2.0, 0.5, 0.5, 0.5])
    scale = np.sqrt(np.outer(bound, bound))
    for _ in range(50):
        vectors = np.linalg.qr(rng.normal(size=(6, 6)))[0]
        eigenvalues = rng.uniform(0.3, 3.0, size=6)
        inverse_inertia = (vectors * eigenvalues) @ vectors.T / scale  # B^-1/2 (.) B^-1/2
        inverse_inertia = 0.5 * (inverse_inertia + inverse_inertia.T)
        inertia, regular = kernels.regular_task_inertia(inverse_inertia, 1.0 / bound)
        assert regular == bool(eigenvalues.min() > 1.0)
        if regular:
            np.testing.assert_allclose(inertia, np.linalg.inv(inverse_inertia), rtol=1e-10)
    singular = np.zeros((6, 6))
    assert not kernels.regular_task_inertia(singular, 1.0 / bound)[1]
    assert not kernels.regular_task_inertia(np.full((6, 6), np.nan), 1.0 / bound)[1]


def test_saturate_is_the_rate_clip_then_the_magnitude_clip(rng):
    limit = np.array([87.0, 87.0, 12.0])
    step = np.array([1.0, 1.0, 0.5])
    packed = np.vstack([limit, step])
    for _ in range(200):
        torque, previous = rng.normal(scale=50.0, size=3), rng.normal(scale=50.0, size=3)
        expected = np.clip(np.clip(torque, previous - step, previous + step), -limit, limit)
        limited, changed = kernels.saturate(torque, previous, True, packed)
        np.testing.assert_array_equal(limited, expected)
        assert changed == bool(np.any(expected != torque))
        limited, changed = kernels.saturate(torque, previous, False, packed)
        np.testing.assert_array_equal(limited, np.clip(torque, -limit, limit))
    inside = np.array([0.5, -0.5, 0.2])
    for has_previous in (True, False):
        limited, changed = kernels.saturate(inside, np.zeros(3), has_previous, packed)
        np.testing.assert_array_equal(limited, inside)
        assert not changed
    nan = np.array([np.nan, 1.0, 1.0])
    limited, changed = kernels.saturate(nan, np.zeros(3), True, packed)
    assert np.isnan(limited[0]) and changed  # nan is not clipped away: divergence stays visible
    # a nan previous torque (np.clip gives nan): the rate limit cannot be silently dropped
    limited, changed = kernels.saturate(inside, np.array([np.nan, 0.0, 0.0]), True, packed)
    assert np.isnan(limited[0]) and limited[1] == -0.5 and changed


def test_arm_torque_is_the_mapping_with_the_nullspace_posture(rng):
    jacobian = rng.normal(size=(6, 7))
    inverse_mass = spd(rng, 7)
    inertia = np.linalg.inv(jacobian @ inverse_mass @ jacobian.T)
    force, bias, nonlinear = rng.normal(size=6), rng.normal(size=6), rng.normal(size=7)
    q, v, previous = rng.normal(size=7), rng.normal(size=7), rng.normal(size=7)
    posture = np.vstack([rng.normal(size=7), rng.uniform(1, 10, 7), rng.uniform(0, 2, 7)])
    limits = np.vstack([np.full(7, 5.0), np.full(7, 0.8)])
    raw, limited, changed = kernels.arm_torque(
        force, jacobian, inertia, bias, inverse_mass, nonlinear, q, v, posture, previous, True,
        limits,
    )  # fmt: skip
    tau0 = posture[1] * (posture[0] - q) - posture[2] * v
    projector = np.eye(7) - jacobian.T @ inertia @ jacobian @ inverse_mass  # N = I - J^T Jbar^T
    expected = jacobian.T @ (force - inertia @ bias) + nonlinear + projector @ tau0
    np.testing.assert_allclose(raw, expected, rtol=1e-10, atol=1e-10)
    clipped = np.clip(np.clip(expected, previous - 0.8, previous + 0.8), -5.0, 5.0)
    np.testing.assert_allclose(limited, clipped, rtol=1e-10, atol=1e-10)
    assert changed
    # the posture torque acts in the null space: it adds no task acceleration J M^-1 tau
    with_posture = raw - (jacobian.T @ (force - inertia @ bias) + nonlinear)
    np.testing.assert_allclose(jacobian @ inverse_mass @ with_posture, 0.0, atol=1e-9)


def _both_backends(kernel):
    """The compiled kernel and the same source run by Python (its ``py_func``)."""
    return (kernel, kernel.py_func)


def _impedance(damping, stiffness, desired=None):
    return kernels.impedance_gains(kernels.pack_impedance(damping, stiffness, desired))


@pytest.mark.parametrize("size", [1, 6])
def test_impedance_force_is_eq_3_with_and_without_a_desired_inertia(rng, size):
    inertia, damping, stiffness, desired = (spd(rng, size) for _ in range(4))
    error, rate, accel, wrench = (rng.normal(size=size) for _ in range(4))
    ratio = inertia @ np.linalg.inv(desired)
    general = ratio @ (wrench - damping @ rate - stiffness @ error) - wrench + inertia @ accel
    model = inertia @ accel - damping @ rate - stiffness @ error  # M_d = Lambda
    fixed, own = _impedance(damping, stiffness, desired), _impedance(damping, stiffness)
    for kernel in _both_backends(kernels.impedance_force):
        got = kernel(error, rate, wrench, inertia, accel, fixed)
        np.testing.assert_allclose(got, general, rtol=1e-12, atol=1e-12)
        got = kernel(error, rate, wrench, inertia, accel, own)
        np.testing.assert_allclose(got, model, rtol=1e-12, atol=1e-12)
        # M_d = Lambda reads no force: a failed sensor (nan) leaves the impedance force finite
        got = kernel(error, rate, np.full(size, np.nan), inertia, accel, own)
        np.testing.assert_allclose(got, model, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("size", [1, 6])
def test_the_reset_map_continues_the_force_and_its_rate_through_the_position_loop(rng, size):
    """(11) chooses (e_d, de_d) so that (4), K_p (e_d - e) - K_v de, gives F, and its time
    derivative K_p (de_d - de) - K_v dde gives dF; and (4) is that formula."""
    stiffness, damping, inverse_inertia = spd(rng, size), spd(rng, size), spd(rng, size)
    error, rate, force, force_rate, wrench, accel0 = (rng.normal(size=size) for _ in range(6))
    for position_loop, reset, acceleration in zip(
        _both_backends(kernels.position_loop_force),
        _both_backends(kernels.reset_admittance_state),
        _both_backends(kernels.error_acceleration),
        strict=True,
    ):
        accel = acceleration(force, wrench, inverse_inertia, accel0)
        np.testing.assert_allclose(accel, inverse_inertia @ (force + wrench) - accel0, atol=1e-12)
        desired, desired_rate = reset(
            error, rate, force, force_rate, accel, damping, np.linalg.inv(stiffness)
        )
        got = position_loop(error, rate, desired, damping, stiffness)
        np.testing.assert_allclose(got, stiffness @ (desired - error) - damping @ rate)
        np.testing.assert_allclose(got, force, rtol=1e-9, atol=1e-9)
        got_rate = stiffness @ (desired_rate - rate) - damping @ accel
        np.testing.assert_allclose(got_rate, force_rate, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("size", [1, 6])
def test_impedance_force_rate_matches_the_derivative_of_eq_3(rng, size):
    inertia, damping, stiffness, desired = (spd(rng, size) for _ in range(4))
    rate, accel, wrench_rate = (rng.normal(size=size) for _ in range(3))
    ratio = inertia @ np.linalg.inv(desired)
    general = ratio @ (wrench_rate - damping @ accel - stiffness @ rate) - wrench_rate
    fixed, own = _impedance(damping, stiffness, desired), _impedance(damping, stiffness)
    for kernel in _both_backends(kernels.impedance_force_rate):
        got = kernel(rate, accel, wrench_rate, inertia, fixed)
        np.testing.assert_allclose(got, general, rtol=1e-12, atol=1e-12)
        got = kernel(rate, accel, np.full(size, np.nan), inertia, own)
        np.testing.assert_allclose(got, -damping @ accel - stiffness @ rate, atol=1e-12)


@pytest.mark.parametrize("size", [1, 6])
def test_the_records_pack_and_unpack_the_gains(rng, size):
    """A packed record is viewed as its named record again, in both backends, every matrix
    and switch where it was packed (and the inertia-shaped loop computes its gains)."""
    damping, stiffness, desired, inertia = (spd(rng, size) for _ in range(4))
    for unpack in _both_backends(kernels.impedance_gains):
        gains = unpack(kernels.pack_impedance(damping, stiffness, desired))
        np.testing.assert_array_equal(gains.damping, damping)
        np.testing.assert_array_equal(gains.stiffness, stiffness)
        np.testing.assert_allclose(gains.desired_inertia_inverse @ desired, np.eye(size),
                                   atol=1e-12)  # fmt: skip
        assert not gains.model_inertia
        assert unpack(kernels.pack_impedance(damping, stiffness, None)).model_inertia
    for unpack, matrices in zip(
        _both_backends(kernels.loop_gains), _both_backends(kernels.loop_matrices), strict=True
    ):
        fixed = unpack(kernels.pack_loop(damping, stiffness))
        assert not fixed.shaped
        for got, want in zip(matrices(inertia, fixed), (damping, stiffness), strict=True):
            np.testing.assert_array_equal(got, want)
        shaped = unpack(kernels.pack_loop(None, None, rate_gain=140.0, offset_gain=1e4,
                                          size=size))  # fmt: skip
        assert shaped.shaped and (shaped.rate_gain, shaped.offset_gain) == (140.0, 1e4)
        for got, want in zip(matrices(inertia, shaped), (140 * inertia, 1e4 * inertia),
                             strict=True):  # fmt: skip
            np.testing.assert_allclose(got, want, rtol=1e-15)
    transition, input_matrix = (
        rng.normal(size=(2 * size, 2 * size)),
        rng.normal(size=(2 * size, size)),
    )
    for unpack in _both_backends(kernels.filter_gains):
        exact = unpack(kernels.pack_filter(transition, input_matrix, damping, stiffness))
        assert exact.exact
        np.testing.assert_array_equal(exact.transition, transition)
        np.testing.assert_array_equal(exact.input, input_matrix)
        np.testing.assert_array_equal(exact.trapezoid, damping)
        np.testing.assert_array_equal(exact.stiffness, stiffness)
        assert not unpack(kernels.pack_filter(None, None, damping, stiffness)).exact
    with pytest.raises(ValueError, match="impedance_gains"):
        kernels.impedance_gains(kernels.pack_loop(damping, stiffness)[:-1])


@pytest.mark.parametrize("positive_definite", [True, False])
def test_trapezoid_step_solves_the_trapezoidal_rule(rng, positive_definite):
    dt = 1e-3
    if positive_definite:
        inertia = spd(rng, 6)
    else:  # symmetric and indefinite (Cholesky fails): the LU path
        vectors = np.linalg.qr(rng.normal(size=(6, 6)))[0]
        inertia = (vectors * np.array([-3.0, -1.0, 0.5, 1.0, 2.0, 4.0])) @ vectors.T
    damping, stiffness = spd(rng, 6), spd(rng, 6)
    trapezoid = 0.5 * dt * damping + 0.25 * dt * dt * stiffness
    error, rate, wrench = (rng.normal(size=6) for _ in range(3))
    new_error, new_rate = kernels.trapezoid_step(
        inertia, trapezoid, stiffness, error, rate, wrench, dt
    )
    expected_rate = np.linalg.solve(
        inertia + trapezoid, (inertia - trapezoid) @ rate + dt * (wrench - stiffness @ error)
    )
    np.testing.assert_allclose(new_rate, expected_rate, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(new_error, error + 0.5 * dt * (rate + expected_rate), rtol=1e-12)


# rotation angles across the branches of the log map: series, regular, near pi
ANGLES = [1e-12, 1e-6, 0.99e-4, 1.01e-4, 0.3, 2.0, 3.0, np.pi - 1.01e-3, np.pi - 0.99e-3]


def test_anchor_drift_is_the_reference_motion_over_one_sample(rng):
    """x_0 moves by v dt + a dt^2 / 2 and dx_d = v + a dt + de_d: the anchor's drift is the
    exact second-order motion (a constant acceleration is integrated without error)."""
    dt = 1e-3
    velocity, acceleration, rate = (rng.normal(size=6) for _ in range(3))
    for kernel in _both_backends(kernels.anchor_drift):
        drift, next_velocity, moving = kernel(velocity, acceleration, rate, dt)
        assert moving
        np.testing.assert_allclose(drift, velocity * dt + 0.5 * acceleration * dt**2, rtol=1e-14)
        np.testing.assert_allclose(next_velocity, velocity + acceleration * dt + rate, rtol=1e-14)
        # x_0 at rest: no drift, and dx_d is de_d exactly
        drift, next_velocity, moving = kernel(np.zeros(6), np.zeros(6), rate, dt)
        assert not moving and not drift.any()
        np.testing.assert_array_equal(next_velocity, rate)
        _, _, moving = kernel(np.zeros(6), np.eye(6)[2], rate, dt)  # accelerating from rest
        assert moving


@pytest.mark.parametrize("angle", ANGLES)
def test_pose_difference_and_retract_match_pinocchio_log3_and_exp3(rng, angle):
    for _ in range(20):
        axis = rng.normal(size=3)
        rotation_vector = angle * axis / np.linalg.norm(axis)
        reference = pose_array(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        translation = rng.normal(size=3)
        pose = pose_array(pin.exp3(rotation_vector) @ reference[:, :3], translation)
        error = kernels.pose_difference(pose, reference)
        np.testing.assert_allclose(error[:3], translation - reference[:, 3], atol=1e-15)
        # near pi the rotation vector is ill-conditioned in R (an error of eps / sin)
        tolerance = 1e-14 if angle < 3.0 else 1e-11
        np.testing.assert_allclose(
            error[3:], pin.log3(pose[:, :3] @ reference[:, :3].T), rtol=0, atol=tolerance
        )
        retracted = kernels.pose_retract(reference, np.concatenate([error[:3], rotation_vector]))
        np.testing.assert_allclose(retracted[:, :3], pose[:, :3], atol=1e-14)
        np.testing.assert_allclose(retracted[:, 3], translation, atol=1e-15)


_SATURATE_ONE = (
    "import numpy as np\n"
    "from unified_ic import kernels\n"
    "from unified_ic.kernels import _compile\n"
    "print(len(_compile._uncached) > 0, _compile._uncached[:1])\n"
    "print(kernels.saturate(np.array([3.0]), np.zeros(1), False, np.ones((2, 1)))[0])\n"
)


PACKAGE = Path(kernels.__file__).resolve().parents[1]  # unified_ic


def _package_cache_files() -> set[Path]:
    return {path for pattern in ("*.nbi", "*.nbc") for path in PACKAGE.rglob(pattern)}


def test_kernels_cache_in_the_user_cache_folder_never_in_the_package(tmp_path):
    """The compiled kernels are cached under ``$UNIFIED_IC_CACHE/numba``; the package's
    folder (pip's files) gets nothing, so an uninstall or reinstall leaves nothing behind."""
    before = _package_cache_files()
    env = {**os.environ, "UNIFIED_IC_CACHE": str(tmp_path / "cache")}
    for _ in range(2):  # the second process loads what the first wrote
        result = subprocess.run(
            [sys.executable, "-c", _SATURATE_ONE],
            capture_output=True,
            text=True,
            env=env,
            cwd=tmp_path,
        )
        assert result.returncode == 0, result.stderr
        assert result.stdout.splitlines()[:2] == ["False []", "[1.]"]
        assert "cannot be cached" not in result.stderr
    cached = sorted(path.name for path in (tmp_path / "cache" / "numba").rglob("*.nbi"))
    assert "arm.saturate-" in " ".join(cached)
    assert _package_cache_files() == before


def test_kernels_cache_in_numba_cache_dir_where_the_user_names_one(tmp_path):
    before = _package_cache_files()
    env = {**os.environ, "UNIFIED_IC_CACHE": str(tmp_path / "ours")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    result = subprocess.run(
        [sys.executable, "-c", _SATURATE_ONE], capture_output=True, text=True, env=env
    )
    assert result.returncode == 0, result.stderr
    assert any((tmp_path / "numba").rglob("arm.saturate-*.nbi"))
    assert not (tmp_path / "ours").exists()
    assert _package_cache_files() == before


def test_kernels_compile_without_a_writable_cache_location(tmp_path):
    """Without a writable cache folder (here a path below a regular file) the kernels compile
    uncached, with one warning naming the folder, instead of failing at import or caching
    into the package's folder."""
    (tmp_path / "file").write_text("")
    before = _package_cache_files()
    env = {**os.environ, "UNIFIED_IC_CACHE": str(tmp_path / "file" / "cache")}
    result = subprocess.run(
        [sys.executable, "-c", _SATURATE_ONE],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    uncached, saturated = result.stdout.splitlines()[:2]
    assert uncached.startswith("True ['_cholesky']")
    assert saturated == "[1.]"
    (line,) = [line for line in result.stderr.splitlines() if "cannot be cached" in line]
    assert str(tmp_path / "file" / "cache") in line and line.startswith("warning: ")
    assert _package_cache_files() == before


def test_trapezoid_step_gives_nan_for_a_diverged_input(rng):
    inertia, stiffness = spd(rng, 6), spd(rng, 6)
    error = rng.normal(size=6)
    error[2] = np.inf
    new_error, new_rate = kernels.trapezoid_step(
        inertia, 1e-3 * stiffness, stiffness, error, np.zeros(6), np.zeros(6), 1e-3
    )
    assert np.isnan(new_rate).all() and not np.isfinite(new_error).all()


@pytest.mark.parametrize("gap", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, 1.0, np.pi / 2])
def test_pose_difference_is_exact_toward_pi(rng, gap):
    """exp(log R) = R and |log R| = theta for angles pi - gap, axis-aligned ones included
    (where the skew part vanishes first); at pi itself n and -n are the same rotation."""
    angle = np.pi - gap
    axes = [rng.normal(size=3) for _ in range(30)] + list(np.eye(3)) + [np.array([1.0, -1, 0])]
    for axis in axes:
        axis = axis / np.linalg.norm(axis)
        reference = pose_array(pin.exp3(rng.normal(size=3)), np.zeros(3))
        pose = pose_array(pin.exp3(angle * axis) @ reference[:, :3], np.zeros(3))
        rotation_vector = kernels.pose_difference(pose, reference)[3:]
        np.testing.assert_allclose(
            pin.exp3(rotation_vector) @ reference[:, :3], pose[:, :3], rtol=0, atol=5e-15
        )
        true = angle * axis
        closest = min(np.abs(rotation_vector - true).max(), np.abs(rotation_vector + true).max())
        assert closest < 5e-15 if gap < 1e-12 else np.abs(rotation_vector - true).max() < 5e-15


def test_kernels_pass_nan_through_the_rotation_maps():
    pose = pose_array(np.eye(3), np.zeros(3))
    broken = pose.copy()
    broken[1, 1] = np.nan
    assert np.isnan(kernels.pose_difference(broken, pose)[3:]).all()
    assert np.isnan(kernels.pose_retract(pose, np.full(6, np.nan))).all()


def _shape_cases():
    v6, m6, v7, m7 = np.zeros(6), np.eye(6), np.zeros(7), np.eye(7)
    pose = pose_array(np.eye(3), np.zeros(3))
    limits, posture = np.ones((2, 7)), np.zeros((3, 7))
    impedance = kernels.pack_impedance(m6, m6, None)
    own = kernels.impedance_gains(impedance)
    loop = kernels.pack_loop(None, None, rate_gain=1.0, offset_gain=1.0, size=6)
    filter_record = kernels.pack_filter(None, None, m6, m6)
    return {
        "task_inertia_terms": (kernels.task_inertia_terms, (np.zeros((6, 7)), m6, v7, v6)),
        "regular_task_inertia": (kernels.regular_task_inertia, (m6, np.ones(3))),
        "saturate": (kernels.saturate, (v7, v7, True, np.ones((2, 3)))),
        "arm_torque": (
            kernels.arm_torque,
            (v6, np.zeros((6, 7)), m6, v6, m7, v6, v7, v7, posture, v7, True, limits),
        ),
        "impedance_force": (kernels.impedance_force, (v6, v6, v6, np.eye(3), v6, own)),
        "impedance_force_rate": (kernels.impedance_force_rate, (v6, v6, np.zeros(3), m6, own)),
        "error_acceleration": (kernels.error_acceleration, (v6, v6, np.eye(3), v6)),
        "position_loop_force": (kernels.position_loop_force, (v6, v6, v6, m6, np.eye(3))),
        "reset_admittance_state": (
            kernels.reset_admittance_state, (v6, v6, v6, v6, np.zeros(3), m6, m6),
        ),
        "trapezoid_step": (kernels.trapezoid_step, (m6, m6, m6, v6, v6, np.zeros(3), 1e-3)),
        "filter_step": (
            kernels.filter_step,
            (v6, v6, np.zeros(3), m6, kernels.filter_gains(kernels.pack_filter(
                np.eye(12), np.zeros((12, 6)), m6, m6)), 1e-3),
        ),
        "anchor_drift": (kernels.anchor_drift, (v6, np.zeros(3), v6, 1e-3)),
        "target_acceleration": (kernels.target_acceleration, (v6, v6, np.zeros(3), m6, m6, m6)),
        "pose_difference": (kernels.pose_difference, (pose, np.zeros((3, 3)))),
        "pose_retract": (kernels.pose_retract, (pose, np.zeros(3))),
        "space_difference": (kernels.space_difference, (v6, np.zeros(3))),
        "space_retract": (kernels.space_retract, (v6, np.zeros(3))),
        "blend": (kernels.blend, (v6, np.zeros(3), 0.5)),
        "impedance_gains": (kernels.impedance_gains, (np.array([6.0, 1, 0, 0, 1]),)),
        "loop_gains": (kernels.loop_gains, (impedance[:-1],)),
        "filter_gains": (kernels.filter_gains, (impedance,)),
        # the _into forms: right inputs, one output of the wrong shape
        "task_inertia_terms_into": (
            kernels.task_inertia_terms_into,
            (np.zeros((6, 7)), m7, v7, v6, m6, m6, np.zeros(7)),
        ),
        "arm_torque_into": (
            kernels.arm_torque_into,
            (v6, np.zeros((6, 7)), m6, v6, m7, v7, v7, v7, posture, v7, True, limits, v7, v6),
        ),
        "impedance_point_into": (  # a point of R^6 against one of R^3
            kernels.impedance_point_into,
            (v6, v6, np.zeros(3), v6, v6, v6, m6, impedance, v6, 1.0, v6),
        ),
        "admittance_point_into": (  # a (3, 3) filter pose
            kernels.admittance_point_into,
            (pose, v6, np.eye(3), v6, pose, v6, v6, v6, m6, loop, filter_record, impedance, 0.0,
             1e-3, v6),
        ),
    }  # fmt: skip


_SHAPE_MESSAGES = {  # where a kernel hands its shapes to another that checks them
    "impedance_point_into": "space_difference",
    "admittance_point_into": "pose_difference",
}


@pytest.mark.parametrize("name", list(_shape_cases()))
def test_kernels_refuse_arguments_whose_shapes_disagree(name):
    """A compiled loop does not check its indices: each kernel checks its shapes instead."""
    kernel, arguments = _shape_cases()[name]
    with pytest.raises(ValueError, match=_SHAPE_MESSAGES.get(name, name.removesuffix("_into"))):
        kernel(*arguments)


def test_the_into_forms_fill_the_callers_arrays_as_the_allocating_forms_return_them(rng):
    """The control path's kernels write into arrays it makes: every entry is written (the
    arrays start as nan) and equals, bit for bit, what the allocating form returns."""

    def nan(*shape):
        return np.full(shape, np.nan)

    jacobian, inverse_mass, v = rng.normal(size=(6, 7)), spd(rng, 7), rng.normal(size=7)
    for bound in (np.full(6, 1e-6), np.full(6, 1e6)):  # Lambda regular, then bounded (zeros)
        outputs = nan(6, 6), nan(6, 6), nan(6)
        regular = kernels.task_inertia_terms_into(jacobian, inverse_mass, v, bound, *outputs)
        expected = kernels.task_inertia_terms(jacobian, inverse_mass, v, bound)
        assert regular == expected[3] == (bound[0] < 1.0)
        for got, want in zip(outputs, expected[:3], strict=True):
            np.testing.assert_array_equal(got, want)
    inertia = np.linalg.inv(jacobian @ inverse_mass @ jacobian.T)
    posture = np.vstack([rng.normal(size=7), rng.uniform(1, 10, 7), rng.uniform(0, 2, 7)])
    limits = np.vstack([np.full(7, 5.0), np.full(7, 0.8)])
    terms = (
        rng.normal(size=6), jacobian, inertia, rng.normal(size=6), inverse_mass,
        rng.normal(size=7), rng.normal(size=7), v, posture, rng.normal(size=7),
    )  # fmt: skip
    for has_previous in (True, False):
        raw, limited = nan(7), nan(7)
        changed = kernels.arm_torque_into(*terms, has_previous, limits, raw, limited)
        expected = kernels.arm_torque(*terms, has_previous, limits)
        np.testing.assert_array_equal(raw, expected[0])
        np.testing.assert_array_equal(limited, expected[1])
        assert changed == expected[2]


def _random_sample(rng, pose):
    """A state, reference and wrench on the pose space (``pose``) or on R^3."""
    if pose:
        reference_position = pose_array(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        offset = np.concatenate([1e-3 * rng.normal(size=3), 1e-2 * rng.normal(size=3)])
        position = kernels.pose_retract(reference_position, offset)
        size = 6
    else:
        reference_position, position, size = rng.normal(size=3), rng.normal(size=3), 3
    inertia = spd(rng, size)
    state = TaskState(position, rng.normal(size=size), inertia, np.linalg.inv(inertia))
    reference = TaskReference(reference_position, rng.normal(size=size), rng.normal(size=size))
    return state, reference, WrenchMeasurement(rng.normal(size=size))


@pytest.mark.parametrize("pose", [True, False])
@pytest.mark.parametrize("desired", [False, True])
def test_the_one_call_samples_are_the_recipes_on_the_task_space(rng, pose, desired):
    """impedance_point_into, admittance_point_into and switch_point_into form the errors on
    the space (the pose error or the difference) and run the recipes in error coordinates:
    the force, the filter's error after the sample and the reset's filter state equal the
    recipes on errors formed apart, to the bit; the filter's point is placed again by
    :math:`x_0 \\oplus` drift :math:`\\oplus e_d^+`."""
    size = 6 if pose else 3
    space = PoseSpace() if pose else EuclideanSpace(3)
    damping, stiffness = spd(rng, size), spd(rng, size)
    target = TargetImpedance(spd(rng, size) if desired else None, damping, stiffness)
    loop = InertiaShapedGains(100.0, 0.7, size) if not desired else PositionLoopGains(
        spd(rng, size) * 1e4, spd(rng, size) * 10)  # fmt: skip
    impedance_record, loop_record = target.impedance_record, loop.loop_record
    filter_record = target.filter_record(1e-3)
    records = (
        kernels.impedance_gains(impedance_record), kernels.loop_gains(loop_record),
        kernels.filter_gains(filter_record),
    )  # fmt: skip
    for _ in range(5):
        state, reference, measurement = _random_sample(rng, pose)
        error = space.difference(state.position, reference.position)
        rate = state.velocity - reference.velocity
        force = np.full(size, np.nan)
        kernels.impedance_point_into(
            state.position, state.velocity, reference.position, reference.velocity,
            reference.acceleration, measurement.wrench, state.inertia, impedance_record,
            np.zeros(size), 1.0, force,
        )  # fmt: skip
        expected = kernels.impedance_force(error, rate, measurement.wrench, state.inertia,
                                           reference.acceleration, records[0])  # fmt: skip
        np.testing.assert_array_equal(force, expected)
        filter_position = space.retract(reference.position, 1e-2 * rng.normal(size=size))
        filter_velocity = rng.normal(size=size)
        desired_error = space.difference(filter_position, reference.position)
        want = kernels.admittance_sample(
            error, rate, desired_error, filter_velocity - reference.velocity, measurement.wrench,
            state.inertia, records[1], records[2], 1e-3,
        )  # fmt: skip
        kernels.admittance_point_into(
            state.position, state.velocity, filter_position, filter_velocity, reference.position,
            reference.velocity, reference.acceleration, measurement.wrench, state.inertia,
            loop_record, filter_record, impedance_record, 0.0, 1e-3, force,
        )  # fmt: skip
        np.testing.assert_array_equal(force, want[0])
        drift, velocity, _ = kernels.anchor_drift(reference.velocity, reference.acceleration,
                                                  want[2], 1e-3)  # fmt: skip
        placed = space.retract(space.retract(reference.position, drift), want[1])
        np.testing.assert_array_equal(filter_position, placed)
        np.testing.assert_array_equal(filter_velocity, velocity)
        rate_of_wrench = rng.normal(size=size)
        kernels.switch_point_into(
            state.position, state.velocity, reference.position, reference.velocity,
            reference.acceleration, measurement.wrench, rate_of_wrench, state.inertia,
            state.inverse_inertia, impedance_record, loop_record, filter_record, 1e-3,
            filter_position, filter_velocity, force,
        )  # fmt: skip
        reset = kernels.switch_sample(
            error, rate, measurement.wrench, rate_of_wrench, state.inertia, state.inverse_inertia,
            reference.acceleration, *records[:2],
        )  # fmt: skip
        after = kernels.admittance_sample(
            error, rate, space.difference(space.retract(reference.position, reset[0]),
                                          reference.position),
            reset[1], measurement.wrench, state.inertia, records[1], records[2], 1e-3,
        )  # fmt: skip
        np.testing.assert_array_equal(force, after[0])
        # the reset's point continues the impedance force through the position loop
        np.testing.assert_allclose(force, expected, rtol=1e-8, atol=1e-8)


def _hybrid_forces(backend: str) -> np.ndarray:
    """The forces of the arm's hybrid (pose space, M_d = Lambda, a 5 ms handover) and of the
    1-DoF one (fixed M_d and gains, the paper's switch back and a 4 ms handover) over four
    periods of random samples, from a process with the kernels' ``backend``, and the phase
    of each sample."""
    code = (
        "import json, sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import test_kernels\n"
        "print(json.dumps(test_kernels.hybrid_samples()))\n"
    )
    output = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=600,
        env={**os.environ, "UNIFIED_IC_KERNELS": backend},
    ).stdout  # fmt: skip
    return np.array(json.loads(output.strip().splitlines()[-1]))


def hybrid_samples() -> list[list[float]]:
    """Rows (phase, weight, hold, force...) of :func:`_hybrid_forces` (in this process)."""
    rng = np.random.default_rng(7)
    rows = []
    cases = (
        (True, None, InertiaShapedGains(100.0), 0.005),
        (False, 0.5, PositionLoopGains(1e4, 140.0, dimension=3), 0.004),
    )
    for pose, desired, loop, handover in cases:
        size = 6 if pose else 3
        space = PoseSpace() if pose else EuclideanSpace(3)
        target = TargetImpedance(None if desired is None else desired * np.eye(size),
                                 spd(rng, size), spd(rng, size))  # fmt: skip
        impedance = ImpedanceController(target, 1e-3, space)
        admittance = AdmittanceController(target, loop, 1e-3, space)
        hybrid = HybridController(impedance, admittance, 0.01, 0.6, handover_time=handover)
        for k in range(40):
            state, reference, measurement = _random_sample(rng, pose)
            force = hybrid.step(k * 1e-3, state, reference, measurement)
            step = hybrid.last_step
            rows.append([float(step.phase), step.weight, float(step.hold),
                         *np.resize(force, 6).tolist()])  # fmt: skip
    return rows


@pytest.mark.slow
def test_one_recipe_per_law_the_backends_agree_on_every_sample_type():
    """The same controllers run by the compiled kernels and by their Python source (the
    backend is the one choice): the forces agree to 1e-12 on every sample type, impedance,
    admittance, the switch with (11) and the handover's samples around each switch back,
    on the arm's pose space and on a 3-D space with a fixed M_d."""
    numba, python = _hybrid_forces("numba"), _hybrid_forces("python")
    np.testing.assert_array_equal(numba[:, :3], python[:, :3])
    phase, weight, hold = numba[:, 0], numba[:, 1], numba[:, 2]
    kinds = {
        "impedance": (phase == 0) & (weight == 1), "switch": phase == 1,
        "admittance": (phase == 2) & (weight == 0), "handover before": (phase == 2) & (weight > 0),
        "switch back": hold == 1, "handover after": (phase == 0) & (weight < 1) & (hold == 0),
    }  # fmt: skip
    assert all(rows.sum() >= 2 for rows in kinds.values()), {k: v.sum() for k, v in kinds.items()}
    scale = np.abs(numba[:, 3:]).max()
    np.testing.assert_allclose(python[:, 3:], numba[:, 3:], rtol=0, atol=1e-12 * scale)


@pytest.mark.slow
def test_the_python_backend_runs_the_same_kernels_and_the_summary_names_it(tmp_path):
    """UNIFIED_IC_KERNELS=python runs the kernels' own source uncompiled: a short table_press
    run (hybrid: every law, the reset map, the filter, the torque mapping) gives the compiled
    backend's log to rounding; an unknown backend is a one-line error, exit 2."""
    runs = {}
    for backend in ("numba", "python"):
        out = tmp_path / backend
        result = subprocess.run(
            [sys.executable, "-m", "unified_ic", "run", "--quiet", "--json", "--out", str(out),
             "--set", "duration=0.3", "--set", "metrics.free_window=[0.0, 0.1]",
             "--set", "metrics.contact_window=[0.1, 0.3]"],
            capture_output=True, text=True, cwd=tmp_path, timeout=600,
            env={**os.environ, "UNIFIED_IC_KERNELS": backend},
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        assert json.loads(result.stdout)["kernels_backend"] == backend
        runs[backend] = np.load(out / "log.npz")
    assert runs["numba"]["switched"].sum() >= 10  # the reset map ran
    for name in ("x_ee", "tau", "tau_raw", "q"):
        np.testing.assert_allclose(runs["python"][name], runs["numba"][name], rtol=0, atol=1e-9)
    result = subprocess.run(
        [sys.executable, "-m", "unified_ic", "run", "--out", str(tmp_path / "x")],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
        env={**os.environ, "UNIFIED_IC_KERNELS": "fortran"},
    )  # fmt: skip
    assert result.returncode == 2
    assert result.stderr.strip().endswith("expected numba or python"), result.stderr
    assert not (tmp_path / "x").exists()


def test_an_empty_cache_is_seen_as_cold_until_a_kernel_compiles(tmp_path):
    """What the command line tells a user at a terminal on the first run (the kernels then
    compile for tens of seconds): cold at import with an empty cache folder, filled once a
    kernel has compiled, and so warm at the next import."""
    code = (
        "import numpy as np\n"
        "from unified_ic.kernels import _compile, saturate\n"
        "print(_compile.COLD_AT_IMPORT, _compile.cache_is_filled())\n"
        "saturate(np.array([3.0]), np.zeros(1), False, np.ones((2, 1)))\n"
        "print(_compile.cache_is_filled())\n"
    )
    env = {**os.environ, "UNIFIED_IC_CACHE": str(tmp_path / "cache")}
    env.pop("NUMBA_CACHE_DIR", None)
    outputs = [
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
        ).stdout.split()
        for _ in range(2)
    ]
    assert outputs == [["True", "False", "True"], ["False", "True", "True"]]


def test_the_trapezoid_step_integrates_the_target_impedance_s_ode(rng):
    """The filter's discretization (6) is the trapezoidal rule on the target's ODE (2):
    de+ - de = dt/2 (a(e, de) + a(e+, de+)) with a = target_acceleration, and the same for e."""
    dt, size = 1e-3, 6
    inertia, damping, stiffness = spd(rng, size), spd(rng, size), spd(rng, size)
    error, rate, wrench = (rng.normal(size=size) for _ in range(3))
    trapezoid = 0.5 * dt * damping + 0.25 * dt * dt * stiffness
    new_error, new_rate = kernels.trapezoid_step(
        inertia, trapezoid, stiffness, error, rate, wrench, dt
    )
    inverse = np.linalg.inv(inertia)
    for kernel in _both_backends(kernels.target_acceleration):
        before = kernel(error, rate, wrench, inverse, damping, stiffness)
        after = kernel(new_error, new_rate, wrench, inverse, damping, stiffness)
        np.testing.assert_allclose(new_rate - rate, 0.5 * dt * (before + after), atol=1e-12)
        np.testing.assert_allclose(new_error - error, 0.5 * dt * (rate + new_rate), atol=1e-15)
        np.testing.assert_allclose(
            before, inverse @ (wrench - damping @ rate - stiffness @ error), rtol=1e-12
        )
