"""``unified-ic robots``: the robot files, the checks of one, and a new one from a URDF."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

from unified_ic.cli.arguments import fail
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.scenario_commands import add_engine_option
from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import check_range

if TYPE_CHECKING:
    from unified_ic.plants.agreement import RobotCheck

__all__ = ["register"]

#: The largest probe offset from its link [m] that ``--offset`` takes.
MAX_OFFSET_M = 2.0


def _scenario_line(need: dict[str, Any]) -> str:
    """One scenario's needs in a line (:class:`~unified_ic.scenarios.robot_needs.
    ScenarioNeeds` as a dict)."""
    radii = ", ".join(f"{law} {value:.4g}" for law, value in need["free_space_radius"].items())
    reach = "reaches its motion" if need["reached"] else "does NOT reach its motion"
    lag = need["friction_lag_m"]
    friction = (
        "" if lag is None
        else f"; friction lag {1e3 * lag:.1f} mm of a {1e3 * need['press_depth_m']:.0f} mm press"
    )  # fmt: skip
    return (
        f"  {need['scenario']}: {reach}, conditioning >= {need['conditioning']:.3f}, task "
        f"inertia >= {need['task_inertia_min']:.2g}, K_d rotation "
        f"{need['stiffness'][3]:.3g} N m/rad (fastest mode {need['fastest_mode']:.2f} rad per "
        f"sample), free-space spectral radius: {radii}{friction}"
    )


def _print_report(report: RobotCheck) -> None:
    x, y, z = report.home_probe_position_m
    digits = 4 if report.felt_stiffness_tolerance >= 1e-3 else 7  # what the check resolves
    felt = "\n".join(
        f"  the probe feels {value:.{digits}g} N/m on a {table:.4g} N/m table"
        for table, value in report.felt_stiffness_checks
    )
    print(
        f"{report.robot}: {report.joints} joints (Pinocchio nq {report.pinocchio_nq},"
        f" continuous: {', '.join(report.continuous_joints) or 'none'}; links without"
        f" inertial: {', '.join(report.links_without_inertia) or 'none'})\n"
        f"  home: probe at ({x:.3f}, {y:.3f}, {z:.3f}) m, task mass"
        f" {report.home_task_mass_kg:.3g} kg, gravity {report.home_gravity_over_limit:.0%}"
        f" of {report.home_gravity_joint}'s torque limit, conditioning"
        f" {report.home_conditioning:.3f} (arm length {report.arm_length_m:.3g} m)\n"
        f"  {report.engine_title} vs Pinocchio near home: mass matrix"
        f" {report.mass_matrix_error:.1e},"
        f" gravity {report.gravity_error:.1e}, one step {report.one_step_error:.1e}"
        f" (relative)\n{felt}"
    )
    for need in report.scenario_needs:
        print(_scenario_line(need))
    for problem in report.problems:
        print(f"  problem: {problem}")
    for warning in report.warnings:
        print(f"  warning: {warning}")
    print("  ok" if not report.problems else "  NOT OK")


def _report(robot: str, args: argparse.Namespace) -> int:
    from unified_ic.models import load_robot
    from unified_ic.plants.engines import DEFAULT_ENGINE
    from unified_ic.scenarios.robot_check import check_robot

    report = check_robot(load_robot(robot), engine=args.engine or DEFAULT_ENGINE)
    if args.json:
        print_json(dataclasses.asdict(report))
    else:
        _print_report(report)
    return 1 if report.problems else 0


def _new_robot(args: argparse.Namespace) -> int:
    """``--new URDF``: the robot file written to ``--out``, then checked."""
    from unified_ic.models.robot_file import new_robot_file
    from unified_ic.scenarios import available_scenarios, load_scenario
    from unified_ic.scenarios.robot_needs import scenario_motion

    if args.tool is None:
        fail(args.prog, "argument --new: needs --tool LINK (the link the probe is mounted on)")
    out = Path(args.out if args.out is not None else f"{Path(args.new).stem}.toml")
    if out.suffix != ".toml":
        fail(args.prog, f"argument --out: {out} is not allowed: expected a .toml file")
    if out.exists():
        fail(args.prog, f"argument --out: {out} exists (remove it or choose another file)")
    specs = [load_scenario(name) for name in available_scenarios()]
    motions = [scenario_motion(spec) for spec in specs if _relative(spec)]
    command = " ".join(["unified-ic robots --new", Path(args.new).name, "--tool", args.tool])
    with output_target(args.prog, str(out), directory=False) as staged:
        assert staged is not None
        made = new_robot_file(
            Path(args.new), args.tool, motions, out=out.resolve(), offset=args.offset,
            arm_joints=args.arm_joints, command=command,
        )  # fmt: skip
        staged.write_text(made.text, encoding="utf-8")
    if not args.json:  # the report's source names the file
        print(f"wrote {out} (home {', '.join(f'{v:.4f}' for v in made.settings.home)})")
    return _report(str(out.resolve()), args)


def _relative(spec: Any) -> bool:
    """A scenario whose motion and table are placed relative to the probe at home."""
    return bool(spec.motion_frame == "start" and spec.table_frame == "start")


def _offset(text: str) -> float:
    try:
        return check_range("--offset", text, -MAX_OFFSET_M, MAX_OFFSET_M)
    except InvalidParameterError as error:
        message = f"{text} is not allowed: expected {error.allowed} m"
        raise argparse.ArgumentTypeError(message) from None


def _robots(args: argparse.Namespace) -> int:
    from unified_ic.data import data_folder
    from unified_ic.robots import available_robots, robot_settings

    if args.new is None:
        for option in ("tool", "offset", "arm_joints", "out"):
            if getattr(args, option) is not None:
                name = "--" + option.replace("_", "-")
                fail(args.prog, f"argument {name}: not allowed without --new")
    if args.check is not None and args.new is not None:
        fail(args.prog, "argument --check: not allowed with --new (which checks the new file)")
    if args.new is not None:
        return _new_robot(args)
    if args.check is not None:
        return _report(args.check, args)
    if args.json:
        fail(args.prog, "argument --json: not allowed without --check or --new (the list is text)")
    if args.engine:
        fail(args.prog, "argument --engine: not allowed without --check or --new (the list is "
             "the robot files')")  # fmt: skip
    names = available_robots()
    if not names:
        fail(args.prog, f"no robot files in {data_folder('robots')} (a broken install?)")
    width = max(len(name) for name in names)
    for name in names:
        settings = robot_settings(name)
        print(f"{name:<{width}}  {settings.dof} joints  {settings.description}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``robots``."""
    p = subparsers.add_parser(
        "robots",
        help="list the robots, check one, or make one from a URDF",
        description="The robot files in robots/, one line each (a robot file elsewhere is "
        "named by its path: --robot path/to/arm.toml). With --check NAME|PATH: check one robot "
        "before trusting it (its home, PyBullet against Pinocchio, the probe's felt stiffness, "
        "what the scenarios need of it); exit status 1 if a check fails. With --new URDF "
        "--tool LINK: write a robot file for the arm of URDF up to LINK (a tool-down home "
        "found by inverse kinematics, the URDF's limits), then check it.",
    )
    p.add_argument("--check", default=None, metavar="NAME|PATH",
                   help="check this robot (a name or a robot file)")  # fmt: skip
    p.add_argument("--new", default=None, metavar="URDF",
                   help="write a robot file for the arm of this URDF (then check it)")  # fmt: skip
    p.add_argument("--tool", default=None, metavar="LINK",
                   help="with --new: the link the probe is mounted on (the arm's end)")  # fmt: skip
    p.add_argument("--offset", nargs=3, type=_offset, default=None, metavar=("X", "Y", "Z"),
                   help="with --new: the probe's centre in the tool link's frame [m] (default: "
                   "out along its approach axis, beyond what the link carries)")  # fmt: skip
    p.add_argument("--arm-joints", nargs="+", default=None, metavar="JOINT",
                   help="with --new: the arm's joints (default: every movable joint on the chain "
                   "to the tool; the other movable joints are welded)")  # fmt: skip
    p.add_argument("--out", default=None, metavar="FILE",
                   help="with --new: the robot file written (default URDF-STEM.toml here; not an "
                   "existing file)")  # fmt: skip
    p.add_argument("--json", action="store_true",
                   help="with --check or --new: print the report as JSON")  # fmt: skip
    add_engine_option(p, "with --check or --new: the engine checked (default pybullet)")
    p.set_defaults(handler=_robots)
