"""The book's experiments used by the default suite: ch. 2 circle (Sect. 2.4.3) and ch. 4
single obstacle (Sect. 4.4.2), with the book's parameters.

A scenario owns the plant and controller state (joint angles, parameter estimates), builds the
chapter QP each tick and advances the state from the commanded joint velocity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qpbench.exceptions import ScenarioError
from qpbench.qp import QP

from .ch2_mvn import Ch2Inputs, build_ch2_qp
from .ch4_obstacle import Ch4Inputs, build_ch4_qp
from .class_k import ClassK
from .limits import JointLimits
from .obstacles import PointObstacle, compute_distances
from .paths import CirclePath, tilted_basis
from .robots import Robot, jaco2, planar4
from .robots.jaco2 import NOMINAL_PARAMETERS

State = dict[str, np.ndarray]


@dataclass
class Ch4SingleObstacle:
    """Sect. 4.4.2: planar arm, obstacle at [-0.1, 0.2] m, circle centre [0.4, 0.4] m, r = 0.1 m.

    Book parameters: eps = 0.001 (RNN time constant), alpha = 8, k = 8, |theta| <= 3 rad,
    |dtheta| <= 1 rad/s, d = 0.1 m, g = 200 |D|, theta0 = [pi/2, -pi/3, -pi/4, 0].
    ``dt`` (control period) is ours: 1 ms, so that ``K_1 dt = 0.2`` keeps the distance
    dynamics ``D' = -200 D`` well resolved.
    """

    name: str = "ch4-single-obstacle"
    chapter: int = 4
    section: str = "4.4.2"
    duration: float = 15.0
    dt: float = 1e-3
    eps: float = 1e-3
    robot: Robot = field(default_factory=planar4)
    theta0: np.ndarray = field(default_factory=lambda: np.array([np.pi / 2, -np.pi / 3, -np.pi / 4, 0.0]))
    path: CirclePath = field(
        default_factory=lambda: CirclePath(np.array([0.4, 0.4]), 0.1, 0.5, np.eye(2))
    )
    obstacles: tuple[PointObstacle, ...] = (PointObstacle(np.array([-0.1, 0.2])),)
    k: float = 8.0
    alpha: float = 8.0
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(4, 3.0, 1.0))
    d: float = 0.1
    g: ClassK = ClassK("linear", 200.0)

    def initial_state(self) -> State:
        """Joint angles at t = 0."""
        return {"theta": self.theta0.copy()}

    def inputs(self, state: State, t: float) -> Ch4Inputs:
        """Chapter-4 QP inputs at ``state`` and time ``t``."""
        x_d, xd_dot = self.path(t)
        return Ch4Inputs(
            self.robot, state["theta"], x_d, xd_dot, self.k, self.limits, self.alpha,
            self.obstacles, self.d, self.g, t,
        )

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-4 QP (4.11) at ``state``."""
        return build_ch4_qp(self.inputs(state, t), problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """Kinematic plant: ``theta += dt u``."""
        return {"theta": state["theta"] + dt * u}

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tracking error (m) and the smallest key-point distance to an obstacle (m)."""
        x_d, _ = self.path(t)
        x = self.robot.compute_position(state["theta"])
        key_points, _ = self.robot.compute_key_points(state["theta"])
        return {
            "tracking_error": float(np.linalg.norm(x_d - x)),
            "min_distance": float(compute_distances(key_points, self.obstacles).min()),
        }


@dataclass
class Ch2Circle:
    """Sect. 2.4.3: JACO2 tracks a circle, centre [0.3, 0.3, 0.3] m, r = 0.1732 m, tilted 45 deg
    about x, 0.5 rad/s, with the adaptive Jacobian (2.9).

    Book parameters (Sect. 2.4.1): theta0 = [0.5, 0, 1.5, 0, 0, 0], a_hat(0) = nominal,
    |u| <= 2 rad/s, k = 8, Gamma1 = 0.5 I, eps = 0.008 (Sect. 2.4.3). The book gives no joint-angle limits for ch. 2, so
    the angle part of the box is inactive (infinite limits); ``alpha`` then plays no role.
    ``dt`` is ours (1 ms).
    """

    name: str = "ch2-circle"
    chapter: int = 2
    section: str = "2.4.3"
    duration: float = 10.0
    dt: float = 1e-3
    eps: float = 8e-3
    robot: Robot = field(default_factory=jaco2)
    theta0: np.ndarray = field(default_factory=lambda: np.array([0.5, 0.0, 1.5, 0.0, 0.0, 0.0]))
    a_hat0: np.ndarray = field(default_factory=lambda: NOMINAL_PARAMETERS.copy())
    path: CirclePath = field(
        default_factory=lambda: CirclePath(np.array([0.3, 0.3, 0.3]), 0.1732, 0.5, tilted_basis(np.pi / 4))
    )
    k: float = 8.0
    alpha: float = 8.0
    gamma1: float = 0.5
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(6, np.inf, 2.0))

    def initial_state(self) -> State:
        """Joint angles and parameter estimate at t = 0."""
        return {"theta": self.theta0.copy(), "a_hat": self.a_hat0.copy()}

    def inputs(self, state: State, t: float) -> Ch2Inputs:
        """Chapter-2 QP inputs; ``x`` is measured on the true arm."""
        x_d, xd_dot = self.path(t)
        x = self.robot.compute_position(state["theta"])
        return Ch2Inputs(
            self.robot, state["theta"], state["a_hat"], x, x_d, xd_dot, self.k, self.limits, self.alpha, t
        )

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-2 QP (2.10) at ``state``."""
        return build_ch2_qp(self.inputs(state, t), problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """``theta += dt u`` and the adaptation law (2.9): ``a_hat' = -Gamma1 Y^T(theta, u) e``."""
        x_d, _ = self.path(t)
        e = x_d - self.robot.compute_position(state["theta"])
        Y = self.robot.compute_regressor(state["theta"], u)
        return {"theta": state["theta"] + dt * u, "a_hat": state["a_hat"] - dt * self.gamma1 * (Y.T @ e)}

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tracking error (m)."""
        x_d, _ = self.path(t)
        return {"tracking_error": float(np.linalg.norm(x_d - self.robot.compute_position(state["theta"])))}


#: Scenarios by name (``qpbench simulate NAME``).
SCENARIOS = {scenario.name: scenario for scenario in (Ch4SingleObstacle, Ch2Circle)}


def get_scenario(name: str, **overrides):
    """A fresh scenario ``name`` with some fields overridden (``duration=5.0``, ...).

    Raises
    ------
    ScenarioError
        If ``name`` is unknown or an override is not a field of the scenario.
    """
    if name not in SCENARIOS:
        raise ScenarioError(f"unknown scenario '{name}', expected one of {sorted(SCENARIOS)}")
    try:
        return SCENARIOS[name](**overrides)
    except TypeError as error:
        raise ScenarioError(f"scenario '{name}': {error}") from None
