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

from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import check_integer, check_range, format_number

__all__ = [
    "MAX_AXIS_POINTS",
    "MAX_GRID_POINTS",
    "MAX_JOBS",
    "MAX_SAMPLES",
    "RANGES",
    "OneLineParser",
    "Range",
    "bounded",
    "fail",
    "flag_help",
    "jobs",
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


def fail(prog: str, message: str) -> NoReturn:
    """Print a one-line error and exit with status 2."""
    sys.stderr.write(f"{prog}: error: {' '.join(message.split())}\n")
    raise SystemExit(2)
