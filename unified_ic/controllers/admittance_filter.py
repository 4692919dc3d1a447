r"""The admittance filter of eq. (6), in error coordinates on a task space."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from unified_ic.exceptions import DimensionError
from unified_ic.gains import TargetImpedance
from unified_ic.kernels import anchor_drift as _anchor_drift
from unified_ic.kernels import trapezoid_step as _trapezoid_step
from unified_ic.spaces import EuclideanSpace, TaskSpace
from unified_ic.task import TaskReference
from unified_ic.validation import FloatArray, check_positive

__all__ = ["AdmittanceFilter", "discrete_filter"]


def discrete_filter(
    inertia: FloatArray, damping: FloatArray, stiffness: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray]:
    r"""The admittance filter (6) sampled exactly with a zero-order hold of the force:
    :math:`(e, \dot e)_{k+1} = \Phi\, (e, \dot e)_k + \Gamma F_k` for
    :math:`M \ddot e + D \dot e + K e = F`. Returns :math:`(\Phi, \Gamma)`, shapes
    (2d, 2d) and (2d, d), from one matrix exponential."""
    d = inertia.shape[0]
    inverse_inertia = np.linalg.inv(inertia)
    generator = np.zeros((3 * d, 3 * d))
    generator[:d, d : 2 * d] = np.eye(d)
    generator[d : 2 * d, :d] = -inverse_inertia @ stiffness
    generator[d : 2 * d, d : 2 * d] = -inverse_inertia @ damping
    generator[d : 2 * d, 2 * d :] = inverse_inertia
    discrete = scipy.linalg.expm(generator * dt)
    return discrete[: 2 * d, : 2 * d].copy(), discrete[: 2 * d, 2 * d :].copy()


class AdmittanceFilter:
    r"""Virtual desired motion :math:`x_d` driven by the measured external force.

    .. math::
        M_d \ddot e_d + D_d \dot e_d + K_d e_d = F_{ext}, \qquad
        e_d = x_d \ominus x_0,\; \dot e_d = \dot x_d - \dot x_0                \quad (6)

    The filter keeps :math:`x_d` as a point of the task space and its velocity. Each sample it
    forms :math:`(e_d, \dot e_d)` against the current :math:`x_0`, advances (6) over one
    sample with :math:`F_{ext}` held, and places :math:`x_d` again relative to where
    :math:`x_0` will be after the sample (:math:`x_0 \oplus (\dot x_0 \Delta t +
    \ddot x_0 \Delta t^2/2)`). For a smooth reference this is (6) exactly; a step of
    :math:`x_0` leaves :math:`x_d` where it was (as in the paper's case study, where
    :math:`e_d` jumps with the step).

    With a fixed :math:`M_d` the advance is the exact zero-order-hold solution (one matrix
    exponential at construction). With ``target.inertia is None`` (:math:`M_d = \Lambda`,
    the model's task inertia, which varies with the posture) each advance uses the
    trapezoidal rule with the :math:`\Lambda` of that sample: A-stable and second-order
    accurate, and the filter's bandwidth is far below :math:`1/\Delta t`.

    Args:
        target: The desired impedance (2).
        dt: Sampling period [s].
        space: The task space (default Euclidean of the target's dimension).
    """

    def __init__(self, target: TargetImpedance, dt: float, space: TaskSpace | None = None) -> None:
        self.dt = check_positive("dt", dt)
        self.target = target
        d = target.dimension
        self.space = space if space is not None else EuclideanSpace(d)
        if self.space.dimension != d:
            raise DimensionError("space", (self.space.dimension,), f"({d},) as the target")
        self._dimension = d
        self._transition: FloatArray | None
        self._input: FloatArray | None
        if target.inertia is not None:
            self._transition, self._input = discrete_filter(
                target.inertia, target.damping, target.stiffness, self.dt
            )
        else:
            self._transition = self._input = None
        quarter = 0.25 * self.dt * self.dt
        self._trapezoid = 0.5 * self.dt * target.damping + quarter * target.stiffness
        self._position: FloatArray = np.zeros(d)
        self._velocity: FloatArray = np.zeros(d)

    @property
    def position(self) -> FloatArray:
        """:math:`x_d`, a point of the task space (a copy)."""
        return self._position.copy()

    @property
    def velocity(self) -> FloatArray:
        r""":math:`\dot x_d` (a copy)."""
        return self._velocity.copy()

    @property
    def trapezoid(self) -> FloatArray:
        r"""The trapezoidal rule's :math:`T = \frac{\Delta t}{2} D_d + \frac{\Delta t^2}{4} K_d`."""
        return self._trapezoid

    def state_arrays(self) -> tuple[FloatArray, FloatArray]:
        r"""The state arrays themselves, :math:`x_d` and :math:`\dot x_d` (not copies), for the
        compiled samples that advance them in place."""
        return self._position, self._velocity

    def set_state(self, position: FloatArray, velocity: FloatArray) -> None:
        r"""Set :math:`(x_d, \dot x_d)`."""
        self._position = np.array(position, dtype=float)
        self._velocity = np.array(velocity, dtype=float)

    def error(self, reference: TaskReference) -> tuple[FloatArray, FloatArray]:
        r""":math:`(e_d, \dot e_d)` relative to ``reference``."""
        return (
            self.space.difference(self._position, reference.position),
            self._velocity - reference.velocity,
        )

    def advance(
        self,
        wrench_ext: FloatArray,
        reference: TaskReference,
        model_inertia: FloatArray | None = None,
        known_error: tuple[FloatArray, FloatArray] | None = None,
    ) -> None:
        """Advance one sample with ``wrench_ext`` held; ``model_inertia`` is the model's
        task inertia, needed when the target's inertia is the model's; ``known_error`` is
        :meth:`error` for this reference if the caller has it already."""
        error, error_rate = self.error(reference) if known_error is None else known_error
        if self._transition is not None and self._input is not None:
            state = self._transition @ np.concatenate([error, error_rate])
            state += self._input @ wrench_ext
            error, error_rate = state[: self._dimension], state[self._dimension :]
        else:
            if model_inertia is None:
                raise DimensionError("model_inertia", (0,), "the model's task inertia")
            # (M + dt/2 D + dt^2/4 K) de+ = (M - dt/2 D - dt^2/4 K) de + dt (F - K e), and
            # e+ = e + dt/2 (de + de+): one compiled call
            error, error_rate = _trapezoid_step(
                model_inertia,
                self._trapezoid,
                self.target.stiffness,
                error,
                error_rate,
                wrench_ext,
                self.dt,
            )
        drift, self._velocity, moving = _anchor_drift(
            reference.velocity, reference.acceleration, error_rate, self.dt
        )
        anchor = self.space.retract(reference.position, drift) if moving else reference.position
        self._position = self.space.retract(anchor, error)
