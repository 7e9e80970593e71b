"""Sect. 4.4.2-4.4.5: the planar arm tracks a circle past point obstacles (chapter 4)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from qpbench.problems.blocks.class_k import SHAPES, ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.obstacles import PointObstacle, measure_distances
from qpbench.problems.blocks.paths import CirclePath
from qpbench.problems.ch4.arms import STARTS, ArmStart, arm_fields
from qpbench.problems.ch4.batch import Ch4BatchTick
from qpbench.problems.ch4.obstacle import Ch4Inputs, build_ch4_qp
from qpbench.problems.ch4.tick import Ch4TickEngine
from qpbench.problems.chapter.claim import (
    Claim,
    metric,
    near,
)
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.chapter.sampling import sample_with_quotas
from qpbench.problems.loop.scenario import Scenario, State
from qpbench.problems.robots import Robot, planar4
from qpbench.qp import QP
from qpbench.tolerances import CHECKS

#: The methods the compiled tick reproduces: a subclass that overrides one runs the plain loop.
OWN_TICK = ("build_qp", "measure", "advance", "inputs")


@dataclass
class Ch4SingleObstacle(Scenario):
    """Sect. 4.4.2: planar arm, obstacle at [-0.1, 0.2] m, circle centre [0.4, 0.4] m, r = 0.1 m.

    Book parameters: eps = 0.001 (RNN time constant), alpha = 8, k = 8, |theta| <= 3 rad,
    |dtheta| <= 1 rad/s, d = 0.1 m, g = 200 |D|, theta0 = [pi/2, -pi/3, -pi/4, 0].
    ``dt`` (control period) is ours: 1 ms, so that ``K_1 dt = 0.2`` keeps the distance
    dynamics ``D' = -200 D`` well resolved.
    """

    name: str = "ch4-single-obstacle"
    chapter: int = 4
    controller: str = ""  # no baseline controller: the solver asked for runs
    section: str = "4.4.2"
    duration: float = 15.0
    dt: float = 1e-3
    eps: float = 1e-3
    robot: Robot = field(default_factory=planar4)
    theta0: np.ndarray = field(default_factory=lambda: np.array([np.pi / 2, -np.pi / 3, -np.pi / 4, 0.0]))
    path: CirclePath = field(default_factory=lambda: CirclePath(np.array([0.4, 0.4]), 0.1, 0.5, np.eye(2)))
    obstacles: tuple[PointObstacle, ...] = (PointObstacle(np.array([-0.1, 0.2])),)
    k: float = 8.0
    alpha: float = 8.0
    limits: JointLimits = field(default_factory=lambda: JointLimits.symmetric(4, 3.0, 1.0))
    d: float = 0.1
    g: ClassK = ClassK("linear", 200.0)
    rows: int | None = None  # ours: the nearest (key point, obstacle) pairs only (scaling suite)

    def initial_state(self) -> State:
        """Joint angles at t = 0."""
        return {"theta": self.theta0.copy()}

    def inputs(self, state: State, t: float) -> Ch4Inputs:
        """Chapter-4 QP inputs at ``state`` and time ``t``."""
        x_d, xd_dot = self.path(t)
        return Ch4Inputs(
            self.robot,
            state["theta"],
            x_d,
            xd_dot,
            self.k,
            self.limits,
            self.alpha,
            self.obstacles,
            self.d,
            self.g,
            t,
            self.rows,
        )

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The chapter-4 QP (4.11) at ``state``."""
        return build_ch4_qp(self.inputs(state, t), problem_id=problem_id, scenario=self.name)

    def tick_engine(self, ticks: int) -> Ch4TickEngine | None:
        """The compiled tick of (4.11) and of :meth:`measure` for an episode of ``ticks`` ticks, or
        None where it would not reproduce them: a subclass with a QP, measures or plant of its own
        (the full-pose tasks), and what :meth:`Ch4TickEngine.for_scenario` turns down."""
        kind = type(self)
        own = all(
            getattr(kind, f) is getattr(Ch4SingleObstacle, f) for f in ("build_qp", "measure", "advance", "inputs")
        )
        return Ch4TickEngine.for_scenario(self, ticks) if own else None

    def batch_ticks(self, episodes: Sequence[Scenario], ticks: int) -> Ch4BatchTick | None:
        """The compiled ticks of ``episodes`` together (:meth:`Ch4BatchTick.for_scenarios`), or None."""
        return Ch4BatchTick.for_scenarios(episodes, ticks)

    def advance(self, state: State, u: np.ndarray, t: float, dt: float) -> State:
        """Kinematic plant: ``theta += dt u``."""
        return {"theta": state["theta"] + dt * u}

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Tracking error (m) and the key points' distances to the nearest obstacle (m), smallest first."""
        x_d, _ = self.path(t)
        x = self.robot.compute_position(state["theta"])
        return {
            "tracking_error": float(np.linalg.norm(x_d - x)),
            **measure_distances(self.robot, state["theta"], self.obstacles),
        }


def _variant(name: str, section: str, **fields) -> Callable[..., Ch4SingleObstacle]:
    return partial(Ch4SingleObstacle, name=name, section=section, **fields)


def _arm(start: ArmStart) -> Callable[..., Ch4SingleObstacle]:
    """The scenario of a URDF arm (:mod:`~qpbench.problems.ch4.arms`), its URDF read when it is made."""
    return lambda **fields: Ch4SingleObstacle(**{**arm_fields(start), **fields})


#: Sect. 4.4.3-4.4.5. The class-K comparison's common gain K is not given: K = 200, as in
#: Sect. 4.4.2. The rectangle case gives no path or start: those of Sect. 4.4.2. The two-obstacle
#: start, printed "[1.5, -1 -1, 0]" and read [1.5, -1, -1, 0], puts A1 0.093 m from O1, inside
#: d = 0.1: every tick is then infeasible for a reference solver.
CH4_SCENARIOS: dict[str, Callable[..., Ch4SingleObstacle]] = {
    "ch4-single-obstacle": Ch4SingleObstacle,
    **{
        f"ch4-classk-{kind}": _variant(f"ch4-classk-{kind}", "4.4.3", g=ClassK(kind, 200.0))
        for kind in ("quadratic", "linear", "tanh5", "tanh10")
    },
    "ch4-two-obstacles": _variant(
        "ch4-two-obstacles",
        "4.4.4",
        duration=20.0,
        obstacles=(PointObstacle(np.array([0.1, 0.25])), PointObstacle(np.array([0.0, 0.4]))),
        path=CirclePath(np.array([0.45, 0.4]), 0.1, 0.5, np.eye(2)),
        theta0=np.array([1.5, -1.0, -1.0, 0.0]),
        g=ClassK("sigmoid", 200.0),
    ),
    "ch4-rectangle": _variant(
        "ch4-rectangle",
        "4.4.5",
        obstacles=tuple(PointObstacle(np.array([x, 0.55])) for x in (0.05, 0.15, 0.25, 0.35)),
    ),
    **{f"ch4-{name}-circle": _arm(start) for name, start in STARTS.items()},  # ours: the arms Pink drives
}


def sample_random(count: int, rng: np.random.Generator) -> list[QP]:
    """Random planar-arm states with one or two obstacle points near a random key point."""
    scenario = Ch4SingleObstacle()
    robot, kinds = scenario.robot, sorted(SHAPES)

    def draw(i: int, problem_id: str) -> QP:
        theta = rng.uniform(-2.9, 2.9, robot.n)
        x = robot.compute_position(theta)
        key_points, _ = robot.compute_key_points(theta)
        obstacles = []
        for _ in range(1 + i % 2):
            direction = rng.normal(size=2)
            A = key_points[rng.integers(len(key_points))]
            position = A + rng.uniform(0.1, 0.15) * direction / np.linalg.norm(direction)
            velocity = rng.normal(0.0, 0.05, 2) if i % 3 == 0 else None
            obstacles.append(PointObstacle(position, velocity))
        inputs = Ch4Inputs(
            robot,
            theta,
            x + rng.normal(0.0, rng.uniform(0.005, 0.08), 2),
            rng.normal(0.0, 0.05, 2),
            scenario.k,
            scenario.limits,
            scenario.alpha,
            tuple(obstacles),
            scenario.d,
            ClassK(kinds[i % len(kinds)], 200.0),
        )
        return build_ch4_qp(inputs, problem_id=problem_id, scenario="random")

    return sample_with_quotas(draw, count, "ch4-random")


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch4-steady-error",
        "4.4.2, Fig. 4.3c",
        "steady tracking error < 1e-4 m",
        "max error for t > 5 s (m)",
        "< 1e-4",
        ("ch4-single-obstacle",),
        metric("ch4-single-obstacle", "steady_tracking_error_max"),
        lambda v: v < CHECKS["ch4_steady_tracking_error"],
    ),
    Claim(
        "ch4-distance",
        "4.4.2, Fig. 4.3d",
        "||A1 O1|| held at d = 0.1 m",
        "min key-point distance (m)",
        "0.1",
        ("ch4-single-obstacle",),
        metric("ch4-single-obstacle", "min_obstacle_distance"),
        lambda v: v >= 0.1 - CHECKS["ch4_rnn_distance_dip"],
    ),
    Claim(
        "ch4-classk-distance",
        "4.4.3, Fig. 4.4b",
        "with the same gain K the minimum distance is about 0.08 m",
        "min key-point distance, g = K|D|^2 (m)",
        "0.08",
        ("ch4-classk-quadratic",),
        metric("ch4-classk-quadratic", "min_obstacle_distance"),
        near(0.08),
        note="a reference solver holds d exactly; the book's dip to 0.08 m is its network's lag",
    ),
)

CHAPTER = Chapter(
    number=4,
    title="obstacle avoidance by key-point distance inequalities with a class-K function",
    builder=build_ch4_qp,
    scenarios=CH4_SCENARIOS,
    sample=sample_random,
    random_count=12,
    harvest=(("ch4-single-obstacle", 600),),
    loop_network="rnn-ch4-printed",
    report_loop="ch4-single-obstacle",
    curves=("rnn-ch4-printed", "rnn-ch4-424-printed", "rnn-lvi"),
    claims=CLAIMS,
)
