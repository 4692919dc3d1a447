r"""The laws of the paper, the one source of each: impedance (3) and its rate, the model's
error acceleration, the position loop (4) and the reset map (11) (the admittance filter (6)
is :mod:`unified_ic.kernels.filter`; whole samples of each law are
:mod:`unified_ic.kernels.samples`).

Everything is in error coordinates: :math:`e = x \ominus x_0`, :math:`\dot e = \dot x -
\dot x_0`, vectors of shape (d,) and matrices (d, d); gains come as the named records of
:mod:`unified_ic.kernels.records`, and every pair is ordered (damping, stiffness).
"""

from __future__ import annotations

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels._compile import inlined as _inline
from unified_ic.kernels.linalg import _scaled, _square, _vectors
from unified_ic.kernels.records import ImpedanceGains, LoopGains
from unified_ic.validation import FloatArray

__all__ = [
    "error_acceleration",
    "impedance_force",
    "impedance_force_rate",
    "loop_matrices",
    "loop_stiffness_inverse",
    "position_loop_force",
    "reset_admittance_state",
]


@_inline
def _inertia_ratio(inertia: FloatArray, gains: ImpedanceGains) -> FloatArray:
    r""":math:`\Lambda M_d^{-1}`."""
    size = inertia.shape[0]
    inverse = gains.desired_inertia_inverse
    ratio = np.empty((size, size))
    for i in range(size):
        for j in range(size):
            total = 0.0
            for k in range(size):
                total += inertia[i, k] * inverse[k, j]
            ratio[i, j] = total
    return ratio


@_compile
def impedance_force(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    inertia: FloatArray,
    reference_acceleration: FloatArray,
    gains: ImpedanceGains,
) -> FloatArray:
    r"""Impedance control, eq. (3) lifted to task space:

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    With :math:`M_d = \Lambda` (``gains.model_inertia``) it is
    :math:`F = \Lambda \ddot x_0 - D_d \dot e - K_d e` and :math:`F_{ext}` is not read
    (impedance control with the model's inertia needs no force sensor)."""
    size = error.size
    damping, stiffness = gains.damping, gains.stiffness
    message = "impedance_force: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, wrench_ext)
    _vectors(message, size, reference_acceleration, error, error)
    _square(message, size, inertia, damping, stiffness)
    force = np.empty(size)
    if gains.model_inertia:
        for i in range(size):
            inertial = 0.0
            damped = 0.0
            elastic = 0.0
            for k in range(size):
                inertial += inertia[i, k] * reference_acceleration[k]
                damped += damping[i, k] * error_rate[k]
                elastic += stiffness[i, k] * error[k]
            force[i] = (inertial - damped) - elastic
        return force
    ratio = _inertia_ratio(inertia, gains)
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
            shaped += ratio[i, k] * inner[k]
            inertial += inertia[i, k] * reference_acceleration[k]
        force[i] = (shaped - wrench_ext[i]) + inertial
    return force


@_inline
def impedance_force_rate(
    error_rate: FloatArray,
    error_accel: FloatArray,
    wrench_rate: FloatArray,
    inertia: FloatArray,
    gains: ImpedanceGains,
) -> FloatArray:
    r"""The time derivative of (3) along the motion, for constant :math:`\Lambda` and
    :math:`\dddot x_0 = 0`:

    .. math::
        \dot F = (\Lambda M_d^{-1} - I) \dot F_{ext} - \Lambda M_d^{-1} (D_d \ddot e + K_d \dot e)

    (with :math:`M_d = \Lambda`, :math:`\dot F_{ext}` drops out)."""
    size = error_rate.size
    damping, stiffness = gains.damping, gains.stiffness
    message = "impedance_force_rate: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error_rate, error_accel, wrench_rate)
    _square(message, size, inertia, damping, stiffness)
    inner = np.empty(size)  # dF_ext - D_d dde - K_d de (without dF_ext for M_d = Lambda)
    for i in range(size):
        damped = 0.0
        elastic = 0.0
        for k in range(size):
            damped += damping[i, k] * error_accel[k]
            elastic += stiffness[i, k] * error_rate[k]
        inner[i] = -damped - elastic if gains.model_inertia else wrench_rate[i] - damped - elastic
    if gains.model_inertia:
        return inner
    ratio = _inertia_ratio(inertia, gains)
    rate = np.empty(size)
    for i in range(size):
        total = 0.0
        for k in range(size):
            total += ratio[i, k] * inner[k]
        rate[i] = total - wrench_rate[i]
    return rate


@_inline
def error_acceleration(
    force: FloatArray,
    wrench_ext: FloatArray,
    inverse_inertia: FloatArray,
    reference_acceleration: FloatArray,
) -> FloatArray:
    r"""The model-predicted error acceleration
    :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0` (``inverse_inertia``
    :math:`\Lambda^{-1}`)."""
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


@_inline
def loop_matrices(inertia: FloatArray, gains: LoopGains) -> tuple[FloatArray, FloatArray]:
    r""":math:`(K_v, K_p)` of the position loop at the task inertia :math:`\Lambda`:
    :math:`(2\zeta\omega\Lambda, \omega^2\Lambda)` for inertia-shaped gains, else the fixed
    matrices."""
    if gains.shaped:
        return _scaled(inertia, gains.rate_gain), _scaled(inertia, gains.offset_gain)
    return gains.damping, gains.stiffness


@_inline
def loop_stiffness_inverse(inverse_inertia: FloatArray, gains: LoopGains) -> FloatArray:
    r""":math:`K_p^{-1}`: :math:`\Lambda^{-1}/\omega^2` for inertia-shaped gains (from
    ``inverse_inertia`` :math:`\Lambda^{-1}`), else the fixed gains' own."""
    if gains.shaped:
        return _scaled(inverse_inertia, 1.0 / gains.offset_gain)
    return gains.stiffness_inverse


@_inline
def position_loop_force(
    error: FloatArray,
    error_rate: FloatArray,
    desired_error: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The admittance controller's PD position loop, eq. (4), in error coordinates:
    :math:`F = K_p (e_d - e) - K_v \dot e` (``damping`` :math:`K_v`, ``stiffness``
    :math:`K_p`; :math:`= K_p (x_d - x) - K_v \dot x` for :math:`\dot x_0 = 0`)."""
    size = error.size
    _vectors("position_loop_force: expected (d,) vectors", size, error, error_rate,
             desired_error)  # fmt: skip
    _square("position_loop_force: expected (d, d) gains", size, damping, stiffness, stiffness)
    force = np.empty(size)
    for i in range(size):
        elastic = 0.0
        damped = 0.0
        for k in range(size):
            elastic += stiffness[i, k] * (desired_error[k] - error[k])
            damped += damping[i, k] * error_rate[k]
        force[i] = elastic - damped
    return force


@_inline
def reset_admittance_state(
    error: FloatArray,
    error_rate: FloatArray,
    force: FloatArray,
    force_rate: FloatArray,
    error_accel: FloatArray,
    damping: FloatArray,
    stiffness_inverse: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    r"""The reset map :math:`S_{ai}` of eq. (11) in task space: the admittance filter's
    state for which the position loop (4) continues ``force`` and ``force_rate``,

    .. math::
        e_d = e + K_p^{-1} (F + K_v \dot e), \qquad
        \dot e_d = \dot e + K_p^{-1} (\dot F + K_v \ddot e)

    (``damping`` :math:`K_v`, ``stiffness_inverse`` :math:`K_p^{-1}`), with :math:`\ddot e`
    of :func:`error_acceleration`. Returns :math:`(e_d, \dot e_d)`."""
    size = error.size
    message = "reset_admittance_state: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, force)
    _vectors(message, size, force_rate, error_accel, error)
    _square(message, size, damping, stiffness_inverse, stiffness_inverse)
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
