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


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Point file descriptor 1 at the standard error while the block runs (C-level output
    included: the C library's buffer is flushed before it is pointed back)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 1)
        os.close(saved)
