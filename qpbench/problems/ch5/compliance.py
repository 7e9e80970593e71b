"""Chapter 5: collision-free compliance control, book (5.3)-(5.11).

.. math::

    \\min \\|\\dot\\theta\\|^2 \\quad \\text{s.t.}\\quad
    J \\dot\\theta = \\hat K_d^{-1} F_d - \\hat K_p \\hat K_d^{-1} (x - x_d) + \\dot x_d,\\;
    \\text{escape-velocity box},\\; J_o \\dot\\theta \\le B

The task velocity is the impedance model (5.3)-(5.4) solved for ``x_dot``; realised exactly, it
makes the environment's spring-damper ``F = K_p dx + K_d d(dx)/dt`` equal ``F_d``. (5.11b)
prints the measured ``F`` there; with it the force has no reference at all, so the desired
force ``F_d`` (SPEC Sect. 4) is used. ``F_d`` is a vector (magnitude times the force direction,
e.g. ``20 [1, -1] / sqrt 2`` N in Sect. 5.4.2). Obstacle rows are those of chapter 4 with
``g(D) = k D`` (5.10), for points and for the half-planes of Sect. 5.4.3 / 5.4.5. Canonical form
``P = I`` (the book's ``||theta_dot||^2`` has the same minimizer).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits, escape_velocity_block
from qpbench.problems.blocks.obstacles import Obstacle, obstacle_constraint
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

EQUATIONS = ("(5.3)", "(5.4)", "(5.10)", "(5.11a)", "(5.11b)", "(5.11c)", "(5.11d)")


@dataclass(frozen=True)
class Ch5Inputs:
    """State and parameters of one chapter-5 QP.

    Attributes
    ----------
    robot :
        Planar arm with key points A1-A7 (the end effector is not one: it must touch).
    theta : (n,)
        Joint angles (rad).
    x_d, xd_dot : (m,)
        Desired position on the contact plane (m) and velocity (m/s).
    F_d : (m,)
        Desired contact force vector (N).
    K_p, K_d :
        Estimated interaction stiffness (N/m) and damping (N s/m).
    limits, alpha :
        Joint limits and escape-velocity gain (1/s).
    obstacles :
        Obstacle points and half-planes.
    d :
        Safety margin (m), 0.01 in Sect. 5.4.1.
    g :
        ``g(D) = k D`` of (5.10) (``ClassK("linear", k)``).
    t :
        Scenario time (s).
    """

    robot: Robot
    theta: np.ndarray
    x_d: np.ndarray
    xd_dot: np.ndarray
    F_d: np.ndarray
    K_p: float
    K_d: float
    limits: JointLimits
    alpha: float
    obstacles: tuple[Obstacle, ...]
    d: float
    g: ClassK
    t: float | None = None


def compute_compliance_velocity(x: np.ndarray, inputs: Ch5Inputs) -> np.ndarray:
    """``b_0 = K_d^{-1} F_d - K_p K_d^{-1} (x - x_d) + xd_dot`` (m/s), book (5.4)."""
    if not (inputs.K_p > 0 and inputs.K_d > 0):
        raise ModelError(f"K_p and K_d must be > 0, got {inputs.K_p}, {inputs.K_d}")
    return (inputs.F_d - inputs.K_p * (x - inputs.x_d)) / inputs.K_d + inputs.xd_dot


def build_ch5_qp(inputs: Ch5Inputs, problem_id: str = "ch5", scenario: str = "") -> QP:
    """Canonical QP of (5.11): ``P = I``, compliance equality, obstacle rows, escape-velocity box."""
    robot, theta = inputs.robot, inputs.theta
    x = robot.compute_position(theta)
    description = (
        f"ch. 5 compliance QP on {robot.name}, |F_d| = {np.linalg.norm(inputs.F_d):g} N, "
        f"K_p = {inputs.K_p:g}, K_d = {inputs.K_d:g}, {len(inputs.obstacles)} obstacle(s)"
    )
    return QP.from_blocks(
        np.eye(robot.n),
        np.zeros(robot.n),
        equalities=[
            Constraint("compliance", robot.compute_jacobian(theta), compute_compliance_velocity(x, inputs), "(5.11b)")
        ],
        inequalities=[obstacle_constraint(robot, theta, inputs.obstacles, inputs.d, inputs.g, "(5.11d)")],
        **escape_velocity_block(theta, inputs.limits, inputs.alpha, "(5.11c)"),
        metadata=Metadata(problem_id, 5, scenario, theta, inputs.t, EQUATIONS, description),
    )
