"""Where the project's data folders (robots/, scenarios/) are found at run time, and where
the package keeps what it writes for itself (its cache folder)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

__all__ = ["cache_folder", "data_folder"]

_PACKAGED = {"robots": "unified_ic.robot_files", "scenarios": "unified_ic.scenario_files"}


def data_folder(kind: str) -> Path:
    """The folder holding the ``kind`` files (``"robots"`` or ``"scenarios"``).

    A source checkout (or editable install) uses the repository's top-level folder; a
    regular install uses the copy packaged with the wheel.
    """
    root = Path(__file__).resolve().parents[1]
    checkout = root / kind
    # a checkout has its pyproject.toml beside the folder; a regular install's parent is
    # site-packages, where another distribution may have a top-level folder of that name
    if checkout.is_dir() and (root / "pyproject.toml").is_file():
        return checkout
    # the packaged folders hold data only (no __init__.py): namespace packages, whose
    # importlib.resources.files() is a MultiplexedPath, not a path; their spec names the folder
    spec = importlib.util.find_spec(_PACKAGED[kind])
    if spec is None or not spec.submodule_search_locations:  # pragma: no cover - broken install
        return checkout
    return Path(next(iter(spec.submodule_search_locations)))


def cache_folder() -> Path:
    """The folder for what the package derives and keeps between runs (the robots' derived
    URDFs, the compiled kernels): ``$UNIFIED_IC_CACHE``, else ``$XDG_CACHE_HOME/unified_ic``,
    else ``~/.cache/unified_ic``. Never the installed package's own folder, whose files pip
    owns."""
    explicit = os.environ.get("UNIFIED_IC_CACHE")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "unified_ic"
