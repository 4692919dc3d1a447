"""Safety limits: what a real arm's reflexes watch, checked at every sample of the controller.

A trip brings the arm to a safe stop: the controller holds the pose where the arm is with its
impedance law (which needs no force sensor) and the robot's torque-rate limit, from the
sample that tripped on (:class:`~unified_ic.controllers.ArmController`); the loop that owns
the clock (a scenario run, a robot) ends the motion once the stop has held for
``stop_duration``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from unified_ic.controllers.defaults import DEFAULT_STOP_DURATION
from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import FloatArray, check_nonnegative

__all__ = ["SafetyLimits", "SafetyMonitor"]


@dataclass(frozen=True)
class SafetyLimits:
    """The limits of a safe stop (each off when ``None``).

    Attributes:
        max_contact_force: Largest magnitude of the measured (checked) contact force [N].
        joint_velocity_scale: Largest joint speed, as a multiple of the robot's velocity
            limits.
        torque_rate_scale: Largest rate of the commanded torque before the limits, as a
            multiple of the robot's torque-rate limits.
        workspace: The probe centre's box, ``(x, y, z)`` of its low then its high corner [m],
            offsets from where the probe is at the first sample.
        stop_duration: How long a stop holds before the loop ends the motion [s].
    """

    max_contact_force: float | None = None
    joint_velocity_scale: float | None = None
    torque_rate_scale: float | None = None
    workspace: tuple[float, ...] | None = None
    stop_duration: float = DEFAULT_STOP_DURATION

    def __post_init__(self) -> None:
        for name in ("max_contact_force", "joint_velocity_scale", "torque_rate_scale"):
            value = getattr(self, name)
            if value is not None:
                check_nonnegative(f"safety.{name}", value)
        check_nonnegative("safety.stop_duration", self.stop_duration)
        box = self.workspace
        if box is not None and (
            len(box) != 6
            or not all(math.isfinite(v) for v in box)
            or any(low > high for low, high in zip(box[:3], box[3:], strict=True))
        ):
            raise InvalidParameterError(
                "safety.workspace", box, "six finite numbers: the low then the high corner"
            )

    @property
    def active(self) -> bool:
        """Whether any limit is on."""
        return any(
            x is not None
            for x in (
                self.max_contact_force, self.joint_velocity_scale, self.torque_rate_scale,
                self.workspace,
            )
        )  # fmt: skip


class SafetyMonitor:
    """Checks the :class:`SafetyLimits` of one arm at every sample.

    Args:
        limits: The limits.
        velocity_limit: The robot's joint velocity limits [rad/s].
        torque_rate_limit: The robot's torque-rate limits [N m/s].
        dt: The sampling period [s].
    """

    def __init__(
        self,
        limits: SafetyLimits,
        velocity_limit: tuple[float, ...],
        torque_rate_limit: tuple[float, ...],
        dt: float,
    ) -> None:
        self.limits = limits
        scale = limits.joint_velocity_scale
        self._speeds = None if scale is None else [scale * v for v in velocity_limit]
        rate = limits.torque_rate_scale
        self._steps = None if rate is None else [rate * r * dt for r in torque_rate_limit]
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        """Forget the last sample and the start (the next sample's probe is the start)."""
        self._previous: list[float] | None = None
        self._box: tuple[list[float], list[float]] | None = None

    def check(
        self,
        velocity: FloatArray,
        force: FloatArray,
        raw_torque: FloatArray,
        position: FloatArray,
    ) -> str | None:
        """Why the arm must stop at this sample (one line), or ``None``: from the joint
        ``velocity`` [rad/s], the checked contact ``force`` [N] (world, three values), the
        commanded ``raw_torque`` [N m] (against the last sample's) and the probe
        ``position`` [m]."""
        raw = raw_torque.tolist()  # on lists: a fraction of numpy's cost on a few values
        previous, self._previous = self._previous, raw
        box = self.limits.workspace
        if box is not None and self._box is None:
            origin = position.tolist()
            self._box = (
                [o + b for o, b in zip(origin, box[:3], strict=True)],
                [o + b for o, b in zip(origin, box[3:], strict=True)],
            )
        limit = self.limits.max_contact_force
        if limit is not None:
            values = force.tolist()
            if math.isfinite(sum(values)):
                magnitude = math.hypot(*values)
                if magnitude > limit:
                    return (
                        f"contact force {magnitude:.4g} N > safety.max_contact_force = {limit:g} N"
                    )
        if self._speeds is not None:
            speeds = zip(velocity.tolist(), self._speeds, strict=True)
            for index, (speed, top) in enumerate(speeds):
                if abs(speed) > top:
                    return (
                        f"joint {index + 1} speed {abs(speed):.4g} rad/s > "
                        f"safety.joint_velocity_scale x its limit = {top:.4g} rad/s"
                    )
        if self._steps is not None and previous is not None:
            for index, (now, before, top) in enumerate(
                zip(raw, previous, self._steps, strict=True)
            ):
                if abs(now - before) > top:
                    return (
                        f"joint {index + 1} torque rate {abs(now - before) / self.dt:.4g} N m/s > "
                        f"safety.torque_rate_scale x its limit = {top / self.dt:.4g} N m/s"
                    )
        if self._box is not None:
            low, high = self._box
            for axis, (x, a, b) in enumerate(zip(position.tolist(), low, high, strict=True)):
                if not a <= x <= b:
                    return (f"probe {'xyz'[axis]} = {x:.4g} m outside safety.workspace "
                            f"[{a:.4g}, {b:.4g}] m")  # fmt: skip
        return None
