"""The ``unified-ic`` command line."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from unified_ic import __version__
from unified_ic.cli import casestudy_commands
from unified_ic.cli.arguments import OneLineParser
from unified_ic.exceptions import UnifiedICError

__all__ = ["build_parser", "main"]


def build_parser() -> OneLineParser:
    """The argument parser with all subcommands."""
    parser = OneLineParser(
        prog="unified-ic",
        description="Unified impedance and admittance control: the paper's 1-DoF case study "
        "and its stability analysis.",
    )
    parser.add_argument("--version", action="version", version=f"unified-ic {__version__}")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=OneLineParser
    )
    subparsers.required = True
    casestudy_commands.register(subparsers)
    for name, subparser in subparsers.choices.items():
        subparser.set_defaults(prog=f"unified-ic {name}")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except UnifiedICError as error:
        sys.stderr.write(f"{args.prog}: error: {error}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"{args.prog}: interrupted\n")
        return 130
