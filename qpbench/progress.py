"""Progress bars of long work: drawn on a terminal only (not in pipes or logs), off with ``-q``."""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterable
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")

_enabled = True


def set_progress(enabled: bool) -> None:
    """Turn every progress bar of this process on or off (``qpbench -q`` / ``--no-progress``)."""
    global _enabled
    _enabled = enabled


def progress_enabled() -> bool:
    """Whether :func:`set_progress` left the bars of this process on."""
    return _enabled


def progress_bar(
    iterable: Iterable[T] | None = None, *, desc: str, unit: str, total: int | None = None, enabled: bool = True
) -> tqdm:
    """A bar on stderr over ``iterable`` (or updated by hand up to ``total``).

    It is drawn only when stderr is a terminal and neither ``enabled`` nor :func:`set_progress`
    turned it off.
    """
    return tqdm(
        iterable,
        desc=desc,
        unit=unit,
        total=total,
        file=sys.stderr,
        dynamic_ncols=True,
        disable=None if (enabled and _enabled) else True,
    )


def use_thread_lock() -> None:
    """Bars of this process lock with a thread lock, not tqdm's default process semaphore: a worker
    process killed while it holds one would leave it to the resource tracker (a "leaked semaphore"
    warning at the parent's exit)."""
    tqdm.set_lock(threading.RLock())
