"""``unified-ic sim1d``: the case-study step response (Section IV-C)."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from unified_ic.casestudy.parameters import CaseStudyParameters
from unified_ic.cli.arguments import MAX_SAMPLES, bounded, fail, flag_help, seed
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.parameters import (
    ANALYSIS_PARAMETERS,
    add_parameter_options,
    case_parameters,
    check_whole_samples,
    parameter_summary,
)
from unified_ic.outputs import json_text
from unified_ic.validation import format_number

__all__ = ["register"]

SIM_PARAMETERS = (*ANALYSIS_PARAMETERS, "c_v", "F_c", "delay", "noise_power", "handover_time")
_DEFAULT_N, _DEFAULT_DELTA, _DEFAULT_DURATION = 0.5, 0.02, 3.0


def _kinds(switches: bool = False, fixed: bool = False) -> list[str]:
    """The registered kinds (that switch, or that take a fixed duty cycle)."""
    from unified_ic.scenarios.kinds import controller_kind, controller_kinds

    kinds = [controller_kind(name) for name in controller_kinds()]
    return [
        k.name for k in kinds if (k.switches or not switches) and (k.fixed_duty_cycle or not fixed)
    ]


def _settings(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The kinds' own settings of ``--set controller.KIND.KEY=VALUE`` (checked by the
    case study's controller table as a scenario's)."""
    from unified_ic.scenarios.schema import parse_value

    settings: dict[str, dict[str, Any]] = {}
    for item in args.set:
        key, sep, text = item.partition("=")
        parts = key.strip().split(".")
        if not sep or len(parts) != 3 or parts[0] != "controller" or not text.strip():
            fail(
                args.prog,
                f"argument --set: {item!r} is not allowed: expected controller.KIND.KEY=VALUE, "
                "a setting of a controller kind (e.g. controller.adaptive.stiffness=estimated)",
            )
        settings.setdefault(parts[1], {})[parts[2]] = parse_value(text.strip())
    return settings


def _check(args: argparse.Namespace, params: CaseStudyParameters) -> tuple[float, int]:
    """Cross-option checks; returns the duration and its number of samples."""
    if args.n is not None and args.controller not in _kinds(fixed=True):
        fail(
            args.prog,
            f"argument --n: {format_number(args.n)} is not allowed: --n applies only to "
            f"--controller {', '.join(_kinds(fixed=True))} (not {args.controller})",
        )
    if args.delta is not None and args.controller not in _kinds(switches=True):
        fail(
            args.prog,
            f"argument --delta: {format_number(args.delta)} is not allowed: --delta applies "
            f"only to --controller {', '.join(_kinds(switches=True))} (not {args.controller})",
        )
    if args.controller in _kinds(switches=True):
        delta = _DEFAULT_DELTA if args.delta is None else args.delta
        check_whole_samples(args, "delta", delta, params.dt, given=args.delta is not None)
    duration = _DEFAULT_DURATION if args.duration is None else args.duration
    samples = check_whole_samples(
        args, "duration", duration, params.dt, given=args.duration is not None
    )
    if samples > MAX_SAMPLES:
        fail(
            args.prog,
            f"argument --duration: {format_number(duration)} is not allowed: expected at most "
            f"{format_number(MAX_SAMPLES)} samples of --dt {format_number(params.dt)} s "
            f"(--duration <= {format_number(MAX_SAMPLES * params.dt)} s)",
        )
    return duration, samples


def _sim1d(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.plots import plot_response
    from unified_ic.casestudy.runs import run_step_response
    from unified_ic.progress import progress_bar

    params = case_parameters(args, SIM_PARAMETERS, nominal=False)
    duration, samples = _check(args, params)
    with output_target(args.prog, args.out, directory=True) as staging:
        with progress_bar(
            total=samples, desc="sim1d", unit="sample", delay=1.0, disable=args.quiet
        ) as bar:
            run = run_step_response(
                args.controller,
                args.ke,
                params,
                n=_DEFAULT_N if args.n is None else args.n,
                delta=_DEFAULT_DELTA if args.delta is None else args.delta,
                duration=duration,
                seed=args.seed,
                settings=_settings(args),
                progress=bar.update,
            )
        summary = run.metrics() | {
            "parameters": parameter_summary(params)
            | {"F_c": params.F_c, "noise_power": params.noise_power}
        }
        if staging is not None:
            arrays: dict[str, Any] = {"x_ref": run.x_ref, **run.log.arrays()}
            np.savez_compressed(staging / "log.npz", **arrays)
            (staging / "summary.json").write_text(json_text(summary) + "\n")
            plot_response(run, staging / "response.png")
    if args.json:
        print_json(summary)
        return 0
    state = (
        "diverged" if summary["diverged"] else ("stable" if summary["stable"] else "did not settle")
    )

    def number(key: str, form: str) -> str:
        value = summary[key]
        finite = isinstance(value, float | int) and math.isfinite(value)
        return format(value, form) if finite else "n/a"

    print(
        f"{args.controller} at k_e = {args.ke:g} N/m: {state}; steady-state error "
        f"{number('steady_state_error', '+.5f')}, "
        f"max |deviation| {number('max_abs_deviation', '.4f')} "
        f"(normalized by x_ref,final = {run.x_ref_final:.4g} m)"
    )
    if args.out is not None:
        print(f"wrote {args.out}/log.npz, summary.json, response.png")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sim1d``."""
    from unified_ic.casestudy.parameters import SETTLE_TOLERANCE

    p = subparsers.add_parser(
        "sim1d",
        help="simulate the case-study step response (Section IV-C)",
        description="Step of x_0 from 0 to 1 m on the 1-DoF plant (26)-(27) with friction, "
        "force delay and noise (Section IV-A). 'stable' is false when the run diverges or when "
        f"its normalized deviation still varies by more than {SETTLE_TOLERANCE:g} peak to peak "
        f"over the last 0.5 s. At most {format_number(MAX_SAMPLES)} samples.",
    )
    p.add_argument(
        "--controller",
        choices=_kinds(),
        required=True,
        help="a controller kind of the registry (adaptive: n = 1 - k_e/2500 with k_e known; "
        "--set controller.adaptive.stiffness=estimated estimates it online)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="controller.KIND.KEY=VALUE",
        help="a setting of a controller kind's own table, as in a scenario (repeatable)",
    )
    p.add_argument(
        "--ke",
        type=bounded("k_e"),
        required=True,
        help=flag_help("k_e", "environment stiffness k_e"),
    )
    p.add_argument(
        "--n",
        type=bounded("n"),
        default=None,
        help=flag_help("n", "duty cycle n, only for --controller hybrid", _DEFAULT_N),
    )
    p.add_argument(
        "--delta",
        type=bounded("delta"),
        default=None,
        help=flag_help(
            "delta", "switching period of the hybrid and adaptive controllers", _DEFAULT_DELTA
        ),
    )
    p.add_argument(
        "--duration",
        type=bounded("duration"),
        default=None,
        help=flag_help("duration", "simulated time", _DEFAULT_DURATION),
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the force noise (default 0)")
    p.add_argument("--out", help="folder for log.npz, summary.json and response.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_parameter_options(p, SIM_PARAMETERS, ranges={"K_d": "K_d_sim"})
    p.set_defaults(handler=_sim1d)
