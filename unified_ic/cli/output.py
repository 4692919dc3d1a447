"""``--out`` of the commands: checked and staged before the work, strict JSON."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

from unified_ic.cli.arguments import fail
from unified_ic.outputs import atomic_directory, atomic_file, json_text, output_problem

__all__ = ["output_target", "print_json"]


@contextlib.contextmanager
def output_target(
    prog: str, out: str | None, *, directory: bool, option: str = "--out"
) -> Iterator[Path | None]:
    """The staging path of the output ``out`` of ``option`` (``None`` without one), checked
    and created before the work: exit 2 if ``out`` cannot be written. The result moves into
    place when the body succeeds; if it raises, nothing is left behind."""
    if out is None:
        yield None
        return
    target = Path(out)
    problem = output_problem(target, directory=directory)
    if problem is not None:
        fail(prog, f"argument {option}: {out} is not allowed: {problem}")
    stack = contextlib.ExitStack()
    try:
        staging = stack.enter_context(
            atomic_directory(target) if directory else atomic_file(target)
        )
    except OSError as error:
        reason = error.strerror or str(error)
        fail(prog, f"argument {option}: {out} is not allowed: cannot write there ({reason})")
    with stack:
        yield staging


def print_json(data: object) -> None:
    """Print ``data`` as strict JSON (non-finite numbers as null)."""
    print(json_text(data))
