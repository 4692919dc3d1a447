"""``unified-ic franka`` (a scenario on a Franka) and ``unified-ic franka-sim`` (a simulated
Franka to run it against)."""

from __future__ import annotations

import argparse
import ipaddress
import sys
import time
from typing import Any

import numpy as np

from unified_ic.cli.arguments import bounded, fail, flag_help
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.scenario_commands import (
    add_scenario_options,
    check_switching_options,
    load_run_spec,
    scenario_overrides,
    summary_line,
)
from unified_ic.interrupts import HungUp, Terminated, acknowledge
from unified_ic.outputs import json_text

__all__ = ["register"]

#: Exit statuses of ``franka`` (besides 0, 1 and 2): a safety limit stopped the motion, and
#: the signals (as every command: 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
SAFETY_STOP_STATUS = 3
_SIGNAL_STATUS = {"interrupted": 130, "terminated": 143}


def _franka(args: argparse.Namespace) -> int:
    from unified_ic.franka.connection import FrankaConnection, check_robot_file, pylibfranka
    from unified_ic.franka.loop import run_on_robot, warm_up_controller
    from unified_ic.franka.protocol import libfranka_server_version, probe_robot
    from unified_ic.franka.wrench import wrench_source
    from unified_ic.progress import progress_bar
    from unified_ic.scenarios.build import WorldCache, scenario_controller
    from unified_ic.scenarios.plots import RUN_FIGURES, plot_run

    table, spec = load_run_spec(args, scenario_overrides(args))
    check_switching_options(args, spec.controller.kind, spec.dt)
    if spec.dt != 1e-3:
        fail(args.prog, f"world.dt = {spec.dt:g} is not allowed: a Franka samples at 1 ms "
             "(world.dt = 0.001)")  # fmt: skip
    for key, on in (("torque", spec.controller.torque_limits),
                    ("torque_rate", spec.controller.torque_rate_limits)):  # fmt: skip
        if not on:  # writeOnce sends the torque as it is: these limits are the only ones
            fail(args.prog, f"controller.limits.{key} = false is not allowed on a robot: "
                 "expected true (the torque is sent unfiltered; the Franka aborts on "
                 "discontinuities)")  # fmt: skip
    model = WorldCache().robot(spec.robot, spec.model_inertia_scale)
    check_robot_file(model)
    package = pylibfranka()  # installed, or one line saying what to install
    # the host, before the controller is built and compiled (it is asked again on connecting)
    probe_robot(args.host, libfranka_server_version(package.__version__))
    controller, motion, _ = scenario_controller(spec, model, gravity=False)
    warm_up_controller(controller, motion, model.home, spec.dt)  # compiled before connecting
    wrench = wrench_source(args.wrench, model, spec.dt)
    out = args.out if args.out is not None else f"results/{spec.name}-franka"
    with output_target(args.prog, out, directory=True) as staging:
        assert staging is not None  # --out has a default
        connection = FrankaConnection(args.host, model, args.realtime_config)
        if args.wrench == "robot" and not np.any(connection.state.O_F_ext_hat_K):
            sys.stderr.write(
                f"{args.prog}: warning: the robot's O_F_ext_hat_K is exactly zero (a simulator "
                "that fills none, as franky-sim?): --wrench observer estimates the wrench\n"
            )
        connection.set_tool_load()
        steps = round(spec.duration / spec.dt) + 1
        with progress_bar(total=steps, disable=args.quiet, unit="step", mininterval=0.5,
                          leave=False) as bar:  # fmt: skip
            run = run_on_robot(spec, controller, motion, connection, wrench, bar.update)
        if run.stop is not None:
            acknowledge()  # the motion ended on a signal: its log is kept all the same
        result = run.result
        summary = {**result.summary, "source": spec.source, "overrides": scenario_overrides(args)}
        arrays: dict[str, Any] = dict(result.log)
        np.savez_compressed(staging / "log.npz", **arrays)
        (staging / "summary.json").write_text(json_text(summary))
        (staging / "scenario.json").write_text(json_text({**table, "name": spec.name}))
        plot_run(result, staging)
    if args.json:
        print_json(summary)
    else:
        print(f"{spec.name} with {spec.controller.kind} on the Franka at {args.host} (wrench: "
              f"{wrench.name}): {summary_line(summary)}")  # fmt: skip
        print(_timing_line(summary))
        print(f"wrote {out}/log.npz, summary.json, scenario.json, {', '.join(RUN_FIGURES)}")
    return _status(args.prog, run.ended_by, run.stop, summary, out)


def _timing_line(summary: dict[str, Any]) -> str:
    def number(key: str) -> str:
        value = summary.get(key)
        return "n/a" if value is None else f"{value:.3g}"

    return (
        f"loop: read -> compute -> write {number('loop_latency_median_us')} us median, "
        f"{number('loop_latency_p99_us')} us p99, {number('loop_latency_p999_us')} us p99.9 "
        f"(1000 us cycle); {summary.get('late_commands')} late, "
        f"{summary.get('states_skipped')} states skipped; the robot's states "
        f"{number('state_interval_median_ms')} ms apart (median)"
    )


def _status(
    prog: str, ended_by: str, stop: BaseException | None, summary: dict[str, Any], out: str
) -> int:
    """The exit status (and the one line on stderr) of how the motion ended."""
    if ended_by == "failure":
        sys.stderr.write(f"{prog}: the run failed inside {summary['failure']} (the motion was "
                         f"ended; its log is in {out})\n")  # fmt: skip
        return 1
    if ended_by == "diverged":
        sys.stderr.write(f"{prog}: the motion diverged at t = {summary['simulated_time_s']:.4g} s"
                         f" and was ended (its log is in {out})\n")  # fmt: skip
        return 1
    if ended_by == "safety stop":
        sys.stderr.write(f"{prog}: a safety limit stopped the motion at t = "
                         f"{summary['stopped_at_s']:.4g} s: {summary['stopped_by']} (its log is"
                         f" in {out})\n")  # fmt: skip
        return SAFETY_STOP_STATUS
    if stop is not None:
        word = "hung up" if isinstance(stop, HungUp) else ended_by
        at = summary["simulated_time_s"]
        sys.stderr.write(f"{prog}: {word}: the motion was ended at t = {at:.4g} s (its log is "
                         f"in {out})\n")  # fmt: skip
        return 129 if isinstance(stop, HungUp) else _SIGNAL_STATUS[ended_by]
    return 0


def _host(text: str) -> str:
    if not text or any(c.isspace() for c in text):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: expected a host name or address"
        )
    return text


def _loopback(text: str) -> str:
    try:
        address = ipaddress.ip_address(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: expected an IPv4 address of 127.0.0.0/8"
        ) from None
    if address.version != 4 or not address.is_loopback:
        raise argparse.ArgumentTypeError(
            f"{text} is not allowed: expected an address of 127.0.0.0/8 (a simulated robot "
            "listens on loopback only)"
        )
    return text


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: expected 1 <= port <= 65535")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: expected seconds > 0")
    return value


def _franka_sim(args: argparse.Namespace) -> int:
    from unified_ic.franka.connection import check_robot_file
    from unified_ic.franka.sim import SimulatedFranka, franky_sim
    from unified_ic.scenarios.build import WorldCache, scenario_table

    _, spec = load_run_spec(args, scenario_overrides(args))
    franky_sim()  # installed, or one line saying what to install
    robot = WorldCache().robot(spec.robot)
    check_robot_file(robot)
    table = scenario_table(spec, robot)
    with output_target(args.prog, args.record, directory=False, option="--record") as record:
        sim = SimulatedFranka(robot, table, args.host, args.port, spec.friction_scale)
        clock = "realtime" if args.realtime else "lock-step"
        print(f"franka-sim: a simulated FR3 (franky-sim {sim.version}) for {spec.name} listening"
              f" on {args.host}:{args.port} ({clock}); table top at z = {table.height:.4f} m, "
              f"k = {table.stiffness:g} N/m; Ctrl-C stops it", flush=True)  # fmt: skip
        until = None if args.stop_after is None else time.monotonic() + args.stop_after
        try:
            sim.serve(lockstep=not args.realtime, until=until)
        except (KeyboardInterrupt, Terminated):
            acknowledge()  # the normal end of a server
        finally:
            sim.close()
        if record is not None:
            with record.open("wb") as stream:
                recorded: dict[str, Any] = sim.record.arrays()
                np.savez_compressed(stream, **recorded)
    print(f"franka-sim: stopped after {sim.record.ticks} steps "
          f"({sim.record.reused} on a command used before)", flush=True)  # fmt: skip
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``franka`` and ``franka-sim``."""
    from unified_ic.franka import WRENCH_SOURCES
    from unified_ic.scenarios.kinds import controller_kinds

    p = subparsers.add_parser(
        "franka",
        help="run a scenario on a Franka (Panda, FR3) through pylibfranka torque control",
        description="Run a scenario's controller and motion on a Franka: one sample per 1 ms "
        "state, the torque written back at once (the robot adds gravity; the controller "
        "limits the torque rate). Checks the robot before sending anything. Writes log.npz, "
        "summary.json and the plots of 'run' into --out. Exit status: 0 done, 1 failed inside "
        "(the log is kept), 2 bad input or a robot that does not pass the checks, 3 a safety "
        "limit stopped the motion, 130/143 Ctrl-C/SIGTERM (the motion ended, the log kept). "
        "Tested against a simulated robot only (docs/robot.md).",
    )
    add_scenario_options(p)
    p.add_argument("--host", required=True, type=_host, help="the robot's address")
    p.add_argument("--wrench", choices=WRENCH_SOURCES, default="robot",
                   help="the admittance law's wrench: the robot's estimate O_F_ext_hat_K "
                   "(default) or a momentum observer on q, dq and the joint torque")  # fmt: skip
    p.add_argument("--controller", choices=controller_kinds(), default=None,
                   help="the controller (default: the scenario's)")  # fmt: skip
    p.add_argument("--n", type=bounded("n"), default=None,
                   help=flag_help("n", "duty cycle of the hybrid", "the scenario's"))  # fmt: skip
    p.add_argument("--out", default=None, help="output folder (default results/<scenario>-franka)")
    p.add_argument("--realtime-config", choices=("enforce", "ignore"), default="enforce",
                   help="libfranka's RealtimeConfig: enforce (a real-time kernel required, "
                   "the default) or ignore")  # fmt: skip
    p.set_defaults(handler=_franka)
    p = subparsers.add_parser(
        "franka-sim",
        help="serve a simulated Franka (franky-sim) with the scenario's table",
        description="A simulated FR3 behind the libfranka protocol, with the scenario's table "
        "(its stiffness and damping realised exactly) and the robot file's probe, on loopback, "
        "until Ctrl-C. --lockstep (the default): the physics steps once per command, so a "
        "run is the same whatever the load; --realtime: the 1 kHz wall clock, as a robot.",
    )
    p.add_argument(
        "scenario", nargs="?", default="table_press",
        help="a scenario name (see 'unified-ic list') or a .toml file (default table_press)",
    )  # fmt: skip
    p.add_argument("--set", action="append", metavar="KEY=VALUE", default=[],
                   help="override a scenario entry (repeatable)")  # fmt: skip
    p.add_argument("--robot", default=None, metavar="NAME|PATH",
                   help="the robot file whose home and tool the robot takes (default: the "
                   "scenario's)")  # fmt: skip
    p.add_argument(
        "--host",
        type=_loopback,
        default="127.0.0.1",
        help="the loopback address to listen on (default 127.0.0.1)",
    )
    p.add_argument(
        "--port",
        type=_port,
        default=1337,
        help="the TCP port (default 1337, the only one libfranka connects to)",
    )
    clock = p.add_mutually_exclusive_group()
    clock.add_argument("--lockstep", action="store_true",
                       help="one physics step per command (the default)")  # fmt: skip
    clock.add_argument("--realtime", action="store_true", help="the 1 kHz wall clock")
    p.add_argument("--record", default=None, metavar="FILE.npz",
                   help="write the simulator's own log (t, q, the table's force on the probe, "
                   "its penetration) there when it stops")  # fmt: skip
    p.add_argument("--stop-after", type=_seconds, default=None, metavar="SECONDS",
                   help="stop by itself after this wall time")  # fmt: skip
    p.set_defaults(handler=_franka_sim, delta=None)
