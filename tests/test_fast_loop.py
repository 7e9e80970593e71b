"""The closed loop's shortcuts change nothing: a robot's kinematics computed once per state, QPs
of a validated layout built without shape checks (:func:`qpbench.qp.same_layout`), solver
settings built once. The oracle is the plain loop: a fresh robot model every tick, every QP
checked in full."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.exceptions import ProblemError
from qpbench.problems.chapters import get_scenario
from qpbench.problems.robots import planar4
from qpbench.problems.simulation import loop_solver, simulate
from qpbench.qp import QP, Constraint, same_layout
from qpbench.tolerances import PROFILES


def plain_loop(scenario, solver, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and commands of ``ticks`` ticks, every QP built from a fresh arm and checked."""
    state, thetas, commands = scenario.initial_state(), [], []
    solver.start_episode(scenario.dt)
    for tick in range(ticks):
        t = tick * scenario.dt
        scenario.robot = planar4()  # no kinematics carried over from the last call
        result = solver.solve(scenario.build_qp(state, t, f"t{tick}"), PROFILES["mid"])
        thetas.append(state["theta"])
        commands.append(result.x)
        state = scenario.advance(state, result.x, t, scenario.dt)
    return np.array(thetas), np.array(commands)


@pytest.mark.parametrize("solver", ["daqp", "rnn-ch4-printed"])
def test_the_fast_loop_gives_the_plain_loops_trajectory(solver):
    ticks = 400  # the distance row becomes active at about t = 0.3 s
    fast = simulate(
        get_scenario("ch4-single-obstacle", duration=ticks * 1e-3),
        loop_solver(solver, get_scenario("ch4-single-obstacle")),
        PROFILES["mid"],
    )
    theta, u = plain_loop(
        get_scenario("ch4-single-obstacle"), loop_solver(solver, get_scenario("ch4-single-obstacle")), ticks
    )
    assert fast.failures == 0
    assert np.abs(fast.theta - theta).max() <= 1e-12 and np.abs(fast.u - u).max() <= 1e-12
    assert fast.measures["min_distance"].min() < 0.1 + 1e-6  # the obstacle row was active


def test_a_robot_asked_at_another_state_recomputes():
    robot = planar4()
    first, second = np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.4, 0.3, 0.2, 0.1])
    position = robot.compute_position(first)
    points, jacobians = robot.compute_key_points(second)
    assert not np.allclose(robot.compute_position(second), position)
    assert np.array_equal(robot.compute_position(first), position)
    assert np.array_equal(planar4().compute_key_points(second)[1], jacobians)
    with pytest.raises(ValueError):
        points[0, 0] = 1.0  # shared by every call at this state: read-only


def test_a_same_layout_build_still_checks_values():
    good = [Constraint("row", np.ones((1, 2)), np.ones(1))]
    with same_layout():
        qp = QP.from_blocks(np.eye(2), np.zeros(2), inequalities=good, lb=-np.ones(2), ub=np.ones(2))
        assert qp.ineq_blocks[0].name == "row" and not qp.G.flags.writeable
        with pytest.raises(ProblemError, match="G.*NaN|row.M.*NaN|NaN"):
            QP.from_blocks(
                np.eye(2), np.zeros(2), inequalities=[Constraint("row", np.full((1, 2), np.nan), np.ones(1))]
            )
        with pytest.raises(ProblemError, match="lb > ub"):
            QP.from_blocks(np.eye(2), np.zeros(2), lb=np.ones(2), ub=-np.ones(2))
    checked = QP.from_blocks(np.eye(2), np.zeros(2), inequalities=good, lb=-np.ones(2), ub=np.ones(2))
    assert checked.content_hash == qp.content_hash and checked.ineq_blocks == qp.ineq_blocks
