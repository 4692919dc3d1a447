r"""The admittance filter (6), the one source of each part: the target impedance's ODE, its
trapezoidal step over one sample, and the motion of its anchor :math:`x_0` over that sample.
:class:`~unified_ic.controllers.AdmittanceFilter`, the arm's one-call samples
(:mod:`unified_ic.kernels.pose`) and the sampled analysis call these."""

from __future__ import annotations

import math

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels._compile import inlined as _inline
from unified_ic.kernels.linalg import _cholesky, _lu_solve, _square, _vectors
from unified_ic.kernels.records import FilterGains
from unified_ic.validation import FloatArray

__all__ = ["anchor_drift", "filter_step", "target_acceleration", "trapezoid_step"]


@_compile
def target_acceleration(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    inverse_desired_inertia: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The target impedance (2) solved for the acceleration, the admittance filter's ODE (6):
    :math:`\ddot e = M_d^{-1}(F_{ext} - D_d \dot e - K_d e)`. :func:`trapezoid_step`
    integrates it over one sample (the tests check that it does)."""
    size = error.size
    message = "target_acceleration: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, wrench_ext)
    _square(message, size, inverse_desired_inertia, damping, stiffness)
    net = np.empty(size)  # F_ext - D_d de - K_d e
    for i in range(size):
        total = wrench_ext[i]
        for k in range(size):
            total -= damping[i, k] * error_rate[k] + stiffness[i, k] * error[k]
        net[i] = total
    accel = np.empty(size)
    for i in range(size):
        total = 0.0
        for k in range(size):
            total += inverse_desired_inertia[i, k] * net[k]
        accel[i] = total
    return accel


@_compile
def trapezoid_step(
    inertia: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    error: FloatArray,
    error_rate: FloatArray,
    wrench: FloatArray,
    dt: float,
) -> tuple[FloatArray, FloatArray]:
    r"""One trapezoidal step of the admittance filter (6) with :math:`M_d = M` held over the
    sample, ``trapezoid`` :math:`T = \frac{\Delta t}{2} D_d + \frac{\Delta t^2}{4} K_d`:

    .. math::
        (M + T)\, \dot e^+ = (M - T)\, \dot e + \Delta t\, (F_{ext} - K_d e), \qquad
        e^+ = e + \tfrac{\Delta t}{2} (\dot e + \dot e^+)

    with :math:`M` and :math:`T` symmetric (the lower triangle of :math:`M + T` is read),
    solved by Cholesky when :math:`M + T \succ 0`, else by LU; a non-finite input gives nan.
    Returns :math:`(e^+, \dot e^+)`."""
    size = error.size
    matrix = (size, size)
    if (
        error.shape != (size,)
        or inertia.shape != matrix
        or trapezoid.shape != matrix
        or stiffness.shape != matrix
        or error_rate.shape != (size,)
        or wrench.shape != (size,)
    ):
        raise ValueError("trapezoid_step: expected (d, d) matrices and (d,) vectors")
    left = np.empty((size, size))
    rhs = np.empty(size)
    finite = True
    for i in range(size):
        total = 0.0
        elastic = 0.0
        for k in range(size):
            left[i, k] = inertia[i, k] + trapezoid[i, k]
            finite = finite and math.isfinite(left[i, k])
            total += (inertia[i, k] - trapezoid[i, k]) * error_rate[k]
            elastic += stiffness[i, k] * error[k]
        rhs[i] = total + dt * (wrench[i] - elastic)
        finite = finite and math.isfinite(rhs[i])
    factor = np.zeros((size, size))
    rate = np.empty(size)
    if not finite:
        for i in range(size):
            rate[i] = math.nan  # a diverged input
    elif _cholesky(left, factor):  # forward, then backward substitution
        for i in range(size):
            total = rhs[i]
            for k in range(i):
                total -= factor[i, k] * rate[k]
            rate[i] = total / factor[i, i]
        for i in range(size - 1, -1, -1):
            total = rate[i]
            for k in range(i + 1, size):
                total -= factor[k, i] * rate[k]
            rate[i] = total / factor[i, i]
    else:  # not positive definite: pivoted LU
        rate = _lu_solve(left, rhs)
    new_error = np.empty(size)
    half = 0.5 * dt
    for i in range(size):
        new_error[i] = error[i] + half * (error_rate[i] + rate[i])
    return new_error, rate


@_compile
def filter_step(
    error: FloatArray,
    error_rate: FloatArray,
    wrench: FloatArray,
    inertia: FloatArray,
    gains: FilterGains,
    dt: float,
) -> tuple[FloatArray, FloatArray]:
    r"""The admittance filter (6) over one sample with ``wrench`` held, in its error
    coordinates :math:`(e_d, \dot e_d)`: with a fixed :math:`M_d` the exact zero-order-hold
    step :math:`(e_d, \dot e_d)^+ = \Phi (e_d, \dot e_d) + \Gamma F_{ext}`; with
    :math:`M_d = \Lambda` (``inertia``, the model's) the trapezoidal step
    (:func:`trapezoid_step`). Returns :math:`(e_d^+, \dot e_d^+)`."""
    if not gains.exact:
        return trapezoid_step(inertia, gains.trapezoid, gains.stiffness, error, error_rate,
                              wrench, dt)  # fmt: skip
    size = error.size
    transition, input_matrix = gains.transition, gains.input
    if (
        error_rate.shape != (size,)
        or wrench.shape != (size,)
        or transition.shape != (2 * size, 2 * size)
        or input_matrix.shape != (2 * size, size)
    ):
        raise ValueError("filter_step: expected (d,) vectors and a (2d, 2d) transition")
    new_error, new_rate = np.empty(size), np.empty(size)
    for i in range(2 * size):
        total = 0.0
        for k in range(size):
            total += transition[i, k] * error[k] + transition[i, size + k] * error_rate[k]
        driven = 0.0
        for k in range(size):
            driven += input_matrix[i, k] * wrench[k]
        if i < size:
            new_error[i] = total + driven
        else:
            new_rate[i - size] = total + driven
    return new_error, new_rate


@_inline
def anchor_drift(
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    error_rate: FloatArray,
    dt: float,
) -> tuple[FloatArray, FloatArray, bool]:
    r"""How the admittance filter's anchor :math:`x_0` moves over one sample, for placing
    :math:`x_d` again after the filter's step (the filter integrates its error
    :math:`e_d = x_d \ominus x_0`, so :math:`x_d` follows :math:`x_0`'s motion):

    :math:`x_0^+ = x_0 \oplus \text{drift}` with
    :math:`\text{drift} = \dot x_0 \Delta t + \ddot x_0 \Delta t^2 / 2`, then
    :math:`x_d^+ = x_0^+ \oplus e_d^+` and
    :math:`\dot x_d^+ = \dot x_0 + \ddot x_0 \Delta t + \dot e_d^+`.

    Returns (drift, :math:`\dot x_d^+`, moving); ``moving`` is False when :math:`x_0` is at
    rest (zero velocity and acceleration): the drift is zero and the caller may skip its
    retraction. ``error_rate`` is :math:`\dot e_d^+`. The space's :math:`\oplus` is the
    caller's (the filter's space, :func:`~unified_ic.kernels.pose_retract` on the pose)."""
    size = error_rate.size
    if reference_velocity.shape != (size,) or reference_acceleration.shape != (size,):
        raise ValueError("anchor_drift: expected (d,) velocities and accelerations")
    moving = False
    for i in range(size):
        if reference_velocity[i] != 0.0 or reference_acceleration[i] != 0.0:
            moving = True
    drift = np.empty(size)
    velocity = np.empty(size)
    half_dt_squared = 0.5 * dt * dt
    for i in range(size):
        drift[i] = reference_velocity[i] * dt + half_dt_squared * reference_acceleration[i]
        velocity[i] = reference_velocity[i] + reference_acceleration[i] * dt + error_rate[i]
    return drift, velocity, moving
