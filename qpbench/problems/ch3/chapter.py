"""Sect. 3.4: the iiwa presses on the plane z = 0.094 m while tracking points or a circle (chapter 3).

Book parameters (Sect. 3.4.1-3.4.3): theta0 = [0, pi/3, 0, pi/3, 0, pi/3, 0] (on the plane),
|theta| <= 2 rad, |dtheta| <= 2 rad/s, true K_p = 5000, K_d = 20, nominal 4500 and 15,
a_hat(0) = [0.36, 0.4, 0.42, 0.25] m, Gamma1 = diag(5000, 3000), Gamma2 = 100 I, alpha = 8,
eps = 0.002, F_d = 20 N; fixed points P1 = [0.2, -0.6, 0.094] then P2 = [0.2, -0.4, 0.094] at
t = 5 s; circle x_d = [-0.1 + 0.1 cos .5t, -0.6 - 0.1 sin .5t, 0.094]. Orientation held at the
initial one. The environment is the spring-damper (3.4) with the true K_p, K_d, pushing only
when penetrated. Adaptation as printed: (3.11c) ``W' = -Gamma1 eta (F_d - F)`` with
``eta = [n.(x - x_d), n.(x_r' - xd_dot)]`` along the inward normal ``n = -z`` (the direction in which
(3.4) ``F = K_p (x - x_d) + K_d (x' - xd')`` is a pressing force, so that ``F = W^T eta``; with the
outward normal the law climbs away from the true gains) and (3.11d)
``a_hat' = -Gamma2 Y^T (J_hat omega - x_dot)``. Control period (ours): 1 ms.

Discretised at 1 ms, (3.11c) with Gamma1 = diag(5000, 3000) overshoots on the first tick (the
robot starts 0.79 m from P1 and the admittance velocity is F_d / K_d = 1.3 m/s): K_d_hat leaves
for 5e5 and the force never settles. The scenarios therefore project the estimates onto
``K_p in [1000, 20000], K_d in [5, 100]`` (our choice; the standard projection modification of
adaptive control), ``W_bounds``.

Sect. 3.4.2 compares with the pseudo-inverse (JMPI) controller: exact K_p, K_d and lengths (the
nominal network (3.8)), position task only, P1 printed as [0.2, 0.6, 0.094] (3.4.3 prints
[0.2, -0.6, 0.094]; the iiwa is symmetric in y). ``ch3-comparison`` runs the QP with the solver
asked for, ``ch3-comparison-jmpi`` always runs the JMPI baseline (``controller``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import pinocchio as pin

from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.ch3.admittance import Ch3Inputs, build_ch3_qp, compute_admittance_velocity
from qpbench.problems.chapter.claim import (
    Claim,
    final,
    limit_violation,
    metric,
    near,
    settling_time,
)
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.robots import Robot, iiwa
from qpbench.problems.robots.iiwa import NOMINAL_PARAMETERS
from qpbench.qp import QP
from qpbench.tolerances import CHECKS

NORMAL = np.array([0.0, 0.0, 1.0])
PLANE_Z = 0.094


def fixed_points(t: float) -> tuple[np.ndarray, np.ndarray]:
    """P1 until t = 5 s, then P2 (Sect. 3.4.3 (1))."""
    return (np.array([0.2, -0.6, PLANE_Z]) if t < 5.0 else np.array([0.2, -0.4, PLANE_Z])), np.zeros(3)


def comparison_point(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Sect. 3.4.2: ``P1 = [0.2, 0.6, 0.094]`` as printed."""
    return np.array([0.2, 0.6, PLANE_Z]), np.zeros(3)


def rhodonea(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Sect. 3.4.3 (3): ``[0.1 sin .4t cos .2t, 0.15 sin .4t sin .2t - 0.6, 0.094]``."""
    s4, c4, s2, c2 = np.sin(0.4 * t), np.cos(0.4 * t), np.sin(0.2 * t), np.cos(0.2 * t)
    return (
        np.array([0.1 * s4 * c2, 0.15 * s4 * s2 - 0.6, PLANE_Z]),
        np.array([0.04 * c4 * c2 - 0.02 * s4 * s2, 0.06 * c4 * s2 + 0.03 * s4 * c2, 0.0]),
    )


def rhodonea_force(t: float) -> float:
    """Sect. 3.4.3 (3): ``F_d = 20 + 5 sin(0.2 t)`` N."""
    return 20.0 + 5.0 * np.sin(0.2 * t)


def circle(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Sect. 3.4.3 (2): ``[-0.1 + 0.1 cos .5t, -0.6 - 0.1 sin .5t, 0.094]``."""
    return (
        np.array([-0.1 + 0.1 * np.cos(0.5 * t), -0.6 - 0.1 * np.sin(0.5 * t), PLANE_Z]),
        np.array([-0.05 * np.sin(0.5 * t), -0.05 * np.cos(0.5 * t), 0.0]),
    )


@dataclass
class Ch3Admittance(Scenario):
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
    F_d: float | Callable[[float], float] = 20.0
    K_p: float = 5000.0
    K_d: float = 20.0
    K_p0: float = 4500.0
    K_d0: float = 15.0
    a_hat0: np.ndarray = field(default_factory=lambda: NOMINAL_PARAMETERS.copy())
    gamma1: tuple[float, float] = (5000.0, 3000.0)
    gamma2: float = 100.0
    alpha: float = 8.0
    W_bounds: tuple[tuple[float, float], tuple[float, float]] = ((1000.0, 5.0), (20000.0, 100.0))
    adapt: bool = True
    orientation: bool = True
    #: Tangential position feedback gain (1/s); ``None``: (3.9) as printed, isotropic, ``K_p / K_d``.
    k_position: float | None = 8.0
    controller: str = ""  # a solver this scenario always runs (a baseline), or none
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(7, 2.0, 2.0))

    def initial_state(self) -> State:
        """Start posture, nominal estimates (true values without adaptation), no force."""
        W, a_hat = (
            ([self.K_p0, self.K_d0], self.a_hat0) if self.adapt else ([self.K_p, self.K_d], self.robot.true_parameters)
        )
        return {
            "theta": self.theta0.copy(),
            "W": np.array(W, dtype=float),
            "a_hat": np.array(a_hat, dtype=float),
            "F": 0.0,
            "R_d": self.robot.compute_placement(self.theta0).rotation,
        }

    def desired_force(self, t: float) -> float:
        """``F_d(t)`` (N)."""
        return float(self.F_d(t)) if callable(self.F_d) else float(self.F_d)

    def _inputs(self, state: State, t: float) -> Ch3Inputs:
        placement = self.robot.compute_placement(state["theta"])
        x_d, xd_dot = self.path(t)
        return Ch3Inputs(
            self.robot,
            state["theta"],
            state["a_hat"],
            placement.translation,
            placement.rotation,
            x_d,
            xd_dot,
            state["R_d"],
            NORMAL,
            self.desired_force(t),
            state["W"][0],
            state["W"][1],
            self.limits,
            self.alpha,
            orientation=self.orientation,
            t=t,
            k_position=self.k_position if self.k_position is not None else state["W"][0] / state["W"][1],
        )

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-3 QP (3.10) with the current estimates."""
        return build_ch3_qp(self._inputs(state, t), problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """``theta += dt u``; environment force (3.4); adaptation (3.11c) (projected), (3.11d)."""
        W, a_hat = state["W"], state["a_hat"]
        if self.adapt:
            inputs = self._inputs(state, t)
            x_dot = self.robot.compute_jacobian(state["theta"]) @ u
            x_r = compute_admittance_velocity(inputs)[:3]
            inward = -NORMAL  # (3.4) measures x into the surface: F = W^T eta
            eta = np.array([inward @ (inputs.x - inputs.x_d), inward @ (x_r - inputs.xd_dot)])
            W = np.clip(W - dt * np.array(self.gamma1) * eta * (inputs.F_d - state["F"]), *self.W_bounds)
            J_hat = self.robot.compute_estimated_jacobian(state["theta"], a_hat)
            Y = self.robot.compute_regressor(state["theta"], u)
            a_hat = a_hat - dt * self.gamma2 * Y.T @ (J_hat @ u - x_dot)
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
            "force_error": float(abs(state["F"] - self.desired_force(t))),
            "orientation_error": float(np.linalg.norm(pin.log3(state["R_d"] @ placement.rotation.T))),
            "K_p_hat": float(state["W"][0]),
            "K_d_hat": float(state["W"][1]),
        }


CH3_SCENARIOS: dict[str, Callable[..., Ch3Admittance]] = {
    "ch3-fixed-points": Ch3Admittance,
    "ch3-circle": partial(Ch3Admittance, name="ch3-circle", section="3.4.3 (2)", path=circle, duration=15.0),
    "ch3-rhodonea": partial(
        Ch3Admittance, name="ch3-rhodonea", section="3.4.3 (3)", path=rhodonea, F_d=rhodonea_force, duration=30.0
    ),
    "ch3-comparison": partial(
        Ch3Admittance,
        name="ch3-comparison",
        section="3.4.2",
        path=comparison_point,
        duration=3.0,
        adapt=False,
        orientation=False,
    ),
    "ch3-comparison-jmpi": partial(
        Ch3Admittance,
        name="ch3-comparison-jmpi",
        section="3.4.2",
        path=comparison_point,
        duration=3.0,
        adapt=False,
        orientation=False,
        controller="jmpi",
    ),
}


def sample_random(count: int, rng: np.random.Generator) -> list[QP]:
    """iiwa near the Sect. 3.4 contact posture, nominal lengths, K_p/K_d nominal 4500/15."""
    robot = iiwa()
    start = np.array([0.0, np.pi / 3, 0.0, np.pi / 3, 0.0, np.pi / 3, 0.0])
    problems = []
    for i in range(count):
        theta = start + rng.normal(0.0, 0.05, 7)
        placement = robot.compute_placement(theta)
        target = robot.compute_placement(start)
        inputs = Ch3Inputs(
            robot,
            theta,
            NOMINAL_PARAMETERS.copy(),
            placement.translation,
            placement.rotation,
            # near the contact equilibrium K_p (x - x_d) = -F_d n, where the admittance law is slow
            placement.translation + np.array([rng.normal(0.0, 0.01), rng.normal(0.0, 0.01), 20.0 / 4500.0]),
            np.array([rng.normal(0.0, 0.05), rng.normal(0.0, 0.05), 0.0]),
            target.rotation,
            np.array([0.0, 0.0, 1.0]),
            20.0,
            4500.0,
            15.0,
            JointLimits.symmetric(7, np.inf, 2.0),
            8.0,
        )
        problems.append(build_ch3_qp(inputs, problem_id=f"ch3-random-{i:02d}", scenario="random"))
    return problems


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch3-limits",
        "3.4.3 (1), Fig. 3.5",
        "joint angles and velocities never exceed their limits",
        "largest angle or velocity limit violation (rad, rad/s)",
        "0",
        ("ch3-fixed-points",),
        limit_violation("ch3-fixed-points"),
        lambda v: v <= 1e-9,
    ),
    Claim(
        "ch3-settling",
        "3.4.3 (1), Fig. 3.5a",
        "the stabilization time is about 0.5 s (fixed point P1)",
        "time until the tracking error stays < 1 mm, before the switch to P2 at 5 s (s)",
        "~0.5",
        ("ch3-fixed-points",),
        settling_time("ch3-fixed-points", 1e-3, until=5.0),
        lambda v: v <= 1.0,
        note="our start is 0.79 m from P1 (the book says ~0.2 m) and the first ticks are infeasible",
    ),
    Claim(
        "ch3-force",
        "3.4.3 (1), Fig. 3.5",
        "contact force converges to F_d = 20 N with adapting K_p, K_d",
        "force error at the end (N)",
        "0",
        ("ch3-fixed-points",),
        final("ch3-fixed-points", "force_error"),
        lambda v: v <= CHECKS["claim_force_error"],
        note=(
            "with the projected (3.11c) K_p_hat climbs slowly (4500 -> ~4800 in 10 s: its rate is Gamma1 "
            "eta_1^2 with eta_1 = penetration ~4 mm)"
        ),
    ),
    Claim(
        "ch3-jmpi-speed",
        "3.4.2, Fig. 3.4b",
        "the JMPI output is big at the start, ||theta_dot|| about 20 rad/s",
        "peak ||u|| with JMPI (rad/s)",
        "~20",
        ("ch3-comparison-jmpi",),
        metric("ch3-comparison-jmpi", "peak_speed"),
        near(20.0),
        note="our start is 0.79 m from P1 (the book says ~0.2 m), the book's P0 or P1 differs",
    ),
    Claim(
        "ch3-jmpi-limit",
        "3.4.2, Fig. 3.4c",
        "with JMPI theta_6 exceeds its upper bound during 0.2-1 s",
        "largest joint-angle limit violation with JMPI (rad)",
        "> 0",
        ("ch3-comparison-jmpi",),
        metric("ch3-comparison-jmpi", "theta_limit_violation"),
        lambda v: v > 0,
        note="with our start theta_6 stays within 2 rad under JMPI; only the speed limits are broken",
    ),
    Claim(
        "ch3-comparison-limits",
        "3.4.2, Fig. 3.4e-f",
        "the QP controller keeps joint angles and speeds in their limits",
        "largest angle or velocity limit violation (rad, rad/s)",
        "0",
        ("ch3-comparison",),
        limit_violation("ch3-comparison"),
        lambda v: v <= 1e-9,
    ),
)

CHAPTER = Chapter(
    number=3,
    title="admittance control of the contact force (equality constraint)",
    builder=build_ch3_qp,
    scenarios=CH3_SCENARIOS,
    sample=sample_random,
    random_count=6,
    harvest=(("ch3-fixed-points", None),),
    loop_network="rnn-ch3-corrected",
    report_loop="ch3-fixed-points",
    curves=("rnn-ch3-corrected", "rnn-ch3-printed", "rnn-lvi"),
    claims=CLAIMS,
)
