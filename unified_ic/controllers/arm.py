r"""Run a task-space interaction controller on an arm: torques, posture, limits.

The task is the pose of the robot's task frame (:class:`~unified_ic.spaces.PoseSpace`). With
the model's :class:`~unified_ic.models.TaskSpaceDynamics` at :math:`(q, \dot q)` and the task
force :math:`F` of the interaction controller, the joint torque is

.. math::
    \tau = J^T (F - \Lambda \dot J \dot q) + C \dot q + g + N \tau_0,
    \qquad \tau_0 = K_n (q_n - q) - D_n \dot q

so that (for a model equal to the arm) the task obeys :math:`\Lambda \ddot x = F + F_{ext}`,
the dynamics every law of :mod:`unified_ic.controllers.laws` is written for, and the posture
torque :math:`\tau_0` acts in the dynamically consistent null space only. The torque is then
saturated to the robot's limits, first its rate (:math:`|\Delta\tau| \le \dot\tau_{max}
\Delta t`), then its magnitude.

Near a singularity the model caps :math:`\Lambda` (:class:`~unified_ic.models.TaskInertiaBound`),
which bounds every torque of the form :math:`J^T \Lambda y` (the inertia-shaped gains,
:math:`\Lambda \dot J \dot q`, the null-space correction). Along the capped directions the arm
is then heavier than the model says: it responds more slowly to :math:`F` there, and
:math:`N \tau_0` is no longer exactly dynamically consistent along them. Elsewhere, and at every
posture away from singularities, the relations above are exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from unified_ic.controllers.base import ControlMode, InteractionController
from unified_ic.controllers.faults import FaultState, SensorMonitor
from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.kernels import arm_torque_into as _arm_torque_into
from unified_ic.kernels import saturate as _saturate
from unified_ic.models.base import TaskSpaceDynamics
from unified_ic.models.robot import RobotModel
from unified_ic.spaces import pose_array
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, as_vector

__all__ = [
    "ArmController",
    "ArmSample",
    "NullspacePosture",
    "TorqueLimits",
]


class ArmSample(NamedTuple):
    """What one sample of :class:`ArmController` produced (:meth:`ArmController.sample`).

    Attributes:
        torque: The commanded joint torques [N m], after the limits.
        raw_torque: The torques before the limits.
        task_force: The interaction controller's task force [N, N m].
        dynamics: The model's terms at this sample (pose, J, Lambda, ...).
        saturated: Whether a limit changed the torques.
        mode: The interaction controller's causality (impedance 0, admittance 1).
        duty_cycle: Its admittance fraction n of the current period.
        switched: Whether the admittance filter was reset at this sample.
        fault: What the sensor monitor made of the sample
            (:class:`~unified_ic.controllers.faults.FaultState`; 0 without a monitor).
    """

    torque: FloatArray
    raw_torque: FloatArray
    task_force: FloatArray
    dynamics: TaskSpaceDynamics
    saturated: bool
    mode: ControlMode
    duty_cycle: float
    switched: bool
    fault: int = 0


@dataclass(frozen=True, eq=False, init=False)
class NullspacePosture:
    """Joint-space PD toward a posture, applied through the null-space projector.

    Attributes:
        posture: :math:`q_n` [rad].
        stiffness: :math:`K_n` per joint [N m/rad].
        damping: :math:`D_n` per joint [N m s/rad].
    """

    posture: FloatArray
    stiffness: FloatArray
    damping: FloatArray

    def __init__(
        self, posture: npt.ArrayLike, stiffness: npt.ArrayLike = 10.0, damping: npt.ArrayLike = 1.0
    ) -> None:
        q = np.asarray(posture, dtype=float).reshape(-1)
        object.__setattr__(self, "posture", as_vector("nullspace.posture", q, q.size))
        for name, value in (("stiffness", stiffness), ("damping", damping)):
            vector = as_vector(f"nullspace.{name}", value, q.size)
            if np.any(vector < 0.0):
                raise InvalidParameterError(f"nullspace.{name}", value, "values >= 0")
            object.__setattr__(self, name, vector)

    def torque(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """:math:`\\tau_0` [N m]."""
        return self.stiffness * (self.posture - q) - self.damping * v


@dataclass(frozen=True, eq=False, init=False)
class TorqueLimits:
    r"""Per-joint torque and torque-rate limits.

    .. math::
        \tau = \mathrm{clip}\big(\mathrm{clip}(\tau_{raw},\; \tau_{prev} \pm
        \dot\tau_{max} \Delta t),\; \pm\tau_{max}\big)

    Attributes:
        torque: :math:`|\tau_i| \le \tau_{max,i}` [N m].
        rate: :math:`|\dot\tau_i| \le \dot\tau_{max,i}` [N m/s] (``None``: no rate limit).
    """

    torque: FloatArray
    rate: FloatArray | None
    _step: list[Any] = field(repr=False)

    def __init__(self, torque: npt.ArrayLike, rate: npt.ArrayLike | None = None) -> None:
        limit = np.array(torque, dtype=float).reshape(-1)
        if limit.size == 0 or np.any(np.isnan(limit)) or np.any(limit <= 0.0):
            raise InvalidParameterError("torque_limit", torque, "values > 0 (inf: no limit)")
        limit.setflags(write=False)
        object.__setattr__(self, "torque", limit)
        object.__setattr__(self, "_step", [float("nan"), None])  # (dt, packed limits) of last call
        if rate is None:
            object.__setattr__(self, "rate", None)
        else:
            rates = np.array(as_vector("torque_rate_limit", rate, limit.size), dtype=float)
            if np.any(rates <= 0.0):
                raise InvalidParameterError("torque_rate_limit", rate, "values > 0")
            rates.setflags(write=False)
            object.__setattr__(self, "rate", rates)

    def apply(self, torque: FloatArray, previous: FloatArray | None, dt: float) -> FloatArray:
        """Saturate ``torque`` [N m]: its rate against ``previous`` (if given), then its
        magnitude; ``dt`` is the sample period [s]. Returns a new array."""
        torque = np.ascontiguousarray(torque, dtype=float)
        packed = self.packed(dt)
        if packed.shape[1] != torque.size:  # one limit for every joint, as NumPy broadcasts it
            if packed.shape[1] != 1 or torque.ndim != 1:
                raise DimensionError("torque", torque.shape, f"({packed.shape[1]},)")
            packed = np.repeat(packed, torque.size, axis=1)
        if previous is None:
            return _saturate(torque, torque, False, packed)[0]
        last = np.ascontiguousarray(np.broadcast_to(np.asarray(previous, float), torque.shape))
        return _saturate(torque, last, True, packed)[0]

    def packed(self, dt: float) -> FloatArray:
        r"""The limits as the compiled kernels take them: a (2, n) array of
        :math:`\tau_{max}` and the rate step :math:`\dot\tau_{max} \Delta t` (``inf``
        without a rate limit) for the sample period ``dt`` [s]."""
        cache = self._step
        if cache[0] != dt:
            step = np.full(self.torque.size, np.inf) if self.rate is None else self.rate * dt
            packed = np.vstack([self.torque, step])
            packed.setflags(write=False)
            cache[0], cache[1] = dt, packed
        packed_limits: FloatArray = cache[1]
        return packed_limits


def _no_force(measurement: WrenchMeasurement) -> WrenchMeasurement:
    """A zero wrench: what the fallback law gets (with M_d = Lambda it reads none anyway)."""
    return WrenchMeasurement(np.zeros_like(measurement.wrench), None, measurement.stamp)


class ArmController:
    """A task-space interaction controller driving an arm through joint torques.

    Args:
        model: The controller's model of the arm (it may differ from the simulated one).
        controller: A 6-D interaction controller built on :class:`~unified_ic.spaces.PoseSpace`.
        nullspace: Posture control in the null space (``None``: none).
        limits: Torque saturation (``None``: none).
        monitor: Checks every wrench sample (``None``: the samples are used as they come).
        fallback: The law run while the monitor says the sensor fails (an impedance
            controller: it needs no force sensor); required with a monitor. On the way back
            the scheduled law restarts from the current state (:meth:`InteractionController.reset`).

    Attributes:
        last_dynamics: Model quantities of the last step.
        last_task_force: :math:`F` of the last step [N, N m].
        last_raw_torque: The torque before saturation [N m].
        saturated: Whether the last torque was clipped.
        checked_wrench: The wrench of the last sample as the monitor passed it (the sample, or
            the last good one) [N, N m].
    """

    def __init__(
        self,
        model: RobotModel,
        controller: InteractionController,
        *,
        nullspace: NullspacePosture | None = None,
        limits: TorqueLimits | None = None,
        monitor: SensorMonitor | None = None,
        fallback: InteractionController | None = None,
    ) -> None:
        if (monitor is None) != (fallback is None):
            raise InvalidParameterError(
                "fallback", fallback, "a fallback law with a monitor, and none without"
            )
        self.monitor, self.fallback = monitor, fallback
        self._stopping = False
        if controller.dimension != 6:
            raise DimensionError("controller", (controller.dimension,), "(6,): a pose task")
        sizes = {
            "nullspace.posture": None if nullspace is None else nullspace.posture.shape,
            "torque_limit": None if limits is None else limits.torque.shape,
        }
        for name, shape in sizes.items():
            if shape is not None and shape != (model.nv,):
                raise DimensionError(name, shape, f"({model.nv},)")
        self.model = model
        self.controller = controller
        self.nullspace = nullspace
        self.limits = limits
        self.dt = controller.dt
        # the posture PD and the limits packed for the compiled torque kernel: zero gains
        # without posture control, infinite limits without saturation
        self._posture = np.zeros((3, model.nv))
        if nullspace is not None:
            self._posture[:] = (nullspace.posture, nullspace.stiffness, nullspace.damping)
        self._run_limits = (
            np.full((2, model.nv), np.inf) if limits is None else limits.packed(self.dt)
        )
        # a safe stop limits the torque rate to the robot's, whatever the run's limits
        rate = TorqueLimits(
            model.settings.torque_limit if limits is None else limits.torque,
            model.settings.torque_rate_limit,
        )
        self._stop_limits = rate.packed(self.dt)
        self.reset()

    def safe_stop(self) -> None:
        """From the next sample on, run the fallback impedance law (it needs no force sensor)
        with the robot's torque-rate limit, until :meth:`reset`: give it the reference to
        hold (the pose where the arm is, for a safety stop)."""
        if self.fallback is None:
            raise InvalidParameterError("fallback", None, "a fallback law for a safe stop")
        if not self._stopping:
            self.fallback.reset()
        self._stopping = True
        self._limits = self._stop_limits

    def reset(self) -> None:
        """Restart the interaction controller and forget the last torque."""
        self.controller.reset()
        if self.monitor is not None and self.fallback is not None:
            self.monitor.reset()
            self.fallback.reset()
        self._in_fallback = False
        self._stopping = False
        self._limits = self._run_limits
        self._previous: FloatArray | None = None
        self.last_dynamics: TaskSpaceDynamics | None = None
        self.last_task_force: FloatArray = np.zeros(6)
        self.last_raw_torque: FloatArray = np.zeros(self.model.nv)
        self.saturated = False
        self.checked_wrench: FloatArray = np.zeros(6)

    def task_state(self, q: FloatArray, v: FloatArray) -> tuple[TaskState, TaskSpaceDynamics]:
        """The task state (pose ``[R | p]``, twist, Lambda and its inverse) and the model
        quantities."""
        dynamics = self.model.compute(q, v)
        pose = dynamics.pose
        if pose is None:  # a model that gives no 3 x 4 pose
            pose = pose_array(np.asarray(dynamics.rotation), dynamics.position)
        twist = dynamics.task_velocity
        if twist is None:
            twist = np.dot(dynamics.jacobian, v)
        state = TaskState(pose, twist, dynamics.task_inertia, dynamics.task_inertia_inverse)
        return state, dynamics

    def step(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> FloatArray:
        """Joint torques [N m] for the sample at time ``t`` [s] (:meth:`sample` has the rest
        of the sample's record)."""
        return self.sample(t, q, v, reference, measurement).torque

    def sample(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        reference: TaskReference,
        measurement: WrenchMeasurement,
    ) -> ArmSample:
        """One sample at time ``t`` [s]: the torques and everything a log needs of it."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        state, dynamics = self.task_state(q, v)
        law, fault = self.controller, 0
        if self.monitor is not None:  # a good sample, or the last good one (the probe's
            # speed bounds how fast the contact force can change)
            speed = math.hypot(*state.velocity[:3].tolist())
            measurement = self.monitor.check(t, measurement, speed)
            fault = int(self.monitor.state)
        self.checked_wrench = measurement.wrench
        if self._stopping and self.fallback is not None:
            law = self.fallback
            measurement = _no_force(measurement)
        elif self.monitor is not None and self.fallback is not None:
            if fault == FaultState.FALLBACK:
                if not self._in_fallback:
                    self.fallback.reset()
                    self._in_fallback = True
                law = self.fallback
                measurement = _no_force(measurement)  # the sensor is not trusted
            elif self._in_fallback:  # back: the scheduled law restarts from this state
                self.controller.reset()
                self._in_fallback = False
        force = law.step(t, state, reference, measurement)
        previous = self._previous
        # the torque mapping with the null-space posture torque, then the limits: one call,
        # into fresh arrays made here
        raw, torque = np.empty(self.model.nv), np.empty(self.model.nv)
        saturated = _arm_torque_into(
            force,
            dynamics.jacobian,
            dynamics.task_inertia,
            dynamics.jacobian_dot_v,
            dynamics.mass_matrix_inverse,
            dynamics.nonlinear_effects,
            q,
            v,
            self._posture,
            q if previous is None else previous,
            previous is not None,
            self._limits,
            raw,
            torque,
        )
        self.last_dynamics = dynamics
        self.last_task_force = force
        self.last_raw_torque = raw
        self.saturated = saturated and self.limits is not None
        self._previous = torque
        return ArmSample(
            torque, raw, force, dynamics, self.saturated, law.mode, law.duty_cycle,
            law.switched, fault,
        )  # fmt: skip
