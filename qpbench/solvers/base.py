"""Interface every solver in the registry implements."""

from __future__ import annotations

from abc import ABC, abstractmethod

from ..qp import QP
from ..result import SolveResult
from ..tolerances import Profile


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

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, version={self.version!r})"
