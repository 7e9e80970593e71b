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
from contextlib import ExitStack, contextmanager, redirect_stderr, redirect_stdout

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
def captured_output(stderr: bool = True) -> Iterator[list[str]]:
    """Capture descriptor 1 (and 2 unless ``stderr=False``) in the block; the yielded list then
    holds the text written.

    ``stderr=False`` leaves progress bars and warnings on the terminal (a closed loop). Where a
    descriptor cannot be duplicated (closed), the text written to it is not captured.
    """
    text: list[str] = []
    fds = (1, 2) if stderr else (1,)
    python = io.StringIO()  # sys.stdout may not be descriptor 1 (pytest, notebooks)
    redirects = [redirect_stdout(python), *([redirect_stderr(python)] if stderr else [])]
    try:
        saved = [os.dup(fd) for fd in fds]
    except OSError:
        saved = []
    with tempfile.TemporaryFile() as sink, ExitStack() as stack:
        _flush()
        for fd in fds[: len(saved)]:
            os.dup2(sink.fileno(), fd)
        try:
            for redirect in redirects:
                stack.enter_context(redirect)
            yield text
        finally:
            stack.close()
            _flush()
            for fd, copy in zip(fds, saved):
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            text.append(python.getvalue() + sink.read().decode(errors="replace"))
