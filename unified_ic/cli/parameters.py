"""The case study's parameter options of the 1-DoF commands, and the check that a time is a
whole number of samples."""

from __future__ import annotations

import argparse

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.cli.arguments import bounded, fail, flag_help
from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import format_number, samples_in

__all__ = [
    "ANALYSIS_PARAMETERS",
    "OPTION_NAMES",
    "add_parameter_options",
    "case_parameters",
    "check_whole_samples",
    "parameter_summary",
]


#: The parameters of the nominal switched system (the options of the analysis commands).
ANALYSIS_PARAMETERS = ("m", "m_hat", "k_p", "k_d", "M_d", "K_d", "D_d", "dt")

#: Case-study parameter -> (option, help, default in words when derived).
_PARAMETERS = {
    "m": ("--m", "plant mass m", None),
    "m_hat": ("--m-hat", "controller's mass estimate m_hat", None),
    "c_v": ("--cv", "viscous friction c_v", None),
    "F_c": ("--Fc", "Coulomb friction F_c", None),
    "k_p": ("--kp", "position-loop stiffness k_p", None),
    "k_d": ("--kd", "position-loop damping k_d", "2*0.7*sqrt(k_p m)"),
    "M_d": ("--Md", "desired inertia M_d", "m_hat"),
    "K_d": ("--Kd", "desired stiffness K_d", None),
    "D_d": ("--Dd", "desired damping D_d", "2*0.7*sqrt(K_d M_d)"),
    "dt": ("--dt", "controller sampling period", None),
    "delay": ("--delay", "force measurement delay T_d, a whole number of samples", None),
    "noise_power": ("--noise-power", "force noise power", None),
    "handover_time": (
        "--handover",
        "the hybrid's handover to impedance at a switch back (0: a jump)",
        None,
    ),
}

#: Library parameter names -> the option a user typed (for error messages).
OPTION_NAMES = {name: option for name, (option, _, _) in _PARAMETERS.items()} | {
    "n": "--n",
    "delta": "--delta",
    "k_e": "--ke",
    "duration": "--duration",
}


def add_parameter_options(
    parser: argparse.ArgumentParser,
    names: tuple[str, ...],
    *,
    nominal: bool = False,
    ranges: dict[str, str] | None = None,
    title: str | None = None,
) -> None:
    """Add the case-study parameter options ``names`` (defaults: Section IV-A, or its ideal
    model if ``nominal``). ``ranges`` maps a parameter to another key of :data:`RANGES`;
    ``title`` replaces the group's title."""
    if title is None:
        title = (
            "ideal model and gains (defaults: Section IV-A without friction, noise or delay, "
            "m_hat = m)"
            if nominal
            else "model and gains (defaults: Section IV-A)"
        )
    group = parser.add_argument_group(title)
    base = NOMINAL.nominal() if nominal else NOMINAL
    for name in names:
        option, text, derived = _PARAMETERS[name]
        if nominal and name == "m_hat":
            derived = "m"
        key = (ranges or {}).get(name, name)
        default = derived if derived is not None else getattr(base, name)
        group.add_argument(
            option, dest=name, type=bounded(key), default=None, help=flag_help(key, text, default)
        )


def case_parameters(
    args: argparse.Namespace, names: tuple[str, ...], *, nominal: bool
) -> CaseStudyParameters:
    """The case-study parameters with the options the user gave (``nominal``: the ideal
    model of the analysis, where ``m_hat`` follows ``m``)."""
    overrides = {name: getattr(args, name) for name in names if getattr(args, name) is not None}
    base = NOMINAL.nominal() if nominal else NOMINAL
    if nominal and "m" in overrides and "m_hat" not in overrides:
        overrides["m_hat"] = overrides["m"]
    try:
        return base.with_overrides(**overrides)
    except InvalidParameterError as error:
        if error.name == "delay" and args.delay is None:
            default = format_number(float(error.value))  # type: ignore[arg-type]
            fail(
                args.prog,
                f"argument --dt: {format_number(args.dt)} is not allowed: the default delay "
                f"{default} s is not a whole number of samples of --dt {format_number(args.dt)} "
                "s (give --delay too)",
            )
        option = OPTION_NAMES.get(error.name, error.name)
        fail(
            args.prog, f"argument {option}: {error.value} is not allowed: expected {error.allowed}"
        )


def check_whole_samples(
    args: argparse.Namespace,
    name: str,
    value: float,
    dt: float,
    *,
    given: bool = True,
    period: str = "--dt",
) -> int:
    """Samples of ``dt`` in ``value`` (option ``name``); exit 2 unless a whole number.

    ``given`` is False when ``value`` is a default: then ``period`` (the option or scenario
    key that sets ``dt``) is the one to blame.
    """
    option = OPTION_NAMES[name]
    try:
        return samples_in(name, value, dt)
    except InvalidParameterError:
        if given:
            fail(
                args.prog,
                f"argument {option}: {format_number(value)} is not allowed: expected a positive "
                f"whole number of samples of {period} {format_number(dt)} s",
            )
        fail(
            args.prog,
            f"argument {period}: {format_number(dt)} is not allowed: the default {option} "
            f"{format_number(value)} s is not a whole number of samples of {period} "
            f"{format_number(dt)} s (give {option} too)",
        )


def parameter_summary(params: CaseStudyParameters) -> dict[str, float]:
    """The effective model and gains of the analysis (with its delay and the plant's
    viscous friction, zero in the continuous analysis)."""
    return {
        "m": params.m,
        "m_hat": params.m_hat,
        "k_p": params.k_p,
        "k_d": params.position_damping,
        "M_d": params.desired_inertia,
        "K_d": params.K_d,
        "D_d": params.desired_damping,
        "dt": params.dt,
        "c_v": params.c_v,
        "delay": params.delay,
    }
