"""Sect. 1.4: adaptive tracking with repeatability optimisation (chapter 1).

The acceleration-level controller (1.26): ``theta_dot_j`` integrates (1.26b) with the estimated
Jacobian, the null-space term (1.26c) pulls towards ``theta_ini`` with the weight ``K(t)`` of
(1.27), the lengths adapt by (1.26d) with the filtered signals (1.4)-(1.6). Each tick the QP of
:mod:`qpbench.problems.ch1.repeatability` gives ``theta_dot = theta_dot_j + (I - J^+ J) K alpha``.
Book parameters (Sect. 1.4.1): theta_ini = [pi/2, -pi/2, 0, 0], a_hat(0) = [0.25, 0.25, 0.12,
0.18] m, k1 = k2 = k3 = 50, Gamma = 10, K_max = 10, lambda = 40; circle (1.4.2-1.4.3),
cardioid (1.4.4), period T = pi s. Control period (ours): 1 ms.

Three forms of the adaptation law (1.26d), the numbers say which works: ``printed``;
``sign-corrected``, with the first two terms negated (its proof (1.20) uses
``d(a_tilde)/dt = +d(a_hat)/dt`` while defining ``a_tilde = a - a_hat``); ``filter-only``, the
filtered-regressor term ``-W^T Gamma (W a_hat - y)`` alone. Measured (3T, 1 ms): the first two
make the estimates diverge, the third converges (tracking error < 0.3 mm).
(1.26b) as printed damps the whole ``theta_dot``, whose null-space part is the repeatability
term, so the integrator cancels it (joint drift 0.16-0.39 rad at T, 2T, 3T); damping
``theta_dot_j`` instead (``damp_theta_dot_j``) brings the arm back (drift 0.0025 rad).
The ``-corrected`` scenarios use both corrections.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np

from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.ch1.repeatability import Ch1Inputs, build_ch1_qp, compute_repeatability_weight
from qpbench.problems.chapter.claim import (
    Claim,
    drift_at_periods,
    steady,
)
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.robots import Robot, planar4
from qpbench.problems.robots.planar4 import NOMINAL_LINK_LENGTHS
from qpbench.qp import QP
from qpbench.tolerances import CHECKS

#: Sign of the error terms ``k1 Y^T (dx_hat + k1 e) + k3 Y^T e`` in (1.26d) for each form.
ADAPTATION_SIGNS = {"printed": 1.0, "sign-corrected": -1.0, "filter-only": 0.0}
Path = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def circle(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x_d = [0.4 + 0.2 cos 2t, 0.3 + 0.2 sin 2t]`` with velocity and acceleration (Sect. 1.4.2)."""
    c, s = np.cos(2 * t), np.sin(2 * t)
    return np.array([0.4 + 0.2 * c, 0.3 + 0.2 * s]), np.array([-0.4 * s, 0.4 * c]), np.array([-0.8 * c, -0.8 * s])


def cardioid(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x_d = [0.1 (2 sin 2t - sin 4t) + 0.6, 0.1 (2 cos 2t - cos 4t) + 0.2]`` (Sect. 1.4.4)."""
    s2, c2, s4, c4 = np.sin(2 * t), np.cos(2 * t), np.sin(4 * t), np.cos(4 * t)
    x = np.array([0.1 * (2 * s2 - s4) + 0.6, 0.1 * (2 * c2 - c4) + 0.2])
    v = np.array([0.1 * (4 * c2 - 4 * c4), 0.1 * (-4 * s2 + 4 * s4)])
    a = np.array([0.1 * (-8 * s2 + 16 * s4), 0.1 * (-8 * c2 + 16 * c4)])
    return x, v, a


@dataclass
class Ch1Adaptive(Scenario):
    """A chapter-1 experiment (see the module docstring)."""

    name: str = "ch1-circle-estimation"
    chapter: int = 1
    controller: str = ""  # no baseline controller: the solver asked for runs
    section: str = "1.4.2"
    duration: float = 3 * np.pi
    dt: float = 1e-3
    eps: float = 1e-3  # no network in chapter 1; only used if an RNN is put in the loop
    robot: Robot = field(default_factory=planar4)
    theta_ini: np.ndarray = field(default_factory=lambda: np.array([np.pi / 2, -np.pi / 2, 0.0, 0.0]))
    a_hat0: np.ndarray = field(default_factory=lambda: np.array(NOMINAL_LINK_LENGTHS))
    path: Path = circle
    period: float = np.pi
    k1: float = 50.0
    k2: float = 50.0
    k3: float = 50.0
    gamma: float = 10.0
    K_max: float = 10.0
    lam: float = 40.0
    estimate: bool = True
    repeatability: bool = False
    adaptation: str = "printed"
    damp_theta_dot_j: bool = False
    #: ``K`` of the null-space term: ``None`` for the schedule (1.27); a number for a constant
    #: gain (1.0: (1.25)-(1.26c) as printed, ``theta_ini - theta`` without ``K``).
    K_constant: float | None = None
    #: Chapter 1 has no joint limits (infinite), whatever the arm.
    limits: JointLimits = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.limits = JointLimits.symmetric(self.robot.n, np.inf, np.inf)

    def initial_state(self) -> State:
        """At rest at ``theta_ini`` with the nominal lengths, filters at zero (W_k(0) = 0, y(0) = 0)."""
        n, m, l = self.robot.n, self.robot.m, len(self.robot.parameters)
        x0 = self.robot.compute_position(self.theta_ini)
        return {
            "theta": self.theta_ini.copy(),
            "theta_dot": np.zeros(n),
            "theta_dot_j": np.zeros(n),
            "a_hat": self.a_hat0.copy(),
            "xi": x0,
            "W": np.zeros((m, l)),
        }

    def K(self, t: float) -> float:
        """The null-space weight K(t) of (1.27) (0 without repeatability, ``K_constant`` if set)."""
        if not self.repeatability:
            return 0.0
        return (
            self.K_constant if self.K_constant is not None else compute_repeatability_weight(t, self.period, self.K_max)
        )

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-1 QP whose optimum is (1.26a) at this tick."""
        J_hat = self.robot.compute_estimated_jacobian(state["theta"], state["a_hat"])
        inputs = Ch1Inputs(
            self.robot,
            state["theta"],
            self.theta_ini,
            state["a_hat"],
            J_hat @ state["theta_dot_j"],
            self.K(t),
            t,
            x_nominal=state["theta_dot_j"],
        )
        return build_ch1_qp(inputs, problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """``theta += dt u``; (1.26b) for ``theta_dot_j``; filters (1.4)-(1.6); adaptation (1.26d)."""
        robot, theta, a_hat = self.robot, state["theta"], state["a_hat"]
        x_d, xd_dot, xd_ddot = self.path(t)
        x = robot.compute_position(theta)
        e = x - x_d  # (1.7)
        J_hat = robot.compute_estimated_jacobian(theta, a_hat)
        J_pinv = np.linalg.pinv(J_hat)
        Jdot_u = robot.compute_jacobian_time_variation(theta, u, a_hat) @ u
        k12 = self.k1 + self.k2
        reference = xd_ddot + k12 * xd_dot - self.k1 * self.k2 * e - Jdot_u - self.k3 * e
        damped = state["theta_dot_j"] if self.damp_theta_dot_j else u
        theta_dot_j = state["theta_dot_j"] + dt * (J_pinv @ reference - k12 * damped)  # (1.26b)
        Y = robot.compute_regressor(theta, u)
        y = self.lam * (x - state["xi"])  # filtered task velocity (1.4)-(1.5)
        a_hat_next = a_hat
        if self.estimate:
            delta = J_hat @ u - xd_dot  # (1.14)
            error_terms = self.k1 * Y.T @ (delta + self.k1 * e) + self.k3 * Y.T @ e
            sign = ADAPTATION_SIGNS[self.adaptation]
            rate = sign * error_terms - self.gamma * state["W"].T @ (state["W"] @ a_hat - y)  # (1.26d)
            a_hat_next = a_hat + dt * rate
        return {
            "theta": theta + dt * u,
            "theta_dot": u,
            "theta_dot_j": theta_dot_j,
            "a_hat": a_hat_next,
            "xi": state["xi"] + dt * y,
            "W": state["W"] + dt * self.lam * (Y - state["W"]),  # (1.6)
        }

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tracking error (m), joint drift from theta_ini (rad), length estimate error (m)."""
        x_d, _, _ = self.path(t)
        x = self.robot.compute_position(state["theta"])
        return {
            "tracking_error": float(np.linalg.norm(x - x_d)),
            "joint_drift": float(np.linalg.norm(state["theta"] - self.theta_ini)),
            "parameter_error": float(np.linalg.norm(state["a_hat"] - self.robot.true_parameters)),
        }


#: "-corrected": the filter-only adaptation law, and (1.26b)'s damping on theta_dot_j.
CORRECTED: dict[str, Any] = {"adaptation": "filter-only", "damp_theta_dot_j": True}
CH1_SCENARIOS: dict[str, Callable[..., Ch1Adaptive]] = {
    "ch1-circle-nominal": partial(Ch1Adaptive, name="ch1-circle-nominal", section="1.4.2", estimate=False),
    "ch1-circle-estimation": partial(Ch1Adaptive),
    "ch1-circle-estimation-sign-corrected": partial(
        Ch1Adaptive, name="ch1-circle-estimation-sign-corrected", adaptation="sign-corrected"
    ),
    "ch1-circle-estimation-filter-only": partial(
        Ch1Adaptive, name="ch1-circle-estimation-filter-only", adaptation="filter-only"
    ),
}
_REPEATABILITY: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("ch1-circle-repeatability", "1.4.3", {"repeatability": True}),
    ("ch1-cardioid", "1.4.4", {"path": cardioid, "repeatability": True}),
)
for _name, _section, _fields in _REPEATABILITY:
    CH1_SCENARIOS[_name] = partial(Ch1Adaptive, name=_name, section=_section, **_fields)
    CH1_SCENARIOS[_name + "-corrected"] = partial(
        Ch1Adaptive, name=_name + "-corrected", section=_section, **_fields, **CORRECTED
    )


def sample_random(count: int, rng: np.random.Generator) -> list[QP]:
    """Planar arm away from theta_ini = [pi/2, -pi/2, 0, 0] (Sect. 1.4), nominal lengths, K in [0, 10]."""
    robot, theta_ini = planar4(), np.array([np.pi / 2, -np.pi / 2, 0.0, 0.0])
    problems = []
    for i in range(count):
        inputs = Ch1Inputs(
            robot,
            theta_ini + rng.normal(0.0, 0.3, 4),
            theta_ini,
            np.array(NOMINAL_LINK_LENGTHS),
            rng.normal(0.0, 0.2, 2),
            float(rng.uniform(0.0, 10.0)),
        )
        problems.append(build_ch1_qp(inputs, problem_id=f"ch1-random-{i:02d}", scenario="random"))
    return problems


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch1-error",
        "1.4.2, Fig. 1.3b",
        "tracking error < 1 mm with parameter estimation ((1.26d) as printed)",
        "max error for t > T (m)",
        "< 1e-3",
        ("ch1-circle-estimation",),
        steady("ch1-circle-estimation", "tracking_error", after=np.pi),
        lambda v: v < 1e-3,
        note="(1.26d) as printed makes the length estimates diverge; ch1-error-corrected keeps its filter term only",
    ),
    Claim(
        "ch1-error-corrected",
        "1.4.2, Fig. 1.3b",
        "the same with the filter-only adaptation law",
        "max error for t > T (m)",
        "< 1e-3",
        ("ch1-circle-estimation-filter-only",),
        steady("ch1-circle-estimation-filter-only", "tracking_error", after=np.pi),
        lambda v: v < 1e-3,
    ),
    Claim(
        "ch1-repeat",
        "1.4.3, Fig. 1.4d",
        "||theta - theta_ini|| = 0 at t = T, 2T, ... ((1.26) as printed)",
        "max drift at t = 2T, 3T (rad)",
        "0",
        ("ch1-circle-repeatability",),
        drift_at_periods("ch1-circle-repeatability"),
        lambda v: v < CHECKS["claim_joint_drift"],
        note=(
            "(1.26b) damps the whole theta_dot and so cancels the null-space repeatability term; "
            "ch1-repeat-corrected damps theta_dot_j"
        ),
    ),
    Claim(
        "ch1-repeat-corrected",
        "1.4.3, Fig. 1.4d",
        "the same with theta_dot_j damped and filter-only adaptation",
        "max drift at t = 2T, 3T (rad)",
        "0",
        ("ch1-circle-repeatability-corrected",),
        drift_at_periods("ch1-circle-repeatability-corrected"),
        lambda v: v < CHECKS["claim_joint_drift"],
    ),
)

CHAPTER = Chapter(
    number=1,
    title="repeatable motion with uncertain link lengths (pseudo-inverse, null space, adaptation)",
    builder=build_ch1_qp,
    scenarios=CH1_SCENARIOS,
    sample=sample_random,
    random_count=4,
    harvest=(("ch1-circle-estimation-filter-only", None),),
    loop_network="rnn-generic",
    report_loop="ch1-circle-repeatability-corrected",
    curves=("rnn-generic", "rnn-lvi"),
    claims=CLAIMS,
)
