r"""Task-space dynamics: what a model computes for one state (q, v).

For joint-space dynamics :math:`M \ddot q + C \dot q + g = \tau + J^T F_{ext}` and a task
:math:`\dot x = J \dot q`, the operational-space quantities are

.. math::
    \Lambda = (J M^{-1} J^T)^{-1}, \qquad
    \bar J = M^{-1} J^T \Lambda, \qquad
    N = I - J^T \bar J^T

so that with :math:`\tau = J^T F + N \tau_0` the task obeys
:math:`\Lambda \ddot x + \mu + p = F + F_{ext}` with :math:`\mu = \Lambda (J M^{-1} C\dot q -
\dot J \dot q)` and :math:`p = \Lambda J M^{-1} g`, and :math:`\tau_0` acts in the null space
only (:math:`J M^{-1} N = 0`: the projector is dynamically consistent).

Near singularities :math:`J M^{-1} J^T` loses rank. Its eigenvalues are then floored at
``singularity_tolerance`` times the largest before inversion, so :math:`\Lambda` stays finite
and symmetric positive definite (it grows to at most 1 / tolerance times the smallest
regular value); away from singularities it is the exact inverse.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg.lapack

from unified_ic.validation import FloatArray

__all__ = [
    "TaskModel",
    "TaskSpaceDynamics",
    "regularized_task_inertia",
    "symmetrize_upper",
]

_potrf = scipy.linalg.lapack.dpotrf
_potri = scipy.linalg.lapack.dpotri


def regularized_task_inertia(
    inverse_inertia: FloatArray, tolerance: float
) -> tuple[FloatArray, FloatArray]:
    r""":math:`\Lambda` from :math:`J M^{-1} J^T`, with its eigenvalues floored at
    ``tolerance`` times the largest (see the module docstring).

    The regular case costs one Cholesky factorization and inversion (LAPACK): with
    :math:`A = J M^{-1} J^T` and :math:`\Lambda = A^{-1}`, both positive definite,
    :math:`\lambda_{min}(A) = 1/\lambda_{max}(\Lambda) \ge 1 / \mathrm{tr}\,\Lambda` and
    :math:`\lambda_{max}(A) \le \mathrm{tr}\,A`, so
    :math:`\mathrm{tr}\,\Lambda\; \mathrm{tr}\,A < 1/\text{tolerance}` proves that no
    eigenvalue needs the floor; otherwise the eigenvalues are computed and floored.

    Returns:
        :math:`(\Lambda, \Lambda^{-1})`, the second being :math:`J M^{-1} J^T` itself when no
        floor was needed and its floored version otherwise.
    """
    factor, info = _potrf(inverse_inertia, lower=False, clean=False)
    if info == 0:
        inverse, info = _potri(factor, lower=False)
        if info == 0 and inverse.trace() * inverse_inertia.trace() * tolerance < 1.0:
            return symmetrize_upper(inverse), inverse_inertia
    eigenvalues, vectors = np.linalg.eigh(inverse_inertia)
    floor = tolerance * max(float(eigenvalues[-1]), 0.0)
    floored = np.maximum(eigenvalues, floor if floor > 0 else 1.0)
    return (vectors / floored) @ vectors.T, (vectors * floored) @ vectors.T


class _LowerIndices(dict[int, tuple[np.ndarray, np.ndarray]]):
    def __missing__(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        self[size] = np.tril_indices(size, -1)
        return self[size]


#: Strictly lower-triangular indices by matrix size (to symmetrize LAPACK's upper results).
_LOWER = _LowerIndices()


def symmetrize_upper(matrix: FloatArray) -> FloatArray:
    """Copy the upper triangle onto the lower one, in place; returns ``matrix``."""
    lower = _LOWER[matrix.shape[0]]
    matrix[lower] = matrix.T[lower]
    return matrix


@dataclass(eq=False)
class TaskSpaceDynamics:
    """Kinematics and dynamics of the task frame at one state; all in the world frame.

    A record computed once per sample: treat it as read-only (it is not frozen because a
    frozen dataclass costs microseconds to build, and one is built every sample).

    Attributes:
        position: Task frame origin in the world [m], shape (3,) (or (d,) for a point mass).
        rotation: Task frame orientation in the world, shape (3, 3); ``None`` for a point mass.
        jacobian: :math:`J`, shape (m, nv): maps :math:`\\dot q` to the task twist
            (linear velocity of the origin, then angular velocity; both in world axes).
        jacobian_dot_v: :math:`\\dot J \\dot q`, shape (m,): the task acceleration at
            :math:`\\ddot q = 0` (classical, not spatial).
        mass_matrix_inverse: :math:`M^{-1}`, shape (nv, nv), symmetric.
        nonlinear_effects: :math:`C \\dot q + g`, shape (nv,) [N m].
        task_inertia: :math:`\\Lambda`, shape (m, m).
        task_inertia_inverse: :math:`\\Lambda^{-1}`, shape (m, m): :math:`J M^{-1} J^T` away
            from singularities, floored like :math:`\\Lambda` near them.
        joint_terms: Computes :math:`(M, g)` on first use of :attr:`mass_matrix` or
            :attr:`gravity` (they are not needed on the control path).
    """

    position: FloatArray
    rotation: FloatArray | None
    jacobian: FloatArray
    jacobian_dot_v: FloatArray
    mass_matrix_inverse: FloatArray
    nonlinear_effects: FloatArray
    task_inertia: FloatArray
    task_inertia_inverse: FloatArray
    joint_terms: Callable[[], tuple[FloatArray, FloatArray]]

    @cached_property
    def _joint_terms(self) -> tuple[FloatArray, FloatArray]:
        return self.joint_terms()

    @property
    def mass_matrix(self) -> FloatArray:
        """:math:`M`, shape (nv, nv), symmetric."""
        return self._joint_terms[0]

    @property
    def gravity(self) -> FloatArray:
        """:math:`g`, shape (nv,) [N m]."""
        return self._joint_terms[1]

    @property
    def coriolis(self) -> FloatArray:
        """:math:`C \\dot q` [N m]."""
        return self.nonlinear_effects - self.gravity

    @cached_property
    def dynamically_consistent_inverse(self) -> FloatArray:
        """:math:`\\bar J = M^{-1} J^T \\Lambda`, shape (nv, m)."""
        return self.mass_matrix_inverse @ self.jacobian.T @ self.task_inertia

    @cached_property
    def nullspace_projector(self) -> FloatArray:
        """:math:`N = I - J^T \\bar J^T`, shape (nv, nv), acting on joint torques."""
        nv = self.jacobian.shape[1]
        return np.eye(nv) - self.jacobian.T @ self.dynamically_consistent_inverse.T

    def project_to_nullspace(self, torque: FloatArray) -> FloatArray:
        """:math:`N \\tau_0 = \\tau_0 - J^T \\Lambda J M^{-1} \\tau_0` by matrix-vector
        products only [N m]."""
        jacobian = self.jacobian
        return torque - jacobian.T @ (
            self.task_inertia @ (jacobian @ (self.mass_matrix_inverse @ torque))
        )

    @cached_property
    def task_coriolis(self) -> FloatArray:
        """:math:`\\mu = \\Lambda (J M^{-1} C \\dot q - \\dot J \\dot q)` [N]."""
        return self.task_inertia @ (
            self.jacobian @ (self.mass_matrix_inverse @ self.coriolis) - self.jacobian_dot_v
        )

    @cached_property
    def task_gravity(self) -> FloatArray:
        """:math:`p = \\Lambda J M^{-1} g` [N]."""
        return self.task_inertia @ (self.jacobian @ (self.mass_matrix_inverse @ self.gravity))


class TaskModel(ABC):
    """A model that computes :class:`TaskSpaceDynamics` for a state.

    Attributes:
        nq: Size of the configuration.
        nv: Size of the velocity.
        dimension: Size of the task space (6 for a pose, d for a point mass).
    """

    nq: int
    nv: int
    dimension: int

    @abstractmethod
    def compute(self, q: FloatArray, v: FloatArray) -> TaskSpaceDynamics:
        """Task-space dynamics at ``(q, v)``."""
