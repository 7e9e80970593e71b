"""Interface every solver in the registry implements."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..qp import QP
from ..result import SolveResult
from ..tolerances import Profile

if TYPE_CHECKING:
    import qpsolvers

#: A solver's array path: the solution ``x`` of a :class:`qpsolvers.Problem`, or None for anything else.
ArraySolver = Callable[["qpsolvers.Problem"], "np.ndarray | None"]


class Solver(ABC):
    """A QP solver that qpbench can time and certify.

    Subclasses set :attr:`name` and :attr:`version` and implement :meth:`solve`, which must
    never raise on a solver failure: it returns a :class:`SolveResult` whose status says what
    went wrong. The closed loop calls :meth:`start_episode` first, then :meth:`solve` once a tick.

    ``checked_against_reference`` solvers (the RNNs) must also land within the profile's
    ``distance`` of the reference optimum in ``qpbench check``, on problems with a unique optimum.
    """

    name: str = ""
    version: str = ""
    checked_against_reference: bool = False

    @abstractmethod
    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Solve ``qp`` to the accuracy of ``profile``."""

    def prepare(self) -> None:  # noqa: B027 - an optional hook, a no-op by default
        """Set-up that is not solving (compiling kernels), once per process before its first solve.

        An isolated worker calls it before its items' clocks start, within the start-up limit
        (:data:`~qpbench.execution.STARTUP_LIMIT`), so that a cold disk cache is not a timeout.
        """

    def start_episode(self, dt: float) -> None:  # noqa: B027 - an optional hook, a no-op by default
        """Called once before a closed-loop run with control period ``dt`` (s).

        Stateless solvers ignore it; a stateful solver (an RNN in tracking mode) resets its
        state here and then carries it from one :meth:`solve` call (tick) to the next.
        """

    def for_closed_loop(self, eps: float) -> Solver:
        """The solver to run in a closed loop whose networks have time constant ``eps`` (s).

        A stateless solver is its own closed-loop solver; a static RNN returns its network in
        tracking mode (one control period of integration per tick).
        """
        return self

    def array_solver(self, profile: Profile) -> ArraySolver | None:
        """This solver as a closed loop's fast path takes it, at ``profile``, or None if it has none.

        The function solves the arrays of a :class:`qpsolvers.Problem` (a scenario's
        :class:`~qpbench.problems.loop.tick_engine.TickEngine` writes them every tick) and returns the
        solution ``x`` (rad/s) exactly as :meth:`solve` would find it on the same QP, or None when
        :meth:`solve` would not report it solved (no solution, an error, over the time limit): the
        loop then runs that tick through :meth:`solve`, for its status and reason (as it does when
        the function raises, or returns something that is not a finite ``(n,)`` vector). A stateful
        solver's path (an RNN in tracking mode) carries the state :meth:`solve` carries. A subclass
        that overrides :meth:`solve` but not this gets None: its own :meth:`solve` sees every tick.
        """
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, version={self.version!r})"
