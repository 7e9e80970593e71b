"""One certificate for any candidate answer to a QP: KKT residuals, per block, and reference gaps.

All residuals are max-norms in the units of the rows they measure. With duals
``(y, z, z_box)`` in qpsolvers' convention (SPEC Sect. 2), the quantities are

- primal residual: ``max(|A x - b|, [G x - h]^+, [lb - x]^+, [x - ub]^+)``, overall and per block;
- dual residual (stationarity): ``|P x + q + A^T y + G^T z + z_box|``;
- dual infeasibility: ``max([-z]^+, z_box^- where lb = -inf, z_box^+ where ub = +inf)``;
- complementarity: ``|z_i| [h_i - G_i x]^+`` per inequality block, and
  ``|z_box^-| [x - lb]^+, |z_box^+| [ub - x]^+`` for the box: a multiplier on a row or bound
  that is not active (a violated one is the primal residual's);
- duality gap: ``|x^T P x + q^T x + b^T y + h^T z + lb^T z_box^- + ub^T z_box^+|``
  (qpsolvers' :meth:`~qpsolvers.Solution.duality_gap`).

Without duals the dual quantities are NaN and the certificate cannot pass.

Each residual is judged against ``eps_abs + eps_rel * scale`` (OSQP, ProxQP, PIQP and SCS
decide the same way), where ``scale`` is the largest term the residual is made of:

- primal: the largest of ``|A x|, |b|``, ``|G x|, |min(G x, h)|`` and ``|x|, |clip(x, lb, ub)|``
  (OSQP's ``max(||Ax||, ||z||)``; the per-block values are reported, ``scale.primal_residual.<block>``);
- dual residual and dual infeasibility: ``max(|P x|, |q|, |A^T y|, |G^T z|, |z_box|)``;
- complementarity: ``max_i |z_i| max(|G_i x|, |h_i|)`` over rows and finite bounds;
- duality gap: the largest of its terms ``|x^T P x|, |q^T x|, |b^T y|, |h^T z|, ...``.

``eps_abs`` and ``eps_rel`` come from the profile (:mod:`qpbench.tolerances`); a profile with
``eps_rel = 0`` (``Profile.absolute()``, ``--absolute`` on the command line) is qpbenchmark's
absolute convention. A certificate of a non-convex QP (``P`` indefinite) never passes: a KKT
point of such a problem need not be optimal.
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
    scales :
        The largest term of each residual (module docstring), by field.
    primal_scale_blocks :
        The same for each named block's primal residual (reported, not used to decide).
    convex :
        Whether the QP is convex; if not, the certificate fails (field ``convexity``).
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
    scales: dict[str, float] = field(default_factory=dict)
    primal_scale_blocks: dict[str, float] = field(default_factory=dict)
    convex: bool = True
    primal_distance: float | None = None
    objective_gap: float | None = None

    def violations(self, profile: Profile) -> list[tuple[str, float, float]]:
        """``(field, value, limit)`` of every check that fails at ``profile`` (NaN fails).

        The limit is ``eps_abs + eps_rel * scale`` of that field; a non-convex QP gives
        ``("convexity", nan, nan)``.
        """
        found = []
        for name, eps_abs in profile.limits().items():
            value, limit = getattr(self, name), eps_abs + profile.eps_rel * self.scales.get(name, 0.0)
            if not value <= limit:
                found.append((name, value, limit))
        if not self.convex:
            found.append(("convexity", np.nan, np.nan))
        return found

    def failures(self, profile: Profile) -> list[str]:
        """Names of the fields that fail at ``profile``."""
        return [name for name, _, _ in self.violations(profile)]

    def passes(self, profile: Profile) -> bool:
        """Whether every KKT field meets ``profile``'s tolerances and the QP is convex."""
        return not self.violations(profile)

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
        d.update({f"scale.{k}": v for k, v in self.scales.items()})
        d.update({f"scale.primal_residual.{k}": v for k, v in self.primal_scale_blocks.items()})
        d.update({f"relative.{k}": relative(getattr(self, k), v) for k, v in self.scales.items()})
        return d


def describe_violations(violations: list[tuple[str, float, float]], profile: Profile) -> str:
    """One line naming each failed field, its value and its limit at ``profile`` (empty if none)."""
    if not violations:
        return ""
    parts = [
        "the problem is not convex" if name == "convexity" else f"{name} = {value:.3g} > {limit:.3g}"
        for name, value, limit in violations
    ]
    return f"certificate fails at {profile.name}: " + ", ".join(parts)


def relative(value: float, scale: float) -> float:
    """``value / scale`` (the relative residual; ``value`` itself where the scale is below 1)."""
    return float(value / max(scale, 1.0)) if np.isfinite(scale) else np.nan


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
    primal_blocks, primal_scales, complementarity_blocks = {}, {}, {}

    A, b = qp.equalities or (np.zeros((0, qp.n)), np.zeros(0))
    G, h = qp.inequalities or (np.zeros((0, qp.n)), np.zeros(0))
    Ax, Gx = A @ x, G @ x
    eq_res, ineq_slack = np.abs(Ax - b), h - Gx
    for block in qp.eq_blocks:
        rows = block.rows
        primal_blocks[block.name] = _max(eq_res[rows])
        primal_scales[block.name] = max(_max(np.abs(Ax[rows])), _max(np.abs(b[rows]))) if block.size else 0.0
    for block in qp.ineq_blocks:
        rows = block.rows
        primal_blocks[block.name] = _max(np.maximum(-ineq_slack[rows], 0.0))
        primal_scales[block.name] = (
            max(_max(np.abs(Gx[rows])), _max(np.abs(np.minimum(Gx[rows], h[rows])))) if block.size else 0.0
        )
        complementarity_blocks[block.name] = (
            _max(np.abs(z[rows]) * np.maximum(ineq_slack[rows], 0.0)) if z is not None else np.nan
        )
    if (bounds := qp.bounds) is not None:
        lb, ub = bounds
        primal_blocks[qp.box_name] = _max(np.maximum(np.maximum(lb - x, x - ub), 0.0))
        primal_scales[qp.box_name] = max(_max(np.abs(x)), _max(np.abs(np.clip(x, lb, ub))))
        complementarity_blocks[qp.box_name] = _box_complementarity(bounds, x, z_box)

    has_duals = y is not None and z is not None and z_box is not None
    dual_residual = dual_infeasibility = duality_gap = np.nan
    scales = {"primal_residual": max(primal_scales.values(), default=0.0)}
    if y is not None and z is not None and z_box is not None:
        terms = [qp.P @ x, qp.q]
        if qp.A is not None:
            terms.append(A.T @ y)
        if qp.G is not None:
            terms.append(G.T @ z)
        if qp.lb is not None:
            terms.append(z_box)
        dual_residual = _max(np.abs(np.sum(terms, axis=0)))
        dual_scale = max(_max(np.abs(term)) for term in terms)
        dual_infeasibility = _dual_infeasibility(qp, z, z_box)
        gap_terms = _duality_gap_terms(qp, x, y, z, z_box)
        duality_gap = float(abs(sum(gap_terms)))
        scales.update(
            {
                "dual_residual": dual_scale,
                "dual_infeasibility": dual_scale,
                "complementarity": _complementarity_scale(qp, x, Gx, h, z, z_box),
                "duality_gap": max(abs(t) for t in gap_terms),
            }
        )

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
        scales=scales,
        primal_scale_blocks=primal_scales,
        convex=qp.is_convex,
        primal_distance=primal_distance,
        objective_gap=objective_gap,
    )


def _dual(v: np.ndarray | None, name: str, size: int) -> np.ndarray | None:
    if size == 0:
        return np.zeros(0)
    return None if v is None else as_vector(v, name, size)


def _max(v: np.ndarray) -> float:
    return float(v.max()) if v.size else 0.0  # the method: np.max's dispatch costs more than the work here


def _box_complementarity(bounds: tuple[np.ndarray, np.ndarray], x: np.ndarray, z_box: np.ndarray | None) -> float:
    if z_box is None:
        return np.nan
    lb, ub = bounds
    lower, upper = np.isfinite(lb), np.isfinite(ub)
    z_lower, z_upper = np.maximum(-z_box, 0.0), np.maximum(z_box, 0.0)
    return max(
        _max(z_lower[lower] * np.maximum(x[lower] - lb[lower], 0.0)),
        _max(z_upper[upper] * np.maximum(ub[upper] - x[upper], 0.0)),
    )


def _dual_infeasibility(qp: QP, z: np.ndarray, z_box: np.ndarray) -> float:
    violation = _max(np.maximum(-z, 0.0))
    if (bounds := qp.bounds) is not None:
        violation = max(
            violation,
            _max(np.maximum(-z_box, 0.0)[~np.isfinite(bounds[0])]),
            _max(np.maximum(z_box, 0.0)[~np.isfinite(bounds[1])]),
        )
    return violation


def _duality_gap_terms(qp: QP, x, y, z, z_box) -> list[float]:
    """The terms whose sum is the duality gap: ``x^T P x, q^T x, b^T y, h^T z, lb^T z_box^-, ub^T z_box^+``."""
    terms = [float(x @ qp.P @ x), float(qp.q @ x)]
    if (equalities := qp.equalities) is not None:
        terms.append(float(equalities[1] @ y))
    if (inequalities := qp.inequalities) is not None:
        terms.append(float(inequalities[1] @ z))
    if (bounds := qp.bounds) is not None:
        lb, ub = bounds
        lower, upper = np.isfinite(lb), np.isfinite(ub)
        terms.append(float(lb[lower] @ np.minimum(z_box, 0.0)[lower]))
        terms.append(float(ub[upper] @ np.maximum(z_box, 0.0)[upper]))
    return terms


def _complementarity_scale(qp: QP, x, Gx, h, z, z_box) -> float:
    """``max_i |z_i| max(|G_i x|, |h_i|)`` over rows, and the same with ``x_i`` and finite bounds."""
    scale = _max(np.abs(z) * np.maximum(np.abs(Gx), np.abs(h))) if qp.G is not None else 0.0
    if (bounds := qp.bounds) is not None:
        for bound in bounds:
            finite = np.isfinite(bound)
            scale = max(scale, _max(np.abs(z_box[finite]) * np.maximum(np.abs(x[finite]), np.abs(bound[finite]))))
    return scale
