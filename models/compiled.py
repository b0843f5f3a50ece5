"""Compiled kernels: numba's ``njit`` with an on-disk cache keyed by the library's whole source.

numba checks a cached kernel only against its own source file, so a kernel that calls a kernel of another
file (the observer's step calls the gear's tyre law) keeps the old callee's machine code after that file
changes (numba docs, "Notes on caching": changes in symbols defined in a different file are not seen). Loads
would then be computed by old code under new version keys. Every kernel of this package is therefore cached
in a directory named by the SHA-256 of all ``*.py`` sources beside and below this file: any change to the
library compiles afresh, unchanged sources reuse the cache.

Cache root: ``$NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/gearlife/numba`` (``~/.cache``). Directories
of older sources are left in place; deleting them is always safe.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])

SOURCE_ROOT = Path(__file__).resolve().parent


def source_digest(root: Path = SOURCE_ROOT) -> str:
    """SHA-256 (hex) over the relative path and bytes of every ``*.py`` file under ``root``, in path order."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


@functools.cache
def cache_directory() -> Path | None:
    """The directory this package's kernels are cached in, or ``None`` when it cannot be created."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "gearlife", "numba"
    )
    directory = Path(base) / source_digest()[:16]
    try:
        directory.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError:
        return None
    return directory if os.access(directory, os.W_OK) else None


def kernel(**options: Any) -> Callable[[F], F]:
    """``numba.njit(cache=True, **options)`` with the cache in :func:`cache_directory` (no cache if unwritable)."""

    def decorate(function: F) -> F:
        directory = cache_directory()
        if directory is None:
            return numba.njit(cache=False, **options)(function)
        # numba.config's attributes are set at run time (no stubs): hence the attr-defined ignores
        previous = numba.config.CACHE_DIR  # type: ignore[attr-defined]
        numba.config.CACHE_DIR = str(directory)  # type: ignore[attr-defined]  # locator chosen while decorating
        try:
            return numba.njit(cache=True, **options)(function)
        finally:
            numba.config.CACHE_DIR = previous  # type: ignore[attr-defined]

    return decorate
