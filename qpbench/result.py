"""What one solve returns: status, answer, timings; a failure carries the problem it failed on."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .qp import QP


class SolveStatus(str, Enum):
    """Classified outcome of a solve."""

    SOLVED = "solved"
    INACCURATE = "inaccurate"  # an answer is returned (x set) but its certificate fails the profile
    PRIMAL_INFEASIBLE = "primal_infeasible"
    DUAL_INFEASIBLE = "dual_infeasible"
    UNSUPPORTED = "unsupported"  # problem class the solver does not take (e.g. quadprog, PSD P)
    MAX_ITER = "max_iter"  # iteration or integration budget spent without convergence
    DIVERGED = "diverged"  # NaN, inf or unbounded growth (neural dynamics)
    TIMEOUT = "timeout"
    SOLVER_ERROR = "solver_error"  # the solver raised, or returned something that is not a result
    CRASHED = "crashed"  # the solver ended its process (signal, exit); only an isolated run survives it
    NOT_SOLVED = "not_solved"  # the solver returned without a solution, for another reason


@dataclass
class SolveResult:
    """Outcome of one solve of ``problem`` by ``solver`` at ``profile``.

    Attributes
    ----------
    problem :
        The QP that was solved (kept so that a failure can be inspected and re-run).
    solver, solver_version, profile :
        Who solved it, and at which accuracy profile.
    status :
        Classified outcome; ``reason`` says why when it is not ``solved``.
    x, y, z, z_box :
        Primal and dual answer (qpsolvers convention), ``None`` when not returned.
    iterations :
        Solver iterations where the solver reports them.
    build_time, solve_time :
        Solver-reported set-up and solve time (s), where qpsolvers gives them.
    wall_time :
        Wall-clock time of the whole call (s).
    extras :
        Solver-specific outputs (RNN steps, time in units of eps, ...).
    """

    problem: QP
    solver: str
    solver_version: str
    profile: str
    status: SolveStatus
    reason: str = ""
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    z_box: np.ndarray | None = None
    iterations: int | None = None
    build_time: float | None = None
    solve_time: float | None = None
    wall_time: float = np.nan
    extras: dict = field(default_factory=dict)

    @property
    def found(self) -> bool:
        """Whether the solver claims a solution."""
        return self.status is SolveStatus.SOLVED and self.x is not None
