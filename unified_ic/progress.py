"""Progress bars on standard error that leave the next line of output a line of its own.

A closed bar (``leave=False``) erases itself with a carriage return: on a terminal the next
message then starts at the beginning of the line. Written to a file or a pipe the erasing is
just more characters, and the next message (an error, "terminated", a summary when both
streams go to one log) would be glued to the bar's last frame. :func:`progress_bar` makes
tqdm bars that end their line when they close, unless standard error is a terminal, and
that do not write their final state twice there (tqdm writes it once more when it closes).
:func:`close_bars` closes those still open, before a command's last message.
"""

from __future__ import annotations

import contextlib
import sys
import weakref
from typing import Any

from tqdm import tqdm

__all__ = ["close_bars", "progress_bar"]


class _Stream:
    """Standard error as it is at each write (tests replace it), noting whether the last
    write left a line open."""

    open_line = False

    def write(self, text: str) -> int:
        if text:  # open while it is written: a stop right after the write still ends it
            self.open_line = True
        written = sys.stderr.write(text)
        if text:
            self.open_line = not text.endswith("\n")
        return written

    def flush(self) -> None:
        sys.stderr.flush()

    def fileno(self) -> int:  # tqdm reads the terminal's width through it
        return sys.stderr.fileno()

    def isatty(self) -> bool:
        return sys.stderr.isatty()

    @property
    def encoding(self) -> str | None:
        return getattr(sys.stderr, "encoding", None)

    def end_line(self) -> None:
        """A newline if a bar left its line open and standard error is no terminal."""
        if self.open_line and not self.isatty():
            self.write("\n")
        self.open_line = False


_STREAM = _Stream()


class _Bar(tqdm):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        _OPEN.add(self)  # before tqdm draws a first frame: a stop may come right after it
        super().__init__(*args, **kwargs)

    def close(self) -> None:
        # (also from __del__ of a bar whose __init__ was interrupted: no attributes yet)
        shown = not getattr(self, "disable", True)
        _OPEN.discard(self)
        drawn = getattr(self, "last_print_n", None) == getattr(self, "n", 0)
        if shown and getattr(self, "leave", True) is not False and drawn and not _STREAM.isatty():
            # its last frame shows the final count already; tqdm would write the final state
            # again, after it in a log: without a printer (tqdm's sign of a bar that draws
            # elsewhere) its close writes nothing
            self.sp = None
        super().close()
        if shown:
            _STREAM.end_line()


#: The bars not closed yet (:func:`close_bars`).
_OPEN: weakref.WeakSet[_Bar] = weakref.WeakSet()


def progress_bar(*args: Any, **kwargs: Any) -> tqdm:
    """A tqdm bar on standard error (arguments as tqdm's) whose line is ended when it closes
    if standard error is not a terminal, where its final state is written once."""
    kwargs.setdefault("file", _STREAM)
    return _Bar(*args, **kwargs)


def close_bars() -> None:
    """Close the bars still open and end the line one left open, so that a message written
    now (a stop, an error) starts a line of its own and no bar writes after it (a bar a
    stopped command's frames still hold would otherwise close when they are collected,
    after the message)."""
    for bar in list(_OPEN):
        with contextlib.suppress(Exception):  # one whose construction a stop cut short
            bar.close()
    _STREAM.end_line()
