"""Where the project's data folders (robots/, scenarios/) are found at run time."""

from __future__ import annotations

import importlib.util
from pathlib import Path

__all__ = ["data_folder"]

_PACKAGED = {"robots": "unified_ic.robot_files", "scenarios": "unified_ic.scenario_files"}


def data_folder(kind: str) -> Path:
    """The folder holding the ``kind`` files (``"robots"`` or ``"scenarios"``).

    A source checkout (or editable install) uses the repository's top-level folder; a
    regular install uses the copy packaged with the wheel.
    """
    checkout = Path(__file__).resolve().parents[1] / kind
    if checkout.is_dir():
        return checkout
    # the packaged folders hold data only (no __init__.py): namespace packages, whose
    # importlib.resources.files() is a MultiplexedPath, not a path; their spec names the folder
    spec = importlib.util.find_spec(_PACKAGED[kind])
    if spec is None or not spec.submodule_search_locations:  # pragma: no cover - broken install
        return checkout
    return Path(next(iter(spec.submodule_search_locations)))
