"""Chapter 6: motion-force control with a torque-rate objective, book (6.3)-(6.20).

.. math::

    \\min_\\omega F_d^T J H \\omega + \\|A J \\omega - r_r\\|^2 \\quad \\text{s.t.}\\quad
    A J \\omega = r_r,\\;
    \\beta(\\tau^{min} - \\tau) \\le H \\omega + J^T \\dot F_d \\le \\beta(\\tau^{max} - \\tau),\\;
    \\omega \\in \\Omega

with ``A = [k_f S_t^T Sigma_t S_t; S_t^T Sigma_bar_t S_t]`` (6.7), ``H`` column ``i`` equal to
``(dJ/dtheta_i)^T F_d`` (6.12) and ``r_r = r_d' + A xd_dot - k (A (f(theta) - x_d) - r_d)``: the
error of (6.14), where (6.16) prints ``-k (A f(theta) - x_d)``, which does not even have the
right size (``A f`` has 2m rows, ``x_d`` m). Canonical form: ``P = 2 (AJ)^T (AJ)``,
``q = H^T J^T F_d - 2 (AJ)^T r_r``; the equality has 2m rows of rank m, ``P`` is only PSD, and
on the feasible set the quadratic term vanishes, so the QP is an LP there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.problems.blocks.limits import JointLimits, escape_velocity_block
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

EQUATIONS = ("(6.7)", "(6.12)", "(6.14)", "(6.16)", "(6.17)", "(6.18)", "(6.20a)", "(6.20b)", "(6.20c)", "(6.20d)")
#: ``Sigma_t`` and ``Sigma_bar_t`` of (6.3)-(6.4) for a planar task: force along the normal.
SIGMA = np.diag([0.0, 1.0])
SIGMA_BAR = np.diag([1.0, 0.0])


@dataclass(frozen=True)
class Ch6Inputs:
    """State and parameters of one chapter-6 QP.

    Attributes
    ----------
    robot :
        Planar arm.
    theta : (n,)
        Joint angles (rad).
    x_d, xd_dot : (m,)
        Desired position on the surface (m) and its velocity (m/s).
    F : (m,)
        Measured contact force (N), for the current torque ``tau = J^T F`` (6.8).
    F_d, Fd_dot : (m,)
        Desired contact force (N) and its rate (N/s).
    S_t : (m, m)
        Tool frame rotation: rows tangent and normal of the surface (6.5).
    k_f :
        Contact stiffness (N/m).
    k, alpha, beta :
        Error gain (1/s), escape-velocity gain (1/s), torque-rate gain (1/s).
    limits :
        Joint limits.
    tau_min, tau_max : (n,)
        Joint torque limits (N m).
    torque_objective :
        ``False`` drops ``H^T J^T F_d`` from the objective (Sect. 6.5.2, "without optimization").
    t :
        Scenario time (s).
    """

    robot: Robot
    theta: np.ndarray
    x_d: np.ndarray
    xd_dot: np.ndarray
    F: np.ndarray
    F_d: np.ndarray
    Fd_dot: np.ndarray
    S_t: np.ndarray
    k_f: float
    k: float
    alpha: float
    beta: float
    limits: JointLimits
    tau_min: np.ndarray
    tau_max: np.ndarray
    torque_objective: bool = True
    t: float | None = None


def compute_task_matrix(S_t: np.ndarray, k_f: float) -> np.ndarray:
    """``A = [k_f S_t^T Sigma_t S_t; S_t^T Sigma_bar_t S_t]``, shape ``(2m, m)``, book (6.7)."""
    return np.vstack([k_f * S_t.T @ SIGMA @ S_t, S_t.T @ SIGMA_BAR @ S_t])


def compute_torque_gradient(robot: Robot, theta: np.ndarray, F_d: np.ndarray) -> np.ndarray:
    """``H = d(J^T F_d)/d theta``, shape ``(n, n)``, column ``i`` = ``(dJ/dtheta_i)^T F_d``, (6.12)."""
    return np.column_stack([dJ.T @ F_d for dJ in robot.compute_jacobian_derivatives(theta)])


def compute_reference_rate(inputs: Ch6Inputs, A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``r_r = r_d' + A xd_dot - k (A (x - x_d) - r_d)`` with ``r_d = [F_d; 0]`` (6.14)-(6.16)."""
    m = x.shape[0]
    r_d = np.concatenate([inputs.F_d, np.zeros(m)])
    rd_dot = np.concatenate([inputs.Fd_dot, np.zeros(m)])
    return rd_dot + A @ inputs.xd_dot - inputs.k * (A @ (x - inputs.x_d) - r_d)


def build_ch6_qp(inputs: Ch6Inputs, problem_id: str = "ch6", scenario: str = "") -> QP:
    """Canonical QP of (6.20) (see the module docstring)."""
    robot, theta = inputs.robot, inputs.theta
    J = robot.compute_jacobian(theta)
    x = robot.compute_position(theta)
    A = compute_task_matrix(inputs.S_t, inputs.k_f)
    AJ = A @ J
    r_r = compute_reference_rate(inputs, A, x)
    H = compute_torque_gradient(robot, theta, inputs.F_d)
    torque_term = H.T @ J.T @ inputs.F_d if inputs.torque_objective else np.zeros(robot.n)
    tau = J.T @ inputs.F
    feedforward = J.T @ inputs.Fd_dot
    objective = "with" if inputs.torque_objective else "without"
    description = (
        f"ch. 6 motion-force QP on {robot.name}, {objective} the torque-rate objective, k_f = {inputs.k_f:g} N/m"
    )
    return QP.from_blocks(
        2.0 * AJ.T @ AJ,
        torque_term - 2.0 * AJ.T @ r_r,
        equalities=[Constraint("motion_force", AJ, r_r, "(6.20b)")],
        inequalities=[
            Constraint(
                "torque_rate",
                np.vstack([-H, H]),
                np.concatenate(
                    [
                        feedforward - inputs.beta * (inputs.tau_min - tau),
                        inputs.beta * (inputs.tau_max - tau) - feedforward,
                    ]
                ),
                "(6.18)",
            )
        ],
        **escape_velocity_block(theta, inputs.limits, inputs.alpha, "(6.17)"),
        metadata=Metadata(problem_id, 6, scenario, theta, inputs.t, EQUATIONS, description),
    )
