"""PyBullet, imported without the build-time banner its C extension prints on stderr.

The banner would make every command-line error two lines long (and one banner per worker of
a parallel sweep), so file descriptor 2 is pointed at ``/dev/null`` during the import only.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType

__all__ = ["pybullet"]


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
