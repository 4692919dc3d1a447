"""The findings on both physics engines, written into docs/engines.md (and docs/engines.json).

For the five shipped arms, on PyBullet and on MuJoCo:

1. ``table_press`` (as shipped: joint friction, the sensor's delay and noise) under
   impedance, admittance, hybrid n = 0.5 and 0.9 and adaptive: each run's verdict, its
   free-motion error and mean contact force; and the same runs without joint friction
   (``robot.friction_scale=0``): do the engines disagree with it and agree without it?
2. admittance's border in the table's stiffness, without joint friction and sensor noise:
   predicted by each engine's own sampled plant (``unified-ic border --scenario table_press
   --engine E --controller admittance``) and simulated (the press approached slowly and held
   for 7 s, the verdict bisected to 3 %, as benchmarks/measure_robots.py does);
3. why the MuJoCo border differs from PyBullet's, measured: the MuJoCo model's border with
   one piece of its contact changed at a time (no added mass; a hard sticking contact;
   PyBullet's implicit spring-damper; PyBullet's with one more sample of sensor delay), and
   MuJoCo with a 1 ms sensor delay, predicted and simulated, against PyBullet with 2 ms;
4. the impact: ``table_press`` without joint friction on both engines, the largest
   difference of their contact forces over the second after the first touch and over the
   contact window, with MuJoCo's table damped by its c and by c + k dt (the damping
   PyBullet's implicit contact shows over a step).

    python benchmarks/measure_engines.py [--robots panda,ur5,...] [--jobs N]
    python benchmarks/measure_engines.py --from-json    # the tables again from docs/engines.json

It takes about 20 minutes on one core. The tables go between the markers
``<!-- measure_engines: begin -->`` and ``<!-- measure_engines: end -->`` of docs/engines.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from _engines_page import ENGINES, KIND_NAMES, LOWEST, write_page

ROOT = Path(__file__).resolve().parents[1]
KINDS = [
    ("impedance", ["controller.kind=impedance"]),
    ("admittance", ["controller.kind=admittance"]),
    ("hybrid n = 0.5", ["controller.kind=hybrid", "controller.n=0.5"]),
    ("hybrid n = 0.9", ["controller.kind=hybrid", "controller.n=0.9"]),
    ("adaptive", ["controller.kind=adaptive"]),
]
assert tuple(kind for kind, _ in KINDS) == KIND_NAMES
QUIET = ["sensor.noise_power=0", "robot.friction_scale=0"]


def _spec(robot: str, engine: str, overrides: list[str]):
    from unified_ic.scenarios.library import load_scenario

    return load_scenario(
        "table_press", [f'robot.name="{robot}"', f"world.engine={engine}", *overrides]
    )


def _run(robot: str, engine: str, overrides: list[str]) -> dict[str, object]:
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    summary = run_scenario(_spec(robot, engine, overrides)).summary
    keep = ("free_steady_state_error_m", "contact_force_mean_N", "contact_force_oscillation_N")
    return {key: summary[key] for key in keep} | {"verdict": verdict(summary)}


def _unstable(spec, stiffness: float) -> bool:
    from unified_ic.scenarios.analysis import held_contact, simulated_contact

    held = dataclasses.replace(held_contact(spec), table_stiffness=stiffness)
    return simulated_contact(held)[1] in ("oscillating", "diverged")


def _simulated_border(spec, predicted: float | None) -> dict[str, object]:
    """The verdict bisected to 3 % between 0.7 and 1.3 times the predicted border; a
    prediction outside the range, or no bracket there: the verdicts at 2e3 and 2e4 N/m."""
    if predicted is None or predicted <= LOWEST:
        return {"simulated": None, "stable_at": {f"{k:g}": not _unstable(spec, k)
                                                 for k in (2e3, 2e4)}}  # fmt: skip
    low, high = 0.7 * predicted, 1.3 * predicted
    if _unstable(spec, low) or not _unstable(spec, high):
        return {"simulated": None, "bracket": "not found at 0.7x / 1.3x"}
    while high / low - 1.0 > 0.03:
        middle = math.sqrt(low * high)
        low, high = (low, middle) if _unstable(spec, middle) else (middle, high)
    return {"simulated": math.sqrt(low * high)}


def _variant(model, change):
    """``model`` with each of its contact's sampled plants changed by ``change``."""

    def contact(*args):
        return change(model.contact(*args))

    return dataclasses.replace(model, contact=contact)


def _implicit(model):
    from unified_ic.analysis.sampled_plants import ImplicitContactPlant

    def contact(inertia, stiffness, damping, friction, normal, constraint):
        return ImplicitContactPlant(inertia, stiffness, damping, normal, constraint)

    return dataclasses.replace(model, contact=contact)


def _first(model) -> float | None:
    return model.borders(LOWEST, 1e7).first_unstable_ke


def _why(model) -> dict[str, float | None]:
    """MuJoCo's predicted border with one piece of its contact changed at a time."""
    implicit = _implicit(model)
    return {
        "mujoco": _first(model),
        "no_added_mass": _first(_variant(model, lambda p: dataclasses.replace(p, added_mass=0.0))),
        "hard_sticking": _first(_variant(model, lambda p: dataclasses.replace(
            p, friction_mass=p.friction_mass * 1e3, friction_damping=p.friction_damping * 1e3))),
        "implicit": _first(implicit),
        "implicit_one_more_sample": _first(
            dataclasses.replace(implicit, delay_samples=model.delay_samples + 1)
        ),
    }  # fmt: skip


def _borders(robot: str) -> dict[str, object]:
    from unified_ic.scenarios.analysis import arm_contact_model

    result: dict[str, object] = {}
    for engine in ENGINES:
        spec = _spec(robot, engine, ["controller.kind=admittance", *QUIET])
        model = arm_contact_model(spec)
        predicted = _first(model)
        result[engine] = {"predicted": predicted, **_simulated_border(spec, predicted)}
        if engine == "mujoco":
            result["why"] = _why(model)
            faster = _spec(robot, engine, ["controller.kind=admittance", *QUIET,
                                           "sensor.delay=0.001"])  # fmt: skip
            early = _first(arm_contact_model(faster, posture=model.posture))
            result["mujoco_1ms"] = {"predicted": early, **_simulated_border(faster, early)}
    return result


def _impact(robot: str) -> dict[str, float]:
    from unified_ic.plants.table import default_damping
    from unified_ic.scenarios.runner import run_scenario

    base = ["robot.friction_scale=0"]
    spec = _spec(robot, "pybullet", base)
    reference = run_scenario(spec).log
    t, force = reference["t"], reference["f_contact_true"][:, 2]
    touch = float(t[np.argmax(force > 0.5)])
    windows = {"impact": (t >= touch - 0.1) & (t <= touch + 1.0),
               "contact": (t >= spec.metrics.contact_window[0])
               & (t <= spec.metrics.contact_window[1])}  # fmt: skip
    c, k = default_damping(spec.table_stiffness), spec.table_stiffness
    result = {"touch_s": touch}
    for name, damping in (("c", c), ("c_plus_k_dt", c + k * spec.dt)):
        log = run_scenario(_spec(robot, "mujoco", [*base, f"world.table.damping={damping}"])).log
        gap = np.abs(log["f_contact_true"][:, 2] - force)
        for window, where in windows.items():
            result[f"{window}_{name}"] = float(gap[where].max())
    return result


def measure(robot: str) -> dict[str, object]:
    runs = {
        engine: {
            friction: {kind: _run(robot, engine, overrides + extra) for kind, overrides in KINDS}
            for friction, extra in (("on", []), ("off", ["robot.friction_scale=0"]))
        }
        for engine in ENGINES
    }
    print(robot, "runs done", file=sys.stderr, flush=True)
    return {"runs": runs, "impact": _impact(robot), "borders": _borders(robot)}


def main() -> None:
    from unified_ic.robots import available_robots

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default=",".join(available_robots()))
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "docs")
    parser.add_argument(
        "--from-json", action="store_true", help="the tables from engines.json, measuring nothing"
    )
    args = parser.parse_args()
    cache = args.out / "engines.json"
    if args.from_json:
        write_page(json.loads(cache.read_text()), args.out / "engines.md")
        return
    robots = args.robots.split(",")
    with ProcessPoolExecutor(args.jobs) as pool:
        results = dict(zip(robots, pool.map(measure, robots), strict=True))
    cache.write_text(json.dumps(results, indent=2) + "\n")
    write_page(results, args.out / "engines.md")


if __name__ == "__main__":
    main()
