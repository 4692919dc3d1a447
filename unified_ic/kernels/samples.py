r"""One sample of each law, in error coordinates: the recipes.

Each recipe is the one composition of the laws (:mod:`unified_ic.kernels.laws`) and the
filter (:mod:`unified_ic.kernels.filter`) that a sample of its law runs. The controllers call
them through the space's one-call samples (:mod:`unified_ic.kernels.points`, which form the
errors and place the filter's state on the task space), and the sampled analysis
(:mod:`unified_ic.analysis.sampled_system`) evaluates the same recipes on basis vectors to
build its matrices.

- impedance: :func:`~unified_ic.kernels.laws.impedance_force`, eq. (3), as it is;
- :func:`admittance_sample`: the position loop (4) on the filter's state, then the filter
  (6) advanced one sample;
- :func:`switch_sample`: the reset (11) at a switch from impedance to admittance: the
  impedance force, its rate, the model's error acceleration and the filter state that
  continues them;
- :func:`blend`: the handover's cross-fade of two forces.
"""

from __future__ import annotations

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels._compile import inlined as _inline
from unified_ic.kernels.filter import filter_step
from unified_ic.kernels.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    loop_matrices,
    loop_stiffness_inverse,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.kernels.records import FilterGains, ImpedanceGains, LoopGains
from unified_ic.validation import FloatArray

__all__ = ["admittance_sample", "blend", "switch_sample"]


@_compile
def admittance_sample(
    error: FloatArray,
    error_rate: FloatArray,
    desired_error: FloatArray,
    desired_rate: FloatArray,
    wrench_ext: FloatArray,
    inertia: FloatArray,
    loop: LoopGains,
    filter_gains: FilterGains,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    r"""One admittance sample: the position loop (4),
    :math:`F = K_p (e_d - e) - K_v \dot e`, on the filter's error
    :math:`(e_d, \dot e_d) = (x_d \ominus x_0, \dot x_d - \dot x_0)`, and the filter (6)
    advanced one sample with :math:`F_{ext}` held. Returns
    :math:`(F, e_d^+, \dot e_d^+)`."""
    damping, stiffness = loop_matrices(inertia, loop)
    force = position_loop_force(error, error_rate, desired_error, damping, stiffness)
    new_error, new_rate = filter_step(
        desired_error, desired_rate, wrench_ext, inertia, filter_gains, dt
    )
    return force, new_error, new_rate


@_compile
def switch_sample(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    wrench_rate: FloatArray,
    inertia: FloatArray,
    inverse_inertia: FloatArray,
    reference_acceleration: FloatArray,
    impedance: ImpedanceGains,
    loop: LoopGains,
) -> tuple[FloatArray, FloatArray]:
    r"""The reset :math:`S_{ai}` (11) at a switch to admittance: the impedance force (3)
    :math:`F`, its rate :math:`\dot F` along the motion with the model's
    :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0`, and the filter state

    .. math::
        e_d = e + K_p^{-1} (F + K_v \dot e), \qquad
        \dot e_d = \dot e + K_p^{-1} (\dot F + K_v \ddot e)

    for which the position loop continues them. ``wrench_rate`` :math:`\dot F_{ext}` is read
    only with a fixed :math:`M_d`. Returns :math:`(e_d, \dot e_d)`."""
    force = impedance_force(
        error, error_rate, wrench_ext, inertia, reference_acceleration, impedance
    )
    accel = error_acceleration(force, wrench_ext, inverse_inertia, reference_acceleration)
    force_rate = impedance_force_rate(error_rate, accel, wrench_rate, inertia, impedance)
    damping, _ = loop_matrices(inertia, loop)
    return reset_admittance_state(
        error, error_rate, force, force_rate, accel, damping,
        loop_stiffness_inverse(inverse_inertia, loop),
    )  # fmt: skip


@_inline
def blend(impedance_force: FloatArray, other_force: FloatArray, weight: float) -> FloatArray:
    r"""The handover's force :math:`\alpha F_i + (1 - \alpha) F` with :math:`\alpha` =
    ``weight`` (:func:`~unified_ic.controllers.clock.handover_weight`)."""
    size = impedance_force.size
    if other_force.shape != (size,):
        raise ValueError("blend: expected two (d,) forces")
    out = np.empty(size)
    for i in range(size):
        out[i] = weight * impedance_force[i] + (1.0 - weight) * other_force[i]
    return out
