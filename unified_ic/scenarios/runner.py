"""Run a scenario: step controller and simulation at the sampling period, log, summarize."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from unified_ic.exceptions import UnifiedICError
from unified_ic.kernels import BACKEND as KERNELS_BACKEND
from unified_ic.kernels import pose_difference
from unified_ic.progress import progress_bar
from unified_ic.scenarios.build import ScenarioSetup, build_scenario
from unified_ic.scenarios.metrics import CONTACT_FORCE_MIN_N, summarize
from unified_ic.scenarios.safety import SafetyStops
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.simulation import Stop, closed_loop
from unified_ic.spaces import pose_array
from unified_ic.task import TaskReference

__all__ = ["DIVERGENCE_ERROR_M", "ScenarioResult", "run_scenario", "summary_keys", "warm_up"]

#: A run is stopped as diverged when the probe is farther than this from x_0 [m] ...
DIVERGENCE_ERROR_M = 0.3
#: ... or a joint moves faster than this multiple of its velocity limit.
DIVERGENCE_VELOCITY_FACTOR = 2.0


def _log_shapes(nq: int, nv: int) -> dict[str, int]:
    """The width of every logged array (0: one value per sample) of an arm with ``nq``
    joint coordinates and ``nv`` velocities."""
    return {
        "q": nq, "dq": nv, "tau": nv, "tau_raw": nv, "x_ee": 3, "x0": 3,
        "orientation_error": 3, "f_contact": 3, "f_contact_true": 3, "wrench_measured": 6,
        "k_estimate": 0, "n": 0, "mode": 0, "switched": 0, "saturated": 0, "penetration": 0,
        "f_other": 0, "fault": 0,
    }  # fmt: skip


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


#: Logged arrays: t [s], q [rad], dq [rad/s], tau (commanded, after saturation) and tau_raw
#: (before) [N m], x_ee (probe centre) and x0 (virtual equilibrium) [m],
#: orientation_error (log of R R0^T) [rad], f_contact (measured contact force, world) and
#: f_contact_true (from the simulator) [N], wrench_measured [N, N m], k_estimate [N/m],
#: n, mode (0 impedance, 1 admittance), switched, saturated, penetration [m], f_other (the
#: table's normal force on robot links other than the probe, summed) [N], fault (what the
#: sensor monitor made of the sample: 0 good, 1 replaced by the last good one, 2 fallback).
LOG_FIELDS = ("t", *_log_shapes(0, 0))


#: Samples of the warm-up before the clock starts (at least two switching periods).
WARM_UP_SAMPLES = 50


def _warm_up(setup: ScenarioSetup, dt: float, steps: int) -> None:
    """Step the controller, not the world, through a few switching periods at the initial
    state, so that its compiled kernels are compiled (or loaded from their cache) before the
    run's clock starts: the real-time factor is the run's alone. The run then resets both."""
    world, controller, motion = setup.world, setup.controller, setup.motion
    world.reset()
    q, v = world.read_state()
    measurement = world.read_sensor()
    period = getattr(controller.controller, "samples_per_period", 1)
    for k in range(min(steps, max(WARM_UP_SAMPLES, 2 * period + 2))):
        controller.step(k * dt, q, v, motion(k * dt), measurement)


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
    world, controller, motion = setup.world, setup.controller, setup.motion
    steps = round(spec.duration / spec.dt) + 1
    shapes = _log_shapes(setup.model.nq, setup.model.nv)
    log: dict[str, np.ndarray] = {
        name: np.zeros((steps, size) if size else steps) for name, size in shapes.items()
    }
    log["t"] = np.arange(steps) * spec.dt
    velocity_limit = (
        DIVERGENCE_VELOCITY_FACTOR * np.array(setup.model.settings.velocity_limit)
    ).tolist()
    estimator = setup.estimator
    with threadpool_limits(limits=1, user_api="blas"):
        _warm_up(setup, spec.dt, steps)
    world.reset()
    controller.reset()
    # local views: one array write per field and sample, no dictionary lookups
    q_log, dq_log, tau_log, raw_log = log["q"], log["dq"], log["tau"], log["tau_raw"]
    x_log, x0_log, wrench_log = log["x_ee"], log["x0"], log["wrench_measured"]
    true_log, depth_log, k_log = log["f_contact_true"], log["penetration"], log["k_estimate"]
    n_log, mode_log, switched_log = log["n"], log["mode"], log["switched"]
    saturated_log, other_log, fault_log = log["saturated"], log["f_other"], log["fault"]
    rotations = np.zeros((steps, 3, 3))
    other_links: set[str] = set()  # links other than the probe that carried load

    failures: list[str] = []  # a failure inside the run (not the user's input): its message
    start = setup.model.frame_pose(setup.model.home).translation  # the probe's start
    safety = SafetyStops(spec.safety, setup.model.settings, start, spec.dt)
    checks = safety if safety.active else None
    tripped: list[Any] = []  # [time, reason, the reference held] once a safety stop trips
    ended: list[float] = []  # the time the safe stop ended the run (not a divergence in it)
    previous: list[float] | None = None

    def one_sample(k: int, t: float) -> np.ndarray | Stop:
        nonlocal previous
        q, v = world.read_state()
        reference = motion(t) if not tripped else tripped[2]
        measurement = world.read_sensor()
        try:
            sample = controller.sample(t, q, v, reference, measurement)
        except Exception as problem:  # e.g. a law or the model given a state it cannot take
            kind = "" if isinstance(problem, UnifiedICError) else f"{type(problem).__name__}: "
            failures.append(f"at t = {t:.4g} s: {kind}{' '.join(str(problem).split())}")
            return Stop(logged=False)
        torque, dynamics = sample.torque, sample.dynamics
        assert dynamics.rotation is not None
        target = reference.position[:, 3]
        q_log[k], dq_log[k] = q, v
        tau_log[k], raw_log[k] = torque, sample.raw_torque
        x_log[k], x0_log[k], rotations[k] = dynamics.position, target, dynamics.rotation
        wrench_log[k] = measurement.wrench
        true_log[k], depth_log[k], others = world.table_contact()
        if others:
            other_log[k] = total = sum(others.values())
            if total >= CONTACT_FORCE_MIN_N:  # the rule of the summary's verdict, on f_other
                other_links.update(others)
        n_log[k], mode_log[k] = sample.duty_cycle, sample.mode
        switched_log[k], saturated_log[k] = sample.switched, sample.saturated
        fault_log[k] = sample.fault
        if estimator is not None:
            k_log[k] = estimator.estimate(t)
        if observer is not None:
            observer(q, target, measurement.wrench[:3], int(sample.mode))
        if checks is not None and not tripped:
            raw = sample.raw_torque.tolist()
            reason = checks.check(
                v.tolist(), controller.checked_wrench[:3].tolist(), raw, previous,
                dynamics.position.tolist(),
            )  # fmt: skip
            previous = raw
            if reason is not None:  # hold here, with the torque rate limited
                held = pose_array(np.asarray(dynamics.rotation), dynamics.position)
                tripped[:] = [t, reason, TaskReference(held, np.zeros(6), np.zeros(6))]
                controller.safe_stop()
        if tripped and t >= tripped[0] + spec.safety.stop_duration - 1e-9:
            ended.append(t)
            return Stop(logged=True)  # the safe stop held: the run ends here
        # on lists: a fraction of the cost of numpy on arrays this small
        error = math.dist(dynamics.position.tolist(), target.tolist())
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
    diverged = stopped_at is not None and failure is None and not ended
    log["f_contact"] = log["wrench_measured"][:, :3].copy()
    if estimator is None:
        log["k_estimate"][:] = np.nan
    log = {name: array[:count] for name, array in log.items()}
    # log(R R0^T) as a rotation vector, all samples at once
    log["orientation_error"] = _orientation_errors(rotations[:count], setup.motion.rotation)
    result = ScenarioResult(spec, log, diverged=diverged, wall_time=wall)
    monitor = controller.monitor
    result.summary = summarize(
        spec, log, diverged=diverged, wall_time=wall, other_contacts=sorted(other_links),
        failure=failure, safety_stop=(tripped[1], tripped[0]) if tripped else None,
        bad_samples=0 if monitor is None else monitor.bad_samples,
        implausible_samples=0 if monitor is None else monitor.implausible_samples,
    )  # fmt: skip
    result.summary["kernels_backend"] = KERNELS_BACKEND  # which backend ran (see kernels)
    return result


def summary_keys(spec: ScenarioSpec) -> list[str]:
    """The keys of a run's summary, in order (those of :func:`run_scenario`'s summary; known
    before any run: the summary of a run stopped before its first sample)."""
    empty = {name: np.zeros((0, size) if size else 0) for name, size in _log_shapes(0, 0).items()}
    empty["t"] = np.zeros(0)
    return [*summarize(spec, empty, diverged=True, wall_time=0.0), "kernels_backend"]


def _orientation_errors(rotations: np.ndarray, reference: np.ndarray) -> np.ndarray:
    r""":math:`\log(R_k R_0^T)` as rotation vectors, one row per sample, by the pose space's
    own log (:func:`unified_ic.kernels.pose_difference`), the one the controllers use."""
    pose, anchor = np.zeros((3, 4)), np.zeros((3, 4))
    anchor[:, :3] = reference
    errors = np.empty((len(rotations), 3))
    for k, rotation in enumerate(rotations):
        pose[:, :3] = rotation
        errors[k] = pose_difference(pose, anchor)[3:]
    return errors
