"""The robot's loop: read its state, one sample of the scenario's controller, write the torque.

The robot owns the clock (design.md: a robot is a loop owner, not a plant). Each 1 ms state
is one sample of the same :class:`~unified_ic.controllers.arm.ArmController` that
``unified-ic run`` drives, built by the scenario's builder with ``gravity=False`` (the
Franka adds its own); its torque, rate limited by the controller (``writeOnce`` sends it
unfiltered), goes back at once. The sample's time is the robot's, so a state the loop
missed moves the controller's clock as it moves the robot. The log is the runner's
(:class:`~unified_ic.scenarios.log.RunLog`), with what a robot cannot know left out: the
"true" contact force is the wrench source's, the penetration unknown (nan).

The motion ends at the scenario's end, after a safe stop has held, on a divergence (the
runner's rules), on an error of the controller or the robot, and on Ctrl-C or SIGTERM: a
last command with ``motion_finished`` (the robot then holds itself), or ``stop()`` when the
connection is gone. The log up to then is kept either way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from unified_ic.controllers.arm import ArmController, ArmSample
from unified_ic.exceptions import UnifiedICError
from unified_ic.franka.connection import FrankaConnection
from unified_ic.franka.wrench import WrenchSource
from unified_ic.interrupts import Terminated
from unified_ic.scenarios.log import RunLog
from unified_ic.scenarios.metrics import summarize
from unified_ic.scenarios.motion import WaypointMotion
from unified_ic.scenarios.runner import (
    DIVERGENCE_ERROR_M,
    DIVERGENCE_VELOCITY_FACTOR,
    WARM_UP_SAMPLES,
    ScenarioResult,
)
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.task import WrenchMeasurement

__all__ = ["LoopTiming", "RobotRun", "run_on_robot", "warm_up_controller"]


@dataclass
class LoopTiming:
    """The client loop's timing, per sample.

    Attributes:
        latency: Read -> compute -> write: from ``readOnce`` returning to ``writeOnce``
            returning [s].
        interval: Wall time between two states' arrivals [s] (the robot's tick as seen here).
        skipped: States the loop did not see (the robot's time moved more than 1 ms).
    """

    latency: list[float] = field(default_factory=list)
    interval: list[float] = field(default_factory=list)
    skipped: int = 0
    _start: int | None = None
    _last: tuple[int, float] | None = None

    def arrive(self, stamp: int, now: float) -> int:
        """A state of the robot's time ``stamp`` [ms] arrived at ``now`` [s]: the robot's
        milliseconds since the first state."""
        if self._last is not None:
            self.skipped += max(0, stamp - self._last[0] - 1)
            self.interval.append(now - self._last[1])
        if self._start is None:
            self._start = stamp
        self._last = (stamp, now)
        return stamp - self._start

    def summary(self, period: float) -> dict[str, float | int | None]:
        """Median, p99 and p99.9 of the latency [us], the late commands (a latency over the
        ``period``), the median and p99 interval [ms] and the states skipped."""
        latency = np.array(self.latency) * 1e6
        interval = np.array(self.interval) * 1e3

        def pick(values: np.ndarray, q: float) -> float | None:
            return float(np.percentile(values, q)) if values.size else None

        return {
            "loop_latency_median_us": pick(latency, 50),
            "loop_latency_p99_us": pick(latency, 99),
            "loop_latency_p999_us": pick(latency, 99.9),
            "loop_latency_max_us": float(latency.max()) if latency.size else None,
            "late_commands": int(np.count_nonzero(latency > period * 1e6)),
            "state_interval_median_ms": pick(interval, 50),
            "state_interval_p99_ms": pick(interval, 99),
            "states_skipped": self.skipped,
        }


@dataclass
class RobotRun:
    """A run on a robot: the result as :func:`~unified_ic.scenarios.runner.run_scenario`
    gives it, and how it ended.

    Attributes:
        result: The log and summary.
        ended_by: ``"end"``, ``"safety stop"``, ``"diverged"``, ``"failure"``,
            ``"interrupted"`` or ``"terminated"``.
        stop: The signal's exception when a signal ended it, else ``None``.
    """

    result: ScenarioResult
    ended_by: str
    stop: BaseException | None = None


def warm_up_controller(
    controller: ArmController, motion: WaypointMotion, q: np.ndarray, dt: float
) -> None:
    """Run the controller's compiled kernels at ``q`` at rest for a few switching periods
    before the robot's clock starts (on an install's first run they compile), then reset it."""
    period = getattr(controller.controller, "samples_per_period", 1)
    zero = np.zeros(controller.model.nv)
    for k in range(max(WARM_UP_SAMPLES, 2 * period + 2)):
        measurement = WrenchMeasurement(np.zeros(6), None, k)
        controller.step(k * dt, q, zero, motion(k * dt), measurement)
    controller.reset()


def run_on_robot(
    spec: ScenarioSpec,
    controller: ArmController,
    motion: WaypointMotion,
    connection: FrankaConnection,
    wrench: WrenchSource,
    progress: Callable[[], Any] | None = None,
) -> RobotRun:
    """Run ``spec``'s motion on the connected robot (see the module's docstring)."""
    model = controller.model
    steps = round(spec.duration / spec.dt) + 1
    run_log = RunLog(steps, spec.dt, model.nq, model.nv)
    timing = LoopTiming()
    velocity_limit = DIVERGENCE_VELOCITY_FACTOR * np.array(model.settings.velocity_limit)
    controller.reset()
    wrench.reset()
    last: list[ArmSample] = []
    count, ended_by, failure, signal = 0, "end", None, None
    control = connection.start_torque_control()
    finished = False
    try:
        while count < steps:
            state, _ = control.readOnce()
            now = time.perf_counter()
            stamp = round(state.time.to_sec() * 1e3)  # the robot's time [ms]
            t = timing.arrive(stamp, now) * spec.dt
            if t > spec.duration + 0.5 * spec.dt:
                break
            q, v = np.asarray(state.q, dtype=float), np.asarray(state.dq, dtype=float)
            measurement = wrench.measure(state, stamp)
            try:
                sample = controller.sample(t, q, v, motion(t), measurement)
            except Exception as problem:  # a law or the model given a state it cannot take
                kind = "" if isinstance(problem, UnifiedICError) else f"{type(problem).__name__}: "
                failure = f"at t = {t:.4g} s: {kind}{' '.join(str(problem).split())}"
                ended_by = "failure"
                break
            run_log.arrays["t"][count] = t
            run_log.record(count, q, v, measurement.wrench, sample,
                           (measurement.wrench[:3], math.nan, {}))  # fmt: skip
            count += 1
            last[:] = [sample]
            ended_by = _ending(sample, velocity_limit, v, count == steps)
            finished = ended_by != "running"
            torque = np.zeros(model.nv) if ended_by == "diverged" else sample.torque
            control.writeOnce(connection.torques(torque, finished))
            timing.latency.append(time.perf_counter() - now)
            if progress is not None:
                progress()
            if finished:
                break
        if ended_by == "running":
            ended_by = "end"
    except (KeyboardInterrupt, Terminated) as stop:
        signal, ended_by = stop, ("terminated" if isinstance(stop, Terminated) else "interrupted")
    except connection.errors as error:  # the robot aborted, or went away
        at = f"at t = {count * spec.dt:.4g} s" if count else "before the first sample"
        failure, ended_by = f"{at}: the robot: {' '.join(str(error).split())}", "failure"
    if not finished:
        _finish(connection, control)
    log = run_log.finish(count, motion.rotation)
    result = _result(spec, log, last, timing, failure, ended_by, controller.bad_samples)
    result.summary.update({"robot": connection.host, "wrench_source": wrench.name})
    return RobotRun(result, ended_by, signal)


def _result(
    spec: ScenarioSpec,
    log: dict[str, np.ndarray],
    last: list[ArmSample],
    timing: LoopTiming,
    failure: str | None,
    ended_by: str,
    bad_samples: int,
) -> ScenarioResult:
    """The run's result: the runner's summary of the log, the loop's timing, how it ended."""
    diverged = ended_by == "diverged"
    final = last[0] if last else None
    trip = None
    if final is not None and final.trip is not None and final.stopped_at is not None:
        trip = (final.trip, final.stopped_at)
    wall = float(sum(timing.interval))
    summary = summarize(
        spec, log, diverged=diverged, wall_time=wall or math.nan, failure=failure,
        safety_stop=trip, bad_samples=bad_samples,
    )  # fmt: skip
    summary.update(timing.summary(spec.dt))
    summary["ended_by"] = ended_by
    return ScenarioResult(spec, log, summary, diverged, wall)


def _ending(sample: ArmSample, velocity_limit: np.ndarray, v: np.ndarray, last: bool) -> str:
    """Why the motion ends after this sample (the runner's rules), or ``"running"``."""
    if sample.stop_over:
        return "safety stop"
    error = math.dist(sample.dynamics.position.tolist(), sample.reference.position[:, 3])
    if (
        not math.isfinite(float(np.sum(sample.torque)))
        or error > DIVERGENCE_ERROR_M
        or bool(np.any(np.abs(v) > velocity_limit))
    ):
        return "diverged"
    return "end" if last else "running"


def _finish(connection: FrankaConnection, control: Any) -> None:
    """End the motion: a last command (no torque) that finishes it, else (the connection
    gone, the robot in a reflex) tell the robot to stop."""
    try:
        control.readOnce()
        control.writeOnce(connection.torques(np.zeros(connection.model.nv), True))
    except BaseException:  # whatever happens here, the robot is told to stop
        connection.stop()
