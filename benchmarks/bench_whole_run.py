"""The whole ``unified-ic run`` process against a bare PyBullet loop, timed in one run.

Three processes per repetition, each timed from its start to its exit:

- *bare*: a Python process that imports only numpy and pybullet, loads the scenario's derived
  URDF with the same flags and physics parameters, builds the same table (with the contact
  stiffness of the point the probe touches) and replays the run's logged joint torques for
  the same number of 1 kHz steps, reading the joint states each step: what any simulation of
  this scene costs, with no controller, no model, no log, no plots;
- *warm*: ``unified-ic run SCENARIO --quiet`` with the package's cache filled;
- *cold*: the same with an empty cache folder (``UNIFIED_IC_CACHE``), as the first run on a
  fresh install (the kernels compile, the URDF is derived).

It prints warm / bare (issue target <= 2.0) and cold / warm (target <= 1.5), the
``unified-ic --help`` and ``list`` processes against one that only imports numpy, and the
stages of a warm run measured in-process (imports, building the world, the simulation,
saving, the plots; each the quickest of ``--repeat`` runs) as fractions of their sum. With
``--ref REV`` it also runs that revision's warm run (from a temporary git worktree)
alternately with this tree's, and each stage of both. Every process starts in a folder
outside the checkouts, with the tree on PYTHONPATH.
Ratios only: the machines are shared. Run:

    python benchmarks/bench_whole_run.py [SCENARIO] [--repeat 3] [--ref REV] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BARE = r"""
import json, sys
import numpy as np, pybullet as p
scene = json.loads(sys.argv[1])
tau = np.load(scene["log"])["tau"]
client = p.connect(p.DIRECT)
p.setGravity(0, 0, -9.81, physicsClientId=client)
p.setTimeStep(scene["dt"], physicsClientId=client)
p.setPhysicsEngineParameter(solverResidualThreshold=1e-9, contactSlop=0.0,
                            physicsClientId=client)
body = p.loadURDF(scene["urdf"], useFixedBase=True,
                  flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_IGNORE_VISUAL_SHAPES,
                  physicsClientId=client)
names = {p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i
         for i in range(p.getNumJoints(body, physicsClientId=client))}
joints = [names[n] for n in scene["joints"]]
for link in range(-1, len(names)):
    p.changeDynamics(body, link, linearDamping=0, angularDamping=0, jointDamping=0,
                     physicsClientId=client)
p.setJointMotorControlArray(body, joints, p.VELOCITY_CONTROL, forces=[0.0] * len(joints),
                            physicsClientId=client)
for index, angle in zip(joints, scene["home"]):
    p.resetJointState(body, index, angle, 0.0, physicsClientId=client)
half = [0.5 * scene["size"][0], 0.5 * scene["size"][1], 0.5 * scene["thickness"]]
shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
table = p.createMultiBody(0.0, shape, basePosition=[*scene["center"], scene["height"] - half[2]],
                          physicsClientId=client)
p.changeDynamics(table, -1, contactStiffness=scene["stiffness"],
                 contactDamping=scene["damping"], physicsClientId=client)
for torque in tau[: scene["steps"]]:
    p.setJointMotorControlArray(body, joints, p.TORQUE_CONTROL, forces=torque.tolist(),
                                physicsClientId=client)
    p.stepSimulation(physicsClientId=client)
    p.getJointStates(body, joints, physicsClientId=client)
"""


ROOT = Path(__file__).resolve().parents[1]


def timed(command: list[str], tree: Path, cwd: Path, env: dict[str, str] | None = None) -> float:
    """Wall time of a process that imports unified_ic from ``tree``, started in ``cwd`` (a
    folder outside every checkout, so that ``python -m`` takes the package from PYTHONPATH)."""
    environment = {**(os.environ if env is None else env), "PYTHONPATH": str(tree)}
    start = time.perf_counter()
    subprocess.run(command, check=True, env=environment, cwd=cwd, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def stages(scenario: str, out: Path, tree: Path) -> dict[str, float]:
    """One warm run's stages in a fresh process importing unified_ic from ``tree`` [s]."""
    code = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from unified_ic.outputs import json_text
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.plots import plot_run
from unified_ic.scenarios.runner import run_scenario
t1 = time.perf_counter()
spec = load_scenario(sys.argv[1])
setup = build_scenario(spec)
t2 = time.perf_counter()
result = run_scenario(spec, progress=False, setup=setup)
t3 = time.perf_counter()
np.savez_compressed(sys.argv[2] + "/log.npz", **dict(result.log))
open(sys.argv[2] + "/summary.json", "w").write(json_text(result.summary))
t4 = time.perf_counter()
plot_run(result, __import__("pathlib").Path(sys.argv[2]))
t5 = time.perf_counter()
print(json.dumps({"imports": t1 - t0, "build": t2 - t1, "simulation": t3 - t2,
                  "save": t4 - t3, "plots": t5 - t4}))
"""
    result = subprocess.run(
        [sys.executable, "-c", code, scenario, str(out)], check=True, capture_output=True,
        text=True, cwd=out.parent, env={**os.environ, "PYTHONPATH": str(tree)},
    )  # fmt: skip
    return json.loads(result.stdout.splitlines()[-1])


def scene_of(scenario: str, log: Path) -> dict[str, object]:
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.library import load_scenario

    spec = load_scenario(scenario)
    setup = build_scenario(spec)
    world, table = setup.world, setup.world.table
    assert table is not None
    steps = len(np.load(log)["tau"])
    # the surface the probe presses on (its x, y at the end of the run)
    x, y = np.load(log)["x_ee"][-1, :2]
    stiffness, damping, _ = table.properties_at(float(x), float(y))
    return {
        "log": str(log), "dt": world.dt, "urdf": str(world.robot.urdf_path),
        "joints": list(world.settings.arm_joints), "home": list(world.initial_posture),
        "size": list(table.size), "center": list(table.center), "height": table.height,
        "thickness": table.thickness, "stiffness": stiffness, "damping": damping,
        "steps": steps,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="table_press")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--ref", help="also time this revision's warm run, alternately")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    cli = [sys.executable, "-m", "unified_ic", "run", args.scenario, "--quiet"]
    results: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as work, contextlib.ExitStack() as stack:
        folder = Path(work)
        ref = None
        if args.ref:
            ref = folder / "ref"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q",
                            str(ref), args.ref], check=True)  # fmt: skip
            stack.callback(subprocess.run, ["git", "-C", str(ROOT), "worktree", "remove",
                                            "--force", str(ref)], check=False)  # fmt: skip
            timed([*cli, "--out", str(folder / "warmup-ref")], ref, folder)
        timed([*cli, "--out", str(folder / "warmup")], ROOT, folder)  # fills the cache
        scene = json.dumps(scene_of(args.scenario, folder / "warmup" / "log.npz"))
        rows = []
        for index in range(args.repeat):
            env = {**os.environ, "UNIFIED_IC_CACHE": str(folder / f"cache-{index}")}
            row = {
                "bare": timed([sys.executable, "-c", BARE, scene], ROOT, folder),
                "warm": timed([*cli, "--out", str(folder / f"warm-{index}")], ROOT, folder),
                "cold": timed([*cli, "--out", str(folder / f"cold-{index}")], ROOT, folder,
                              env),
                "python": timed([sys.executable, "-c", "import numpy"], ROOT, folder),
                "help": timed([sys.executable, "-m", "unified_ic", "--help"], ROOT, folder),
                "list": timed([sys.executable, "-m", "unified_ic", "list"], ROOT, folder),
            }  # fmt: skip
            if ref is not None:
                row["ref"] = timed([*cli, "--out", str(folder / f"ref-{index}")], ref, folder)
            rows.append(row)
        # each stage's quickest of --repeat runs (the trees alternately)
        trees = {"current": ROOT, **({"ref": ref} if ref is not None else {})}
        best: dict[str, dict[str, float]] = {}
        for index in range(args.repeat):
            for name, tree in trees.items():
                out = folder / f"stages-{name}-{index}"
                out.mkdir()
                for stage, value in stages(args.scenario, out, tree).items():
                    best.setdefault(name, {})[stage] = min(
                        value, best.get(name, {}).get(stage, value)
                    )
        parts = best["current"]
        if ref is not None:
            results["stage_over_ref"] = {k: parts[k] / best["ref"][k] for k in parts}
    ratios = {
        "run_over_bare": [row["warm"] / row["bare"] for row in rows],
        "first_over_second": [row["cold"] / row["warm"] for row in rows],
        "help_over_python_numpy": [row["help"] / row["python"] for row in rows],
        "list_over_python_numpy": [row["list"] / row["python"] for row in rows],
    }
    if args.ref:
        ratios[f"run_over_{args.ref}"] = [row["warm"] / row["ref"] for row in rows]
    total = sum(parts.values())
    results.update(ratios=ratios, stage_fractions={k: v / total for k, v in parts.items()})
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for name, values in ratios.items():
        print(f"{name:>24}: " + ", ".join(f"{v:.2f}" for v in values))
    print("stages of a warm run, each its quickest (fractions of their sum): " + ", ".join(
        f"{name} {value:.2f}" for name, value in results["stage_fractions"].items()))  # type: ignore[union-attr]  # fmt: skip
    if "stage_over_ref" in results:
        print(f"each stage against {args.ref}'s (quickest of each): " + ", ".join(
            f"{name} {value:.2f}" for name, value in results["stage_over_ref"].items()))  # type: ignore[union-attr]  # fmt: skip


if __name__ == "__main__":
    main()
