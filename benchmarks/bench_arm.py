"""Speed of the arm stack: the controller's sample against the world's step, and whole runs.

- the controller's sample (``ArmController.sample``: Pinocchio dynamics, the sensor monitor,
  the law, the torque mapping, the limits), median over the samples of a table_press run,
  for impedance, admittance and hybrid (n = 0.5), against the world's step that it drives
  (``ArmTableWorld.step``: friction, the surface under the probe, PyBullet's step, the
  state, contact and sensor reads), in the same process; for the hybrid also the mean and
  the median of its switch samples (the real-time factor sees the mean), and the 99th
  percentile of the sample (a real 1 kHz loop cares about its tail) against the median world
  step;
- the Pinocchio terms of the controller's model alone (``RobotModel.rigid_body_terms``:
  kinematics, Jacobian, J-dot v, C v + g, M^-1) at the same states: the part of the
  controller's sample that a faster law cannot remove;
- whole table_press runs on one core: the real-time factor (simulated / wall time), best
  of 3;
- the real-time ceiling of the host, from the same samples: ``dt`` over the median world
  step alone (no controller), and with the Pinocchio terms added (a controller whose law and
  torque mapping cost nothing).

Only public calls are timed. The latencies are measured in ``--passes`` passes (default 3),
the three controllers in turn in each. A shared VM has spells in which other load slows
everything: each controller's figures are those of its quietest pass (the smallest median
world step), and the range of its ratio over all passes is printed with them.

    python benchmarks/bench_arm.py [--passes N] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from threadpoolctl import threadpool_limits

from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import (
    DIVERGENCE_ERROR_M,
    DIVERGENCE_VELOCITY_FACTOR,
    run_scenario,
)


def _timed(function, *args):
    """``function(*args)`` and its wall time [s]."""
    start = time.perf_counter()
    result = function(*args)
    return result, time.perf_counter() - start


def step_latencies(kind: str, samples: int = 5000) -> dict[str, float]:
    """Median controller-sample and world-step times [us] along a table_press run, up to
    its end or its divergence (the admittance run diverges in the stiff contact)."""
    spec = load_scenario("table_press", [f"controller.kind={kind}", "controller.n=0.5"])
    setup = build_scenario(spec)
    world, controller, motion, model = setup.world, setup.controller, setup.motion, setup.model
    world.reset()
    controller.reset()
    control, stepping, dynamics, switches = [], [], [], []
    limit = [DIVERGENCE_VELOCITY_FACTOR * value for value in model.settings.velocity_limit]
    for k in range(samples):
        t = k * spec.dt
        q, v = world.read_state()
        reference, measurement = motion(t), world.read_sensor()
        sample, seconds = _timed(controller.sample, t, q, v, reference, measurement)
        _, terms = _timed(model.rigid_body_terms, q, v)
        # the runner's divergence test, as the runner does it (on lists)
        error = math.dist(sample.dynamics.position.tolist(), reference.position[:, 3])
        if (
            not math.isfinite(sum(sample.torque.tolist()))
            or error > DIVERGENCE_ERROR_M
            or any([abs(a) > b for a, b in zip(v.tolist(), limit, strict=True)])
        ):
            break  # the run diverged: later samples would time garbage
        control.append(seconds)
        dynamics.append(terms)
        switches.append(sample.switched)
        stepping.append(_timed(world.step, sample.torque)[1])
    world.close()
    control_us, world_us = np.array(control) * 1e6, np.array(stepping) * 1e6
    row = {
        "samples": float(len(control)),
        "controller_step_us": float(np.median(control_us)),
        "controller_step_mean_us": float(np.mean(control_us)),
        "controller_step_p99_us": float(np.percentile(control_us, 99)),
        "world_step_us": float(np.median(world_us)),
        "pinocchio_calls_us": float(np.median(dynamics)) * 1e6,
        # the per-sample ratio, sample by sample (median of the ratios)
        "controller_over_world_step": float(np.median(control_us / world_us)),
    }
    if any(switches):
        row["switch_sample_us"] = float(np.median(control_us[np.array(switches)]))
    row["controller_p99_over_world_median"] = row["controller_step_p99_us"] / row["world_step_us"]
    # what this host allows, whatever the controller: the real-time factor of a sample that
    # only steps the world, and of one whose controller is the Pinocchio terms alone
    row["realtime_ceiling_no_controller"] = spec.dt / float(np.median(stepping))
    floor = np.array(stepping) + np.array(dynamics)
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
        ratios = [row["controller_over_world_step"] for row in rows]
        results[kind] = dict(min(rows, key=lambda row: row["world_step_us"]))  # the quietest
        results[kind]["ratio_lowest_over_passes"] = min(ratios)
        results[kind]["ratio_highest_over_passes"] = max(ratios)
    for kind in ("impedance", "hybrid"):
        results[kind]["table_press_realtime_factor"] = realtime_factor(kind)
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for kind, row in results.items():
        line = (
            f"{kind:>10} ({row['samples']:.0f} samples): controller sample "
            f"{row['controller_step_us']:.1f} us (Pinocchio terms alone "
            f"{row['pinocchio_calls_us']:.1f} us), world step {row['world_step_us']:.1f} us: "
            f"controller / world {row['controller_over_world_step']:.2f} (over {args.passes} "
            f"passes {row['ratio_lowest_over_passes']:.2f}-{row['ratio_highest_over_passes']:.2f});"
            f" its 99th percentile {row['controller_step_p99_us']:.1f} us "
            f"({row['controller_p99_over_world_median']:.2f} x the median world step)"
        )
        if "switch_sample_us" in row:
            line += (
                f"; mean sample {row['controller_step_mean_us']:.1f} us, switch samples "
                f"{row['switch_sample_us']:.1f} us"
            )
        if "table_press_realtime_factor" in row:
            line += f"; table_press {row['table_press_realtime_factor']:.1f}x real time"
        line += (
            f"; real-time ceiling on this host {row['realtime_ceiling_no_controller']:.1f}x "
            f"stepping the world alone, {row['realtime_ceiling_free_law']:.1f}x with the "
            "Pinocchio terms (a law that costs nothing)"
        )
        print(line)


if __name__ == "__main__":
    main()
