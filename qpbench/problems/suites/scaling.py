"""Beyond the book's three arms: the chapter-4 formulation on URDF arms and on N-link chains.

Two suites, registered like the book's (``qpbench run --suite scaling``):

- ``robots``: each URDF arm of :data:`~qpbench.problems.robots.urdf.ARMS` tracks a small circle
  past a cloud of obstacle points (every key point against every point), with its position and,
  for the arms of more than 6 joints, also with its full pose (:mod:`~qpbench.problems.ch4.pose`);
  and once with 1,000 obstacle rows;
- ``scaling``: planar chains of ``n`` in :data:`~qpbench.problems.robots.chain.SIZES` links,
  with ``rows`` in :data:`ROWS` obstacle rows (the nearest (key point, obstacle) pairs of a cloud
  big enough to have that many).

Every problem is harvested from a short closed loop (DAQP in the loop, 1 ms ticks) so that its
active set is one a controller meets: the QP of the last tick DAQP solved (a wall of points
can make the later ones infeasible). Seeded: the same suite every time.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.ch4.arms import GAIN, D, circle_through, draw_obstacles
from qpbench.problems.ch4.chapter import Ch4SingleObstacle
from qpbench.problems.ch4.pose import PoseTracking
from qpbench.problems.loop.simulation import simulate
from qpbench.problems.robots import Robot
from qpbench.problems.robots.chain import SIZES, chain
from qpbench.problems.robots.urdf import ARMS, urdf_arm, urdf_limits
from qpbench.qp import QP
from qpbench.suites import register_suite
from qpbench.tolerances import PROFILES

#: Obstacle rows of the scaling family.
ROWS = (0, 10, 100, 1000)
#: Obstacle rows of each arm's large problem in the robots suite (the nearest pairs of a cloud).
ROBOT_ROWS = 1000
#: Ticks of the loop each problem is harvested from (1 ms each).
HARVEST_TICKS = 60
#: Draws of the obstacle points tried for one problem.
DRAWS = 5


def loop_scenario(
    name: str,
    robot: Robot,
    theta0: np.ndarray,
    limits: JointLimits,
    points: int,
    rows: int | None,
    rng: np.random.Generator,
    kind: type[Ch4SingleObstacle] = Ch4SingleObstacle,
) -> Ch4SingleObstacle:
    """The chapter-4 scenario ``name`` on ``robot`` from ``theta0``: a 5 cm circle through the start
    of the end effector, ``points`` obstacle points drawn near the arm's key points on their +y
    side, where the circle starts to go (:func:`~qpbench.problems.ch4.arms.draw_obstacles`),
    ``rows`` nearest pairs kept (all when None); ``kind`` is the scenario class (the position task
    of chapter 4, or :class:`~qpbench.problems.ch4.pose.PoseTracking`)."""
    return kind(
        name=name,
        section="ours",
        duration=HARVEST_TICKS * 1e-3,
        robot=robot,
        theta0=theta0,
        path=circle_through(robot, theta0),
        obstacles=draw_obstacles(robot, theta0, points, rng),
        limits=limits,
        d=D,
        g=ClassK("linear", GAIN),
        rows=rows,
    )


def harvest(make: Callable[[np.random.Generator], Ch4SingleObstacle], seed: list[int]) -> QP:
    """The QP of the last tick that DAQP solved in the closed loop of ``make(rng)`` (DAQP in the
    loop); a draw on which DAQP solves no tick (its start infeasible) is drawn again, up to
    :data:`DRAWS` times."""
    from qpbench.result import SolveStatus
    from qpbench.solvers import get_solver

    for draw in range(DRAWS):
        scenario = make(np.random.default_rng([*seed, draw]))
        trajectory = simulate(scenario, get_solver("daqp"), PROFILES["mid"], harvest_every=1)
        solved = [i for i, status in enumerate(trajectory.status) if status is SolveStatus.SOLVED]
        if solved:
            break
    qp = trajectory.harvested[solved[-1] if solved else -1]
    return qp.with_metadata(problem_id=scenario.name, scenario=scenario.name)


def build_scaling_suite() -> list[QP]:
    """The ``scaling`` suite (module docstring): one problem per (n, rows)."""
    problems = []
    for n in SIZES:
        robot = chain(n)
        theta0 = np.full(n, 1.2 * np.pi / n)  # a curled chain, well inside its reach
        theta0[0] = np.pi / 4
        limits = JointLimits.symmetric(n, 3.0, 1.0)
        for rows in ROWS:
            name, points = f"scaling-n{n:02d}-r{rows:04d}", -(-rows // n) if rows else 0
            make = partial(loop_scenario, name, robot, theta0, limits, points, rows)
            problems.append(harvest(make, [n, rows]))
    return problems


def build_robots_suite() -> list[QP]:
    """The ``robots`` suite (module docstring): per URDF arm, a position-task problem with 10
    obstacle points, a full-pose one (6 task rows) for the arms of more than 6 joints, and a
    position-task one with :data:`ROBOT_ROWS` obstacle rows."""
    problems = []
    for i, name in enumerate(sorted(ARMS)):
        robot = urdf_arm(name)
        limits = urdf_limits(robot)
        theta0 = 0.5 * (limits.theta_min + limits.theta_max) + 0.1  # inside every joint's range
        make = partial(loop_scenario, f"robot-{name}", robot, theta0, limits, 10, None)
        problems.append(harvest(make, [7, i]))
        if robot.n > 6:
            make = partial(loop_scenario, f"robot-{name}-pose", robot, theta0, limits, 10, None, kind=PoseTracking)
            problems.append(harvest(make, [8, i]))
        points = -(-ROBOT_ROWS // len(robot.key_points))
        make = partial(loop_scenario, f"robot-{name}-r{ROBOT_ROWS}", robot, theta0, limits, points, ROBOT_ROWS)
        problems.append(harvest(make, [9, i]))
    return problems


register_suite("scaling", build_scaling_suite)
register_suite("robots", build_robots_suite)
