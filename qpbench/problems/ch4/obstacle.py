"""Chapter 4: MVN tracking with obstacle inequalities, book (4.8)-(4.11).

.. math::

    \\min \\tfrac12 \\dot\\theta^T \\dot\\theta \\quad \\text{s.t.}\\quad
    J \\dot\\theta = \\dot x_d + k (x_d - x),\\;
    \\max(\\alpha(\\theta^- - \\theta), \\dot\\theta^-) \\le \\dot\\theta \\le
    \\min(\\dot\\theta^+, \\alpha(\\theta^+ - \\theta)),\\;
    J_o \\dot\\theta \\le B
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits, escape_velocity_block
from qpbench.problems.blocks.obstacles import PointObstacle, obstacle_constraint
from qpbench.problems.blocks.paths import compute_task_velocity
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

if TYPE_CHECKING:
    import cvxpy as cp  # a test and cross-check dependency: imported where a formulation is built

EQUATIONS = ("(4.8)", "(4.9)", "(4.11a)", "(4.11b)", "(4.11c)", "(4.11d)")


@dataclass(frozen=True)
class Ch4Inputs:
    """State and parameters of one chapter-4 QP.

    Attributes
    ----------
    robot :
        The arm with key points (planar 4-link in the book).
    theta : (n,)
        Joint angles (rad).
    x_d, xd_dot : (m,)
        Desired position (m) and velocity (m/s).
    k :
        Position feedback gain (1/s).
    limits :
        Joint limits.
    alpha :
        Escape-velocity gain (1/s).
    obstacles :
        Obstacle points with velocities.
    d :
        Safety distance (m).
    g :
        Class-K function of (4.5).
    t :
        Scenario time (s).
    rows :
        Keep only the nearest ``rows`` (key point, obstacle) pairs (the scaling suite); all when None.
    """

    robot: Robot
    theta: np.ndarray
    x_d: np.ndarray
    xd_dot: np.ndarray
    k: float
    limits: JointLimits
    alpha: float
    obstacles: tuple[PointObstacle, ...]
    d: float
    g: ClassK
    t: float | None = None
    rows: int | None = None


def build_ch4_qp(inputs: Ch4Inputs, problem_id: str = "ch4", scenario: str = "") -> QP:
    """Canonical QP of (4.11): ``P = I``, task equality, obstacle rows, escape-velocity box."""
    robot, theta = inputs.robot, inputs.theta
    J = robot.compute_jacobian(theta)
    x = robot.compute_position(theta)
    description = (
        f"ch. 4 MVN on {robot.name} with {len(inputs.obstacles)} obstacle point(s) x "
        f"{len(robot.key_points)} key points, g = {inputs.g.kind} (K = {inputs.g.gain})"
        + (f", the {inputs.rows} nearest pairs" if inputs.rows is not None else "")
    )
    return QP.from_blocks(
        np.eye(robot.n),
        np.zeros(robot.n),
        equalities=[Constraint("task", J, compute_task_velocity(x, inputs.x_d, inputs.xd_dot, inputs.k), "(4.11b)")],
        inequalities=[obstacle_constraint(robot, theta, inputs.obstacles, inputs.d, inputs.g, "(4.11d)", inputs.rows)],
        **escape_velocity_block(theta, inputs.limits, inputs.alpha, "(4.11c)"),
        metadata=Metadata(problem_id, 4, scenario, theta, inputs.t, EQUATIONS, description),
    )


def build_ch4_cvxpy(inputs: Ch4Inputs) -> tuple[cp.Problem, cp.Variable]:
    """The same QP written as the book states it (4.5)-(4.11), as a CVXPY model."""
    import cvxpy as cp

    robot, theta, lim = inputs.robot, inputs.theta, inputs.limits
    dtheta = cp.Variable(robot.n, name="dtheta")
    x = robot.compute_position(theta)
    constraints = [robot.compute_jacobian(theta) @ dtheta == inputs.xd_dot + inputs.k * (inputs.x_d - x)]
    constraints += [
        dtheta >= np.maximum(inputs.alpha * (lim.theta_min - theta), lim.dtheta_min),
        dtheta <= np.minimum(lim.dtheta_max, inputs.alpha * (lim.theta_max - theta)),
    ]
    A, J_A = robot.compute_key_points(theta)
    for A_i, J_Ai in zip(A, J_A):
        for O in inputs.obstacles:
            distance = np.linalg.norm(A_i - O.position)  # |O_j A_i|, (4.3)
            D = distance - inputs.d
            # (4.5) with (4.7): d|O_j A_i|/dt = (A_i - O_j)^T (J_Ai dtheta - dO_j) / |O_j A_i|
            rate = (A_i - O.position) @ (J_Ai @ dtheta - O.velocity_or_zero()) / distance
            constraints.append(rate >= -np.sign(D) * inputs.g(np.abs(D)))
    problem = cp.Problem(cp.Minimize(cp.sum_squares(dtheta) / 2), constraints)  # (4.10a)
    return problem, dtheta
