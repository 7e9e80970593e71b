"""Where qpbench keeps what it computes once: built suites and reference optima."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .exceptions import ResultsError


def cache_dir() -> Path:
    """The cache root: ``$QPBENCH_CACHE`` or ``~/.cache/qpbench``."""
    return Path(os.environ.get("QPBENCH_CACHE", Path.home() / ".cache" / "qpbench"))


def check_writable(path: str | Path, what: str) -> Path:
    """``path`` if a file can be written there, else :class:`ResultsError` naming ``what`` it is for.

    Called before the work whose result goes there, so that a bad destination loses nothing.
    """
    path = Path(path)
    if path.is_dir():
        raise ResultsError(f"{what} {path}: is a directory, expected a file name")
    if not path.parent.is_dir():
        raise ResultsError(f"{what} {path}: no directory {path.parent}")
    try:
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}."):
            pass
    except OSError as error:
        raise ResultsError(f"{what} {path}: cannot write there ({error.strerror or error})") from None
    return path


def write_atomically(path: Path, write) -> None:
    """Call ``write(temporary_path)``, then rename the file onto ``path``: never a half-written file.

    A process killed while writing leaves only a stray temporary file; readers see the old
    file or the new one.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(handle)
    try:
        write(temporary)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
