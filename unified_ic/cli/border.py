"""``unified-ic border``: the stability borders in k_e of one controller (n, delta)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from unified_ic.cli.arguments import bounded, fail, flag_help
from unified_ic.cli.output import print_json
from unified_ic.cli.parameters import OPTION_NAMES, check_whole_samples, parameter_summary
from unified_ic.cli.scenario_commands import (
    add_engine_option,
    add_protocol_option,
    add_robot_option,
)
from unified_ic.cli.stability import (
    SAMPLED_PARAMETERS,
    add_analysis_options,
    add_delta_option,
    analysis_parameters,
    quiet_floating_point,
)
from unified_ic.exceptions import RunFailedError
from unified_ic.validation import format_number

if TYPE_CHECKING:
    from unified_ic.analysis import StabilityBorders
    from unified_ic.scenarios.analysis import ArmContactModel
    from unified_ic.scenarios.spec import ScenarioSpec

__all__ = ["add_arm_options", "arm_model", "caveats", "question", "register", "warn"]

_DEFAULT_DELTA, _DEFAULT_N = 0.02, 0.5
_RTOL = 1e-4


def arm_model(args: argparse.Namespace) -> ArmContactModel:
    """The linearized arm of ``--scenario`` (with ``--set``, ``--controller``, ``--n`` and
    ``--delta``); the 1-DoF model's options and ``--analysis continuous`` are errors."""
    from unified_ic.cli.scenario_commands import (
        check_switching_options,
        load_run_spec,
        scenario_overrides,
    )
    from unified_ic.scenarios.analysis import arm_contact_model

    for name in SAMPLED_PARAMETERS:  # the 1-DoF model's options
        if getattr(args, name) is not None:
            option = OPTION_NAMES[name]
            value = format_number(getattr(args, name))
            fail(args.prog, f"argument {option}: {value} is not allowed with --scenario: the "
                 "arm's model comes from the scenario (use --set)")  # fmt: skip
    if args.analysis != "sampled":
        fail(args.prog, f"argument --analysis: {args.analysis} is not allowed with --scenario: "
             "the arm has the sampled analysis only")  # fmt: skip
    mapping = isinstance(args.delta, list)  # a map
    overrides = scenario_overrides(args)
    if mapping:  # n and delta are the map's axes, of the hybrid
        overrides.append("controller.kind=hybrid")
    _, spec = load_run_spec(args, overrides)
    if not mapping:
        check_switching_options(args, spec.controller.kind, spec.dt)
    try:
        return arm_contact_model(spec)
    except RunFailedError as error:  # not the user's input: the run the analysis needs broke
        sys.stderr.write(f"{args.prog}: {' '.join(str(error).split())}\n")
        raise SystemExit(1) from None


def _arm_border(args: argparse.Namespace) -> int:
    from unified_ic.progress import progress_bar

    model = arm_model(args)
    spec = model.spec
    with (
        quiet_floating_point(),
        progress_bar(desc="border", unit="k_e", delay=1.0, disable=args.quiet) as bar,
    ):

        def advance(done: int, expected: int) -> None:
            bar.total = expected
            bar.update(done - bar.n)

        borders = model.borders(args.ke_min, args.ke_max, rtol=_RTOL, progress=advance)
    c = spec.controller
    result = {
        "analysis": "sampled",
        "scenario": spec.name,
        "engine": spec.engine,
        "controller": c.kind,
        "n": model.duty_cycle,
        "delta_s": model.period,
        **question(model),
        **borders.to_dict(),
        "posture_rad": model.posture.tolist(),
        "task_inertia": model.task_inertia.tolist(),
        "sensor_delay_samples": model.delay_samples,
        "sticking_contact": model.sticking,
    }
    warn(args.prog, model)
    if args.json:
        print_json(result)
        return 0
    law = c.kind
    if model.duty_cycle is not None and model.period is not None:
        law = f"{c.kind} n = {model.duty_cycle:g}, delta = {model.period:g} s"
    _print_borders(f"{spec.name}, {law} (sampled, linearized in contact{on_engine(spec)})", borders)
    print(f"  k_e is {_pressed(model)}: the surface under the probe in the contact window")
    return 0


def _pressed(model: ArmContactModel) -> str:
    """``"world.table.patches[0].stiffness (soft pad)"``: the key the analysis varies."""
    surface = model.pressed
    return surface.key if surface.name == "table" else f"{surface.key} ({surface.name})"


def question(model: ArmContactModel) -> dict[str, object]:
    """The question the analysis answers, for the JSON: ``stiffness_key`` (the stiffness of
    the surface under the probe at the posture), ``surface`` (its name), ``contact_window``
    (where the probe presses in the window and whether it slides, ``None`` without the
    posture's run) and ``caveats`` (what the answer does not cover: :func:`caveats`)."""
    window = model.window
    return {
        "stiffness_key": model.pressed.key,
        "surface": model.pressed.name,
        "contact_window": None if window is None else window.to_dict(),
        "caveats": caveats(model),
    }


def caveats(model: ArmContactModel) -> list[str]:
    """One line for each way the scenario's run asks another question than the analysis
    answers (:meth:`~unified_ic.scenarios.posture.ContactWindow.caveats`)."""
    return [] if model.window is None else model.window.caveats(model.pressed.key)


def warn(prog: str, model: ArmContactModel) -> None:
    """:func:`caveats` on stderr, one line each."""
    for line in caveats(model):
        sys.stderr.write(f"{prog}: warning: {line}\n")


def on_engine(spec: ScenarioSpec) -> str:
    """``", on MuJoCo"``: the engine whose contact the analysis models, named if it is not
    the default."""
    from unified_ic.plants.engines import DEFAULT_ENGINE, engine

    return "" if spec.engine == DEFAULT_ENGINE else f", on {engine(spec.engine).title}"


def _print_borders(title: str, borders: StabilityBorders) -> None:
    first = borders.first_unstable_ke
    where = (
        f"stable on the whole range [{borders.ke_min:g}, {borders.ke_max:g}] N/m"
        if first is None
        else f"first unstable k_e = {first:.6g} N/m"
    )
    print(f"{title}: {where}")
    intervals = ", ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in borders.stable_intervals)
    print(f"  stable k_e intervals [N/m]: {intervals or 'none'} (relative tolerance {_RTOL:g})")


def _border(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.stability import case_study_borders

    if args.ke_min >= args.ke_max:
        fail(
            args.prog,
            f"argument --ke-max: {format_number(args.ke_max)} is not allowed: expected > "
            f"--ke-min = {format_number(args.ke_min)}",
        )
    if args.scenario is not None:
        return _arm_border(args)
    refuse_arm_options(args)
    if args.n is None:
        args.n = _DEFAULT_N
    params = analysis_parameters(args)
    given = args.delta is not None
    delta = args.delta if given else _DEFAULT_DELTA
    check_whole_samples(args, "delta", delta, params.dt, given=given)
    with quiet_floating_point():
        borders = case_study_borders(
            args.n, delta, params, analysis=args.analysis, ke_min=args.ke_min,
            ke_max=args.ke_max, rtol=_RTOL,
        )  # fmt: skip
    result = {
        "analysis": args.analysis,
        "n": args.n,
        "delta_s": delta,
        **borders.to_dict(),
        "parameters": parameter_summary(params),
    }
    if args.json:
        print_json(result)
        return 0
    _print_borders(f"n = {args.n:g}, delta = {delta:g} s ({args.analysis})", borders)
    return 0


def refuse_arm_options(args: argparse.Namespace) -> None:
    """The arm's options (``--controller``, ``--set``, ``--robot``, ``--engine``) without
    ``--scenario``: a one-line error (the 1-DoF system would silently ignore them)."""
    for option in ("--controller", "--set", "--robot", "--engine"):
        value = getattr(args, option[2:], None)
        if value is not None and value != []:
            shown = value if isinstance(value, str) else value[0]
            fail(args.prog, f"argument {option}: {shown!r} is not allowed without --scenario "
                 "(it sets the arm; the 1-DoF system has its own options)")  # fmt: skip


def add_arm_options(parser: argparse.ArgumentParser, *, controller: bool) -> None:
    """``--scenario``, ``--set``, ``--robot``, ``--engine`` (and ``--controller``): the arm
    instead of the 1-DoF mass."""
    arm = parser.add_argument_group(
        "the arm (with --scenario: the scenario's model, gains, sensor and table, linearized "
        "at its contact posture; k_e is the stiffness of the surface under the probe there: "
        "world.table.stiffness, or a patch's world.table.patches[i].stiffness)"
    )
    arm.add_argument(
        "--scenario", default=None,
        help="a scenario name (see 'unified-ic list') or a .toml file",
    )  # fmt: skip
    if controller:
        from unified_ic.scenarios.kinds import linearized_kinds

        arm.add_argument(
            "--controller", choices=linearized_kinds(), default=None,
            help="the law analysed (default the scenario's): a registered kind with a "
            "linearization",
        )  # fmt: skip
    arm.add_argument(
        "--set", action="append", metavar="KEY=VALUE", default=[],
        help="override a scenario entry (repeatable)",
    )  # fmt: skip
    add_robot_option(arm)
    add_protocol_option(arm)
    add_engine_option(
        arm, "the physics engine whose contact is analysed (default: the scenario's "
        "world.engine, else pybullet)",
    )  # fmt: skip


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``border``."""
    p = subparsers.add_parser(
        "border",
        help="the stability borders in k_e of one controller (n, delta)",
        description="The first unstable environment stiffness above --ke-min and the stable "
        "intervals up to --ke-max of the switched system (sampled by default, as 'stability'), "
        f"found by a log-spaced scan and bisection of every crossing of rho = 1 to a relative "
        f"tolerance of {_RTOL:g}. An interval narrower than one scan step (about 6 %) can "
        "be missed. With --scenario, the arm in contact with the table (the first unstable "
        "stiffness of the surface the probe presses: the table's or a patch's).",
    )
    p.add_argument(
        "--n", type=bounded("n"), default=None,
        help=flag_help("n", "duty cycle n", "0.5, or the scenario's"),
    )  # fmt: skip
    add_delta_option(p)
    p.add_argument(
        "--ke-min",
        type=bounded("ke_max"),
        default=1.0,
        help=flag_help("ke_max", "smallest k_e examined", 1),
    )
    p.add_argument(
        "--ke-max",
        type=bounded("ke_max"),
        default=1e7,
        help=flag_help("ke_max", "largest k_e examined", 1e7),
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar (with --scenario)")
    add_arm_options(p, controller=True)
    add_analysis_options(p)
    p.set_defaults(handler=_border)
