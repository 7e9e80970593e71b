"""A user's own solver in qpbench: subclass :class:`qpbench.solvers.Solver`, return a :class:`SolveResult`.

Run it from the command line as ``module:callable``::

    qpbench check --solver examples.user_solver:PiqpViaQpsolvers --chapter 4
    qpbench run --solver examples.user_solver:PiqpViaQpsolvers --profile mid

or from Python (``qpbench.testing.assert_certified(PiqpViaQpsolvers())``). The certificate
takes the duals in qpsolvers' convention (``P x + q + A^T y + G^T z + z_box = 0``); a solver
that returns ``x`` alone (:class:`PrimalOnly`) gets the multipliers that best certify it.
:class:`Sloppy` is the same solver with its answer nudged by 1e-3 rad/s, which ``qpbench check``
must catch.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

from qpbench.qp import QP
from qpbench.result import SolveResult, SolveStatus
from qpbench.solvers import Solver
from qpbench.tolerances import Profile


class PiqpViaQpsolvers(Solver):
    """PIQP called directly through qpsolvers, at the profile's absolute tolerance."""

    name = "my-piqp"
    version = "1.0"

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Solve ``qp``; a failure is a result with its status, never an exception."""
        eps = profile.eps_abs
        solution = qpsolvers.solve_problem(
            qp.to_qpsolvers(),
            solver="piqp",
            eps_abs=eps,
            eps_rel=0.0,
            check_duality_gap=True,
            eps_duality_gap_abs=eps,
            eps_duality_gap_rel=0.0,
        )
        if not solution.found:
            return SolveResult(
                qp, self.name, self.version, profile.name, SolveStatus.NOT_SOLVED, reason="piqp found no solution"
            )
        return SolveResult(
            qp,
            self.name,
            self.version,
            profile.name,
            SolveStatus.SOLVED,
            x=self.perturb(solution.x),
            y=solution.y,
            z=solution.z,
            z_box=solution.z_box,
        )

    def perturb(self, x: np.ndarray) -> np.ndarray:
        """The answer as sent (unchanged here)."""
        return x


class Sloppy(PiqpViaQpsolvers):
    """A deliberately broken solver: every joint velocity off by 1e-3 rad/s."""

    name = "sloppy-piqp"

    def perturb(self, x: np.ndarray) -> np.ndarray:
        """Nudge every component by 1e-3."""
        return x + 1e-3


class PrimalOnly(PiqpViaQpsolvers):
    """A solver that returns ``x`` alone, as many published networks do: qpbench recovers the
    multipliers that best certify ``x`` (:mod:`qpbench.duals`), and its rows say ``duals = recovered``."""

    name = "primal-only-piqp"

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """PIQP's answer without its multipliers."""
        result = super().solve(qp, profile)
        result.y = result.z = result.z_box = None
        return result
