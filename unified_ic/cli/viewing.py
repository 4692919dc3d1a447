"""Meshcat for the command line: ``run --meshcat / --html`` and ``unified-ic replay``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
import zipfile
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from unified_ic import interrupts
from unified_ic.cli.arguments import fail
from unified_ic.cli.output import output_target
from unified_ic.exceptions import UnifiedICError

if TYPE_CHECKING:
    from unified_ic.scenarios.spec import ScenarioSpec

__all__ = ["add_viewer_options", "check_html", "html_target", "register", "start_viewer"]


def add_viewer_options(p: argparse.ArgumentParser) -> None:
    """--meshcat, --meshcat-fallback, --realtime and --html."""
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="show the run live in Meshcat (prints the URL; never opens a browser). The "
        "live view does not slow the run down: it draws at most 30 frames per second of wall "
        "time, so it plays as fast as the simulation runs (often several times real time); "
        "see --realtime",
    )
    p.add_argument(
        "--meshcat-fallback",
        action="store_true",
        help="with --meshcat: if Meshcat cannot start, warn and run headless",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="with --meshcat: pace the run to the wall clock, so that the live view plays at "
        "real time (the run then takes at least its duration, and realtime_factor is at most "
        "about 1)",
    )
    p.add_argument(
        "--html", metavar="FILE", help="also save a self-contained HTML replay (plays from file://)"
    )


def start_viewer(args: argparse.Namespace, spec: Any, model: Any, *, live: bool) -> Any:
    """A :class:`~unified_ic.viewer.ScenarioViewer`, or ``None`` when Meshcat cannot start
    and the user asked to continue headless; exits 2 otherwise."""
    from unified_ic.viewer import ScenarioViewer, ViewerError

    try:
        viewer = ScenarioViewer(spec, model, realtime=live and getattr(args, "realtime", False))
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
    """The viewer options: --html must name a .html file; --realtime and --meshcat-fallback
    need --meshcat."""
    if args.html is not None and Path(args.html).suffix.lower() not in (".html", ".htm"):
        fail(args.prog, f"argument --html: {args.html} is not allowed: expected a .html file")
    if getattr(args, "realtime", False) and not getattr(args, "meshcat", False):
        fail(args.prog, "argument --realtime: not allowed without --meshcat (it paces the "
             "live view)")  # fmt: skip
    if getattr(args, "meshcat_fallback", False) and not getattr(args, "meshcat", False):
        fail(args.prog, "argument --meshcat-fallback: not allowed without --meshcat (it is "
             "what to do when the live view cannot start)")  # fmt: skip


def html_target(args: argparse.Namespace) -> contextlib.AbstractContextManager[Path | None]:
    """The staged --html file (nothing without --html)."""
    return output_target(args.prog, args.html, directory=False, option="--html")


def _not_a_run(args: argparse.Namespace, folder: Path, reason: str) -> NoReturn:
    fail(args.prog, f"argument DIR: {folder} is not allowed: expected a folder written by "
         f"'unified-ic run' ({reason})")  # fmt: skip


def _read_scenario(args: argparse.Namespace, folder: Path) -> ScenarioSpec:
    """The scenario of a run folder (its scenario.json); exits 2 if it is not one."""
    from unified_ic.scenarios.spec import parse_scenario

    try:
        table = json.loads((folder / "scenario.json").read_text(encoding="utf-8"))
    except OSError as error:
        _not_a_run(args, folder, f"cannot read scenario.json: {error.strerror or error}")
    except UnicodeDecodeError:
        _not_a_run(args, folder, "scenario.json is not UTF-8 text")
    except json.JSONDecodeError as error:
        _not_a_run(args, folder, f"scenario.json is not valid JSON: {error.msg} at line "
                   f"{error.lineno} column {error.colno}")  # fmt: skip
    if not isinstance(table, dict):
        _not_a_run(args, folder, "scenario.json is not a JSON object")
    try:
        return parse_scenario(table, str(folder))
    except UnifiedICError as error:
        _not_a_run(args, folder, f"scenario.json: {error}")


def _read_log(args: argparse.Namespace, folder: Path, spec: ScenarioSpec, nq: int
              ) -> dict[str, np.ndarray]:  # fmt: skip
    """The replay's arrays of a run folder's log.npz, each read only after its header fits a
    log of ``spec`` on a robot with ``nq`` joint coordinates; exits 2 if it does not, or if
    the file is not a NumPy archive."""
    from unified_ic.replay_log import read_replay_log

    path = folder / "log.npz"
    samples = round(spec.duration / spec.dt) + 1  # as many as the run logs, at most
    try:
        with path.open("rb") as stream:
            single = stream.read(6) == b"\x93NUMPY"
        if single:
            _not_a_run(args, folder, "log.npz is a single array, not an archive of arrays")
        return read_replay_log(path, nq, samples, source="log.npz")
    except UnifiedICError as error:
        _not_a_run(args, folder, str(error))
    except OSError as error:
        _not_a_run(args, folder, f"cannot read log.npz: {error.strerror or error}")
    except (ValueError, EOFError, zipfile.BadZipFile, zlib.error):
        _not_a_run(args, folder, "log.npz is not a NumPy archive")


def _replay(args: argparse.Namespace) -> int:
    from unified_ic.models import load_robot
    from unified_ic.replay_log import check_replay_log

    folder = Path(args.folder)
    check_html(args)
    for name in ("scenario.json", "log.npz"):
        if not (folder / name).is_file():
            _not_a_run(args, folder, f"no {name} there")
    spec = _read_scenario(args, folder)
    robot = load_robot(spec.robot)
    log = _read_log(args, folder, spec, robot.nq)
    try:
        check_replay_log(log, robot.nq, source="log.npz")
    except UnifiedICError as error:
        _not_a_run(args, folder, str(error))
    with html_target(args) as html:
        viewer = start_viewer(args, spec, robot, live=html is None)
        with viewer:
            frames = viewer.animate(log)
            if html is not None:
                viewer.save_html(html)
                print(f"wrote {args.html} ({frames} frames)")
                return 0
            print(f"replaying {frames} frames at {viewer.url()}; Ctrl-C to stop", flush=True)
            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:  # the normal end of a live replay
                interrupts.acknowledge()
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
