"""The solvers of a batch of closed loops: what answers every episode's tick, and how.

:func:`~qpbench.problems.loop.batch.simulate_batch` asks a :class:`BatchSolvers` for the
commands of all its episodes each tick. Two kinds answer, each as that episode's own loop
(:func:`~qpbench.problems.loop.simulation.simulate`) would, so each command is its loop's, bit for bit:

- tracking networks with a compiled form: :class:`~qpbench.rnn.tracking_batch.TrackingBatch`, all
  the episodes' ticks in one compiled call;
- solvers with an array path (:meth:`~qpbench.solvers.Solver.array_solver`: DAQP and every
  qpsolvers backend): :class:`ArrayPaths`, each episode's solver on its own arrays, one after the
  other. Batching saves them the loop around the solver, not the solve.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
import qpsolvers

from qpbench.problems.loop.fast_ticks import as_command, command_from_arrays
from qpbench.qp import QP
from qpbench.rnn.tracking_batch import TrackingBatch
from qpbench.solvers import ArraySolver, Solver
from qpbench.tolerances import Profile

#: A batch's QPs: ``(P, q, A, b, G, h, lb, ub)``, each with a leading axis of one row per episode.
Arrays = tuple[np.ndarray, ...]


class BatchSolvers(Protocol):
    """The solvers of B episodes; :attr:`commands` ``(B, n)`` holds each one's last command."""

    commands: np.ndarray

    def first_tick(self, qps: Sequence[QP | None], problem: Arrays, active: np.ndarray) -> np.ndarray:
        """The first tick of every ``active`` episode, ``qps`` its QP as ``build_qp`` built and validated
        it (the arrays of ``problem``; None for an episode not active); whether each stays in the batch."""

    def advance(self, problem: Arrays, active: np.ndarray) -> np.ndarray:
        """A later tick of every ``active`` episode on its arrays; whether each stays in the batch."""


class Networks:
    """Tracking networks of one variant: :class:`~qpbench.rnn.tracking_batch.TrackingBatch`."""

    def __init__(self, batch: TrackingBatch, n: int) -> None:
        self.batch, self.commands = batch, batch.xi[:, :n]  # a view: the states' x

    def first_tick(self, qps: Sequence[QP | None], problem: Arrays, active: np.ndarray) -> np.ndarray:
        """The compiled tick on the first arrays (as ``solve()`` on the first QP: tested), for an
        episode whose QP is laid out as the network's form."""
        takes = np.array([qp is not None and s.takes_arrays_of(qp) for s, qp in zip(self.batch.solvers, qps)])
        return self.advance(problem, active & takes)

    def advance(self, problem: Arrays, active: np.ndarray) -> np.ndarray:
        """:meth:`TrackingBatch.advance`, and a command that is no finite vector leaves the batch."""
        active = self.batch.advance(problem, active)
        return active & np.isfinite(self.commands).all(axis=1)


class ArrayPaths:
    """Solvers with an array path, each asked on its own episode's arrays (module docstring).

    Parameters
    ----------
    solvers, paths :
        Each episode's solver (its episode started) and its array path.
    problem :
        The batch's arrays: the path of episode ``e`` reads row ``e`` of each (its own
        :class:`qpsolvers.Problem` of views).
    profile :
        Accuracy profile of the first tick's ``solve()``.
    """

    def __init__(self, solvers: Sequence[Solver], paths: Sequence[ArraySolver], problem: Arrays, profile: Profile):
        self.solvers, self.paths, self.profile = solvers, paths, profile
        P, q, A, b, G, h, lb, ub = problem
        self._P, self._q = P[0].copy(), q[0].copy()  # P = I, q = 0 of every episode: a solver may write into them
        self._problems = [
            qpsolvers.Problem(P[e], q[e], G[e], h[e], A[e], b[e], lb[e], ub[e]) for e in range(q.shape[0])
        ]
        self.n: int = q.shape[1]
        self.commands = np.zeros((q.shape[0], self.n))

    @classmethod
    def for_solvers(cls, solvers: Sequence[Solver], problem: Arrays, profile: Profile, dt: float) -> ArrayPaths | None:
        """The batch of ``solvers`` (each started here on ticks of ``dt`` seconds), or None where one has
        no array path."""
        paths = [solver.array_solver(profile) for solver in solvers]
        if any(path is None for path in paths):
            return None
        for solver in solvers:
            solver.start_episode(dt)
        return cls(solvers, [path for path in paths if path is not None], problem, profile)

    def first_tick(self, qps: Sequence[QP | None], problem: Arrays, active: np.ndarray) -> np.ndarray:
        """``solve()`` on each first QP, as the loop does; an episode without a command leaves the batch
        (its loop then reports the tick and falls back)."""

        def first(e: int) -> np.ndarray | None:
            qp = qps[e]
            assert qp is not None  # an active episode's first QP was built
            result = self.solvers[e].solve(qp, self.profile)
            return as_command(result.x, self.n) if result.found else None

        return self._answer(active, first)

    def advance(self, problem: Arrays, active: np.ndarray) -> np.ndarray:
        """Each active episode's array path on its arrays; one that does not answer leaves the batch."""
        P, q = problem[:2]

        def tick(e: int) -> np.ndarray | None:
            np.copyto(P[e], self._P)
            np.copyto(q[e], self._q)
            return command_from_arrays(self.paths[e], self._problems[e], self.n)

        return self._answer(active, tick)

    def _answer(self, active: np.ndarray, command: Callable[[int], np.ndarray | None]) -> np.ndarray:
        """Each active episode's ``command(e)`` into :attr:`commands`; whether each stays (it has one)."""
        stays = active.copy()
        for e in map(int, np.flatnonzero(active)):
            u = command(e)
            stays[e] = u is not None
            if u is not None:
                self.commands[e] = u
        return stays


def batch_solvers(solvers: Sequence[Solver], problem: Arrays, profile: Profile, dt: float) -> BatchSolvers | None:
    """The solvers of a batch on ``problem``'s arrays: tracking networks of one variant with a compiled
    form (:class:`Networks`), else solvers that all have an array path (:class:`ArrayPaths`: a
    network's too, one after the other); None otherwise (each episode then runs alone)."""
    _, q, A, _, G, _, _, _ = problem
    n = q.shape[1]
    network = TrackingBatch.for_solvers(solvers, dt, n + A.shape[1] + G.shape[1])
    return Networks(network, n) if network is not None else ArrayPaths.for_solvers(solvers, problem, profile, dt)
