"""The pseudo-inverse (JMPI) baseline the book compares against (Sect. 3.4.2, Fig. 5.3f).

The book's "Jacobian matrix pseudo-inverse" controller takes ``u = J^+ x_r'``: the minimum-norm
velocity that meets the task equality, with every joint limit and obstacle row ignored. For
any qpbench QP this is the equality-constrained minimizer with the inequalities and the box
dropped,

.. math::
    \\begin{bmatrix} P & A^T \\\\ A & 0 \\end{bmatrix}
    \\begin{bmatrix} x \\\\ y \\end{bmatrix} = \\begin{bmatrix} -q \\\\ b \\end{bmatrix},

solved in the least-squares sense (dependent rows allowed). For ``P = I, q = 0`` it is exactly
``x = A^+ b``; for chapter 1's ``q = -K alpha`` it is the book's
``J^+ v + (I - J^+ J) K alpha``. It is a solver in the registry only so that the closed loop can
run it; its certificate shows the inequalities and bounds it violates.
"""

from __future__ import annotations

import time

import numpy as np

from ..qp import QP
from ..result import SolveResult, SolveStatus
from ..tolerances import Profile
from .base import Solver


class JmpiSolver(Solver):
    """Equality-constrained minimizer, inequalities and bounds ignored (the book's JMPI)."""

    name = "jmpi"
    version = np.__version__

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """``x, y`` from the KKT system of ``min 1/2 x^T P x + q^T x s.t. A x = b`` (lstsq)."""
        start = time.perf_counter()
        n, m = qp.n, qp.n_eq
        kkt = np.zeros((n + m, n + m))
        kkt[:n, :n] = qp.P
        A, b = qp.equalities or (np.zeros((0, n)), np.zeros(0))
        rhs = np.concatenate([-qp.q, b])
        kkt[:n, n:], kkt[n:, :n] = A.T, A
        solution = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
        wall_time = time.perf_counter() - start
        return SolveResult(
            qp,
            self.name,
            self.version,
            profile.name,
            SolveStatus.SOLVED,
            reason="inequalities and bounds ignored by design",
            x=solution[:n],
            y=solution[n:] if m else None,
            z=np.zeros(qp.n_ineq) if qp.n_ineq else None,
            z_box=np.zeros(n) if qp.lb is not None or qp.ub is not None else None,
            wall_time=wall_time,
        )
