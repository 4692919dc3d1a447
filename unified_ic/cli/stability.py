"""``unified-ic stability``: the spectral radius of the nominal switched system."""

from __future__ import annotations

import argparse
import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from unified_ic.cli.arguments import (
    ANALYSIS_PARAMETERS,
    add_parameter_options,
    bounded,
    case_parameters,
    check_whole_samples,
    fail,
    flag_help,
    parameter_summary,
)
from unified_ic.cli.output import print_json
from unified_ic.validation import format_number

__all__ = ["quiet_floating_point", "register"]

_DEFAULT_DELTA = 0.02


@contextmanager
def quiet_floating_point() -> Iterator[None]:
    """Overflow in a violently unstable phase is detected from the result, not warned."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _stability(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.stability import case_study_system

    params = case_parameters(args, ANALYSIS_PARAMETERS, nominal=True)
    given = args.delta is not None
    if not given:
        args.delta = _DEFAULT_DELTA
    check_whole_samples(args, "delta", args.delta, params.dt, given=given)
    system = case_study_system(args.ke, params)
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
        f"n = {args.n:g}, delta = {args.delta:g} s, k_e = {args.ke:g} N/m: "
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
        help="spectral radius of the nominal switched system (Theorem 1)",
        description="Decide exponential stability of the nominal (ideal) switched system of "
        "Section III-C by the spectral radius of the monodromy matrix (16): A_eq of (18) is "
        "Hurwitz iff rho < 1.",
    )
    p.add_argument("--n", type=bounded("n"), default=0.5, help=flag_help("n", "duty cycle n", 0.5))
    p.add_argument(
        "--delta",
        type=bounded("delta"),
        default=None,
        help=flag_help("delta", "switching period, a whole number of samples", _DEFAULT_DELTA),
    )
    p.add_argument(
        "--ke",
        type=bounded("k_e"),
        default=3200.0,
        help=flag_help("k_e", "environment stiffness k_e", 3200),
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_parameter_options(p, ANALYSIS_PARAMETERS, nominal=True)
    p.set_defaults(handler=_stability)
