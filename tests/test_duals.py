"""Primal-only answers: the multipliers that best certify x are recovered, and x alone is judged."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.certificate import compute_certificate
from qpbench.check import run_checks
from qpbench.duals import recover_duals
from qpbench.qp import QP, Metadata
from qpbench.tolerances import PROFILES

MID = PROFILES["mid"]


def known_optimum(seed: int) -> tuple[QP, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """A QP built around its optimum: x*, one equality, two active and two inactive rows, one
    coordinate on its lower bound and one on its upper, with multipliers chosen first and q made
    to satisfy stationarity (so x* and the multipliers are known exactly)."""
    rng = np.random.default_rng(seed)
    n = 6
    R = rng.normal(size=(n, n))
    P = R @ R.T + np.eye(n)
    x = rng.uniform(-0.5, 0.5, n)
    A = rng.normal(size=(1, n))
    G = rng.normal(size=(4, n))
    h = G @ x + np.array([0.0, 0.0, 0.3, 0.8])  # rows 0, 1 active
    lb, ub = np.full(n, -1.0), np.full(n, 1.0)
    lb[0], ub[1] = x[0], x[1]  # x_0 on its lower bound, x_1 on its upper
    y = rng.normal(size=1)
    z = np.array([0.7, 1.3, 0.0, 0.0])
    z_box = np.zeros(n)
    z_box[0], z_box[1] = -0.4, 0.9
    q = -(P @ x + A.T @ y + G.T @ z + z_box)
    qp = QP(P, q, G, h, A, A @ x, lb, ub, metadata=Metadata(f"known-{seed}"))
    return qp, x, (y, z, z_box)


@pytest.mark.parametrize("seed", range(5))
def test_the_recovered_multipliers_are_the_known_ones_and_certify_x(seed):
    qp, x, duals = known_optimum(seed)
    recovered = recover_duals(qp, x)
    for mine, known in zip(recovered, duals):
        np.testing.assert_allclose(mine, known, atol=1e-8)
    assert compute_certificate(qp, x, *recovered).passes(PROFILES["high"])


@pytest.mark.parametrize("seed", range(5))
def test_an_x_off_the_optimum_by_1e_4_is_not_certified(seed):
    """Off along the active constraints (so still feasible): only the multipliers could save it."""
    from scipy.linalg import null_space

    qp, x, _ = known_optimum(seed)
    active = np.vstack([qp.A, qp.G[:2], np.eye(qp.n)[:2]])
    direction = null_space(active) @ np.random.default_rng(100 + seed).normal(size=qp.n - 5)
    off = x + 1e-4 * direction / np.abs(direction).max()
    certificate = compute_certificate(qp, off, *recover_duals(qp, off))
    assert certificate.primal_residual <= 1e-12
    assert not certificate.passes(MID) and "dual_residual" in certificate.failures(MID)


def test_no_x_to_recover_for(small_qp):
    assert recover_duals(small_qp, np.array([np.nan, 0.0, 0.0])) is None


def test_a_primal_only_solver_is_certified_where_its_x_is_optimal(default_suite):
    """PIQP without its duals certifies exactly the answers PIQP with them certifies; its rows say
    ``duals = recovered``. (On the whole default suite: 90 of 90.)"""
    from examples.user_solver import PiqpViaQpsolvers, PrimalOnly

    problems = default_suite[::3]
    rows = run_checks(problems, {"x-only": PrimalOnly(), "with-duals": PiqpViaQpsolvers()}, MID, in_process=True).rows
    rows = rows.set_index(["solver", "problem"])
    answered = rows.loc["x-only"]["status"] == "solved"
    assert set(rows.loc["x-only"]["duals"][answered]) == {"recovered"}
    assert set(rows.loc["with-duals"]["duals"][answered]) == {"returned"}
    assert rows.loc["with-duals"]["certified"].sum() > 20
    assert rows.loc["x-only"]["certified"].equals(rows.loc["with-duals"]["certified"])


def test_without_duals_or_an_x_to_recover_them_for_the_finding_says_so_once(small_qp):
    from qpbench.check import check_rows

    row = {
        "solver": "s",
        "problem": "p",
        "status": "solved",
        "convex": True,
        "duals": "none",
        "reference_certified": True,
        "violations": '[["primal_residual", null, 1e-6], ["dual_residual", null, 1e-6], '
        '["complementarity", null, 1e-6], ["duality_gap", null, 1e-6]]',
    }
    import pandas as pd

    findings = check_rows(pd.DataFrame([row]), MID, set())
    assert [f.field for f in findings] == ["duals", "primal_residual"]
    assert findings[0].value == "no duals returned"
