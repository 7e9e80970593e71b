"""Chapter 4's task on the URDF arms: UR5 and Panda track a circle past obstacle points (ours).

The planar arm of Sect. 4.4.2 has no counterpart in the field's tools; these scenarios put the
same formulation, (4.11) with its key-point distance rows and the URDF's joint limits, on the
arms that Pink's and mink's examples drive, so that a tick can be timed against Pink's
differential IK on the same arm (``qpbench bench loop``). The end effector tracks a 5 cm circle
through its start at 1 rad/s (0.05 m/s), 1 ms ticks, from the arm's usual ready pose, past 10
obstacle points drawn just beyond the safety distance on the +y side of its key points (seeded:
the same points every time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.obstacles import PointObstacle
from qpbench.problems.blocks.paths import CirclePath
from qpbench.problems.robots import Robot
from qpbench.problems.robots.urdf import urdf_arm, urdf_limits

#: Safety distance (m); each obstacle point is drawn this much farther from a random key point
#: (m), and no nearer than the least of it to any other; the class-K gain (1/s) is low enough
#: for rows to bind while the arm moves.
D, CLEARANCE, GAIN = 0.05, (0.005, 0.05), 5.0
#: The circle's radius (m) and angular speed (rad/s).
RADIUS, OMEGA = 0.05, 1.0


def circle_through(robot: Robot, theta0: np.ndarray) -> CirclePath:
    """A :data:`RADIUS` circle in the task's first two axes through the end effector at ``theta0``,
    starting towards +y."""
    x0 = robot.compute_position(theta0)
    basis = np.eye(len(x0))[:, :2]
    return CirclePath(x0 - RADIUS * basis[:, 0], RADIUS, OMEGA, basis)


def draw_obstacles(
    robot: Robot, theta0: np.ndarray, points: int, rng: np.random.Generator
) -> tuple[PointObstacle, ...]:
    """``points`` obstacle points near the key points of ``robot`` at ``theta0``, on their +y side
    (a wall, not a cage), each :data:`D` plus a :data:`CLEARANCE` from a random key point and no
    nearer than ``D + CLEARANCE[0]`` to any."""
    key_points, _ = robot.compute_key_points(theta0)
    m = key_points.shape[1]
    side = np.eye(m)[1]
    obstacles: list[PointObstacle] = []
    while len(obstacles) < points:
        direction = rng.normal(size=m)
        if direction @ side < 0.5 * np.linalg.norm(direction):
            continue
        candidate = key_points[rng.integers(len(key_points))] + (
            D + rng.uniform(*CLEARANCE)
        ) * direction / np.linalg.norm(direction)
        if np.min(np.linalg.norm(key_points - candidate, axis=1)) >= D + CLEARANCE[0]:
            obstacles.append(PointObstacle(candidate))
    return tuple(obstacles)


@dataclass(frozen=True)
class ArmStart:
    """A URDF arm of :data:`~qpbench.problems.robots.urdf.ARMS` and its start (rad)."""

    arm: str
    theta0: tuple[float, ...]


#: The arms and their ready poses (UR5's elbow-up home, Panda's ``q_ready`` of franka_ros).
STARTS = {
    "ur5": ArmStart("ur5", (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0)),
    "panda": ArmStart("panda", (0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4)),
}
#: Obstacle points of each arm scenario, and the seed they are drawn with.
POINTS, SEED = 10, 4


def arm_fields(start: ArmStart) -> dict[str, object]:
    """The fields of the chapter-4 scenario ``ch4-<arm>-circle`` (module docstring)."""
    robot = urdf_arm(start.arm)
    theta0 = np.array(start.theta0)
    return dict(
        name=f"ch4-{start.arm}-circle",
        section="ours",
        duration=5.0,
        robot=robot,
        theta0=theta0,
        path=circle_through(robot, theta0),
        obstacles=draw_obstacles(robot, theta0, POINTS, np.random.default_rng(SEED)),
        limits=urdf_limits(robot),
        d=D,
        g=ClassK("linear", GAIN),
    )
