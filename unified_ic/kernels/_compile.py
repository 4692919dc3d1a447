"""How the kernels are compiled: the backend, and where Numba caches the compiled code.

The backend is an explicit choice, read once at import from ``UNIFIED_IC_KERNELS``:

- ``numba`` (the default): every kernel is compiled by Numba on first use and cached on
  disk in :func:`~unified_ic.data.cache_folder` (or ``NUMBA_CACHE_DIR`` where the user sets
  it), never in the package's folder;
- ``python``: the same functions run as plain Python and NumPy, nothing compiles (slow: for
  debugging, for platforms without Numba's compiler, and for the tests that compare the
  backends).

A run's summary names the backend that ran (``kernels_backend``).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import logging
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numba import njit
from numba.core import caching

from unified_ic.data import cache_folder
from unified_ic.exceptions import InvalidParameterError

__all__ = ["BACKEND", "BACKENDS", "COLD_AT_IMPORT", "cache_is_filled", "compiled", "inlined"]

#: The kernels' backends (``UNIFIED_IC_KERNELS``).
BACKENDS = ("numba", "python")
_chosen = os.environ.get("UNIFIED_IC_KERNELS", "numba").strip() or "numba"
if _chosen not in BACKENDS:
    raise InvalidParameterError("UNIFIED_IC_KERNELS", _chosen, " or ".join(BACKENDS))
#: The backend of this process.
BACKEND = _chosen


def _numba_cache_class(name: str) -> Any:
    """A class of Numba's cache machinery (public names in current Numba, with a leading
    underscore in older releases)."""
    return getattr(caching, name, None) or getattr(caching, f"_{name}")


_CacheImpl = _numba_cache_class("CacheImpl")
_NumbaCacheDirLocator = _numba_cache_class("UserProvidedCacheLocator")
_NumbaCacheLocator: Any = caching._CacheLocator
_SourceFileBackedLocatorMixin: Any = caching._SourceFileBackedLocatorMixin

_uncached: list[str] = []  # kernels that could not be cached (no writable location)
_KERNELS = Path(__file__).resolve().parent


def _kernels_stamp() -> str:
    """A hash of every kernel module's source: a kernel compiled with another module's
    kernels inlined is stale when any of them changes, not only its own file. (Numba asks
    for it once per kernel: hashed again only when a file's size or time changes.)"""
    paths = sorted(_KERNELS.glob("*.py"))
    return _hash_sources(tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in paths))


@functools.lru_cache(maxsize=4)
def _hash_sources(files: tuple[tuple[str, int, int], ...]) -> str:
    digest = hashlib.sha256()
    for name, _, _ in files:
        path = Path(name)
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


class _CacheLocator(_SourceFileBackedLocatorMixin, _NumbaCacheLocator):
    """Numba's cache location for the kernels: ``cache_folder()/numba``, never the package's
    own folder (the installed files are pip's: a cache written there outlives ``pip
    uninstall`` and, left alone, turns the folder into a namespace package that shadows a
    later editable install). Functions of other files are left to Numba's own locators."""

    def __init__(self, py_func: Callable[..., Any], py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        folder = cache_folder() / "numba" / self.get_suitable_cache_subpath(py_file)
        self._cache_path = str(folder)

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        return _kernels_stamp()

    @classmethod
    def from_function(cls, py_func: Callable[..., Any], py_file: str) -> Any:
        if Path(py_file).resolve().parent != _KERNELS:
            return None
        return super().from_function(py_func, py_file)


# ahead of Numba's in-tree locator (the package's folder); behind its NUMBA_CACHE_DIR locator,
# so that a folder the user names for Numba is honoured (NUMBA_CACHE_LOCATOR_CLASSES, where a
# user sets it, replaces the whole list)
if _CacheLocator not in _CacheImpl._locator_classes:
    _CacheImpl._locator_classes.insert(
        _CacheImpl._locator_classes.index(_NumbaCacheDirLocator) + 1, _CacheLocator
    )


def compiled(function: Callable[..., Any]) -> Any:
    """``function`` for the chosen backend: with Numba, its ``njit`` cached on disk (without a
    writable cache location, compiled uncached, once per process, with one warning, rather
    than cached anywhere else); with ``python``, the function itself."""
    return _compiled(function, {})


def inlined(function: Callable[..., Any]) -> Any:
    """:func:`compiled` for a small helper of the kernels: Numba inlines it into each kernel
    that calls it (``inline="always"``), so it is not compiled and cached on its own for each
    caller's types (a string or an integer constant argument would make a version each)."""
    return _compiled(function, {"inline": "always"})


def _compiled(function: Callable[..., Any], options: dict[str, Any]) -> Any:
    if BACKEND == "python":
        return function
    source = inspect.getfile(function)
    if any(
        locator.from_function(function, source) is not None
        for locator in (_NumbaCacheDirLocator, _CacheLocator)
    ):
        try:
            return njit(cache=True, nogil=True, **options)(function)
        except RuntimeError:  # a user's NUMBA_CACHE_LOCATOR_CLASSES found no location
            pass
    if not _uncached:
        logging.getLogger("unified_ic").warning(  # one line on stderr, as every warning
            "warning: the compiled kernels cannot be cached in %s (not a writable folder; "
            "set UNIFIED_IC_CACHE to one): they compile anew in every process",
            cache_folder() / "numba",
        )
    _uncached.append(function.__name__)
    return njit(nogil=True, **options)(function)


def cache_is_filled() -> bool:
    """Whether the kernels need no compilation in this process as far as can be told before
    it starts: the Python backend, or a cache folder that holds indexes of compiled kernels
    (a stale one, of other sources, still compiles; nothing tells that in advance)."""
    if BACKEND == "python":
        return True
    from numba.core import config

    subpath = _CacheLocator.get_suitable_cache_subpath(str(_KERNELS / "laws.py"))
    user_folder = getattr(config, "CACHE_DIR", "")  # NUMBA_CACHE_DIR
    roots = [Path(user_folder)] if user_folder else []
    roots.append(cache_folder() / "numba")
    return any(any((root / subpath).glob("*.nbi")) for root in roots)


#: The cache held no compiled kernels when this module was imported (before any compiled):
#: the first run of an install, which compiles for tens of seconds.
COLD_AT_IMPORT = not cache_is_filled()
