r"""The admittance filter of eq. (6), discretized exactly for a zero-order-held input."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from unified_ic.exceptions import InvalidParameterError
from unified_ic.gains import TargetImpedance
from unified_ic.validation import FloatArray, check_positive

__all__ = ["AdmittanceFilter"]


class AdmittanceFilter:
    r"""Virtual desired motion :math:`x_d` driven by the measured external force.

    .. math::
        M_d (\ddot x_d - \ddot x_0) + D_d (\dot x_d - \dot x_0) + K_d (x_d - x_0) = F_{ext}

    The state :math:`(x_d, \dot x_d)` is kept in absolute task coordinates, so a step of the
    virtual equilibrium :math:`x_0` moves :math:`x_d` continuously (as in the paper's case
    study), while :math:`e_d = x_d - x_0` jumps. Over one sample the inputs
    :math:`(F_{ext}, x_0, \dot x_0, \ddot x_0)` are held, and the linear ODE is advanced by its
    exact zero-order-hold discretization (one matrix exponential at construction).

    Args:
        target: The desired impedance; its inertia must be a fixed matrix.
        dt: Sampling period [s].
    """

    def __init__(self, target: TargetImpedance, dt: float) -> None:
        if target.inertia is None:
            raise InvalidParameterError(
                "M_d", "model inertia", "a fixed inertia matrix for the admittance filter"
            )
        self.dt = check_positive("dt", dt)
        self.target = target
        d = target.dimension
        inverse_inertia = np.linalg.inv(target.inertia)
        generator = np.zeros((3 * d, 3 * d))
        generator[:d, d : 2 * d] = np.eye(d)
        generator[d : 2 * d, :d] = -inverse_inertia @ target.stiffness
        generator[d : 2 * d, d : 2 * d] = -inverse_inertia @ target.damping
        generator[d : 2 * d, 2 * d :] = inverse_inertia
        discrete = scipy.linalg.expm(generator * self.dt)
        self._transition = discrete[: 2 * d, : 2 * d].copy()
        self._input = discrete[: 2 * d, 2 * d :].copy()
        self._dimension = d
        self._inertia: FloatArray = target.inertia
        self._state = np.zeros(2 * d)

    @property
    def position(self) -> FloatArray:
        """:math:`x_d` [m] (a copy)."""
        return self._state[: self._dimension].copy()

    @property
    def velocity(self) -> FloatArray:
        r""":math:`\dot x_d` [m/s] (a copy)."""
        return self._state[self._dimension :].copy()

    def set_state(self, position: FloatArray, velocity: FloatArray) -> None:
        r"""Set :math:`(x_d, \dot x_d)` [m], [m/s]."""
        d = self._dimension
        self._state[:d] = position
        self._state[d:] = velocity

    def advance(
        self,
        wrench_ext: FloatArray,
        reference_position: FloatArray,
        reference_velocity: FloatArray,
        reference_acceleration: FloatArray,
    ) -> None:
        """Advance the filter by one sample with the inputs held."""
        target = self.target
        forcing = (
            wrench_ext
            + target.stiffness @ reference_position
            + target.damping @ reference_velocity
            + self._inertia @ reference_acceleration
        )
        self._state = self._transition @ self._state + self._input @ forcing
