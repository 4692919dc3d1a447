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
   benchmarks/measure_arm_borders.py does for the Panda).

    python benchmarks/measure_robots.py [--robots panda,ur5,...] [--jobs N]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KINDS = [
    ("impedance", ["controller.kind=impedance"]),
    ("admittance", ["controller.kind=admittance"]),
    *[(f"hybrid n = {n:g}", ["controller.kind=hybrid", f"controller.n={n}"])
      for n in (0.2, 0.5, 0.65, 0.9)],
    ("adaptive", ["controller.kind=adaptive"]),
]  # fmt: skip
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


def _border(robot: str) -> dict[str, object]:
    """Admittance's predicted and simulated border without friction and noise."""
    from unified_ic.scenarios.analysis import arm_contact_model
    from unified_ic.scenarios.library import load_scenario

    spec = load_scenario(
        "table_press", [f'robot.name="{robot}"', "controller.kind=admittance", *QUIET]
    )
    predicted = arm_contact_model(spec).borders(1e2, 1e7).first_unstable_ke
    if predicted is None:
        return {"predicted": None, "simulated": None}
    low, high = 0.7 * predicted, 1.3 * predicted
    if _unstable(spec, low) or not _unstable(spec, high):
        return {"predicted": predicted, "simulated": None, "bracket": "not found at 0.7x / 1.3x"}
    while high / low - 1.0 > 0.03:
        middle = math.sqrt(low * high)
        low, high = (low, middle) if _unstable(spec, middle) else (middle, high)
    simulated = math.sqrt(low * high)
    return {"predicted": predicted, "simulated": simulated, "error": predicted / simulated - 1}


def _physics(robot: str) -> dict[str, object]:
    from unified_ic.plants.agreement import felt_stiffness, model_agreement
    from unified_ic.robots import load_robot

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


def _cell(value: object, scale: float = 1.0) -> str:
    return "n/a" if not isinstance(value, float) else f"{value * scale:.3g}"


def markdown(results: dict[str, dict[str, object]]) -> str:
    lines = [
        "# Robots",
        "",
        "Every robot of `robots/` measured the same way by `python benchmarks/measure_robots.py`"
        " (which wrote this page and `docs/robots.json`). How to add a robot:"
        " [extending.md](extending.md).",
        "",
        "## The simulated arm against the controller's model",
        "",
        "Largest relative errors of PyBullet against Pinocchio at 20 postures within 0.5 rad of"
        " home (both load the same derived URDF), and of the stiffness the probe feels on a"
        " table against the one set.",
        "",
        "| robot | joints (Pinocchio nq) | probe at home [m] | task mass at home [kg] |"
        " mass matrix | gravity | one step vs ABA | felt 5e4 N/m | felt 3e3 N/m |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in results.items():
        p = row["physics"]
        a, felt = p["agreement"], p["felt_stiffness_relative_error"]
        lines.append(
            f"| {name} | {p['dof']} ({p['pinocchio_nq']}) | {p['home_probe_m']} |"
            f" {p['home_task_mass_kg']:.3g} | {a['mass_matrix']:.1e} | {a['gravity']:.1e} |"
            f" {a['one_step']:.1e} | {felt['50000']:+.1e} | {felt['3000']:+.1e} |"
        )
    lines += [
        "",
        "## table_press on every robot",
        "",
        "`unified-ic compare table_press --robot NAME` (delta = 20 ms, 2 ms force delay, joint"
        " friction, the table 9 cm below the probe centre at home). Each cell: verdict,"
        " free-motion error [mm], contact-force oscillation [N].",
        "",
        "| robot | " + " | ".join(kind for kind, _ in KINDS) + " |",
        "|---|" + "---|" * len(KINDS),
    ]
    for name, row in results.items():
        cells = []
        for kind, _ in KINDS:
            s = row["runs"][kind]
            cells.append(
                f"{s['verdict']}, {_cell(s['free_steady_state_error_m'], 1e3)},"
                f" {_cell(s['contact_force_oscillation_N'])}"
            )
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "The paper's findings (Sec. V) on each robot:", ""]
    findings = list(next(iter(results.values()))["findings"])
    lines += ["| robot | " + " | ".join(findings) + " |", "|---|" + "---|" * len(findings)]
    for name, row in results.items():
        marks = ["yes" if row["findings"][f] else "**no**" for f in findings]
        lines.append(f"| {name} | " + " | ".join(marks) + " |")
    lines += [
        "",
        "## Admittance's border: predicted and simulated",
        "",
        "The first unstable table stiffness of admittance on `table_press` without joint"
        " friction and sensor noise: predicted by the linearized arm in contact"
        " (`unified-ic border --scenario table_press --robot NAME --controller admittance`), and"
        " found by bisection (to 3 %) on the verdict of the press held for 7 s.",
        "",
        "| robot | predicted [N/m] | simulated [N/m] | predicted / simulated - 1 |",
        "|---|---|---|---|",
    ]
    for name, row in results.items():
        b = row["border"]
        lines.append(
            f"| {name} | {_cell(b['predicted'])} | {_cell(b['simulated'])} |"
            f" {'n/a' if b.get('error') is None else format(b['error'], '+.1%')} |"
        )
    return "\n".join(lines) + "\n"


def measure(robot: str) -> dict[str, object]:
    runs = {kind: _run(robot, overrides) for kind, overrides in KINDS}
    keep = ("verdict", "free_steady_state_error_m", "contact_force_mean_N",
            "contact_force_oscillation_N", "other_contacts", "saturated_fraction")  # fmt: skip
    return {
        "physics": _physics(robot),
        "runs": {kind: {k: s[k] for k in keep} for kind, s in runs.items()},
        "findings": _findings(runs),
        "border": _border(robot),
    }


def main() -> None:
    from unified_ic.robots import available_robots

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default=",".join(available_robots()))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "docs")
    args = parser.parse_args()
    robots = args.robots.split(",")
    with ProcessPoolExecutor(args.jobs) as pool:
        results = dict(zip(robots, pool.map(measure, robots), strict=True))
    for name, row in results.items():
        print(name, json.dumps(row["findings"]), json.dumps(row["border"]), file=sys.stderr)
    (args.out / "robots.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "robots.md").write_text(markdown(results))


if __name__ == "__main__":
    main()
