"""``unified-ic border``: the stability borders in k_e of one controller (n, delta)."""

from __future__ import annotations

import argparse

from unified_ic.cli.arguments import (
    bounded,
    check_whole_samples,
    fail,
    flag_help,
    parameter_summary,
)
from unified_ic.cli.output import print_json
from unified_ic.cli.stability import (
    add_analysis_options,
    analysis_parameters,
    quiet_floating_point,
)
from unified_ic.validation import format_number

__all__ = ["register"]

_DEFAULT_DELTA = 0.02
_RTOL = 1e-4


def _border(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.stability import case_study_borders

    params = analysis_parameters(args)
    given = args.delta is not None
    delta = args.delta if given else _DEFAULT_DELTA
    check_whole_samples(args, "delta", delta, params.dt, given=given)
    if args.ke_min >= args.ke_max:
        fail(
            args.prog,
            f"argument --ke-max: {format_number(args.ke_max)} is not allowed: expected > "
            f"--ke-min = {format_number(args.ke_min)}",
        )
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
    first = borders.first_unstable_ke
    where = (
        f"stable on the whole range [{args.ke_min:g}, {args.ke_max:g}] N/m"
        if first is None
        else f"first unstable k_e = {first:.6g} N/m"
    )
    print(f"n = {args.n:g}, delta = {delta:g} s ({args.analysis}): {where}")
    intervals = ", ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in borders.stable_intervals)
    print(f"  stable k_e intervals [N/m]: {intervals or 'none'} (relative tolerance {_RTOL:g})")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``border``."""
    p = subparsers.add_parser(
        "border",
        help="the stability borders in k_e of one controller (n, delta)",
        description="The first unstable environment stiffness above --ke-min and the stable "
        "intervals up to --ke-max of the switched system (sampled by default, as 'stability'), "
        f"found by a log-spaced scan and bisection of every crossing of rho = 1 to a relative "
        f"tolerance of {_RTOL:g}. An interval narrower than one scan step (about 6 %) can "
        "be missed.",
    )
    p.add_argument("--n", type=bounded("n"), default=0.5, help=flag_help("n", "duty cycle n", 0.5))
    p.add_argument(
        "--delta",
        type=bounded("delta"),
        default=None,
        help=flag_help("delta", "switching period, a whole number of samples", _DEFAULT_DELTA),
    )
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
    add_analysis_options(p)
    p.set_defaults(handler=_border)
