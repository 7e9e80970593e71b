"""Minimal closed loop: build the chapter QP each tick, ask a solver, integrate the command."""

from __future__ import annotations

import contextlib
import logging
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from qpbench.capture import captured_output
from qpbench.certificate import compute_certificate
from qpbench.exceptions import ModelError, ProblemError, ScenarioError
from qpbench.execution import solve_safely
from qpbench.progress import progress_bar
from qpbench.qp import QP, same_layout
from qpbench.relaxation import relax_equalities
from qpbench.result import SolveStatus
from qpbench.solvers import ArraySolver, Solver, get_solver
from qpbench.tolerances import Profile

from .tick_engine import TickEngine

#: Most ticks one closed loop may run (an hour at 1 ms).
MAX_TICKS = 3_600_000

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Divergence:
    """Where and why a closed loop stopped before its end: the loop's state left what a QP can be
    built from (an entry past :data:`~qpbench.validation.MAX_MAGNITUDE`, a NaN joint angle).

    Attributes
    ----------
    tick, t :
        The first tick that could not run, and its time (s).
    reason :
        What went wrong on it.
    """

    tick: int
    t: float
    reason: str

    def as_dict(self) -> dict[str, object]:
        """The divergence as JSON-ready fields."""
        return {"tick": self.tick, "t": self.t, "reason": self.reason}

    def __str__(self) -> str:
        return f"diverged at tick {self.tick} (t = {self.t:g} s): {self.reason}"


@dataclass
class Trajectory:
    """Time series of a closed-loop run.

    Attributes
    ----------
    t : (N,)
        Tick times (s).
    theta : (N, n)
        Joint angles at each tick (rad).
    u : (N, n)
        Joint velocity commanded at each tick (rad/s).
    status : list of SolveStatus
        Solver status at each tick.
    measures :
        Scenario measures per tick (tracking error, distances, ...); with a reference solver
        alongside also ``gap`` (``|u - x*|_inf`` to the exact per-tick optimum, rad/s) and
        ``primal_residual`` (certificate of the command actually sent).
    harvested :
        QPs kept every ``harvest_every`` ticks.
    divergence :
        Where the loop stopped before its end (the series then hold the ticks before), or None.
    """

    t: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    status: list[SolveStatus]
    measures: dict[str, np.ndarray]
    harvested: list[QP] = field(default_factory=list)
    divergence: Divergence | None = None

    @property
    def failures(self) -> int:
        """Ticks on which the solver returned no solution."""
        return sum(s is not SolveStatus.SOLVED for s in self.status)

    def to_frame(self) -> pd.DataFrame:
        """One row per tick: ``t``, ``theta_i``, ``u_i``, ``status`` and every measure."""
        columns: dict[str, object] = {"t": self.t}
        columns.update({f"theta_{i + 1}": self.theta[:, i] for i in range(self.theta.shape[1])})
        columns.update({f"u_{i + 1}": self.u[:, i] for i in range(self.u.shape[1])})
        columns["status"] = [s.value for s in self.status]
        columns.update(self.measures)
        return pd.DataFrame(columns)

    @classmethod
    def from_frame(cls, frame: pd.DataFrame) -> Trajectory:
        """The trajectory :meth:`to_frame` wrote (harvested QPs are not kept)."""
        n = sum(1 for column in frame.columns if column.startswith("theta_"))
        theta = frame[[f"theta_{i + 1}" for i in range(n)]].to_numpy(dtype=float)
        u = frame[[f"u_{i + 1}" for i in range(n)]].to_numpy(dtype=float)
        fixed = {"t", "status", *(f"theta_{i + 1}" for i in range(n)), *(f"u_{i + 1}" for i in range(n))}
        measures = {c: frame[c].to_numpy(dtype=float) for c in frame.columns if c not in fixed}
        status = [SolveStatus(value) for value in frame["status"]]
        return cls(frame["t"].to_numpy(dtype=float), theta, u, status, measures)


def loop_solver(name: str, scenario) -> Solver:
    """The solver ``name`` as it runs in ``scenario``'s loop (an RNN in tracking mode, eps from the
    scenario); a baseline scenario (``ch3-comparison-jmpi``) runs its own controller whatever is asked.
    """
    from .chapters import fixed_controller

    return fixed_controller(scenario) or get_solver(name).for_closed_loop(scenario.eps)


#: Hard limit of one closed loop in a worker process: this many wall seconds per simulated second,
#: at least :data:`MIN_LOOP_LIMIT` (a loop 100 times slower than real time is not worth waiting for).
LIMIT_PER_SIMULATED_SECOND = 100.0
MIN_LOOP_LIMIT = 120.0


def loop_limit(duration: float) -> float:
    """The hard limit (wall s) of a loop of ``duration`` simulated seconds run in a worker process."""
    return max(MIN_LOOP_LIMIT, LIMIT_PER_SIMULATED_SECOND * duration)


def run_scenario(
    name: str, overrides: dict, solver: str, reference: str | None, profile: str, progress: bool
) -> tuple[Trajectory, float]:
    """Scenario ``name`` (``overrides`` applied) closed loop with solver ``solver`` (and
    ``reference`` alongside): its trajectory and wall seconds. What ``qpbench simulate`` runs in a
    worker process (:meth:`~qpbench.execution.IsolatedExecutor.map`), so everything goes by name."""
    from qpbench.progress import set_progress
    from qpbench.tolerances import get_profile

    from .chapters import get_scenario

    set_progress(progress)
    scenario = get_scenario(name, **overrides)
    in_loop, alongside = loop_solver(solver, scenario), get_solver(reference) if reference else None
    start = time.perf_counter()
    trajectory = simulate(scenario, in_loop, get_profile(profile), reference=alongside, progress=True)
    return trajectory, time.perf_counter() - start


def simulate(
    scenario,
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
    :class:`~qpbench.problems.tick_engine.TickEngine`) runs the fast path: each tick's QP is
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
    harvested = []
    engine, solve_arrays = _fast_path(scenario, solver, profile, steps) if fast and reference is None else (None, None)
    first: QP | None = None  # the first tick's QP, validated in full: the layout of the engine's
    # The next ticks' QPs have the first one's layout, and only their values are checked.
    layout: contextlib.AbstractContextManager = contextlib.nullcontext()
    divergence, done = None, 0
    with quiet_solvers(f"{scenario.name} with {getattr(solver, 'name', solver)}"):
        solver.start_episode(scenario.dt)
        ticks = times.tolist()  # Python floats: a tick's scalar arithmetic is quicker on them
        for tick, t in enumerate(progress_bar(ticks, desc=scenario.name, unit="tick", enabled=progress)):
            harvest = bool(harvest_every and tick % harvest_every == 0)
            u, status, qp = None, SolveStatus.SOLVED, None
            try:
                if engine is not None:
                    engine.fill(tick, state["theta"], t)
                    if first is not None and engine.is_plain():
                        if solve_arrays is not None and not harvest:
                            u = command_from_arrays(solve_arrays, engine.problem, n)
                        if u is None:  # the tick as a QP object, for the solver's result and the fallback
                            qp = engine.qp(first, f"{scenario.name}-t{t:06.3f}", state["theta"], t)
                if u is None:  # the plain tick: the solver's result, the fallback
                    if qp is None:
                        with layout:
                            qp = scenario.build_qp(state, t, f"{scenario.name}-t{t:06.3f}")
                        layout = same_layout()
                        if tick == 0 and engine is not None:
                            first = qp if engine.matches(qp) else None
                            if first is None:
                                log.warning(
                                    "%s: the tick engine's QP differs from build_qp's; plain loop", scenario.name
                                )
                                engine = None
                    u, status = _command(qp, solver, profile)
                    if harvest:
                        harvested.append(qp)
                tick_measures = None
                if engine is None:
                    tick_measures = scenario.measure(state, t)
                    if reference is not None:
                        assert qp is not None  # no engine alongside a reference: every tick builds its QP
                        tick_measures.update(_compare(qp, u, reference, profile))
                following = scenario.advance(state, u, t, scenario.dt)
                _check_state(following)
            except (ProblemError, ScenarioError, ModelError, FloatingPointError, np.linalg.LinAlgError) as error:
                if tick == 0:  # the loop's first QP is the scenario's, not the solver's doing
                    raise
                divergence = Divergence(tick, t, f"{type(error).__name__}: {error}")
                log.info("%s with %s: %s", scenario.name, getattr(solver, "name", solver), divergence)
                break
            thetas[tick], commands[tick] = state["theta"], u
            statuses.append(status)
            for key, value in (tick_measures or {}).items():
                measures.setdefault(key, []).append(value)
            state, done = following, tick + 1
    series = engine.measures() if engine is not None else {k: np.array(v) for k, v in measures.items()}
    if divergence is None:
        return Trajectory(times, thetas, commands, statuses, series, harvested)
    series = {key: values[:done] for key, values in series.items()}
    return Trajectory(times[:done], thetas[:done], commands[:done], statuses, series, harvested, divergence)


def _command(qp: QP, solver: Solver, profile: Profile) -> tuple[np.ndarray, SolveStatus]:
    """The tick's command and status: the solver's answer if it is a command, else the fallback
    (:func:`simulate`). A solver that raises or returns no result costs the tick, not the loop."""
    result = solve_safely(solver, qp, profile)
    u, status = as_command(result.x, qp.n) if result.found else None, result.status
    if result.found and u is None:  # a "solution" that is no command: the solver misbehaved
        status = SolveStatus.SOLVER_ERROR
    return (u if u is not None else _fallback(qp, solver, profile)), status


def _check_state(state: dict) -> None:
    """Raise :class:`ScenarioError` if the loop's next joint angles are not finite (the loop diverged)."""
    theta = np.asarray(state["theta"], dtype=float)
    if not np.isfinite(theta).all():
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


def tick_count(scenario) -> int:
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


def _fast_path(scenario, solver: Solver, profile: Profile, ticks: int) -> tuple[TickEngine | None, ArraySolver | None]:
    """The scenario's tick engine (None if it has none) and, with one, the solver's array path (None if
    it has none)."""
    make = getattr(scenario, "tick_engine", None)
    engine = make(ticks) if make is not None else None
    return engine, solver.array_solver(profile) if engine is not None else None


def _fallback(qp: QP, solver: Solver, profile: Profile) -> np.ndarray:
    relaxed = solve_safely(solver, relax_equalities(qp), profile)
    u = as_command(relaxed.x, qp.n) if relaxed.found else None
    return u if u is not None else np.zeros(qp.n)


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
    return x if np.isfinite(x).all() else None


def _compare(qp: QP, u: np.ndarray, reference: Solver, profile: Profile) -> dict[str, float]:
    exact = reference.solve(qp, profile)
    gap = float(np.max(np.abs(u - exact.x))) if exact.found else np.nan
    return {"gap": gap, "primal_residual": compute_certificate(qp, u).primal_residual}
