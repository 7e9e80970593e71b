"""One certificate for any candidate answer to a QP: KKT residuals, per block, and reference gaps.

All residuals are max-norms in the units of the rows they measure. With duals
``(y, z, z_box)`` in qpsolvers' convention (SPEC Sect. 2), the quantities are

- primal residual: ``max(|A x - b|, [G x - h]^+, [lb - x]^+, [x - ub]^+)``, overall and per block;
- dual residual (stationarity): ``|P x + q + A^T y + G^T z + z_box|``;
- dual infeasibility: ``max([-z]^+, z_box^- where lb = -inf, z_box^+ where ub = +inf)``;
- complementarity: ``|z_i (h_i - G_i x)|`` per inequality block, and
  ``|z_box^- (x - lb)|, |z_box^+ (ub - x)|`` for the box;
- duality gap: ``|x^T P x + q^T x + b^T y + h^T z + lb^T z_box^- + ub^T z_box^+|``
  (qpsolvers' :meth:`~qpsolvers.Solution.duality_gap`).

Without duals the dual quantities are NaN and the certificate cannot pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .qp import QP
from .tolerances import Profile
from .validation import as_vector


@dataclass(frozen=True)
class Certificate:
    """KKT certificate of one candidate ``(x, y, z, z_box)``.

    Attributes
    ----------
    primal_residual, dual_residual, dual_infeasibility, complementarity, duality_gap :
        See the module docstring (max-norms; NaN when duals are missing).
    primal_residual_blocks :
        Primal residual of each named block (equality, inequality and box).
    complementarity_blocks :
        Complementarity of each inequality block and of the box.
    objective :
        ``1/2 x^T P x + q^T x``.
    primal_distance :
        ``|x - x_ref|_inf`` to the reference optimum, if one was given.
    objective_gap :
        ``objective - objective(x_ref)``, if a reference was given (negative only when
        ``x`` is infeasible or the reference is not optimal).
    """

    primal_residual: float
    dual_residual: float
    dual_infeasibility: float
    complementarity: float
    duality_gap: float
    objective: float
    primal_residual_blocks: dict[str, float] = field(default_factory=dict)
    complementarity_blocks: dict[str, float] = field(default_factory=dict)
    primal_distance: float | None = None
    objective_gap: float | None = None

    def failures(self, profile: Profile) -> list[str]:
        """Names of the fields that exceed ``profile``'s tolerances (NaN fails)."""
        return [name for name, tol in profile.limits().items() if not getattr(self, name) <= tol]

    def passes(self, profile: Profile) -> bool:
        """Whether every KKT field meets ``profile``'s tolerances."""
        return not self.failures(profile)

    def as_dict(self) -> dict[str, float]:
        """Flat dictionary, block fields as ``primal_residual.<block>`` / ``complementarity.<block>``."""
        d = {
            "primal_residual": self.primal_residual,
            "dual_residual": self.dual_residual,
            "dual_infeasibility": self.dual_infeasibility,
            "complementarity": self.complementarity,
            "duality_gap": self.duality_gap,
            "objective": self.objective,
            "primal_distance": np.nan if self.primal_distance is None else self.primal_distance,
            "objective_gap": np.nan if self.objective_gap is None else self.objective_gap,
        }
        d.update({f"primal_residual.{k}": v for k, v in self.primal_residual_blocks.items()})
        d.update({f"complementarity.{k}": v for k, v in self.complementarity_blocks.items()})
        return d


def compute_certificate(
    qp: QP,
    x: np.ndarray,
    y: np.ndarray | None = None,
    z: np.ndarray | None = None,
    z_box: np.ndarray | None = None,
    x_ref: np.ndarray | None = None,
) -> Certificate:
    """Certify the candidate ``(x, y, z, z_box)`` for ``qp``.

    Parameters
    ----------
    qp :
        The problem.
    x : (n,)
        Primal candidate (joint velocity, rad/s).
    y : (m_e,), optional
        Equality multipliers (qpsolvers convention).
    z : (m_i,), optional
        Inequality multipliers, expected ``>= 0``.
    z_box : (n,), optional
        Box multipliers, ``< 0`` on an active lower bound, ``> 0`` on an active upper bound.
    x_ref : (n,), optional
        Reference optimum for the primal distance and objective gap.

    Raises
    ------
    ProblemError
        If a candidate vector has the wrong shape (the field names the vector).
    """
    x = as_vector(x, "x", qp.n)
    y = _dual(y, "y", qp.n_eq)
    z = _dual(z, "z", qp.n_ineq)
    z_box = _dual(z_box, "z_box", qp.n if qp.lb is not None else 0)
    primal_blocks, complementarity_blocks = {}, {}

    eq_res = np.abs(qp.A @ x - qp.b) if qp.A is not None else np.zeros(0)
    ineq_slack = qp.h - qp.G @ x if qp.G is not None else np.zeros(0)
    for block in qp.eq_blocks:
        primal_blocks[block.name] = _max(eq_res[block.rows])
    for block in qp.ineq_blocks:
        primal_blocks[block.name] = _max(np.maximum(-ineq_slack[block.rows], 0.0))
        complementarity_blocks[block.name] = (
            _max(np.abs(z[block.rows] * ineq_slack[block.rows])) if z is not None else np.nan
        )
    if qp.lb is not None:
        primal_blocks[qp.box_name] = _max(np.maximum(np.maximum(qp.lb - x, x - qp.ub), 0.0))
        complementarity_blocks[qp.box_name] = _box_complementarity(qp, x, z_box)

    has_duals = all(v is not None for v in (y, z, z_box))
    dual_residual = dual_infeasibility = duality_gap = np.nan
    if has_duals:
        stationarity = qp.P @ x + qp.q
        if qp.A is not None:
            stationarity += qp.A.T @ y
        if qp.G is not None:
            stationarity += qp.G.T @ z
        if qp.lb is not None:
            stationarity += z_box
        dual_residual = _max(np.abs(stationarity))
        dual_infeasibility = _dual_infeasibility(qp, z, z_box)
        duality_gap = _duality_gap(qp, x, y, z, z_box)

    objective = qp.objective(x)
    primal_distance = objective_gap = None
    if x_ref is not None:
        x_ref = as_vector(x_ref, "x_ref", qp.n)
        primal_distance = _max(np.abs(x - x_ref))
        objective_gap = objective - qp.objective(x_ref)
    return Certificate(
        primal_residual=max(primal_blocks.values(), default=0.0),
        dual_residual=dual_residual,
        dual_infeasibility=dual_infeasibility,
        complementarity=max(complementarity_blocks.values(), default=0.0) if has_duals else np.nan,
        duality_gap=duality_gap,
        objective=objective,
        primal_residual_blocks=primal_blocks,
        complementarity_blocks=complementarity_blocks,
        primal_distance=primal_distance,
        objective_gap=objective_gap,
    )


def _dual(v: np.ndarray | None, name: str, size: int) -> np.ndarray | None:
    if size == 0:
        return np.zeros(0)
    return None if v is None else as_vector(v, name, size)


def _max(v: np.ndarray) -> float:
    return float(v.max()) if v.size else 0.0  # the method: np.max's dispatch costs more than the work here


def _box_complementarity(qp: QP, x: np.ndarray, z_box: np.ndarray | None) -> float:
    if z_box is None:
        return np.nan
    lower, upper = np.isfinite(qp.lb), np.isfinite(qp.ub)
    z_lower, z_upper = np.maximum(-z_box, 0.0), np.maximum(z_box, 0.0)
    return max(
        _max(np.abs(z_lower[lower] * (x[lower] - qp.lb[lower]))),
        _max(np.abs(z_upper[upper] * (qp.ub[upper] - x[upper]))),
    )


def _dual_infeasibility(qp: QP, z: np.ndarray, z_box: np.ndarray) -> float:
    violation = _max(np.maximum(-z, 0.0))
    if qp.lb is not None:
        violation = max(
            violation,
            _max(np.maximum(-z_box, 0.0)[~np.isfinite(qp.lb)]),
            _max(np.maximum(z_box, 0.0)[~np.isfinite(qp.ub)]),
        )
    return violation


def _duality_gap(qp: QP, x, y, z, z_box) -> float:
    gap = x @ qp.P @ x + qp.q @ x
    if qp.A is not None:
        gap += qp.b @ y
    if qp.G is not None:
        gap += qp.h @ z
    if qp.lb is not None:
        lower, upper = np.isfinite(qp.lb), np.isfinite(qp.ub)
        gap += qp.lb[lower] @ np.minimum(z_box, 0.0)[lower]
        gap += qp.ub[upper] @ np.maximum(z_box, 0.0)[upper]
    return float(abs(gap))
