"""Numba's disk cache of qpbench's compiled kernels, dropped whole when one kernel's source changes.

Numba keys each cached function on its own file alone. A kernel that calls or inlines a kernel
of another file (:func:`~qpbench.rnn.compiled.advance_built` inlines :mod:`~qpbench.rnn.kernels`'s
loops and :mod:`~qpbench.kkt`'s sums) would go on running the callee's old code after that file
changed: after a ``git pull`` into an editable install, or an edit. :func:`refresh_kernel_cache`
compares a hash of every kernel file with the one it recorded and, where they differ, deletes
numba's cache files of those files, so that the kernels compile anew. Kernels are declared with
this module's :func:`njit`, which runs it once per process before the first kernel is defined
(so before any kernel loads from the disk cache), and ``import qpbench`` reads no file.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterable
from functools import cache
from pathlib import Path
from typing import Any

import numba

#: The file that records the hash of the kernel sources the cache was built from.
STAMP = "qpbench-kernels.sha256"


def kernel_files(root: Path) -> list[Path]:
    """The ``.py`` files under ``root`` (links followed, resolved) that define numba kernels."""
    found = set()
    for directory, _, names in os.walk(root, followlinks=True):
        if "__pycache__" in directory:
            continue
        for name in names:
            path = Path(directory, name)
            if name.endswith(".py") and _defines_kernels(path.read_text(encoding="utf-8")):
                found.add(path.resolve())
    return sorted(found)


def _defines_kernels(source: str) -> bool:
    """Whether a module's source has a function decorated with numba's ``njit``."""
    return any(line.startswith("@njit") for line in source.splitlines())


def sources_hash(files: Iterable[Path]) -> str:
    """The hash of the files' contents, in order."""
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.read_bytes())
    return digest.hexdigest()


def refresh_kernel_cache(root: Path | None = None) -> bool:
    """Delete numba's cache files (``*.nbi``, ``*.nbc``) next to the kernels under ``root`` (the
    qpbench package) if their sources changed since the last call; returns whether it did.

    A cache it cannot read or write (a read-only install) is left to numba.
    """
    root = root or Path(__file__).parent
    try:
        files = kernel_files(root)
        stamp = root.resolve() / "__pycache__" / STAMP
        current = sources_hash(files)
        if stamp.exists() and stamp.read_text(encoding="utf-8") == current:
            return False
        for directory in {path.parent / "__pycache__" for path in files}:
            for cached in (*directory.glob("*.nbi"), *directory.glob("*.nbc")):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(current, encoding="utf-8")
        return True
    except OSError:
        return False


@cache
def _refreshed() -> bool:
    """:func:`refresh_kernel_cache` of the installed package, once per process."""
    return refresh_kernel_cache()


def njit(*args: Any, **options: Any) -> Callable:
    """:func:`numba.njit` for qpbench's kernels (``@njit(cache=True)``), after numba's disk cache
    was checked against the kernels' sources (:func:`refresh_kernel_cache`, once per process)."""
    _refreshed()
    return numba.njit(*args, **options)
