"""The contract every closed-loop scenario meets: what :func:`~qpbench.problems.simulation.simulate` calls.

A scenario owns the plant and controller state (joint angles, estimates, contact force), builds
its chapter's QP each tick (:meth:`Scenario.build_qp`), advances the state from the commanded
joint velocity (:meth:`Scenario.advance`) and reports what the book plots
(:meth:`Scenario.measure`). Each chapter's scenarios are dataclasses in
``qpbench/problems/chapters/chN.py``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from qpbench.qp import QP

#: A scenario's state between ticks: named arrays and numbers (``theta`` in rad, estimates, a
#: contact force in N).
State = dict[str, Any]


@runtime_checkable
class Scenario(Protocol):
    """One of the book's closed-loop experiments.

    Attributes
    ----------
    name :
        Scenario name (``qpbench simulate NAME``).
    chapter, section :
        Book chapter (1-6) and section (with the figure).
    duration, dt :
        Simulated time and control period (s).
    eps :
        Time constant of the chapter's network in tracking mode (s).
    controller :
        A solver this scenario always runs, whatever is asked (a baseline: ``jmpi``), or ``""``.
    """

    name: str
    chapter: int
    section: str
    duration: float
    dt: float
    eps: float
    controller: str

    def initial_state(self) -> State:
        """The state at t = 0."""
        ...

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter's QP at ``state`` and time ``t`` (s)."""
        ...

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """The state one control period ``dt`` (s) later, under joint velocity ``u`` (rad/s)."""
        ...

    def measure(self, state: State, t: float) -> dict[str, float]:
        """What the book plots at ``state`` (tracking error in m, distances in m, forces in N, ...)."""
        ...
