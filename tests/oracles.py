"""Hand-derived formulas the tests check qpbench against (never used by qpbench itself)."""

from __future__ import annotations

import numpy as np

from qpbench.problems.ch1.repeatability import Ch1Inputs
from qpbench.problems.robots.planar4 import LINK_LENGTHS


def planar4_jacobian_oracle(theta: np.ndarray, a: tuple[float, ...] = LINK_LENGTHS) -> np.ndarray:
    """The book's analytic Jacobian of the planar arm (chapter 1 appendix)."""
    lengths = np.asarray(a)
    cumulative = np.cumsum(theta)
    J = np.zeros((2, 4))
    for j in range(4):
        J[0, j] = -np.sum(lengths[j:] * np.sin(cumulative[j:]))
        J[1, j] = np.sum(lengths[j:] * np.cos(cumulative[j:]))
    return J


def compute_pseudo_inverse_command(inputs: Ch1Inputs) -> np.ndarray:
    """The book's closed form ``J^+ v_ref + (I - J^+ J) K alpha`` (1.11c)/(1.26c)."""
    J = inputs.robot.compute_estimated_jacobian(inputs.theta, inputs.a_hat)
    J_pinv = J.T @ np.linalg.inv(J @ J.T)
    nominal = np.zeros(J.shape[1]) if inputs.x_nominal is None else inputs.x_nominal
    null = np.eye(J.shape[1]) - J_pinv @ J
    return J_pinv @ inputs.v_ref + null @ (nominal + inputs.K * (inputs.theta_ini - inputs.theta))


def certificate_oracle(qp, x, y, z, z_box) -> dict[str, float]:
    """The certificate's fields written from its module docstring in plain NumPy (all duals given).

    Keys as :meth:`qpbench.certificate.Certificate.as_dict` (the per-block primal residuals too).
    """
    n = qp.n
    A, b = qp.equalities or (np.zeros((0, n)), np.zeros(0))
    G, h = qp.inequalities or (np.zeros((0, n)), np.zeros(0))
    lb, ub = qp.bounds or (np.full(n, -np.inf), np.full(n, np.inf))
    z_box = np.zeros(n) if z_box is None or z_box.size == 0 else z_box

    def top(v):
        return float(np.max(v)) if np.size(v) else 0.0

    Ax, Gx = A @ x, G @ x
    fields = {f"primal_residual.{k.name}": top(np.abs(Ax - b)[k.rows]) for k in qp.eq_blocks}
    fields |= {f"primal_residual.{k.name}": top(np.maximum(Gx - h, 0)[k.rows]) for k in qp.ineq_blocks}
    if qp.bounds is not None:
        fields[f"primal_residual.{qp.box_name}"] = top(np.maximum(np.maximum(lb - x, x - ub), 0))
    fields["primal_residual"] = max(fields.values(), default=0.0)
    terms = [qp.P @ x, qp.q, A.T @ y, G.T @ z, z_box]
    fields["dual_residual"] = top(np.abs(sum(terms)))
    fields["scale.dual_residual"] = max(top(np.abs(t)) for t in terms)
    lower, upper = np.isfinite(lb), np.isfinite(ub)
    fields["dual_infeasibility"] = max(
        top(np.maximum(-z, 0)), top(np.maximum(-z_box, 0)[~lower]), top(np.maximum(z_box, 0)[~upper])
    )
    slack = np.maximum(h - Gx, 0)
    zl, zu, xl, xu = z_box[lower], z_box[upper], x[lower], x[upper]
    fields["complementarity"] = max(
        top(np.abs(z) * slack),
        top(np.maximum(-zl, 0) * np.maximum(xl - lb[lower], 0)),
        top(np.maximum(zu, 0) * np.maximum(ub[upper] - xu, 0)),
    )
    fields["scale.complementarity"] = max(
        top(np.abs(z) * np.maximum(np.abs(Gx), np.abs(h))),
        top(np.abs(zl) * np.maximum(np.abs(xl), np.abs(lb[lower]))),
        top(np.abs(zu) * np.maximum(np.abs(xu), np.abs(ub[upper]))),
    )
    gap = [x @ qp.P @ x, qp.q @ x, b @ y, h @ z, lb[lower] @ np.minimum(z_box, 0)[lower]]
    gap.append(ub[upper] @ np.maximum(z_box, 0)[upper])
    fields["duality_gap"] = abs(sum(gap))
    fields["scale.duality_gap"] = max(abs(t) for t in gap)
    return fields
