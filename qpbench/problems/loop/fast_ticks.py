"""The closed loop's fast path: a scenario's tick engine with a solver's array path (issue 12).

:func:`~qpbench.problems.loop.simulation.simulate` asks :class:`FastTicks` for each tick's
command first. The engine writes the tick's QP into its arrays; a solver with an
:meth:`~qpbench.solvers.Solver.array_solver` answers there. Where that gives no command, the
tick goes the plain way: as the engine's arrays made a QP (:meth:`TickEngine.qp`), or, for the
first tick and ticks whose values need the QP's checks, as ``scenario.build_qp`` builds it.
"""

from __future__ import annotations

import numpy as np

from qpbench.problems.loop.checks import all_finite
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.tick_engine import TickEngine
from qpbench.qp import QP
from qpbench.solvers import ArraySolver, Solver
from qpbench.tolerances import Profile


class FastTicks:
    """A scenario's :class:`TickEngine` and a solver's array path (None if it has none), tick by tick.

    Attributes
    ----------
    engine :
        The scenario's tick engine: its arrays, and the measures of every tick filled.
    solve_arrays :
        The solver's array path, or None (every tick is then solved on the engine's arrays as a QP).
    first :
        The first tick's QP once :meth:`adopt` accepted it (validated in full): the layout of the
        engine's QPs; None before.
    """

    def __init__(self, engine: TickEngine, solve_arrays: ArraySolver | None, name: str) -> None:
        self.engine, self.solve_arrays, self.name = engine, solve_arrays, name
        self.first: QP | None = None

    @classmethod
    def of(cls, scenario: Scenario, solver: Solver, profile: Profile, ticks: int) -> FastTicks | None:
        """The fast path of ``solver`` in ``scenario``'s loop of ``ticks`` ticks, or None where the
        scenario has no tick engine."""
        engine = scenario.tick_engine(ticks)
        return cls(engine, solver.array_solver(profile), scenario.name) if engine is not None else None

    def command(self, tick: int, theta: np.ndarray, t: float, harvest: bool) -> tuple[np.ndarray | None, QP | None]:
        """Fill tick ``tick`` at joint angles ``theta`` (rad) and time ``t`` (s); return the array
        path's command, else (None, the tick as a QP, named by :func:`tick_id`), else (None, None)
        where the tick needs ``build_qp``: the first tick, and values that need the QP's checks. A
        harvested tick is not solved on the arrays (its QP is kept)."""
        self.engine.fill(tick, theta, t)
        if self.first is None or not self.engine.is_plain():
            return None, None
        if self.solve_arrays is not None and not harvest:
            u = command_from_arrays(self.solve_arrays, self.engine.problem, theta.shape[0])
            if u is not None:
                return u, None
        return None, self.engine.qp(self.first, tick_id(self.name, t), theta, t)

    def adopt(self, qp: QP) -> bool:
        """Take the first tick's QP (built by ``build_qp``) as the layout, if the engine wrote the
        same arrays bit for bit; False where it did not (the loop then goes the plain way)."""
        self.first = qp if self.engine.matches(qp) else None
        return self.first is not None


def tick_id(scenario: str, t: float) -> str:
    """The problem id of ``scenario``'s QP at ``t`` (s) in a closed loop, e.g. ``ch4-single-obstacle-t01.250``."""
    return f"{scenario}-t{t:06.3f}"


def command_from_arrays(solve_arrays: ArraySolver, problem, n: int) -> np.ndarray | None:
    """The array path's command, or None (the tick then goes through ``solve()``, which gives it a
    status): for no answer, an answer that is no command, and an exception (a plug-in's bug)."""
    try:
        return as_command(solve_arrays(problem), n)
    except Exception:  # noqa: BLE001 - solve() reports the tick; an array path never ends the loop
        return None


def as_command(x, n: int) -> np.ndarray | None:
    """``x`` as a joint-velocity command, if it is one: a finite real vector of shape ``(n,)``; else None."""
    if not isinstance(x, np.ndarray) or x.shape != (n,) or x.dtype.kind not in "fiu":
        return None
    x = x.astype(float, copy=False)
    return x if all_finite(x) else None
