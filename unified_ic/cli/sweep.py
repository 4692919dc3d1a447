"""``unified-ic sweep``: a scenario over a grid of its keys, on local workers or a Dask
cluster, into a folder that a stopped sweep can be resumed from."""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
import textwrap
import threading
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from unified_ic.cli.arguments import MAX_JOBS, fail, jobs
from unified_ic.cli.output import print_json
from unified_ic.cli.scenario_commands import (
    add_engine_option,
    add_protocol_option,
    add_robot_option,
    scenario_overrides,
)

__all__ = ["register"]


def _plan(args: argparse.Namespace) -> Any:
    """The sweep's plan (:func:`~unified_ic.sweep.plan.plan_sweep`)."""
    from unified_ic.sweep.plan import plan_sweep

    return plan_sweep(args.scenario, args.grid, scenario_overrides(args))


def _sweep(args: argparse.Namespace) -> int:
    from unified_ic.sweep.engines import LocalEngine

    warm = (args.scenario, tuple(scenario_overrides(args)))
    engine = LocalEngine(args.jobs if args.scheduler is None else 1, warm)  # starting now
    try:
        with contextlib.nullcontext() if args.scheduler is None else _quiet_dask_logs():
            status = _run(args, engine)
    except BaseException:  # bad input, a stop: the workers' work is not wanted any more
        engine.close(kill=True)
        raise
    engine.close()
    return status


@contextlib.contextmanager
def _quiet_dask_logs() -> Iterator[None]:
    """dask.distributed's own log records off (a lost scheduler makes its client log
    tracebacks while it tries to reconnect): the command says what happened, in its lines."""
    import distributed  # noqa: F401  (its import sets up its loggers, each with a handler)

    names = [name for name in logging.root.manager.loggerDict
             if name == "distributed" or name.startswith("distributed.")]  # fmt: skip
    loggers = {name: logging.getLogger(name) for name in names}
    disabled = {name: logger.disabled for name, logger in loggers.items()}
    for logger in loggers.values():
        logger.disabled = True
    try:
        yield
    finally:
        for name, logger in loggers.items():
            logger.disabled = disabled[name]


def _run(args: argparse.Namespace, engine: Any) -> int:
    from unified_ic.outputs import OutputBusyError, exclusive_output, output_problem

    plan = _plan(args)
    folder = Path(args.out)
    problem = output_problem(folder, directory=True)
    if problem is not None:
        fail(args.prog, f"argument --out: {args.out} is not allowed: {problem}")
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(exclusive_output(folder))
        except OutputBusyError as error:
            fail(args.prog, f"argument --out: {args.out} is not allowed: {error.strerror}")
        return _run_locked(args, engine, plan, folder)


def _run_locked(args: argparse.Namespace, engine: Any, plan: Any, folder: Path) -> int:
    """The sweep into ``folder``, which this command alone writes (its lock is held)."""
    from unified_ic.progress import progress_bar
    from unified_ic.sweep.engines import ClusterLostError, cluster_outcomes, connect
    from unified_ic.sweep.results import RESULTS_FILE, SWEEP_FILE, SweepFolder

    done = SweepFolder.check(folder, plan, resume=args.resume, keep_logs=args.keep_logs)
    client = None if args.scheduler is None else connect(args.scheduler)  # before any write
    try:
        sweep = SweepFolder.open(folder, plan, resume=args.resume)
    except OSError:
        if client is not None:
            client.close()
        raise
    prediction = _Prediction(plan)  # in the background, while the points run
    total = len(plan.points())
    missing = [index for index in range(total) if index not in done]
    tasks = plan.tasks(missing, keep_log=args.keep_logs)
    outcomes = engine.outcomes(tasks) if client is None else cluster_outcomes(tasks, client)
    start = time.perf_counter()
    bar = progress_bar(total=total, initial=total - len(missing), unit="point", disable=args.quiet,
               desc=plan.scenario, leave=False)  # fmt: skip
    try:
        with bar:
            for outcome in outcomes:
                sweep.add(outcome)
                bar.update(1)
    except BaseException as error:  # Ctrl-C, SIGTERM, a lost scheduler: the finished points stay
        outcomes.close()
        sys.stderr.write(
            f"{args.prog}: stopped with {len(sweep.done)} of {total} points done in "
            f"{folder / RESULTS_FILE}; continue with --resume\n"
        )
        if isinstance(error, ClusterLostError):  # the sweep failed inside, not the input
            sys.stderr.write(f"{args.prog}: the sweep failed: {' '.join(str(error).split())}\n")
            return 1
        raise
    wall = time.perf_counter() - start
    rows = sweep.finish()
    written = [RESULTS_FILE, SWEEP_FILE]
    map_path = _write_map(plan, rows, folder, prediction)
    if map_path is not None:
        written.append(map_path.name)
    verdicts = Counter(row["verdict"] or "error" for row in rows)  # an error: the point did not run
    failed = [row for row in rows if row["error"]]
    result = {
        "out": str(folder), "points": total, "ran": len(missing), "wall_time_s": wall,
        "verdicts": dict(verdicts), "failed": len(failed),
        "map": None if map_path is None else str(map_path),
    }  # fmt: skip
    if args.json:
        print_json(result)
    else:
        counts = ", ".join(f"{count} {name}" for name, count in verdicts.most_common())
        print(f"{plan.scenario}: {total} points ({len(missing)} run now, in {wall:.1f} s): "
              f"{counts}")  # fmt: skip
        print(f"wrote {folder}/{', '.join(written)}")
    if failed:
        first = failed[0]
        sys.stderr.write(
            f"{args.prog}: {len(failed)} of {total} points failed (their error column in "
            f"{folder / RESULTS_FILE} says why; point {first['point']}: {first['error']})\n"
        )
        return 1
    return 0


class _Prediction:
    """The predicted map of a sweep, computed in a thread of its own from the start (its
    matrices and the contact posture's run overlap the points; a daemon: a stopped sweep
    does not wait for it)."""

    def __init__(self, plan: Any) -> None:
        from unified_ic.sweep.maps import map_keys

        self.result: Any = None
        self.thread: threading.Thread | None = None
        if map_keys(plan) is not None:
            self.thread = threading.Thread(target=self._run, args=(plan,), daemon=True)
            self.thread.start()

    def _run(self, plan: Any) -> None:
        from matplotlib.figure import Figure  # noqa: F401  (imported here, off the main path)

        from unified_ic.exceptions import UnifiedICError
        from unified_ic.sweep.maps import predicted_map

        try:
            self.result = predicted_map(plan)
        except UnifiedICError as error:  # e.g. a scenario whose impedance run misses the table
            self.result = f"no predicted border: {' '.join(str(error).split())}"
        except Exception as error:  # the map still shows the simulated verdicts
            self.result = f"no predicted border: internal error: {type(error).__name__}: {error}"

    def get(self) -> Any:
        """The prediction (a :class:`~unified_ic.sweep.maps.PredictedMap` or why there is
        none), once computed."""
        assert self.thread is not None
        self.thread.join()
        return self.result


def _write_map(plan: Any, rows: list[dict[str, str]], folder: Path, prediction: _Prediction
               ) -> Path | None:  # fmt: skip
    """map.png for a grid of the table's stiffness and n (or delta), else nothing."""
    from unified_ic.outputs import atomic_file
    from unified_ic.sweep.maps import MAP_FILE, map_keys, plot_sweep_map

    if map_keys(plan) is None:
        return None
    title = f"{Path(plan.scenario).stem}: simulated verdicts"
    overrides = plan.record(folder)["overrides"]  # a robot file relative to the folder
    if overrides:
        title += "\n" + textwrap.shorten(", ".join(overrides), 110, placeholder=" ...")
    path = folder / MAP_FILE
    with atomic_file(path) as staged:
        plot_sweep_map(plan, rows, staged, prediction.get(), title)
    return path


def _scheduler(text: str) -> str:
    """The argparse type of --scheduler: a scheduler's address (an empty one is no
    address, not "no cluster")."""
    from unified_ic.exceptions import InvalidParameterError
    from unified_ic.sweep.cluster import check_address

    try:
        return check_address(text)
    except InvalidParameterError as error:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: expected {error.allowed}"
        ) from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sweep``."""
    from unified_ic.scenarios.kinds import controller_kinds

    p = subparsers.add_parser(
        "sweep",
        help="run a scenario over a grid of its keys (local workers or a Dask cluster)",
        description="Runs SCENARIO at every point of the product of the --grid axes and writes "
        "DIR/sweep.json, DIR/results.csv (one row per point, written as it finishes) and, for a "
        "grid of world.table.stiffness and controller.n or controller.delta, DIR/map.png with "
        "the predicted stability border. A stopped sweep continues with --resume.",
    )
    p.add_argument("scenario", help="a scenario name (see 'unified-ic list') or a .toml file")
    p.add_argument(
        "--grid", action="append", metavar="KEY=V1,V2,...", required=True,
        help="an axis: a scenario key and its values, or a range log:START:STOP:COUNT or "
        "lin:START:STOP:COUNT (repeatable; the points are the product of the axes)",
    )  # fmt: skip
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", default=[],
        help="override a scenario entry at every point (repeatable)",
    )  # fmt: skip
    p.add_argument("--controller", choices=controller_kinds(), default=None,
                   help="the controller (default: the scenario's)")  # fmt: skip
    add_robot_option(p)
    add_engine_option(p, "the physics engine at every point (default: the scenario's "
                      "world.engine, else pybullet)")  # fmt: skip
    add_protocol_option(p)
    engine = p.add_mutually_exclusive_group()
    engine.add_argument(
        "--jobs", type=jobs, default=-1,
        help=f"local worker processes: -1 for all cores (default) or 1 to {MAX_JOBS}",
    )  # fmt: skip
    engine.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", default=None, type=_scheduler,
        help="run on the workers of this dask.distributed scheduler instead",
    )  # fmt: skip
    p.add_argument("--out", required=True, metavar="DIR", help="the sweep's folder")
    p.add_argument(
        "--resume",
        action="store_true",
        help="run only the points missing from DIR (which must hold this sweep)",
    )
    p.add_argument(
        "--keep-logs",
        action="store_true",
        help="also write each point's log as DIR/logs/point-NNNNNN.npz",
    )
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_sweep)
