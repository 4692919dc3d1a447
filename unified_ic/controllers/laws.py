r"""The control laws of the paper as functions of task-space quantities, for NumPy callers.

All arguments are arrays of the task dimension ``d``: vectors of shape (d,) and matrices of
shape (d, d). Each law is computed by its one implementation in :mod:`unified_ic.kernels`
(compiled), which the arm's one-call samples use too: the controllers, on the 1-DoF mass and
on the arm, and the stability analysis (:mod:`unified_ic.analysis`) all run the same code. This
module only adds the conveniences of a NumPy interface: the inverses a caller does not have.

Notation (error coordinates): :math:`e = x - x_0`, :math:`\Lambda` the controller model's
task inertia (the paper's :math:`\hat m`), :math:`F_{ext}` the measured external force.

The laws assume the task dynamics of eq. (1), :math:`\Lambda \ddot x = F + F_{ext}`. On an
arm, :math:`F` is the task force *after* the robot layer has compensated the bias terms
(gravity, Coriolis and :math:`\Lambda \dot J \dot q`); the force-rate used by the reset treats
:math:`\Lambda` as constant over a sample (:math:`\dot\Lambda` is neglected).
"""

from __future__ import annotations

import numpy as np

from unified_ic import kernels
from unified_ic.validation import FloatArray

__all__ = [
    "error_acceleration",
    "impedance_force",
    "impedance_force_rate",
    "position_loop_force",
    "reset_admittance_state",
    "target_acceleration",
]


def _floats(value: FloatArray) -> FloatArray:
    return np.asarray(value, dtype=float)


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
    r"""Impedance control, eq. (3): :func:`unified_ic.kernels.impedance_force`
    (``inertia_ratio`` :math:`\Lambda M_d^{-1}`, or ``None`` for :math:`M_d = \Lambda`)."""
    return kernels.impedance_force(
        _floats(error), _floats(error_rate), _floats(wrench_ext),
        None if inertia_ratio is None else _floats(inertia_ratio), _floats(task_inertia),
        _floats(reference_acceleration), _floats(damping), _floats(stiffness),
    )  # fmt: skip


def error_acceleration(
    force: FloatArray,
    wrench_ext: FloatArray,
    task_inertia: FloatArray,
    reference_acceleration: FloatArray,
    inverse_inertia: FloatArray | None = None,
) -> FloatArray:
    r""":math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0`
    (:func:`unified_ic.kernels.error_acceleration`; :math:`\Lambda^{-1}` from ``task_inertia``
    unless the caller has it)."""
    inverse = np.linalg.inv(task_inertia) if inverse_inertia is None else inverse_inertia
    return kernels.error_acceleration(
        _floats(force), _floats(wrench_ext), _floats(inverse), _floats(reference_acceleration)
    )


def impedance_force_rate(
    error_rate: FloatArray,
    error_accel: FloatArray,
    wrench_rate: FloatArray,
    inertia_ratio: FloatArray | None,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The time derivative of (3) along the motion
    (:func:`unified_ic.kernels.impedance_force_rate`)."""
    return kernels.impedance_force_rate(
        _floats(error_rate), _floats(error_accel), _floats(wrench_rate),
        None if inertia_ratio is None else _floats(inertia_ratio), _floats(damping),
        _floats(stiffness),
    )  # fmt: skip


def position_loop_force(
    error: FloatArray,
    error_rate: FloatArray,
    desired_error: FloatArray,
    stiffness: FloatArray,
    damping: FloatArray,
) -> FloatArray:
    r"""The position loop (4), :math:`F = K_p (e_d - e) - K_v \dot e`
    (:func:`unified_ic.kernels.position_loop_force`)."""
    return kernels.position_loop_force(
        _floats(error), _floats(error_rate), _floats(desired_error), _floats(stiffness),
        _floats(damping),
    )  # fmt: skip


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
    r"""The reset map :math:`S_{ai}` of eq. (11)
    (:func:`unified_ic.kernels.reset_admittance_state`):

    .. math::
        e_d = e + K_p^{-1} (F + K_v \dot e), \qquad
        \dot e_d = \dot e + K_p^{-1} (\dot F + K_v \ddot e)

    ``stiffness_inverse`` :math:`K_p^{-1}`, if the caller has it (the gains keep it), else
    inverted from ``stiffness`` here. Returns ``(e_d, de_d)`` [m], [m/s].
    """
    inverse = np.linalg.inv(stiffness) if stiffness_inverse is None else stiffness_inverse
    desired, desired_rate = kernels.reset_admittance_state(
        _floats(error), _floats(error_rate), _floats(force), _floats(force_rate),
        _floats(error_accel), _floats(inverse), _floats(damping),
    )  # fmt: skip
    return desired, desired_rate


def target_acceleration(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    desired_inertia: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The target impedance (2) as the admittance filter's ODE (6),
    :math:`\ddot e = M_d^{-1}(F_{ext} - D_d \dot e - K_d e)`
    (:func:`unified_ic.kernels.target_acceleration`)."""
    return kernels.target_acceleration(
        _floats(error), _floats(error_rate), _floats(wrench_ext),
        np.linalg.inv(_floats(desired_inertia)), _floats(damping), _floats(stiffness),
    )  # fmt: skip
