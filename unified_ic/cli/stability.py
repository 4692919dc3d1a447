"""``unified-ic stability``: the spectral radius of the switched system, sampled (the
controllers as they run, by default) or continuous (the paper's (16)-(18)); and the options
and model that ``stability``, ``stability-map`` and ``border`` share."""

from __future__ import annotations

import argparse
import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

from unified_ic.cli.arguments import bounded, fail, flag_help
from unified_ic.cli.output import print_json
from unified_ic.cli.parameters import (
    ANALYSIS_PARAMETERS,
    OPTION_NAMES,
    add_parameter_options,
    case_parameters,
    check_whole_samples,
    parameter_summary,
)
from unified_ic.validation import format_number

if TYPE_CHECKING:
    from unified_ic.casestudy.parameters import CaseStudyParameters

__all__ = [
    "add_analysis_options",
    "add_delta_option",
    "analysis_parameters",
    "quiet_floating_point",
    "register",
]

_DEFAULT_DELTA = 0.02

#: The parameters of the sampled analysis: the continuous one's, the plant's viscous
#: friction and the sensor's delay (the linear part of sim1d's model).
SAMPLED_PARAMETERS = (*ANALYSIS_PARAMETERS, "c_v", "delay", "handover_time")
_NOT_CONTINUOUS = ("c_v", "delay", "handover_time")


def add_delta_option(parser: argparse.ArgumentParser) -> None:
    """``--delta``, one switching period (default 20 ms, or the scenario's)."""
    parser.add_argument(
        "--delta",
        type=bounded("delta"),
        default=None,
        help=flag_help("delta", "switching period, a whole number of samples", _DEFAULT_DELTA),
    )


def add_analysis_options(parser: argparse.ArgumentParser) -> None:
    """``--analysis`` and the model's options, shared by the analysis commands."""
    parser.add_argument(
        "--analysis",
        choices=("sampled", "continuous"),
        default="sampled",
        help="sampled (default): the controllers as they run at --dt, with the force delay "
        "--delay, the zero-order hold, the discrete filter and the reset at the switch sample, "
        "for sim1d's model with the same options (its Coulomb friction and noise are outside "
        "the linear model); continuous: the paper's (16)-(18) on its ideal model (m_hat = m, "
        "no friction, no delay)",
    )
    add_parameter_options(
        parser,
        SAMPLED_PARAMETERS,
        title="model and gains (defaults: Section IV-A, as sim1d; with --analysis continuous "
        "m_hat = m and --cv, --delay, --handover do not apply)",
    )


def analysis_parameters(args: argparse.Namespace) -> CaseStudyParameters:
    """The model of ``args.analysis`` with the options given: sim1d's (Section IV-A) for the
    sampled analysis, the paper's ideal one for the continuous analysis, which has no
    delay or friction (giving them is an error)."""
    if args.analysis == "continuous":
        for name in _NOT_CONTINUOUS:
            value = getattr(args, name)
            if value is not None:
                fail(
                    args.prog,
                    f"argument {OPTION_NAMES[name]}: {format_number(value)} is not allowed with "
                    "--analysis continuous: the paper's continuous analysis has no delay, "
                    "friction or handover (use --analysis sampled)",
                )
        return case_parameters(args, ANALYSIS_PARAMETERS, nominal=True)
    from unified_ic.analysis.sampled_system import MAX_DELAY_SAMPLES

    params = case_parameters(args, SAMPLED_PARAMETERS, nominal=False)
    delayed = round(params.delay / params.dt)
    if delayed > MAX_DELAY_SAMPLES:
        option = "--delay" if args.delay is not None else "--dt"
        value = params.delay if args.delay is not None else params.dt
        fail(
            args.prog,
            f"argument {option}: {format_number(value)} is not allowed: the delay "
            f"{format_number(params.delay)} s is {delayed} samples of --dt "
            f"{format_number(params.dt)} s, and the sampled analysis keeps one state per "
            f"delayed sample (at most {MAX_DELAY_SAMPLES}; give a shorter --delay or a "
            "coarser --dt)",
        )
    return params


@contextmanager
def quiet_floating_point() -> Iterator[None]:
    """Overflow in a violently unstable phase is detected from the result, not warned."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _stability(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.stability import analysed_system

    params = analysis_parameters(args)
    given = args.delta is not None
    if not given:
        args.delta = _DEFAULT_DELTA
    check_whole_samples(args, "delta", args.delta, params.dt, given=given)
    system = analysed_system(args.ke, params, args.analysis)
    with quiet_floating_point():
        monodromy = system.monodromy(args.n, args.delta)
        if not np.all(np.isfinite(monodromy)):
            fail(
                args.prog,
                f"argument --delta: {format_number(args.delta)} is not allowed with these gains: "
                "the monodromy matrix overflows floating point, so rho(Phi) cannot be "
                "computed (try a smaller --delta)",
            )
        eigenvalues = np.linalg.eigvals(monodromy)
        impedance_stable = system.impedance_is_stable()
        admittance_stable = system.admittance_is_stable()
    radius = float(np.max(np.abs(eigenvalues)))
    # Re(eig(A_eq)) = ln|mu| / delta; -inf when Phi underflows to 0
    growth = math.log(radius) / args.delta if radius > 0.0 else -math.inf
    result: dict[str, object] = {
        "analysis": args.analysis,
        "n": args.n,
        "delta_s": args.delta,
        "ke_N_per_m": args.ke,
        "spectral_radius": radius,
        "stable": radius < 1.0,
        "monodromy_eigenvalues": [[float(z.real), float(z.imag)] for z in eigenvalues],
        "discrete_equivalent_max_real_part": growth,
        "impedance_stable": impedance_stable,
        "plain_admittance_stable": admittance_stable,
        "parameters": parameter_summary(params),
    }
    if args.json:
        print_json(result)
        return 0
    verdict = "stable" if radius < 1.0 else "UNSTABLE"
    print(
        f"n = {args.n:g}, delta = {args.delta:g} s, k_e = {args.ke:g} N/m ({args.analysis}): "
        f"spectral radius {radius:.6f} -> {verdict}"
    )
    print(
        f"  max Re(eig(A_eq)) = {growth:.4g} 1/s; "
        f"plain impedance {'stable' if impedance_stable else 'unstable'}, "
        f"plain admittance {'stable' if admittance_stable else 'unstable'}"
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``stability``."""
    p = subparsers.add_parser(
        "stability",
        help="spectral radius of the switched system (Theorem 1), as the controllers run",
        description="Decide exponential stability of the switched system by the spectral "
        "radius of its monodromy matrix over one period delta: rho < 1 iff stable. By default "
        "the sampled system of the controllers as sim1d runs them (with the same options it "
        "predicts sim1d on its linear model); --analysis continuous gives the paper's (16), "
        "where A_eq of (18) is Hurwitz iff rho < 1.",
    )
    p.add_argument("--n", type=bounded("n"), default=0.5, help=flag_help("n", "duty cycle n", 0.5))
    add_delta_option(p)
    p.add_argument(
        "--ke",
        type=bounded("k_e"),
        default=3200.0,
        help=flag_help("k_e", "environment stiffness k_e", 3200),
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_analysis_options(p)
    p.set_defaults(handler=_stability)
