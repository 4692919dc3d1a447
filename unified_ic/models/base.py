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

Near a singularity :math:`J M^{-1} J^T` loses rank and :math:`\Lambda` grows without bound:
the apparent mass along the direction the arm can no longer move. A controller whose gains
scale with :math:`\Lambda` (inertia-shaped gains, :math:`\Lambda \dot J \dot q`, the null-space
projector) then asks for torques far beyond the motors' for millimetre errors.
:class:`TaskInertiaBound` caps :math:`\Lambda` at a physical bound instead, a largest apparent
mass and rotational inertia:

.. math::
    \Lambda \preceq B = \mathrm{diag}(m_{max} I_3,\; I_{max} I_3)

so that the kinetic energy :math:`\tfrac12 \dot x^T \Lambda \dot x` of a task twist never
exceeds that of a body of mass :math:`m_{max}` and inertia :math:`I_{max}`. Away from
singularities (when :math:`\Lambda \prec B`) :math:`\Lambda` is the exact inverse. Near them
the eigenvalues of :math:`B^{1/2} \Lambda^{-1} B^{1/2}` (dimensionless, so that translations and
rotations compare in the units of the bound) are floored at 1; :math:`\Lambda` stays symmetric
positive definite and continuous in :math:`q`, and only the directions that reach the bound
change. (Zeroing them instead, as a pseudo-inverse does, makes :math:`\Lambda` jump at the
threshold and singular, which the admittance filter and the reset map cannot use.)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from functools import cached_property

import numpy as np
import numpy.typing as npt
import scipy.linalg.lapack

from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.kernels import regular_task_inertia
from unified_ic.validation import FloatArray

__all__ = [
    "TaskInertiaBound",
    "TaskModel",
    "TaskSpaceDynamics",
    "symmetrize_upper",
]

# LAPACK through SciPy, called with positional arguments (keywords cost f2py 0.2 us a call).
_syevd = scipy.linalg.lapack.dsyevd  # (a) -> (eigenvalues ascending, eigenvectors, info)


class TaskInertiaBound:
    r"""An upper bound :math:`B = \mathrm{diag}(b)` on the task inertia, :math:`\Lambda \preceq B`.

    :meth:`task_inertia` returns the exact :math:`\Lambda = (J M^{-1} J^T)^{-1}` when it lies
    strictly below :math:`B`, and otherwise the inertia whose eigenvalues in the metric of
    :math:`B` are capped at 1:

    .. math::
        \tilde A = B^{1/2} (J M^{-1} J^T) B^{1/2} = V \mathrm{diag}(a) V^T, \qquad
        \Lambda = B^{1/2} V \mathrm{diag}\big(1 / \max(a_i, 1)\big) V^T B^{1/2}

    Consequences used by the controllers and checked by the tests:

    - :math:`\Lambda \preceq B` always: no direction weighs more than the bound;
    - :math:`\Lambda^{-1} \succeq J M^{-1} J^T`, equal outside the capped directions;
    - for any task vector :math:`y`, the joint torque :math:`\tau = J^T \Lambda y` obeys
      :math:`\tau^T M^{-1} \tau \le y^T B y`, since
      :math:`B^{-1/2} \Lambda J M^{-1} J^T \Lambda B^{-1/2}` has eigenvalues
      :math:`\min(a_i, 1/a_i) \le 1`. Hence :math:`|\tau_j| \le \sqrt{M_{jj}\, y^T B y}`:
      an inertia-shaped PD :math:`K_p = \omega^2 \Lambda` turns a translation error
      :math:`\delta` into at most :math:`\omega^2 |\delta| \sqrt{m_{max} M_{jj}}` on joint j,
      however close the arm is to a singularity.

    Cost in the regular case: two Cholesky factorizations (one of :math:`J M^{-1} J^T - B^{-1}`,
    which succeeds exactly when :math:`\Lambda \prec B`) and the inverse from the second, in
    one compiled call (:func:`~unified_ic.kernels.regular_task_inertia`); a symmetric
    eigendecomposition only where the bound is active.

    Args:
        bound: The diagonal :math:`b` of :math:`B`, one positive finite value per task
            coordinate [kg for translations, kg m^2 for rotations].

    Attributes:
        bound: :math:`b` (read-only).
    """

    def __init__(self, bound: npt.ArrayLike) -> None:
        values = np.array(bound, dtype=float).reshape(-1)
        if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0.0):
            raise InvalidParameterError("task inertia bound", bound, "finite values > 0")
        values.setflags(write=False)
        self.bound: FloatArray = values
        root = np.sqrt(values)
        self.inverse_diagonal: FloatArray = 1.0 / values  # B^-1 = diag(1 / b)
        self.inverse_diagonal.setflags(write=False)
        self._scale = np.outer(root, root)  # B^1/2 X B^1/2 = X * scale (elementwise)
        self._unscale = 1.0 / self._scale

    @classmethod
    def for_pose(cls, mass: float, inertia: float) -> TaskInertiaBound:
        r"""The bound :math:`\mathrm{diag}(m_{max} I_3, I_{max} I_3)` of a pose task (linear,
        then angular coordinates) with ``mass`` [kg] and ``inertia`` [kg m^2]."""
        return cls([mass] * 3 + [inertia] * 3)

    @property
    def dimension(self) -> int:
        """Size of the task space."""
        return int(self.bound.size)

    def task_inertia(self, inverse_inertia: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        r""":math:`\Lambda` from :math:`J M^{-1} J^T`, bounded by :math:`B`.

        Args:
            inverse_inertia: :math:`J M^{-1} J^T`, symmetric positive semi-definite
                (only its lower triangle is read on the regular path).

        Returns:
            ``(Lambda, Lambda^-1, bounded)``: the task inertia, its inverse (``inverse_inertia``
            itself when the bound is not active, else the floored matrix) and whether the bound
            was active.
        """
        inverse_inertia = np.asarray(inverse_inertia, dtype=float)
        size = self.bound.size
        if inverse_inertia.shape != (size, size):
            raise DimensionError("inverse_inertia", inverse_inertia.shape, f"({size}, {size})")
        inertia, regular = regular_task_inertia(inverse_inertia, self.inverse_diagonal)
        if regular:  # A - B^-1 > 0: Lambda < B
            return inertia, inverse_inertia, False
        if not np.isfinite(inverse_inertia).all():  # a diverged state: nan for the caller to see
            return np.full((size, size), np.nan), inverse_inertia, False
        scaled = inverse_inertia * self._scale
        eigenvalues, vectors, info = _syevd(scaled)
        if info != 0:  # LAPACK did not converge (not seen on finite input): the slow path
            eigenvalues, vectors = np.linalg.eigh(scaled)
        floored = np.maximum(eigenvalues, 1.0)
        inertia = ((vectors / floored) @ vectors.T) * self._scale
        floored_inverse = ((vectors * floored) @ vectors.T) * self._unscale
        return inertia, floored_inverse, True

    def __repr__(self) -> str:
        return f"TaskInertiaBound({self.bound.tolist()})"


_LOWER: dict[int, npt.NDArray[np.bool_]] = {}


def symmetrize_upper(matrix: FloatArray) -> FloatArray:
    """Copy the upper triangle onto the lower one, in place; returns ``matrix``."""
    size = matrix.shape[0]
    lower = _LOWER.get(size)
    if lower is None:
        lower = _LOWER[size] = np.tril(np.ones((size, size), dtype=bool), -1)
    matrix[lower] = matrix.T[lower]
    return matrix


class TaskSpaceDynamics:
    r"""Kinematics and dynamics of the task frame at one state; all in the world frame.

    A record computed once per sample: treat it as read-only (a plain class, built from
    positional arguments, because one is built every sample and a frozen dataclass costs
    microseconds).

    Args:
        position: Task frame origin in the world [m], shape (3,) (or (d,) for a point mass).
        rotation: Task frame orientation in the world, shape (3, 3); ``None`` for a point mass.
        jacobian: :math:`J`, shape (m, nv): maps :math:`\dot q` to the task twist
            (linear velocity of the origin, then angular velocity; both in world axes).
        jacobian_dot_v: :math:`\dot J \dot q`, shape (m,): the task acceleration at
            :math:`\ddot q = 0` (classical, not spatial).
        mass_matrix_inverse: :math:`M^{-1}`, shape (nv, nv), symmetric.
        nonlinear_effects: :math:`C \dot q + g`, shape (nv,) [N m].
        task_inertia: :math:`\Lambda`, shape (m, m).
        task_inertia_inverse: :math:`\Lambda^{-1}`, shape (m, m): :math:`J M^{-1} J^T` unless
            the inertia bound was active (then the floored matrix, the exact inverse of
            :attr:`task_inertia`).
        joint_terms: Computes :math:`(M, g)` at a configuration; called with
            ``configuration`` on first use of :attr:`mass_matrix` or :attr:`gravity` (they are
            not needed on the control path).
        configuration: :math:`q` [rad] (a copy).
        pose: ``[R | p]``, shape (3, 4), for a pose task (``position`` and ``rotation`` are
            views of it); ``None`` otherwise.
        inertia_bounded: Whether :math:`\Lambda` was capped by the model's
            :class:`TaskInertiaBound` (a posture near a singularity).
        task_velocity: The task twist :math:`J \dot q`, shape (m,), if the model formed it
            (``None``: form it from :attr:`jacobian`).
    """

    def __init__(
        self,
        position: FloatArray,
        rotation: FloatArray | None,
        jacobian: FloatArray,
        jacobian_dot_v: FloatArray,
        mass_matrix_inverse: FloatArray,
        nonlinear_effects: FloatArray,
        task_inertia: FloatArray,
        task_inertia_inverse: FloatArray,
        joint_terms: Callable[[FloatArray], tuple[FloatArray, FloatArray]],
        configuration: FloatArray,
        pose: FloatArray | None = None,
        inertia_bounded: bool = False,
        task_velocity: FloatArray | None = None,
    ) -> None:
        self.position = position
        self.rotation = rotation
        self.jacobian = jacobian
        self.jacobian_dot_v = jacobian_dot_v
        self.mass_matrix_inverse = mass_matrix_inverse
        self.nonlinear_effects = nonlinear_effects
        self.task_inertia = task_inertia
        self.task_inertia_inverse = task_inertia_inverse
        self.joint_terms = joint_terms
        self.configuration = configuration
        self.pose = pose
        self.inertia_bounded = inertia_bounded
        self.task_velocity = task_velocity

    @cached_property
    def _joint_terms(self) -> tuple[FloatArray, FloatArray]:
        return self.joint_terms(self.configuration)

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
