"""The default static suite: closed-loop instances of the book's scenarios plus seeded random states.

Instances are harvested every ``harvest_every`` ticks of the ch. 4 single-obstacle run
(Sect. 4.4.2) and the ch. 2 circle (Sect. 2.4.3), three times from the ch. 1, 3, 5 and 6
closed loops, all driven by a reference solver, and completed with seeded random states of all
six chapters. The suite is deterministic; importing this module registers it as ``default``
(:func:`qpbench.suites.load_suite` builds and caches it).
"""

from __future__ import annotations

import numpy as np

from qpbench.exceptions import ProblemNotFound
from qpbench.progress import progress_bar
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.solvers import get_solver, reference_backends
from qpbench.suites import register_suite
from qpbench.tolerances import PROFILES

from .ch1_repeatability import Ch1Inputs, build_ch1_qp
from .ch2_mvn import Ch2Inputs, build_ch2_qp
from .ch3_admittance import Ch3Inputs, build_ch3_qp
from .ch4_obstacle import Ch4Inputs, build_ch4_qp
from .ch5_compliance import Ch5Inputs, build_ch5_qp
from .ch6_motion_force import Ch6Inputs, build_ch6_qp
from .class_k import SHAPES, ClassK
from .limits import JointLimits
from .obstacles import HalfPlaneObstacle, PointObstacle
from .robots import iiwa, planar4
from .robots.iiwa import NOMINAL_PARAMETERS as iiwa_nominal
from .robots.planar4 import NOMINAL_LINK_LENGTHS
from .scenarios import Ch2Circle, Ch4SingleObstacle, get_scenario
from .simulation import simulate
from .surfaces import PlaneSurface, compute_contact_force

#: Solvers that drive the closed loops that the suite is harvested from, by preference.
LOOP_SOLVERS = ("daqp", "proxqp", "quadprog", "clarabel", "osqp")
SEED = 20261212


def loop_solver_name() -> str:
    """First installed solver of :data:`LOOP_SOLVERS`."""
    installed = reference_backends()
    for name in LOOP_SOLVERS:
        if name in installed:
            return name
    raise ProblemNotFound(f"none of the loop solvers {LOOP_SOLVERS} is installed")


def harvest(scenario, every: int) -> list[QP]:
    """QPs of ``scenario``'s closed loop, one every ``every`` ticks."""
    trajectory = simulate(scenario, get_solver(loop_solver_name()), PROFILES["high"], harvest_every=every)
    return trajectory.harvested


#: Most random instances of each label a chapter keeps; other labels fill the rest.
RANDOM_QUOTAS = {"infeasible": 2, "interior": 2}


def classify_active_set(qp: QP) -> str:
    """``infeasible``, ``rows+bounds``, ``rows``, ``bounds`` or ``interior`` at the reference optimum."""
    x = compute_reference(qp).x
    if x is None:
        return "infeasible"
    bounds = qp.lb is not None and bool(np.isclose(x, qp.lb, atol=1e-8).any() or np.isclose(x, qp.ub, atol=1e-8).any())
    rows = qp.G is not None and bool(np.isclose(qp.G @ x, qp.h, atol=1e-8).any())
    return {(True, True): "rows+bounds", (True, False): "rows", (False, True): "bounds"}.get((rows, bounds), "interior")


def sample_with_quotas(draw, count: int, prefix: str) -> list[QP]:
    """Draw QPs (``draw(i, problem_id)``) until ``count`` are kept under :data:`RANDOM_QUOTAS`.

    Keeps the random part of the suite diverse: at most two infeasible and two interior
    instances per chapter, the rest with active constraints. Deterministic for a seeded ``draw``.
    """
    kept, labels = [], []
    for i in range(50 * count):
        qp = draw(i, f"{prefix}-{len(kept):02d}")
        label = classify_active_set(qp)
        if labels.count(label) < RANDOM_QUOTAS.get(label, count):
            kept.append(qp)
            labels.append(label)
        if len(kept) == count:
            return kept
    raise ProblemNotFound(f"could not sample {count} instances for {prefix} under {RANDOM_QUOTAS}")


def random_ch4(count: int, rng: np.random.Generator) -> list[QP]:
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


def random_ch2(count: int, rng: np.random.Generator) -> list[QP]:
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


#: Chapter 6 contact stiffness: the book's 1000 N/mm (Sect. 6.5.1), and 1000 N/m.
CH6_STIFFNESS = (1e6, 1e3)


def random_ch6(count: int, rng: np.random.Generator) -> list[QP]:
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


def random_ch1(count: int, rng: np.random.Generator) -> list[QP]:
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


def random_ch3(count: int, rng: np.random.Generator) -> list[QP]:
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
            iiwa_nominal.copy(),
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


def random_ch5(count: int, rng: np.random.Generator) -> list[QP]:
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


#: Further closed loops harvested three times each (at t = T/3, 2T/3 and the start).
HARVESTED = ("ch1-circle-estimation-filter-only", "ch3-fixed-points", "ch5-wall", "ch6-fixed-point")


def build_default_suite() -> list[QP]:
    """Build the default suite from scratch (about 35 s, with a progress bar on a terminal)."""
    rng = np.random.default_rng(SEED)  # one stream, drawn from in this order
    parts = [
        lambda: harvest(Ch4SingleObstacle(), every=600),
        lambda: random_ch4(12, rng),
        lambda: harvest(Ch2Circle(), every=500),
        lambda: random_ch2(8, rng),
        lambda: random_ch6(8, rng),
        lambda: random_ch1(4, rng),
        lambda: random_ch3(6, rng),
        lambda: random_ch5(8, rng),
        *[lambda name=name: _harvest_three_times(name) for name in HARVESTED],
    ]
    problems: list[QP] = []
    for part in progress_bar(parts, desc="building suite 'default'", unit="part"):
        problems += part()
    return problems


def _harvest_three_times(name: str) -> list[QP]:
    """The closed loop of scenario ``name`` harvested at its start, T/3 and 2T/3."""
    scenario = get_scenario(name)
    return harvest(scenario, every=int(round(scenario.duration / scenario.dt / 3)))


register_suite("default", build_default_suite)
