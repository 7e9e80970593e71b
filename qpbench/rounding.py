"""How far binary64 evaluation can move each certificate field: a bound on its rounding error.

The QP's data and the candidate answer are exact binary fractions; the certificate's sums of
them (:mod:`qpbench.kkt`) are rounded. A sum of products, evaluated in any order in binary64,
is within ``gamma_k * T`` of its exact value, where ``T`` is the sum of the magnitudes of its
terms, ``k`` the number of roundings along the way and ``gamma_k = k u / (1 - k u)`` with the
unit roundoff ``u = 2**-53`` (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd
ed., 2002, Sect. 3.1, Lemma 3.1 and eq. 3.5). One ``k = 2 n + m_e + m_i + 6`` bounds every sum
of a certificate (the duality gap's ``x^T P x`` takes the most roundings, ``2 n``), and
``gamma_{2k}`` is used, covering the rounding of the bound's own sums ``T`` too.

The bounds, by field (each a maximum over rows of the row's bound; a maximum of values moves
at most as far as the farthest of them, a positive part no farther than its argument):

- primal residual: ``gamma_k (|A_i| |x| + |b_i|)``, ``gamma_k (|G_i| |x| + |h_i|)``, and
  ``gamma_k (|x_j| + |lb_j|)`` (``ub_j``) for the box;
- dual residual: ``gamma_k (|P_j| |x| + |q_j| + |A^T_j| |y| + |G^T_j| |z| + |z_box_j|)``;
- dual infeasibility: ``0`` (a positive part of a multiplier is exact);
- complementarity: ``gamma_k |z_i| (|G_i| |x| + |h_i|)`` and ``gamma_k |z_box_j| (|x_j| +
  |bound_j|)``;
- duality gap: ``gamma_k (|x|^T |P| |x| + |q|^T |x| + |b|^T |y| + |h|^T |z| + ...)``.

A field whose value ``v`` and bound ``e`` put its limit ``L`` inside ``[v - e, v + e]`` is
*unresolved at this tolerance*: the exact value may lie on either side of the limit
(:meth:`~qpbench.certificate.Certificate.unresolved`), and :mod:`qpbench.exact` decides it.
The limits themselves (``eps_abs + eps_rel * scale``) are taken as computed.
"""

from __future__ import annotations

import numpy as np

from .kernel_cache import njit

#: The unit roundoff of binary64.
UNIT_ROUNDOFF = 2.0**-53
#: Order of the bounds in :func:`compute_rounding_bounds`'s output (the certificate's fields).
FIELDS = ("primal_residual", "dual_residual", "dual_infeasibility", "complementarity", "duality_gap")


def rounding_constant(n: int, n_eq: int, n_ineq: int) -> float:
    """``gamma_{2k}`` for a QP of these sizes, ``k = 2 n + n_eq + n_ineq + 6`` (module docstring)."""
    ku = 2 * (2 * n + n_eq + n_ineq + 6) * UNIT_ROUNDOFF
    return ku / (1.0 - ku) if ku < 1.0 else np.inf


@njit(cache=True)
def _abs_row_times(M, i, x):
    """``|M[i]| @ |x|``."""
    v = 0.0
    for j in range(x.shape[0]):
        v += abs(M[i, j] * x[j])
    return v


@njit(cache=True)
def compute_rounding_bounds(P, q, A, b, G, h, lb, ub, x, y, z, z_box, has_box, has_duals, g):
    """The bound of each field of :data:`FIELDS`, for the candidate ``(x, y, z, z_box)``.

    Parameters
    ----------
    P, q, A, b, G, h, lb, ub :
        The QP, as :func:`~qpbench.kkt.compute_kkt_terms` takes it (absent parts empty).
    x, y, z, z_box :
        The candidate; the duals are read only when ``has_duals``.
    g :
        The QP's :func:`rounding_constant`.

    Returns
    -------
    (5,) array
        The bounds, in the order of :data:`FIELDS` (the dual fields ``0`` without duals: their
        values are NaN and fail anyway).
    """
    n, m_e, m_i = x.shape[0], A.shape[0], G.shape[0]
    bounds = np.zeros(5)
    absPx = np.zeros(n)
    for j in range(n):
        absPx[j] = _abs_row_times(P, j, x)
    primal, complementarity = 0.0, 0.0
    for i in range(m_e):
        primal = max(primal, _abs_row_times(A, i, x) + abs(b[i]))
    for i in range(m_i):
        row = _abs_row_times(G, i, x) + abs(h[i])
        primal = max(primal, row)
        if has_duals:
            complementarity = max(complementarity, abs(z[i]) * row)
    gap = 0.0
    for j in range(n):
        gap += abs(x[j]) * absPx[j] + abs(q[j] * x[j])
    if has_box:
        for j in range(n):
            for bound in (lb[j], ub[j]):
                if np.isfinite(bound):
                    primal = max(primal, abs(x[j]) + abs(bound))
                    if has_duals:
                        complementarity = max(complementarity, abs(z_box[j]) * (abs(x[j]) + abs(bound)))
                        gap += abs(bound * z_box[j])
    bounds[0] = g * primal
    if not has_duals:
        return bounds
    dual = 0.0
    for j in range(n):
        row = absPx[j] + abs(q[j])
        for i in range(m_e):
            row += abs(A[i, j] * y[i])
        for i in range(m_i):
            row += abs(G[i, j] * z[i])
        if has_box:
            row += abs(z_box[j])
        dual = max(dual, row)
    for i in range(m_e):
        gap += abs(b[i] * y[i])
    for i in range(m_i):
        gap += abs(h[i] * z[i])
    bounds[1], bounds[3], bounds[4] = g * dual, g * complementarity, g * gap
    return bounds
