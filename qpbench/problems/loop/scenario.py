"""The contract every closed-loop scenario meets: what :func:`~qpbench.problems.loop.simulation.simulate` calls.

A scenario owns the plant and controller state (joint angles, estimates, contact force), builds
its chapter's QP each tick (:meth:`Scenario.build_qp`), advances the state from the commanded
joint velocity (:meth:`Scenario.advance`) and reports what the book plots
(:meth:`Scenario.measure`). It may also offer its ticks compiled (:meth:`Scenario.tick_engine`,
:meth:`Scenario.batch_ticks`): chapter 4's do. Each chapter's scenarios are dataclasses that
subclass :class:`Scenario` (``chN/chapter.py``), and so inherit the defaults of its optional
members.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.loop.tick_engine import BatchTicks, TickEngine
from qpbench.problems.robots import Robot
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
    robot :
        The arm (Pinocchio model, key points, task axes).
    path :
        The desired end-effector motion: ``path(t)`` is ``x_d`` (m) at ``t`` (s), then its
        derivatives (m/s, ...).
    limits :
        Joint-angle (rad) and joint-velocity (rad/s) limits; the metrics measure how far a loop
        went past them.
    obstacles, d :
        Obstacles the arm keeps the safety distance ``d`` (m) from (chapters 4 and 5), as the
        report draws them; by default none.
    tau_max :
        Joint-torque limit (N m) where the scenario measures torques (chapter 6); by default inf.
    """

    name: str
    chapter: int
    section: str
    duration: float
    dt: float
    eps: float
    controller: str
    robot: Robot
    path: Callable[[float], tuple[np.ndarray, ...]]
    limits: JointLimits
    obstacles: tuple = ()
    d: float = 0.0
    tau_max: float = math.inf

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

    def tick_engine(self, ticks: int) -> TickEngine | None:
        """The compiled tick of an episode of ``ticks`` ticks (the loop's fast path), or None where
        it would not reproduce :meth:`build_qp` and :meth:`measure` bit for bit. By default None:
        the plain loop."""
        return None

    def batch_ticks(self, episodes: Sequence[Scenario], ticks: int) -> BatchTicks | None:
        """The compiled ticks of ``episodes`` (this scenario the first of them) advanced together, for
        a sweep's batched loops, or None where they cannot be batched. By default None."""
        return None
