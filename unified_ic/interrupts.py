"""Ctrl-C, SIGTERM and SIGHUP that are never lost.

Python runs a signal's handler between two bytecodes of the main thread and raises what the
handler raises there. When that moment falls inside a ctypes callback (Numba compiling a
kernel calls back into Python through llvmlite), the exception is printed as "ignored" and
the program goes on as if nothing had happened. The handlers here also record the request,
and :func:`raise_if_requested` raises it again at the points that must not be passed after
a stop (before the staged output is published, see :mod:`unified_ic.outputs`).
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["HungUp", "Terminated", "acknowledge", "handling_stops", "raise_if_requested"]


class Terminated(BaseException):
    """SIGTERM (``kill``, ``timeout``, a cancelled CI job), raised like Ctrl-C so that the
    staged outputs are removed on the way out."""


class HungUp(Terminated):
    """SIGHUP (the terminal closed, an SSH session lost): a stop like SIGTERM."""


_requested: list[type[BaseException]] = []


def _on_sighup(signum: int, frame: FrameType | None) -> None:
    _requested.append(HungUp)
    raise HungUp


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    _requested.append(Terminated)
    raise Terminated


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    _requested.append(KeyboardInterrupt)
    raise KeyboardInterrupt


def raise_if_requested() -> None:
    """Raise the stop that a signal asked for while :func:`handling_stops` is active, if its
    own raise was swallowed (or not yet handled); nothing otherwise."""
    if _requested:
        raise _requested[0]()


def acknowledge() -> None:
    """Forget the stops requested so far: for a command whose normal end is Ctrl-C (a live
    replay), once it has caught the interrupt."""
    _requested.clear()


@contextmanager
def handling_stops() -> Iterator[None]:
    """While the block runs, SIGTERM raises :class:`Terminated`, SIGHUP :class:`HungUp` and
    Ctrl-C :class:`KeyboardInterrupt`, all remembered for :func:`raise_if_requested`.

    A signal whose handler is not Python's default (ignored by the parent, or set by the
    caller) is left as it is; so are both from a thread other than the main one (only that
    one can set handlers)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    ours = {signal.SIGTERM: _on_sigterm, signal.SIGINT: _on_sigint, signal.SIGHUP: _on_sighup}
    defaults = {
        signal.SIGTERM: signal.SIG_DFL,
        signal.SIGINT: signal.default_int_handler,
        signal.SIGHUP: signal.SIG_DFL,
    }
    previous = {number: signal.getsignal(number) for number in ours}
    replaced = [number for number in ours if previous[number] is defaults[number]]
    _requested.clear()
    for number in replaced:
        signal.signal(number, ours[number])
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _quiet_for_recorded_stops(previous_hook)
    try:
        yield
    finally:
        sys.unraisablehook = previous_hook
        for number in replaced:
            signal.signal(number, previous[number])
        _requested.clear()


def _quiet_for_recorded_stops(
    previous: Callable[[sys.UnraisableHookArgs], object],
) -> Callable[[sys.UnraisableHookArgs], None]:
    """The unraisable-exception hook, silent for a stop that is recorded (it is raised again
    later, so its "Exception ignored" traceback would only be noise)."""

    def hook(unraisable: sys.UnraisableHookArgs) -> None:
        if not (_requested and isinstance(unraisable.exc_value, Terminated | KeyboardInterrupt)):
            previous(unraisable)

    return hook
