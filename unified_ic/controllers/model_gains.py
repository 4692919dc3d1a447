r"""Gains derived from an arm's model: the target stiffness and the null-space posture's gains
held to what the arm's inertia can take at the sampling rate.

A gain :math:`K` on an inertia :math:`m`, with the damping :math:`D = 2\zeta\sqrt{K m}`, is
a mode of frequency :math:`\omega = \sqrt{K/m}`. The controller computes the force from the
state at the start of a sample and the simulator steps semi-implicitly, so the sampled mode
:math:`v^+ = v - \Delta t (K e + D v)/m`, :math:`e^+ = e + \Delta t v^+` is stable iff

.. math::
    \omega \Delta t < 2 \left(\sqrt{1 + \zeta^2} - \zeta\right)

(1.04 for :math:`\zeta = 0.7`: :func:`sampled_mode_limit`). A derived gain ("auto" in a
scenario) is the nominal gain where the arm holds it, and lowered where it does not, so that
its fastest mode stays at :data:`MODE_LIMIT` (:math:`\omega \Delta t = 0.5`, a mode of 12.6
samples per period, half the limit's frequency): the task stiffness's modes are those of
:math:`(\Lambda, K_d)` (the largest :math:`\omega^2` is the largest eigenvalue of
:math:`\Lambda^{-1/2} K_d \Lambda^{-1/2}`), the null-space posture's those of the
null-space inertia :math:`Z^T M Z` (:math:`Z` an orthonormal basis of the Jacobian's null
space) with :math:`K_n` and :math:`D_n` on every joint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from unified_ic.controllers.defaults import DEFAULT_NULLSPACE_DAMPING, DEFAULT_NULLSPACE_STIFFNESS
from unified_ic.validation import FloatArray

if TYPE_CHECKING:
    from unified_ic.models.robot import RobotModel

__all__ = [
    "MODE_LIMIT",
    "fastest_mode",
    "home_nullspace_gains",
    "limited_nullspace_gains",
    "limited_stiffness",
    "nullspace_inertia",
    "sampled_mode_limit",
]

#: The fastest mode a derived gain allows, :math:`\omega \Delta t` (see the module docstring).
MODE_LIMIT = 0.5
#: The damping ratio the null-space damping's limit assumes.
NULLSPACE_DAMPING_RATIO = 0.7


def sampled_mode_limit(ratio: float) -> float:
    """The largest :math:`\\omega \\Delta t` of a stable sampled mode of damping ratio
    ``ratio`` (the module docstring's bound)."""
    return 2.0 * (math.sqrt(1.0 + ratio**2) - ratio)


def fastest_mode(inertia: FloatArray, stiffness: FloatArray) -> tuple[float, FloatArray]:
    """:math:`\\omega_{max}` [rad/s] of the modes of ``(inertia, stiffness)`` and its
    direction (the generalized eigenvector, unit length)."""
    root = np.linalg.cholesky(inertia)
    inverse = np.linalg.inv(root)
    values, vectors = np.linalg.eigh(inverse @ stiffness @ inverse.T)
    direction = inverse.T @ vectors[:, -1]
    return math.sqrt(max(float(values[-1]), 0.0)), direction / np.linalg.norm(direction)


def limited_stiffness(
    inertia: FloatArray, stiffness: Sequence[float], derived: Sequence[bool], dt: float
) -> tuple[float, ...]:
    """``stiffness`` (the diagonal of :math:`K_d`) with its ``derived`` entries scaled down by
    one factor until the fastest mode on ``inertia`` is at most :data:`MODE_LIMIT` /
    ``dt``, as far as they can (unchanged where the arm holds the nominal gains)."""
    nominal = np.asarray(stiffness, dtype=float)
    mask = np.asarray(derived, dtype=bool)
    limit = MODE_LIMIT / dt

    def scaled(factor: float) -> FloatArray:
        return np.where(mask, factor * nominal, nominal)

    if not mask.any() or fastest_mode(inertia, np.diag(nominal))[0] <= limit:
        return tuple(float(v) for v in nominal)
    low, high = 0.0, 1.0  # the largest factor whose fastest mode is within the limit
    for _ in range(60):
        middle = 0.5 * (low + high)
        if fastest_mode(inertia, np.diag(scaled(middle)))[0] <= limit:
            low = middle
        else:
            high = middle
    return tuple(float(v) for v in scaled(low))


def nullspace_inertia(mass_matrix: FloatArray, jacobian: FloatArray) -> float | None:
    """The smallest eigenvalue of :math:`Z^T M Z` [kg m^2] (``None`` without a null space:
    an arm of as many joints as task dimensions)."""
    basis = scipy.linalg.null_space(jacobian)
    if basis.shape[1] == 0:
        return None
    return float(np.linalg.eigvalsh(basis.T @ mass_matrix @ basis)[0])


def limited_nullspace_gains(
    mass_matrix: FloatArray,
    jacobian: FloatArray,
    stiffness: float,
    damping: float,
    dt: float,
) -> tuple[float, float]:
    """:math:`(K_n, D_n)` [N m/rad, N m s/rad]: the nominal ``stiffness`` and ``damping``,
    each at most what the null-space inertia :math:`m_z` holds at :data:`MODE_LIMIT`:
    :math:`K_n \\le (\\omega_c)^2 m_z`, :math:`D_n \\le 2 \\zeta \\omega_c m_z`, with
    :math:`\\omega_c` = ``MODE_LIMIT / dt`` and :math:`\\zeta` = 0.7."""
    inertia = nullspace_inertia(mass_matrix, jacobian)
    if inertia is None:
        return float(stiffness), float(damping)
    limit = MODE_LIMIT / dt
    return (
        float(min(stiffness, limit**2 * inertia)),
        float(min(damping, 2.0 * NULLSPACE_DAMPING_RATIO * limit * inertia)),
    )


def home_nullspace_gains(
    model: RobotModel,
    dt: float,
    stiffness: float = DEFAULT_NULLSPACE_STIFFNESS,
    damping: float = DEFAULT_NULLSPACE_DAMPING,
) -> tuple[float, float]:
    """:func:`limited_nullspace_gains` of ``model`` at its home posture (the null-space
    posture's gains of a controller built with its defaults, and of a scenario's "auto")."""
    start = model.compute(model.home, np.zeros(model.nv))
    return limited_nullspace_gains(start.mass_matrix, start.jacobian, stiffness, damping, dt)
