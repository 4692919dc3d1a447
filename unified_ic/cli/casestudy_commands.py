"""The commands on the paper's 1-DoF case study: stability, stability-map, sim1d, paper.

Each command lives in its own module; the shared option types, ranges and checks are in
:mod:`unified_ic.cli.arguments`.
"""

from __future__ import annotations

import argparse

from unified_ic.cli import border, paper, sim1d, stability, stability_map

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the case-study commands to the main parser."""
    stability.register(subparsers)
    stability_map.register(subparsers)
    border.register(subparsers)
    sim1d.register(subparsers)
    paper.register(subparsers)
