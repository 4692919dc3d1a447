"""``unified-ic stability-map``: stability borders over (n, k_e) for several delta."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from unified_ic.casestudy.parameters import CaseStudyParameters
from unified_ic.cli.arguments import MAX_AXIS_POINTS, MAX_GRID_POINTS, bounded, fail, flag_help
from unified_ic.cli.border import (
    add_arm_options,
    arm_model,
    on_engine,
    question,
    refuse_arm_options,
    warn,
)
from unified_ic.cli.output import output_target, print_json
from unified_ic.cli.parameters import check_whole_samples
from unified_ic.cli.stability import add_analysis_options, analysis_parameters, quiet_floating_point
from unified_ic.validation import format_number

if TYPE_CHECKING:
    from unified_ic.analysis import StabilityMap

__all__ = ["register"]

_PLOT_SUFFIXES = (".png", ".pdf", ".svg")
_CHUNKS = 50  # progress steps of a large map
_CHUNKED_FROM = 1_000_000  # grid points; smaller maps are computed in one call
_BATCH = 1_000_000  # (n, delta) pairs per stiffness in one call


def _check_grid(args: argparse.Namespace) -> None:
    if len(args.delta) > MAX_AXIS_POINTS:
        fail(
            args.prog,
            f"argument --delta: {len(args.delta)} values are not allowed: "
            f"expected at most {MAX_AXIS_POINTS}",
        )
    axes = {"--n-points": args.n_points, "--ke-points": args.ke_points, "--delta": len(args.delta)}
    total = math.prod(axes.values())
    if total > MAX_GRID_POINTS:
        option = max(axes, key=lambda name: axes[name])
        fail(
            args.prog,
            f"argument {option}: {axes[option]} is not allowed: the grid --n-points x "
            f"--ke-points x (number of --delta) = {' x '.join(map(str, axes.values()))} = "
            f"{total} points, at most {MAX_GRID_POINTS} are allowed",
        )
    if args.ke_min >= args.ke_max:
        fail(
            args.prog,
            f"argument --ke-max: {args.ke_max:g} is not allowed: "
            f"expected > --ke-min = {args.ke_min:g}",
        )
    if args.ke_scale == "log" and args.ke_min <= 0.0:
        fail(
            args.prog,
            f"argument --ke-min: {args.ke_min:g} is not allowed: expected > 0 with --ke-scale log",
        )
    if args.out is None:
        return
    if Path(args.out).suffix.lower() not in _PLOT_SUFFIXES:
        fail(
            args.prog,
            f"argument --out: {args.out} is not allowed: "
            f"expected a file ending in {', '.join(_PLOT_SUFFIXES)}",
        )
    for option, count in (("--n-points", args.n_points), ("--ke-points", args.ke_points)):
        if count < 2:
            fail(
                args.prog,
                f"argument {option}: {count} is not allowed with --out: the figure's "
                "contours need at least 2 points on each axis",
            )


def _stability_map(args: argparse.Namespace) -> int:
    args.delta = list(dict.fromkeys(args.delta))  # a repeated delta is computed once
    _check_grid(args)
    arm = None
    if args.scenario is not None:
        arm = arm_model(args)
        dt = arm.spec.dt
    else:
        refuse_arm_options(args)
        params = analysis_parameters(args)
        dt = params.dt
    for delta in args.delta:
        check_whole_samples(args, "delta", delta, dt, period="world.dt" if arm else "--dt")
    if args.ke_scale == "log":
        stiffnesses = np.logspace(math.log10(args.ke_min), math.log10(args.ke_max), args.ke_points)
    else:
        stiffnesses = np.linspace(args.ke_min, args.ke_max, args.ke_points)
    ns = np.linspace(0.0, 1.0, args.n_points)
    with output_target(args.prog, args.out, directory=False) as temporary:
        with quiet_floating_point():
            if arm is not None:
                from unified_ic.progress import progress_bar

                with progress_bar(
                    total=len(stiffnesses), desc="stability map", unit="k_e", delay=1.0,
                    disable=args.quiet,
                ) as bar:  # fmt: skip
                    smap = arm.stability_map(
                        ns, stiffnesses, np.array(args.delta), progress=bar.update
                    )
                admittance = _limit_line(smap.admittance_limit) or (
                    "plain admittance: no stable-to-unstable border on the grid"
                )
                title = (
                    f"{arm.spec.name}: predicted borders ρ(Φ) = 1 (arm, linearized in contact"
                    f"{on_engine(arm.spec)}; k_e: {arm.pressed.key})"
                )
            else:
                smap = _chunked_map(
                    args.delta, ns, stiffnesses, params, progress=not args.quiet,
                    analysis=args.analysis,
                )  # fmt: skip
                admittance = _admittance_verdict(smap, params, args.analysis)
                title = f"stability borders ρ(Φ) = 1 ({args.analysis} analysis)"
        if temporary is not None:  # matplotlib is imported only to draw (1.9 s of 3.8 s)
            from unified_ic.casestudy.plots import plot_stability_map

            plot_stability_map(smap, temporary, title, log_stiffness=args.ke_scale == "log")
    if arm is not None:
        warn(args.prog, arm)
    if args.json:
        where = {}
        if arm is not None:
            where = {"scenario": arm.spec.name, "engine": arm.spec.engine, **question(arm)}
        print_json({"analysis": args.analysis, **where, **smap.to_dict()})
        return 0
    border = smap.first_unstable_stiffness()
    if arm is not None:
        print(f"{arm.spec.name}: k_e is {arm.pressed.key} (the {arm.pressed.name} under the probe)")
    print(admittance)
    overflowed = int(np.count_nonzero(~np.isfinite(smap.spectral_radius)))
    if overflowed:
        print(f"  rho(Phi) overflows at {overflowed} grid points, which count as unstable")
    shown = np.unique(np.linspace(0, len(smap.ns) - 1, 6).round().astype(int))
    for i, delta in enumerate(smap.deltas):
        samples = ", ".join(f"n={smap.ns[j]:.2f}: {border[i, j]:.4g}" for j in shown)
        print(
            f"delta = {delta * 1e3:g} ms: {smap.stable[i].mean():.1%} of grid stable; "
            f"first unstable k_e [N/m] {samples}"
        )
    if args.out is not None:
        print(f"wrote {args.out}")
    return 0


def _chunked_map(
    deltas: list[float],
    ns: np.ndarray,
    stiffnesses: np.ndarray,
    params: CaseStudyParameters,
    *,
    progress: bool,
    parts: int | None = None,
    analysis: str = "continuous",
) -> StabilityMap:
    """``case_study_map`` in pieces, with a progress bar: ``parts`` pieces of the (ascending)
    stiffness grid (default: 1 for a small grid), and groups of delta so that one call
    batches at most ``_BATCH`` (n, delta) pairs per stiffness (bounded memory).

    Every grid point is computed exactly as in one call; the plain-admittance limit (which
    depends on k_e only) is the first stable -> unstable change in stiffness order, inside a
    piece or between two."""
    from unified_ic.analysis import StabilityMap
    from unified_ic.casestudy.stability import case_study_map
    from unified_ic.progress import progress_bar

    if parts is None:
        parts = _CHUNKS if len(deltas) * len(ns) * len(stiffnesses) >= _CHUNKED_FROM else 1
    pieces = np.array_split(stiffnesses, min(parts, len(stiffnesses)))
    count = min(len(deltas), math.ceil(len(deltas) * len(ns) / _BATCH))
    groups = np.array_split(np.asarray(deltas, dtype=float), count)
    bar = progress_bar(
        total=len(groups) * len(pieces),
        desc="stability map",
        unit="part",
        delay=1.0,
        disable=not progress,
    )
    with bar:
        rows = []
        for group in groups:
            rows.append(
                [case_study_map(group, ns, piece, params, analysis=analysis) for piece in pieces]
            )
            bar.update(len(pieces))
    limit = math.nan
    for index, part in enumerate(rows[0]):
        if math.isfinite(part.admittance_limit):
            limit = part.admittance_limit
            break
        if index + 1 < len(pieces):
            between = np.array([pieces[index][-1], pieces[index + 1][0]])
            gap = case_study_map(
                deltas[:1], ns[:1], between, params, analysis=analysis
            ).admittance_limit
            if math.isfinite(gap):
                limit = gap
                break
    radius = np.concatenate(
        [np.concatenate([part.spectral_radius for part in row], axis=2) for row in rows], axis=0
    )
    d_values = np.concatenate([row[0].deltas for row in rows])
    return StabilityMap(d_values, rows[0][0].ns, stiffnesses.astype(float), radius, limit)


def _limit_line(limit: float) -> str:
    return f"plain admittance stable up to k_e = {limit:.4g} N/m" if math.isfinite(limit) else ""


def _admittance_verdict(smap: StabilityMap, params: CaseStudyParameters, analysis: str) -> str:
    """The plain-admittance line of the text output."""
    from unified_ic.casestudy.stability import analysed_system

    line = _limit_line(smap.admittance_limit)
    if line:
        return line
    ends = [
        analysed_system(float(k), params, analysis).admittance_is_stable()
        for k in (smap.stiffnesses[0], smap.stiffnesses[-1])
    ]
    if all(ends):
        return "plain admittance stable on the whole grid"
    if not any(ends):
        return "plain admittance unstable on the whole grid"
    return (
        "plain admittance unstable at the smallest k_e and stable at the largest "
        "(no stable-to-unstable border on the grid)"
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``stability-map``."""
    p = subparsers.add_parser(
        "stability-map",
        help="stability borders over (n, k_e) for several delta",
        description="Spectral radius of the monodromy matrix on a grid of n x k_e for each "
        "delta, computed in batches: by default of the sampled system (as 'stability'), with "
        "--analysis continuous the paper's Figs. 5 and 6. At most "
        f"{format_number(MAX_GRID_POINTS)} grid points and {MAX_AXIS_POINTS} per axis.",
    )
    p.add_argument(
        "--delta",
        type=bounded("delta"),
        nargs="+",
        required=True,
        help=flag_help("delta", "switching periods, whole numbers of samples"),
    )
    p.add_argument(
        "--n-points",
        type=bounded("n_points"),
        default=101,
        help=flag_help("n_points", "grid points in n", 101),
    )
    p.add_argument(
        "--ke-min",
        type=bounded("ke_min"),
        default=1e2,
        help=flag_help("ke_min", "smallest k_e", 100),
    )
    p.add_argument(
        "--ke-max",
        type=bounded("ke_max"),
        default=1e6,
        help=flag_help("ke_max", "largest k_e", 1e6),
    )
    p.add_argument(
        "--ke-points",
        type=bounded("ke_points"),
        default=200,
        help=flag_help("ke_points", "grid points in k_e", 200),
    )
    p.add_argument("--ke-scale", choices=("log", "linear"), default="log", help="k_e spacing")
    p.add_argument("--out", help="write the map as a figure (.png, .pdf or .svg)")
    p.add_argument("--json", action="store_true", help="print the map as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_arm_options(p, controller=False)
    add_analysis_options(p)
    p.set_defaults(handler=_stability_map)
