r"""One call per sample of each law on the arm's pose space, with :math:`M_d = \Lambda` and
inertia-shaped gains, from the laws of :mod:`unified_ic.kernels.laws` and the filter of
:mod:`unified_ic.kernels.filter`."""

from __future__ import annotations

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels.filter import anchor_drift, trapezoid_step
from unified_ic.kernels.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.kernels.linalg import _scaled
from unified_ic.kernels.so3 import pose_difference, pose_retract
from unified_ic.validation import FloatArray

__all__ = [
    "admittance_pose_sample",
    "admittance_pose_sample_into",
    "admittance_pose_step",
    "hybrid_pose_switch_into",
    "impedance_pose_force",
    "impedance_pose_force_into",
]


@_compile
def admittance_pose_step(
    task_inertia: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    error: FloatArray,
    error_rate: FloatArray,
    wrench: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
) -> FloatArray:
    r"""One sample of admittance control on the pose space with inertia-shaped gains and
    :math:`M_d = \Lambda`: the steps of
    :meth:`~unified_ic.controllers.AdmittanceController.step_from_errors` in one call, from the
    same kernels.

    1. the filter's error :math:`e_d = x_d \ominus x_0`, :math:`\dot e_d = \dot x_d -
       \dot x_0` (:func:`pose_difference`);
    2. the position loop (4), :math:`F = \Lambda (\omega^2 (e_d - e) - 2\zeta\omega \dot e)`
       (:func:`position_loop_force` with :math:`K_p = \omega^2 \Lambda`,
       :math:`K_v = 2\zeta\omega\Lambda`);
    3. the filter's trapezoidal step (:func:`trapezoid_step`), then :math:`x_d` placed again
       relative to where :math:`x_0` will be after the sample (:func:`anchor_drift`, as
       :meth:`~unified_ic.controllers.admittance_filter.AdmittanceFilter.advance` does).

    Returns :math:`F`, the force of this sample; the filter's next state is written into
    ``filter_position`` and ``filter_velocity`` (read first: they are the present state).
    """
    size = error.size
    if (
        filter_velocity.shape != (size,)
        or reference_velocity.shape != (size,)
        or reference_acceleration.shape != (size,)
    ):
        raise ValueError("admittance_pose_step: expected (6,) velocities and accelerations")
    desired = pose_difference(filter_position, reference_position)
    desired_rate = filter_velocity - reference_velocity
    force = position_loop_force(
        error, error_rate, desired, _scaled(task_inertia, offset_gain),
        _scaled(task_inertia, rate_gain),
    )  # fmt: skip
    new_error, new_rate = trapezoid_step(
        task_inertia, trapezoid, stiffness, desired, desired_rate, wrench, dt
    )
    drift, next_velocity, moving = anchor_drift(
        reference_velocity, reference_acceleration, new_rate, dt
    )
    if moving:
        filter_position[:] = pose_retract(pose_retract(reference_position, drift), new_error)
    else:
        filter_position[:] = pose_retract(reference_position, new_error)
    filter_velocity[:] = next_velocity
    return force


@_compile
def admittance_pose_sample_into(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
    force: FloatArray,
) -> None:
    """:func:`admittance_pose_sample` with the force written into the caller's array
    ``force`` (6,)."""
    if velocity.shape != reference_velocity.shape or force.shape != velocity.shape:
        raise ValueError("admittance_pose_sample: expected (6,) velocities and force")
    force[:] = admittance_pose_step(
        task_inertia,
        filter_position,
        filter_velocity,
        reference_position,
        reference_velocity,
        reference_acceleration,
        pose_difference(position, reference_position),
        velocity - reference_velocity,
        wrench,
        trapezoid,
        stiffness,
        offset_gain,
        rate_gain,
        dt,
    )


@_compile
def admittance_pose_sample(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
) -> FloatArray:
    r""":func:`admittance_pose_step` from the measured pose ``[R | p]`` and twist: the errors
    :math:`e = x \ominus x_0` (:func:`pose_difference`), :math:`\dot e = \dot x - \dot x_0`
    formed first, in the same call."""
    force = np.empty(velocity.size)
    admittance_pose_sample_into(
        task_inertia, position, velocity, filter_position, filter_velocity, reference_position,
        reference_velocity, reference_acceleration, wrench, trapezoid, stiffness, offset_gain,
        rate_gain, dt, force,
    )  # fmt: skip
    return force


@_compile
def hybrid_pose_switch_into(
    task_inertia: FloatArray,
    inverse_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
    trapezoid: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    force: FloatArray,
) -> None:
    r"""The hybrid controller's switch to admittance on the pose space, with
    :math:`M_d = \Lambda` and inertia-shaped gains, in one call: the steps of
    :meth:`~unified_ic.controllers.HybridController.step` at a switch, from the same kernels.

    1. the errors :math:`e = x \ominus x_0`, :math:`\dot e = \dot x - \dot x_0` and the
       impedance force (3), :math:`F = \Lambda \ddot x_0 - D_d \dot e - K_d e`
       (:func:`impedance_force`);
    2. its rate along the motion, :math:`\dot F = -D_d \ddot e - K_d \dot e` with
       :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0` (with :math:`M_d = \Lambda`
       the measured force's rate drops out of :math:`\dot F`;
       :func:`~unified_ic.controllers.laws.impedance_force_rate`);
    3. the reset map :math:`S_{ai}` (11) with :math:`K_p^{-1} = \Lambda^{-1}/\omega^2`,
       :math:`K_v = 2\zeta\omega\Lambda`: :math:`e_d = e + K_p^{-1}(F + K_v \dot e)`,
       :math:`\dot e_d = \dot e + K_p^{-1}(\dot F + K_v \ddot e)`
       (:func:`~unified_ic.controllers.laws.reset_admittance_state`), and the filter state
       :math:`x_d = x_0 \oplus e_d`, :math:`\dot x_d = \dot x_0 + \dot e_d`;
    4. the admittance sample from there (:func:`admittance_pose_step`).

    ``inverse_inertia`` is :math:`\Lambda^{-1}` (the model's). The force of the sample is
    written into ``force`` (6,), the filter's state after it into ``filter_position``
    (3 x 4) and ``filter_velocity`` (6,).
    """
    size = velocity.size
    if (
        inverse_inertia.shape != (size, size)
        or wrench.shape != (size,)
        or reference_velocity.shape != (size,)
        or filter_position.shape != (3, 4)
        or filter_velocity.shape != (size,)
        or force.shape != (size,)
    ):
        raise ValueError(
            "hybrid_pose_switch: expected a (6, 6) inverse inertia, (6,) wrench, velocities "
            "and force, and a (3, 4) filter pose"
        )
    error = pose_difference(position, reference_position)
    error_rate = velocity - reference_velocity
    impedance = impedance_force(
        error, error_rate, wrench, None, task_inertia, reference_acceleration, damping, stiffness
    )
    error_accel = error_acceleration(impedance, wrench, inverse_inertia, reference_acceleration)
    impedance_rate = impedance_force_rate(error_rate, error_accel, wrench, None, damping, stiffness)
    desired, desired_rate = reset_admittance_state(
        error, error_rate, impedance, impedance_rate, error_accel,
        _scaled(inverse_inertia, 1.0 / offset_gain), _scaled(task_inertia, rate_gain),
    )  # fmt: skip
    filter_position[:, :] = pose_retract(reference_position, desired)
    filter_velocity[:] = reference_velocity + desired_rate
    force[:] = admittance_pose_step(
        task_inertia,
        filter_position,
        filter_velocity,
        reference_position,
        reference_velocity,
        reference_acceleration,
        error,
        error_rate,
        wrench,
        trapezoid,
        stiffness,
        offset_gain,
        rate_gain,
        dt,
    )


@_compile
def impedance_pose_force_into(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
    force: FloatArray,
) -> None:
    """:func:`impedance_pose_force` written into the caller's array ``force`` (6,)."""
    if velocity.shape != reference_velocity.shape or force.shape != velocity.shape:
        raise ValueError("impedance_pose_force: expected (6,) velocities and force")
    force[:] = impedance_force(
        pose_difference(position, reference_position),
        velocity - reference_velocity,
        velocity,  # not read: M_d = Lambda
        None,
        task_inertia,
        reference_acceleration,
        damping,
        stiffness,
    )


@_compile
def impedance_pose_force(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r""":func:`impedance_force` with :math:`M_d = \Lambda` on the pose space from the measured pose
    ``[R | p]`` and twist: the errors :math:`e = x \ominus x_0` (:func:`pose_difference`),
    :math:`\dot e = \dot x - \dot x_0` formed first, in the same call."""
    force = np.empty(velocity.size)
    impedance_pose_force_into(
        task_inertia, position, velocity, reference_position, reference_velocity,
        reference_acceleration, damping, stiffness, force,
    )  # fmt: skip
    return force
