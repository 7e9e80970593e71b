"""The certificate agrees with qpsolvers where both define a quantity, and catches bad answers."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from qpbench.certificate import compute_certificate
from qpbench.solvers import QpsolversSolver
from qpbench.tolerances import CHECKS, PROFILES


def _qpsolvers_solution(qp, solver):
    settings = QpsolversSolver(solver).settings(PROFILES["mid"])
    return qpsolvers.solve_problem(qp.to_qpsolvers(), solver=solver, **settings)


@pytest.mark.parametrize("solver", ["osqp", "scs", "clarabel"])
def test_agrees_with_qpsolvers_solution_methods(default_suite, solver):
    checked = 0
    for qp in default_suite[::4]:
        solution = _qpsolvers_solution(qp, solver)
        if not solution.found:
            continue
        cert = compute_certificate(qp, solution.x, solution.y, solution.z, solution.z_box)
        x, a = solution.x, np.abs
        terms = [a(x) @ a(qp.P) @ a(x), a(qp.q) @ a(x)]  # magnitudes of every product in the sums
        terms += [a(qp.b) @ a(solution.y)] if qp.A is not None else []
        terms += [a(qp.h) @ a(solution.z)] if qp.G is not None else []
        terms += [a(qp.lb) @ a(solution.z_box), a(qp.ub) @ a(solution.z_box)] if qp.lb is not None else []
        tolerance = CHECKS["certificate_vs_qpsolvers"] + CHECKS["certificate_vs_qpsolvers_rel"] * sum(map(abs, terms))
        for ours, theirs in [
            (cert.primal_residual, solution.primal_residual()),
            (cert.dual_residual, solution.dual_residual()),
            (cert.duality_gap, solution.duality_gap()),
        ]:
            assert ours == pytest.approx(theirs, rel=0.0, abs=tolerance)
        checked += 1
    assert checked >= 10


def test_exact_answer_passes_high_and_blocks_are_named(small_qp):
    s = _qpsolvers_solution(small_qp, "quadprog")
    cert = compute_certificate(small_qp, s.x, s.y, s.z, s.z_box, x_ref=s.x)
    assert cert.passes(PROFILES["high"])
    assert set(cert.primal_residual_blocks) == {"task", "obstacle", "escape_velocity"}
    assert set(cert.complementarity_blocks) == {"obstacle", "escape_velocity"}
    assert cert.primal_distance == 0.0 and cert.objective_gap == 0.0


def test_bad_answers_fail_on_the_right_field(small_qp):
    s = _qpsolvers_solution(small_qp, "quadprog")
    assert np.any(s.z_box != 0) and np.any(s.z != 0), "fixture must have active bounds and rows"
    profile = PROFILES["mid"]
    shifted = compute_certificate(small_qp, s.x + np.array([0.0, 0.0, 0.01]), s.y, s.z, s.z_box)
    assert "primal_residual" in shifted.failures(profile)
    assert shifted.primal_residual_blocks["escape_velocity"] == pytest.approx(0.01)
    flipped = compute_certificate(small_qp, s.x, s.y, -s.z, s.z_box)
    assert {"dual_residual", "dual_infeasibility"} <= set(flipped.failures(profile))
    no_duals = compute_certificate(small_qp, s.x)
    assert np.isnan(no_duals.dual_residual) and not no_duals.passes(PROFILES["low"])
    assert no_duals.primal_residual < profile.primal


def test_box_multiplier_on_an_infinite_bound_is_dual_infeasible():
    from qpbench.qp import QP

    qp = QP(np.eye(1), np.array([1.0]), lb=np.array([-np.inf]), ub=np.array([np.inf]))
    cert = compute_certificate(qp, np.array([0.0]), z_box=np.array([-1.0]))
    assert cert.dual_residual == 0.0 and cert.dual_infeasibility == 1.0


def test_complementarity_catches_multiplier_on_inactive_bound(small_qp):
    s = _qpsolvers_solution(small_qp, "quadprog")
    slack = np.minimum(s.x - small_qp.lb, small_qp.ub - s.x)
    free = int(np.argmax(slack))
    assert slack[free] > 0.1, "fixture must have a variable away from its bounds"
    z_box = s.z_box.copy()
    z_box[free] += 0.5
    bad = compute_certificate(small_qp, s.x, s.y, s.z, z_box)
    assert bad.complementarity_blocks["escape_velocity"] == pytest.approx(0.5 * (small_qp.ub[free] - s.x[free]))
    assert "complementarity" in bad.failures(PROFILES["low"])


def test_wrong_candidate_shape_names_the_field(small_qp):
    from qpbench.exceptions import ProblemError

    with pytest.raises(ProblemError, match="z_box"):
        compute_certificate(small_qp, np.zeros(3), np.zeros(1), np.zeros(1), np.zeros(2))
