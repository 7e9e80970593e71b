"""Structural diagnostics are reported, not raised."""

from __future__ import annotations

import numpy as np

from qpbench.diagnostics import compute_diagnostics
from qpbench.qp import QP


def test_well_posed_qp_has_no_warning(small_qp):
    diagnostics = compute_diagnostics(small_qp)
    assert diagnostics.P_pd and diagnostics.P_symmetric and diagnostics.A_rank == 1
    assert diagnostics.primal_feasible is True
    assert diagnostics.warnings == ()


def test_psd_only_dependent_rows_and_infeasibility_are_reported():
    A = np.array([[1.0, 1.0, 0.0], [2.0, 2.0, 0.0]])  # rank 1, 2 rows
    qp = QP(np.diag([1.0, 1.0, 0.0]), np.zeros(3), A=A, b=np.array([1.0, 5.0]))
    diagnostics = compute_diagnostics(qp)
    assert diagnostics.P_psd and not diagnostics.P_pd
    assert diagnostics.A_rows == 2 and diagnostics.A_rank == 1
    assert diagnostics.primal_feasible is False  # x1 + x2 = 1 and = 2.5
    text = " ".join(diagnostics.warnings)
    assert "positive semidefinite" in text and "dependent equalities" in text and "infeasible" in text


def test_indefinite_and_asymmetric_p_are_reported():
    qp = QP(np.array([[1.0, 2.0], [0.0, -1.0]]), np.zeros(2))
    diagnostics = compute_diagnostics(qp)
    assert not diagnostics.P_symmetric and not diagnostics.P_psd
    assert any("not convex" in w for w in diagnostics.warnings)


def test_the_feasibility_lp_agrees_with_scipys_linprog(default_suite):
    from scipy.optimize import linprog

    from qpbench.diagnostics import compute_feasibility

    verdicts = []
    for qp in list(default_suite)[::4]:
        box = qp.bounds or (np.full(qp.n, -np.inf), np.full(qp.n, np.inf))
        bounds = [(None if np.isinf(lo) else lo, None if np.isinf(hi) else hi) for lo, hi in zip(*box)]
        oracle = linprog(np.zeros(qp.n), A_ub=qp.G, b_ub=qp.h, A_eq=qp.A, b_eq=qp.b, bounds=bounds, method="highs")
        assert compute_feasibility(qp) is {0: True, 2: False}.get(oracle.status), qp.problem_id
        verdicts.append(oracle.status)
    assert 0 in verdicts and 2 in verdicts  # both answers were compared
    assert compute_feasibility(QP(np.eye(2), np.zeros(2), lb=np.zeros(2), ub=np.ones(2))) is True  # a box alone
