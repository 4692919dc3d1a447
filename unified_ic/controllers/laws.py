r"""The control laws of the paper as pure functions of task-space quantities.

All arguments are arrays of the task dimension ``d``: vectors of shape (d,) and matrices of
shape (d, d). Controllers and the stability analysis both call these functions, so the
reset map analysed in :mod:`unified_ic.analysis` is the one the controllers run.

Notation (error coordinates): :math:`e = x - x_0`, :math:`\Lambda` the controller model's
task inertia (the paper's :math:`\hat m`), :math:`F_{ext}` the measured external force.

The laws assume the task dynamics of eq. (1), :math:`\Lambda \ddot x = F + F_{ext}`. On an
arm, :math:`F` is the task force *after* the robot layer has compensated the bias terms
(gravity, Coriolis and :math:`\Lambda \dot J \dot q`); the force-rate used by the reset treats
:math:`\Lambda` as constant over a sample (:math:`\dot\Lambda` is neglected).
"""

from __future__ import annotations

import numpy as np

from unified_ic.validation import FloatArray

__all__ = [
    "error_acceleration",
    "impedance_force",
    "impedance_force_rate",
    "position_loop_force",
    "reset_admittance_state",
]


def impedance_force(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    inertia_ratio: FloatArray,
    task_inertia: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""Impedance control, eq. (3) lifted to task space.

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    Args:
        error: :math:`e` [m].
        error_rate: :math:`\dot e` [m/s].
        wrench_ext: :math:`F_{ext}` [N].
        inertia_ratio: :math:`\Lambda M_d^{-1}` (identity when :math:`M_d = \Lambda`).
        task_inertia: :math:`\Lambda` [kg].
        reference_acceleration: :math:`\ddot x_0` [m/s^2].
        damping: :math:`D_d` [N s/m].
        stiffness: :math:`K_d` [N/m].

    Returns:
        The task force :math:`F` [N].
    """
    return (
        inertia_ratio @ (wrench_ext - damping @ error_rate - stiffness @ error)
        - wrench_ext
        + task_inertia @ reference_acceleration
    )


def error_acceleration(
    force: FloatArray,
    wrench_ext: FloatArray,
    task_inertia: FloatArray,
    reference_acceleration: FloatArray,
    inverse_inertia: FloatArray | None = None,
) -> FloatArray:
    r"""Model-predicted error acceleration.

    .. math::  \ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0
    """
    if inverse_inertia is not None:
        return inverse_inertia @ (force + wrench_ext) - reference_acceleration
    return np.linalg.solve(task_inertia, force + wrench_ext) - reference_acceleration


def impedance_force_rate(
    error_rate: FloatArray,
    error_accel: FloatArray,
    wrench_rate: FloatArray,
    inertia_ratio: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""Time derivative of the impedance force (3) along the motion, for constant :math:`\Lambda`
    and :math:`\dddot x_0 = 0`.

    .. math::
        \dot F = (\Lambda M_d^{-1} - I) \dot F_{ext} - \Lambda M_d^{-1} (D_d \ddot e + K_d \dot e)
    """
    return (
        inertia_ratio @ (wrench_rate - damping @ error_accel - stiffness @ error_rate) - wrench_rate
    )


def position_loop_force(
    error: FloatArray,
    error_rate: FloatArray,
    desired_error: FloatArray,
    stiffness: FloatArray,
    damping: FloatArray,
) -> FloatArray:
    r"""The admittance controller's PD position loop, eq. (4), in error coordinates.

    .. math::  F = K_p (e_d - e) - K_v \dot e  \qquad (= K_p (x_d - x) - K_v \dot x
        \text{ for } \dot x_0 = 0)
    """
    return stiffness @ (desired_error - error) - damping @ error_rate


def reset_admittance_state(
    error: FloatArray,
    error_rate: FloatArray,
    force: FloatArray,
    force_rate: FloatArray,
    error_accel: FloatArray,
    stiffness: FloatArray,
    damping: FloatArray,
    stiffness_inverse: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    r"""The reset map :math:`S_{ai}` of eq. (11), generalized to task space.

    Chooses the admittance filter state so that the position loop (4) reproduces the force
    ``force`` and its derivative ``force_rate`` at the switching instant:

    .. math::
        e_d = e + K_p^{-1} (F + K_v \dot e), \qquad
        \dot e_d = \dot e + K_p^{-1} (\dot F + K_v \ddot e)

    with :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0` (see :func:`error_acceleration`).
    ``stiffness_inverse`` :math:`K_p^{-1}`, if the caller has it (the gains keep it), replaces
    the two solves with :math:`K_p` by products.

    Returns:
        ``(e_d, de_d)`` [m], [m/s].
    """
    offset, offset_rate = force + damping @ error_rate, force_rate + damping @ error_accel
    if stiffness_inverse is not None:
        return error + stiffness_inverse @ offset, error_rate + stiffness_inverse @ offset_rate
    desired_error = error + np.linalg.solve(stiffness, offset)
    desired_error_rate = error_rate + np.linalg.solve(stiffness, offset_rate)
    return desired_error, desired_error_rate
