"""Chapter 2 and 4 QPs: matrices against CVXPY models written from the book's equations."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.class_k import SHAPES, ClassK
from qpbench.problems.blocks.limits import JointLimits, compute_escape_velocity_box
from qpbench.problems.blocks.obstacles import PointObstacle
from qpbench.problems.book import Ch2Circle, Ch4SingleObstacle
from qpbench.problems.ch2.mvn import build_ch2_cvxpy, build_ch2_qp
from qpbench.problems.ch4.obstacle import build_ch4_cvxpy, build_ch4_qp
from qpbench.reference import compute_reference
from qpbench.tolerances import CHECKS

RNG = np.random.default_rng(11)


def _cvxpy_optimum(problem: cp.Problem, variable: cp.Variable) -> np.ndarray:
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    assert problem.status == cp.OPTIMAL, problem.status
    return variable.value


def _ch4_inputs(trajectory, t: float, **changes):
    scenario = Ch4SingleObstacle()
    tick = int(np.searchsorted(trajectory.t, t))
    inputs = scenario.inputs({"theta": trajectory.theta[tick]}, trajectory.t[tick])
    return type(inputs)(**{**inputs.__dict__, **changes})


CH4_CASES = {  # (time on the Sect. 4.4.2 run, changes to its inputs)
    "start": (0.0, {}),
    "row-active": (3.0, {}),
    "moving-obstacle": (3.0, {"obstacles": (PointObstacle(np.array([-0.1, 0.2]), np.array([0.02, -0.01])),)}),
    "two-obstacles": (8.0, {"obstacles": (PointObstacle(np.array([-0.1, 0.2])), PointObstacle(np.array([0.55, 0.2])))}),
    **{kind: (4.0, {"g": ClassK(kind, 200.0)}) for kind in sorted(SHAPES)},
}


@pytest.mark.parametrize("case", sorted(CH4_CASES))
def test_ch4_matrix_qp_equals_book_cvxpy_model(case, ch4_trajectory):
    t, changes = CH4_CASES[case]
    inputs = _ch4_inputs(ch4_trajectory, t, **changes)
    qp = build_ch4_qp(inputs)
    reference = compute_reference(qp)
    assert reference.certified, reference.status
    x_cvxpy = _cvxpy_optimum(*build_ch4_cvxpy(inputs))
    assert np.max(np.abs(x_cvxpy - reference.x)) < CHECKS["cvxpy_vs_matrix"]


def test_ch4_obstacle_row_binds_while_the_arm_passes_the_obstacle(ch4_trajectory):
    start = build_ch4_qp(_ch4_inputs(ch4_trajectory, 0.0))
    assert start.block("obstacle").size == 7  # 7 key points x 1 obstacle
    during = build_ch4_qp(_ch4_inputs(ch4_trajectory, 3.0))
    x = compute_reference(during).x
    assert np.isclose(during.G[0] @ x, during.h[0], atol=1e-8)  # the A1 row binds (Fig. 4.3d)


def test_ch2_matrix_qp_equals_book_cvxpy_model():
    scenario = Ch2Circle()
    for t in (0.5, 2.0, 5.0):
        theta = scenario.theta0 + RNG.normal(0, 0.3, 6)
        inputs = scenario.inputs({"theta": theta, "a_hat": scenario.a_hat0 + RNG.normal(0, 0.02, 6)}, t)
        inputs = type(inputs)(**{**inputs.__dict__, "x_d": inputs.x + RNG.normal(0, 0.02, 3)})
        qp = build_ch2_qp(inputs)
        reference = compute_reference(qp)
        x_cvxpy = _cvxpy_optimum(*build_ch2_cvxpy(inputs))
        assert np.max(np.abs(x_cvxpy - reference.x)) < CHECKS["cvxpy_vs_matrix"]
        assert qp.metadata.chapter == 2 and "(2.10b)" in [b.equation for b in qp.blocks]


def test_escape_velocity_box():
    limits = JointLimits.symmetric(2, 3.0, 1.0)
    lb, ub = compute_escape_velocity_box(np.array([2.95, 0.0]), limits, alpha=8.0)
    assert np.allclose(lb, [-1.0, -1.0]) and np.allclose(ub, [8.0 * 0.05, 1.0])
    with pytest.raises(ModelError, match="alpha"):
        compute_escape_velocity_box(np.zeros(2), limits, alpha=0.0)


def test_obstacle_row_keeps_distance_dynamics():
    """Along a row's boundary, d|A O|/dt = -sgn(D) g(|D|) (4.5): check by a small step."""
    scenario = Ch4SingleObstacle()
    inputs = scenario.inputs(scenario.initial_state(), 0.0)
    qp = build_ch4_qp(inputs)
    row = 0  # A1 and the obstacle
    x = np.linalg.lstsq(qp.G[[row]], qp.h[[row]], rcond=None)[0]  # on the boundary
    h = 1e-7
    A_now = inputs.robot.compute_key_points(inputs.theta)[0][0]
    A_next = inputs.robot.compute_key_points(inputs.theta + h * x)[0][0]
    O = inputs.obstacles[0].position
    rate = (np.linalg.norm(A_next - O) - np.linalg.norm(A_now - O)) / h
    D = np.linalg.norm(A_now - O) - inputs.d
    assert rate == pytest.approx(-inputs.g.signed(D), rel=1e-5)


def test_class_k_rejects_unknown_kind():
    with pytest.raises(ModelError, match="unknown"):
        ClassK("cubic", 1.0)


def test_polygon_path_runs_its_edges_at_constant_speed_and_closes():
    from qpbench.problems.blocks.paths import PolygonPath

    corners = np.array([[0.3, 0.4, 0.4], [0.4, 0.3, 0.4], [0.3, 0.2, 0.2], [0.2, 0.3, 0.3]])
    path = PolygonPath(corners, 12.56)
    perimeter = np.sum(np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1))
    times = np.linspace(0.0, 12.56, 2001)
    points = np.array([path(t)[0] for t in times])
    assert np.allclose(points[0], corners[0]) and np.allclose(points[-1], corners[0])
    assert np.allclose([np.linalg.norm(path(t)[1]) for t in times], perimeter / 12.56)
    finite_difference = np.diff(points, axis=0) / np.diff(times)[:, None]
    mismatch = np.linalg.norm(finite_difference - np.array([path(t)[1] for t in times[:-1]]), axis=1)
    assert np.sum(mismatch > 1e-9) <= len(corners)  # only the steps across a corner


def test_escape_velocity_box_beyond_a_limit_returns_at_full_speed():
    from qpbench.problems.blocks.limits import JointLimits, compute_escape_velocity_box

    limits = JointLimits.symmetric(3, 2.0, 1.0)
    lb, ub = compute_escape_velocity_box(np.array([0.0, 2.5, -3.0]), limits, alpha=8.0)
    assert np.allclose(lb, [-1.0, -1.0, 1.0]) and np.allclose(ub, [1.0, -1.0, 1.0])
