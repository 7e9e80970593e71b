"""Equilibration: the same QP with unit-norm constraint rows and ``||P||_2 <= 1``.

Chapter 6's QPs mix rows scaled by the contact stiffness (``k_f``) with plain velocity rows, and
``P = 2 (AJ)^T AJ`` reaches 1e11: the networks' linear rate then spans many decades and Euler
needs a tiny step. Scaling each row of ``A`` and ``G`` (with its ``b``, ``h``) to unit norm and
dividing ``P, q`` by ``s = max(1, ||P||_2)`` changes neither the feasible set nor the minimizer.
The duals of the original problem follow from stationarity:

.. math::
    y = s\\, y' / r_A, \\qquad z = s\\, z' / r_G, \\qquad z_{box} = s\\, z'_{box}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.qp import QP


@dataclass(frozen=True)
class Equilibration:
    """Scale factors of :func:`equilibrate`: objective ``s``, row norms ``r_A``, ``r_G``."""

    objective: float
    eq_rows: np.ndarray
    ineq_rows: np.ndarray

    def dual_scales(self) -> tuple[np.ndarray, np.ndarray]:
        """Factors turning the scaled problem's ``(y', z')`` into the original's ``(y, z)``."""
        return self.objective / self.eq_rows, self.objective / self.ineq_rows


def _row_norms(M: np.ndarray | None) -> np.ndarray:
    if M is None:
        return np.zeros(0)
    norms = np.linalg.norm(M, axis=1)
    return np.where(norms > 0, norms, 1.0)  # an all-zero row (a dependent one) stays as it is


def equilibrate(qp: QP) -> tuple[QP, Equilibration]:
    """The equilibrated copy of ``qp`` (same blocks, box and metadata) and its scale factors."""
    s = max(1.0, float(np.linalg.norm(qp.P, 2)))
    r_A, r_G = _row_norms(qp.A), _row_norms(qp.G)
    scaled = QP(
        qp.P / s,
        qp.q / s,
        None if qp.G is None else qp.G / r_G[:, None],
        None if qp.h is None else qp.h / r_G,
        None if qp.A is None else qp.A / r_A[:, None],
        None if qp.b is None else qp.b / r_A,
        qp.lb,
        qp.ub,
        eq_blocks=qp.eq_blocks,
        ineq_blocks=qp.ineq_blocks,
        box_name=qp.box_name,
        box_equation=qp.box_equation,
        metadata=qp.metadata,
    )
    return scaled, Equilibration(s, r_A, r_G)
