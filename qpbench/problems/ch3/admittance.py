"""Chapter 3: adaptive admittance control of the 7-DOF iiwa, book (3.4)-(3.10).

.. math::

    \\min \\omega^T \\omega \\quad \\text{s.t.}\\quad J(\\theta, \\hat a_k) \\omega = \\hat{\\dot x}_r,\\;
    \\omega \\in \\Omega

with the 6-D task ``[linear; angular]`` velocity (m = 6, n = 7, Remark 3.4). The book gives the
admittance law (3.9) ``x_r' = K_d^{-1} F_d - K_d^{-1} K_p (x - x_d) + x_d'`` with scalar ``K_p``,
``K_d`` acting along the surface normal only (Remark 3.1), which leaves the other directions
undefined (``K_d`` is singular there). Here, as SPEC Sect. 4 reads it: along the normal ``n`` the
admittance law; in the tangent plane position feedback ``k_position (x_d - x)``; for the
orientation, held constant, ``k_orientation log(R_d R^T)``. The two feedback gains are not in the
book: 8 1/s, the ``k`` of chapters 2 and 4. Canonical form ``P = I``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.limits import JointLimits, escape_velocity_block
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

EQUATIONS = ("(3.4)", "(3.9)", "(3.10a)", "(3.10b)", "(3.10c)", "(3.10d)")


@dataclass(frozen=True)
class Ch3Inputs:
    """State and parameters of one chapter-3 QP.

    Attributes
    ----------
    robot :
        The iiwa (uncertain lengths ``a_k = [d1, d3, d5, d7]``).
    theta : (7,)
        Joint angles (rad).
    a_hat : (4,)
        Estimated lengths (m).
    x, R :
        Measured end-effector position (m) and rotation.
    x_d, xd_dot : (3,)
        Desired position on the surface (m) and velocity (m/s).
    R_d :
        Desired (constant) end-effector rotation.
    normal : (3,)
        Outward unit normal of the contact surface.
    F_d :
        Desired pressing force along ``-normal`` (N).
    K_p, K_d :
        Estimated interaction stiffness (N/m) and damping (N s/m), scalars along the normal.
    limits, alpha :
        Joint limits and escape-velocity gain (1/s).
    k_position, k_orientation :
        Tangential position and orientation feedback gains (1/s), our choice (8).
    orientation :
        Whether the task has the 3 orientation rows (m = 6) or position only (m = 3, the
        comparison of Sect. 3.4.2 "without considering the orientation control").
    t :
        Scenario time (s).
    """

    robot: Robot
    theta: np.ndarray
    a_hat: np.ndarray
    x: np.ndarray
    R: np.ndarray
    x_d: np.ndarray
    xd_dot: np.ndarray
    R_d: np.ndarray
    normal: np.ndarray
    F_d: float
    K_p: float
    K_d: float
    limits: JointLimits
    alpha: float
    k_position: float = 8.0
    k_orientation: float = 8.0
    orientation: bool = True
    t: float | None = None


def compute_admittance_velocity(inputs: Ch3Inputs) -> np.ndarray:
    """Reference ``[linear; angular]`` velocity ``x_r'`` (m/s, rad/s), (3.9) along the normal."""
    if not (inputs.K_p > 0 and inputs.K_d > 0):
        raise ModelError(f"K_p and K_d must be > 0, got {inputs.K_p}, {inputs.K_d}")
    n = inputs.normal / np.linalg.norm(inputs.normal)
    normal_part = np.outer(n, n)
    force = -inputs.F_d * n  # pressing into the surface
    admittance = (force - inputs.K_p * (inputs.x - inputs.x_d)) / inputs.K_d
    linear = (
        inputs.xd_dot
        + normal_part @ admittance
        + (np.eye(3) - normal_part) @ (inputs.k_position * (inputs.x_d - inputs.x))
    )
    if not inputs.orientation:
        return linear
    angular = inputs.k_orientation * pin.log3(inputs.R_d @ inputs.R.T)
    return np.concatenate([linear, angular])


def build_ch3_qp(inputs: Ch3Inputs, problem_id: str = "ch3", scenario: str = "") -> QP:
    """Canonical QP of (3.10): ``P = I``, 6-row (3 without orientation) admittance equality, escape-velocity box."""
    robot = inputs.robot
    J = robot.compute_spatial_jacobian(inputs.theta, inputs.a_hat)
    description = (
        f"ch. 3 admittance QP on {robot.name}: F_d = {inputs.F_d:g} N along the normal, "
        f"K_p = {inputs.K_p:g}, K_d = {inputs.K_d:g}"
    )
    return QP.from_blocks(
        np.eye(robot.n),
        np.zeros(robot.n),
        equalities=[
            Constraint("admittance", J if inputs.orientation else J[:3], compute_admittance_velocity(inputs), "(3.10b)")
        ],
        **escape_velocity_block(inputs.theta, inputs.limits, inputs.alpha, "(3.10c-d)"),
        metadata=Metadata(problem_id, 3, scenario, inputs.theta, inputs.t, EQUATIONS, description),
    )
