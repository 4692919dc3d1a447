"""Speed of the arm stack: controller step latency, and whole scenario runs.

- the controller step (Pinocchio dynamics + the law + torque mapping + limits), median over
  samples of a table_press run, for impedance, admittance and hybrid (n = 0.5), against the
  physics step of the same run (PyBullet's stepSimulation alone), in the same process; for
  the hybrid also the mean step and the median of its reset samples (the real-time factor
  sees the mean), and the 99th percentile of the step (a real 1 kHz loop cares about its
  tail) against the median physics step;
- the wrist sensor's cost per sample (tare and rotation of the mount's reaction to the world
  frame, then the sensor model: delay, noise), apart from the simulator queries that read the
  joint state, the reaction and the probe's pose (``getJointStates``, ``getLinkState``); the
  issue's target is controller + sensor below the physics step;
- the Pinocchio terms of the controller's model alone (``RobotModel.rigid_body_terms``:
  kinematics, Jacobian, J-dot v, C v + g, M^-1) at the same states: the part of the
  controller step that a faster law cannot remove;
- whole table_press runs on one core: the real-time factor (simulated / wall time), best
  of 3;
- the real-time ceiling of the host, from the same samples: ``dt`` over the median of the
  physics step and the simulator queries alone (no controller at all), and with the
  Pinocchio terms and the sensor added (a controller whose law and torque mapping cost
  nothing). Where these are below 10 no controller can make table_press 10x real time.

The latencies are measured in ``--passes`` passes (default 3), the three controllers in turn
in each. A shared VM has spells in which other load slows everything, the Python side more
than PyBullet's physics: each controller's figures are those of its quietest pass (the
smallest median physics step), and the range of its ratio over all passes is printed with
them.

    python benchmarks/bench_arm.py [--passes N] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
import pybullet
from threadpoolctl import threadpool_limits

from unified_ic.plants.arm_body import wrist_wrench
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import (
    DIVERGENCE_ERROR_M,
    DIVERGENCE_VELOCITY_FACTOR,
    run_scenario,
)


def step_latencies(kind: str, samples: int = 5000) -> dict[str, float]:
    """Median controller-step and physics-step times [us] along a table_press run, up to
    its end or its divergence (the admittance run diverges in the stiff contact)."""
    spec = load_scenario("table_press", [f"controller.kind={kind}", "controller.n=0.5"])
    setup = build_scenario(spec)
    world, controller, motion = setup.world, setup.controller, setup.motion
    world.reset()
    controller.reset()
    control, physics, querying, sensing, dynamics = [], [], [], [], []
    resets: list[bool] = []  # the hybrid's reset samples (impedance -> admittance)
    model = setup.model
    velocity_limit = [DIVERGENCE_VELOCITY_FACTOR * limit for limit in model.settings.velocity_limit]
    for k in range(samples):
        t = k * spec.dt
        q, v = world.read_state()
        reference, measurement = motion(t), world.read_sensor()
        start = time.perf_counter()
        torque = controller.step(t, q, v, reference, measurement)
        control.append(time.perf_counter() - start)
        resets.append(bool(getattr(controller.controller, "switched", False)))
        start = time.perf_counter()
        model.rigid_body_terms(q, v)
        dynamics.append(time.perf_counter() - start)
        # the runner's divergence test, as the runner does it (on lists)
        error = math.dist(controller.last_dynamics.position.tolist(), reference.position[:, 3])
        if (
            not math.isfinite(sum(torque.tolist()))
            or error > DIVERGENCE_ERROR_M
            or any([abs(a) > b for a, b in zip(v.tolist(), velocity_limit, strict=True)])
        ):
            control.pop(), dynamics.pop(), resets.pop()  # this sample has no physics step
            break  # the run diverged (the runner's test): later samples would time garbage
        # world.step() up to the physics step: viscous friction, the surface under the probe
        applied = (torque - world.viscous * world._velocity).tolist()
        world._update_surface()
        pybullet.setJointMotorControlArray(
            world.body, world.arm_indices, pybullet.TORQUE_CONTROL, forces=applied,
            physicsClientId=world.client,
        )  # fmt: skip
        start = time.perf_counter()
        pybullet.stepSimulation(physicsClientId=world.client)
        physics.append(time.perf_counter() - start)
        world._samples += 1
        start = time.perf_counter()
        reaction, orientation = world._query()  # world._read() in two timed parts
        querying.append(time.perf_counter() - start)
        start = time.perf_counter()
        world._sense(wrist_wrench(reaction, orientation, world._tool_weight))
        sensing.append(time.perf_counter() - start)
    world.close()
    row = {
        "samples": float(len(control)),
        "controller_step_us": float(np.median(control)) * 1e6,
        "controller_step_mean_us": float(np.mean(control)) * 1e6,
        "controller_step_p99_us": float(np.percentile(control, 99)) * 1e6,
        "physics_step_us": float(np.median(physics)) * 1e6,
        "sensor_us": float(np.median(sensing)) * 1e6,
        "simulator_queries_us": float(np.median(querying)) * 1e6,
        "pinocchio_calls_us": float(np.median(dynamics)) * 1e6,
    }
    # the per-sample sum against the physics step, sample by sample (median of the ratios)
    ratio = (np.array(control) + np.array(sensing)) / np.array(physics)
    if any(resets):
        row["reset_sample_us"] = float(np.median(np.array(control)[np.array(resets)])) * 1e6
    row["controller_plus_sensor_over_physics"] = float(np.median(ratio))
    # the tail a real 1 kHz loop cares about: the 99th percentile of the controller step
    # against the median physics step
    row["controller_p99_over_physics_median"] = (
        row["controller_step_p99_us"] / row["physics_step_us"]
    )
    # the same with the simulator queries counted as well (they also read the sensor's reaction)
    ratio = (np.array(control) + np.array(sensing) + np.array(querying)) / np.array(physics)
    row["with_simulator_queries_over_physics"] = float(np.median(ratio))
    # what this host allows, whatever the controller: the real-time factor of a sample that
    # only steps and reads the simulator, and of one whose controller is the Pinocchio terms
    # and the sensor alone (a law and a torque mapping that cost nothing)
    floor = np.array(physics) + np.array(querying)
    row["realtime_ceiling_no_controller"] = spec.dt / float(np.median(floor))
    floor += np.array(sensing) + np.array(dynamics)
    row["realtime_ceiling_free_law"] = spec.dt / float(np.median(floor))
    return row


def realtime_factor(kind: str) -> float:
    spec = load_scenario("table_press", [f"controller.kind={kind}", "controller.n=0.5"])
    best = 0.0
    for _ in range(3):
        result = run_scenario(spec)
        best = max(best, float(result.summary["realtime_factor"]))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--passes", type=int, default=3, help="latency passes (default 3)")
    args = parser.parse_args()
    if args.passes < 1:
        parser.error(f"--passes must be at least 1, got {args.passes}")
    kinds = ("impedance", "admittance", "hybrid")
    passes: dict[str, list[dict[str, float]]] = {kind: [] for kind in kinds}
    with threadpool_limits(limits=1, user_api="blas"):
        for _ in range(args.passes):
            for kind in kinds:
                passes[kind].append(step_latencies(kind))
    results: dict[str, dict[str, float]] = {}
    for kind, rows in passes.items():
        ratios = [row["controller_plus_sensor_over_physics"] for row in rows]
        results[kind] = dict(min(rows, key=lambda row: row["physics_step_us"]))  # the quietest
        results[kind]["ratio_lowest_over_passes"] = min(ratios)
        results[kind]["ratio_highest_over_passes"] = max(ratios)
    for kind in ("impedance", "hybrid"):
        results[kind]["table_press_realtime_factor"] = realtime_factor(kind)
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for kind, row in results.items():
        line = (
            f"{kind:>10} ({row['samples']:.0f} samples): controller step "
            f"{row['controller_step_us']:.1f} us (Pinocchio terms "
            f"alone {row['pinocchio_calls_us']:.1f} us), sensor {row['sensor_us']:.1f} us, "
            f"physics step {row['physics_step_us']:.1f} us: (controller + sensor) / physics "
            f"{row['controller_plus_sensor_over_physics']:.2f} (over {args.passes} passes "
            f"{row['ratio_lowest_over_passes']:.2f}-{row['ratio_highest_over_passes']:.2f}); "
            f"controller step's 99th percentile {row['controller_step_p99_us']:.1f} us "
            f"({row['controller_p99_over_physics_median']:.2f} x the median physics step); "
            f"simulator queries "
            f"{row['simulator_queries_us']:.1f} us (with them "
            f"{row['with_simulator_queries_over_physics']:.2f})"
        )
        if "reset_sample_us" in row:
            line += (
                f"; mean controller step {row['controller_step_mean_us']:.1f} us, reset "
                f"samples {row['reset_sample_us']:.1f} us"
            )
        if "table_press_realtime_factor" in row:
            line += f"; table_press {row['table_press_realtime_factor']:.1f}x real time"
        line += (
            f"; real-time ceiling on this host {row['realtime_ceiling_no_controller']:.1f}x "
            f"stepping and reading the simulator alone, {row['realtime_ceiling_free_law']:.1f}x "
            f"with the Pinocchio terms and the sensor (a law that costs nothing)"
        )
        print(line)


if __name__ == "__main__":
    main()
