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

Each field also carries a bound on its own rounding error (:mod:`qpbench.rounding`): a field
passes when ``value + bound <= limit``, fails when ``value - bound > limit``, and is otherwise
*unresolved at this tolerance* (the exact value may lie on either side; :mod:`qpbench.exact`
decides it), which is not a pass.

``eps_abs`` and ``eps_rel`` come from the profile (:mod:`qpbench.tolerances`); a profile with
``eps_rel = 0`` (``Profile.absolute()``, ``--absolute`` on the command line) is qpbenchmark's
absolute convention. A certificate of a non-convex QP (``P`` indefinite) never passes: a KKT
point of such a problem need not be optimal.

The sums and maxima are evaluated in one compiled pass over the rows (:mod:`qpbench.kkt`); the
tests check it against these definitions written in plain NumPy.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from . import kkt
from .kkt import compute_kkt_terms
from .qp import QP
from .rounding import FIELDS, compute_rounding_bounds, rounding_constant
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
    bounds :
        A bound on the rounding error of each checked field (:mod:`qpbench.rounding`), by field.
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
    bounds: dict[str, float] = field(default_factory=dict)
    convex: bool = True
    primal_distance: float | None = None
    objective_gap: float | None = None

    def limit(self, name: str, profile: Profile) -> float:
        """The limit of field ``name`` at ``profile``: ``eps_abs + eps_rel * scale``."""
        return profile.limits()[name] + profile.eps_rel * self.scales.get(name, 0.0)

    def violations(self, profile: Profile) -> list[tuple[str, float, float]]:
        """``(field, value, limit)`` of every check that fails at ``profile``: ``value - bound >
        limit``, rounding aside (NaN fails).

        The limit is ``eps_abs + eps_rel * scale`` of that field; a non-convex QP gives
        ``("convexity", nan, nan)``.
        """
        found = []
        for name in profile.limits():
            value, limit = getattr(self, name), self.limit(name, profile)
            if not value - self.bounds.get(name, 0.0) <= limit:
                found.append((name, value, limit))
        if not self.convex:
            found.append(("convexity", np.nan, np.nan))
        return found

    def unresolved(self, profile: Profile) -> list[tuple[str, float, float, float]]:
        """``(field, value, limit, bound)`` of every check that rounding leaves undecided at
        ``profile``: ``value - bound <= limit < value + bound``."""
        found = []
        for name in profile.limits():
            value, limit, bound = getattr(self, name), self.limit(name, profile), self.bounds.get(name, 0.0)
            if value - bound <= limit < value + bound:
                found.append((name, value, limit, bound))
        return found

    def failures(self, profile: Profile) -> list[str]:
        """Names of the fields that fail at ``profile``."""
        return [name for name, _, _ in self.violations(profile)]

    def passes(self, profile: Profile) -> bool:
        """Whether every KKT field meets ``profile``'s tolerances beyond rounding, and the QP is convex."""
        return not self.violations(profile) and not self.unresolved(profile)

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
        d.update({f"bound.{k}": v for k, v in self.bounds.items()})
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


def _kkt_terms(
    qp: QP, x: np.ndarray, y: np.ndarray | None, z: np.ndarray | None, z_box: np.ndarray | None
) -> tuple[np.ndarray, ...]:
    """The sums of :func:`~qpbench.kkt.compute_kkt_terms` for the candidate, in one compiled pass:
    per-block residuals and scales, complementarity, and the scalars indexed by :mod:`qpbench.kkt`."""
    P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops = kernel_arrays(qp)
    has_duals = y is not None and z is not None and z_box is not None
    return compute_kkt_terms(
        P, q, A, b, G, h, lb, ub,
        _candidate(x),
        _candidate(y) if y is not None else _EMPTY,
        _candidate(z) if z is not None else _EMPTY,
        _candidate(z_box) if z_box is not None else _EMPTY,
        qp.lb is not None, z is not None, z_box is not None, has_duals,
        eq_stops, ineq_stops,
    )  # fmt: skip


def _rounding_bounds(
    qp: QP, x: np.ndarray, y: np.ndarray | None, z: np.ndarray | None, z_box: np.ndarray | None, has_duals: bool
) -> np.ndarray:
    """:func:`~qpbench.rounding.compute_rounding_bounds` of the candidate (the fields of ``FIELDS``)."""
    P, q, A, b, G, h, lb, ub, _, _ = kernel_arrays(qp)
    return compute_rounding_bounds(
        P, q, A, b, G, h, lb, ub,
        _candidate(x), *(_candidate(v) if v is not None and has_duals else _EMPTY for v in (y, z, z_box)),
        qp.lb is not None, has_duals, rounding_constant(qp.n, qp.n_eq, qp.n_ineq),
    )  # fmt: skip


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
    y, z, z_box = absent_as_empty(qp, y, z, z_box)
    has_duals = y is not None and z is not None and z_box is not None
    eq_res, eq_scale, ineq_res, ineq_scale, ineq_comp, scalars = _kkt_terms(qp, x, y, z, z_box)
    bounds = _rounding_bounds(qp, x, y, z, z_box, has_duals)
    values = scalars.tolist()
    eq_names, ineq_names = _block_names(qp)
    primal, complementarity = eq_res.tolist() + ineq_res.tolist(), ineq_comp.tolist()
    primal_scale = eq_scale.tolist() + ineq_scale.tolist()
    if qp.lb is not None:
        primal.append(values[kkt.BOX_RESIDUAL])
        primal_scale.append(values[kkt.BOX_SCALE])
        complementarity.append(values[kkt.BOX_COMPLEMENTARITY])
    scales = {"primal_residual": _largest(primal_scale)}
    if has_duals:
        scales.update(
            {
                "dual_residual": values[kkt.DUAL_SCALE],
                "dual_infeasibility": values[kkt.DUAL_SCALE],
                "complementarity": values[kkt.COMPLEMENTARITY_SCALE],
                "duality_gap": values[kkt.DUALITY_GAP_SCALE],
            }
        )

    objective = qp.objective(x)  # as the reference's, below: their gap is exact at x = x_ref
    primal_distance = objective_gap = None
    if x_ref is not None:
        x_ref = as_vector(x_ref, "x_ref", qp.n)
        primal_distance = float(np.abs(x - x_ref).max())
        objective_gap = objective - qp.objective(x_ref)
    return Certificate(
        primal_residual=_largest(primal),
        dual_residual=values[kkt.DUAL_RESIDUAL],
        dual_infeasibility=values[kkt.DUAL_INFEASIBILITY],
        complementarity=_largest(complementarity) if has_duals else np.nan,
        duality_gap=values[kkt.DUALITY_GAP],
        objective=objective,
        primal_residual_blocks=dict(zip(eq_names + ineq_names, primal)),
        complementarity_blocks=dict(zip(ineq_names, complementarity)),
        scales=scales,
        primal_scale_blocks=dict(zip(eq_names + ineq_names, primal_scale)),
        bounds=dict(zip(FIELDS, bounds.tolist())),
        convex=qp.is_convex,
        primal_distance=primal_distance,
        objective_gap=objective_gap,
    )


def absent_as_empty(
    qp: QP, y: np.ndarray | None, z: np.ndarray | None, z_box: np.ndarray | None
) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """``(y, z, z_box)`` in qpbench's one convention for multipliers.

    The multipliers of a block the QP does not have (no equalities, no inequalities, no box)
    are an empty array, whatever a solver returned for them; ``None`` means only "not
    returned" (a primal-only answer), for a block the QP has.
    """
    return _dual(y, "y", qp.n_eq), _dual(z, "z", qp.n_ineq), _dual(z_box, "z_box", qp.n if qp.lb is not None else 0)


def _dual(v: np.ndarray | None, name: str, size: int) -> np.ndarray | None:
    if size == 0:
        return np.zeros(0)
    return None if v is None else as_vector(v, name, size)


def _largest(values: list[float]) -> float:
    """The largest of ``values`` (0 for none), NaN if one is NaN: a NaN residual fails every check.

    The values are maxima of magnitudes (``>= 0``), so their sum is NaN exactly when one is."""
    return np.nan if math.isnan(sum(values)) else max(values, default=0.0)


def _block_names(qp: QP) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Names of the equality blocks and of the inequality blocks then the box (if any)."""
    box = (qp.box_name,) if qp.lb is not None else ()
    return tuple(b.name for b in qp.eq_blocks), tuple(b.name for b in qp.ineq_blocks) + box


#: Stands for an absent candidate vector (the kernel takes arrays only).
_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


def _candidate(v: np.ndarray) -> np.ndarray:
    """``v`` as the kernel takes every vector: contiguous and read-only (one compiled variant)."""
    v = np.ascontiguousarray(v)
    if v.flags.writeable:
        v = v.view()
        v.flags.writeable = False
    return v


#: The kernel's arrays of the QPs certified lately (dropped with their QP).
_KERNEL_ARRAYS: weakref.WeakKeyDictionary[QP, tuple[np.ndarray, ...]] = weakref.WeakKeyDictionary()


def kernel_arrays(qp: QP) -> tuple[np.ndarray, ...]:
    """``(P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops)`` of ``qp`` for the kernel: absent parts empty."""
    cached = _KERNEL_ARRAYS.get(qp)  # a QP is immutable: built once per problem
    if cached is None:
        n = qp.n
        A, b = qp.equalities or (np.zeros((0, n)), np.zeros(0))
        G, h = qp.inequalities or (np.zeros((0, n)), np.zeros(0))
        lb, ub = qp.bounds or (np.zeros(0), np.zeros(0))
        stops = [
            np.array([block.stop for block in blocks], dtype=np.int64) for blocks in (qp.eq_blocks, qp.ineq_blocks)
        ]
        arrays = (qp.P, qp.q, A, b, G, h, lb, ub)
        cached = tuple(_candidate(np.ascontiguousarray(v, dtype=float)) for v in arrays) + tuple(stops)
        _KERNEL_ARRAYS[qp] = cached
    return cached
