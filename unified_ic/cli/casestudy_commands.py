"""Commands on the paper's 1-DoF case study: stability, stability-map, sim1d, paper."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.cli.arguments import (
    OPTION_NAMES,
    add_parameter_options,
    fail,
    fraction,
    nonnegative,
    parameter_overrides,
    positive,
    positive_int,
    seed,
)
from unified_ic.exceptions import InvalidParameterError
from unified_ic.outputs import atomic_directory, atomic_file
from unified_ic.validation import samples_in

__all__ = ["register"]

_ANALYSIS_PARAMETERS = ("m", "m_hat", "k_p", "k_d", "M_d", "K_d", "D_d", "dt")
_SIM_PARAMETERS = (*_ANALYSIS_PARAMETERS, "c_v", "F_c", "delay", "noise_power")
_PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _parameters(
    args: argparse.Namespace, names: tuple[str, ...], *, nominal: bool
) -> CaseStudyParameters:
    overrides = parameter_overrides(args, names)
    base = NOMINAL.nominal() if nominal else NOMINAL
    if nominal and "m" in overrides and "m_hat" not in overrides:
        overrides["m_hat"] = overrides["m"]
    try:
        return base.with_overrides(**overrides)
    except InvalidParameterError as error:
        _fail_parameter(args, error)


def _fail_parameter(args: argparse.Namespace, error: InvalidParameterError) -> NoReturn:
    option = OPTION_NAMES.get(error.name, error.name)
    fail(args.prog, f"argument {option}: {error.value} is not allowed: expected {error.allowed}")


def _check_delta(args: argparse.Namespace, delta: float, dt: float) -> None:
    try:
        samples_in("delta", delta, dt)
    except InvalidParameterError as error:
        _fail_parameter(args, error)


def _json(data: object) -> str:
    return json.dumps(
        data, indent=2, default=lambda v: v.item() if isinstance(v, np.generic) else str(v)
    )


# -- stability -------------------------------------------------------------------------
def _stability(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.stability import case_study_system

    params = _parameters(args, _ANALYSIS_PARAMETERS, nominal=True)
    _check_delta(args, args.delta, params.dt)
    system = case_study_system(args.ke, params)
    monodromy = system.monodromy(args.n, args.delta)
    eigenvalues = np.linalg.eigvals(monodromy)
    radius = float(np.max(np.abs(eigenvalues)))
    result: dict[str, object] = {
        "n": args.n,
        "delta_s": args.delta,
        "ke_N_per_m": args.ke,
        "spectral_radius": radius,
        "stable": radius < 1.0,
        "monodromy_eigenvalues": [[float(z.real), float(z.imag)] for z in eigenvalues],
        "discrete_equivalent_max_real_part": math.log(radius) / args.delta if radius > 0 else None,
        "impedance_stable": system.impedance_is_stable(),
        "plain_admittance_stable": system.admittance_is_stable(),
        "parameters": _parameter_summary(params),
    }
    if args.json:
        print(_json(result))
    else:
        verdict = "stable" if radius < 1.0 else "UNSTABLE"
        print(
            f"n = {args.n:g}, delta = {args.delta:g} s, k_e = {args.ke:g} N/m: "
            f"spectral radius {radius:.6f} -> {verdict}"
        )
        print(
            f"  max Re(eig(A_eq)) = {result['discrete_equivalent_max_real_part']:.4g} 1/s; "
            f"plain impedance {'stable' if result['impedance_stable'] else 'unstable'}, "
            f"plain admittance {'stable' if result['plain_admittance_stable'] else 'unstable'}"
        )
    return 0


def _parameter_summary(params: CaseStudyParameters) -> dict[str, float]:
    return {
        "m": params.m,
        "m_hat": params.m_hat,
        "k_p": params.k_p,
        "k_d": params.position_damping,
        "M_d": params.desired_inertia,
        "K_d": params.K_d,
        "D_d": params.desired_damping,
        "dt": params.dt,
    }


# -- stability-map ---------------------------------------------------------------------
def _stability_map(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.plots import plot_stability_map
    from unified_ic.casestudy.stability import case_study_map

    params = _parameters(args, _ANALYSIS_PARAMETERS, nominal=True)
    for delta in args.delta:
        _check_delta(args, delta, params.dt)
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
    if args.out is not None and Path(args.out).suffix.lower() not in _PLOT_SUFFIXES:
        fail(
            args.prog,
            f"argument --out: {args.out} is not allowed: "
            f"expected a file ending in {', '.join(_PLOT_SUFFIXES)}",
        )
    if args.ke_scale == "log":
        stiffnesses = np.logspace(math.log10(args.ke_min), math.log10(args.ke_max), args.ke_points)
    else:
        stiffnesses = np.linspace(args.ke_min, args.ke_max, args.ke_points)
    smap = case_study_map(args.delta, np.linspace(0.0, 1.0, args.n_points), stiffnesses, params)
    if args.out is not None:
        with atomic_file(Path(args.out)) as temporary:
            plot_stability_map(
                smap, temporary, "stability borders ρ(Φ) = 1", log_stiffness=args.ke_scale == "log"
            )
    if args.json:
        print(_json(smap.to_dict()))
    else:
        border = smap.first_unstable_stiffness()
        print(f"plain admittance stable up to k_e = {smap.admittance_limit:.4g} N/m ")
        for i, delta in enumerate(smap.deltas):
            fractions = smap.stable[i].mean()
            samples = ", ".join(
                f"n={smap.ns[j]:.2f}: {border[i, j]:.4g}"
                for j in np.linspace(0, len(smap.ns) - 1, 6).astype(int)
            )
            print(
                f"delta = {delta * 1e3:g} ms: {fractions:.1%} of grid stable; "
                f"first unstable k_e [N/m] {samples}"
            )
        if args.out is not None:
            print(f"wrote {args.out}")
    return 0


# -- sim1d -----------------------------------------------------------------------------
def _sim1d(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.plots import plot_response
    from unified_ic.casestudy.runs import run_step_response

    params = _parameters(args, _SIM_PARAMETERS, nominal=False)
    _check_delta(args, args.delta, params.dt)
    try:
        samples_in("duration", args.duration, params.dt)
    except InvalidParameterError as error:
        _fail_parameter(args, error)
    run = run_step_response(
        args.controller,
        args.ke,
        params,
        n=args.n,
        delta=args.delta,
        duration=args.duration,
        seed=args.seed,
        substeps=args.substeps,
    )
    summary = run.metrics() | {
        "parameters": _parameter_summary(params)
        | {
            "c_v": params.c_v,
            "F_c": params.F_c,
            "delay": params.delay,
            "noise_power": params.noise_power,
        }
    }
    if args.out is not None:
        with atomic_directory(Path(args.out)) as staging:
            arrays: dict[str, Any] = {"x_ref": run.x_ref, **run.log.arrays()}
            np.savez_compressed(staging / "log.npz", **arrays)
            (staging / "summary.json").write_text(_json(summary))
            plot_response(run, staging / "response.png")
    if args.json:
        print(_json(summary))
    else:
        state = (
            "diverged"
            if summary["diverged"]
            else ("stable" if summary["stable"] else "did not settle")
        )
        print(
            f"{args.controller} at k_e = {args.ke:g} N/m: {state}; steady-state error "
            f"{summary['steady_state_error']:+.5f}, "
            f"max |deviation| {summary['max_abs_deviation']:.4f} "
            f"(normalized by x_ref,final = {run.x_ref_final:.4g} m)"
        )
        if args.out is not None:
            print(f"wrote {args.out}/log.npz, summary.json, response.png")
    return 0


# -- paper -----------------------------------------------------------------------------
def _paper(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.figures import FIGURE_FILES, paper_figures

    out = Path(args.out)
    with atomic_directory(out) as staging:
        paper_figures(staging, seed=args.seed, jobs=args.jobs, progress=not args.quiet)
    print(f"wrote {len(FIGURE_FILES)} figures and metrics.json to {out}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the case-study commands to the main parser."""
    p = subparsers.add_parser(
        "stability",
        help="spectral radius of the nominal switched system (Theorem 1)",
        description="Decide exponential stability of the nominal (ideal) switched system of "
        "Section III-C by the spectral radius of the monodromy matrix (16): A_eq of (18) is "
        "Hurwitz iff rho < 1.",
    )
    p.add_argument("--n", type=fraction, default=0.5, help="duty cycle n in [0, 1] (default 0.5)")
    p.add_argument(
        "--delta", type=positive, default=0.02, help="switching period [s] (default 0.02)"
    )
    p.add_argument(
        "--ke", type=nonnegative, default=3200.0, help="environment stiffness [N/m] (default 3200)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_parameter_options(p, _ANALYSIS_PARAMETERS)
    p.set_defaults(handler=_stability)

    p = subparsers.add_parser(
        "stability-map",
        help="stability borders over (n, k_e) for several delta",
        description="Spectral radius of the monodromy matrix on a grid of n x k_e for each "
        "delta (Figs. 5 and 6), computed in batches.",
    )
    p.add_argument("--delta", type=positive, nargs="+", required=True, help="switching periods [s]")
    p.add_argument(
        "--n-points", type=positive_int, default=101, help="grid points in n (default 101)"
    )
    p.add_argument(
        "--ke-min", type=nonnegative, default=1e2, help="smallest k_e [N/m] (default 100)"
    )
    p.add_argument("--ke-max", type=positive, default=1e6, help="largest k_e [N/m] (default 1e6)")
    p.add_argument(
        "--ke-points", type=positive_int, default=200, help="grid points in k_e (default 200)"
    )
    p.add_argument("--ke-scale", choices=("log", "linear"), default="log", help="k_e spacing")
    p.add_argument("--out", help="write the map as a figure (.png, .pdf or .svg)")
    p.add_argument("--json", action="store_true", help="print the map as JSON")
    add_parameter_options(p, _ANALYSIS_PARAMETERS)
    p.set_defaults(handler=_stability_map)

    from unified_ic.casestudy.runs import CONTROLLER_KINDS, SETTLE_TOLERANCE

    p = subparsers.add_parser(
        "sim1d",
        help="simulate the case-study step response (Section IV-C)",
        description="Step of x_0 from 0 to 1 m on the 1-DoF plant (26)-(27) with friction, "
        "force delay and noise (Section IV-A). 'stable' is false when the run diverges or when "
        f"its normalized deviation still varies by more than {SETTLE_TOLERANCE:g} peak to peak "
        "over the last 0.5 s.",
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        required=True,
        help="controller (adaptive: n = 1 - k_e/2500)",
    )
    p.add_argument("--ke", type=nonnegative, required=True, help="environment stiffness [N/m]")
    p.add_argument("--n", type=fraction, default=0.5, help="duty cycle of the hybrid (default 0.5)")
    p.add_argument(
        "--delta", type=positive, default=0.02, help="switching period [s] (default 0.02)"
    )
    p.add_argument("--duration", type=positive, default=3.0, help="simulated time [s] (default 3)")
    p.add_argument("--seed", type=seed, default=0, help="seed of the force noise (default 0)")
    p.add_argument(
        "--substeps", type=positive_int, default=1, help="plant integration pieces per sample"
    )
    p.add_argument("--out", help="directory for log.npz, summary.json and response.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_parameter_options(p, _SIM_PARAMETERS)
    p.set_defaults(handler=_sim1d)

    p = subparsers.add_parser(
        "paper",
        help="write the case-study figures 5-15 and metrics.json",
        description="Reproduce the figures of Sections IV-B and IV-C as PNG files "
        "plus metrics.json.",
    )
    p.add_argument(
        "--out", default="results/paper", help="output directory (default results/paper)"
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the force noise (default 0)")
    p.add_argument(
        "--jobs", type=int, default=-1, help="parallel processes (joblib; default all cores)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_paper)
