"""``example-kkt``: minimise 1/2 x'Px + q'x subject to Ax = b by one solve of the KKT system.

Importing this module registers the solver (entry point ``qpbench.solvers``). It takes only
equality-constrained problems; any other is answered ``unsupported``, never a wrong answer.
"""

from __future__ import annotations

import numpy as np

from qpbench.qp import QP
from qpbench.result import SolveResult, SolveStatus
from qpbench.solvers import Solver, register_solver
from qpbench.tolerances import Profile


class KKTSolver(Solver):
    """Solve ``[[P, A'], [A, 0]] [x; y] = [-q; b]`` with NumPy (least squares if singular)."""

    name = "example-kkt"
    version = "0.1.0"

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """The KKT point of ``qp``, or ``unsupported`` when it has inequalities or bounds."""
        if qp.G is not None or qp.lb is not None:
            return SolveResult(
                qp,
                self.name,
                self.version,
                profile.name,
                SolveStatus.UNSUPPORTED,
                reason="example-kkt takes equality-constrained problems only",
            )
        A = qp.A if qp.A is not None else np.zeros((0, qp.n))
        b = qp.b if qp.b is not None else np.zeros(0)
        m = A.shape[0]
        K = np.block([[qp.P, A.T], [A, np.zeros((m, m))]])
        solution = np.linalg.lstsq(K, np.concatenate([-qp.q, b]), rcond=None)[0]
        return SolveResult(
            qp,
            self.name,
            self.version,
            profile.name,
            SolveStatus.SOLVED,
            x=solution[: qp.n],
            y=solution[qp.n :] if m else None,
        )


register_solver(KKTSolver.name, KKTSolver)
