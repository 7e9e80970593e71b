"""Batched closed loops: many episodes of one scenario and one network advanced together (issue 12).

A sweep runs hundreds of episodes of one scenario with one network, each a closed loop
(:func:`~qpbench.problems.simulation.simulate`). :func:`simulate_batch` runs B of them together:
each tick, every episode's kinematics come from Pinocchio, then one compiled call writes all
the QPs (:class:`~qpbench.problems.ch4_batch.Ch4BatchTick`) and one advances all the networks
(:class:`~qpbench.rnn.tracking_batch.TrackingBatch`), and the joint angles of all of them move
in one NumPy operation. Each episode's trajectory is the one :func:`simulate` gives it, bit for
bit: the same operations on the same numbers.

What a batch does not run, the caller runs with :func:`simulate`, episode by episode, from its start:

- every episode, where the episodes cannot be batched: another solver than a tracking network
  with a compiled form, a scenario without a chapter-4 tick engine, QPs of different shapes,
  different control periods or durations;
- an episode that leaves the batch: its first tick's QP (built and validated by ``build_qp``) is
  not the engine's or not laid out as the network's, or a tick needs the QP's value checks, or the
  network does not apply, its rate is no saddle, or its state diverges (the plain loop then reports
  and handles that tick). The batch goes on with the others.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from qpbench.exceptions import QPBenchError, ScenarioError
from qpbench.result import SolveStatus
from qpbench.rnn.tracking_batch import TrackingBatch
from qpbench.solvers import Solver

from .ch4_batch import Ch4BatchTick
from .simulation import Trajectory, tick_count


def simulate_batch(scenarios: Sequence, solvers: Sequence[Solver]) -> tuple[list[Trajectory | None], float]:
    """The closed loops of ``scenarios``, each with its solver (``start_episode`` not yet called),
    advanced together (module docstring).

    Returns each episode's :class:`~qpbench.problems.simulation.Trajectory`, the one
    :func:`~qpbench.problems.simulation.simulate` gives it, or None for an episode the batch did
    not run to its end (every episode, where they cannot be batched): run those with
    :func:`simulate`. Then the batch's wall seconds, the work on the episodes that left it included.
    """
    if len(scenarios) != len(solvers):
        raise QPBenchError(f"simulate_batch: {len(scenarios)} scenarios but {len(solvers)} solvers")
    batched = _run_batch(scenarios, solvers) if len(scenarios) > 1 else None
    return batched or ([None] * len(scenarios), 0.0)


def _run_batch(scenarios: Sequence, solvers: Sequence[Solver]) -> tuple[list[Trajectory | None], float] | None:
    """The trajectories of the episodes the batch ran to their end (None for the others) and its wall
    seconds, from the first tick (the compiled kernels loaded before); None where the episodes
    cannot be batched."""
    first = scenarios[0]
    if not all(TrackingBatch.takes(s) for s in solvers):
        return None
    if any((s.dt, s.duration) != (first.dt, first.duration) for s in scenarios):
        return None
    try:
        steps = tick_count(first)
    except ScenarioError:  # simulate() reports it, episode by episode
        return None
    ticks = Ch4BatchTick.for_scenarios(scenarios, steps)
    if ticks is None:
        return None
    _, q, A, _, G, _, _, _ = ticks.problem
    B, n = q.shape
    network = TrackingBatch.for_solvers(solvers, first.dt, n + A.shape[1] + G.shape[1])
    if network is None:
        return None
    times = np.arange(steps) * first.dt
    theta = np.stack([s.initial_state()["theta"] for s in scenarios])
    thetas, commands = np.zeros((B, steps, n)), np.zeros((B, steps, n))
    active = np.zeros(B, dtype=bool)
    ticks.fill(0, theta, 0.0, active)  # no episode: numba compiles or loads the kernels, untimed
    network.advance(ticks.problem, active)
    start = time.perf_counter()
    active[:] = True
    for tick, t in enumerate(times.tolist()):
        ticks.fill(tick, theta, t, active)
        if tick == 0:
            active &= [_first_tick_agrees(ticks, e, s, solver) for e, (s, solver) in enumerate(zip(scenarios, solvers))]
        active = network.advance(ticks.problem, active & ticks.plain)
        u = network.xi[:, :n]
        active &= np.isfinite(u).all(axis=1)  # no command: the plain loop reports the tick
        thetas[:, tick], commands[:, tick] = theta, u
        theta = theta + first.dt * u  # the kinematic plant of each episode (Ch4SingleObstacle.advance)
        if not active.any():
            break
    statuses = [SolveStatus.SOLVED] * steps
    trajectories = [
        Trajectory(times, thetas[e], commands[e], list(statuses), ticks.measures(e)) if active[e] else None
        for e in range(B)
    ]
    return trajectories, time.perf_counter() - start


def _first_tick_agrees(ticks: Ch4BatchTick, e: int, scenario, solver: Solver) -> bool:
    """Whether episode ``e``'s first QP, as ``build_qp`` builds and validates it, is the batch's, bit
    for bit, and laid out as the network's compiled form (else the episode runs alone)."""
    try:
        qp = scenario.build_qp({"theta": scenario.initial_state()["theta"]}, 0.0, f"{scenario.name}-t{0.0:06.3f}")
    except QPBenchError:  # the plain loop reports it
        return False
    return ticks.matches(e, qp) and TrackingBatch.takes(solver) and solver.takes_arrays_of(qp)
