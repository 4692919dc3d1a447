"""The allowed ranges of every option, validated option types, shared parameter handling.

All numeric options are checked against :data:`RANGES` by the library's own checks
(:func:`unified_ic.validation.check_range`, :func:`~unified_ic.validation.check_integer`);
argparse turns their :class:`~unified_ic.exceptions.InvalidParameterError` into a one-line
error that names the option. Checks that involve several options (whole numbers of samples)
are here too, and the work limits; with :mod:`unified_ic.cli.output` (the ``--out`` checks),
every command rejects bad input with exit status 2 before it computes or writes anything.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import check_integer, check_range, format_number, samples_in

__all__ = [
    "ANALYSIS_PARAMETERS",
    "MAX_AXIS_POINTS",
    "MAX_GRID_POINTS",
    "MAX_JOBS",
    "MAX_SAMPLES",
    "OPTION_NAMES",
    "RANGES",
    "OneLineParser",
    "Range",
    "add_parameter_options",
    "bounded",
    "case_parameters",
    "check_whole_samples",
    "fail",
    "flag_help",
    "jobs",
    "parameter_summary",
    "seed",
]


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


@dataclass(frozen=True)
class Range:
    """Allowed values of an option: [low, high], or (low, high] if ``low_open``."""

    low: float
    high: float
    unit: str = ""
    low_open: bool = False
    integer: bool = False
    note: str = ""  # why, when it is not obvious (appended to the error message)

    def text(self) -> str:
        """The range in words, e.g. ``[1e-6, 1e6] kg``."""
        opening = "(" if self.low_open else "["
        interval = f"{opening}{format_number(self.low)}, {format_number(self.high)}]"
        return f"{interval} {self.unit}".rstrip()


#: Work limits, checked before any computation.
MAX_SAMPLES = 20_000_000  # sim1d: duration / dt
MAX_GRID_POINTS = 20_000_000  # stability-map: n points x k_e points x number of delta
MAX_AXIS_POINTS = 100_001  # stability-map: points on each axis (n, k_e, delta)
MAX_JOBS = 256

_MASS = Range(1e-6, 1e6, "kg")
_STIFFNESS = Range(0.0, 1e9, "N/m")
_DAMPING = Range(0.0, 1e7, "N s/m")
_POINTS = Range(1, MAX_AXIS_POINTS, integer=True)

#: The one place where the allowed range of every numeric option is defined (SI units).
#: They keep the nominal values and everything the paper uses (k_e up to 1e6 N/m in the maps,
#: k_p = 1e6 N/m, dt = 1 ms, delta = 20 ms) and exclude values whose arithmetic overflows.
RANGES: dict[str, Range] = {
    "m": _MASS,
    "m_hat": _MASS,
    "M_d": _MASS,
    "k_p": Range(1e-3, 1e9, "N/m"),
    "K_d": _STIFFNESS,
    "K_d_sim": Range(
        1e-6, 1e9, "N/m", note="sim1d normalizes by x_ref,final = K_d x0 / (K_d + k_e)"
    ),
    "k_e": _STIFFNESS,
    "ke_min": _STIFFNESS,
    "ke_max": Range(0.0, 1e9, "N/m", low_open=True),
    "k_d": _DAMPING,
    "D_d": _DAMPING,
    "c_v": _DAMPING,
    "F_c": Range(0.0, 1e6, "N"),
    "dt": Range(1e-6, 0.1, "s"),
    "delay": Range(0.0, 1.0, "s"),
    "noise_power": Range(0.0, 1e6, "N^2 s"),
    "handover_time": Range(0.0, 10.0, "s"),
    "n": Range(0.0, 1.0),
    "delta": Range(0.0, 100.0, "s", low_open=True),
    "duration": Range(0.0, 1e6, "s", low_open=True),
    "n_points": _POINTS,
    "ke_points": _POINTS,
}


def bounded(name: str) -> Callable[[str], float]:
    """The argparse type of an option: a number in ``RANGES[name]``, checked by the library
    (its error becomes argparse's, which names the option)."""
    allowed = RANGES[name]

    def parse(text: str) -> float:
        try:
            if allowed.integer:
                return check_integer(name, text, int(allowed.low), int(allowed.high))
            return check_range(name, text, allowed.low, allowed.high, low_open=allowed.low_open)
        except InvalidParameterError as error:
            unit = f" {allowed.unit}" if allowed.unit else ""
            note = f" ({allowed.note})" if allowed.note else ""
            raise argparse.ArgumentTypeError(
                f"{text} is not allowed: expected {error.allowed}{unit}{note}"
            ) from None

    parse.__name__ = name
    return parse


def seed(text: str) -> int:
    """An integer >= 0 (the seed of the force noise)."""
    try:
        return check_integer("seed", text, 0)
    except InvalidParameterError as error:
        raise argparse.ArgumentTypeError(
            f"{text} is not allowed: expected {error.allowed}"
        ) from None


def jobs(text: str) -> int:
    """-1 (all cores) or an integer in [1, MAX_JOBS]."""
    try:
        if text.strip() == "-1":
            return -1
        return check_integer("jobs", text, 1, MAX_JOBS)
    except InvalidParameterError:
        raise argparse.ArgumentTypeError(
            f"{text} is not allowed: expected -1 (all cores) or an integer in [1, {MAX_JOBS}]"
        ) from None


def flag_help(name: str, text: str, default: float | str | None = None) -> str:
    """``text`` with the allowed range (and unit) of ``RANGES[name]`` and the default."""
    if default is None:
        shown = ""
    else:
        shown = f"; default {default if isinstance(default, str) else format_number(default)}"
    return f"{text}, in {RANGES[name].text()}{shown}"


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


def fail(prog: str, message: str) -> NoReturn:
    """Print a one-line error and exit with status 2."""
    sys.stderr.write(f"{prog}: error: {' '.join(message.split())}\n")
    raise SystemExit(2)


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
