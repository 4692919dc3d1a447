"""Validated option types and the shared case-study options of the command line."""

from __future__ import annotations

import argparse
import math
import sys
from typing import NoReturn

from unified_ic.casestudy.parameters import NOMINAL

__all__ = [
    "OPTION_NAMES",
    "OneLineParser",
    "add_parameter_options",
    "fraction",
    "nonnegative",
    "parameter_overrides",
    "positive",
    "positive_int",
    "seed",
]


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text} is not allowed: expected a finite number")
    return value


def positive(text: str) -> float:
    """A finite number > 0."""
    value = _number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: expected a number > 0")
    return value


def nonnegative(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: expected a number >= 0")
    return value


def fraction(text: str) -> float:
    """A number in [0, 1]."""
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: expected 0 <= n <= 1")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: expected an integer >= 1"
        ) from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: expected an integer >= 1")
    return value


def seed(text: str) -> int:
    """An integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: expected an integer >= 0"
        ) from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: expected an integer >= 0")
    return value


#: Case-study parameter -> (option, type, help).
_PARAMETERS = {
    "m": ("--m", positive, "plant mass m [kg]"),
    "m_hat": ("--m-hat", positive, "controller's mass estimate m_hat [kg]"),
    "c_v": ("--cv", nonnegative, "viscous friction c_v [N s/m]"),
    "F_c": ("--Fc", nonnegative, "Coulomb friction F_c [N]"),
    "k_p": ("--kp", positive, "position-loop stiffness k_p [N/m]"),
    "k_d": ("--kd", nonnegative, "position-loop damping k_d [N s/m] (default 2*0.7*sqrt(k_p m))"),
    "M_d": ("--Md", positive, "desired inertia M_d [kg] (default m_hat)"),
    "K_d": ("--Kd", nonnegative, "desired stiffness K_d [N/m]"),
    "D_d": ("--Dd", nonnegative, "desired damping D_d [N s/m] (default 2*0.7*sqrt(K_d M_d))"),
    "dt": ("--dt", positive, "controller sampling period [s]"),
    "delay": ("--delay", nonnegative, "force measurement delay T_d [s]"),
    "noise_power": ("--noise-power", nonnegative, "force noise power [N^2 s]"),
}

#: Library parameter names -> the option a user typed (for error messages).
OPTION_NAMES = {name: option for name, (option, _, _) in _PARAMETERS.items()} | {
    "n": "--n",
    "delta": "--delta",
    "k_e": "--ke",
    "duration": "--duration",
}


def add_parameter_options(parser: argparse.ArgumentParser, names: tuple[str, ...]) -> None:
    """Add the case-study parameter options ``names`` (defaults: Section IV-A)."""
    group = parser.add_argument_group("model and gains (defaults: Section IV-A)")
    for name in names:
        option, kind, text = _PARAMETERS[name]
        default = getattr(NOMINAL, name)
        shown = "" if default is None else f"; default {default:g}"
        group.add_argument(option, dest=name, type=kind, default=None, help=f"{text}{shown}")


def parameter_overrides(args: argparse.Namespace, names: tuple[str, ...]) -> dict[str, float]:
    """The parameter options the user gave."""
    return {name: getattr(args, name) for name in names if getattr(args, name) is not None}


def fail(prog: str, message: str) -> NoReturn:
    """Print a one-line error and exit with status 2."""
    sys.stderr.write(f"{prog}: error: {message}\n")
    raise SystemExit(2)
