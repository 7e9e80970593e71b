"""Multipliers for a primal-only answer: the ones that best certify ``x``.

Many published networks output ``x`` alone. Their answer can still be certified: if ``x`` is
optimal, multipliers exist that make it a KKT point. They are found by one bounded least-squares
problem over every constraint, with the sign conditions as bounds,

    min_w  || P x + q + A^T y + G^T z + z_box ||^2  +  sum_i (z_i s_i)^2  +  sum_j (z_box_j t_j)^2
    s.t.   z >= 0,  z_box_j <= 0 at a finite lower bound, >= 0 at a finite upper bound,

where ``s_i = [h_i - G_i x]^+`` is row ``i``'s slack and ``t_j`` the distance of ``x_j`` to the
bound its multiplier sits on: the stationarity and the complementarity that the certificate
judges, together. A row far from active gets a multiplier near zero; one active within rounding
(an interior-point answer ``1e-6`` inside its bound) may carry the multiplier it needs.
(SciPy's :func:`~scipy.optimize.lsq_linear`, bounded-variable least squares.) The certificate
then judges ``x`` with these multipliers: an ``x`` off the optimum leaves a gradient that no
admissible multipliers cancel, and is not certified.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear

from .certificate import Certificate, absent_as_empty, compute_certificate
from .qp import QP


def recover_duals(qp: QP, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(y, z, z_box)`` that best certify ``x`` (module docstring), or ``None`` if ``x`` is not finite.

    Absent blocks get empty arrays (:func:`~qpbench.certificate.absent_as_empty`'s convention).
    """
    x = np.asarray(x, dtype=float)
    if x.shape != (qp.n,) or not np.all(np.isfinite(x)):
        return None
    n, eye = qp.n, np.eye(qp.n)
    columns: list[np.ndarray] = []  # one multiplier a column, with its bounds and its slack
    lower: list[float] = []
    upper: list[float] = []
    weights: list[float] = []

    def add(matrix: np.ndarray, low: float, high: float, slack: np.ndarray) -> None:
        columns.append(matrix)
        lower.extend([low] * matrix.shape[1])
        upper.extend([high] * matrix.shape[1])
        weights.extend(slack)

    if qp.A is not None:
        add(qp.A.T, -np.inf, np.inf, np.zeros(qp.n_eq))
    if qp.G is not None:
        add(qp.G.T, 0.0, np.inf, np.maximum(qp.h - qp.G @ x, 0.0))
    finite_lower = finite_upper = np.zeros(0, dtype=int)
    if qp.lb is not None and qp.ub is not None:
        finite_lower, finite_upper = np.flatnonzero(np.isfinite(qp.lb)), np.flatnonzero(np.isfinite(qp.ub))
        add(eye[:, finite_lower], -np.inf, 0.0, np.maximum(x - qp.lb, 0.0)[finite_lower])
        add(eye[:, finite_upper], 0.0, np.inf, np.maximum(qp.ub - x, 0.0)[finite_upper])
    w = np.zeros(0)
    if lower:
        M = np.vstack([np.hstack(columns), np.diag(weights)])
        rhs = np.concatenate([-(qp.P @ x + qp.q), np.zeros(len(weights))])
        w = lsq_linear(M, rhs, bounds=(np.array(lower), np.array(upper)), method="bvls").x
    y, w = w[: qp.n_eq], w[qp.n_eq :]
    z, w = w[: qp.n_ineq], w[qp.n_ineq :]
    z_box = np.zeros(n if qp.lb is not None else 0)
    z_box[finite_lower] += w[: len(finite_lower)]
    z_box[finite_upper] += w[len(finite_lower) :]
    return y, z, z_box


Duals = tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]


def choose_duals(qp: QP, x: np.ndarray, y, z, z_box) -> tuple[Duals, str]:
    """The multipliers to certify ``x`` with, and where they come from.

    ``returned`` (all given), ``recovered`` (some block's missing: :func:`recover_duals` finds
    all of them anew) or ``none`` (no finite ``x`` to recover them for: the certificate's dual
    fields are then NaN). An absent block's multipliers are empty arrays either way.
    """
    duals: Duals = absent_as_empty(qp, y, z, z_box)
    if all(v is not None for v in duals):
        return duals, "returned"
    recovered = recover_duals(qp, x)
    return (recovered, "recovered") if recovered is not None else (duals, "none")


def certify(
    qp: QP,
    x: np.ndarray,
    y: np.ndarray | None = None,
    z: np.ndarray | None = None,
    z_box: np.ndarray | None = None,
    x_ref: np.ndarray | None = None,
) -> Certificate:
    """The certificate of the answer ``x`` to ``qp``, with its multipliers where given.

    Where a block's multipliers are missing (a primal-only answer), all of them are replaced
    by those that best certify ``x`` (:func:`choose_duals`). Judge it with
    :meth:`~qpbench.certificate.Certificate.passes` at a profile (``qpbench.PROFILES["mid"]``).
    """
    (y, z, z_box), _ = choose_duals(qp, x, y, z, z_box)
    return compute_certificate(qp, x, y, z, z_box, x_ref=x_ref)
