"""The advisory lock of an output: one command writes one output at a time.

An output is known by the path the system writes, its symbolic links and ``..`` resolved
(``out/x``, ``out/sub/../x`` and ``link/x`` with ``link`` pointing to ``out`` are one
output). Its lock is a file in the package's cache folder,
``<cache>/locks/<digest of the resolved path>.lock``, so that locking needs no writable
parent of the output (a writable output folder under a read-only one can be written). If
the cache cannot be written, the locks go to a folder of this user in the system's
temporary folder instead (said once, in a warning line). Lock files are kept: removing one
while another command has it open would let a third take a second lock on the same output.
The system releases a lock when its holder exits, however it exits.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import logging
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["OutputBusyError", "exclusive", "output_digest", "resolved"]

_LOCKS = "locks"
_WARNED: list[Path] = []  # the fallback folder, once its warning is given


class OutputBusyError(BlockingIOError):
    """Another command is writing the same output now."""


def resolved(target: Path) -> Path:
    """``target`` as the system writes it: absolute, symbolic links and ``..`` resolved
    (the part that does not exist yet lexically)."""
    return Path(os.path.realpath(Path(target).absolute()))


def output_digest(target: Path) -> str:
    """A short name of the output ``target`` (of its resolved path): equal for every
    spelling of the same output, different for different outputs."""
    text = str(resolved(target)).encode("utf-8", "surrogateescape")
    return hashlib.sha256(text).hexdigest()[:16]


def _open_in(folder: Path, name: str) -> int:
    """A descriptor of the lock file ``name`` in ``folder`` (both made if missing)."""
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    return os.open(folder / name, os.O_WRONLY | os.O_CREAT | os.O_CLOEXEC, 0o600)


def _open_lock(name: str) -> int:
    """A descriptor of the lock file ``name``: in the cache, else in the fallback folder."""
    from unified_ic.data import cache_folder

    cache = cache_folder() / _LOCKS
    try:
        return _open_in(cache, name)
    except OSError as error:
        reason = error.strerror or str(error)
    fallback = Path(tempfile.gettempdir()) / f"unified_ic-{os.geteuid()}" / _LOCKS
    try:
        handle = _open_in(fallback, name)
    except OSError as error:
        raise OSError(error.errno, f"no folder for the output's lock: {cache} ({reason}) and "
                      f"{fallback} ({error.strerror or error}); set UNIFIED_IC_CACHE to a "
                      "writable folder") from None  # fmt: skip
    info = os.fstat(handle)
    owner = fallback.parent.lstat()
    if info.st_uid != os.geteuid() or owner.st_uid != os.geteuid() or stat.S_ISLNK(owner.st_mode):
        os.close(handle)  # another user's folder of that name: not a lock of ours
        raise OSError(errno.EACCES, f"no folder for the output's lock: {cache} ({reason}), and "
                      f"{fallback} is another user's; set UNIFIED_IC_CACHE to a writable "
                      "folder")  # fmt: skip
    if not _WARNED:
        _WARNED.append(fallback)
        logging.getLogger("unified_ic").warning(
            "warning: cannot write the cache folder %s (%s; set UNIFIED_IC_CACHE to a "
            "writable folder): the outputs' locks go to %s", cache, reason, fallback,
        )  # fmt: skip
    return handle


@contextlib.contextmanager
def exclusive(target: Path) -> Iterator[None]:
    """Hold the lock of the output ``target`` while the body runs.

    Raises:
        OutputBusyError: Another command holds it (before the body runs).
        OSError: No lock file can be made (see the module's docstring).
    """
    handle = _open_lock(f"{output_digest(target)}.lock")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputBusyError(
                errno.EBUSY, "another command is writing this output now"
            ) from None
        yield
    finally:
        os.close(handle)  # releases the lock; the file stays (see the module's docstring)
