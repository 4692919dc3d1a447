"""Exceptions of unified_ic.

Every error the package raises on purpose derives from :class:`UnifiedICError` and from
the built-in exception that fits it, so that callers can catch either. Messages are one
line and name the offending value and what is allowed.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "DimensionError",
    "InvalidParameterError",
    "MissingDependencyError",
    "RobotConnectionError",
    "RunFailedError",
    "UnifiedICError",
    "UnknownNameError",
]


class UnifiedICError(Exception):
    """Base class of the errors raised by unified_ic."""


class InvalidParameterError(UnifiedICError, ValueError):
    """A parameter has a value outside its allowed set.

    Args:
        name: Name of the parameter, as the user spelled it (e.g. ``"n"`` or ``"--ke"``).
        value: The value that was given.
        allowed: What is allowed, in words (e.g. ``"0 <= n <= 1"``).
    """

    def __init__(self, name: str, value: object, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {_short(value)} is not allowed: expected {allowed}")

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:  # picklable across processes
        return (type(self), (self.name, self.value, self.allowed))


class RunFailedError(UnifiedICError, RuntimeError):
    """A simulation a command needs failed or diverged inside (not the user's input: the
    command exits with status 1). The message says where and how."""


class RobotConnectionError(UnifiedICError, ConnectionError):
    """A robot cannot be used: not reachable, not the robot expected, another protocol
    version (found before anything is sent to it: the command exits with status 2)."""


class MissingDependencyError(UnifiedICError, ImportError):
    """An optional dependency a command needs is not installed (the message says what to
    install)."""


class DimensionError(UnifiedICError, ValueError):
    """An array has the wrong shape."""

    def __init__(self, name: str, shape: tuple[int, ...], expected: str) -> None:
        self.name = name
        self.shape = shape
        self.expected = expected
        super().__init__(f"{name} has shape {shape}: expected {expected}")

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:
        return (type(self), (self.name, self.shape, self.expected))


class UnknownNameError(UnifiedICError, KeyError):
    """A name (controller, robot, frame, scenario, key...) is not one of the known ones."""

    def __init__(self, kind: str, name: str, available: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.available = sorted(available)
        super().__init__(name)

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:
        return (type(self), (self.kind, self.name, self.available))

    def __str__(self) -> str:
        names = ", ".join(self.available) or "(none)"
        return f"unknown {self.kind} {self.name!r}: available are {names}"


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
