r"""The controllers' samples in one call each: the errors formed on the task space, the
recipe of :mod:`unified_ic.kernels.samples`, and the filter's state placed on the space again.

A task point is a (d,) vector of :math:`\mathbb{R}^d` (:class:`~unified_ic.spaces.EuclideanSpace`,
:math:`x \ominus x_0 = x - x_0`) or a 3 x 4 pose ``[R | p]``
(:class:`~unified_ic.spaces.PoseSpace`, :func:`~unified_ic.kernels.pose_difference` and
:func:`~unified_ic.kernels.pose_retract`): :func:`space_difference` and
:func:`space_retract` tell them apart by the array's dimensions (for Numba, at compile time:
one compiled sample per space). Gains come packed (:mod:`unified_ic.kernels.records`);
results are written into the caller's arrays.

The filter keeps :math:`x_d` as a point: each sample forms
:math:`e_d = x_d \ominus x_0`, advances the filter, and places :math:`x_d` again relative to
where :math:`x_0` will be after the sample (:func:`~unified_ic.kernels.anchor_drift`), so a
step of :math:`x_0` leaves :math:`x_d` where it was.
"""

from __future__ import annotations

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels.filter import anchor_drift
from unified_ic.kernels.laws import impedance_force, loop_matrices, position_loop_force
from unified_ic.kernels.linalg import _copy_into, _minus, _plus
from unified_ic.kernels.records import filter_gains, impedance_gains, loop_gains
from unified_ic.kernels.samples import admittance_sample, blend, switch_sample
from unified_ic.kernels.so3 import pose_difference, pose_retract
from unified_ic.validation import FloatArray

__all__ = [
    "admittance_force_into",
    "admittance_point_into",
    "impedance_point_into",
    "space_difference",
    "space_retract",
    "switch_point_into",
]


@_compile
def space_difference(position: FloatArray, reference: FloatArray) -> FloatArray:
    r""":math:`x \ominus x_0`: the pose error of two 3 x 4 poses, or the difference of two
    vectors."""
    if position.ndim == 2:
        return pose_difference(position, reference)
    if position.shape != reference.shape:
        raise ValueError("space_difference: expected two points of one space")
    return _minus(position, reference)


@_compile
def space_retract(reference: FloatArray, error: FloatArray) -> FloatArray:
    r""":math:`x_0 \oplus e`, the inverse of :func:`space_difference`."""
    if reference.ndim == 2:
        return pose_retract(reference, error)
    if reference.shape != error.shape:
        raise ValueError("space_retract: expected a point and an error of one space")
    return _plus(reference, error)


@_compile
def impedance_point_into(
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench_ext: FloatArray,
    inertia: FloatArray,
    impedance: FloatArray,
    held: FloatArray,
    weight: float,
    force: FloatArray,
) -> None:
    r"""An impedance sample, eq. (3), from the measured point and velocity, into ``force``;
    with ``weight`` :math:`\alpha < 1` a handover's sample after the switch back,
    :math:`\alpha F_i + (1 - \alpha) h` with the ``held`` admittance force :math:`h`.
    ``impedance`` is the packed :class:`~unified_ic.kernels.records.ImpedanceGains`."""
    law = impedance_force(
        space_difference(position, reference_position), _minus(velocity, reference_velocity),
        wrench_ext, inertia, reference_acceleration, impedance_gains(impedance),
    )  # fmt: skip
    _copy_into(force, law if weight == 1.0 else blend(law, held, weight))


@_compile
def admittance_point_into(
    position: FloatArray,
    velocity: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench_ext: FloatArray,
    inertia: FloatArray,
    loop: FloatArray,
    filter_record: FloatArray,
    impedance: FloatArray,
    weight: float,
    dt: float,
    force: FloatArray,
) -> None:
    r"""An admittance sample (:func:`~unified_ic.kernels.samples.admittance_sample`) from the
    measured point and velocity and the filter's :math:`x_d, \dot x_d` (``filter_position``,
    ``filter_velocity``, advanced in place), into ``force``; with ``weight``
    :math:`\alpha > 0` a handover's sample before the switch back,
    :math:`(1 - \alpha) F_a + \alpha F_i` with the impedance force (3) of the same sample
    (``impedance``, packed gains; not read at :math:`\alpha = 0`)."""
    error = space_difference(position, reference_position)
    error_rate = _minus(velocity, reference_velocity)
    law, new_error, new_rate = admittance_sample(
        error, error_rate, space_difference(filter_position, reference_position),
        _minus(filter_velocity, reference_velocity), wrench_ext, inertia, loop_gains(loop),
        filter_gains(filter_record), dt,
    )  # fmt: skip
    if weight != 0.0:
        other = impedance_force(
            error, error_rate, wrench_ext, inertia, reference_acceleration,
            impedance_gains(impedance),
        )  # fmt: skip
        law = blend(other, law, weight)
    drift, next_velocity, moving = anchor_drift(
        reference_velocity, reference_acceleration, new_rate, dt
    )
    anchor = space_retract(reference_position, drift) if moving else reference_position
    _copy_into(filter_position, space_retract(anchor, new_error))
    _copy_into(filter_velocity, next_velocity)
    _copy_into(force, law)


@_compile
def admittance_force_into(
    position: FloatArray,
    velocity: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    inertia: FloatArray,
    loop: FloatArray,
    force: FloatArray,
) -> None:
    r"""The position loop's force (4) at the filter's present state, which is not advanced
    (the force a handover holds at the switch back), into ``force``."""
    damping, stiffness = loop_matrices(inertia, loop_gains(loop))
    law = position_loop_force(
        space_difference(position, reference_position), _minus(velocity, reference_velocity),
        space_difference(filter_position, reference_position), damping, stiffness,
    )  # fmt: skip
    _copy_into(force, law)


@_compile
def switch_point_into(
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench_ext: FloatArray,
    wrench_rate: FloatArray,
    inertia: FloatArray,
    inverse_inertia: FloatArray,
    impedance: FloatArray,
    loop: FloatArray,
    filter_record: FloatArray,
    dt: float,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    force: FloatArray,
) -> None:
    r"""The switch to admittance: the reset (11)
    (:func:`~unified_ic.kernels.samples.switch_sample`) sets the filter,
    :math:`x_d = x_0 \oplus e_d`, :math:`\dot x_d = \dot x_0 + \dot e_d`, and the admittance
    sample runs from there (:func:`admittance_point_into`). ``inverse_inertia`` is the
    model's :math:`\Lambda^{-1}`; ``wrench_rate`` is read only with a fixed :math:`M_d`."""
    desired, desired_rate = switch_sample(
        space_difference(position, reference_position), _minus(velocity, reference_velocity),
        wrench_ext, wrench_rate, inertia, inverse_inertia, reference_acceleration,
        impedance_gains(impedance), loop_gains(loop),
    )  # fmt: skip
    _copy_into(filter_position, space_retract(reference_position, desired))
    _copy_into(filter_velocity, _plus(reference_velocity, desired_rate))
    admittance_point_into(
        position, velocity, filter_position, filter_velocity, reference_position,
        reference_velocity, reference_acceleration, wrench_ext, inertia, loop, filter_record,
        impedance, 0.0, dt, force,
    )  # fmt: skip
