"""Safety stops: the limits a real arm's reflexes watch, checked every sample of a run."""

from __future__ import annotations

import math

from unified_ic.robots.settings import RobotSettings
from unified_ic.scenarios.spec import SafetySpec
from unified_ic.validation import FloatArray

__all__ = ["SafetyStops"]


class SafetyStops:
    """The scenario's safety limits (each off when ``None``) for one run.

    Args:
        safety: The limits: the measured contact force, the joint speeds (a multiple of the
            robot's velocity limits), the rate of the commanded torque before the limits (a
            multiple of the robot's torque-rate limits) and the probe's workspace box
            (offsets from its start).
        settings: The robot's settings (its limits).
        start: The probe centre at the start [m].
        dt: The sampling period [s].
    """

    def __init__(
        self, safety: SafetySpec, settings: RobotSettings, start: FloatArray, dt: float
    ) -> None:
        self.safety = safety
        scale = safety.joint_velocity_scale
        self._speeds = None if scale is None else [scale * v for v in settings.velocity_limit]
        rate = safety.torque_rate_scale
        self._steps = None if rate is None else [rate * r * dt for r in settings.torque_rate_limit]
        box = safety.workspace
        origin = [float(x) for x in start]
        self._box = (
            None if box is None
            else ([o + b for o, b in zip(origin, box[:3], strict=True)],
                  [o + b for o, b in zip(origin, box[3:], strict=True)])
        )  # fmt: skip
        self.dt = dt

    @property
    def active(self) -> bool:
        """Whether any limit is on."""
        s = self.safety
        return any(
            x is not None
            for x in (s.max_contact_force, s.joint_velocity_scale, s.torque_rate_scale, s.workspace)
        )

    def check(
        self,
        velocity: list[float],
        force: list[float],
        raw_torque: list[float],
        previous: list[float] | None,
        position: list[float],
    ) -> str | None:
        """Why the arm must stop at this sample (one line), or ``None``: from the joint
        ``velocity`` [rad/s], the measured contact ``force`` [N] (world, three values), the
        commanded ``raw_torque`` and the ``previous`` sample's [N m], the probe ``position``."""
        limit = self.safety.max_contact_force
        if limit is not None and math.isfinite(sum(force)):
            magnitude = math.hypot(*force)
            if magnitude > limit:
                return f"contact force {magnitude:.4g} N > safety.max_contact_force = {limit:g} N"
        if self._speeds is not None:
            for index, (speed, top) in enumerate(zip(velocity, self._speeds, strict=True)):
                if abs(speed) > top:
                    return (
                        f"joint {index + 1} speed {abs(speed):.4g} rad/s > "
                        f"safety.joint_velocity_scale x its limit = {top:.4g} rad/s"
                    )
        if self._steps is not None and previous is not None:
            for index, (now, before, top) in enumerate(
                zip(raw_torque, previous, self._steps, strict=True)
            ):
                if abs(now - before) > top:
                    rate = abs(now - before) / self.dt
                    return (
                        f"joint {index + 1} torque rate {rate:.4g} N m/s > "
                        f"safety.torque_rate_scale x its limit = {top / self.dt:.4g} N m/s"
                    )
        if self._box is not None:
            low, high = self._box
            for axis, (x, a, b) in enumerate(zip(position, low, high, strict=True)):
                if not a <= x <= b:
                    return (f"probe {'xyz'[axis]} = {x:.4g} m outside safety.workspace "
                            f"[{a:.4g}, {b:.4g}] m")  # fmt: skip
        return None
