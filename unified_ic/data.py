"""Where the project's data folders (robots/, scenarios/) are found at run time."""

from __future__ import annotations

import importlib.resources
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
    try:
        packaged = importlib.resources.files(_PACKAGED[kind])
    except ModuleNotFoundError:  # pragma: no cover - a broken install
        return checkout
    return Path(str(packaged))
