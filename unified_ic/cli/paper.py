"""``unified-ic paper``: the case-study figures 5-15, metrics.json and summary.md."""

from __future__ import annotations

import argparse

from unified_ic.cli.arguments import MAX_JOBS, jobs, seed
from unified_ic.cli.output import output_target

__all__ = ["register"]


def _paper(args: argparse.Namespace) -> int:
    from unified_ic.casestudy.figures import FIGURE_FILES, paper_figures

    with output_target(args.prog, args.out, directory=True) as staging:
        assert staging is not None  # --out has a default
        paper_figures(staging, seed=args.seed, jobs=args.jobs, progress=not args.quiet)
    print(f"wrote {len(FIGURE_FILES)} figures, metrics.json and summary.md to {args.out}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paper``."""
    p = subparsers.add_parser(
        "paper",
        help="write the case-study figures 5-15 and metrics.json",
        description="Reproduce the figures of Sections IV-B and IV-C as PNG files "
        "plus metrics.json and summary.md.",
    )
    p.add_argument("--out", default="results/paper", help="output folder (default results/paper)")
    p.add_argument("--seed", type=seed, default=0, help="seed of the force noise (default 0)")
    p.add_argument(
        "--jobs",
        type=jobs,
        default=-1,
        help=f"parallel processes (joblib): -1 for all cores (default) or 1 to {MAX_JOBS}",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_paper)
