"""Batched closed loops: many episodes of one scenario and one solver advanced together (issue 12).

A sweep runs hundreds of episodes of one scenario with one solver, each a closed loop
(:func:`~qpbench.problems.loop.simulation.simulate`). :func:`simulate_batch` runs B of them together:
each tick, every episode's kinematics come from Pinocchio, then one compiled call writes all
the QPs (the scenario's :meth:`~qpbench.problems.loop.scenario.Scenario.batch_ticks`: chapter 4's
:class:`~qpbench.problems.ch4.batch.Ch4BatchTick`), the solvers answer every episode
(:mod:`~qpbench.problems.loop.batch_solvers`: the networks in one compiled call, other solvers on
their array paths one after the other), and the joint angles of all of them move in one NumPy
operation. Each episode's trajectory is the one :func:`simulate` gives it, bit for bit: the same
operations on the same numbers.

What a batch does not run, the caller runs with :func:`simulate`, episode by episode, from its start:

- every episode, where the episodes cannot be batched: a solver without an array path (or
  tracking networks of several variants without it), a scenario without batch ticks
  (:meth:`~qpbench.problems.loop.scenario.Scenario.batch_ticks`), QPs of different shapes,
  different control periods or durations;
- an episode that leaves the batch: its first QP (built and validated by ``build_qp``) is not the
  engine's arrays or not laid out as its network's, a tick needs the QP's value checks, its solver
  gives no command (no solution, a divergence, an exception, a NaN), or its network does not
  apply. Its own loop then reports and handles that tick; the batch goes on with the others.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from qpbench.exceptions import QPBenchError, ScenarioError
from qpbench.problems.loop.batch_solvers import batch_solvers
from qpbench.problems.loop.fast_ticks import tick_id
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.simulation import quiet_solvers, tick_count
from qpbench.problems.loop.tick_engine import BatchTicks
from qpbench.problems.loop.trajectory import Trajectory
from qpbench.qp import QP
from qpbench.result import SolveStatus
from qpbench.solvers import Solver
from qpbench.tolerances import Profile


def simulate_batch(
    scenarios: Sequence[Scenario], solvers: Sequence[Solver], profile: Profile
) -> tuple[list[Trajectory | None], float]:
    """The closed loops of ``scenarios``, each with its solver (``start_episode`` not yet called),
    advanced together (module docstring); ``profile`` is the solvers' accuracy profile.

    Returns each episode's :class:`~qpbench.problems.loop.simulation.Trajectory`, the one
    :func:`~qpbench.problems.loop.simulation.simulate` gives it, or None for an episode the batch did
    not run to its end (every episode, where they cannot be batched): run those with
    :func:`simulate`. Then the batch's wall seconds, the work on the episodes that left it included.
    """
    if len(scenarios) != len(solvers):
        raise QPBenchError(f"simulate_batch: {len(scenarios)} scenarios but {len(solvers)} solvers")
    batched = _run_batch(scenarios, solvers, profile) if len(scenarios) > 1 else None
    return batched or ([None] * len(scenarios), 0.0)


def _run_batch(
    scenarios: Sequence[Scenario], solvers: Sequence[Solver], profile: Profile
) -> tuple[list[Trajectory | None], float] | None:
    """The trajectories of the episodes the batch ran to their end (None for the others) and its wall
    seconds, from the first tick (the compiled kernels loaded before); None where the episodes
    cannot be batched."""
    first = scenarios[0]
    if any((s.dt, s.duration) != (first.dt, first.duration) for s in scenarios):
        return None
    try:
        steps = tick_count(first)
    except ScenarioError:  # simulate() reports it, episode by episode
        return None
    ticks = first.batch_ticks(scenarios, steps)
    if ticks is None:
        return None
    batch = batch_solvers(solvers, ticks.problem, profile, first.dt)
    if batch is None:
        return None
    B, n = batch.commands.shape
    times = np.arange(steps) * first.dt
    theta = np.stack([s.initial_state()["theta"] for s in scenarios])
    thetas, commands = np.zeros((B, steps, n)), np.zeros((B, steps, n))
    active = np.zeros(B, dtype=bool)
    ticks.fill(0, theta, 0.0, active)  # no episode: numba compiles or loads the kernels, untimed
    batch.advance(ticks.problem, active)
    start = time.perf_counter()
    active[:] = True
    with quiet_solvers(f"a batch of {B} {first.name} episodes"):
        for tick, t in enumerate(times.tolist()):
            ticks.fill(tick, theta, t, active)
            if tick == 0:
                qps = [_first_qp(ticks, e, scenario) for e, scenario in enumerate(scenarios)]
                built = np.array([qp is not None for qp in qps])
                active = batch.first_tick(qps, ticks.problem, active & built & ticks.plain)
            else:
                active = batch.advance(ticks.problem, active & ticks.plain)
            thetas[:, tick], commands[:, tick] = theta, batch.commands
            theta = theta + first.dt * batch.commands  # each episode's kinematic plant (Ch4SingleObstacle.advance)
            if not active.any():
                break
    statuses = [SolveStatus.SOLVED] * steps
    trajectories = [
        Trajectory(times, thetas[e], commands[e], list(statuses), ticks.measures(e)) if active[e] else None
        for e in range(B)
    ]
    return trajectories, time.perf_counter() - start


def _first_qp(ticks: BatchTicks, e: int, scenario: Scenario) -> QP | None:
    """Episode ``e``'s first QP as ``build_qp`` builds and validates it, if it is the batch's arrays bit
    for bit (else None: the episode runs alone, and its loop reports what went wrong)."""
    try:
        qp = scenario.build_qp({"theta": scenario.initial_state()["theta"]}, 0.0, tick_id(scenario.name, 0.0))
    except QPBenchError:
        return None
    return qp if ticks.matches(e, qp) else None
