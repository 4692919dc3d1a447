"""``unified-ic list`` and ``unified-ic run``: the table-contact scenarios on the arm."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from typing import Any

import numpy as np

from unified_ic.cli.arguments import bounded, check_whole_samples, fail, flag_help
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.viewing import add_viewer_options
from unified_ic.outputs import json_text
from unified_ic.validation import format_number

__all__ = [
    "add_engine_option",
    "add_robot_option",
    "add_scenario_options",
    "check_switching_options",
    "load_run_spec",
    "register",
    "scenario_overrides",
    "summary_line",
]


def scenario_overrides(args: argparse.Namespace) -> list[str]:
    """``--set`` items plus the ``--robot``, ``--engine``, ``--controller``, ``--n`` and
    ``--delta`` shortcuts (those the command has; a list of n or delta is a grid's, not an
    override)."""
    overrides = list(args.set or [])
    robot = getattr(args, "robot", None)
    if robot is not None:
        from unified_ic.robots import robot_reference

        if not robot:
            fail(args.prog, "argument --robot: '' is not allowed: expected a robot name "
                 "(see 'unified-ic robots') or a robot file")  # fmt: skip
        overrides.append(f"robot.name={json.dumps(robot_reference(robot))}")
    if getattr(args, "engine", None):
        overrides.append(f"world.engine={args.engine}")
    if getattr(args, "controller", None):
        overrides.append(f"controller.kind={args.controller}")
    for name in ("n", "delta"):
        value = getattr(args, name, None)
        if value is not None and not isinstance(value, list):
            overrides.append(f"controller.{name}={value!r}")
    return overrides


def load_run_spec(args: argparse.Namespace, overrides: list[str]) -> tuple[dict[str, Any], Any]:
    """The scenario table (with ``overrides``) and its parsed spec; an error in the value
    ``--delta`` gave names ``--delta``."""
    from unified_ic.exceptions import InvalidParameterError
    from unified_ic.scenarios.library import load_scenario_table
    from unified_ic.scenarios.spec import parse_scenario

    table, source = load_scenario_table(args.scenario, overrides)
    try:
        return table, parse_scenario(table, source)
    except InvalidParameterError as error:
        if error.name == "controller.delta" and args.delta is not None:
            fail(args.prog, f"argument --delta: {format_number(args.delta)} is not allowed: "
                 f"expected {error.allowed}")  # fmt: skip
        raise


def check_switching_options(args: argparse.Namespace, kind: str, dt: float) -> None:
    """``--n`` only for the hybrid, ``--delta`` only for the switching controllers, and
    ``--delta`` a whole number of samples."""
    from unified_ic.scenarios.kinds import controller_kind, controller_kinds

    n = getattr(args, "n", None)
    if n is not None and not isinstance(n, list) and not controller_kind(kind).fixed_duty_cycle:
        takers = [k for k in controller_kinds() if controller_kind(k).fixed_duty_cycle]
        fail(args.prog, f"argument --n: {format_number(n)} is not allowed: --n applies only "
             f"to {' and '.join(takers)} (this run: {kind})")  # fmt: skip
    if args.delta is not None:
        if not controller_kind(kind).switches:
            takers = [k for k in controller_kinds() if controller_kind(k).switches]
            fail(args.prog, f"argument --delta: {format_number(args.delta)} is not allowed: "
                 f"--delta applies only to {' and '.join(takers)} (this run: {kind})")  # fmt: skip
        check_whole_samples(args, "delta", args.delta, dt, given=True, period="world.dt")


def summary_line(summary: dict[str, Any]) -> str:
    """One human-readable line of a run's metrics."""
    from unified_ic.scenarios.metrics import verdict

    state = verdict(summary)
    state = state if state == "stable" else state.upper()

    def number(key: str, scale: float = 1.0, unit: str = "") -> str:
        value = summary.get(key)
        if value is None or not math.isfinite(value):
            return "n/a"
        return f"{value * scale:.3g}{unit}"

    stop = summary.get("stopped_by")
    stopped = f"; safety stop at {summary['stopped_at_s']:.4g} s: {stop}" if stop else ""
    others = summary.get("other_contacts") or []
    touching = (
        f"; other links on the table: {', '.join(others)} (up to "
        f"{number('max_other_contact_force_N', 1, ' N')})"
        if others else ""
    )  # fmt: skip
    return (
        f"{state}; free-motion error {number('free_steady_state_error_m', 1e3, ' mm')}, contact "
        f"force {number('contact_force_mean_N', 1, ' N')} (ringing "
        f"{number('contact_ringing_end_ptp_N', 1, ' N')} peak to peak at the end, decay rate "
        f"{number('contact_decay_rate_per_s', 1, '/s')}), max "
        f"{number('max_contact_force_N', 1, ' N')}, torque jump at switches "
        f"{number('max_torque_jump_at_switch_Nm', 1, ' N m')}, "
        f"{number('realtime_factor', 1, 'x')} real time{touching}{_sensor_part(summary)}"
        f"{stopped}"
    )


def _sensor_part(summary: dict[str, Any]) -> str:
    """What the sensor monitor saw, for :func:`summary_line` (nothing if all was good)."""
    bad = summary.get("sensor_bad_samples") or 0
    if not bad:
        return ""
    implausible = summary.get("sensor_implausible_samples") or 0
    kinds = f", {implausible} of them implausible" if implausible else ""
    fallback = summary.get("sensor_fallback_time_s") or 0.0
    first = summary.get("first_sensor_fault_s")
    since = "" if first is None else f" from {first:.4g} s"
    return f"; sensor: {bad} bad samples{since}{kinds}, {fallback:.3g} s in the impedance fallback"


def _list(args: argparse.Namespace) -> int:
    from unified_ic.data import data_folder
    from unified_ic.scenarios.library import available_scenarios

    listing = available_scenarios()
    if not listing:
        fail(args.prog, f"no scenario files in {data_folder('scenarios')} (a broken install?)")
    width = max(len(name) for name in listing)
    for name, description in listing.items():
        print(f"{name:<{width}}  {description}")
    return 0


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


def _run(args: argparse.Namespace) -> int:
    from unified_ic.cli.viewing import check_html, html_target, start_viewer
    from unified_ic.plants.engines import DEFAULT_ENGINE, engine
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.plots import RUN_FIGURES, plot_run
    from unified_ic.scenarios.runner import run_scenario

    table, spec = load_run_spec(args, scenario_overrides(args))
    check_switching_options(args, spec.controller.kind, spec.dt)
    check_html(args)
    setup = build_scenario(spec)
    out = args.out if args.out is not None else f"results/{spec.name}"
    viewer = None
    try:
        with (
            output_target(args.prog, out, directory=True) as staging,
            html_target(args) as html,
        ):
            assert staging is not None  # --out has a default
            if args.meshcat or html is not None:
                viewer = start_viewer(args, spec, setup.model, live=args.meshcat)
            observer = viewer.observe if viewer is not None and args.meshcat else None
            result = run_scenario(spec, progress=not args.quiet, setup=setup, observer=observer)
            summary = {
                **result.summary, "source": spec.source, "overrides": scenario_overrides(args)
            }  # fmt: skip
            arrays: dict[str, Any] = dict(result.log)
            np.savez_compressed(staging / "log.npz", **arrays)
            (staging / "summary.json").write_text(json_text(summary))
            (staging / "scenario.json").write_text(json_text({**table, "name": spec.name}))
            plot_run(result, staging)
            if viewer is not None:
                viewer.animate(result.log)
                if html is not None:
                    viewer.save_html(html)
        if args.json:
            print_json(summary)
        else:
            on = "" if spec.engine == DEFAULT_ENGINE else f" (on {engine(spec.engine).title})"
            print(f"{spec.name} with {spec.controller.kind}{on}: {summary_line(summary)}")
            print(f"wrote {out}/log.npz, summary.json, scenario.json, {', '.join(RUN_FIGURES)}")
            if args.html is not None and viewer is not None:
                print(f"wrote {args.html}")
        if viewer is not None and args.meshcat and sys.stdin.isatty() and not args.json:
            sys.stdout.flush()
            input(f"Meshcat replay at {viewer.url()}; press Enter to close ")
    finally:
        if viewer is not None:
            viewer.close()
    if summary.get("failure"):  # not the user's input: the run broke inside; its log is kept
        sys.stderr.write(
            f"{args.prog}: the run failed inside {summary['failure']} (its log is in {out})\n"
        )
        return 1
    return 0


def add_scenario_options(
    p: argparse.ArgumentParser, json_help: str = "print the summary as JSON"
) -> None:
    """SCENARIO, --set, --delta, --robot, --json and --quiet."""
    p.add_argument(
        "scenario", nargs="?", default="table_press",
        help="a scenario name (see 'unified-ic list') or a .toml file (default table_press)",
    )  # fmt: skip
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", default=[],
        help="override a scenario entry, e.g. --set world.table.stiffness=2e4 (repeatable)",
    )  # fmt: skip
    p.add_argument("--delta", type=bounded("delta"), default=None,
                   help=flag_help("delta", "switching period", "the scenario's"))  # fmt: skip
    add_robot_option(p)
    p.add_argument("--json", action="store_true", help=json_help)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_robot_option(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--robot NAME|PATH``."""
    p.add_argument(
        "--robot", default=None, metavar="NAME|PATH",
        help="the robot: a name (see 'unified-ic robots') or a robot file (default: the "
        "scenario's)",
    )  # fmt: skip


def add_engine_option(
    p: argparse.ArgumentParser | argparse._ArgumentGroup,
    text: str = "the physics engine (default: the scenario's world.engine, else pybullet)",
) -> None:
    """``--engine NAME``: one of :func:`~unified_ic.plants.engines.engine_names`."""
    from unified_ic.plants.engines import engine_names

    p.add_argument("--engine", choices=engine_names(), default=None, help=text)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``list`` and ``run``."""
    from unified_ic.scenarios.kinds import controller_kinds

    p = subparsers.add_parser(
        "list",
        help="list the table-contact scenarios",
        description="The scenarios in scenarios/, one line each.",
    )
    p.set_defaults(handler=_list)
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
    p = subparsers.add_parser(
        "run",
        help="run a table-contact scenario on a simulated arm (headless)",
        description="Run a scenario: the controller drives the arm in PyBullet at 1 kHz "
        "against the table. Writes log.npz, summary.json and PNG plots into --out. A run that "
        "diverges is stopped and reported as unstable; its log up to then is kept.",
    )
    add_scenario_options(p)
    add_engine_option(p)
    p.add_argument("--controller", choices=controller_kinds(), default=None,
                   help="the controller (default: the scenario's)")  # fmt: skip
    p.add_argument("--n", type=bounded("n"), default=None,
                   help=flag_help("n", "duty cycle of the hybrid", "the scenario's"))  # fmt: skip
    p.add_argument("--out", default=None, help="output folder (default results/<scenario>)")
    add_viewer_options(p)
    p.set_defaults(handler=_run)
