"""Chapter 6 motion-force QP: H from Pinocchio, the known traps, the networks on it."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.certificate import compute_certificate
from qpbench.diagnostics import compute_diagnostics
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.surfaces import ArcSurface, PlaneSurface, compute_contact_force
from qpbench.problems.ch6.motion_force import Ch6Inputs, build_ch6_qp, compute_task_matrix, compute_torque_gradient
from qpbench.problems.robots import planar4
from qpbench.reference import compute_reference
from qpbench.result import SolveStatus
from qpbench.rnn import Budget, RNNSolver
from qpbench.solvers import get_solver
from qpbench.tolerances import CHECKS, PROFILES

#: Sect. 6.5.3 (4): the end effector starts on the fixed point x_d = [0.3, 0] (nudged off it).
THETA = np.array([1.8850, -1.8850, -1.2566, 0.0]) + 0.01


def _inputs(torque_objective: bool = True, k_f: float = 1e3) -> Ch6Inputs:
    return Ch6Inputs(
        planar4(),
        THETA,
        np.array([0.3, 0.0]),
        np.zeros(2),
        np.zeros(2),
        np.array([0.0, -10.0]),
        np.zeros(2),
        PlaneSurface().frame(np.zeros(2)),
        k_f,
        8.0,
        10.0,
        10.0,
        JointLimits.symmetric(4, 2.0, 2.0),
        -10 * np.ones(4),
        10 * np.ones(4),
        torque_objective,
    )


def test_torque_gradient_matches_finite_differences():
    robot, F_d = planar4(), np.array([0.3, -10.0])
    H = compute_torque_gradient(robot, THETA, F_d)
    h = 1e-6
    for i in range(4):
        step = np.zeros(4)
        step[i] = h
        fd = (robot.compute_jacobian(THETA + step).T @ F_d - robot.compute_jacobian(THETA - step).T @ F_d) / (2 * h)
        assert np.max(np.abs(H[:, i] - fd)) < CHECKS["jacobian_fd"] * 10


def test_task_matrix_separates_force_and_motion():
    A = compute_task_matrix(PlaneSurface().frame(np.zeros(2)), 1e3)
    assert np.allclose(A, [[0, 0], [0, 1e3], [1, 0], [0, 0]])  # 4 rows, rank 2: the (6.20b) trap


def test_known_traps_are_diagnosed():
    diagnostics = compute_diagnostics(build_ch6_qp(_inputs()))
    assert diagnostics.A_rows == 4 and diagnostics.A_rank == 2
    assert not diagnostics.P_pd
    assert any("dependent equalities" in w for w in diagnostics.warnings)


def test_with_torque_objective_the_optimum_is_unique_and_solvers_agree():
    qp = build_ch6_qp(_inputs())
    reference = compute_reference(qp)
    assert reference.certified
    for name in ("daqp", "osqp", "clarabel", "piqp"):
        result = get_solver(name).solve(qp, PROFILES["high"])
        assert result.found, (name, result.reason)
        assert np.max(np.abs(result.x - reference.x)) < 1e-6
    assert get_solver("quadprog").solve(qp, PROFILES["mid"]).status is SolveStatus.UNSUPPORTED  # P only PSD


def test_without_torque_objective_optima_form_a_set():
    """Sect. 6.5.2 drops H^T J^T F_d: the objective is then zero on the whole feasible set."""
    qp = build_ch6_qp(_inputs(torque_objective=False))
    answers, objectives = [], []
    for name in ("daqp", "osqp", "proxqp", "clarabel"):
        result = get_solver(name).solve(qp, PROFILES["high"])
        cert = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
        assert cert.primal_residual < 1e-6
        answers.append(result.x)
        objectives.append(cert.objective)
    # On the feasible set A J x = r_r the objective ||AJx||^2 - 2 r_r^T AJ x is the constant -||r_r||^2.
    assert max(objectives) - min(objectives) <= 1e-6 * max(1.0, abs(objectives[0]))
    spread = max(np.max(np.abs(a - answers[0])) for a in answers)
    assert spread > 1e-2  # different solvers pick different optima


def test_network_is_stiff_explicit_euler_spends_its_budget_lsoda_converges():
    qp = build_ch6_qp(_inputs())
    reference = compute_reference(qp)
    euler = RNNSolver("rnn-ch6-corrected", budget=Budget(max_steps=20_000)).solve(qp, PROFILES["mid"])
    assert euler.status is SolveStatus.MAX_ITER and euler.extras["tau"] < 1e-4
    lsoda = RNNSolver("rnn-generic", method="lsoda", budget=Budget(max_time_eps=2e3)).solve(qp, PROFILES["mid"])
    assert lsoda.status is SolveStatus.SOLVED, lsoda.reason
    assert np.max(np.abs(lsoda.x - reference.x)) < 1e-4


@pytest.mark.parametrize("surface", [PlaneSurface(), ArcSurface(np.array([0.3, 0.3]), 0.2)])
def test_contact_force_pushes_only_when_penetrated(surface):
    outside = np.array([0.3, 0.05]) if isinstance(surface, PlaneSurface) else np.array([0.3, 0.05])
    inside = np.array([0.3, -0.001]) if isinstance(surface, PlaneSurface) else np.array([0.3, 0.101])
    assert np.all(compute_contact_force(surface, outside, np.zeros(2), 1e3) == 0.0)
    F = compute_contact_force(surface, inside, np.zeros(2), 1e3)
    assert np.linalg.norm(F) == pytest.approx(1e3 * surface.depth(inside))
    assert F @ surface.frame(inside)[1] < 0  # along -n: the effector presses into the surface
