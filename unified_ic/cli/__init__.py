"""The ``unified-ic`` command line."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from unified_ic import __version__
from unified_ic.cli import (
    casestudy_commands,
    compare,
    franka_commands,
    robots,
    scenario_commands,
    sweep,
    viewing,
)
from unified_ic.cli.arguments import OneLineParser
from unified_ic.exceptions import UnifiedICError
from unified_ic.interrupts import HungUp, Terminated, handling_stops, raise_if_requested

__all__ = ["build_parser", "main"]


def build_parser() -> OneLineParser:
    """The argument parser with all subcommands."""
    parser = OneLineParser(
        prog="unified-ic",
        description="Unified impedance and admittance control: table-contact scenarios on the "
        "simulated arms (the Panda, UR5, xArm7, Kinova, Z1 or your own), the paper's 1-DoF case "
        "study and its stability analysis.",
    )
    parser.add_argument("--version", action="version", version=f"unified-ic {__version__}")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=OneLineParser
    )
    subparsers.required = True
    scenario_commands.register(subparsers)
    robots.register(subparsers)
    compare.register(subparsers)
    sweep.register(subparsers)
    viewing.register(subparsers)
    franka_commands.register(subparsers)
    casestudy_commands.register(subparsers)
    for name, subparser in subparsers.choices.items():
        subparser.set_defaults(prog=f"unified-ic {name}")
    return parser


def _one_line(text: str) -> str:
    return " ".join(text.split())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, also from argparse; 130 when
    interrupted, 143 when terminated, 129 when hung up; no half-written output is left behind
    either way)."""
    with handling_stops():
        status = _main(argv)
    return status


def _close_bars() -> None:
    """Close the progress bars a failed or stopped command left open (its frames hold them),
    before its one line (see :func:`unified_ic.progress.close_bars`)."""
    progress = sys.modules.get("unified_ic.progress")  # not imported: no bar to close
    if progress is not None:
        progress.close_bars()


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    prog = parser.prog
    try:
        try:
            args = parser.parse_args(argv)
            prog = args.prog
            status = int(args.handler(args))
            raise_if_requested()  # a stop whose raise was swallowed (see unified_ic.interrupts)
            return status
        except BaseException:
            _close_bars()
            raise
    except SystemExit as exit_:
        code = exit_.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except UnifiedICError as error:
        sys.stderr.write(f"{prog}: error: {_one_line(str(error))}\n")
        return 2
    except BrokenPipeError:  # the reader went away (e.g. | head): nothing left to say
        sys.stderr.close()
        return 0
    except OSError as error:
        where = f": {error.filename}" if error.filename else ""
        reason = error.strerror or str(error)
        sys.stderr.write(
            f"{prog}: error: {_one_line(f'cannot write the output{where}: {reason}')}\n"
        )
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"{prog}: interrupted\n")
        return 130
    except HungUp:
        sys.stderr.write(f"{prog}: hung up\n")
        return 129
    except Terminated:
        sys.stderr.write(f"{prog}: terminated\n")
        return 143
