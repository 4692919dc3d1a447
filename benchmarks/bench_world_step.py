"""Cost of ArmTableWorld's step against a bare PyBullet loop on the same scene.

Both loops run the Panda pressing its probe on a stiff table (one contact point) at 1 kHz
with the same constant joint torques: the bare loop sets torques, steps and reads the joint
states; the wrapper steps (torques with viscous friction, surface update, physics, joint
states, wrist sensor with tare and sensor model) and reads state and sensor. Run:

    python benchmarks/bench_world_step.py [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pybullet

from unified_ic.models import load_robot
from unified_ic.plants import Table, WrenchSensor
from unified_ic.plants.arm_world import ArmTableWorld

STEPS = 3000


def pressing_torque(robot, world) -> np.ndarray:
    q, v = world.read_state()
    dynamics = robot.compute(q, v)
    push = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    return dynamics.gravity + dynamics.jacobian.T @ push


def make_world(robot, sensor: bool) -> ArmTableWorld:
    model = WrenchSensor(1e-3, 6, delay=2e-3, noise_power=1e-4, seed=0) if sensor else None
    world = ArmTableWorld(robot, Table(height=0.372), sensor=model)
    torque = pressing_torque(robot, world)
    for _ in range(500):  # settle into contact
        world.step(torque)
    return world


def time_wrapper(world: ArmTableWorld, torque: np.ndarray) -> float:
    start = time.perf_counter()
    for _ in range(STEPS):
        world.step(torque)
        world.read_state()
        world.read_sensor()
    return (time.perf_counter() - start) / STEPS


def time_bare(world: ArmTableWorld, torque: np.ndarray) -> float:
    body, client, joints = world.body, world.client, world.arm_indices
    forces = torque.tolist()
    start = time.perf_counter()
    for _ in range(STEPS):
        pybullet.setJointMotorControlArray(
            body, joints, pybullet.TORQUE_CONTROL, forces=forces, physicsClientId=client
        )
        pybullet.stepSimulation(physicsClientId=client)
        states = pybullet.getJointStates(body, joints, physicsClientId=client)
        np.array([s[0] for s in states]), np.array([s[1] for s in states])
    return (time.perf_counter() - start) / STEPS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    robot = load_robot("panda")
    results = {}
    for label, sensor in (("ideal sensor", False), ("delay + noise sensor", True)):
        world = make_world(robot, sensor)
        torque = pressing_torque(robot, world)
        bare, wrapped = float("inf"), float("inf")
        for _ in range(5):  # alternate, keep the best of each: robust to other load
            bare = min(bare, time_bare(world, torque))
            wrapped = min(wrapped, time_wrapper(world, torque))
        contacts = len(
            pybullet.getContactPoints(world.body, world.table_body, physicsClientId=world.client)
        )
        results[label] = {
            "bare_step_us": bare * 1e6,
            "world_step_us": wrapped * 1e6,
            "overhead": wrapped / bare - 1.0,
            "contact_points": contacts,
        }
        world.close()
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for label, row in results.items():
            print(
                f"{label}: bare PyBullet {row['bare_step_us']:.1f} us/step, ArmTableWorld "
                f"{row['world_step_us']:.1f} us/step, overhead {row['overhead']:+.0%} "
                f"({row['contact_points']} contact point)"
            )


if __name__ == "__main__":
    main()
