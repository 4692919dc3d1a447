"""Meshcat for the command line: ``run --meshcat / --html`` and ``unified-ic replay``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from unified_ic.cli.arguments import fail
from unified_ic.cli.output import output_target

__all__ = ["add_viewer_options", "register", "start_viewer"]


def add_viewer_options(p: argparse.ArgumentParser) -> None:
    """--meshcat, --meshcat-fallback and --html."""
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="show the run live in Meshcat (prints the URL; never opens a browser)",
    )
    p.add_argument(
        "--meshcat-fallback",
        action="store_true",
        help="with --meshcat: if Meshcat cannot start, warn and run headless",
    )
    p.add_argument(
        "--html", metavar="FILE", help="also save a self-contained HTML replay (plays from file://)"
    )


def start_viewer(args: argparse.Namespace, spec: Any, model: Any, *, live: bool) -> Any:
    """A :class:`~unified_ic.viewer.ScenarioViewer`, or ``None`` when Meshcat cannot start
    and the user asked to continue headless; exits 2 otherwise."""
    from unified_ic.viewer import ScenarioViewer, ViewerError

    try:
        viewer = ScenarioViewer(spec, model)
    except ViewerError as error:
        if live and getattr(args, "meshcat_fallback", False):
            sys.stderr.write(f"{args.prog}: warning: {error}; running headless\n")
            return None
        hint = " (or add --meshcat-fallback to run headless)" if live else ""
        fail(args.prog, f"{error}{hint}")
    if live:
        sys.stderr.write(f"Meshcat: {viewer.url()}\n")
    return viewer


def check_html(args: argparse.Namespace) -> None:
    """--html must name a .html file."""
    if args.html is not None and Path(args.html).suffix.lower() not in (".html", ".htm"):
        fail(args.prog, f"argument --html: {args.html} is not allowed: expected a .html file")


def html_target(args: argparse.Namespace) -> contextlib.AbstractContextManager[Path | None]:
    """The staged --html file (nothing without --html)."""
    return output_target(args.prog, args.html, directory=False)


def _replay(args: argparse.Namespace) -> int:
    from unified_ic.robots import load_robot
    from unified_ic.scenarios.spec import parse_scenario

    folder = Path(args.folder)
    check_html(args)
    for name in ("scenario.json", "log.npz"):
        if not (folder / name).is_file():
            fail(args.prog, f"argument DIR: {folder} is not allowed: expected a folder written "
                 f"by 'unified-ic run' (no {name} there)")  # fmt: skip
    spec = parse_scenario(json.loads((folder / "scenario.json").read_text()), str(folder))
    with np.load(folder / "log.npz") as data:
        log = {name: data[name] for name in data.files}
    with html_target(args) as html:
        viewer = start_viewer(args, spec, load_robot(spec.robot), live=html is None)
        frames = viewer.animate(log)
        if html is not None:
            viewer.save_html(html)
            viewer.close()
            print(f"wrote {args.html} ({frames} frames)")
            return 0
    print(f"replaying {frames} frames at {viewer.url()}; Ctrl-C to stop", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        viewer.close()
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``replay``."""
    p = subparsers.add_parser(
        "replay",
        help="replay a saved run in Meshcat, or save it as self-contained HTML",
        description="Replays the log of 'unified-ic run --out DIR' in Meshcat. With --html "
        "it writes a self-contained page (the animation plays from file://) and exits; "
        "without, it serves the replay until Ctrl-C.",
    )
    p.add_argument("folder", metavar="DIR", help="a folder written by 'unified-ic run'")
    p.add_argument("--html", metavar="FILE", help="write the replay to FILE and exit")
    p.set_defaults(handler=_replay)
