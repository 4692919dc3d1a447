"""Checks across the keys of a scenario: its timing (``world.dt``, ``duration``, periods of
whole samples) and its windows (in time within the run, the safety box around the start).

They run on the validated table of :func:`~unified_ic.scenarios.schema.section`, before the
:class:`~unified_ic.scenarios.spec.ScenarioSpec` is made; every error names the key, the
value and what is allowed, in one line.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from unified_ic.exceptions import InvalidParameterError
from unified_ic.scenarios.kinds import controller_kind

__all__ = ["DT_RANGE", "MAX_SAMPLES", "check_timing", "check_window", "check_windows"]

#: Allowed sampling periods ``world.dt`` [s] (PyBullet steps at the control period).
DT_RANGE = (1e-5, 0.01)
#: Most samples (duration / world.dt) of a run: the log holds about 100 numbers a sample.
MAX_SAMPLES = 2_000_000


def check_timing(
    duration: float, dt: float, delay: float, controller: dict[str, Any], faults: Any = ()
) -> None:
    """``world.dt`` and ``duration`` in range; the delay and the switching period whole
    numbers of samples of ``world.dt`` (named in the message: it may be the one to change)."""
    low, high = DT_RANGE
    if not low <= dt <= high:
        raise InvalidParameterError("world.dt", dt, f"{low:g} <= world.dt <= {high:g} s")
    if duration / dt > MAX_SAMPLES:
        raise InvalidParameterError(
            "duration", duration,
            f"at most {MAX_SAMPLES:g} samples of world.dt = {dt:g} s "
            f"(duration <= {MAX_SAMPLES * dt:g} s)",
        )  # fmt: skip
    periods = [("sensor.delay", delay)] if delay > 0.0 else []
    if controller_kind(controller["kind"]).switches:
        periods.append(("controller.delta", controller["delta"]))
    periods += [
        (f"sensor.faults[{index}].magnitude", fault.magnitude)
        for index, fault in enumerate(faults)
        if fault.kind == "delay_spike"  # an extra delay: whole samples too
    ]
    for key, value in periods:
        count = round(value / dt)
        if count < 1 or abs(count * dt - value) > 1e-9 * max(value, dt):
            raise InvalidParameterError(
                key, value, f"a whole number of samples of world.dt = {dt:g} s"
            )


def check_window(
    key: str, window: tuple[float, float], duration: float, dt: float, form: str = "[start, end]"
) -> None:
    """A time window ``(start, end)`` [s] of a scenario (a metric's, a fault's) within the run,
    ``0 <= start < end <= duration``, and at least one sample ``dt`` [s] long; ``form`` says
    how the key gives it (in the message)."""
    start, end = window
    if not 0.0 <= start < end <= duration + 1e-12:
        raise InvalidParameterError(
            key, [start, end], f"a window {form} within the run: 0 <= start < end <= "
            f"duration = {duration:g} s",
        )  # fmt: skip
    if end - start < dt * (1.0 - 1e-9):
        raise InvalidParameterError(key, [start, end], f"at least world.dt = {dt:g} s long")


def check_windows(v: Mapping[str, Any]) -> None:
    """The scenario's windows: those in time (the metrics', the faults') within the run, and
    the safety workspace around the probe's start."""
    duration, dt = v["duration"], v["world"]["dt"]
    for key in ("free_window", "contact_window"):
        check_window(f"metrics.{key}", v["metrics"][key], duration, dt)
    for index, fault in enumerate(v["sensor"]["faults"]):
        check_window(
            f"sensor.faults[{index}] ({fault.kind})", (fault.start, fault.start + fault.duration),
            duration, dt, "[start, start + duration]",
        )  # fmt: skip
    box = v["safety"]["workspace"]
    if box is not None and not all(a < 0.0 < b for a, b in zip(box[:3], box[3:], strict=True)):
        raise InvalidParameterError(
            "safety.workspace", [list(box[:3]), list(box[3:])],
            "a box around the probe's start (offsets from it): min < 0 < max on every axis",
        )  # fmt: skip
