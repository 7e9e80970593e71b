"""Sect. 5.4: compliance control on a plane with a wall or a corridor (chapter 5).

Book parameters (Sect. 5.4.1-5.4.5): planar arm, key points A1-A7, |theta| <= 3 rad,
|dtheta| <= 1 rad/s, margin d = 0.01 m, K_d = 50, K_p = 5000 (nominal 80 and 4000 in
Sect. 5.4.4, with the interaction update ``W' = -K_in eta (F_d - F)^T``, K_in = diag(500, 20)),
alpha = 8, eps = 0.02, F_d = 20 N along [1, -1]/sqrt 2 on the plane of the path
``x_d = [0.4 + 0.1 cos .5t, 0.5 + 0.1 cos .5t]``, theta0 = [1.57, -0.628, -0.524, -0.524];
wall x = -0.05; corridor |y| <= 0.15 with path [0.8 + 0.1 cos .5t, -0.15], force along
[0, -1], theta0 = [0.393, -1.05, 1.57, -0.785]. The environment is the book's spring-damper
(5.3) with the true K_p, K_d, pushing only when penetrated. Choices the book leaves out, kept
here: obstacle gain k = 200 1/s in (5.10) (chapter 4's); control period 1 ms.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.obstacles import HalfPlaneObstacle, measure_distances
from qpbench.problems.ch5.compliance import Ch5Inputs, build_ch5_qp
from qpbench.problems.chapter.claim import (
    Claim,
    final,
    metric,
    near,
    objective_difference_share,
    steady,
)
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.robots import Robot, planar4
from qpbench.qp import QP
from qpbench.tolerances import CHECKS

DIAGONAL = np.array([1.0, -1.0]) / np.sqrt(2.0)
WALL = (HalfPlaneObstacle(np.array([-0.05, 0.0]), np.array([1.0, 0.0])),)
CORRIDOR = (
    HalfPlaneObstacle(np.array([0.0, 0.15]), np.array([0.0, -1.0])),
    HalfPlaneObstacle(np.array([0.0, -0.15]), np.array([0.0, 1.0])),
)


def _diagonal_path(t: float) -> tuple[np.ndarray, np.ndarray]:
    c, s = 0.1 * np.cos(0.5 * t), -0.05 * np.sin(0.5 * t)
    return np.array([0.4 + c, 0.5 + c]), np.array([s, s])


def _corridor_path(t: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([0.8 + 0.1 * np.cos(0.5 * t), -0.15]), np.array([-0.05 * np.sin(0.5 * t), 0.0])


@dataclass
class Ch5Compliance(Scenario):
    """A chapter-5 experiment (see the module docstring for the book's parameters)."""

    name: str = "ch5-no-obstacle"
    chapter: int = 5
    section: str = "5.4.2"
    duration: float = 10.0
    dt: float = 1e-3
    eps: float = 0.02
    robot: Robot = field(default_factory=planar4)
    theta0: np.ndarray = field(default_factory=lambda: np.array([1.57, -0.628, -0.524, -0.524]))
    path: Callable = _diagonal_path
    direction: np.ndarray = field(default_factory=lambda: DIAGONAL.copy())
    force: float = 20.0
    obstacles: tuple = ()
    K_p: float = 5000.0
    K_d: float = 50.0
    K_p0: float = 5000.0
    K_d0: float = 50.0
    K_in: tuple[float, float] = (500.0, 20.0)
    adapt: bool = False
    alpha: float = 8.0
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(4, 3.0, 1.0))
    d: float = 0.01
    g: ClassK = ClassK("linear", 200.0)
    controller: str = ""  # a solver this scenario always runs (a baseline), or none
    #: Force in the task velocity (5.11b): ``desired`` (F_d, as used) or ``measured`` (F, as printed).
    task_force: str = "desired"

    def initial_state(self) -> State:
        """Joint angles, interaction estimates ``[K_p, K_d]``, no contact force."""
        return {
            "theta": self.theta0.copy(),
            "W": np.array([self.K_p0, self.K_d0]),
            "F": np.zeros(2),
            "x_dot": np.zeros(2),
        }

    def _surface_depth(self, x: np.ndarray, t: float) -> float:
        x_d, _ = self.path(t)
        return float((x - x_d) @ self.direction)  # the plane through the path, pushed along direction

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-5 QP (5.11) with the current interaction estimates."""
        x_d, xd_dot = self.path(t)
        K_p, K_d = state["W"]
        force = state["F"] if self.task_force == "measured" else self.force * self.direction
        inputs = Ch5Inputs(
            self.robot,
            state["theta"],
            x_d,
            xd_dot,
            force,
            K_p,
            K_d,
            self.limits,
            self.alpha,
            self.obstacles,
            self.d,
            self.g,
            t,
        )
        return build_ch5_qp(inputs, problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """``theta += dt u``; environment force (5.3); interaction update of Sect. 5.4.4."""
        theta = state["theta"] + dt * u
        x = self.robot.compute_position(theta)
        x_dot = self.robot.compute_jacobian(theta) @ u
        x_d, xd_dot = self.path(t + dt)
        depth = self._surface_depth(x, t + dt)
        magnitude = max(self.K_p * depth + self.K_d * (x_dot - xd_dot) @ self.direction, 0.0) if depth > 0 else 0.0
        F = magnitude * self.direction
        W = state["W"]
        if self.adapt:
            eta = np.array([(x - x_d) @ self.direction, (x_dot - xd_dot) @ self.direction])
            W = W - dt * np.array(self.K_in) * eta * (self.force - magnitude)
            W = np.maximum(W, 1e-3)  # estimates stay positive (K_d^{-1} appears in (5.4))
        return {"theta": theta, "W": W, "F": F, "x_dot": x_dot}

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tracking error along the plane (m), force error (N), min key-point distance (m), estimates."""
        x_d, _ = self.path(t)
        x = self.robot.compute_position(state["theta"])
        tangent = np.array([-self.direction[1], self.direction[0]])
        measures = {
            "tracking_error": float(abs(tangent @ (x - x_d))),
            "force_error": float(abs(np.linalg.norm(state["F"]) - self.force)),
            "K_p_hat": float(state["W"][0]),
            "K_d_hat": float(state["W"][1]),
        }
        if self.obstacles:
            measures.update(measure_distances(self.robot, state["theta"], self.obstacles))
        return measures


CH5_SCENARIOS: dict[str, Callable[..., Ch5Compliance]] = {
    "ch5-no-obstacle": partial(Ch5Compliance),
    "ch5-wall": partial(Ch5Compliance, name="ch5-wall", section="5.4.3", obstacles=WALL),
    "ch5-wall-jmpi": partial(
        Ch5Compliance, name="ch5-wall-jmpi", section="5.4.3, Fig. 5.3f", obstacles=WALL, controller="jmpi"
    ),
    "ch5-wall-uncertain": partial(
        Ch5Compliance, name="ch5-wall-uncertain", section="5.4.4", obstacles=WALL, K_p0=4000.0, K_d0=80.0, adapt=True
    ),
    "ch5-corridor": partial(
        Ch5Compliance,
        name="ch5-corridor",
        section="5.4.5",
        obstacles=CORRIDOR,
        path=_corridor_path,
        direction=np.array([0.0, -1.0]),
        theta0=np.array([0.393, -1.05, 1.57, -0.785]),
    ),
}


def sample_random(count: int, rng: np.random.Generator) -> list[QP]:
    """Planar arm near Sect. 5.4 starts, with the wall x = -0.05 or the corridor |y| <= 0.15."""
    robot = planar4()
    wall = (HalfPlaneObstacle(np.array([-0.05, 0.0]), np.array([1.0, 0.0])),)
    corridor = (
        HalfPlaneObstacle(np.array([0.0, 0.15]), np.array([0.0, -1.0])),
        HalfPlaneObstacle(np.array([0.0, -0.15]), np.array([0.0, 1.0])),
    )
    starts = {
        "wall": (np.array([1.57, -0.628, -0.524, -0.524]), wall, np.array([1.0, -1.0]) / np.sqrt(2.0)),
        "corridor": (np.array([0.393, -1.05, 1.57, -0.785]), corridor, np.array([0.0, -1.0])),
    }
    problems = []
    for i in range(count):
        start, obstacles, direction = starts["wall" if i % 2 == 0 else "corridor"]
        theta = start + rng.normal(0.0, 0.1, 4)
        x = robot.compute_position(theta)
        inputs = Ch5Inputs(
            # x_d near the contact equilibrium K_p (x - x_d) = F_d of (5.3)
            robot,
            theta,
            x - 20.0 * direction / 4000.0 + rng.normal(0.0, 0.002, 2),
            rng.normal(0.0, 0.05, 2),
            20.0 * direction,
            4000.0,
            80.0,
            JointLimits.symmetric(4, 3.0, 1.0),
            8.0,
            obstacles,
            0.01,
            ClassK("linear", 200.0),
        )
        problems.append(build_ch5_qp(inputs, problem_id=f"ch5-random-{i:02d}", scenario="random"))
    return problems


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch5-distance",
        "5.4.3, Fig. 5.2f",
        "minimum distance to the wall about 0.01 m",
        "min distance (m)",
        "0.01",
        ("ch5-wall",),
        metric("ch5-wall", "min_obstacle_distance"),
        near(0.01),
    ),
    Claim(
        "ch5-force",
        "5.4.3, Fig. 5.2c",
        "contact force converges to 20 N with the wall",
        "force error, t > 5 s (N)",
        "0",
        ("ch5-wall",),
        steady("ch5-wall", "force_error"),
        lambda v: v <= CHECKS["claim_force_error"],
    ),
    Claim(
        "ch5-estimates",
        "5.4.4, Fig. 5.4e",
        "K_p_hat converges to the real K_p = 5000 (from 4000)",
        "final K_p_hat (N/m)",
        "5000",
        ("ch5-wall-uncertain",),
        final("ch5-wall-uncertain", "K_p_hat"),
        near(5000.0),
        note="the interaction update moves K_p_hat only to ~4100 in 10 s (little excitation)",
    ),
    Claim(
        "ch5-jmpi-objective",
        "5.4.3, Fig. 5.3f",
        "the objective ||theta_dot||^2 differs from the JMPI one at about t = 1.2-5 s (obstacle avoidance)",
        "share of the objective difference after 0.5 s that falls in 1.2-5 s",
        "most",
        ("ch5-wall", "ch5-wall-jmpi"),
        objective_difference_share("ch5-wall", "ch5-wall-jmpi", (1.2, 5.0)),
        lambda v: v >= 0.5,
    ),
    Claim(
        "ch5-jmpi-wall",
        "5.4.3, Fig. 5.3f",
        "obstacle avoidance is not considered in the JMPI method",
        "min key-point distance to the wall with JMPI (m)",
        "< d = 0.01",
        ("ch5-wall-jmpi",),
        metric("ch5-wall-jmpi", "min_obstacle_distance"),
        lambda v: v < 0.01,
    ),
)

CHAPTER = Chapter(
    number=5,
    title="compliance control with obstacle avoidance (force estimate, wall and corridor)",
    builder=build_ch5_qp,
    scenarios=CH5_SCENARIOS,
    sample=sample_random,
    random_count=8,
    harvest=(("ch5-wall", None),),
    loop_network="rnn-ch5-corrected",
    report_loop="ch5-wall",
    curves=("rnn-ch5-corrected", "rnn-generic-equilibrated"),
    claims=CLAIMS,
)
