"""Reference solvers: discovery, status classification, one failure costs one result."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from qpbench.certificate import compute_certificate
from qpbench.exceptions import SolverNotFound
from qpbench.qp import QP
from qpbench.result import SolveStatus
from qpbench.solvers import QpsolversSolver, get_solver, list_solvers, reference_backends
from qpbench.tolerances import CHECKS, PROFILES, Profile

REQUIRED = {"osqp", "proxqp", "clarabel", "daqp", "quadprog", "piqp", "highs", "scs"}


def test_declared_backends_are_discovered():
    assert REQUIRED <= set(reference_backends())
    assert set(reference_backends()) == set(qpsolvers.available_solvers)
    with pytest.raises(SolverNotFound, match="unknown solver 'nope'"):
        get_solver("nope")


@pytest.mark.parametrize("name", sorted(set(qpsolvers.available_solvers)))
def test_every_backend_solves_and_is_certified_at_low(name, small_qp):
    solver = get_solver(name)
    result = solver.solve(small_qp, PROFILES["low"])
    assert result.status is SolveStatus.SOLVED, result.reason
    assert solver.version != "unknown"
    cert = compute_certificate(small_qp, result.x, result.y, result.z, result.z_box)
    assert cert.passes(PROFILES["low"]), cert.failures(PROFILES["low"])
    assert result.wall_time > 0


def test_high_profile_reference_solvers_agree(default_suite):
    qp = next(p for p in default_suite if p.n_ineq and p.metadata.scenario != "random")
    xs = [get_solver(name).solve(qp, PROFILES["high"]).x for name in ("proxqp", "clarabel", "daqp")]
    assert max(np.max(np.abs(x - xs[0])) for x in xs) < CHECKS["solver_agreement"]


def test_infeasible_problem_is_classified():
    qp = QP(np.eye(2), np.zeros(2), A=np.array([[1.0, 0.0]]), b=np.array([5.0]), lb=-np.ones(2), ub=np.ones(2))
    for name in ("osqp", "clarabel", "daqp", "quadprog"):
        result = get_solver(name).solve(qp, PROFILES["mid"])
        assert result.status is SolveStatus.PRIMAL_INFEASIBLE, (name, result.reason)
        assert result.problem is qp and result.x is None


def test_quadprog_rejects_psd_p_as_unsupported():
    qp = QP(np.diag([1.0, 0.0]), np.array([0.0, 1.0]), lb=-np.ones(2), ub=np.ones(2))
    result = get_solver("quadprog").solve(qp, PROFILES["mid"])
    assert result.status is SolveStatus.UNSUPPORTED and "positive definite" in result.reason
    assert get_solver("proxqp").solve(qp, PROFILES["mid"]).status is SolveStatus.SOLVED


def test_solver_exception_costs_one_result(monkeypatch, small_qp):
    def crash(*args, **kwargs):
        raise RuntimeError("segfault-like failure")

    monkeypatch.setattr(qpsolvers, "solve_problem", crash)
    result = get_solver("osqp").solve(small_qp, PROFILES["mid"])
    assert result.status is SolveStatus.SOLVER_ERROR and "segfault-like" in result.reason


def test_slow_solve_is_a_timeout(small_qp):
    result = QpsolversSolver("scs").solve(small_qp, Profile("tiny", 1e-6, 1e-6, 1e-6, time_limit=1e-9, distance=1e-4))
    assert result.status is SolveStatus.TIMEOUT and "limit" in result.reason


def test_profile_settings_reach_the_solver():
    osqp = QpsolversSolver("osqp")
    assert osqp.settings(PROFILES["high"])["eps_abs"] == 1e-9
    assert osqp.settings(PROFILES["low"])["eps_abs"] == 1e-3
    assert osqp.settings(PROFILES["low"])["eps_rel"] == PROFILES["low"].eps_rel == 1e-3
    assert osqp.settings(PROFILES["low"].absolute())["eps_rel"] == 0.0  # qpbenchmark's settings


def test_list_solvers_includes_registered(monkeypatch):
    from qpbench.solvers import registry

    monkeypatch.setitem(registry._REGISTERED, "my-solver", lambda: QpsolversSolver("osqp"))
    assert "my-solver" in list_solvers()
    assert get_solver("my-solver").name == "my-solver"
