"""Measured facts of the simulated Panda quoted in the README.

- Pinocchio vs PyBullet mass matrix and gravity at 20 random postures (max relative error);
- one PyBullet step vs pinocchio.aba (friction off);
- the contact stiffness the probe feels (press with known forces, fit) for 300, 3e3, 5e4 N/m,
  and the wrist sensor vs the summed contact force at rest.

    python benchmarks/measure_arm_world.py [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pinocchio as pin
import pybullet

from unified_ic.models import load_robot
from unified_ic.plants import Table
from unified_ic.plants.arm_world import ArmTableWorld
from unified_ic.plants.calibration import measure_probe_stiffness


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    robot = load_robot("panda")
    world = ArmTableWorld(robot, None, friction=False)
    rng = np.random.default_rng(0)
    data = robot.model.createData()
    mass_error = gravity_error = aba_error = 0.0
    for _ in range(20):
        q = robot.lower_limits + (robot.upper_limits - robot.lower_limits) * rng.uniform(size=7)
        bullet_mass = np.array(
            pybullet.calculateMassMatrix(world.body, q.tolist(), physicsClientId=world.client)
        )
        bullet_gravity = np.array(
            pybullet.calculateInverseDynamics(world.body, q.tolist(), [0.0] * 7, [0.0] * 7,
                                              physicsClientId=world.client)
        )  # fmt: skip
        mass = pin.crba(robot.model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(robot.model, data, q)
        mass_error = max(mass_error, np.abs(bullet_mass - mass).max() / np.abs(mass).max())
        gravity_error = max(
            gravity_error, np.abs(bullet_gravity - gravity).max() / np.abs(gravity).max()
        )
        v, torque = rng.normal(size=7), 5.0 * rng.normal(size=7)
        world.reset(q, v)
        world.step(torque)
        expected = pin.aba(robot.model, data, q, v, torque)
        measured = (world.read_state()[1] - v) / world.dt
        aba_error = max(aba_error, np.abs(measured - expected).max() / np.abs(expected).max())
    world.close()
    stiffness = {}
    for k, forces in ((300.0, (1, 2, 4)), (3e3, (2, 5, 10)), (5e4, (5, 10, 20))):
        world = ArmTableWorld(robot, Table(height=0.372, stiffness=k), friction=False)
        result = measure_probe_stiffness(world, forces)
        stiffness[f"{k:g}"] = {
            "measured_N_per_m": result.stiffness,
            "relative_error": result.stiffness / k - 1.0,
            "sensor_minus_contact_max_N": float(np.abs(result.sensor_forces - result.forces).max()),
            "other_contact_links": sorted(world.other_contacts()),
        }
        world.close()
    report = {
        "mass_matrix_max_relative_error": mass_error,
        "gravity_max_relative_error": gravity_error,
        "one_step_vs_aba_max_relative_error": aba_error,
        "probe_stiffness": stiffness,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"mass matrix vs Pinocchio: {mass_error:.1e} relative (20 random postures)")
    print(f"gravity vs Pinocchio:     {gravity_error:.1e} relative")
    print(f"one step vs aba:          {aba_error:.1e} relative")
    for k, row in stiffness.items():
        print(
            f"set {k:>6} N/m: felt {row['measured_N_per_m']:.1f} N/m "
            f"({row['relative_error']:+.3%}), "
            f"sensor - contact {row['sensor_minus_contact_max_N']:.1e} N, "
            f"other links on the table: {', '.join(row['other_contact_links']) or 'none'}"
        )


if __name__ == "__main__":
    main()
