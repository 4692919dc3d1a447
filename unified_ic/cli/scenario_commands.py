"""``unified-ic list`` and ``unified-ic run``: the table-contact scenarios on the arm."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from unified_ic.cli.arguments import bounded, fail, flag_help
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.parameters import check_whole_samples
from unified_ic.cli.viewing import add_viewer_options
from unified_ic.outputs import json_text
from unified_ic.validation import format_number

__all__ = [
    "add_engine_option",
    "add_protocol_option",
    "add_robot_option",
    "add_scenario_options",
    "check_switching_options",
    "load_run_spec",
    "register",
    "scenario_overrides",
    "summary_line",
]


def scenario_overrides(args: argparse.Namespace) -> list[str]:
    """``--set`` items plus the ``--robot``, ``--engine``, ``--protocol``, ``--controller``,
    ``--n`` and ``--delta`` shortcuts (those the command has; a list of n or delta is a
    grid's, not an override)."""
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
    if getattr(args, "protocol", None):
        overrides.append(f"metrics.protocol={args.protocol}")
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

    trend = f": {summary['contact_ringing_trend']}" if summary.get("contact_ringing_trend") else ""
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
        f"{number('contact_ringing_end_ptp_N', 1, ' N')} peak to peak at the end, envelope "
        f"rate {number('contact_decay_rate_per_s', 1, '/s')}{trend}), max "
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
            held = ", held contact" if spec.metrics.protocol == "held" else ""
            print(f"{spec.name}{held} with {spec.controller.kind}{on}: {summary_line(summary)}")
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
    add_protocol_option(p)
    p.add_argument("--json", action="store_true", help=json_help)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_robot_option(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--robot NAME|PATH``."""
    p.add_argument(
        "--robot", default=None, metavar="NAME|PATH",
        help="the robot: a name (see 'unified-ic robots') or a robot file (default: the "
        "scenario's)",
    )  # fmt: skip


def add_protocol_option(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--protocol plain|held``: the scenario key ``metrics.protocol``."""
    from unified_ic.scenarios.protocol import APPROACH_S, HOLD_S, PROTOCOLS

    p.add_argument(
        "--protocol", choices=PROTOCOLS, default=None,
        help="how the contact is measured (metrics.protocol; default: the scenario's, else "
        f"plain): held approaches the deepest waypoint over {APPROACH_S:g} s and holds it "
        f"{HOLD_S:g} s, the contact window all of the hold but its first second (the "
        "contact the analysis' predictions are checked on)",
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
