"""Equilibration: the same QP with unit-norm constraint rows and an objective of unit scale.

Chapter 6's QPs mix rows scaled by the contact stiffness (``k_f``) with plain velocity rows, and
``P = 2 (AJ)^T AJ`` reaches 1e11: the networks' linear rate then spans many decades and Euler
needs a tiny step. Scaling each row of ``A`` and ``G`` (with its ``b``, ``h``) to unit norm and
dividing ``P, q`` by ``s = max(1, ||P||_2)`` changes neither the feasible set nor the minimizer.
The duals of the original problem follow from stationarity:

.. math::
    y = s\\, y' / r_A, \\qquad z = s\\, z' / r_G, \\qquad z_{box} = s\\, z'_{box}.

**An objective that is an augmented term.** Where ``P = A^T S A`` lies in the span of the (unit)
equality rows, as chapter 6's ``||A J omega - r_r||^2`` of (6.20a) does, the quadratic term is
constant on the feasible set: the QP is an LP there, and dividing by ``||P||`` (set by ``k_f``)
shrinks its cost ``q`` to rounding, so the networks identify the active bounds at the pace of
that cost (chapter 6 at ``k_f = 500``: natural residual stuck at 1e-5 after 1e5 steps). The
equilibrated copy then drops the term and puts a unit augmented term in its place:

.. math::
    P' = \\rho A'^T A', \\qquad q' = (q + A'^T S b') / s - \\rho A'^T b', \\qquad
    s = \\|q + A'^T S b'\\|_\\infty,

the same objective on the feasible set up to a constant and the factor ``s``, with every
equality mode damped (``rho = 2 / ||A'||_2^2``, so that ``||P'||_2 = 2``: on chapter 6 the
generic network's Euler solve then certifies all 11 feasible problems at mid, in a median 5856
steps, against 10 of 11 with ``||P'||_2 = 1`` and 6 of 11 with the objective scaled only).
Stationarity of the copy gives the original's equality duals, an affine function of ``x`` whose
part beyond ``s y' / r_A`` vanishes at feasibility:

.. math::
    y = \\left(s\\, y' + (\\rho s - S)(A' x - b')\\right) / r_A.

Where the cost ``q + A'^T S b'`` is rounding of the terms it is the difference of (at most
:data:`COST_ROUNDING` of them), every feasible point is optimal: the copy keeps the augmented term
alone (``q' = -rho A'^T b'``, ``s = 1``), where scaling that rounding up to a unit cost would set the
network after an arbitrary vertex (chapter 6's ch6-random-02, -03, -06, -07).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.qp import QP

#: ``||P'||_2`` of the augmented term that replaces an objective lying in the equality rows' span.
AUGMENTATION = 2.0
#: ``P`` counts as lying in the span of the equality rows when ``||P - Pi P Pi||_F`` is at most this
#: fraction of ``||P||_F`` (``Pi`` the projector onto their span): rounding of ``2 (AJ)^T AJ``.
IN_SPAN = 1e-9
#: The cost an augmented term leaves on the feasible set is rounding, and dropped, where it is at most
#: this fraction of the larger of ``q`` and ``A'^T S b'`` (chapter 6: 2e-16 to 3e-15 where it is
#: rounding, 3e-9 and more where it is not).
COST_ROUNDING = 1e-12


@dataclass(frozen=True)
class Equilibration:
    """Scale factors of :func:`equilibrate`: objective ``s``, row norms ``r_A``, ``r_G``, and, where
    the objective was an augmented term, the weight ``S`` it had (``P = A'^T S A'``) and the weight
    ``rho`` of the unit term that replaced it."""

    objective: float
    eq_rows: np.ndarray
    ineq_rows: np.ndarray
    augmented: np.ndarray | None = None
    rho: float = 0.0

    def dual_scales(self) -> tuple[np.ndarray, np.ndarray]:
        """Factors turning the scaled problem's ``(y', z')`` into the original's ``(y, z)``."""
        return self.objective / self.eq_rows, self.objective / self.ineq_rows

    def dual_shift(self, scaled: QP) -> tuple[np.ndarray, np.ndarray] | None:
        """``(T, t)`` such that the original's ``y`` is the scaled one's plus ``T x - t``, or None
        where the objective was scaled only (see the module docstring)."""
        if self.augmented is None or scaled.A is None or scaled.b is None:
            return None
        weight = (self.rho * self.objective * np.eye(len(self.eq_rows)) - self.augmented) / self.eq_rows[:, None]
        return weight @ scaled.A, weight @ scaled.b


def _row_norms(M: np.ndarray | None) -> np.ndarray:
    if M is None:
        return np.zeros(0)
    norms = np.linalg.norm(M, axis=1)
    return np.where(norms > 0, norms, 1.0)  # an all-zero row (a dependent one) stays as it is


def compute_augmented_weight(P: np.ndarray, A: np.ndarray) -> np.ndarray | None:
    """``S`` with ``P = A^T S A`` (to :data:`IN_SPAN`; zero for ``P = 0``), or None where ``P``
    leaves the span of the rows of ``A``."""
    gram = np.linalg.pinv(A @ A.T, hermitian=True)  # from eigh, as the compiled path takes it
    S = gram @ A @ P @ A.T @ gram
    return S if np.linalg.norm(P - A.T @ S @ A) <= IN_SPAN * np.linalg.norm(P) else None


def equilibrate(qp: QP) -> tuple[QP, Equilibration]:
    """The equilibrated copy of ``qp`` (same blocks, box and metadata) and its scale factors."""
    r_A, r_G = _row_norms(qp.A), _row_norms(qp.G)
    A = None if qp.A is None else qp.A / r_A[:, None]
    b = None if qp.b is None else qp.b / r_A
    S = compute_augmented_weight(qp.P, A) if A is not None and A.any() else None
    rho = 0.0
    if S is None or A is None or b is None:  # (A and b: both there where S is)
        s = max(1.0, float(np.linalg.norm(qp.P, 2)))
        P, q = qp.P / s, qp.q / s
    else:
        shift = A.T @ (S @ b)
        cost = qp.q + shift  # the objective on the feasible set, up to a constant
        s = float(np.max(np.abs(cost)))
        if s <= COST_ROUNDING * max(np.max(np.abs(qp.q)), np.max(np.abs(shift))):
            cost, s = np.zeros_like(cost), 0.0  # rounding: every feasible point is optimal
        s = s or 1.0
        rho = AUGMENTATION / float(np.linalg.norm(A, 2)) ** 2
        P, q = rho * A.T @ A, cost / s - rho * A.T @ b
    scaled = QP(
        P,
        q,
        None if qp.G is None else qp.G / r_G[:, None],
        None if qp.h is None else qp.h / r_G,
        A,
        b,
        qp.lb,
        qp.ub,
        eq_blocks=qp.eq_blocks,
        ineq_blocks=qp.ineq_blocks,
        box_name=qp.box_name,
        box_equation=qp.box_equation,
        metadata=qp.metadata,
    )
    return scaled, Equilibration(s, r_A, r_G, S, rho)
