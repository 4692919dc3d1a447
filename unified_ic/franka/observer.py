r"""A generalized-momentum observer of the external joint torque and the task wrench.

For a robot without a force/torque sensor and without its own estimate (franky-sim fills
none), the external torque is observed from the joint state and the torque acting on the
joints (De Luca, Albu-Schäffer, Haddadin and Hirzinger, "Collision detection and safe
reaction with the DLR-III lightweight manipulator arm", IROS 2006). With the generalized
momentum :math:`p = M(q)\,\dot q`, the arm's dynamics
:math:`M \ddot q + C \dot q + g = \tau + \tau_{ext}` give
:math:`\dot p = \tau + C^T \dot q - g + \tau_{ext}`, and the residual

.. math::
    r_k = K_O \Big( p_k - p_0 - \Delta t \sum_{j<k}
          \big(\tau_j + C_j^T \dot q_j - g_j + r_j\big) \Big)

(:math:`\tau_j` the torque that acted from sample :math:`j` to :math:`j + 1`)

follows :math:`\dot r = K_O (\tau_{ext} - r)`: a first-order low pass of the external
torque with time constant :math:`1/K_O`, no acceleration needed. The task wrench is the
least-squares solution of :math:`J^T F = r` (exact when :math:`r` lies in the range of
:math:`J^T`, as a wrench at the task frame's torque does), in the frame of the task
Jacobian (world axes, at the task frame's origin), the external wrench *on* the robot, as
the simulated wrist sensor measures it.

Whatever the model misses shows in :math:`r` too: joint friction (a robot whose torque
:math:`\tau` is measured after the gears, as a Franka's joint torque sensors are, does not
see it), inertias the model lacks (during accelerations only) and gravity the model gets
wrong.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models.robot import RobotModel
from unified_ic.validation import FloatArray, as_vector, check_positive

__all__ = ["DEFAULT_OBSERVER_GAIN", "MomentumObserver"]

#: The observer's gain :math:`K_O` [1/s]: a 20 ms time constant (a 2 ms sensor delay and
#: the contact's 5 Hz modes are well apart from it).
DEFAULT_OBSERVER_GAIN = 50.0

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class MomentumObserver:
    r"""The external joint torque and task wrench of an arm from :math:`(q, \dot q, \tau)`.

    Args:
        model: The model of the arm (its Pinocchio model and task frame).
        dt: The sampling period :math:`\Delta t` [s].
        gain: :math:`K_O` [1/s], one for all joints or one per joint; :math:`K_O \Delta t`
            must be below 1 (the discrete observer's pole :math:`1 - K_O \Delta t`).

    Attributes:
        residual: The last :math:`r` [N m] (the estimate of :math:`\tau_{ext}`).
    """

    def __init__(
        self, model: RobotModel, dt: float, gain: npt.ArrayLike = DEFAULT_OBSERVER_GAIN
    ) -> None:
        self.model = model
        self.dt = check_positive("dt", dt)
        gains = as_vector("observer gain", gain, model.nv)
        if np.any(gains <= 0.0) or np.any(gains * self.dt >= 1.0):
            raise InvalidParameterError(
                "observer gain", gain, f"0 < gain < 1/dt = {1.0 / self.dt:g} 1/s"
            )
        self.gain = gains
        self._data = model.model.createData()
        self.reset()

    def reset(self) -> None:
        """Start again: the next :meth:`update` takes its momentum as :math:`p_0`."""
        self._integral = np.zeros(self.model.nv)
        self._start: FloatArray | None = None
        self._terms = np.zeros(self.model.nv)  # C^T v - g of the last sample
        self.residual = np.zeros(self.model.nv)

    def update(self, q: FloatArray, v: FloatArray, applied: FloatArray) -> FloatArray:
        r"""The residual :math:`r_k` [N m] at the sample :math:`(q_k, \dot q_k)` [rad, rad/s];
        ``applied`` is the torque [N m] that acted on the joints over the period that ended
        at this sample, :math:`\tau_{k-1}` (the command plus what the robot adds itself,
        such as its gravity torque; ignored at the first sample after :meth:`reset`)."""
        model, data = self.model.model, self._data
        configuration = self.model.configuration(np.asarray(q, dtype=float))
        velocity = np.asarray(v, dtype=float)
        mass = pin.crba(model, data, configuration)
        mass = np.triu(mass) + np.triu(mass, 1).T  # older bindings fill the upper triangle
        momentum = mass @ velocity
        coriolis = pin.computeCoriolisMatrix(model, data, configuration, velocity)
        gravity = pin.computeGeneralizedGravity(model, data, configuration)
        if self._start is None:
            self._start = momentum
        else:  # the period just ended: its torque, the model's terms and r at its start
            torque = np.asarray(applied, dtype=float)
            self._integral += self.dt * (torque + self._terms + self.residual)
        self.residual = self.gain * (momentum - self._start - self._integral)
        self._terms = coriolis.T @ velocity - gravity
        return self.residual

    def wrench(self, q: FloatArray) -> FloatArray:
        """The task wrench [N, N m] whose torque :math:`J^T F` is closest to the last
        residual, at posture ``q`` (world axes, at the task frame's origin)."""
        configuration = self.model.configuration(np.asarray(q, dtype=float))
        jacobian = pin.computeFrameJacobian(
            self.model.model, self._data, configuration, self.model.task_frame_id, _WORLD_ALIGNED
        )
        solution: FloatArray = np.linalg.lstsq(jacobian.T, self.residual, rcond=None)[0]
        return solution
