"""A closed loop's per-tick checks of a handful of numbers, in compiled code.

A tick checks its command, its next joint angles and its bounds: vectors of a few entries, where
NumPy's ufunc and reduction (``np.isfinite(x).all()``, ``np.abs(h).max()``: some 1.8 us each
here) cost several times the check (0.25 us).
"""

from __future__ import annotations

import numpy as np

from qpbench.kernel_cache import njit


@njit(cache=True)
def all_finite(values: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether every entry of ``values`` is finite (no NaN, no infinity)."""
    for value in values.flat:
        if not np.isfinite(value):
            return False
    return True


@njit(cache=True)
def all_within(values: np.ndarray, bound: float) -> bool:  # pragma: no cover - compiled
    """Whether every entry of ``values`` is at most ``bound`` in magnitude (False for a NaN, and for
    an infinity where ``bound`` is finite)."""
    for value in values.flat:
        if not abs(value) <= bound:
            return False
    return True
