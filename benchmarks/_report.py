"""The measurement scripts' shared output: their rows as a Markdown table, or as JSON."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Sequence

#: (title, key of a row, format of its value)
Column = tuple[str, str, str]


def cell(value: object, style: str = "") -> str:
    """``value`` formatted by ``style`` (``None``: "n/a")."""
    return "n/a" if value is None else format(value, style)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def report(
    description: str, measure: Callable[[], list[dict[str, object]]], columns: Sequence[Column]
) -> None:
    """The command line of a script: ``--json`` prints the rows of ``measure()`` as JSON,
    else a Markdown table of ``columns``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = measure()
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    table = [[cell(row[key], style) for _, key, style in columns] for row in rows]
    print(markdown_table([title for title, _, _ in columns], table))
