"""The check of a run's log before a viewer replays it (``unified-ic replay``, ``run --html``),
and the reading of a saved log that checks each array's header before its data."""

from __future__ import annotations

import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import IO

import numpy as np

from unified_ic.exceptions import DimensionError, UnifiedICError

__all__ = ["REPLAY_ARRAYS", "ViewerError", "check_replay_log", "read_replay_log"]

#: The arrays of a run's log that a replay draws (see :func:`check_replay_log`).
REPLAY_ARRAYS = ("t", "q", "x0", "f_contact", "mode")


class ViewerError(UnifiedICError, RuntimeError):
    """Meshcat could not be started or used, or a log cannot be replayed."""


def check_replay_log(log: Mapping[str, np.ndarray], nq: int, *, source: str = "the log") -> int:
    """Check that ``log`` can be replayed on a robot with ``nq`` joint coordinates; returns
    the number of samples to replay: those before the first one whose posture ``q`` or
    ``x0`` is not finite (a diverged run's last samples can hold inf or nan; a non-finite
    force is drawn as none). ``source`` names the log in the messages.

    It needs the arrays :data:`REPLAY_ARRAYS`, numeric, with one row per sample: ``t`` [s]
    (strictly increasing), ``q`` (samples, nq) [rad], ``x0`` (samples, 3) [m],
    ``f_contact`` (samples, 3) [N] and ``mode`` (samples,).

    Raises:
        ViewerError: An array is missing or not numeric, there are no samples (or none with
            a finite posture), or ``t`` does not increase.
        DimensionError: An array has the wrong shape.
    """
    missing = [name for name in REPLAY_ARRAYS if name not in log]
    if missing:
        raise ViewerError(
            f"{source} has no array {', '.join(missing)} (a replay needs "
            f"{', '.join(REPLAY_ARRAYS)})"
        )
    arrays = {name: np.asarray(log[name]) for name in REPLAY_ARRAYS}
    for name, array in arrays.items():
        if not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
            raise ViewerError(f"the array {name} of {source} is not numeric ({array.dtype})")
    t = arrays["t"]
    if t.ndim != 1:
        raise DimensionError(f"t of {source}", t.shape, "(samples,)")
    samples = len(t)
    if samples == 0:
        raise ViewerError(f"{source} has no samples to replay")
    expected = {"q": (samples, nq), "x0": (samples, 3), "f_contact": (samples, 3),
                "mode": (samples,)}  # fmt: skip
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise DimensionError(f"{name} of {source}", arrays[name].shape, str(shape))
    if not np.all(np.diff(t) > 0):  # nan too
        raise ViewerError(f"the time t of {source} is not strictly increasing")
    finite = np.isfinite(arrays["q"]).all(axis=1) & np.isfinite(arrays["x0"]).all(axis=1)
    count = int(np.argmin(finite)) if not finite.all() else samples
    if count == 0:
        raise ViewerError(f"{source} has no sample with a finite posture to replay")
    return count


#: The trailing dimensions of the other replayed arrays (``None``: the robot's nq).
_COLUMNS: dict[str, tuple[int | None, ...]] = {"q": (None,), "x0": (3,), "f_contact": (3,),
                                               "mode": ()}  # fmt: skip


def _header(stream: IO[bytes]) -> tuple[tuple[int, ...], np.dtype]:
    """The shape and type an ``.npy`` stream's header declares (its data unread)."""
    fmt = np.lib.format
    version = fmt.read_magic(stream)
    read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
    shape, _, dtype = read(stream)
    return tuple(int(size) for size in shape), np.dtype(dtype)


def read_replay_log(
    path: Path, nq: int, max_samples: int, *, source: str = "the log"
) -> dict[str, np.ndarray]:
    """The arrays :data:`REPLAY_ARRAYS` of the ``.npz`` log at ``path`` (the others are not
    read), each read only after its header says it can be a replay's: numeric, ``t`` with at
    most ``max_samples`` samples (the run's duration over its time step, plus one), the
    others of the shapes :func:`check_replay_log` expects for them. A small archive whose
    arrays would decompress beyond memory is refused so, before any is read.

    Raises:
        ViewerError: An array is missing or not numeric.
        DimensionError: An array's declared shape cannot be a replay's.
        OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error: ``path`` is not a
            readable NumPy archive.
    """
    with zipfile.ZipFile(path) as archive:
        members = {name[: -len(".npy")]: name for name in archive.namelist()
                   if name.endswith(".npy")}  # fmt: skip
        missing = [name for name in REPLAY_ARRAYS if name not in members]
        if missing:
            raise ViewerError(
                f"{source} has no array {', '.join(missing)} (a replay needs "
                f"{', '.join(REPLAY_ARRAYS)})"
            )
        samples = 0
        for name in REPLAY_ARRAYS:  # t first: its length is the others'
            with archive.open(members[name]) as stream:
                shape, dtype = _header(stream)
            if dtype.hasobject or not (np.issubdtype(dtype, np.number) or dtype.kind == "b"):
                raise ViewerError(f"the array {name} of {source} is not numeric ({dtype})")
            if name == "t":
                if len(shape) != 1 or shape[0] > max_samples:
                    allowed = f"(samples,) with at most {max_samples} samples (the run's)"
                    raise DimensionError(f"t of {source}", shape, allowed)
                samples = shape[0]
                continue
            expected = (samples, *(nq if size is None else size for size in _COLUMNS[name]))
            if shape != expected:
                raise DimensionError(f"{name} of {source}", shape, str(expected))
        arrays = {}
        for name in REPLAY_ARRAYS:
            with archive.open(members[name]) as stream:
                arrays[name] = np.lib.format.read_array(stream, allow_pickle=False)
    return arrays
