"""Exercise ``chN-empty-box``: predict what a solver reports when the joint-velocity box is shrunk to zero.

The chapter's first problem with ``lb = ub = 0``: every joint velocity is held at zero, so the
equality rows ``A theta_dot = b`` hold only where ``b = 0``. The student answers with a status
of :class:`~qpbench.result.SolveStatus` (``"solved"``, ``"primal_infeasible"``, ...); the truth is
qpbench's on that problem: infeasible by its LP check (:func:`~qpbench.diagnostics.compute_feasibility`),
or solved by a certified reference answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.diagnostics import compute_feasibility
from qpbench.reference import compute_reference
from qpbench.result import SolveStatus

from .exercise import Exercise, Grade, chapter_problems


@dataclass(frozen=True)
class EmptyBox(Exercise):
    """The empty-box exercise of one chapter."""

    name: str
    chapter: int
    prompt: str = (
        "the chapter's QP with lb = ub = 0 (every joint velocity held at zero): which status does a "
        "solver report? Answer with a SolveStatus value, e.g. 'solved' or 'primal_infeasible'"
    )

    def problem(self):
        """The chapter's first problem with its box shrunk to zero."""
        qp = chapter_problems(self.chapter)[0]
        zero = np.zeros(qp.n)
        return qp.with_values(qp.P, qp.q, qp.G, qp.h, qp.A, qp.b, zero, zero.copy(), qp.metadata)

    def check(self, answer: object) -> Grade:
        """Compare the predicted status with the reference's."""
        statuses = [s.value for s in SolveStatus]
        predicted = answer.value if isinstance(answer, SolveStatus) else answer
        if predicted not in statuses:
            return self.fail(f"the answer {answer!r} is not a status; expected one of {statuses}")
        qp = self.problem()
        if compute_feasibility(qp) is False:
            truth = SolveStatus.PRIMAL_INFEASIBLE.value
        elif compute_reference(qp).certified:
            truth = SolveStatus.SOLVED.value
        else:  # neither: no verdict to grade against
            return self.fail(
                f"qpbench cannot decide {qp.problem_id} with the box shrunk (no certified answer, no LP verdict)"
            )
        residual = float(np.max(np.abs(qp.b))) if qp.b is not None else 0.0
        why = (
            f"theta_dot = 0 is the only point of the box, and the equality rows need A 0 = b with "
            f"max |b| = {residual:.3g}"
        )
        if predicted != truth:
            return self.fail(f"you predicted '{predicted}', qpbench finds '{truth}' on {qp.problem_id}: {why}", 1)
        return Grade(self.name, True, f"'{truth}' on {qp.problem_id}: {why}", 1)
