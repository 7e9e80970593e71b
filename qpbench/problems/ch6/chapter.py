"""Sect. 6.5: the planar arm presses on a surface while tracking a path (chapter 6).

Book parameters (Sect. 6.5.1): k_f = 1000 N/mm, alpha = beta = 10, k = 8,
eps = 0.005, |theta| <= 2 rad, |dtheta| <= 2 rad/s, |tau| <= 10 N m; control period 10 ms
(Sect. 6.6, Q6). The plant integrates the joint angles and measures the contact force of a
penetration-only spring (damping 0) on the surface; the torque is ``tau = J^T F`` (6.8).
Choices where the book is silent or inconsistent, kept here:

- stiffness: k_f = 1000 N/m. As printed (1000 N/mm = 1e6 N/m) the fixed point never settles
  in contact (the end effector hovers 0.16 mm above the surface, 10 N force error, with 10 ms or
  1 ms ticks); with 1000 N/m the book's steady torques come out (3.7 / 4.3 N m). The printed
  value runs as ``ch6-fixed-point-kf-as-printed``;
- force sign: the fixed-point case writes ``F_d = [0, -10]`` (pressing on y = 0, the sign
  convention of (6.3)); the line case's ``F_d = [0, 20 - 2 cos 0.5t]`` is taken as pressing too,
  ``[0, -(20 - 2 cos 0.5t)]``;
- the arc case gives no path speed: ``x_d`` sweeps the quarter arc below its start,
  angle ``-pi/4 (1 - cos 0.5 t)`` about the centre;
- "without optimization" drops ``H^T J^T F_d`` (Sect. 6.5.2); the QP then has a set of optima
  and the solver in the loop picks one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.surfaces import ArcSurface, PlaneSurface, compute_contact_force
from qpbench.problems.ch6.motion_force import Ch6Inputs, build_ch6_qp
from qpbench.problems.chapter.claim import (
    Claim,
    metric,
    near,
    reduction,
    steady_torque,
)
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.robots import Robot, planar4
from qpbench.qp import QP

Signal = Callable[[float], tuple[np.ndarray, np.ndarray]]

START = np.array([1.57, -1.26, -0.52, -0.52])


def _constant(value: Sequence[float]) -> Signal:
    return lambda t: (np.asarray(value, dtype=float), np.zeros(len(value)))


def _line_path(t: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([0.25 + 0.1 * np.cos(0.5 * t), 0.0]), np.array([-0.05 * np.sin(0.5 * t), 0.0])


def _line_force(t: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([0.0, -(20.0 - 2.0 * np.cos(0.5 * t))]), np.array([0.0, -np.sin(0.5 * t)])


ARC = ArcSurface(np.array([0.3, 0.3]), 0.2)


def _arc_path(t: float) -> tuple[np.ndarray, np.ndarray]:
    phi = -np.pi / 4 * (1.0 - np.cos(0.5 * t))
    phi_dot = -np.pi / 8 * np.sin(0.5 * t)
    direction = np.array([np.cos(phi), np.sin(phi)])
    return ARC.centre + ARC.radius * direction, ARC.radius * phi_dot * np.array([-np.sin(phi), np.cos(phi)])


def _arc_force(t: float) -> tuple[np.ndarray, np.ndarray]:
    x_d, xd_dot = _arc_path(t)
    normal = (x_d - ARC.centre) / ARC.radius
    return -10.0 * normal, -10.0 * xd_dot / ARC.radius  # 10 N pressing along the radius


@dataclass
class Ch6MotionForce(Scenario):
    """A chapter-6 experiment: path ``x_d(t)``, force ``F_d(t)``, surface, start, with or without
    the torque-rate objective (see the module docstring for the book's parameters)."""

    name: str = "ch6-fixed-point"
    chapter: int = 6
    controller: str = ""  # no baseline controller: the solver asked for runs
    section: str = "6.5.3 (1)"
    duration: float = 10.0
    dt: float = 0.01
    eps: float = 0.005
    robot: Robot = field(default_factory=planar4)
    theta0: np.ndarray = field(default_factory=lambda: START.copy())
    surface: PlaneSurface | ArcSurface = field(default_factory=PlaneSurface)
    path: Signal = field(default_factory=lambda: _constant([0.3, 0.0]))
    force: Signal = field(default_factory=lambda: _constant([0.0, -10.0]))
    k_f: float = 1e3
    k: float = 8.0
    alpha: float = 10.0
    beta: float = 10.0
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(4, 2.0, 2.0))
    tau_max: float = 10.0
    torque_objective: bool = True

    def initial_state(self) -> State:
        """Joint angles at t = 0, no contact force."""
        return {"theta": np.asarray(self.theta0, dtype=float).copy(), "F": np.zeros(2)}

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-6 QP (6.20) at ``state``."""
        x_d, xd_dot = self.path(t)
        F_d, Fd_dot = self.force(t)
        tau = np.full(self.robot.n, self.tau_max)
        inputs = Ch6Inputs(
            self.robot,
            state["theta"],
            x_d,
            xd_dot,
            state["F"],
            F_d,
            Fd_dot,
            self.surface.frame(x_d),
            self.k_f,
            self.k,
            self.alpha,
            self.beta,
            self.limits,
            -tau,
            tau,
            self.torque_objective,
            t,
        )
        return build_ch6_qp(inputs, problem_id=problem_id, scenario=self.name)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """``theta += dt u``; the contact force of the new pose (spring on the penetration)."""
        theta = state["theta"] + dt * u
        x = self.robot.compute_position(theta)
        x_dot = self.robot.compute_jacobian(theta) @ u
        return {"theta": theta, "F": compute_contact_force(self.surface, x, x_dot, self.k_f)}

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tangential tracking error (m), force error (N), ``||tau||^2`` (N^2 m^2), ``max |tau_i|`` (N m),
        penetration (m)."""
        x_d, _ = self.path(t)
        F_d, _ = self.force(t)
        x = self.robot.compute_position(state["theta"])
        tangent = self.surface.frame(x_d)[0]
        tau = self.robot.compute_jacobian(state["theta"]).T @ state["F"]
        return {
            "tracking_error": float(abs(tangent @ (x - x_d))),
            "force_error": float(np.linalg.norm(state["F"] - F_d)),
            "torque_norm_sq": float(tau @ tau),
            "torque_max_abs": float(np.max(np.abs(tau))),
            "depth": self.surface.depth(x),
        }


def _variant(name: str, section: str, **fields) -> Callable[..., Ch6MotionForce]:
    return partial(Ch6MotionForce, name=name, section=section, **fields)


#: Sect. 6.5.2-6.5.3 and Fig. 6.8, each with and without the torque-rate objective.
CH6_SCENARIOS: dict[str, Callable[..., Ch6MotionForce]] = {}
for _optimised, _suffix in ((True, ""), (False, "-without-optimization")):
    for _name, _section, _fields in (
        ("ch6-fixed-point", "6.5.3 (1)", {}),
        ("ch6-line", "6.5.3 (2)", {"path": _line_path, "force": _line_force, "duration": 20.0}),
        (
            "ch6-arc",
            "6.5.3 (3)",
            {
                "surface": ARC,
                "path": _arc_path,
                "force": _arc_force,
                "theta0": np.array([1.5708, -0.9851, -1.1714, 0.0]),
                "duration": 20.0,
            },
        ),
        ("ch6-on-target", "6.5.3 (4)", {"theta0": np.array([1.8850, -1.8850, -1.2566, 0.0])}),
    ):
        CH6_SCENARIOS[_name + _suffix] = _variant(_name + _suffix, _section, torque_objective=_optimised, **_fields)
CH6_SCENARIOS["ch6-fixed-point-kf-as-printed"] = _variant("ch6-fixed-point-kf-as-printed", "6.5.3 (1)", k_f=1e6)
for _letter, _theta in zip(
    "abcdef",
    (
        [0.9, -0.75, -1.5, -1.6],
        [1.8, -0.3, -1.6, 0.6],
        [1.9, -1.5, -1.6, -0.6],
        [0.5, -0.5, -1.6, -0.6],
        [0.7, -0.3, -2.0, 0.2],
        [0.3, -1.5, -1.6, -0.6],
    ),
):
    CH6_SCENARIOS[f"ch6-fig6.8{_letter}"] = _variant(
        f"ch6-fig6.8{_letter}", "6.5.3 (4), Fig. 6.8", theta0=np.array(_theta)
    )


#: Chapter 6 contact stiffness: the book's 1000 N/mm (Sect. 6.5.1), and 1000 N/m.
CH6_STIFFNESS = (1e6, 1e3)


def sample_random(count: int, rng: np.random.Generator) -> list[QP]:
    """Planar arm near the surface y = 0 (Sect. 6.5 settings), half with each contact stiffness.

    The end effector sits within a few mm of the desired point on the surface, with or without
    the torque-rate objective; these instances carry chapter 6's traps (dependent equality
    rows, PSD-only P, stiff rows at the book's stiffness).
    """
    robot = planar4()
    start = np.array([1.8850, -1.8850, -1.2566, 0.0])  # Sect. 6.5.3 (4): on x_d = [0.3, 0]
    limits = JointLimits.symmetric(robot.n, 2.0, 2.0)
    problems = []
    for i in range(count):
        theta = start + rng.normal(0.0, 0.01, robot.n)
        x = robot.compute_position(theta)
        k_f = CH6_STIFFNESS[i % 2]
        F = compute_contact_force(PlaneSurface(), x, np.zeros(2), k_f)
        inputs = Ch6Inputs(
            robot,
            theta,
            np.array([0.3 + rng.normal(0.0, 0.005), 0.0]),
            np.array([rng.normal(0.0, 0.05), 0.0]),
            F,
            np.array([0.0, -10.0 - rng.uniform(0.0, 10.0)]),
            np.zeros(2),
            PlaneSurface().frame(x),
            k_f,
            8.0,
            10.0,
            10.0,
            limits,
            -10 * np.ones(robot.n),
            10 * np.ones(robot.n),
            torque_objective=i % 4 < 2,
        )
        problems.append(build_ch6_qp(inputs, problem_id=f"ch6-random-{i:02d}", scenario="random"))
    return problems


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch6-line-jtau",
        "6.5.3 (2), Fig. 6.5d",
        "J_tau drops 16.2 % (142 -> 119) on the line",
        "J_tau reduction (fraction)",
        "0.162",
        ("ch6-line", "ch6-line-without-optimization"),
        reduction(metric("ch6-line", "J_tau"), metric("ch6-line-without-optimization", "J_tau")),
        near(0.162),
        note=(
            "without the torque objective the QP's optimum is a set and the solver picks one, so the "
            "baseline (and the reduction) depends on the solver"
        ),
    ),
    Claim(
        "ch6-line-jtau-values",
        "6.5.3 (2), Fig. 6.5d",
        "J_tau = 119 with the torque objective (142 without)",
        "J_tau with optimization (N^2 m^2 s)",
        "119",
        ("ch6-line",),
        metric("ch6-line", "J_tau"),
        near(119.0),
        note=(
            "J_tau scales with the squared force and the duration; the text fixes neither (20 - 2 cos 0.5t N"
            " over 20 s gives ~7x the book's values)"
        ),
    ),
    Claim(
        "ch6-line-jtau-baseline",
        "6.5.3 (2), Fig. 6.5d",
        "J_tau = 142 without the torque objective",
        "J_tau without optimization (N^2 m^2 s)",
        "142",
        ("ch6-line-without-optimization",),
        metric("ch6-line-without-optimization", "J_tau"),
        near(142.0),
        note="as ch6-line-jtau-values",
    ),
    Claim(
        "ch6-arc-jtau",
        "6.5.3 (3), Fig. 6.6e",
        "J_tau drops 17.6 % (88.1 -> 72.6) on the arc",
        "J_tau reduction (fraction)",
        "0.176",
        ("ch6-arc", "ch6-arc-without-optimization"),
        reduction(metric("ch6-arc", "J_tau"), metric("ch6-arc-without-optimization", "J_tau")),
        near(0.176),
        note="the arc's path speed is ours (the book gives none); many ticks are infeasible on the arc",
    ),
    Claim(
        "ch6-fixed-point-torque",
        "6.5.3 (1), Fig. 6.4d",
        "steady ||tau|| 4.3 -> 3.7 at the fixed point",
        "steady ||tau|| with optimization (N m)",
        "3.7",
        ("ch6-fixed-point",),
        steady_torque("ch6-fixed-point"),
        near(3.7),
    ),
    Claim(
        "ch6-fixed-point-torque-baseline",
        "6.5.3 (1), Fig. 6.4d",
        "steady ||tau|| 4.3 without optimization",
        "steady ||tau|| without optimization (N m)",
        "4.3",
        ("ch6-fixed-point-without-optimization",),
        steady_torque("ch6-fixed-point-without-optimization"),
        near(4.3),
    ),
)

CHAPTER = Chapter(
    number=6,
    title="motion-force control with the torque-rate objective",
    builder=build_ch6_qp,
    scenarios=CH6_SCENARIOS,
    sample=sample_random,
    random_count=8,
    harvest=(("ch6-fixed-point", None),),
    loop_network="rnn-lvi-equilibrated",
    report_loop="ch6-fixed-point",
    curves=("rnn-generic-equilibrated", "rnn-lvi-equilibrated"),
    claims=CLAIMS,
)
