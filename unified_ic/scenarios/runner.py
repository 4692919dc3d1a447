"""Run a scenario: step controller and simulation at the sampling period, log, summarize."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from unified_ic.controllers.arm import ArmSample
from unified_ic.exceptions import UnifiedICError
from unified_ic.kernels import BACKEND as KERNELS_BACKEND
from unified_ic.kernels import _compile
from unified_ic.progress import progress_bar
from unified_ic.scenarios.build import ScenarioSetup, build_scenario
from unified_ic.scenarios.log import LOG_FIELDS, RunLog, log_shapes
from unified_ic.scenarios.metrics import summarize
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.simulation import Stop, closed_loop
from unified_ic.task import WrenchMeasurement

__all__ = [
    "DIVERGENCE_ERROR_M",
    "LOG_FIELDS",
    "ScenarioResult",
    "run_scenario",
    "summary_keys",
    "warm_up",
]

#: A run is stopped as diverged when the probe is farther than this from x_0 [m] ...
DIVERGENCE_ERROR_M = 0.3
#: ... or a joint moves faster than this multiple of its velocity limit.
DIVERGENCE_VELOCITY_FACTOR = 2.0


@dataclass
class ScenarioResult:
    """The log and summary of one scenario run.

    Attributes:
        spec: The scenario.
        log: Arrays by name, one row per sample (see :data:`LOG_FIELDS`).
        summary: The metrics (JSON-ready).
        diverged: The run was stopped early.
        wall_time: Wall-clock time of the control loop [s].
    """

    spec: ScenarioSpec
    log: dict[str, np.ndarray]
    summary: dict[str, object] = field(default_factory=dict)
    diverged: bool = False
    wall_time: float = 0.0


#: Samples of the warm-up before the clock starts (at least two switching periods).
WARM_UP_SAMPLES = 50


#: What the first run of an install says while its kernels compile (a minute at most on the
#: slowest machines measured; docs/performance.md).
COMPILING = "compiling the controller once (about half a minute; later runs load it)"


def _warm_up(setup: ScenarioSetup, dt: float, steps: int, progress: bool = False) -> None:
    """Step the controller, not the world, through a few switching periods at the initial
    state, so that its compiled kernels are compiled (or loaded from their cache) before the
    run's clock starts: the real-time factor is the run's alone. The run then resets both.
    With ``progress`` on an install's first run (an empty kernel cache) a bar of its own
    says that it compiles."""
    world, controller, motion = setup.world, setup.controller, setup.motion
    world.reset()
    q, v = world.read_state()
    measurement = world.read_sensor()
    period = getattr(controller.controller, "samples_per_period", 1)
    count = min(steps, max(WARM_UP_SAMPLES, 2 * period + 2))
    cold = progress and _compile.COLD_AT_IMPORT and not _compiled_here
    with progress_bar(
        total=count,
        disable=not cold,
        desc=COMPILING,
        unit="sample",
        leave=False,
        bar_format="{desc}: {n}/{total} samples, {elapsed}",
    ) as bar:
        done = threading.Event()
        if cold:  # the clock moves while a sample compiles
            threading.Thread(target=_tick, args=(bar, done), daemon=True).start()
        try:
            for k in range(count):  # fresh samples: the sensor monitor lets the law run
                stamp = None if measurement.stamp is None else measurement.stamp + k
                fresh = WrenchMeasurement(measurement.wrench, measurement.rate, stamp)
                controller.step(k * dt, q, v, motion(k * dt), fresh)
                bar.update()
        finally:
            done.set()
    _compiled_here.append(True)


def _tick(bar: Any, done: threading.Event) -> None:
    """Refresh ``bar`` (its elapsed time) every half second until ``done``."""
    while not done.wait(0.5):
        bar.refresh()


_compiled_here: list[bool] = []  # a warm-up ran in this process: the kernels are compiled


def warm_up(setup: ScenarioSetup) -> None:
    """Compile (or load from their cache) the kernels ``setup``'s controller runs, as
    :func:`run_scenario` does before its clock starts (a sweep's worker does it ahead)."""
    spec = setup.spec
    with threadpool_limits(limits=1, user_api="blas"):
        _warm_up(setup, spec.dt, round(spec.duration / spec.dt) + 1)


def run_scenario(
    spec: ScenarioSpec,
    *,
    progress: bool = False,
    setup: ScenarioSetup | None = None,
    observer: Callable[[np.ndarray, np.ndarray, np.ndarray, int], None] | None = None,
) -> ScenarioResult:
    """Run ``spec`` to its end, or until it diverges (the log up to then is kept).

    ``observer(q, x0, measured_contact_force, mode)`` is called at every sample (a live
    viewer throttles itself). Without a ``setup`` the run builds its own and closes its world
    at the end."""
    if setup is not None:
        return _run(spec, setup, progress, observer)
    own = build_scenario(spec)
    try:
        return _run(spec, own, progress, observer)
    finally:
        own.world.close()


def _run(
    spec: ScenarioSpec,
    setup: ScenarioSetup,
    progress: bool,
    observer: Callable[[np.ndarray, np.ndarray, np.ndarray, int], None] | None,
) -> ScenarioResult:
    """The loop: read the world, one sample of the controller, log it, step the world."""
    world, controller, motion = setup.world, setup.controller, setup.motion
    steps = round(spec.duration / spec.dt) + 1
    run_log = RunLog(steps, spec.dt, setup.model.nq, setup.model.nv)
    velocity_limit = (
        DIVERGENCE_VELOCITY_FACTOR * np.array(setup.model.settings.velocity_limit)
    ).tolist()
    with threadpool_limits(limits=1, user_api="blas"):
        _warm_up(setup, spec.dt, steps, progress)
    world.reset()
    controller.reset()
    failures: list[str] = []  # a failure inside the run (not the user's input): its message
    last: list[ArmSample] = []  # the last sample's record

    def one_sample(k: int, t: float) -> np.ndarray | Stop:
        q, v = world.read_state()
        measurement = world.read_sensor()
        try:
            sample = controller.sample(t, q, v, motion(t), measurement)
        except Exception as problem:  # e.g. a law or the model given a state it cannot take
            kind = "" if isinstance(problem, UnifiedICError) else f"{type(problem).__name__}: "
            failures.append(f"at t = {t:.4g} s: {kind}{' '.join(str(problem).split())}")
            return Stop(logged=False)
        run_log.record(k, q, v, measurement.wrench, sample, world.table_contact())
        last[:] = [sample]
        if observer is not None:
            observer(q, sample.reference.position[:, 3], measurement.wrench[:3], int(sample.mode))
        if sample.stop_over:
            return Stop(logged=True)  # the safe stop held: the run ends here
        torque = sample.torque
        # on lists: a fraction of the cost of numpy on arrays this small
        error = math.dist(sample.dynamics.position.tolist(), sample.reference.position[:, 3])
        speeds = zip(v.tolist(), velocity_limit, strict=True)
        if (
            not math.isfinite(sum(torque.tolist()))  # a nan or inf anywhere: not finite
            or error > DIVERGENCE_ERROR_M
            or any([abs(speed) > limit for speed, limit in speeds])
        ):
            return Stop(logged=True)
        return torque

    with progress_bar(
        total=steps, disable=not progress, unit="step", mininterval=0.5, leave=False
    ) as bar:
        start = time.perf_counter()
        count, stopped_at = closed_loop(steps, spec.dt, one_sample, world.step, progress=bar.update)
        wall = time.perf_counter() - start
    failure = failures[0] if failures else None
    final = last[0] if last else None
    ended = final is not None and final.stop_over
    diverged = stopped_at is not None and failure is None and not ended
    log = run_log.finish(count, setup.motion.rotation)
    result = ScenarioResult(spec, log, diverged=diverged, wall_time=wall)
    trip = None
    if final is not None and final.trip is not None and final.stopped_at is not None:
        trip = (final.trip, final.stopped_at)
    result.summary = summarize(
        spec, log, diverged=diverged, wall_time=wall, other_contacts=sorted(run_log.other_links),
        failure=failure, safety_stop=trip,
        bad_samples=controller.bad_samples,
        implausible_samples=controller.implausible_samples,
    )  # fmt: skip
    result.summary["kernels_backend"] = KERNELS_BACKEND  # which backend ran (see kernels)
    result.summary["engine"] = spec.engine  # which physics engine ran (the log is the same)
    return result


def summary_keys(spec: ScenarioSpec) -> list[str]:
    """The keys of a run's summary, in order (those of :func:`run_scenario`'s summary; known
    before any run: the summary of a run stopped before its first sample)."""
    empty = {name: np.zeros((0, size) if size else 0) for name, size in log_shapes(0, 0).items()}
    empty["t"] = np.zeros(0)
    return [*summarize(spec, empty, diverged=True, wall_time=0.0), "kernels_backend", "engine"]
