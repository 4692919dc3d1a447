"""Run a scenario: step controller and simulation at the sampling period, log, summarize."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from unified_ic.scenarios.build import ScenarioSetup, build_scenario
from unified_ic.scenarios.metrics import summarize
from unified_ic.scenarios.spec import ScenarioSpec

__all__ = ["DIVERGENCE_ERROR_M", "ScenarioResult", "run_scenario"]

#: A run is stopped as diverged when the probe is farther than this from x_0 [m] ...
DIVERGENCE_ERROR_M = 0.3
#: ... or a joint moves faster than this multiple of its velocity limit.
DIVERGENCE_VELOCITY_FACTOR = 2.0

_LOG_SHAPES = {
    "q": 7, "dq": 7, "tau": 7, "tau_raw": 7, "x_ee": 3, "x0": 3, "orientation_error": 3,
    "f_contact": 3, "f_contact_true": 3, "wrench_measured": 6, "k_estimate": 0, "n": 0,
    "mode": 0, "switched": 0, "saturated": 0, "penetration": 0,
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
#: n, mode (0 impedance, 1 admittance), switched, saturated, penetration [m].
LOG_FIELDS = ("t", *_LOG_SHAPES)


def run_scenario(
    spec: ScenarioSpec,
    *,
    progress: bool = False,
    setup: ScenarioSetup | None = None,
    observer: Callable[[np.ndarray, np.ndarray, np.ndarray, int], None] | None = None,
) -> ScenarioResult:
    """Run ``spec`` to its end, or until it diverges (the log up to then is kept).

    ``observer(q, x0, measured_contact_force, mode)`` is called at every sample (a live
    viewer throttles itself)."""
    setup = setup if setup is not None else build_scenario(spec)
    world, controller, motion = setup.world, setup.controller, setup.motion
    steps = round(spec.duration / spec.dt) + 1
    log: dict[str, np.ndarray] = {
        name: np.zeros((steps, size) if size else steps) for name, size in _LOG_SHAPES.items()
    }
    log["t"] = np.arange(steps) * spec.dt
    velocity_limit = DIVERGENCE_VELOCITY_FACTOR * np.array(setup.model.settings.velocity_limit)
    interaction = controller.controller
    estimator = setup.estimator
    world.reset()
    controller.reset()
    count, diverged = steps, False
    bar = tqdm(total=steps, disable=not progress, unit="step", mininterval=0.5, leave=False)
    start = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):  # tiny matrices: threads only cost
        for k in range(steps):
            t = k * spec.dt
            q, v = world.read_state()
            reference = motion(t)
            measurement = world.read_sensor()
            torque = controller.step(t, q, v, reference, measurement)
            dynamics = controller.last_dynamics
            assert dynamics is not None and dynamics.rotation is not None
            target = reference.position
            log["q"][k], log["dq"][k] = q, v
            log["tau"][k], log["tau_raw"][k] = torque, controller.last_raw_torque
            log["x_ee"][k], log["x0"][k] = dynamics.position, target[:, 3]
            log["wrench_measured"][k] = measurement.wrench
            log["f_contact"][k] = measurement.wrench[:3]
            log["f_contact_true"][k], log["penetration"][k] = world.probe_contact()
            log["n"][k], log["mode"][k] = interaction.duty_cycle, interaction.mode
            log["switched"][k], log["saturated"][k] = interaction.switched, controller.saturated
            log["k_estimate"][k] = estimator.estimate(t) if estimator is not None else np.nan
            if observer is not None:
                observer(q, target[:, 3], measurement.wrench[:3], int(interaction.mode))
            error = float(np.linalg.norm(dynamics.position - target[:, 3]))
            if (
                not np.all(np.isfinite(torque))
                or error > DIVERGENCE_ERROR_M
                or np.any(np.abs(v) > velocity_limit)
            ):
                count, diverged = k + 1, True
                break
            if k + 1 < steps:
                world.step(torque)
            if k % 200 == 0:
                bar.update(min(200, steps - bar.n))
    wall = time.perf_counter() - start
    bar.close()
    log = {name: array[:count] for name, array in log.items()}
    for k in range(count):
        rotation_error = _rotation_error(setup, log, k)
        log["orientation_error"][k] = rotation_error
    result = ScenarioResult(spec, log, diverged=diverged, wall_time=wall)
    result.summary = summarize(spec, log, diverged=diverged, wall_time=wall)
    return result


def _rotation_error(setup: ScenarioSetup, log: dict[str, np.ndarray], k: int) -> np.ndarray:
    import pinocchio as pin

    rotation = setup.model.frame_pose(log["q"][k]).rotation
    return np.asarray(pin.log3(rotation @ setup.motion.rotation.T))
