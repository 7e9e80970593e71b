"""Chapter 1: pseudo-inverse tracking with repeatability optimisation in the null space, (1.11)-(1.27).

The velocity command (1.26a)-(1.26c), ``theta_dot = theta_dot_j + (I - J^+ J) K alpha`` with
``alpha = theta_ini - theta`` (1.25), is the solution of the equality-constrained QP

.. math::

    \\min_x \\tfrac12 \\|x - K \\alpha\\|^2 \\quad \\text{s.t.}\\quad \\hat J x = v_{ref}

whose optimum is ``J^+ v_ref + (I - J^+ J) K alpha`` (``J^+ = J^T (J J^T)^{-1}``). With
``v_ref = J_hat theta_dot_j`` it reproduces (1.26a) whenever ``theta_dot_j`` lies in the row
space of ``J_hat``, which (1.26b) keeps when it starts from rest. The scenarios pass
``x_nominal = theta_dot_j``: the objective is then ``1/2 ||x - (theta_dot_j + K alpha)||^2`` and the
optimum is (1.26a) exactly, null-space part of ``theta_dot_j`` included. Canonical form: ``P = I``,
``q = -(x_nominal + K alpha)``, ``A = J_hat``, ``b = v_ref``; chapter 1 has no joint limits, so no box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.exceptions import ModelError
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

EQUATIONS = ("(1.11)", "(1.23)", "(1.25)", "(1.26a)", "(1.26c)", "(1.27)")


@dataclass(frozen=True)
class Ch1Inputs:
    """State of one chapter-1 QP.

    Attributes
    ----------
    robot :
        The planar arm (estimated Jacobian from ``a_hat``).
    theta, theta_ini : (n,)
        Joint angles and the initial ones to return to (rad).
    a_hat : (l,)
        Estimated link lengths (m).
    v_ref : (m,)
        Task velocity to realise (m/s).
    K :
        Repeatability weight of (1.27) at this time (1/s).
    t :
        Scenario time (s).
    x_nominal : (n,), optional
        Joint velocity to stay close to besides ``K alpha`` (rad/s): with ``theta_dot_j`` of
        (1.26b) here and ``v_ref = J_hat theta_dot_j`` the optimum is exactly (1.26a),
        ``theta_dot_j + (I - J^+ J) K alpha``, null-space part of ``theta_dot_j`` included.
    """

    robot: Robot
    theta: np.ndarray
    theta_ini: np.ndarray
    a_hat: np.ndarray
    v_ref: np.ndarray
    K: float
    t: float | None = None
    x_nominal: np.ndarray | None = None


def compute_repeatability_weight(t: float, period: float, K_max: float) -> float:
    """``K(t)`` of (1.27): 0 in the first half of each period, then ``K_max (1 - cos(pi (t - NT - T/2) / T))``."""
    if not period > 0:
        raise ModelError(f"period must be > 0 (s), got {period}")
    phase = t % period
    return 0.0 if phase < period / 2 else K_max * (1.0 - np.cos(np.pi * (phase - period / 2) / period))


def build_ch1_qp(inputs: Ch1Inputs, problem_id: str = "ch1", scenario: str = "") -> QP:
    """Canonical QP whose optimum is ``J^+ v_ref + (I - J^+ J) K (theta_ini - theta)``."""
    robot = inputs.robot
    J_hat = robot.compute_estimated_jacobian(inputs.theta, inputs.a_hat)
    alpha = inputs.theta_ini - inputs.theta  # (1.25)
    nominal = np.zeros(robot.n) if inputs.x_nominal is None else inputs.x_nominal
    description = f"ch. 1 pseudo-inverse + null-space repeatability on {robot.name}, K = {inputs.K:g}"
    return QP.from_blocks(
        np.eye(robot.n),
        -(nominal + inputs.K * alpha),
        equalities=[Constraint("task", J_hat, inputs.v_ref, "(1.26b)")],
        metadata=Metadata(problem_id, 1, scenario, inputs.theta, inputs.t, EQUATIONS, description),
    )
