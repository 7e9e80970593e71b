"""The certificate's fields in exact rational arithmetic, for the verdicts rounding cannot decide.

Every binary64 number is a fraction ``m / 2**e``: the QP's data and a stored answer are exact
rationals, and so are the certificate's sums of them when evaluated with
:class:`fractions.Fraction`. :func:`compute_exact_fields` gives the fields of
:mod:`qpbench.certificate` (same definitions: max-norms, positive parts, the duality gap of
qpsolvers) with no rounding at all; ``qpbench show PROBLEM --exact RUN`` prints them beside the
binary64 values and their rounding bounds (:mod:`qpbench.rounding`), and the verdict each gives.

The work grows with the nonzeros of ``P``, ``A`` and ``G``; problems with more than
:data:`EXACT_TERMS` of them are refused (a ``ProblemError`` naming the count).
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import numpy as np
import pandas as pd

from .certificate import absent_as_empty, compute_certificate
from .exceptions import ProblemError, ResultsError
from .qp import QP
from .tolerances import get_profile
from .validation import as_vector

#: Most nonzeros of ``P``, ``A`` and ``G`` together that exact arithmetic takes on (about a
#: second per hundred thousand on one core).
EXACT_TERMS = 1_000_000

_Row = list[tuple[int, Fraction]]


def _exact(v: np.ndarray, name: str) -> list[Fraction]:
    """``v``'s entries as fractions (a NaN or infinite entry has no exact value)."""
    if not np.all(np.isfinite(v)):
        raise ProblemError(name, "has a NaN or infinite entry: no exact value")
    return [Fraction(value) for value in v.tolist()]


def _rows(M: np.ndarray) -> list[_Row]:
    """The nonzero entries of each row of ``M``, as fractions."""
    return [[(j, Fraction(M[i, j])) for j in np.flatnonzero(M[i]).tolist()] for i in range(M.shape[0])]


def _times(rows: Sequence[_Row], x: Sequence[Fraction]) -> list[Fraction]:
    """``M @ x`` from ``M``'s rows."""
    return [sum((a * x[j] for j, a in row), Fraction(0)) for row in rows]


def _transpose_times(rows: Sequence[_Row], y: Sequence[Fraction], n: int) -> list[Fraction]:
    """``M^T @ y`` from ``M``'s rows."""
    out = [Fraction(0)] * n
    for row, yi in zip(rows, y):
        for j, a in row:
            out[j] += a * yi
    return out


def _positive(v: Fraction) -> Fraction:
    return max(v, Fraction(0))


def exact_terms(qp: QP) -> int:
    """The nonzeros of ``P``, ``A`` and ``G`` (what :func:`compute_exact_fields` multiplies)."""
    return sum(int(np.count_nonzero(M)) for M in (qp.P, qp.A, qp.G) if M is not None)


def compute_exact_fields(
    qp: QP, x: np.ndarray, y: np.ndarray | None, z: np.ndarray | None, z_box: np.ndarray | None
) -> dict[str, Fraction]:
    """The exact value of each checked field of the certificate of ``(x, y, z, z_box)``.

    Parameters
    ----------
    qp :
        The problem (its data taken as the exact binary fractions they are).
    x, y, z, z_box :
        The candidate, as :func:`~qpbench.certificate.compute_certificate` takes it; without
        duals only ``primal_residual`` is returned.

    Raises
    ------
    ProblemError
        If ``qp`` has more than :data:`EXACT_TERMS` nonzeros (field ``size``), or a candidate
        vector has the wrong shape or a NaN (the field names the vector).
    """
    terms = exact_terms(qp)
    if terms > EXACT_TERMS:
        raise ProblemError("size", f"{terms} nonzeros in P, A and G; exact arithmetic takes at most {EXACT_TERMS}")
    n = qp.n
    xs = _exact(as_vector(x, "x", n), "x")
    y, z, z_box = absent_as_empty(qp, y, z, z_box)
    A, b = qp.equalities or (np.zeros((0, n)), np.zeros(0))
    G, h = qp.inequalities or (np.zeros((0, n)), np.zeros(0))
    lb, ub = qp.bounds or (np.full(n, -np.inf), np.full(n, np.inf))
    A_rows, G_rows = _rows(A), _rows(G)
    bs, hs = _exact(b, "b"), _exact(h, "h")
    Ax, Gx = _times(A_rows, xs), _times(G_rows, xs)
    lower = [(j, Fraction(v)) for j, v in enumerate(lb.tolist()) if np.isfinite(v)]
    upper = [(j, Fraction(v)) for j, v in enumerate(ub.tolist()) if np.isfinite(v)]
    primal = [abs(a - bi) for a, bi in zip(Ax, bs)] + [_positive(g - hi) for g, hi in zip(Gx, hs)]
    primal += [_positive(bound - xs[j]) for j, bound in lower] + [_positive(xs[j] - bound) for j, bound in upper]
    fields = {"primal_residual": max(primal, default=Fraction(0))}
    if y is None or z is None or z_box is None:
        return fields
    ys, zs, zb = _exact(y, "y"), _exact(z, "z"), _exact(z_box, "z_box") if qp.lb is not None else [Fraction(0)] * n
    Px = _times(_rows(qp.P), xs)
    ATy, GTz = _transpose_times(A_rows, ys, n), _transpose_times(G_rows, zs, n)
    stationarity = [Px[j] + Fraction(qp.q[j]) + ATy[j] + GTz[j] + zb[j] for j in range(n)]
    finite_lower, finite_upper = {j for j, _ in lower}, {j for j, _ in upper}
    infeasibility = [_positive(-v) for v in zs]
    infeasibility += [_positive(-zb[j]) for j in range(n) if j not in finite_lower]
    infeasibility += [_positive(zb[j]) for j in range(n) if j not in finite_upper]
    complementarity = [abs(zi) * _positive(hi - g) for zi, hi, g in zip(zs, hs, Gx)]
    complementarity += [_positive(-zb[j]) * _positive(xs[j] - bound) for j, bound in lower]
    complementarity += [_positive(zb[j]) * _positive(bound - xs[j]) for j, bound in upper]
    gap = sum((a * b for a, b in zip(xs, Px)), Fraction(0)) + sum(Fraction(qj) * xj for qj, xj in zip(qp.q, xs))
    gap += sum(bi * yi for bi, yi in zip(bs, ys)) + sum(hi * zi for hi, zi in zip(hs, zs))
    gap += sum(bound * min(zb[j], Fraction(0)) for j, bound in lower)
    gap += sum(bound * max(zb[j], Fraction(0)) for j, bound in upper)
    fields.update(
        {
            "dual_residual": max((abs(v) for v in stationarity), default=Fraction(0)),
            "dual_infeasibility": max(infeasibility, default=Fraction(0)),
            "complementarity": max(complementarity, default=Fraction(0)),
            "duality_gap": abs(gap),
        }
    )
    return fields


def _verdict(value: float, bound: float, limit: float) -> str:
    """``pass``, ``fail`` or ``unresolved`` of a binary64 value with its rounding bound."""
    if not value - bound <= limit:
        return "fail"
    return "pass" if value + bound <= limit else "unresolved"


def _stored_answer(record: dict) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """``(x, y, z, z_box)`` of a journal record's stored answer.

    Raises
    ------
    ResultsError
        If the record's answer is not four lists of numbers (``x`` one, the others or ``None``).
    """
    answer = record["answer"]
    try:
        x, *duals = (None if answer.get(k) is None else np.asarray(answer[k], dtype=float) for k in ANSWER_KEYS)
    except (TypeError, ValueError) as error:
        raise ResultsError(f"the stored answer of {record.get('solver')} is not lists of numbers ({error})") from None
    if x is None or any(v.ndim != 1 for v in (x, *duals) if v is not None):
        raise ResultsError(f"the stored answer of {record.get('solver')} has no x, or a field that is not a vector")
    return x, duals[0], duals[1], duals[2]


#: The fields of a stored answer (:data:`~qpbench.results.ANSWER`).
ANSWER_KEYS = ("x", "y", "z", "z_box")


def exact_verdicts(qp: QP, records: Sequence[dict]) -> pd.DataFrame:
    """Each checked field of each stored answer, in binary64 and exactly, with both verdicts.

    Parameters
    ----------
    qp :
        The problem the answers were given for.
    records :
        Journal records of ``qp`` with a stored answer (:meth:`~qpbench.results.Journal.answers`).

    Returns
    -------
    DataFrame
        ``solver, profile, field, value, bound, exact, limit, binary64, verdict``: the binary64
        value and its rounding bound, the exact value (rounded to the nearest binary64 for
        printing; an exact zero is 0), the limit, the binary64 verdict (``pass``, ``fail``,
        ``unresolved``) and the exact one (``pass`` or ``fail``).
    """
    if (terms := exact_terms(qp)) > EXACT_TERMS:
        raise ProblemError("size", f"{terms} nonzeros in P, A and G; exact arithmetic takes at most {EXACT_TERMS}")
    rows = []
    for record in records:
        x, y, z, z_box = _stored_answer(record)
        cert = compute_certificate(qp, x, y, z, z_box)
        exact = {} if not np.all(np.isfinite(x)) else compute_exact_fields(qp, x, y, z, z_box)  # NaN: no exact value
        profile = get_profile(record["profile"])
        for name in profile.limits():
            value, bound, limit = getattr(cert, name), cert.bounds.get(name, 0.0), cert.limit(name, profile)
            rows.append(
                {
                    "solver": record["solver"],
                    "profile": record["profile"],
                    "field": name,
                    "value": value,
                    "bound": bound,
                    "exact": float(exact[name]) if name in exact else np.nan,
                    "limit": limit,
                    "binary64": _verdict(value, bound, limit),
                    "verdict": ("pass" if exact[name] <= Fraction(limit) else "fail") if name in exact else "fail",
                }
            )
    return pd.DataFrame(rows)
