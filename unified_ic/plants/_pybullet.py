"""PyBullet, imported without the build-time banner its C extension prints on stderr.

The banner would make every command-line error two lines long (and one banner per worker of
a parallel sweep), so file descriptor 2 is pointed at ``/dev/null`` during the import only.
:func:`stdout_to_stderr` keeps what PyBullet's C code prints while it loads a file (its
``b3Printf`` warnings) off the standard output, where ``--json`` output goes.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import threading
from collections.abc import Iterator
from types import ModuleType

__all__ = ["pybullet", "stdout_to_stderr"]


def _import_quietly() -> ModuleType:
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
            import pybullet as module
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return module


pybullet = _import_quietly()


_redirect_lock = threading.Lock()
_redirect_depth = 0  # nested or concurrent blocks: only the outermost one moves fd 1
_saved_stdout = -1


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Point file descriptor 1 at the standard error while the block runs (C-level output
    included: the C library's buffer is flushed before it is pointed back). Safe to nest and
    to enter from several threads at once: fd 1 moves on the first entry and comes back on
    the last exit. Without a usable fd 1 or 2 (a closed stdout) the block runs as it is."""
    global _redirect_depth, _saved_stdout
    with _redirect_lock:
        if _redirect_depth == 0:
            try:
                if sys.stdout is not None:
                    sys.stdout.flush()
                _saved_stdout = os.dup(1)
                os.dup2(2, 1)
            except (OSError, ValueError):  # no fd 1 or 2: nothing to keep apart
                if _saved_stdout >= 0:
                    os.close(_saved_stdout)
                _saved_stdout = -1
        _redirect_depth += 1
    try:
        yield
    finally:
        with _redirect_lock:
            _redirect_depth -= 1
            if _redirect_depth == 0 and _saved_stdout >= 0:
                _libc.fflush(None)
                os.dup2(_saved_stdout, 1)
                os.close(_saved_stdout)
                _saved_stdout = -1


_libc = ctypes.CDLL(None)
