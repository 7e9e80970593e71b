"""The closed loop: build the chapter's QP each tick, ask a solver, integrate the command."""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections.abc import Callable, Iterator

import numpy as np

from qpbench.capture import captured_output
from qpbench.certificate import compute_certificate
from qpbench.exceptions import ModelError, ProblemError, ScenarioError
from qpbench.execution import solve_safely
from qpbench.problems.loop.checks import all_finite
from qpbench.problems.loop.fast_ticks import FastTicks, as_command, tick_id
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.loop.trajectory import Divergence, Trajectory
from qpbench.progress import progress_bar
from qpbench.qp import QP, same_layout
from qpbench.relaxation import relax_equalities
from qpbench.result import SolveStatus
from qpbench.solvers import Solver, get_solver
from qpbench.tolerances import Profile

#: Most ticks one closed loop may run (an hour at 1 ms).
MAX_TICKS = 3_600_000

#: Hard limit of one closed loop in a worker process: this many wall seconds per simulated second,
#: at least :data:`MIN_LOOP_LIMIT` (a loop 100 times slower than real time is not worth waiting for).
LIMIT_PER_SIMULATED_SECOND = 100.0
MIN_LOOP_LIMIT = 120.0

#: What a tick may raise when the loop's state left what a QP can be built from: the loop diverged.
DIVERGED = (ProblemError, ScenarioError, ModelError, FloatingPointError, np.linalg.LinAlgError)

log = logging.getLogger(__name__)


def loop_solver(name: str, scenario: Scenario) -> Solver:
    """The solver ``name`` as it runs in ``scenario``'s loop (an RNN in tracking mode, eps from the
    scenario); a baseline scenario (``ch3-comparison-jmpi``, its ``controller`` set) runs its own
    controller whatever is asked.
    """
    return fixed_controller(scenario) or get_solver(name).for_closed_loop(scenario.eps)


def fixed_controller(scenario: Scenario) -> Solver | None:
    """The solver a baseline scenario always runs (its ``controller``, e.g. ``jmpi``), else None."""
    return get_solver(scenario.controller) if scenario.controller else None


def loop_limit(duration: float) -> float:
    """The hard limit (wall s) of a loop of ``duration`` simulated seconds run in a worker process."""
    return max(MIN_LOOP_LIMIT, LIMIT_PER_SIMULATED_SECOND * duration)


def simulate(
    scenario: Scenario,
    solver: Solver,
    profile: Profile,
    harvest_every: int | None = None,
    reference: Solver | None = None,
    progress: bool = False,
    fast: bool = True,
) -> Trajectory:
    """Run ``scenario`` closed loop with ``solver`` in the loop (``reference`` solved alongside).

    ``solver.start_episode(dt)`` is called first, so a stateful solver (an RNN in tracking
    mode) carries its state from tick to tick.

    On a tick where the solver finds no solution, the tick's status records the failure and
    the command falls back to the least-violation command (:func:`relax_equalities`, solved by
    the same solver): the joint velocity inside the inequalities and box that comes closest to
    the task velocity. If that fails too, the arm holds still (zero velocity). A "solution"
    that is no command (not a finite vector of ``n`` joint velocities: a NaN, a wrong shape) is
    the solver's error: the tick's status is ``solver_error`` and the command falls back the
    same way. ``progress`` draws a bar over the ticks (on a terminal).

    The first tick's QP is validated in full; the next ones are built in
    :func:`~qpbench.qp.same_layout` (shapes not checked again, values still are).

    With ``fast`` (the default), a scenario with a ``tick_engine(ticks)`` (chapter 4's, a
    :class:`~qpbench.problems.loop.tick_engine.TickEngine`) runs the fast path: each tick's QP is
    written into the engine's arrays (and its measures into the engine's), and a solver with an
    :meth:`~qpbench.solvers.Solver.array_solver` solves them there. A tick that solve does not
    answer, a harvested tick, and every tick of a solver without an array path (the LVI network)
    is solved as above on the engine's arrays as a QP (:meth:`TickEngine.qp`); the first tick, and
    ticks whose values need the checks, are built by ``scenario.build_qp``. The trajectory,
    statuses, measures and harvest are the plain loop's (``fast=False``).
    """
    steps = tick_count(scenario)
    state = scenario.initial_state()
    n = state["theta"].shape[0]
    times, thetas, commands, statuses = np.arange(steps) * scenario.dt, np.zeros((steps, n)), np.zeros((steps, n)), []
    measures: dict[str, list[float]] = {}
    harvested: list[QP] = []
    ticks_fast = FastTicks.of(scenario, solver, profile, steps) if fast and reference is None else None
    build = _builder(scenario)
    divergence, done = None, 0
    advance, dt, solved = scenario.advance, scenario.dt, SolveStatus.SOLVED  # looked up once, not every tick
    with quiet_solvers(f"{scenario.name} with {getattr(solver, 'name', solver)}"):
        solver.start_episode(dt)
        ticks = times.tolist()  # Python floats: a tick's scalar arithmetic is quicker on them
        for tick, t in enumerate(progress_bar(ticks, desc=scenario.name, unit="tick", enabled=progress)):
            harvest = bool(harvest_every and tick % harvest_every == 0)
            try:
                u, qp = ticks_fast.command(tick, state["theta"], t, harvest) if ticks_fast else (None, None)
                status = solved
                if u is None:  # the plain tick: the solver's result, the fallback
                    if qp is None:
                        qp = build(state, t, tick_id(scenario.name, t))
                        if tick == 0 and ticks_fast is not None and not ticks_fast.adopt(qp):
                            log.warning("%s: the tick engine's QP differs from build_qp's; plain loop", scenario.name)
                            ticks_fast = None
                    u, status = _command(qp, solver, profile)
                    if harvest:
                        harvested.append(qp)
                tick_measures = _measure(scenario, state, t, qp, u, reference, profile) if ticks_fast is None else {}
                following = advance(state, u, t, dt)
                _check_state(following)
            except DIVERGED as error:
                if tick == 0:  # the loop's first QP is the scenario's, not the solver's doing
                    raise
                divergence = Divergence(tick, t, f"{type(error).__name__}: {error}")
                log.info("%s with %s: %s", scenario.name, getattr(solver, "name", solver), divergence)
                break
            thetas[tick], commands[tick] = state["theta"], u
            statuses.append(status)
            if tick_measures:
                for key, value in tick_measures.items():
                    measures.setdefault(key, []).append(value)
            state, done = following, tick + 1
    series = ticks_fast.engine.measures() if ticks_fast else {k: np.array(v) for k, v in measures.items()}
    if divergence is None:
        return Trajectory(times, thetas, commands, statuses, series, harvested)
    series = {key: values[:done] for key, values in series.items()}
    return Trajectory(times[:done], thetas[:done], commands[:done], statuses, series, harvested, divergence)


def _builder(scenario: Scenario) -> Callable[[State, float, str], QP]:
    """``scenario.build_qp``, its first QP validated in full and the next ones in that one's layout
    (:func:`~qpbench.qp.same_layout`: shapes not checked again, values still are)."""
    layout: list[contextlib.AbstractContextManager] = [contextlib.nullcontext()]

    def build(state: State, t: float, problem_id: str) -> QP:
        with layout[0]:
            qp = scenario.build_qp(state, t, problem_id)
        layout[0] = same_layout()
        return qp

    return build


def _measure(
    scenario: Scenario, state: State, t: float, qp: QP | None, u: np.ndarray, reference: Solver | None, profile: Profile
) -> dict[str, float]:
    """The plain loop's measures of a tick: the scenario's, and with a reference the gap to its optimum."""
    measured = scenario.measure(state, t)
    if reference is not None:
        assert qp is not None  # no fast path alongside a reference: every tick builds its QP
        measured.update(_compare(qp, u, reference, profile))
    return measured


def _command(qp: QP, solver: Solver, profile: Profile) -> tuple[np.ndarray, SolveStatus]:
    """The tick's command and status: the solver's answer if it is a command, else the fallback
    (:func:`simulate`). A solver that raises or returns no result costs the tick, not the loop."""
    result = solve_safely(solver, qp, profile)
    u, status = as_command(result.x, qp.n) if result.found else None, result.status
    if result.found and u is None:  # a "solution" that is no command: the solver misbehaved
        status = SolveStatus.SOLVER_ERROR
    return (u if u is not None else _fallback(qp, solver, profile)), status


def _check_state(state: State) -> None:
    """Raise :class:`ScenarioError` if the loop's next joint angles are not finite (the loop diverged)."""
    theta = np.asarray(state["theta"], dtype=float)
    if not all_finite(theta):
        raise ScenarioError(f"joint angles not finite after the command: {theta}")


@contextlib.contextmanager
def quiet_solvers(what: str) -> Iterator[None]:
    """What solvers print, logged at debug level under ``what`` at the end, and qpsolvers' warnings
    dropped (``solve()`` records them in its result; an array path has none to record)."""
    with captured_output(stderr=False) as output, warnings.catch_warnings():
        warnings.filterwarnings("ignore", module="qpsolvers")
        yield
    if output[0].strip():
        log.debug("%s printed:\n%s", what, output[0].rstrip())


def tick_count(scenario: Scenario) -> int:
    """The ticks of ``scenario``'s closed loop: its duration over its control period.

    Raises
    ------
    ScenarioError
        If that is not 1 to :data:`MAX_TICKS` ticks.
    """
    steps = int(round(scenario.duration / scenario.dt))
    if not 1 <= steps <= MAX_TICKS:
        raise ScenarioError(
            f"{scenario.name}: duration {scenario.duration:g} s is {steps} control periods of "
            f"{scenario.dt:g} s; expected 1 to {MAX_TICKS}"
        )
    return steps


def _fallback(qp: QP, solver: Solver, profile: Profile) -> np.ndarray:
    relaxed = solve_safely(solver, relax_equalities(qp), profile)
    u = as_command(relaxed.x, qp.n) if relaxed.found else None
    return u if u is not None else np.zeros(qp.n)


def _compare(qp: QP, u: np.ndarray, reference: Solver, profile: Profile) -> dict[str, float]:
    exact = reference.solve(qp, profile)
    gap = float(np.max(np.abs(u - exact.x))) if exact.found else np.nan
    return {"gap": gap, "primal_residual": compute_certificate(qp, u).primal_residual}
