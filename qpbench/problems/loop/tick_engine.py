"""A scenario's compiled tick: its QP written into preallocated arrays, for the closed loop's fast path.

A closed-loop tick of the plain loop builds a :class:`~qpbench.qp.QP` object (named blocks,
copies, value checks), asks the solver through :meth:`~qpbench.solvers.Solver.solve` (a
:class:`~qpbench.result.SolveResult`, the solver's warnings recorded) and collects a dictionary
of measures. Around a 13 us DAQP solve that costs well over 100 us (issue 12).

A :class:`TickEngine` writes the same QP, bit for bit, into the arrays of one
:class:`qpsolvers.Problem` it owns, and records the scenario's measures into arrays of one row
per tick. :func:`~qpbench.problems.loop.simulation.simulate` uses it with a solver's
:meth:`~qpbench.solvers.Solver.array_solver`: the first tick is built and validated the plain
way and compared with the engine's arrays; a tick the fast solve does not answer (no solution, an
exception, over the time limit), a harvested tick, and a tick whose values need the QP's checks
go the plain way, so statuses, fallbacks and errors are the plain loop's.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import replace
from typing import Protocol

import numpy as np
import qpsolvers

from qpbench.qp import QP, plain_values


class TickEngine(ABC):
    """The QP and the measures of one scenario's ticks, computed into preallocated arrays.

    Attributes
    ----------
    problem :
        The arrays :meth:`fill` writes, as the problem a solver's array path takes. A solver may
        change them: every tick writes all of them again.
    """

    problem: qpsolvers.Problem

    @abstractmethod
    def fill(self, tick: int, theta: np.ndarray, t: float) -> None:
        """Write the QP at joint angles ``theta`` (rad) and time ``t`` (s) into :attr:`problem`,
        and the scenario's measures at that state into row ``tick``."""

    @abstractmethod
    def measures(self) -> dict[str, np.ndarray]:
        """Every measure over the ticks filled, as :meth:`Scenario.measure` names them (one value a tick)."""

    def is_plain(self) -> bool:
        """Whether the arrays written need none of the QP's value checks (finite, not huge, box not
        crossed): a tick that does goes the plain way, where the checks raise or pass."""
        p = self.problem
        return plain_values(p.P, p.q, p.G, p.h, p.A, p.b, p.lb, p.ub)

    def qp(self, like: QP, problem_id: str, theta: np.ndarray, t: float) -> QP:
        """The arrays written as a QP laid out like ``like`` (the first tick's, validated), with its
        metadata but ``problem_id``, ``theta`` (rad) and ``t`` (s): for a solver without an array
        path. Call it on a tick :meth:`is_plain` accepted: it is not checked again
        (:meth:`QP.with_values`)."""
        p = self.problem
        metadata = replace(like.metadata, problem_id=problem_id, theta=theta, t=t)
        return like.with_values(p.P, p.q, p.G, p.h, p.A, p.b, p.lb, p.ub, metadata, plain=True)

    def matches(self, qp: QP) -> bool:
        """Whether the arrays written are ``qp``'s, bit for bit (the first tick's check)."""
        return arrays_match(self.problem, qp)


def arrays_match(problem, qp: QP) -> bool:
    """Whether ``problem``'s ``P, q, G, h, A, b, lb, ub`` (attributes, as a :class:`qpsolvers.Problem`
    has them) are ``qp``'s, bit for bit."""
    return all(
        np.array_equal(getattr(problem, name), getattr(qp, name)) for name in ("P", "q", "G", "h", "A", "b", "lb", "ub")
    )


class BatchTicks(Protocol):
    """The ticks of B episodes computed together, for :func:`~qpbench.problems.loop.batch.simulate_batch`
    (chapter 4's :class:`~qpbench.problems.ch4.batch.Ch4BatchTick`). The plant is kinematic:
    ``theta += dt u``.

    Attributes
    ----------
    problem :
        ``(P, q, A, b, G, h, lb, ub)``, each with a leading axis of one row per episode.
    plain : (B,)
        Whether each episode's arrays, as :meth:`fill` last wrote them, need none of the QP's
        value checks (:meth:`TickEngine.is_plain`).
    """

    problem: tuple[np.ndarray, ...]
    plain: np.ndarray

    def fill(self, tick: int, theta: np.ndarray, t: float, active: np.ndarray) -> None:
        """Write each ``active`` episode's QP at joint angles ``theta[e]`` (rad) and time ``t`` (s),
        its measures into row ``tick``, and :attr:`plain`."""
        ...

    def matches(self, e: int, qp: QP) -> bool:
        """Whether episode ``e``'s arrays, as last written, are ``qp``'s, bit for bit."""
        ...

    def measures(self, e: int) -> dict[str, np.ndarray]:
        """Episode ``e``'s measures over the ticks filled, as its scenario's ``measure`` names them."""
        ...
