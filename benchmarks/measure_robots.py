"""Every robot of robots/ measured the same way, written to docs/robots.md and robots.json.

Per robot:

1. the simulated arm against the controller's model: PyBullet's mass matrix, gravity torques
   and one step against Pinocchio's (``model_agreement``, 20 postures within 0.5 rad of home);
2. the stiffness the probe feels on a 5e4 and a 3e3 N/m table (``felt_stiffness``);
3. ``table_press`` under every controller (``unified-ic compare table_press --robot NAME``):
   the verdict, the free-motion error and the contact-force oscillation; and the paper's
   findings checked on them (admittance unstable in the stiff table, impedance the largest
   free-motion error, the hybrids between, n = 0.9 below impedance);
4. admittance's border in the table's stiffness: predicted by the linearized arm in contact
   (``unified-ic border --scenario table_press --robot NAME --controller admittance``) and
   found in simulation, both without joint friction and without sensor noise (the scenario's
   press approached slowly and held, the verdict bisected to 3 %; as
   benchmarks/measure_arm_borders.py does for the Panda), on the scenario's table (lateral
   friction 0.5: the linear model takes the contact point as sticking) and on a frictionless
   one.

    python benchmarks/measure_robots.py [--robots panda,ur5,...] [--jobs N] [--out FOLDER]
    python benchmarks/measure_robots.py --from-json    # the page again from docs/robots.json

The page (benchmarks/robots_page.py) also shows the arms the project does not ship, from
docs/robots_new_arms.json (benchmarks/measure_new_arms.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from robots_page import KINDS, LOWEST, markdown

ROOT = Path(__file__).resolve().parents[1]
QUIET = ["sensor.noise_power=0", "robot.friction_scale=0"]


def _run(robot: str, overrides: list[str]) -> dict[str, object]:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    summary = run_scenario(
        load_scenario("table_press", [f'robot.name="{robot}"', *overrides])
    ).summary
    return summary | {"verdict": verdict(summary)}


def _unstable(spec, stiffness: float) -> bool:
    from unified_ic.scenarios.analysis import held_contact, simulated_contact

    held = dataclasses.replace(held_contact(spec), table_stiffness=stiffness)
    return simulated_contact(held)[1] in ("oscillating", "diverged")


def _border(robot: str, table_friction: float) -> dict[str, object]:
    """Admittance's predicted and simulated border without joint friction and noise."""
    from unified_ic.scenarios.analysis import arm_contact_model
    from unified_ic.scenarios.library import load_scenario

    spec = load_scenario(
        "table_press",
        [f'robot.name="{robot}"', "controller.kind=admittance", *QUIET,
         f"world.table.lateral_friction={table_friction}"],
    )  # fmt: skip
    model = arm_contact_model(spec)
    predicted = model.borders(LOWEST, 1e7).first_unstable_ke
    if predicted is None:  # stable to 1e7 N/m: is the simulation, on the scenario's table?
        verdicts = {f"{k:g}": not _unstable(spec, k) for k in (spec.table_stiffness,)}
        return {"predicted": None, "simulated": None, "simulated_stable_at": verdicts}
    if predicted <= LOWEST:  # unstable at every stiffness: is the simulation?
        verdicts = {f"{k:g}": not _unstable(spec, k) for k in (3e2, 2e3)}
        return {
            "predicted": predicted, "simulated": None,
            "radius_at_lowest": model.spectral_radius(LOWEST),
            "predicted_frequency_Hz": _unstable_frequency(model, 2e3),
            "simulated_stable_at": verdicts, "tangential_at_2000": _tangential(spec, 2e3),
        }  # fmt: skip
    low, high = 0.7 * predicted, 1.3 * predicted
    if _unstable(spec, low) or not _unstable(spec, high):
        return {"predicted": predicted, "simulated": None, "bracket": "not found at 0.7x / 1.3x"}
    while high / low - 1.0 > 0.03:
        middle = math.sqrt(low * high)
        low, high = (low, middle) if _unstable(spec, middle) else (middle, high)
    simulated = math.sqrt(low * high)
    return {"predicted": predicted, "simulated": simulated, "error": predicted / simulated - 1}


def _unstable_frequency(model, stiffness: float) -> float:
    """The frequency [Hz] of the admittance loop's largest eigenvalue at ``stiffness``."""
    import numpy as np

    values = np.linalg.eigvals(model.system(stiffness).admittance_step)
    value = values[np.argmax(np.abs(values))]
    return float(abs(np.angle(value)) / (2 * np.pi * model.spec.dt))


def _tangential(spec, stiffness: float) -> dict[str, float]:
    """Of the held press at ``stiffness``: the largest tangential contact force over the
    friction cone's limit (mu times the mean normal force), the peak to peak of the probe's
    tangential motion [m] and its strongest frequency [Hz]."""
    import numpy as np

    from unified_ic.scenarios.analysis import held_contact
    from unified_ic.scenarios.runner import run_scenario

    held = dataclasses.replace(held_contact(spec), table_stiffness=stiffness)
    log = run_scenario(held).log
    window = log["t"] > held.metrics.contact_window[0]
    force, x = log["f_contact_true"][window], log["x_ee"][window, 0]
    x = x - x.mean()
    spectrum = np.abs(np.fft.rfft(x))[1:]
    frequencies = np.fft.rfftfreq(len(x), spec.dt)[1:]
    return {
        "tangential_over_cone": float(
            np.hypot(force[:, 0], force[:, 1]).max() / (spec.table_friction * force[:, 2].mean())
        ),
        "tangential_ptp_m": float(np.ptp(x)),
        "frequency_Hz": float(frequencies[np.argmax(spectrum)]),
    }


def _physics(robot: str) -> dict[str, object]:
    from unified_ic.models import load_robot
    from unified_ic.plants.agreement import felt_stiffness, model_agreement

    model = load_robot(robot)
    agreement = dataclasses.asdict(model_agreement(model))
    felt = {}
    for stiffness, forces in ((5e4, (5.0, 10.0, 20.0)), (3e3, (2.0, 5.0, 10.0))):
        result = felt_stiffness(model, stiffness, forces)
        felt[f"{stiffness:g}"] = result.stiffness / stiffness - 1.0
    return {
        "dof": model.nv, "pinocchio_nq": model.model.nq,
        "home_probe_m": [round(float(v), 4) for v in model.frame_pose(model.home).translation],
        "home_task_mass_kg": model.home_task_mass, "agreement": agreement,
        "felt_stiffness_relative_error": felt,
    }  # fmt: skip


def _findings(runs: dict[str, dict[str, object]]) -> dict[str, bool]:
    def error(name: str) -> float:
        value = runs[name]["free_steady_state_error_m"]
        return float(value) if isinstance(value, float) else math.nan

    hybrids = [name for name in runs if name.startswith("hybrid")]
    return {
        "admittance unstable in the stiff table": runs["admittance"]["verdict"] != "stable",
        "impedance stable": runs["impedance"]["verdict"] == "stable",
        "hybrids stable": all(runs[name]["verdict"] == "stable" for name in hybrids),
        "impedance the largest free-motion error": all(
            error("impedance") >= error(name) for name in runs if name != "impedance"
        ),
        "hybrids between admittance and impedance": all(
            error("admittance") <= error(name) <= error("impedance") for name in hybrids
        ),
        "n = 0.9 below impedance": error("hybrid n = 0.9") < error("impedance"),
    }


def measure(robot: str) -> dict[str, object]:
    runs = {kind: _run(robot, overrides) for kind, overrides in KINDS}
    # the runs not stable with joint friction, again without it (is the friction the cause?)
    frictionless = {
        kind: _run(robot, [*overrides, "robot.friction_scale=0"])["verdict"]
        for kind, overrides in KINDS
        if kind != "admittance" and runs[kind]["verdict"] != "stable"
    }
    keep = ("verdict", "free_steady_state_error_m", "contact_force_mean_N",
            "contact_force_oscillation_N", "other_contacts", "saturated_fraction")  # fmt: skip
    return {
        "physics": _physics(robot),
        "runs": {kind: {k: s[k] for k in keep} for kind, s in runs.items()},
        "findings": _findings(runs),
        "not_stable_rerun_without_joint_friction": frictionless,
        "border": _border(robot, 0.5),
        "border_frictionless_table": _border(robot, 0.0),
    }


def main() -> None:
    from unified_ic.robots import available_robots

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default=",".join(available_robots()))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "docs")
    parser.add_argument(
        "--from-json", action="store_true", help="the page from robots.json, measuring nothing"
    )
    args = parser.parse_args()
    new_arms_path = args.out / "robots_new_arms.json"  # benchmarks/measure_new_arms.py's
    new_arms = json.loads(new_arms_path.read_text()) if new_arms_path.is_file() else None
    if args.from_json:
        results = json.loads((args.out / "robots.json").read_text())
        (args.out / "robots.md").write_text(markdown(results, new_arms))
        return
    robots = args.robots.split(",")
    with ProcessPoolExecutor(args.jobs) as pool:
        results = dict(zip(robots, pool.map(measure, robots), strict=True))
    for name, row in results.items():
        borders = [row["border"], row["border_frictionless_table"]]
        print(name, json.dumps(row["findings"]), json.dumps(borders), file=sys.stderr)
    (args.out / "robots.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "robots.md").write_text(markdown(results, new_arms))


if __name__ == "__main__":
    main()
