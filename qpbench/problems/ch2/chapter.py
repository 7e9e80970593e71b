"""Sect. 2.4.2-2.4.4: JACO2 regulates to a point, tracks a tilted circle or a "square" (chapter 2),
with the adaptive Jacobian.

The square of Sect. 2.4.4 has the printed corners [0.3, 0.4, 0.4], [0.4, 0.3, 0.4],
[0.3, 0.2, 0.2], [0.2, 0.3, 0.3] m: its edges are 0.141, 0.245, 0.173 and 0.173 m long and the
corners are not coplanar, so it is a closed quadrilateral, run at constant speed with a lap of
12.56 s as printed. The book gives no duration: one lap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.paths import CirclePath, PolygonPath, tilted_basis
from qpbench.problems.ch2.mvn import Ch2Inputs, build_ch2_qp
from qpbench.problems.chapter.claim import (
    Claim,
    metric,
    settling_time,
)
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.chapter.sampling import sample_with_quotas
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.robots import Robot, jaco2
from qpbench.problems.robots.jaco2 import NOMINAL_PARAMETERS
from qpbench.qp import QP


@dataclass
class Ch2Circle(Scenario):
    """Sect. 2.4.3: JACO2 tracks a circle, centre [0.3, 0.3, 0.3] m, r = 0.1732 m, tilted 45 deg
    about x, 0.5 rad/s, with the adaptive Jacobian (2.9).

    Book parameters (Sect. 2.4.1): theta0 = [0.5, 0, 1.5, 0, 0, 0], a_hat(0) = nominal,
    |u| <= 2 rad/s, k = 8, Gamma1 = 0.5 I, eps = 0.008 (Sect. 2.4.3). The book gives no joint-angle limits for ch. 2, so
    the angle part of the box is inactive (infinite limits); ``alpha`` then plays no role.
    ``dt`` is ours (1 ms).
    """

    name: str = "ch2-circle"
    chapter: int = 2
    controller: str = ""  # no baseline controller: the solver asked for runs
    section: str = "2.4.3"
    duration: float = 10.0
    dt: float = 1e-3
    eps: float = 8e-3
    robot: Robot = field(default_factory=jaco2)
    theta0: np.ndarray = field(default_factory=lambda: np.array([0.5, 0.0, 1.5, 0.0, 0.0, 0.0]))
    a_hat0: np.ndarray = field(default_factory=lambda: NOMINAL_PARAMETERS.copy())
    path: CirclePath | PolygonPath = field(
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
        return Ch2Inputs(self.robot, state["theta"], state["a_hat"], x, x_d, xd_dot, self.k, self.limits, self.alpha, t)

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


#: Sect. 2.4.2: regulation to the fixed point [0.3, 0.4, 0.4] m (same start and gains).
CH2_SCENARIOS: dict[str, Callable[..., Ch2Circle]] = {
    "ch2-circle": Ch2Circle,
    "ch2-fixed-point": partial(
        Ch2Circle,
        name="ch2-fixed-point",
        section="2.4.2",
        duration=5.0,
        path=CirclePath(np.array([0.3, 0.4, 0.4]), 0.0, 0.0, tilted_basis(0.0)),
    ),
    "ch2-square": partial(
        Ch2Circle,
        name="ch2-square",
        section="2.4.4",
        duration=12.56,
        path=PolygonPath(np.array([[0.3, 0.4, 0.4], [0.4, 0.3, 0.4], [0.3, 0.2, 0.2], [0.2, 0.3, 0.3]]), 12.56),
    ),
}


def sample_random(count: int, rng: np.random.Generator) -> list[QP]:
    """Random JACO2 states with perturbed parameter estimates and nearby targets."""
    scenario = Ch2Circle()
    robot = scenario.robot

    def draw(i: int, problem_id: str) -> QP:
        theta = rng.uniform(-np.pi, np.pi, robot.n)
        x = robot.compute_position(theta)
        inputs = Ch2Inputs(
            robot,
            theta,
            scenario.a_hat0 + rng.normal(0.0, 0.02, robot.n),
            x,
            x + rng.normal(0.0, rng.uniform(0.005, 0.15), 3),
            rng.normal(0.0, 0.05, 3),
            scenario.k,
            JointLimits.symmetric(robot.n, np.pi, 2.0),
            scenario.alpha,
        )
        return build_ch2_qp(inputs, problem_id=problem_id, scenario="random")

    return sample_with_quotas(draw, count, "ch2-random")


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch2-settling",
        "2.4.3, Fig. 2.4b",
        "convergence time about 0.5 s (circle)",
        "time until error < 1 mm (s)",
        "~0.5",
        ("ch2-circle",),
        settling_time("ch2-circle", 1e-3),
        lambda v: v <= 1.0,
        note=(
            "the start is infeasible for 178 ticks and the (2.9) estimate with Gamma1 = 0.5 adapts slowly: "
            "the error stays at a few mm"
        ),
    ),
    Claim(
        "ch2-fixed-point-settling",
        "2.4.2, Fig. 2.3b",
        "regulation error converges in about 0.5 s",
        "time until error < 1 mm (s)",
        "~0.5",
        ("ch2-fixed-point",),
        settling_time("ch2-fixed-point", 1e-3),
        lambda v: v <= 1.0,
    ),
    Claim(
        "ch2-speed-limit",
        "2.4.2-2.4.4",
        "u never exceeds its limit |u| <= 2 rad/s",
        "limit violation (rad/s)",
        "0",
        ("ch2-circle",),
        metric("ch2-circle", "dtheta_limit_violation"),
        lambda v: v <= 1e-9,
    ),
)

CHAPTER = Chapter(
    number=2,
    title="minimum velocity norm tracking with an adaptive Jacobian",
    builder=build_ch2_qp,
    scenarios=CH2_SCENARIOS,
    sample=sample_random,
    random_count=8,
    harvest=(("ch2-circle", 500),),
    loop_network="rnn-ch2-printed",
    report_loop="ch2-circle",
    curves=("rnn-ch2-printed", "rnn-generic", "rnn-lvi-equilibrated"),
    claims=CLAIMS,
)
