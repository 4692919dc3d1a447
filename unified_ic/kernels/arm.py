r"""The arm's per-sample terms: the task inertia with its bound, and the torque mapping
with the null-space posture and the torque and torque-rate limits."""

from __future__ import annotations

import math

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels.linalg import (
    _cholesky,
    _cholesky_inverse,
    _copy_into,
    _matvec,
    _minus,
    _plus,
    _transposed_matvec,
)
from unified_ic.validation import FloatArray

__all__ = [
    "arm_torque",
    "arm_torque_into",
    "regular_task_inertia",
    "saturate",
    "task_inertia_terms",
    "task_inertia_terms_into",
]


@_compile
def regular_task_inertia(
    inverse_inertia: FloatArray, inverse_bound: FloatArray
) -> tuple[FloatArray, bool]:
    r""":math:`(\Lambda, \mathrm{regular})` from :math:`A = J M^{-1} J^T` and the diagonal
    :math:`b^{-1}` of :math:`B^{-1}`: :math:`\Lambda = A^{-1}` when :math:`A - B^{-1} \succ 0`
    (that is :math:`\Lambda \prec B`); otherwise ``regular`` is False and :math:`\Lambda` is
    not computed (a zero matrix): the caller takes the bounded path."""
    size = inverse_inertia.shape[0]
    if inverse_inertia.shape[1] != size or inverse_bound.shape != (size,):
        raise ValueError("regular_task_inertia: expected a (d, d) matrix and d bounds")
    shifted = np.empty((size, size))  # A - B^-1
    for i in range(size):
        for j in range(size):
            shifted[i, j] = inverse_inertia[i, j]
        shifted[i, i] -= inverse_bound[i]
    factor = np.zeros((size, size))
    if not _cholesky(shifted, factor) or not _cholesky(inverse_inertia, factor):
        return np.zeros((size, size)), False
    return _cholesky_inverse(factor), True


@_compile
def task_inertia_terms_into(
    jacobian: FloatArray,
    inverse_mass: FloatArray,
    velocity: FloatArray,
    inverse_bound: FloatArray,
    inverse_inertia: FloatArray,
    inertia: FloatArray,
    twist: FloatArray,
) -> bool:
    r""":func:`task_inertia_terms` written into the caller's arrays ``inverse_inertia``
    :math:`A` and ``inertia`` :math:`\Lambda` (m x m) and ``twist`` :math:`J \dot q` (m,);
    returns ``regular``. (Numba returns each new array as a fresh Python object, which costs
    more than the arithmetic here: the control path passes arrays it made itself.)"""
    rows, cols = jacobian.shape
    if (
        inverse_mass.shape != (cols, cols)
        or velocity.shape != (cols,)
        or inverse_inertia.shape != (rows, rows)
        or inertia.shape != (rows, rows)
        or twist.shape != (rows,)
    ):
        raise ValueError(
            "task_inertia_terms: expected J (m, n), M^-1 (n, n), v (n,) and outputs (m, m), "
            "(m, m), (m,)"
        )
    product = np.zeros((rows, cols))  # J M^-1
    for i in range(rows):
        for k in range(cols):
            value = jacobian[i, k]
            for j in range(cols):
                product[i, j] += value * inverse_mass[k, j]
    for i in range(rows):
        for j in range(i, rows):
            total = 0.0
            for k in range(cols):
                total += product[i, k] * jacobian[j, k]
            inverse_inertia[i, j] = total
            inverse_inertia[j, i] = total
    regular_inertia, regular = regular_task_inertia(inverse_inertia, inverse_bound)
    _copy_into(inertia, regular_inertia)
    for i in range(rows):
        total = 0.0
        for k in range(cols):
            total += jacobian[i, k] * velocity[k]
        twist[i] = total
    return regular


@_compile
def task_inertia_terms(
    jacobian: FloatArray, inverse_mass: FloatArray, velocity: FloatArray, inverse_bound: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, bool]:
    r""":math:`(A, \Lambda, J \dot q, \mathrm{regular})` with :math:`A = J M^{-1} J^T`
    (symmetric) and :math:`\Lambda, \mathrm{regular}` as :func:`regular_task_inertia`."""
    rows = jacobian.shape[0]
    inverse_inertia, inertia, twist = np.empty((rows, rows)), np.empty((rows, rows)), np.empty(rows)
    regular = task_inertia_terms_into(
        jacobian, inverse_mass, velocity, inverse_bound, inverse_inertia, inertia, twist
    )
    return inverse_inertia, inertia, twist, regular


@_compile
def _saturate_into(
    torque: FloatArray,
    previous: FloatArray,
    has_previous: bool,
    limits: FloatArray,
    out: FloatArray,
) -> bool:
    """:func:`saturate` written into ``out``; returns whether it differs from ``torque``."""
    size = torque.size
    if (
        torque.ndim != 1
        or previous.shape != (size,)
        or limits.shape != (2, size)
        or out.shape != (size,)
    ):
        raise ValueError("saturate: expected torques (n,), previous (n,) and limits (2, n)")
    changed = False
    for i in range(size):
        value = torque[i]
        if has_previous:
            low, high = previous[i] - limits[1, i], previous[i] + limits[1, i]
            if math.isnan(low) or math.isnan(high):  # a nan bound gives nan, as np.clip does
                value = math.nan
            if value < low:
                value = low
            if value > high:
                value = high
        if value < -limits[0, i]:
            value = -limits[0, i]
        if value > limits[0, i]:
            value = limits[0, i]
        out[i] = value
        if value != torque[i]:
            changed = True
    return changed


@_compile
def saturate(
    torque: FloatArray, previous: FloatArray, has_previous: bool, limits: FloatArray
) -> tuple[FloatArray, bool]:
    r""":math:`\mathrm{clip}(\mathrm{clip}(\tau, \tau_{prev} \pm s), \pm\tau_{max})` and whether
    it differs from :math:`\tau`. ``limits`` is (2, n): :math:`\tau_{max}`, then the rate step
    :math:`s = \dot\tau_{max} \Delta t` (``inf``: no limit); without ``has_previous`` only the
    magnitude is limited. NaN passes through (and counts as saturated)."""
    out = np.empty(torque.size)
    changed = _saturate_into(torque, previous, has_previous, limits, out)
    return out, changed


@_compile
def arm_torque_into(
    force: FloatArray,
    jacobian: FloatArray,
    task_inertia: FloatArray,
    jacobian_dot_v: FloatArray,
    inverse_mass: FloatArray,
    nonlinear: FloatArray,
    q: FloatArray,
    v: FloatArray,
    posture: FloatArray,
    previous: FloatArray,
    has_previous: bool,
    limits: FloatArray,
    raw: FloatArray,
    limited: FloatArray,
) -> bool:
    """:func:`arm_torque` written into the caller's arrays ``raw`` and ``limited`` (n,);
    returns whether they differ."""
    size = q.size
    rows = force.size
    if (
        force.shape != (rows,)
        or jacobian.shape != (rows, size)
        or task_inertia.shape != (rows, rows)
        or jacobian_dot_v.shape != (rows,)
        or inverse_mass.shape != (size, size)
        or nonlinear.shape != (size,)
        or q.shape != (size,)
        or v.shape != (size,)
        or posture.shape != (3, size)
        or raw.shape != (size,)
        or limited.shape != (size,)
    ):
        raise ValueError("arm_torque: the shapes of the task and joint terms do not agree")
    posture_torque = np.empty(size)
    for i in range(size):
        posture_torque[i] = posture[1, i] * (posture[0, i] - q[i]) - posture[2, i] * v[i]
    accel = _plus(jacobian_dot_v, _matvec(jacobian, _matvec(inverse_mass, posture_torque)))
    task = _minus(force, _matvec(task_inertia, accel))
    mapped = _transposed_matvec(jacobian, task)
    for i in range(size):
        raw[i] = mapped[i] + nonlinear[i] + posture_torque[i]
    return _saturate_into(raw, previous, has_previous, limits, limited)


@_compile
def arm_torque(
    force: FloatArray,
    jacobian: FloatArray,
    task_inertia: FloatArray,
    jacobian_dot_v: FloatArray,
    inverse_mass: FloatArray,
    nonlinear: FloatArray,
    q: FloatArray,
    v: FloatArray,
    posture: FloatArray,
    previous: FloatArray,
    has_previous: bool,
    limits: FloatArray,
) -> tuple[FloatArray, FloatArray, bool]:
    r"""The arm's joint torque for the task force :math:`F`, raw and saturated.

    .. math::
        \tau_0 = K_n (q_n - q) - D_n \dot q, \qquad
        \tau = J^T \big(F - \Lambda (\dot J \dot q + J M^{-1} \tau_0)\big) + C \dot q + g
               + \tau_0

    (:math:`J^T (F - \Lambda \dot J \dot q) + N \tau_0` with the dynamically consistent null
    space, in one product with :math:`J^T`). ``posture`` is (3, n): :math:`q_n, K_n, D_n`
    (zero gains: no posture control); ``limits`` as in :func:`saturate`. Returns
    ``(raw, saturated torque, whether they differ)``.
    """
    raw, limited = np.empty(q.size), np.empty(q.size)
    changed = arm_torque_into(
        force, jacobian, task_inertia, jacobian_dot_v, inverse_mass, nonlinear, q, v, posture,
        previous, has_previous, limits, raw, limited,
    )  # fmt: skip
    return raw, limited, changed
