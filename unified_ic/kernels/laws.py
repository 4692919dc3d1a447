r"""The laws of the paper, the one source of each: impedance (3) and its rate, the model's
error acceleration, the position loop (4) and the reset map (11) (the admittance filter (6)
is :mod:`unified_ic.kernels.filter`). :mod:`unified_ic.controllers.laws` (the NumPy callers
and the stability analysis) and the arm's one-call samples (:mod:`unified_ic.kernels.pose`)
call these."""

from __future__ import annotations

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels.linalg import _square, _vectors
from unified_ic.validation import FloatArray

__all__ = [
    "error_acceleration",
    "impedance_force",
    "impedance_force_rate",
    "position_loop_force",
    "reset_admittance_state",
]


@_compile
def impedance_force(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    inertia_ratio: FloatArray | None,
    task_inertia: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""Impedance control, eq. (3) lifted to task space:

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    ``inertia_ratio`` is :math:`\Lambda M_d^{-1}`, or ``None`` for :math:`M_d = \Lambda`:
    then :math:`F = \Lambda \ddot x_0 - D_d \dot e - K_d e` and :math:`F_{ext}` is not read
    (impedance control with the model's inertia needs no force sensor)."""
    size = error.size
    message = "impedance_force: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, wrench_ext)
    _vectors(message, size, reference_acceleration, error, error)
    _square(message, size, task_inertia, damping, stiffness)
    force = np.empty(size)
    if inertia_ratio is None:
        for i in range(size):
            inertial = 0.0
            damped = 0.0
            elastic = 0.0
            for k in range(size):
                inertial += task_inertia[i, k] * reference_acceleration[k]
                damped += damping[i, k] * error_rate[k]
                elastic += stiffness[i, k] * error[k]
            force[i] = (inertial - damped) - elastic
        return force
    _square(message, size, inertia_ratio, inertia_ratio, inertia_ratio)
    inner = np.empty(size)  # F_ext - D_d de - K_d e
    for i in range(size):
        damped = 0.0
        elastic = 0.0
        for k in range(size):
            damped += damping[i, k] * error_rate[k]
            elastic += stiffness[i, k] * error[k]
        inner[i] = (wrench_ext[i] - damped) - elastic
    for i in range(size):
        shaped = 0.0
        inertial = 0.0
        for k in range(size):
            shaped += inertia_ratio[i, k] * inner[k]
            inertial += task_inertia[i, k] * reference_acceleration[k]
        force[i] = (shaped - wrench_ext[i]) + inertial
    return force


@_compile
def impedance_force_rate(
    error_rate: FloatArray,
    error_accel: FloatArray,
    wrench_rate: FloatArray,
    inertia_ratio: FloatArray | None,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The time derivative of (3) along the motion, for constant :math:`\Lambda` and
    :math:`\dddot x_0 = 0`:

    .. math::
        \dot F = (\Lambda M_d^{-1} - I) \dot F_{ext} - \Lambda M_d^{-1} (D_d \ddot e + K_d \dot e)

    (``inertia_ratio`` ``None``: :math:`M_d = \Lambda`, and :math:`\dot F_{ext}` drops out)."""
    size = error_rate.size
    message = "impedance_force_rate: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error_rate, error_accel, wrench_rate)
    _square(message, size, damping, stiffness, stiffness)
    inner = np.empty(size)  # dF_ext - D_d dde - K_d de (without dF_ext for M_d = Lambda)
    for i in range(size):
        damped = 0.0
        elastic = 0.0
        for k in range(size):
            damped += damping[i, k] * error_accel[k]
            elastic += stiffness[i, k] * error_rate[k]
        inner[i] = -damped - elastic if inertia_ratio is None else wrench_rate[i] - damped - elastic
    if inertia_ratio is None:
        return inner
    _square(message, size, inertia_ratio, inertia_ratio, inertia_ratio)
    rate = np.empty(size)
    for i in range(size):
        total = 0.0
        for k in range(size):
            total += inertia_ratio[i, k] * inner[k]
        rate[i] = total - wrench_rate[i]
    return rate


@_compile
def error_acceleration(
    force: FloatArray,
    wrench_ext: FloatArray,
    inverse_inertia: FloatArray,
    reference_acceleration: FloatArray,
) -> FloatArray:
    r"""The model-predicted error acceleration
    :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0`."""
    size = force.size
    _vectors("error_acceleration: expected (d,) vectors", size, force, wrench_ext,
             reference_acceleration)  # fmt: skip
    _square("error_acceleration: expected a (d, d) inverse inertia", size, inverse_inertia,
            inverse_inertia, inverse_inertia)  # fmt: skip
    accel = np.empty(size)
    for i in range(size):
        total = 0.0
        for k in range(size):
            total += inverse_inertia[i, k] * (force[k] + wrench_ext[k])
        accel[i] = total - reference_acceleration[i]
    return accel


@_compile
def position_loop_force(
    error: FloatArray,
    error_rate: FloatArray,
    desired_error: FloatArray,
    stiffness: FloatArray,
    damping: FloatArray,
) -> FloatArray:
    r"""The admittance controller's PD position loop, eq. (4), in error coordinates:
    :math:`F = K_p (e_d - e) - K_v \dot e` (:math:`= K_p (x_d - x) - K_v \dot x` for
    :math:`\dot x_0 = 0`)."""
    size = error.size
    _vectors("position_loop_force: expected (d,) vectors", size, error, error_rate,
             desired_error)  # fmt: skip
    _square("position_loop_force: expected (d, d) gains", size, stiffness, damping, damping)
    force = np.empty(size)
    for i in range(size):
        elastic = 0.0
        damped = 0.0
        for k in range(size):
            elastic += stiffness[i, k] * (desired_error[k] - error[k])
            damped += damping[i, k] * error_rate[k]
        force[i] = elastic - damped
    return force


@_compile
def reset_admittance_state(
    error: FloatArray,
    error_rate: FloatArray,
    force: FloatArray,
    force_rate: FloatArray,
    error_accel: FloatArray,
    stiffness_inverse: FloatArray,
    damping: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    r"""The reset map :math:`S_{ai}` of eq. (11) in task space: the admittance filter's
    state for which the position loop (4) continues ``force`` and ``force_rate``,

    .. math::
        e_d = e + K_p^{-1} (F + K_v \dot e), \qquad
        \dot e_d = \dot e + K_p^{-1} (\dot F + K_v \ddot e)

    with :math:`\ddot e` of :func:`error_acceleration`. Returns :math:`(e_d, \dot e_d)`."""
    size = error.size
    message = "reset_admittance_state: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, force)
    _vectors(message, size, force_rate, error_accel, error)
    _square(message, size, stiffness_inverse, damping, damping)
    offset = np.empty(size)  # F + K_v de
    offset_rate = np.empty(size)  # dF + K_v dde
    for i in range(size):
        damped = 0.0
        damped_rate = 0.0
        for k in range(size):
            damped += damping[i, k] * error_rate[k]
            damped_rate += damping[i, k] * error_accel[k]
        offset[i] = force[i] + damped
        offset_rate[i] = force_rate[i] + damped_rate
    desired = np.empty(size)
    desired_rate = np.empty(size)
    for i in range(size):
        total = 0.0
        total_rate = 0.0
        for k in range(size):
            total += stiffness_inverse[i, k] * offset[k]
            total_rate += stiffness_inverse[i, k] * offset_rate[k]
        desired[i] = error[i] + total
        desired_rate[i] = error_rate[i] + total_rate
    return desired, desired_rate
