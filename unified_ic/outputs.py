"""Writing results atomically: a failed command leaves the file system as it was.

Results are written into a staging area and moved into place only when the work succeeded.
The staging area is made in a folder that already exists (the target folder itself, or the
nearest existing ancestor of the target), and missing parent folders of the target are made
only when the result is committed; if that fails, the folders made are removed again. New
files get the usual mode ``0o666 & ~umask`` (new folders ``0o777 & ~umask``); a replaced
file keeps its mode. One output is written by one command at a time: a second command for
the same target (however spelled) while the first works is refused (an advisory lock in the
cache folder, released by the system if the first dies: :mod:`unified_ic.output_locks`).
Staging areas are named by their target's digest, so the removal of those a killed command
left touches this target's only. JSON is written strictly (no ``NaN`` or ``Infinity``: non-finite
numbers become ``null``).
"""

from __future__ import annotations

import contextlib
import glob
import json
import math
import os
import secrets
import shutil
import stat
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from unified_ic.interrupts import raise_if_requested
from unified_ic.output_locks import OutputBusyError, exclusive, output_digest

__all__ = [
    "OutputBusyError",
    "atomic_directory",
    "atomic_file",
    "exclusive_output",
    "finite_json",
    "json_text",
    "output_problem",
]

_ATTEMPTS = 100
_TOKEN_BYTES = 4  # of a staging area's random name


def output_problem(target: Path, *, directory: bool) -> str | None:
    """Why ``target`` cannot be written as a folder (``directory``) or a file, else ``None``.

    Checks what can be known without writing: the target's type and that its nearest
    existing ancestor is a folder. Whether that folder is writable is found out by creating
    the staging area (:func:`atomic_file`, :func:`atomic_directory`), before any work.
    """
    target = Path(target)
    if not str(target) or target.name in ("", ".", ".."):
        return "expected a path ending in a file or folder name"
    if directory and target.exists() and Path.cwd().resolve().is_relative_to(target.resolve()):
        return "it contains the current folder, which the output would replace"
    if target.is_symlink() and not target.exists():
        return "it is a broken symbolic link"
    if directory and target.exists() and not target.is_dir():
        return "it is an existing file (expected a folder)"
    if not directory and target.is_dir():
        return "it is an existing folder (expected a file name)"
    for ancestor in target.parents:
        if ancestor.exists():
            return None if ancestor.is_dir() else f"{ancestor} is a file, not a folder"
        if ancestor.is_symlink():
            return f"{ancestor} is a broken symbolic link"
    return None


def _normalized(target: Path) -> Path:
    """``target`` absolute. A parent that is not an existing folder yet loses its ``..`` by
    lexical normalization (``new/../x`` is ``x``, where making ``new/..`` would fail); an
    existing parent is kept as the system resolves it (symbolic links included)."""
    target = Path(target).absolute()
    if target.parent.is_dir():
        return target
    return Path(os.path.normpath(target.parent)) / target.name


def _nearest_existing_folder(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"no existing folder above {path}")


def _unique(folder: Path, prefix: str, suffix: str, create: Callable[[Path], None]) -> Path:
    for _ in range(_ATTEMPTS):
        candidate = folder / f"{prefix}{secrets.token_hex(_TOKEN_BYTES)}{suffix}"
        try:
            create(candidate)
        except FileExistsError:
            continue
        return candidate
    raise FileExistsError(f"no free staging name in {folder}")


def _remove_stale(home: Path, prefix: str, suffix: str) -> None:
    """Remove the staging areas of this output (named as :func:`_unique` names them, with
    the output's digest) that a killed command left (SIGKILL, a power cut): with the
    output's lock held, no live command is writing them; another output's are other names."""
    pattern = f"{glob.escape(prefix)}{'?' * 2 * _TOKEN_BYTES}{glob.escape(suffix)}"
    for stale in home.glob(pattern):
        if stale.is_dir() and not stale.is_symlink():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                stale.unlink()


def _staging_prefix(name: str, target: Path) -> str:
    """The start of the names of ``target``'s staging areas: its name (to be recognized)
    and its digest (to be told apart from another output of that name staged there)."""
    return f".{name}.partial-{output_digest(target)}-"


def exclusive_output(target: Path) -> contextlib.AbstractContextManager[None]:
    """The lock :func:`atomic_directory` and :func:`atomic_file` hold, for an output written
    in place over a longer time (a sweep's folder): while held, a second command for the
    same ``target`` (however spelled) is refused (:class:`OutputBusyError`)."""
    return exclusive(Path(target))


def _create_file(path: Path) -> None:
    # the mode 0o666 is reduced by the umask, as for open(path, "w")
    os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing ancestors; return those created, outermost first."""
    missing = []
    for candidate in (folder, *folder.parents):
        if candidate.is_dir():
            break
        missing.append(candidate)
    created: list[Path] = []
    try:
        for candidate in reversed(missing):
            candidate.mkdir()
            created.append(candidate)
    except BaseException:
        _remove_folders(created)
        raise
    return created


def _remove_folders(created: list[Path]) -> None:
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()


@contextlib.contextmanager
def atomic_directory(target: Path) -> Iterator[Path]:
    """Yield a fresh staging folder; on success its content moves into the folder ``target``.

    If ``target`` does not exist, the staging folder (made in the nearest existing ancestor)
    is renamed to it, after making its missing parents. If it exists, the staging folder is
    made inside it and its items are moved in: files already in ``target`` with other names
    are kept, same names are replaced. If the body raises, the staging folder is deleted
    and nothing else has changed.
    """
    target = _normalized(target)
    home = target if target.is_dir() else _nearest_existing_folder(target.parent)
    with exclusive(target):
        prefix = _staging_prefix(target.name, target)
        _remove_stale(home, prefix, "")
        staging = _unique(home, prefix, "", lambda p: p.mkdir(0o777))
        try:
            yield staging
            raise_if_requested()
            if target.is_dir():
                for item in staging.iterdir():
                    destination = target / item.name
                    if destination.is_dir() and not destination.is_symlink():
                        shutil.rmtree(destination)
                    os.replace(item, destination)
            else:
                _move_into_place(staging, target)
        finally:
            shutil.rmtree(staging, ignore_errors=True)


@contextlib.contextmanager
def atomic_file(target: Path) -> Iterator[Path]:
    """Yield an empty temporary file (same suffix as ``target``); on success it replaces
    ``target``.

    The temporary file is made in the nearest existing folder above ``target``, with the
    mode a new file gets (``0o666 & ~umask``); if ``target`` exists its mode is kept. Missing
    parent folders are made only on success. If the body raises, the temporary file is
    deleted and nothing else has changed.
    """
    target = _normalized(target)
    home = _nearest_existing_folder(target.parent)
    with exclusive(target):
        prefix = _staging_prefix(target.stem, target)
        _remove_stale(home, prefix, target.suffix)
        temporary = _unique(home, prefix, target.suffix, _create_file)
        try:
            yield temporary
            raise_if_requested()
            if target.exists():
                os.chmod(temporary, stat.S_IMODE(os.stat(target).st_mode))
            _move_into_place(temporary, target)
        finally:
            temporary.unlink(missing_ok=True)


def _move_into_place(source: Path, target: Path) -> None:
    """Rename ``source`` to ``target`` (a file replacing one, or a folder where none is),
    making ``target``'s missing parent folders first and removing them again on failure."""
    created = _make_parents(target.parent)
    try:
        os.replace(source, target)
    except BaseException:
        _remove_folders(created)
        raise


def finite_json(value: object) -> object:
    """``value`` with NumPy scalars and arrays as Python objects and every non-finite float
    (``nan``, ``inf``) as ``None``, recursively through dicts, lists and tuples."""
    if isinstance(value, dict):
        return {key: finite_json(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [finite_json(item) for item in value]
    if isinstance(value, np.ndarray):
        return finite_json(value.tolist())
    if isinstance(value, np.generic):
        return finite_json(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def json_text(data: object, *, indent: int | None = 2) -> str:
    """Strict JSON of ``data`` (see :func:`finite_json`); never writes NaN or Infinity."""
    return json.dumps(finite_json(data), indent=indent, allow_nan=False)
