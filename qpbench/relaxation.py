"""Least-violation relaxation of a QP's equalities (the closed loop's fallback when infeasible)."""

from __future__ import annotations

from .qp import QP, Metadata

#: Weight of the original objective against the squared equality violation.
DEFAULT_WEIGHT = 1e-6


def relax_equalities(qp: QP, weight: float = DEFAULT_WEIGHT) -> QP:
    """QP ``min 1/2 |A x - b|^2 + weight (1/2 x^T P x + q^T x)`` under ``qp``'s inequalities and box.

    When the equalities cannot hold inside the inequalities and box (e.g. a large tracking
    error with saturated joint speeds), this gives the command that comes closest to the task
    velocity in the least-squares sense, the original objective breaking ties.
    """
    if qp.A is None:
        return qp
    P = qp.A.T @ qp.A + weight * qp.P
    q = -qp.A.T @ qp.b + weight * qp.q
    meta = qp.metadata
    return QP(
        P,
        q,
        qp.G,
        qp.h,
        None,
        None,
        qp.lb,
        qp.ub,
        ineq_blocks=qp.ineq_blocks,
        box_name=qp.box_name,
        box_equation=qp.box_equation,
        metadata=Metadata(
            problem_id=f"{meta.problem_id}-relaxed",
            chapter=meta.chapter,
            scenario=meta.scenario,
            theta=meta.theta,
            t=meta.t,
            equations=meta.equations,
            description=f"least-violation relaxation of: {meta.description}",
        ),
    )
