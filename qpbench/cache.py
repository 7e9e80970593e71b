"""Where qpbench keeps what it computes once: built suites and reference optima."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def cache_dir() -> Path:
    """The cache root: ``$QPBENCH_CACHE`` or ``~/.cache/qpbench``."""
    return Path(os.environ.get("QPBENCH_CACHE", Path.home() / ".cache" / "qpbench"))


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
