"""The ``unified-ic`` command line."""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from types import FrameType

from unified_ic import __version__
from unified_ic.cli import casestudy_commands, compare, scenario_commands, viewing
from unified_ic.cli.arguments import OneLineParser
from unified_ic.exceptions import UnifiedICError

__all__ = ["build_parser", "main"]


def build_parser() -> OneLineParser:
    """The argument parser with all subcommands."""
    parser = OneLineParser(
        prog="unified-ic",
        description="Unified impedance and admittance control: table-contact scenarios on the "
        "Panda, the paper's 1-DoF case study and its stability analysis.",
    )
    parser.add_argument("--version", action="version", version=f"unified-ic {__version__}")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=OneLineParser
    )
    subparsers.required = True
    scenario_commands.register(subparsers)
    compare.register(subparsers)
    viewing.register(subparsers)
    casestudy_commands.register(subparsers)
    for name, subparser in subparsers.choices.items():
        subparser.set_defaults(prog=f"unified-ic {name}")
    return parser


def _one_line(text: str) -> str:
    return " ".join(text.split())


class _Terminated(BaseException):
    """SIGTERM (``kill``, ``timeout``, a cancelled CI job), raised like Ctrl-C so that the
    staged outputs are removed on the way out."""


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise _Terminated


@contextmanager
def _terminate_cleanly() -> Iterator[None]:
    """SIGTERM unwinds the command (and runs its clean-ups) while the block runs.

    Left as it is from another thread than the main one (only that one can set handlers), when
    SIGTERM is ignored (the parent asked for that), or when its handler is not Python's."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is signal.SIG_IGN or previous is None:
        yield
        return
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, also from argparse; 130 when
    interrupted, 143 when terminated; no half-written output is left behind either way)."""
    with _terminate_cleanly():
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    prog = parser.prog
    try:
        args = parser.parse_args(argv)
        prog = args.prog
        return int(args.handler(args))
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
    except _Terminated:
        sys.stderr.write(f"{prog}: terminated\n")
        return 143
