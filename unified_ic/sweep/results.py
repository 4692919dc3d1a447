"""A sweep's folder: ``sweep.json`` (what was swept), ``results.csv`` (one row per finished
point) and, with ``--keep-logs``, ``logs/point-NNNNNN.npz``.

``results.csv`` is written as the points finish: each row is appended by one ``write`` of the
whole line (a stop, Ctrl-C or SIGTERM, comes between two rows, never inside one), so the file
is a valid CSV at every moment, its rows in the order the points finished. When every point
is done it is rewritten in grid order (atomically). A row cut short by a crash (power loss,
``kill -9``) has no line end: :meth:`SweepFolder.open` drops it, and ``--resume`` runs that
point again.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from unified_ic.exceptions import InvalidParameterError, UnifiedICError
from unified_ic.outputs import atomic_file, json_text
from unified_ic.sweep.plan import SweepPlan
from unified_ic.sweep.point import PointOutcome

__all__ = ["RESULTS_FILE", "SWEEP_FILE", "SweepFolder", "SweepPlan", "read_results"]

SWEEP_FILE = "sweep.json"
RESULTS_FILE = "results.csv"
LOGS_FOLDER = "logs"
#: Entries of sweep.json that may differ in a resumed sweep: where the scenario's file is
#: (its content, the table, must be the same).
_WHEREVER = {"source"}


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | tuple):  # e.g. other_contacts: link names
        return ";".join(str(item) for item in value)
    return str(value)


def _line(columns: Sequence[str], row: dict[str, object]) -> bytes:
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerow([_cell(row.get(key)) for key in columns])
    return text.getvalue().encode()


def read_results(path: Path) -> list[dict[str, str]]:
    """The rows of a results.csv (as text), a row cut short at the end left out."""
    data = path.read_bytes()
    complete = data[: data.rfind(b"\n") + 1]
    return list(csv.DictReader(io.StringIO(complete.decode())))


def _check_writable(folder: Path, *, keep_logs: bool) -> None:
    """Raise unless the sweep can write what it will write in ``folder``: a new file in it
    (made and removed again) and in its logs folder, an appended row to its results.csv;
    for a folder still to be made, its nearest existing ancestor must take a new folder."""
    if not folder.exists():
        ancestor = next(p for p in (folder, *folder.absolute().parents) if p.exists())
        if not os.access(ancestor, os.W_OK | os.X_OK):
            _cannot_write(folder, ancestor, "no permission to make a folder there")
        return
    places = [folder, folder / LOGS_FOLDER] if keep_logs else [folder]
    for place in (p for p in places if p.is_dir()):
        try:
            descriptor, probe = tempfile.mkstemp(dir=place, prefix=".write-probe-")
        except OSError as error:
            _cannot_write(folder, place, error.strerror or str(error))
        os.close(descriptor)
        os.unlink(probe)
    results = folder / RESULTS_FILE
    if results.is_file():
        try:
            os.close(os.open(results, os.O_WRONLY | os.O_APPEND))
        except OSError as error:
            _cannot_write(folder, results, error.strerror or str(error))


def _cannot_write(folder: Path, place: Path, reason: str) -> NoReturn:
    raise InvalidParameterError(
        "--out", str(folder), f"a folder this command can write (cannot write {place}: {reason})"
    )


class SweepFolder:
    """The output folder of a sweep (see the module's docstring); made by :meth:`open`."""

    def __init__(self, folder: Path, plan: SweepPlan, done: set[int]) -> None:
        self.folder = folder
        self.plan = plan
        self.done = done
        self._columns = plan.columns

    @classmethod
    def check(
        cls, folder: Path, plan: SweepPlan, *, resume: bool, keep_logs: bool = False
    ) -> set[int]:
        """The points already finished in ``folder`` (none if it holds no sweep), checked
        before any run.

        Raises:
            InvalidParameterError: ``folder`` holds a sweep and ``resume`` is off, holds
                another sweep (its sweep.json differs), holds other files, its files are
                not a sweep's, or what the sweep writes cannot be written (the folder, or
                the nearest existing one above it; its results.csv; with ``keep_logs`` its
                logs folder).
        """
        done = cls._finished(folder, plan, resume=resume)
        _check_writable(folder, keep_logs=keep_logs)
        return done

    @classmethod
    def _finished(cls, folder: Path, plan: SweepPlan, *, resume: bool) -> set[int]:
        if not folder.exists():
            return set()
        if not folder.is_dir():
            raise InvalidParameterError("--out", str(folder), "a folder (it is a file)")
        record_path = folder / SWEEP_FILE
        if not record_path.exists():
            if any(folder.iterdir()):
                raise InvalidParameterError(
                    "--out", str(folder), f"a new or empty folder, or one with a {SWEEP_FILE}"
                )
            return set()
        if not resume:
            raise InvalidParameterError(
                "--out", str(folder), "a folder without a sweep (it holds one: continue it "
                "with --resume, or choose another --out)",
            )  # fmt: skip
        try:
            stored = json.loads(record_path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
            raise InvalidParameterError(
                "--out", str(folder), f"a readable {SWEEP_FILE} (it is not: {error})"
            ) from None
        expected = json.loads(json_text(plan.record(folder)))
        if not isinstance(stored, dict):
            stored = {"sweep.json": stored}
        keys = sorted((set(stored) | set(expected)) - _WHEREVER)
        differs = [key for key in keys if stored.get(key) != expected.get(key)]
        if differs:
            raise InvalidParameterError(
                "--out", str(folder), f"a folder holding this sweep (its {SWEEP_FILE} differs "
                f"in {', '.join(differs)}: choose another --out for another sweep)",
            )  # fmt: skip
        results = folder / RESULTS_FILE
        if not results.exists():
            return set()
        try:
            with results.open(newline="") as handle:
                header = next(csv.reader(handle), [])
            rows = read_results(results)
            done = {int(row["point"]) for row in rows}
        except (OSError, UnicodeDecodeError, ValueError, KeyError, csv.Error) as error:
            raise InvalidParameterError(
                "--out", str(folder), f"a readable {RESULTS_FILE} (it is not: {error})"
            ) from None
        if header != plan.columns:
            raise InvalidParameterError(
                "--out", str(folder), f"a {RESULTS_FILE} with this sweep's columns"
            )
        if not done <= set(range(len(plan.points()))):
            raise InvalidParameterError(
                "--out", str(folder), f"a {RESULTS_FILE} whose points are this grid's"
            )
        return done

    @classmethod
    def open(cls, folder: Path, plan: SweepPlan, *, resume: bool) -> SweepFolder:
        """Make (or reopen, with ``resume``) the folder of ``plan``; a row cut short at the
        end of results.csv is removed. See :meth:`check` for what it refuses."""
        done = cls.check(folder, plan, resume=resume)
        folder.mkdir(parents=True, exist_ok=True)
        record = folder / SWEEP_FILE
        if not record.exists():
            with atomic_file(record) as staged:
                staged.write_text(json_text(plan.record(folder)) + "\n")
        results = folder / RESULTS_FILE
        if not results.exists():
            with atomic_file(results) as staged:
                staged.write_bytes(_line(plan.columns, {key: key for key in plan.columns}))
        else:
            data = results.read_bytes()
            if not data.endswith(b"\n"):
                with results.open("r+b") as handle:
                    handle.truncate(data.rfind(b"\n") + 1)
        return cls(folder, plan, done)

    def add(self, outcome: PointOutcome) -> None:
        """Record a finished point: its log first (with ``--keep-logs``), then its row."""
        if outcome.index in self.done:
            return  # a point a lost worker had finished too: once only
        if outcome.log is not None:
            with atomic_file(self.log_path(outcome.index)) as staged:
                staged.write_bytes(outcome.log)
        line = _line(self._columns, self.plan.row(outcome))
        descriptor = os.open(self.folder / RESULTS_FILE, os.O_WRONLY | os.O_APPEND)
        try:
            if os.write(descriptor, line) != len(line):
                raise UnifiedICError(f"could not append a whole row to {RESULTS_FILE}")
        finally:
            os.close(descriptor)
        self.done.add(outcome.index)

    def log_path(self, index: int) -> Path:
        """Where point ``index``'s log goes."""
        return self.folder / LOGS_FOLDER / f"point-{index:06d}.npz"

    def finish(self) -> list[dict[str, str]]:
        """Rewrite results.csv in grid order (when every point is done); its rows."""
        rows = read_results(self.folder / RESULTS_FILE)
        ordered = sorted({int(row["point"]): row for row in reversed(rows)}.items())
        with atomic_file(self.folder / RESULTS_FILE) as staged:
            text = io.StringIO()
            writer = csv.DictWriter(text, self._columns, lineterminator="\n")
            writer.writeheader()
            writer.writerows(row for _, row in ordered)
            staged.write_text(text.getvalue())
        return [row for _, row in ordered]
