"""Hand-derived formulas the tests check qpbench against (never used by qpbench itself)."""

from __future__ import annotations

import numpy as np

from qpbench.problems.ch1_repeatability import Ch1Inputs
from qpbench.problems.robots.planar4 import LINK_LENGTHS


def planar4_jacobian_oracle(theta: np.ndarray, a: tuple[float, ...] = LINK_LENGTHS) -> np.ndarray:
    """The book's analytic Jacobian of the planar arm (chapter 1 appendix)."""
    lengths = np.asarray(a)
    cumulative = np.cumsum(theta)
    J = np.zeros((2, 4))
    for j in range(4):
        J[0, j] = -np.sum(lengths[j:] * np.sin(cumulative[j:]))
        J[1, j] = np.sum(lengths[j:] * np.cos(cumulative[j:]))
    return J


def compute_pseudo_inverse_command(inputs: Ch1Inputs) -> np.ndarray:
    """The book's closed form ``J^+ v_ref + (I - J^+ J) K alpha`` (1.11c)/(1.26c)."""
    J = inputs.robot.compute_estimated_jacobian(inputs.theta, inputs.a_hat)
    J_pinv = J.T @ np.linalg.inv(J @ J.T)
    nominal = np.zeros(J.shape[1]) if inputs.x_nominal is None else inputs.x_nominal
    null = np.eye(J.shape[1]) - J_pinv @ J
    return J_pinv @ inputs.v_ref + null @ (nominal + inputs.K * (inputs.theta_ini - inputs.theta))
