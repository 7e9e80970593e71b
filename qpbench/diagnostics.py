"""Structural diagnostics of a QP: reported, never raised (SPEC Sect. 4, "known traps")."""

from __future__ import annotations

import threading
from dataclasses import asdict, dataclass

import highspy
import numpy as np

from .capture import captured_output
from .qp import QP
from .tolerances import CHECKS

#: Relative threshold on singular/eigen values below which they count as zero.
RANK_RTOL = CHECKS["psd_relative"]


@dataclass(frozen=True)
class Diagnostics:
    """What is structurally notable about a QP.

    Attributes
    ----------
    P_symmetric :
        Whether the ``P`` given was symmetric up to rounding (the QP stores its symmetric part).
    P_asymmetry :
        ``max |P - P^T|`` of the ``P`` given.
    P_min_eigenvalue :
        Smallest eigenvalue of the symmetric part of ``P``.
    P_psd, P_pd :
        Positive semidefinite (the QP is convex) / definite, up to :data:`RANK_RTOL` relative
        to ``||P||`` (:attr:`qpbench.qp.QP.psd_tolerance`).
    P_condition :
        2-norm condition number of ``P`` (``inf`` when singular).
    A_rows, A_rank :
        Equality rows and numerical rank of ``A`` (``A_rank < A_rows``: dependent equalities).
    A_condition :
        Ratio of extreme singular values of ``A`` (``inf`` when rank deficient).
    G_rows :
        Inequality rows.
    box_min_width :
        Smallest ``ub - lb`` (``inf`` when there is no box).
    primal_feasible :
        Whether some ``x`` meets every constraint (LP feasibility check, SciPy's HiGHS);
        ``None`` when the check itself did not conclude.
    warnings :
        Human-readable notes for what deserves attention.
    """

    P_symmetric: bool
    P_asymmetry: float
    P_min_eigenvalue: float
    P_psd: bool
    P_pd: bool
    P_condition: float
    A_rows: int
    A_rank: int
    A_condition: float
    G_rows: int
    box_min_width: float
    primal_feasible: bool | None
    warnings: tuple[str, ...]

    def as_dict(self) -> dict:
        """Flat dictionary (``warnings`` joined by ``"; "``)."""
        d = asdict(self)
        d["warnings"] = "; ".join(self.warnings)
        return d


def compute_diagnostics(qp: QP) -> Diagnostics:
    """Compute the structural diagnostics of ``qp``."""
    P = qp.P
    asymmetry = qp.P_asymmetry
    scale = max(float(np.max(np.abs(P))), 1.0)
    min_eig = float(qp.P_eigenvalues[0])
    psd, pd = qp.is_convex, qp.is_strictly_convex
    P_condition = float(np.linalg.cond(P)) if pd else np.inf
    A_rank, A_condition = 0, 1.0
    if qp.A is not None:
        s = np.linalg.svd(qp.A, compute_uv=False)
        A_rank = int(np.sum(s > RANK_RTOL * max(s[0], 1.0)))
        A_condition = float(s[0] / s[-1]) if A_rank == min(qp.A.shape) and s[-1] > 0 else np.inf
    box_min_width = float(np.min(qp.ub - qp.lb)) if qp.lb is not None else np.inf

    feasible = compute_feasibility(qp)
    warnings = []
    if feasible is False:
        warnings.append("the constraints are infeasible (LP check): no x meets them all")
    if asymmetry > RANK_RTOL * scale:
        warnings.append(f"P was not symmetric (max |P - P^T| = {asymmetry:.3g}): its symmetric part is the problem")
    if not psd:
        warnings.append(
            f"P is indefinite (min eigenvalue {min_eig:.3g}): the QP is not convex, "
            "no answer is certified and there is no reference optimum"
        )
    elif not pd:
        within = f", zero within the tolerance {qp.psd_tolerance:.3g} = 1e-10 ||P||" if min_eig < 0 else ""
        warnings.append(f"P is only positive semidefinite (min eigenvalue {min_eig:.3g}{within})")
    if qp.A is not None and A_rank < qp.n_eq:
        warnings.append(f"A has {qp.n_eq} rows but rank {A_rank}: dependent equalities")
    if qp.A is not None and A_rank > 0 and np.isfinite(A_condition) and A_condition > 1e8:
        warnings.append(f"A is ill-conditioned (condition {A_condition:.3g})")
    if box_min_width == 0.0:
        warnings.append("the box pins some variables (lb == ub)")
    return Diagnostics(
        P_symmetric=asymmetry <= RANK_RTOL * scale,
        P_asymmetry=asymmetry,
        P_min_eigenvalue=min_eig,
        P_psd=bool(psd),
        P_pd=bool(pd),
        P_condition=P_condition,
        A_rows=qp.n_eq,
        A_rank=A_rank,
        A_condition=A_condition,
        G_rows=qp.n_ineq,
        box_min_width=box_min_width,
        primal_feasible=feasible,
        warnings=tuple(warnings),
    )


def compute_feasibility(qp: QP) -> bool | None:
    """Whether the constraints of ``qp`` admit a point: a zero-cost LP solved by HiGHS.

    Returns ``True`` (feasible), ``False`` (infeasible) or ``None`` (the LP did not conclude).
    With a zero cost the LP cannot be unbounded, so HiGHS's "unbounded or infeasible" is infeasible.
    HiGHS is called through its own Python API (``highspy``): SciPy's ``linprog`` spends some 1 ms
    around a 50 us solve, on every failed tick of a closed loop.
    """
    rows = [(qp.A, qp.b, qp.b)] if qp.A is not None and qp.b is not None else []
    if qp.G is not None and qp.h is not None:
        rows.append((qp.G, np.full(qp.n_ineq, -np.inf), qp.h))
    if not rows:
        return True  # a box alone, and the QP's box is never crossed
    M = np.vstack([m for m, _, _ in rows])
    lower, upper = np.concatenate([lo for _, lo, _ in rows]), np.concatenate([hi for _, _, hi in rows])
    lb, ub = qp.bounds or (np.full(qp.n, -np.inf), np.full(qp.n, np.inf))
    highs = _highs()
    highs.clearModel()
    highs.addVars(qp.n, lb, ub)
    row, column = np.nonzero(M)
    starts = np.searchsorted(row, np.arange(M.shape[0])).astype(np.int32)
    highs.addRows(M.shape[0], lower, upper, len(row), starts, column.astype(np.int32), M[row, column])
    highs.run()
    status = highs.getModelStatus()
    if status == highspy.HighsModelStatus.kOptimal:
        return True
    if status in (highspy.HighsModelStatus.kInfeasible, highspy.HighsModelStatus.kUnboundedOrInfeasible):
        return False
    return None


_LOCAL = threading.local()


def _highs() -> highspy.Highs:
    """This thread's HiGHS instance, silent (its banner at creation captured), cleared for each LP."""
    highs = getattr(_LOCAL, "highs", None)
    if highs is None:
        with captured_output():
            highs = highspy.Highs()
        highs.setOptionValue("output_flag", False)
        _LOCAL.highs = highs
    return highs
