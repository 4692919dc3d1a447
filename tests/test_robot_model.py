"""Task-space dynamics from Pinocchio: finite differences, definitions, projector, and the
bound on the task inertia near singularities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.models import (
    HOME_INERTIA_FACTOR,
    PointMassModel,
    RobotModel,
    TaskInertiaBound,
    load_robot,
)

#: q4 at which the Panda's elbow is stretched so far that the probe's pose Jacobian loses rank,
#: the other joints at home (sigma_min(J) < 1e-12 there; found by minimizing sigma_min).
ELBOW_Q4 = -0.4670024236570734


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def random_state(panda, rng):
    low, high = panda.lower_limits, panda.upper_limits
    q = low + (high - low) * rng.uniform(0.1, 0.9, panda.nq)
    return q, rng.normal(size=panda.nv)


def regular_state(panda, rng):
    """A random state where the task inertia bound is not active (Lambda is exact)."""
    for _ in range(100):
        q, v = random_state(panda, rng)
        if not panda.compute(q, v).inertia_bounded:
            return q, v
    raise AssertionError("no regular posture in 100 draws")


def exact_inverse_inertia(panda, q):
    """J M^-1 J^T from Pinocchio's own M (crba) and frame Jacobian, in a fresh data."""
    data = panda.model.createData()
    jacobian = pin.computeFrameJacobian(
        panda.model, data, q, panda.task_frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    mass = pin.crba(panda.model, data, q)
    return jacobian @ np.linalg.solve(mass, jacobian.T)


def elbow_posture(panda, offset=0.0):
    q = panda.home.copy()
    q[3] = ELBOW_Q4 + offset
    return q


def shoulder_posture(panda, offset=0.0):
    """q2 = 0 aligns joints 1 and 3; with q3 = pi/2 the pose Jacobian loses rank."""
    q = panda.home.copy()
    q[1], q[2] = 0.0, np.pi / 2 + offset
    return q


def near_singular_postures(panda):
    postures = {"straight up, q4 = -1e-4": np.r_[0.0, 0.0, 0.0, -1e-4, 0.0, 0.0, 0.0]}
    for offset in (0.0, 1e-4, -1e-4, 1e-3, -1e-3, 1e-2):
        postures[f"elbow {offset:+g}"] = elbow_posture(panda, offset)
        postures[f"shoulder {offset:+g}"] = shoulder_posture(panda, offset)
    return postures


def test_jacobian_matches_finite_differences_of_the_pose(panda, rng):
    h = 1e-6
    for _ in range(5):
        q, v = random_state(panda, rng)
        jacobian = panda.compute(q, v).jacobian
        numeric = np.zeros_like(jacobian)
        for i in range(panda.nv):
            step = np.zeros(panda.nv)
            step[i] = h
            plus, minus = panda.frame_pose(q + step), panda.frame_pose(q - step)
            numeric[:3, i] = (plus.translation - minus.translation) / (2 * h)
            numeric[3:, i] = pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-8)


def test_jacobian_dot_v_matches_finite_differences(panda, rng):
    h = 1e-6
    for _ in range(5):
        q, v = random_state(panda, rng)
        dynamics = panda.compute(q, v)
        forward = panda.compute(q + h * v, v).jacobian
        backward = panda.compute(q - h * v, v).jacobian
        numeric = (forward - backward) / (2 * h) @ v
        np.testing.assert_allclose(dynamics.jacobian_dot_v, numeric, atol=1e-6)


def test_task_inertia_is_spd_and_its_definition_where_the_bound_is_inactive(panda, rng):
    """Lambda = (J M^-1 J^T)^-1 exactly unless it would exceed the bound B, and the bound is
    active exactly when it would: lambda_max(B^-1/2 Lambda_exact B^-1/2) >= 1."""
    root = np.sqrt(panda.task_inertia_bound.bound)
    bounded = 0
    for _ in range(40):
        q, v = random_state(panda, rng)
        d = panda.compute(q, v)
        np.testing.assert_allclose(d.task_inertia, d.task_inertia.T, atol=1e-9)
        assert np.linalg.eigvalsh(d.task_inertia).min() > 0
        np.testing.assert_allclose(d.mass_matrix @ d.mass_matrix_inverse, np.eye(7), atol=1e-9)
        definition = np.linalg.inv(d.jacobian @ np.linalg.inv(d.mass_matrix) @ d.jacobian.T)
        largest = np.linalg.eigvalsh(definition / np.outer(root, root))[-1]
        assert d.inertia_bounded == (largest >= 1.0)
        if d.inertia_bounded:
            bounded += 1
        else:
            np.testing.assert_allclose(d.task_inertia, definition, rtol=1e-7, atol=1e-9)
            assert d.task_inertia_inverse is not None
            np.testing.assert_allclose(
                d.task_inertia @ d.task_inertia_inverse, np.eye(6), atol=1e-9
            )
    assert 0 < bounded < 20  # both branches were exercised (random postures meet singularities)


def test_task_inertia_matches_the_forward_dynamics_response(panda, rng):
    """Column k of Lambda^-1 is the task acceleration that a unit task force k produces
    (from rest, gravity removed), computed here by Pinocchio's ABA, not from M^-1."""
    for q in [panda.home] + [regular_state(panda, rng)[0] for _ in range(4)]:
        d = panda.compute(q, np.zeros(7))
        assert not d.inertia_bounded
        data = panda.model.createData()
        rest = pin.aba(panda.model, data, q, np.zeros(7), np.zeros(7))
        response = np.column_stack(
            [
                d.jacobian @ (pin.aba(panda.model, data, q, np.zeros(7), d.jacobian[k]) - rest)
                for k in range(6)
            ]
        )
        np.testing.assert_allclose(d.task_inertia @ response, np.eye(6), atol=1e-9)


def test_rigid_body_terms_are_those_of_compute(panda, rng):
    q, v = random_state(panda, rng)
    pose, jacobian, bias, nonlinear, inverse = panda.rigid_body_terms(q, v)
    d = panda.compute(q, v)
    pairs = [(pose, d.pose), (jacobian, d.jacobian), (bias, d.jacobian_dot_v),
             (nonlinear, d.nonlinear_effects), (inverse, d.mass_matrix_inverse)]  # fmt: skip
    for mine, theirs in pairs:
        np.testing.assert_array_equal(mine, theirs)
    np.testing.assert_array_equal(inverse, inverse.T)
    np.testing.assert_allclose(inverse @ d.mass_matrix, np.eye(panda.nv), atol=1e-9)


def test_joint_space_terms_are_pinocchios(panda, rng):
    q, v = random_state(panda, rng)
    d = panda.compute(q, v)
    data = panda.model.createData()
    np.testing.assert_allclose(d.nonlinear_effects, pin.rnea(panda.model, data, q, v, np.zeros(7)))
    np.testing.assert_allclose(d.gravity, pin.computeGeneralizedGravity(panda.model, data, q))


def test_operational_space_equation_holds(panda, rng):
    """With tau = J^T F the task obeys Lambda xdd + mu + p = F (xdd from pinocchio.aba)."""
    for _ in range(5):
        q, v = regular_state(panda, rng)
        d = panda.compute(q, v)
        force = rng.normal(size=6) * 10
        qdd = pin.aba(panda.model, panda.model.createData(), q, v, d.jacobian.T @ force)
        xdd = d.jacobian @ qdd + d.jacobian_dot_v
        np.testing.assert_allclose(
            d.task_inertia @ xdd + d.task_coriolis + d.task_gravity, force, rtol=1e-7, atol=1e-7
        )


def test_nullspace_projector_is_dynamically_consistent(panda, rng):
    for _ in range(5):
        q, v = regular_state(panda, rng)
        d = panda.compute(q, v)
        n = d.nullspace_projector
        np.testing.assert_allclose(n @ n, n, atol=1e-9)
        np.testing.assert_allclose(d.jacobian @ d.mass_matrix_inverse @ n, 0.0, atol=1e-9)
        tau0 = rng.normal(size=7)
        np.testing.assert_allclose(d.project_to_nullspace(tau0), n @ tau0, atol=1e-10)
        # a null-space torque leaves the task acceleration unchanged
        data = panda.model.createData()
        base = pin.aba(panda.model, data, q, v, d.gravity)
        pushed = pin.aba(panda.model, data, q, v, d.gravity + n @ tau0)
        np.testing.assert_allclose(d.jacobian @ (pushed - base), 0.0, atol=1e-8)


def test_the_default_bound_is_ten_times_the_home_inertia(panda):
    inertia = np.linalg.inv(exact_inverse_inertia(panda, panda.home))
    mass, rotational = (
        np.linalg.eigvalsh(inertia[:3, :3])[-1],
        np.linalg.eigvalsh(inertia[3:, 3:])[-1],
    )
    assert (mass, rotational) == pytest.approx((11.316, 1.0448), rel=1e-4)  # Panda + probe
    np.testing.assert_allclose(
        panda.task_inertia_bound.bound, HOME_INERTIA_FACTOR * np.r_[[mass] * 3, [rotational] * 3]
    )
    assert HOME_INERTIA_FACTOR == 10.0
    assert not panda.compute(panda.home, np.zeros(7)).inertia_bounded


def test_the_postures_are_singular(panda):
    for q in (elbow_posture(panda), shoulder_posture(panda), np.zeros(7)):
        jacobian = panda.compute(q, np.zeros(7)).jacobian
        assert np.linalg.svd(jacobian, compute_uv=False)[-1] < 1e-9


def test_task_inertia_stays_below_the_bound_near_singularities(panda):
    """The exact Lambda reaches 5e4 kg 10 mrad from the elbow singularity and 6.7e5 kg (the old
    relative floor) closer in; the bounded one stays below B = diag(113 kg, 10.4 kg m^2)."""
    bound = panda.task_inertia_bound.bound
    root = np.sqrt(bound)
    for name, q in near_singular_postures(panda).items():
        d = panda.compute(q, np.zeros(7))
        assert d.inertia_bounded, name
        inertia = d.task_inertia
        assert np.all(np.isfinite(inertia)), name
        np.testing.assert_allclose(inertia, inertia.T, atol=1e-9 * bound.max())
        assert np.linalg.eigvalsh(inertia).min() > 0, name
        # Lambda <= B in the Loewner order: B^-1/2 Lambda B^-1/2 has eigenvalues <= 1
        scaled = np.linalg.eigvalsh(inertia / np.outer(root, root))
        assert scaled[-1] <= 1.0 + 1e-9, name
        assert scaled[-1] == pytest.approx(1.0, abs=1e-9), name  # the capped direction
        assert np.linalg.eigvalsh(inertia).max() <= bound.max() * (1 + 1e-9), name
        # and its inverse is the one returned
        np.testing.assert_allclose(
            inertia @ d.task_inertia_inverse, np.eye(6), atol=1e-8, err_msg=name
        )
    exact = np.linalg.inv(exact_inverse_inertia(panda, elbow_posture(panda, 1e-2)))
    assert np.linalg.eigvalsh(exact).max() > 4e4  # what the bound replaces


def test_the_bound_changes_only_the_directions_that_reach_it(panda):
    """Lambda^-1 = J M^-1 J^T + a positive semi-definite correction whose rank is the number of
    eigenvalues of B^1/2 J M^-1 J^T B^1/2 below 1 (one, at these simple singularities), and
    B^1/2 Lambda^-1 B^1/2 >= I."""
    root = np.sqrt(panda.task_inertia_bound.bound)
    for name, q in near_singular_postures(panda).items():
        d = panda.compute(q, np.zeros(7))
        exact = exact_inverse_inertia(panda, q)
        scaled = np.linalg.eigvalsh(exact * np.outer(root, root))
        capped = int(np.sum(scaled < 1.0))
        correction = np.linalg.eigvalsh((d.task_inertia_inverse - exact) * np.outer(root, root))
        assert correction.min() > -1e-9, name
        assert int(np.sum(correction > 1e-9)) == capped, name
        floored = np.linalg.eigvalsh(d.task_inertia_inverse * np.outer(root, root))
        assert floored.min() == pytest.approx(1.0, abs=1e-9), name
        np.testing.assert_allclose(floored[capped:], scaled[capped:], rtol=1e-9, err_msg=name)


def test_task_inertia_is_continuous_where_the_bound_becomes_active(panda):
    """Bisect q4 toward the elbow to where the bound starts to bind: Lambda does not jump
    there (a pseudo-inverse that zeros small eigenvalues would change it by 100 %)."""
    inside, outside = 1e-4, 0.6  # offsets from the singular q4: bound active / inactive
    assert panda.compute(elbow_posture(panda, inside), np.zeros(7)).inertia_bounded
    assert not panda.compute(elbow_posture(panda, outside), np.zeros(7)).inertia_bounded
    for _ in range(60):
        middle = 0.5 * (inside + outside)
        bounded = panda.compute(elbow_posture(panda, middle), np.zeros(7)).inertia_bounded
        inside, outside = (middle, outside) if bounded else (inside, middle)
    assert outside - inside < 1e-12
    a = panda.compute(elbow_posture(panda, inside), np.zeros(7)).task_inertia
    b = panda.compute(elbow_posture(panda, outside), np.zeros(7)).task_inertia
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6 * np.abs(b).max())
    assert 0.05 < inside < 0.5  # the bound binds well before the singularity: about 0.3 rad


def test_torque_of_a_task_vector_is_bounded_in_the_kinetic_metric(panda, rng):
    """For any y, tau = J^T Lambda y has tau^T M^-1 tau <= y^T B y (what bounds the torque of
    K_p = w^2 Lambda and of Lambda dJ v), with equality approached in the capped direction."""
    bound = panda.task_inertia_bound.bound
    postures = [*near_singular_postures(panda).values(), panda.home]
    for q in postures:
        d = panda.compute(q, np.zeros(7))
        for _ in range(20):
            y = rng.normal(size=6)
            torque = d.jacobian.T @ (d.task_inertia @ y)
            assert torque @ d.mass_matrix_inverse @ torque <= (y * bound) @ y * (1 + 1e-9)


def test_compute_returns_arrays_that_a_later_call_leaves_alone(panda, rng):
    """compute does not copy Pinocchio's results: its bindings return fresh arrays."""
    q, v = regular_state(panda, rng)
    first = panda.compute(q, v)
    kept = {
        name: np.array(getattr(first, name))
        for name in (
            "pose", "position", "rotation", "jacobian", "jacobian_dot_v",
            "mass_matrix_inverse", "nonlinear_effects", "task_inertia", "configuration",
            "mass_matrix", "gravity",
        )
    }  # fmt: skip
    other = panda.compute(q + 0.3, -v)
    assert not np.allclose(other.jacobian, first.jacobian)
    assert not np.allclose(other.mass_matrix, first.mass_matrix)  # the lazy terms too
    for name, value in kept.items():
        np.testing.assert_array_equal(getattr(first, name), value, err_msg=name)
    np.testing.assert_array_equal(first.pose[:, 3], first.position)
    np.testing.assert_array_equal(first.pose[:, :3], first.rotation)
    np.testing.assert_allclose(first.pose[:, 3], panda.frame_pose(q).translation, atol=1e-15)
    # M^-1 comes with both triangles from the bindings (no symmetrization needed)
    np.testing.assert_array_equal(first.mass_matrix_inverse, first.mass_matrix_inverse.T)


def test_bound_settings(panda):
    custom = RobotModel(
        panda.settings, panda.model, panda.urdf_path, max_task_mass=50.0, max_task_inertia=2.0
    )
    np.testing.assert_array_equal(custom.task_inertia_bound.bound, [50.0] * 3 + [2.0] * 3)
    for key, value in (("max_task_mass", 0.0), ("max_task_inertia", -1.0)):
        with pytest.raises(InvalidParameterError, match=key):
            RobotModel(panda.settings, panda.model, panda.urdf_path, **{key: value})
    loaded = load_robot("panda", max_task_mass=50.0, max_task_inertia=2.0)
    np.testing.assert_array_equal(loaded.task_inertia_bound.bound, [50.0] * 3 + [2.0] * 3)
    for bad in ([], [1.0, 0.0], [1.0, np.inf], [np.nan]):
        with pytest.raises(InvalidParameterError):
            TaskInertiaBound(bad)


def test_task_inertia_bound_closed_form(rng):
    """With J M^-1 J^T = B^-1/2 V diag(a) V^T B^-1/2 built from chosen a, the bounded inertia is
    B^1/2 V diag(1 / max(a, 1)) V^T B^1/2, and the exact inverse when all a > 1."""
    bound = TaskInertiaBound.for_pose(100.0, 4.0)
    root = np.sqrt(bound.bound)
    vectors = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    for a in ([1e-9, 0.5, 2.0, 3.0, 10.0, 1e4], [1.5, 2.0, 3.0, 4.0, 5.0, 6.0]):
        a = np.array(a)
        inverse = (vectors * a) @ vectors.T / np.outer(root, root)
        inertia, floored, bounded = bound.task_inertia(inverse)
        expected = (vectors / np.maximum(a, 1.0)) @ vectors.T * np.outer(root, root)
        np.testing.assert_allclose(inertia, expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(floored @ inertia, np.eye(6), atol=1e-9)
        assert bounded == bool(np.any(a < 1.0))
        if not bounded:
            assert floored is inverse
            np.testing.assert_allclose(inertia, np.linalg.inv(inverse), rtol=1e-12)


def test_task_inertia_bound_checks_its_input_and_passes_nan_through():
    bound = TaskInertiaBound.for_pose(1.0, 1.0)
    whole = 4 * np.eye(6, dtype=int)  # integers: the same as their floats
    as_floats = bound.task_inertia(whole.astype(float))
    for a, b in zip(bound.task_inertia(whole), as_floats, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not bound.task_inertia(whole)[2]
    with pytest.raises(DimensionError, match=r"inverse_inertia has shape \(3, 3\)"):
        bound.task_inertia(np.eye(3))
    inertia, _, bounded = bound.task_inertia(np.full((6, 6), np.nan))  # a diverged state
    assert np.isnan(inertia).all() and not bounded


def test_inertia_scale_scales_mass_matrix_and_gravity(panda, rng):
    scaled = load_robot("panda", inertia_scale=0.8)
    q, v = random_state(panda, rng)
    a, b = panda.compute(q, v), scaled.compute(q, v)
    np.testing.assert_allclose(b.mass_matrix, 0.8 * a.mass_matrix, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b.gravity, 0.8 * a.gravity, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.task_inertia, 0.8 * a.task_inertia, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        scaled.task_inertia_bound.bound, 0.8 * panda.task_inertia_bound.bound, rtol=1e-12
    )  # so the bound binds at the same postures
    np.testing.assert_allclose(b.jacobian, a.jacobian)


def test_point_mass_offers_the_same_interface():
    model = PointMassModel(0.8)
    d = model.compute(np.array([0.3]), np.array([0.1]))
    assert d.task_inertia[0, 0] == 0.8 and d.jacobian[0, 0] == 1.0
    np.testing.assert_array_equal(d.nullspace_projector, np.zeros((1, 1)))
    assert d.task_coriolis[0] == 0.0 and d.task_gravity[0] == 0.0
