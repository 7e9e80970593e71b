"""Input checks of a quadratic program: shapes, NaN, infinities, bounds order.

Each check raises :class:`~qpbench.exceptions.ProblemError` naming the field and the
expected shape.
"""

from __future__ import annotations

import numpy as np

from .exceptions import ProblemError


def _real(value: object, field: str) -> None:
    """Refuse complex entries: casting them to float would drop their imaginary parts silently."""
    if np.iscomplexobj(value):  # type: ignore[arg-type]  # any array-like
        raise ProblemError(field, "has complex entries; expected real numbers")


def as_vector(value: object, field: str, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a float vector of shape ``(size,)``."""
    _real(value, field)
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ProblemError(field, f"cannot be read as a float array ({error})") from None
    if v.ndim != 1 or (size is not None and v.shape[0] != size):
        expected = f"({size},)" if size is not None else "(k,)"
        raise ProblemError(field, f"expected shape {expected}, got {v.shape}")
    return v


def as_matrix(value: object, field: str, rows: int | None, cols: int) -> np.ndarray:
    """Return ``value`` as a float matrix of shape ``(rows, cols)``."""
    _real(value, field)
    try:
        M = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ProblemError(field, f"cannot be read as a float array ({error})") from None
    if M.ndim == 1 and rows == 1:
        M = M.reshape(1, -1)
    expected_rows = rows if rows is not None else M.shape[0] if M.ndim == 2 else "k"
    if M.ndim != 2 or M.shape[1] != cols or (rows is not None and M.shape[0] != rows):
        raise ProblemError(field, f"expected shape ({expected_rows}, {cols}), got {M.shape}")
    return M


#: Largest magnitude of a finite entry: beyond it products such as ``x^T P x`` overflow doubles.
MAX_MAGNITUDE = 1e150


def check_magnitude(array: np.ndarray, field: str) -> None:
    """Raise if a finite entry of ``array`` exceeds :data:`MAX_MAGNITUDE` in magnitude."""
    if array.size == 0 or np.abs(array).max() <= MAX_MAGNITUDE:  # the usual case, one pass
        return
    finite = np.abs(array[np.isfinite(array)])
    if finite.size and finite.max() > MAX_MAGNITUDE:
        raise ProblemError(
            field,
            f"has an entry of magnitude {finite.max():.3g}, more than {MAX_MAGNITUDE:g}: "
            "products of such values overflow double precision (rescale the problem)",
        )


def check_finite(array: np.ndarray, field: str) -> None:
    """Raise if ``array`` holds a NaN, an infinity, or an entry beyond :data:`MAX_MAGNITUDE`."""
    if array.size == 0 or np.abs(array).max() <= MAX_MAGNITUDE:  # NaN and inf fail this test
        return
    if np.isnan(array).any():
        index = tuple(int(i) for i in np.argwhere(np.isnan(array))[0])
        raise ProblemError(field, f"contains NaN (first at index {index})")
    if np.isinf(array).any():
        index = tuple(int(i) for i in np.argwhere(np.isinf(array))[0])
        raise ProblemError(field, f"contains inf (first at index {index}); only lb/ub may be infinite")
    check_magnitude(array, field)


def check_bounds(lb: np.ndarray, ub: np.ndarray) -> None:
    """Raise if the box has NaN, ``lb = +inf``, ``ub = -inf`` or ``lb > ub``."""
    if np.abs(lb).max() <= MAX_MAGNITUDE and np.abs(ub).max() <= MAX_MAGNITUDE and (lb <= ub).all():
        return  # the usual case: a finite box (NaN and infinities take the checks below)
    for field, v in (("lb", lb), ("ub", ub)):
        if np.isnan(v).any():
            raise ProblemError(field, f"contains NaN at indices {np.flatnonzero(np.isnan(v)).tolist()}")
    if np.isposinf(lb).any():
        raise ProblemError("lb", f"is +inf at indices {np.flatnonzero(np.isposinf(lb)).tolist()}")
    if np.isneginf(ub).any():
        raise ProblemError("ub", f"is -inf at indices {np.flatnonzero(np.isneginf(ub)).tolist()}")
    check_magnitude(lb, "lb")
    check_magnitude(ub, "ub")
    crossed = np.flatnonzero(lb > ub)
    if crossed.size:
        i = int(crossed[0])
        raise ProblemError(
            "lb",
            f"lb > ub at indices {crossed.tolist()} (e.g. lb[{i}] = {lb[i]:.6g} > ub[{i}] = {ub[i]:.6g})",
        )
