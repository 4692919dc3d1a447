"""Arms the project does not ship, made by ``unified-ic robots --new`` from their URDFs,
checked (``robots --check``: what table_press needs of them) and run (table_press under every
controller): do the check's findings and the runs agree? Written to docs/robots.md (with the
shipped robots' page, benchmarks/robots_page.py) and docs/robots_new_arms.json.

The arms: UR3 and UR10, Talos' left arm, Tiago's arm without its hand, Baxter's left arm
(example-robot-data), a 6-joint arm whose URDF was written from scratch
(benchmarks/arms/six_joint_arm.urdf), and the shipped Z1 (its joint friction); and two arms
made to fail: Talos' arm at a near-singular home (the issue's hand-made one), and Tiago's arm
with the rotational K_d fixed at 30 N m/rad instead of "auto".

    python benchmarks/measure_new_arms.py [--arms ur3,tiago_arm,...] [--jobs N] [--out FOLDER]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from robots_page import KINDS, markdown

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "results" / "new_arms"  # the robot files made (not in the repository)
ERD = "example-robot-data"
#: name -> (URDF: (distribution, file in its share folder) or a path, tool link, arm joints)
ARMS: dict[str, tuple[tuple[str, str] | Path, str, list[str] | None]] = {
    "ur3": ((ERD, "robots/ur_description/urdf/ur3_robot.urdf"), "tool0", None),
    "ur10": ((ERD, "robots/ur_description/urdf/ur10_robot.urdf"), "tool0", None),
    "talos_arm": ((ERD, "robots/talos_data/robots/talos_left_arm.urdf"), "arm_left_7_link", None),
    "tiago_arm": (
        (ERD, "robots/tiago_description/robots/tiago_no_hand.urdf"), "arm_7_link",
        [f"arm_{i}_joint" for i in range(1, 8)],
    ),
    "baxter_arm": ((ERD, "robots/baxter_description/urdf/baxter.urdf"), "left_hand_link", None),
    "six_joint_arm": (ROOT / "benchmarks" / "arms" / "six_joint_arm.urdf", "flange", None),
}  # fmt: skip
#: Talos' arm at a home near its singularity: tool down, the Jacobian's conditioning 0.097 at
#: home and 0.013 at the press (its smallest singular value, unscaled: 0.022 at home)
NEAR_SINGULAR_TALOS = [0.5909548692396563, -1.0562656859328117, -1.570074511816616,
                       -0.6506642520687909, -0.978023173135801, 0.5171229467824761]  # fmt: skip
CONSTANT_ROTATION = "controller.impedance.stiffness=[800.0, 800.0, 800.0, 30.0, 30.0, 30.0]"
#: the rows: name -> (arm, a home instead of the one found, scenario overrides)
ROWS: dict[str, tuple[str, list[float] | None, list[str]]] = {
    **{name: (name, None, []) for name in ARMS},
    "z1 (shipped: its friction)": ("z1", None, []),
    "talos_arm at a near-singular home": ("talos_arm", NEAR_SINGULAR_TALOS, []),
    "tiago_arm with K_d rotation 30 N m/rad": ("tiago_arm", None, [CONSTANT_ROTATION]),
}
HYBRIDS = [kind for kind, _ in KINDS if kind.startswith("hybrid")] + ["adaptive"]
FINE = ("stable", "settling")


def _urdf(source: tuple[str, str] | Path) -> Path:
    from unified_ic.robots.urdf import package_share

    if isinstance(source, Path):
        return source
    return package_share(source[0]) / source[0] / source[1]


def robot_file(arm: str, home: list[float] | None) -> str:
    """The robot file of ``arm`` (made once by ``robots --new``), at ``home`` if given."""
    from unified_ic.cli import main

    if arm not in ARMS:
        return arm  # a shipped robot
    path = FOLDER / f"{arm}.toml"
    if not path.is_file():
        urdf, tool, joints = ARMS[arm]
        command = ["robots", "--new", str(_urdf(urdf)), "--tool", tool, "--out", str(path)]
        command += ["--arm-joints", *joints] if joints else []
        with contextlib.redirect_stdout(io.StringIO()):
            main(command)
    if home is None:
        return str(path)
    variant = FOLDER / f"{arm}-home.toml"
    lines = [f"home = {home!r}" if line.startswith("home = ") else line
             for line in path.read_text().splitlines()]  # fmt: skip
    variant.write_text("\n".join(lines).replace(f'name = "{arm}"', f'name = "{arm}-home"') + "\n")
    return str(variant)


def _scenario(overrides: list[str], name: str) -> str:
    """table_press with ``overrides`` of its [controller.impedance] stiffness, as a file."""
    from unified_ic.scenarios.library import scenario_path

    text = scenario_path("table_press").read_text()
    if overrides:
        new = overrides[0].split("=", 1)[1]
        text = "\n".join(f"stiffness = {new}" if line.startswith("stiffness = [800.0") else line
                         for line in text.splitlines()) + "\n"  # fmt: skip
    path = FOLDER / f"table_press-{name}.toml"
    path.write_text(text)
    return str(path)


def _run(robot: str, overrides: list[str]) -> dict[str, object]:
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    spec = load_scenario("table_press", [f'robot.name="{robot}"', *overrides])
    summary = run_scenario(spec).summary
    keep = ("free_steady_state_error_m", "contact_force_mean_N", "contact_force_oscillation_N")
    return {key: summary[key] for key in keep} | {"verdict": verdict(summary)}


def _predicted(needs: dict[str, object]) -> tuple[set[str], set[str]]:
    """The controllers the check says will fail, and may fail (admittance in the stiff table
    aside: the paper's finding)."""
    will, may = set(), set()
    radius = needs["free_space_radius"]
    if radius["impedance"] >= 1.0:
        will.add("impedance")
    if radius["hybrid"] >= 1.0:
        will.update(HYBRIDS)
    from unified_ic.models.friction_lag import FRICTION_CERTAIN, FRICTION_WARNING

    lag, depth = needs["friction_lag_m"], needs["press_depth_m"]
    if lag is not None and depth is not None and lag >= FRICTION_WARNING * depth:
        (will if lag >= FRICTION_CERTAIN * depth else may).update(["impedance", *HYBRIDS])
    if needs["table_clearance_m"] < 0.0:  # a link may touch the table
        may.update(kind for kind, _ in KINDS)
    from unified_ic.scenarios.needs_findings import RESET_NOISE_WARNING

    if needs["reset_noise_jump"] >= RESET_NOISE_WARNING:  # the hybrids may ring
        may.update(HYBRIDS)
    return will, may


def _failed(kind: str, verdict: str) -> bool:
    """A run that failed: not stable (admittance in the stiff table aside, unless a link
    touched the table)."""
    if kind == "admittance":
        return verdict == "other contact"
    return verdict not in FINE


def measure(row: str) -> dict[str, object]:
    from unified_ic.models import load_robot
    from unified_ic.scenarios.robot_check import check_robot

    arm, home, overrides = ROWS[row]
    robot = robot_file(arm, home)
    slug = re.sub(r"[^A-Za-z0-9_]+", "-", row).strip("-")
    report = check_robot(load_robot(robot), scenarios=[_scenario(overrides, slug)])
    (needs,) = report.scenario_needs
    runs = {kind: _run(robot, [*extra, *overrides]) for kind, extra in KINDS}
    will, may = _predicted(needs)
    failed = {kind for kind, s in runs.items() if _failed(kind, s["verdict"])}
    frictionless = {
        kind: _run(robot, [*extra, *overrides, "robot.friction_scale=0"])["verdict"]
        for kind, extra in KINDS if kind in failed or kind in will
    }  # fmt: skip
    failed_somehow = failed | {kind for kind, v in frictionless.items() if v not in FINE}
    return {
        "robot_file": str(Path(robot).relative_to(ROOT)) if robot.startswith(str(ROOT)) else robot,
        "home_conditioning": report.home_conditioning,
        "needs": needs, "problems": report.problems, "warnings": report.warnings,
        "runs": runs, "frictionless": frictionless,
        "will_fail": sorted(will), "may_fail": sorted(may), "failed": sorted(failed),
        "agree": will <= failed_somehow and failed <= will | may,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default=",".join(ROWS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "docs")
    args = parser.parse_args()
    rows = args.arms.split(",")
    FOLDER.mkdir(parents=True, exist_ok=True)
    for arm in dict.fromkeys(ROWS[row][0] for row in rows):  # made once, before the workers
        robot_file(arm, None)
    with ProcessPoolExecutor(args.jobs) as pool:
        results = dict(zip(rows, pool.map(measure, rows), strict=True))
    path = args.out / "robots_new_arms.json"
    if path.is_file():  # the rows not measured now are kept
        results = json.loads(path.read_text()) | results
        results = {row: results[row] for row in ROWS if row in results}
    path.write_text(json.dumps(results, indent=2) + "\n")
    shipped = json.loads((args.out / "robots.json").read_text())
    (args.out / "robots.md").write_text(markdown(shipped, results))


if __name__ == "__main__":
    main()
