"""Sect. 3.4: the iiwa presses on the plane z = 0.094 m while tracking points or a circle (chapter 3).

Book parameters (Sect. 3.4.1-3.4.3): theta0 = [0, pi/3, 0, pi/3, 0, pi/3, 0] (on the plane),
|theta| <= 2 rad, |dtheta| <= 2 rad/s, true K_p = 5000, K_d = 20, nominal 4500 and 15,
a_hat(0) = [0.36, 0.4, 0.42, 0.25] m, Gamma1 = diag(5000, 3000), Gamma2 = 100 I, alpha = 8,
eps = 0.002, F_d = 20 N; fixed points P1 = [0.2, -0.6, 0.094] then P2 = [0.2, -0.4, 0.094] at
t = 5 s; circle x_d = [-0.1 + 0.1 cos .5t, -0.6 - 0.1 sin .5t, 0.094]. Orientation held at the
initial one. The environment is the spring-damper (3.4) with the true K_p, K_d, pushing only
when penetrated. Adaptation as printed: (3.11c) ``W' = -Gamma1 eta (F_d - F)`` with
``eta = [n.(x - x_d), n.(x_r' - xd_dot)]`` (normal components) and (3.11d)
``a_hat' = -Gamma2 Y^T (J_hat omega - x_dot)``. Control period (ours): 1 ms.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import Callable

import numpy as np
import pinocchio as pin

from qpbench.qp import QP

from ..ch3_admittance import Ch3Inputs, build_ch3_qp, compute_admittance_velocity
from ..limits import JointLimits
from ..robots import Robot, iiwa
from ..robots.iiwa import NOMINAL_PARAMETERS

State = dict[str, np.ndarray]
NORMAL = np.array([0.0, 0.0, 1.0])
PLANE_Z = 0.094


def fixed_points(t: float) -> tuple[np.ndarray, np.ndarray]:
    """P1 until t = 5 s, then P2 (Sect. 3.4.3 (1))."""
    return (np.array([0.2, -0.6, PLANE_Z]) if t < 5.0 else np.array([0.2, -0.4, PLANE_Z])), np.zeros(3)


def circle(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Sect. 3.4.3 (2): ``[-0.1 + 0.1 cos .5t, -0.6 - 0.1 sin .5t, 0.094]``."""
    return (np.array([-0.1 + 0.1 * np.cos(0.5 * t), -0.6 - 0.1 * np.sin(0.5 * t), PLANE_Z]),
            np.array([-0.05 * np.sin(0.5 * t), -0.05 * np.cos(0.5 * t), 0.0]))


@dataclass
class Ch3Admittance:
    """A chapter-3 experiment (see the module docstring)."""

    name: str = "ch3-fixed-points"
    chapter: int = 3
    section: str = "3.4.3 (1)"
    duration: float = 10.0
    dt: float = 1e-3
    eps: float = 0.002
    robot: Robot = field(default_factory=iiwa)
    theta0: np.ndarray = field(default_factory=lambda: np.array([0.0, np.pi / 3, 0.0, np.pi / 3, 0.0, np.pi / 3, 0.0]))
    path: Callable = fixed_points
    F_d: float = 20.0
    K_p: float = 5000.0
    K_d: float = 20.0
    K_p0: float = 4500.0
    K_d0: float = 15.0
    a_hat0: np.ndarray = field(default_factory=lambda: NOMINAL_PARAMETERS.copy())
    gamma1: tuple[float, float] = (5000.0, 3000.0)
    gamma2: float = 100.0
    alpha: float = 8.0
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(7, 2.0, 2.0))

    def initial_state(self) -> State:
        """Start posture, nominal estimates, no force."""
        return {"theta": self.theta0.copy(), "W": np.array([self.K_p0, self.K_d0]), "a_hat": self.a_hat0.copy(),
                "F": 0.0, "R_d": self.robot.compute_placement(self.theta0).rotation}

    def _inputs(self, state: State, t: float) -> Ch3Inputs:
        placement = self.robot.compute_placement(state["theta"])
        x_d, xd_dot = self.path(t)
        return Ch3Inputs(self.robot, state["theta"], state["a_hat"], placement.translation, placement.rotation,
                         x_d, xd_dot, state["R_d"], NORMAL, self.F_d, state["W"][0], state["W"][1],
                         self.limits, self.alpha, t=t)

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-3 QP (3.10) with the current estimates."""
        return build_ch3_qp(self._inputs(state, t), problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """``theta += dt u``; environment force (3.4); adaptation (3.11c), (3.11d) as printed."""
        inputs = self._inputs(state, t)
        x_dot = self.robot.compute_jacobian(state["theta"]) @ u
        x_r = compute_admittance_velocity(inputs)[:3]
        eta = np.array([NORMAL @ (inputs.x - inputs.x_d), NORMAL @ (x_r - inputs.xd_dot)])
        W = np.maximum(state["W"] - dt * np.array(self.gamma1) * eta * (self.F_d - state["F"]), 1e-3)
        J_hat = self.robot.compute_estimated_jacobian(state["theta"], state["a_hat"])
        Y = self.robot.compute_regressor(state["theta"], u)
        a_hat = state["a_hat"] - dt * self.gamma2 * Y.T @ (J_hat @ u - x_dot)
        theta = state["theta"] + dt * u
        z = self.robot.compute_position(theta)[2]
        depth = PLANE_Z - z
        F = max(self.K_p * depth - self.K_d * (self.robot.compute_jacobian(theta) @ u)[2], 0.0) if depth > 0 else 0.0
        return {"theta": theta, "W": W, "a_hat": a_hat, "F": F, "R_d": state["R_d"]}

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tangential tracking error (m), force error (N), orientation error (rad), estimates."""
        x_d, _ = self.path(t)
        placement = self.robot.compute_placement(state["theta"])
        offset = placement.translation - x_d
        return {
            "tracking_error": float(np.linalg.norm(offset - NORMAL * (NORMAL @ offset))),
            "force_error": float(abs(state["F"] - self.F_d)),
            "orientation_error": float(np.linalg.norm(pin.log3(state["R_d"] @ placement.rotation.T))),
            "K_p_hat": float(state["W"][0]),
            "K_d_hat": float(state["W"][1]),
        }


CH3_SCENARIOS = {
    "ch3-fixed-points": Ch3Admittance,
    "ch3-circle": partial(Ch3Admittance, name="ch3-circle", section="3.4.3 (2)", path=circle, duration=15.0),
}
