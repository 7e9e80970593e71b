"""What a solver prints while it solves (banners, logs), captured at the file-descriptor level.

Compiled solvers write to the process's stdout and stderr directly (HiGHS prints its banner on
its first call), past Python's ``sys.stdout``. :func:`captured_output` points descriptors 1 and 2
at a temporary file for the duration of a block and hands back what was written there, so that
qpbench's own output stays readable; ``qpbench -vv`` logs it.
"""

from __future__ import annotations

import ctypes
import io
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stderr, redirect_stdout

_LIBC = ctypes.CDLL(None)


def _flush() -> None:
    """Flush Python's and C's buffered output, so that it lands before descriptors move."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, ValueError, OSError):
            pass
    _LIBC.fflush(None)


@contextmanager
def captured_output() -> Iterator[list[str]]:
    """Capture descriptors 1 and 2 in the block; the yielded list then holds the text written.

    Where a descriptor cannot be duplicated (closed), nothing is captured and the list stays
    empty.
    """
    text: list[str] = []
    python = io.StringIO()  # sys.stdout may not be descriptor 1 (pytest, notebooks)
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:
        with redirect_stdout(python), redirect_stderr(python):
            yield text
        text.append(python.getvalue())
        return
    with tempfile.TemporaryFile() as sink:
        _flush()
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            with redirect_stdout(python), redirect_stderr(python):
                yield text
        finally:
            _flush()
            for fd, copy in zip((1, 2), saved):
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            text.append(python.getvalue() + sink.read().decode(errors="replace"))
