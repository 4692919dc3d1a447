r"""The arm controller: one component, wherever it runs.

:class:`ArmController` is the whole controller of an arm: the interaction law (any
registered kind), the torque mapping with the null-space posture, the torque and torque-rate
limits, the wrench sensor's monitor with its hold and impedance fallback, the safety limits
with the safe stop, and the stiffness estimate of an adaptive law. Whoever owns the clock (a
scenario run, a user's loop, a robot's 1 kHz cycle) calls :meth:`ArmController.sample` once
per sample and gets one :class:`ArmSample` record; none of them holds controller logic. Its
defaults are the scenarios' (:mod:`unified_ic.controllers.defaults`): built by hand or from a
scenario, it is the same object with the same numbers.

The task is the pose of the robot's task frame (:class:`~unified_ic.spaces.PoseSpace`). With
the model's :class:`~unified_ic.models.TaskSpaceDynamics` at :math:`(q, \dot q)` and the task
force :math:`F` of the interaction law, the joint torque is

.. math::
    \tau = J^T (F - \Lambda \dot J \dot q) + C \dot q + g + N \tau_0,
    \qquad \tau_0 = K_n (q_n - q) - D_n \dot q

so that (for a model equal to the arm) the task obeys :math:`\Lambda \ddot x = F + F_{ext}`,
the dynamics every law of :mod:`unified_ic.kernels.laws` is written for, and the posture
torque :math:`\tau_0` acts in the dynamically consistent null space only. The limits clip the
torque's rate (:math:`|\Delta\tau| \le \dot\tau_{max} \Delta t`), then its magnitude.

Near a singularity the model caps :math:`\Lambda` (:class:`~unified_ic.models.TaskInertiaBound`):
along the capped directions the arm is heavier than the model says; elsewhere the relations
above are exact.
"""

from __future__ import annotations

import math

import numpy as np

from unified_ic.controllers.base import InteractionController
from unified_ic.controllers.faults import FaultState, SensorChecks, SensorMonitor
from unified_ic.controllers.record import AUTO, ArmSample, Auto, fallback_law
from unified_ic.controllers.safety import SafetyLimits, SafetyMonitor
from unified_ic.controllers.stiffness import StiffnessSource
from unified_ic.controllers.torque import (
    NullspacePosture,
    TorqueLimits,
    home_nullspace,
    packed_torque_terms,
)
from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.kernels import arm_torque_into as _arm_torque_into
from unified_ic.models.base import TaskSpaceDynamics
from unified_ic.models.robot import RobotModel
from unified_ic.spaces import pose_array
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = ["AUTO", "ArmController", "ArmSample", "fallback_law"]


def _no_force(measurement: WrenchMeasurement) -> WrenchMeasurement:
    """A zero wrench: what the fallback law gets (with M_d = Lambda it reads none anyway)."""
    return WrenchMeasurement(np.zeros_like(measurement.wrench), None, measurement.stamp)


class ArmController:
    """The whole controller of an arm (see the module's docstring).

    Args:
        model: The controller's model of the arm (it may differ from the real one).
        controller: A 6-D interaction law on :class:`~unified_ic.spaces.PoseSpace`.
        nullspace: Posture control in the null space; :data:`AUTO`: toward the robot's home
            with the scenarios' gains (``home_nullspace``); ``None``: none.
        limits: Torque saturation; :data:`AUTO`: the robot's torque and torque-rate limits;
            ``None``: none.
        monitor: Checks every wrench sample; :data:`AUTO`: the scenarios' checks
            (:class:`~unified_ic.controllers.faults.SensorChecks`); ``None``: the samples are
            used as they come.
        fallback: The impedance law run while the sensor fails and during a safe stop (it
            needs no force sensor); :data:`AUTO`: :func:`fallback_law` of ``controller``.
        safety: Safety limits with the safe stop (``None``: none, as the scenarios' default).
        estimator: The adaptive law's stiffness estimate, recorded every sample.
        gravity: Add the model's gravity torque :math:`g` (``False``: the robot compensates
            gravity itself and is sent :math:`\tau - g`, as a Franka is).

    Attributes:
        last_dynamics: Model quantities of the last sample.
    """

    def __init__(
        self,
        model: RobotModel,
        controller: InteractionController,
        *,
        nullspace: NullspacePosture | Auto | None = AUTO,
        limits: TorqueLimits | Auto | None = AUTO,
        monitor: SensorMonitor | Auto | None = AUTO,
        fallback: InteractionController | Auto | None = AUTO,
        safety: SafetyLimits | None = None,
        estimator: StiffnessSource | None = None,
        gravity: bool = True,
    ) -> None:
        if controller.dimension != 6:
            raise DimensionError("controller", (controller.dimension,), "(6,): a pose task")
        settings = model.settings
        self.model, self.controller, self.dt = model, controller, controller.dt
        self.nullspace = home_nullspace(model, self.dt) if nullspace is AUTO else nullspace
        self.limits = (
            TorqueLimits(settings.torque_limit, settings.torque_rate_limit)
            if limits is AUTO else limits
        )  # fmt: skip
        self.monitor = SensorMonitor(SensorChecks(), self.dt) if monitor is AUTO else monitor
        self.fallback = fallback_law(controller) if fallback is AUTO else fallback
        self.safety = None if safety is None or not safety.active else safety
        self.estimator, self.gravity = estimator, gravity
        self._check_parts()
        self._posture, self._run_limits, self._stop_limits = packed_torque_terms(
            model.nv, self.nullspace, self.limits, settings.torque_limit,
            settings.torque_rate_limit, self.dt,
        )  # fmt: skip
        self._safety = (
            None if self.safety is None
            else SafetyMonitor(self.safety, settings.velocity_limit, settings.torque_rate_limit,
                               self.dt)
        )  # fmt: skip
        self.reset()

    def _check_parts(self) -> None:
        nv = self.model.nv
        sizes = {
            "nullspace.posture": None if self.nullspace is None else self.nullspace.posture.shape,
            "torque_limit": None if self.limits is None else self.limits.torque.shape,
        }
        for name, shape in sizes.items():
            if shape is not None and shape != (nv,):
                raise DimensionError(name, shape, f"({nv},)")
        needs = "a sensor monitor" if self.monitor is not None else "safety limits"
        if self.fallback is None and (self.monitor is not None or self.safety is not None):
            raise InvalidParameterError(
                "fallback", None,
                f"an impedance law for {needs} (give fallback=..., or monitor=None and no "
                "safety limits)",
            )  # fmt: skip

    def reset(self) -> None:
        """Start again: the law, the monitor, the safety checks and the last torque."""
        self.controller.reset()
        if self.monitor is not None:
            self.monitor.reset()
        if self.fallback is not None:
            self.fallback.reset()
        if self._safety is not None:
            self._safety.reset()
        self._in_fallback = False
        self._limits = self._run_limits
        self._previous: FloatArray | None = None
        self._trip: str | None = None
        self._requested_stop: str | None = None
        self._stopped_at: float | None = None
        self._held: TaskReference | None = None
        self.last_dynamics: TaskSpaceDynamics | None = None

    def request_stop(self, reason: str = "stop requested") -> None:
        """Bring the arm to a safe stop at the next sample (held where it is then), as a
        safety limit does (needs a fallback law)."""
        if self.fallback is None:
            raise InvalidParameterError("fallback", None, "a fallback law for a safe stop")
        self._requested_stop = reason

    @property
    def bad_samples(self) -> int:
        """The wrench samples the monitor found bad since the reset (0 without one)."""
        return 0 if self.monitor is None else self.monitor.bad_samples

    @property
    def implausible_samples(self) -> int:
        """Of them, those whose force changed faster than a contact can change it."""
        return 0 if self.monitor is None else self.monitor.implausible_samples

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
        fault = 0
        if self.monitor is not None:  # a good sample, or the last good one (the probe's
            # speed bounds how fast the contact force can change)
            speed = math.hypot(*state.velocity[:3].tolist())
            measurement = self.monitor.check(t, measurement, speed)
            fault = int(self.monitor.state)
        checked = measurement.wrench
        if self._requested_stop is not None and self._trip is None:
            self._stop(t, self._requested_stop, dynamics)
        law, reference, measurement = self._law(reference, measurement, fault)
        force = law.step(t, state, reference, measurement)
        raw, torque, saturated = self._torques(force, dynamics, q, v)
        if self._safety is not None and self._trip is None:
            reason = self._safety.check(v, checked[:3], raw, dynamics.position)
            if reason is not None:  # hold here from this sample on, the torque rate limited
                self._stop(t, reason, dynamics)
                law, reference, measurement = self._law(reference, measurement, fault)
                force = law.step(t, state, reference, measurement)
                raw, torque, saturated = self._torques(force, dynamics, q, v)
        self._previous = torque
        self.last_dynamics = dynamics
        stopped_at = self._stopped_at
        stop_over = stopped_at is not None and (
            self.safety is None or t >= stopped_at + self.safety.stop_duration - 1e-9
        )
        estimate = math.nan if self.estimator is None else self.estimator.estimate(t)
        return ArmSample(
            torque, raw, force, dynamics, saturated, law.mode, law.duty_cycle,
            law.switched and law is self.controller, fault, checked, estimate, reference,
            self._trip, stopped_at, stop_over,
        )  # fmt: skip

    def _stop(self, t: float, reason: str, dynamics: TaskSpaceDynamics) -> None:
        """A safe stop from this sample: hold the pose where the arm is."""
        assert self.fallback is not None
        self._trip, self._stopped_at = reason, t
        held = pose_array(np.asarray(dynamics.rotation), dynamics.position)
        self._held = TaskReference(held, np.zeros(6), np.zeros(6))
        self.fallback.reset()
        self._limits = self._stop_limits

    def _law(
        self, reference: TaskReference, measurement: WrenchMeasurement, fault: int
    ) -> tuple[InteractionController, TaskReference, WrenchMeasurement]:
        """The law of this sample, with its reference and measurement: the fallback (no force:
        the sensor is not trusted) during a safe stop or while the sensor fails, else the
        scheduled law (restarted from this state on the way back from the fallback)."""
        if self._held is not None and self.fallback is not None:
            return self.fallback, self._held, _no_force(measurement)
        if self.fallback is not None and self.monitor is not None:
            if fault == FaultState.FALLBACK:
                if not self._in_fallback:
                    self.fallback.reset()
                    self._in_fallback = True
                return self.fallback, reference, _no_force(measurement)
            if self._in_fallback:  # back: the scheduled law restarts from this state
                self.controller.reset()
                self._in_fallback = False
        return self.controller, reference, measurement

    def _torques(
        self, force: FloatArray, dynamics: TaskSpaceDynamics, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray, bool]:
        """The torque mapping with the null-space posture torque, then the limits: one call,
        into fresh arrays made here."""
        previous = self._previous
        nv = self.model.nv
        raw, torque = np.empty(nv), np.empty(nv)
        nonlinear = dynamics.nonlinear_effects
        if not self.gravity:  # the robot adds its own g: C v alone
            nonlinear = nonlinear - dynamics.gravity
        saturated = _arm_torque_into(
            force,
            dynamics.jacobian,
            dynamics.task_inertia,
            dynamics.jacobian_dot_v,
            dynamics.mass_matrix_inverse,
            nonlinear,
            q,
            v,
            self._posture,
            q if previous is None else previous,
            previous is not None,
            self._limits,
            raw,
            torque,
        )
        return raw, torque, saturated and (self.limits is not None or self._held is not None)
