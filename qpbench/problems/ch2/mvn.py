"""Chapter 2: minimum-velocity-norm QP with an estimated Jacobian, book (2.6), (2.10).

.. math::

    \\min_u \\; u^T u \\quad \\text{s.t.}\\quad \\hat J u = \\dot x_d + k (x_d - x),\\quad u \\in \\Omega

with ``J_hat = J(theta, a_hat)`` and ``Omega`` the escape-velocity box (2.10c). The canonical
form uses ``P = I`` (the book's ``u^T u`` has the same minimizer; its multipliers are twice
qpsolvers').
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from qpbench.problems.blocks.limits import JointLimits, escape_velocity_block
from qpbench.problems.blocks.paths import compute_task_velocity
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

if TYPE_CHECKING:
    import cvxpy as cp  # a test and cross-check dependency: imported where a formulation is built

EQUATIONS = ("(2.6)", "(2.10a)", "(2.10b)", "(2.10c)")


@dataclass(frozen=True)
class Ch2Inputs:
    """State and parameters of one chapter-2 QP.

    Attributes
    ----------
    robot :
        The arm (JACO2 in the book), for ``J(theta, a_hat)``.
    theta : (n,)
        Joint angles (rad).
    a_hat : (l,)
        Estimated kinematic parameters (m).
    x : (m,)
        Measured end-effector position (m).
    x_d, xd_dot : (m,)
        Desired position (m) and velocity (m/s).
    k :
        Position feedback gain (1/s).
    limits :
        Joint limits.
    alpha :
        Escape-velocity gain (1/s).
    t :
        Scenario time (s).
    """

    robot: Robot
    theta: np.ndarray
    a_hat: np.ndarray
    x: np.ndarray
    x_d: np.ndarray
    xd_dot: np.ndarray
    k: float
    limits: JointLimits
    alpha: float
    t: float | None = None


def build_ch2_qp(inputs: Ch2Inputs, problem_id: str = "ch2", scenario: str = "") -> QP:
    """Canonical QP of (2.10): ``P = I``, ``q = 0``, task equality, escape-velocity box."""
    n = inputs.robot.n
    J_hat = inputs.robot.compute_estimated_jacobian(inputs.theta, inputs.a_hat)
    description = f"ch. 2 MVN on {inputs.robot.name}: J_hat u = xd_dot + k (x_d - x), escape-velocity box"
    return QP.from_blocks(
        np.eye(n),
        np.zeros(n),
        equalities=[
            Constraint("task", J_hat, compute_task_velocity(inputs.x, inputs.x_d, inputs.xd_dot, inputs.k), "(2.10b)")
        ],
        **escape_velocity_block(inputs.theta, inputs.limits, inputs.alpha, "(2.10c)"),
        metadata=Metadata(problem_id, 2, scenario, inputs.theta, inputs.t, EQUATIONS, description),
    )


def build_ch2_cvxpy(inputs: Ch2Inputs) -> tuple[cp.Problem, cp.Variable]:
    """The same QP written as the book states it (2.10), as a CVXPY model."""
    import cvxpy as cp

    robot = inputs.robot
    u = cp.Variable(robot.n, name="u")
    J_hat = robot.compute_estimated_jacobian(inputs.theta, inputs.a_hat)
    b0 = inputs.xd_dot + inputs.k * (inputs.x_d - inputs.x)  # (2.6)
    lim = inputs.limits
    constraints = [J_hat @ u == b0]  # (2.10b)
    u_min = np.maximum(inputs.alpha * (lim.theta_min - inputs.theta), lim.dtheta_min)
    u_max = np.minimum(inputs.alpha * (lim.theta_max - inputs.theta), lim.dtheta_max)
    constraints += [u >= u_min, u <= u_max]  # (2.10c)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(u)), constraints)  # (2.10a): u^T u
    return problem, u
