"""``unified-ic robots``: the robot files, and the checks of one."""

from __future__ import annotations

import argparse
import dataclasses

from unified_ic.cli.arguments import fail
from unified_ic.cli.output import print_json
from unified_ic.cli.scenario_commands import add_engine_option

__all__ = ["register"]


def _check_robot(args: argparse.Namespace) -> int:
    from unified_ic.models import load_robot
    from unified_ic.plants.agreement import check_robot
    from unified_ic.plants.engines import DEFAULT_ENGINE

    report = check_robot(load_robot(args.check), engine=args.engine or DEFAULT_ENGINE)
    if args.json:
        print_json(dataclasses.asdict(report))
    else:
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
            f" of {report.home_gravity_joint}'s torque limit\n"
            f"  {report.engine_title} vs Pinocchio near home: mass matrix"
            f" {report.mass_matrix_error:.1e},"
            f" gravity {report.gravity_error:.1e}, one step {report.one_step_error:.1e}"
            f" (relative)\n{felt}"
        )
        for problem in report.problems:
            print(f"  problem: {problem}")
        print("  ok" if not report.problems else "  NOT OK")
    return 1 if report.problems else 0


def _robots(args: argparse.Namespace) -> int:
    from unified_ic.data import data_folder
    from unified_ic.robots import available_robots, robot_settings

    if args.check is not None:
        return _check_robot(args)
    if args.json:
        fail(args.prog, "argument --json: not allowed without --check (the list is text)")
    if args.engine:
        fail(args.prog, "argument --engine: not allowed without --check (the list is the "
             "robot files')")  # fmt: skip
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
        help="list the robots",
        description="The robot files in robots/, one line each (a robot file elsewhere is "
        "named by its path: --robot path/to/arm.toml). With --check NAME|PATH: check one robot "
        "before trusting it (its home, PyBullet against Pinocchio, the probe's felt stiffness); "
        "exit status 1 if a check fails.",
    )
    p.add_argument("--check", default=None, metavar="NAME|PATH",
                   help="check this robot (a name or a robot file)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="with --check: print the report as JSON")
    add_engine_option(p, "with --check: the engine checked (default pybullet)")
    p.set_defaults(handler=_robots)
