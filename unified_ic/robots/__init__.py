"""Robots: the settings files in robots/ and the URDFs they name (the model of a robot is
:func:`unified_ic.models.load_robot`'s)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes
from unified_ic.data import data_folder
from unified_ic.exceptions import UnknownNameError
from unified_ic.robots.settings import (
    RobotSettings,
    SettingsFileError,
    ToolSettings,
    parse_robot_settings,
)

if TYPE_CHECKING:
    from unified_ic.robots.urdf import derived_urdf, source_urdf

# Pinocchio loads on first use (the settings files are read without it)
_LAZY = {
    "derived_urdf": "unified_ic.robots.urdf",
    "source_urdf": "unified_ic.robots.urdf",
}

__all__ = [
    "RobotSettings",
    "SettingsFileError",
    "ToolSettings",
    "available_robots",
    "derived_urdf",
    "robot_reference",
    "robot_settings",
    "source_urdf",
    "warn_links_without_inertia",
]


def available_robots() -> list[str]:
    """Names of the robots with a settings file."""
    return sorted(path.stem for path in data_folder("robots").glob("*.toml"))


def robot_reference(name: str) -> str:
    """``name`` as a robot is referred to everywhere: a name of :func:`available_robots` as
    it is, a robot file's path (ending in ``.toml``, or with a folder) made absolute, so that
    it means the same file from any working directory (a sweep's workers, a replay)."""
    candidate = Path(name)
    if name and (candidate.suffix == ".toml" or candidate.parent != Path(".")):
        return str(candidate.resolve())
    return name


def robot_settings(name: str) -> RobotSettings:
    """The parsed settings of robot ``name`` (one of :func:`available_robots`), or of the
    robot file at the path ``name`` (ending in ``.toml``, or with a folder: a user's own
    robot); an unknown name lists the available ones."""
    reference = robot_reference(name)
    if reference != name or Path(reference).is_absolute():
        candidate = Path(reference)
        if not candidate.is_file():
            raise SettingsFileError(name, "no such robot file")
        return parse_robot_settings(candidate)
    path = data_folder("robots") / f"{name}.toml"
    if not name or not path.is_file():
        raise UnknownNameError("robot", name, available_robots())
    return parse_robot_settings(path)


_WARNED: set[str] = set()  # robots whose links without inertia were reported


def warn_links_without_inertia(name: str) -> None:
    """Warn (logger ``unified_ic``, on stderr by default) of the links of robot ``name`` that
    have no ``<inertial>`` and get zero inertia in both models: once per robot file and
    process (:func:`unified_ic.models.load_robot` calls it)."""
    _warn_massless(robot_settings(name))


def _warn_massless(settings: RobotSettings) -> None:
    from unified_ic.robots.urdf import links_without_inertia

    if settings.source in _WARNED:
        return
    _WARNED.add(settings.source)
    links = links_without_inertia(settings)
    if links:
        logging.getLogger("unified_ic").warning(
            "warning: robot %s: link%s %s without <inertial> given zero mass and inertia "
            "in both models", settings.name, "s" if len(links) > 1 else "", ", ".join(links),
        )  # fmt: skip


_lazy_attribute, _ = lazy_attributes(__name__, _LAZY, __all__)


def __getattr__(name: str) -> object:
    return _lazy_attribute(name)
