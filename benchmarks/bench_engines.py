"""The MuJoCo world's step against PyBullet's ArmTableWorld on the same scene, and whole runs.

1. The world step, in one process, alternated: both worlds hold the same scene (the Panda
   pressing its probe with 10 N on a 5e4 N/m table at 1 kHz, the joint friction on, the
   wrist sensor with a 2 ms delay and noise), each in turn steps ``--steps`` times per round
   (``--rounds`` rounds). A step is what the runner calls per sample: ``step`` (the torque
   with viscous friction, the surface under the probe, the physics, the state, the wrist
   sensor), ``read_state``, ``read_sensor`` and ``table_contact``. Two scenes: a uniform
   table, and one with a patch under the probe (looked up before every step). The median
   over rounds of each engine's time per step, and their ratio (issue 27's target: MuJoCo /
   PyBullet <= 0.5), with the range of the per-round ratios; the engines' bare loops (torque
   in, step, state out) beside them.
2. The whole command, alternated: ``unified-ic run table_press --engine mujoco`` and
   ``unified-ic run table_press`` (``--quiet``, into a temporary folder) ``--runs`` times
   each: the median wall time of each and their ratio (target <= 0.8), and where it goes:
   the simulation loop's wall time (the summary's ``wall_time_s``: the controller's samples
   and the world's steps) and the rest of the process (imports, the build, the plots and
   the files), the same work on both engines but for the world's build.
3. A 16-point sweep, alternated: ``unified-ic sweep table_press --grid
   controller.n=lin:0.1:0.85:16 --jobs 2`` with ``--engine mujoco`` and without ``--runs``
   times each: the median process wall time and its points' (from the first dispatch to the
   last result), and the ratios.

    python benchmarks/bench_engines.py [--steps N] [--rounds N] [--runs N] [--sweeps N]
        [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

from unified_ic.models import load_robot
from unified_ic.plants import SurfacePatch, Table, WrenchSensor
from unified_ic.plants._pybullet import pybullet
from unified_ic.plants.arm_world import ArmTableWorld
from unified_ic.plants.mujoco_world import MujocoArmWorld

#: The table top 3 mm below the Panda's probe at home (its centre hangs at z = 0.390 m).
TABLE_HEIGHT = 0.372


def scene(robot, patched: bool) -> Table:
    x, y, _ = robot.frame_pose(robot.home).translation
    patches = (SurfacePatch("pad", (float(x), float(y)), (0.1, 0.1), 2e4),) if patched else ()
    return Table(height=TABLE_HEIGHT, stiffness=5e4, patches=patches)


def pressing(robot, world):
    """The world settled into contact, and the constant torque that presses 10 N."""
    q, v = world.read_state()
    dynamics = robot.compute(q, v)
    torque = dynamics.gravity + dynamics.jacobian.T @ np.array([0.0, 0.0, -10.0, 0, 0, 0])
    for _ in range(500):
        world.step(torque)
    return torque


def per_sample(world, torque, steps: int) -> float:
    """Seconds per sample of the runner's calls on ``world``."""
    start = time.perf_counter()
    for _ in range(steps):
        world.step(torque)
        world.read_state()
        world.read_sensor()
        world.table_contact()
    return (time.perf_counter() - start) / steps


def bare_bullet(world: ArmTableWorld, torque, steps: int) -> float:
    body, client, joints, forces = world.body, world.client, world.arm_indices, torque.tolist()
    start = time.perf_counter()
    for _ in range(steps):
        pybullet.setJointMotorControlArray(
            body, joints, pybullet.TORQUE_CONTROL, forces=forces, physicsClientId=client
        )
        pybullet.stepSimulation(physicsClientId=client)
        states = pybullet.getJointStates(body, joints, physicsClientId=client)
        np.array([s[0] for s in states]), np.array([s[1] for s in states])
    return (time.perf_counter() - start) / steps


def bare_mujoco(world: MujocoArmWorld, torque, steps: int) -> float:
    model, data = world.model, world.data
    start = time.perf_counter()
    for _ in range(steps):
        data.qfrc_applied[:] = torque
        mujoco.mj_step(model, data)
        data.qpos.copy(), data.qvel.copy()
    return (time.perf_counter() - start) / steps


def world_steps(robot, patched: bool, steps: int, rounds: int) -> dict[str, object]:
    sensor = {"delay": 2e-3, "noise_power": 1e-4, "seed": 0}
    table = scene(robot, patched)
    bullet = ArmTableWorld(robot, table, sensor=WrenchSensor(1e-3, 6, **sensor))
    mine = MujocoArmWorld(robot, table, sensor=WrenchSensor(1e-3, 6, **sensor))
    torque_bullet, torque_mujoco = pressing(robot, bullet), pressing(robot, mine)
    times: dict[str, list[float]] = {"pybullet": [], "mujoco": [], "bare_pb": [], "bare_mj": []}
    for _ in range(rounds):  # alternated: the same load on both
        times["pybullet"].append(per_sample(bullet, torque_bullet, steps))
        times["mujoco"].append(per_sample(mine, torque_mujoco, steps))
        times["bare_pb"].append(bare_bullet(bullet, torque_bullet, steps))
        times["bare_mj"].append(bare_mujoco(mine, torque_mujoco, steps))
    ratios = np.array(times["mujoco"]) / np.array(times["pybullet"])
    row = {name: float(np.median(values)) * 1e6 for name, values in times.items()}
    force_bullet, force_mujoco = bullet.table_contact()[0][2], mine.table_contact()[0][2]
    bullet.close()
    return {
        "scene": "table with a patch under the probe" if patched else "uniform table",
        "pybullet_us": row["pybullet"], "mujoco_us": row["mujoco"],
        "ratio": row["mujoco"] / row["pybullet"],
        "ratio_range": [float(ratios.min()), float(ratios.max())],
        "bare_pybullet_us": row["bare_pb"], "bare_mujoco_us": row["bare_mj"],
        "contact_force_N": [float(force_bullet), float(force_mujoco)],
    }  # fmt: skip


def whole_runs(runs: int) -> dict[str, object]:
    walls: dict[str, list[float]] = {"pybullet": [], "mujoco": []}
    loops: dict[str, list[float]] = {"pybullet": [], "mujoco": []}
    with tempfile.TemporaryDirectory() as folder:
        for index in range(runs):
            for engine in ("mujoco", "pybullet"):
                out = os.path.join(folder, f"{engine}-{index}")
                command = [sys.executable, "-m", "unified_ic", "run", "table_press", "--quiet",
                           "--engine", engine, "--out", out]  # fmt: skip
                start = time.perf_counter()
                subprocess.run(command, check=True, capture_output=True)
                walls[engine].append(time.perf_counter() - start)
                with open(os.path.join(out, "summary.json")) as stream:
                    loops[engine].append(json.load(stream)["wall_time_s"])
    medians = {engine: float(np.median(values)) for engine, values in walls.items()}
    loop = {engine: float(np.median(values)) for engine, values in loops.items()}
    rest = {e: float(np.median(np.subtract(walls[e], loops[e]))) for e in walls}
    pairs = np.array(walls["mujoco"]) / np.array(walls["pybullet"])  # each run's pair
    return {
        "pybullet_s": medians["pybullet"], "mujoco_s": medians["mujoco"],
        "ratio": medians["mujoco"] / medians["pybullet"], "runs": runs,
        "ratio_range": [float(pairs.min()), float(pairs.max())], "walls_s": walls,
        "loop_s": loop, "rest_s": rest, "loop_ratio": loop["mujoco"] / loop["pybullet"],
    }  # fmt: skip


def sweeps(runs: int, points: int = 16) -> dict[str, object]:
    """``runs`` alternated pairs of the ``points``-point sweep on each engine."""
    walls: dict[str, list[float]] = {"pybullet": [], "mujoco": []}
    phases: dict[str, list[float]] = {"pybullet": [], "mujoco": []}
    with tempfile.TemporaryDirectory() as folder:
        for index in range(runs):
            for engine in ("mujoco", "pybullet"):
                command = [sys.executable, "-m", "unified_ic", "sweep", "table_press", "--quiet",
                           "--json", "--grid", f"controller.n=lin:0.1:0.85:{points}",
                           "--jobs", "2", "--engine", engine,
                           "--out", os.path.join(folder, f"{engine}-{index}")]  # fmt: skip
                start = time.perf_counter()
                done = subprocess.run(command, check=True, capture_output=True, text=True)
                walls[engine].append(time.perf_counter() - start)
                phases[engine].append(json.loads(done.stdout)["wall_time_s"])
    wall = {engine: float(np.median(values)) for engine, values in walls.items()}
    phase = {engine: float(np.median(values)) for engine, values in phases.items()}
    return {
        "points": points, "runs": runs, "wall_s": wall, "points_s": phase,
        "ratio": wall["mujoco"] / wall["pybullet"],
        "points_ratio": phase["mujoco"] / phase["pybullet"], "walls_s": walls,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per round (2000)")
    parser.add_argument("--rounds", type=int, default=7, help="alternated rounds (7)")
    parser.add_argument("--runs", type=int, default=3, help="whole runs of each engine (3)")
    parser.add_argument("--sweeps", type=int, default=2, help="16-point sweeps of each (2)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    robot = load_robot("panda")
    steps = [world_steps(robot, patched, args.steps, args.rounds) for patched in (False, True)]
    result = {
        "world_step": steps,
        "whole_run": whole_runs(args.runs) if args.runs else None,
        "sweep": sweeps(args.sweeps) if args.sweeps else None,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for row in steps:
        low, high = row["ratio_range"]  # type: ignore[misc]
        print(
            f"{row['scene']}: MuJoCo world {row['mujoco_us']:.1f} us/sample, PyBullet "
            f"{row['pybullet_us']:.1f} us/sample: ratio {row['ratio']:.2f} (rounds "
            f"{low:.2f}-{high:.2f}); bare loops {row['bare_mujoco_us']:.1f} and "
            f"{row['bare_pybullet_us']:.1f} us"
        )
    run = result["whole_run"]
    if run is not None:
        print(
            f"unified-ic run table_press: --engine mujoco {run['mujoco_s']:.2f} s, pybullet "
            f"{run['pybullet_s']:.2f} s (median of {run['runs']}): ratio {run['ratio']:.2f} "
            f"(pairs {run['ratio_range'][0]:.2f}-{run['ratio_range'][1]:.2f}); its loop "
            f"{run['loop_s']['mujoco']:.2f} s and {run['loop_s']['pybullet']:.2f} s (ratio "
            f"{run['loop_ratio']:.2f}), the rest {run['rest_s']['mujoco']:.2f} s and "
            f"{run['rest_s']['pybullet']:.2f} s"
        )
    sweep = result["sweep"]
    if sweep is not None:
        print(
            f"16-point sweep --jobs 2: --engine mujoco {sweep['wall_s']['mujoco']:.1f} s, "
            f"pybullet {sweep['wall_s']['pybullet']:.1f} s: ratio {sweep['ratio']:.2f}; its "
            f"points {sweep['points_s']['mujoco']:.1f} s and {sweep['points_s']['pybullet']:.1f}"
            f" s: ratio {sweep['points_ratio']:.2f}"
        )


if __name__ == "__main__":
    main()
