"""Task-space dynamics from Pinocchio: finite differences, definitions, projector."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.models import PointMassModel
from unified_ic.robots import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def random_state(panda, rng):
    low, high = panda.lower_limits, panda.upper_limits
    q = low + (high - low) * rng.uniform(0.1, 0.9, panda.nq)
    return q, rng.normal(size=panda.nv)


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


def test_task_inertia_is_spd_and_its_definition(panda, rng):
    for _ in range(10):
        q, v = random_state(panda, rng)
        d = panda.compute(q, v)
        np.testing.assert_allclose(d.task_inertia, d.task_inertia.T, atol=1e-9)
        assert np.linalg.eigvalsh(d.task_inertia).min() > 0
        definition = np.linalg.inv(d.jacobian @ np.linalg.inv(d.mass_matrix) @ d.jacobian.T)
        np.testing.assert_allclose(d.task_inertia, definition, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(d.mass_matrix @ d.mass_matrix_inverse, np.eye(7), atol=1e-9)


def test_joint_space_terms_are_pinocchios(panda, rng):
    q, v = random_state(panda, rng)
    d = panda.compute(q, v)
    data = panda.model.createData()
    np.testing.assert_allclose(d.nonlinear_effects, pin.rnea(panda.model, data, q, v, np.zeros(7)))
    np.testing.assert_allclose(d.gravity, pin.computeGeneralizedGravity(panda.model, data, q))


def test_operational_space_equation_holds(panda, rng):
    """With tau = J^T F the task obeys Lambda xdd + mu + p = F (xdd from pinocchio.aba)."""
    for _ in range(5):
        q, v = random_state(panda, rng)
        d = panda.compute(q, v)
        force = rng.normal(size=6) * 10
        qdd = pin.aba(panda.model, panda.model.createData(), q, v, d.jacobian.T @ force)
        xdd = d.jacobian @ qdd + d.jacobian_dot_v
        np.testing.assert_allclose(
            d.task_inertia @ xdd + d.task_coriolis + d.task_gravity, force, rtol=1e-7, atol=1e-7
        )


def test_nullspace_projector_is_dynamically_consistent(panda, rng):
    for _ in range(5):
        q, v = random_state(panda, rng)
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


def test_task_inertia_stays_bounded_at_a_singularity(panda):
    singular = np.zeros(7)  # arm stretched straight up: wrist and shoulder axes align
    d = panda.compute(singular, np.zeros(7))
    eigenvalues = np.linalg.eigvalsh(d.task_inertia)
    assert np.all(np.isfinite(d.task_inertia)) and eigenvalues.min() > 0
    inverse_eigenvalues = np.linalg.eigvalsh(d.jacobian @ d.mass_matrix_inverse @ d.jacobian.T)
    assert inverse_eigenvalues.min() < 1e-9 * inverse_eigenvalues.max()  # truly singular
    assert eigenvalues.max() <= 1.0001 / (panda.singularity_tolerance * inverse_eigenvalues.max())


def test_inertia_scale_scales_mass_matrix_and_gravity(panda, rng):
    scaled = load_robot("panda", inertia_scale=0.8)
    q, v = random_state(panda, rng)
    a, b = panda.compute(q, v), scaled.compute(q, v)
    np.testing.assert_allclose(b.mass_matrix, 0.8 * a.mass_matrix, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b.gravity, 0.8 * a.gravity, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.task_inertia, 0.8 * a.task_inertia, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.jacobian, a.jacobian)


def test_point_mass_offers_the_same_interface():
    model = PointMassModel(0.8)
    d = model.compute(np.array([0.3]), np.array([0.1]))
    assert d.task_inertia[0, 0] == 0.8 and d.jacobian[0, 0] == 1.0
    np.testing.assert_array_equal(d.nullspace_projector, np.zeros((1, 1)))
    assert d.task_coriolis[0] == 0.0 and d.task_gravity[0] == 0.0
