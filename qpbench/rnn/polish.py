"""Polishing a network's state: the KKT point of the active set the state shows, in compiled code.

A projection network finds the active constraints long before its state settles on an LP-like
QP (chapter 6's, whose objective is an augmented term: :mod:`~qpbench.rnn.equilibration`): its
natural residual falls at the pace of the small cost, while the active set stops changing early.
:func:`polish_state` takes the set the state shows and solves the KKT system of the QP with those
constraints as equalities, as OSQP's solution polishing does (Stellato et al., "OSQP: an operator
splitting solver for quadratic programs", Sect. 4):

.. math::
    \\begin{bmatrix} P & C^T \\\\ C & 0 \\end{bmatrix}
    \\begin{bmatrix} x \\\\ \\lambda \\end{bmatrix} =
    \\begin{bmatrix} -q \\\\ d \\end{bmatrix},

``C`` the (nonzero) equality rows, the inequality rows whose multiplier exceeds their slack
(``mu_i > h_i - G_i x``) and the bounds that the gradient presses against by more than the
distance to them, ``d`` their right-hand sides; the least-squares solution of least norm, since
``P`` is often singular on the null space of ``C`` (measured on chapter 6: LU there broke 6 of the 8
polishes that least squares certifies at the first try). The result is a state of the same network
(``[x; l; mu]``): it is certified on the original QP exactly as the network's own state is, and
an active set guessed wrong (a negative multiplier, a violated row) fails the certificate, and
the network goes on from its own state.
"""

from __future__ import annotations

import numpy as np

from qpbench.kernel_cache import njit

#: Eigenvalues of the KKT matrix below this fraction of the largest count as zero (dependent rows).
RCOND = 1e-12


@njit(cache=True)
def _minimum_norm_solution(M, rhs):  # pragma: no cover - compiled
    """The least-squares solution of least norm of ``M s = rhs``, ``M`` symmetric: from its
    eigendecomposition (LAPACK ``syevd``), eigenvalues below :data:`RCOND` of the largest counted as
    zero. ``P`` is often singular on the null space of the active rows (an LP-like QP), where LU
    gives a point of no use."""
    eigenvalues, V = np.linalg.eigh(M)
    cut = RCOND * np.max(np.abs(eigenvalues))
    coefficients = np.dot(V.T, rhs)
    for i in range(eigenvalues.shape[0]):
        coefficients[i] = coefficients[i] / eigenvalues[i] if abs(eigenvalues[i]) > cut else 0.0
    return np.dot(V, coefficients)


@njit(cache=True)
def kkt_point(P, q, A, b, G, h, rows, bounds, at_bound):  # pragma: no cover - compiled
    """``(x, lambda)`` of the KKT system with the nonzero equality rows, the inequality ``rows`` and
    the ``bounds`` (at ``at_bound``) as equalities; ``lambda`` in the order ``A, G, box`` (zero where
    not active)."""
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    equalities = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        equalities[i] = b[i] != 0
        for j in range(n):
            equalities[i] |= A[i, j] != 0
    r = int(equalities.sum()) + int(rows.sum()) + int(bounds.sum())
    M, rhs = np.zeros((n + r, n + r)), np.zeros(n + r)
    M[:n, :n] = P
    rhs[:n] = -q
    where = np.full(m + k + n, -1)  # the KKT row of each constraint (-1: not in the system)
    row = n
    for i in range(m + k + n):
        if i < m and equalities[i]:
            M[row, :n], rhs[row] = A[i], b[i]
        elif m <= i < m + k and rows[i - m]:
            M[row, :n], rhs[row] = G[i - m], h[i - m]
        elif i >= m + k and bounds[i - m - k]:
            M[row, i - m - k], rhs[row] = 1.0, at_bound[i - m - k]
        else:
            continue
        M[:n, row] = M[row, :n]
        where[i] = row
        row += 1
    solution = _minimum_norm_solution(M, rhs)
    multipliers = np.zeros(m + k + n)
    for i in range(m + k + n):
        if where[i] >= 0:
            multipliers[i] = solution[where[i]]
    return solution[:n], multipliers


@njit(cache=True)
def polish_state(xi, y_sign, P, q, A, b, G, h, lb, ub):  # pragma: no cover - compiled
    """The network state of the KKT point of the active set of ``xi`` on the QP of these arrays
    (``lb``, ``ub`` empty: no box; qpsolvers' ``y = y_sign * l``)."""
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    x, l, mu = xi[:n], xi[n : n + m], xi[n + m :]
    gradient = np.dot(P, x)  # + q + A^T y + G^T mu, in place
    for j in range(n):
        gradient[j] += q[j]
        for i in range(m):
            gradient[j] += A[i, j] * (y_sign * l[i])
        for i in range(k):
            gradient[j] += G[i, j] * mu[i]
    rows = np.zeros(k, dtype=np.bool_)
    for i in range(k):
        rows[i] = mu[i] > h[i] - np.dot(G[i], x)
    bounds, at_bound = np.zeros(n, dtype=np.bool_), np.zeros(n)
    for j in range(lb.shape[0]):
        if x[j] - lb[j] < gradient[j]:
            bounds[j], at_bound[j] = True, lb[j]
        elif ub[j] - x[j] < -gradient[j]:
            bounds[j], at_bound[j] = True, ub[j]
    point, multipliers = kkt_point(P, q, A, b, G, h, rows, bounds, at_bound)
    polished = np.zeros(xi.shape[0])
    polished[:n] = point
    polished[n : n + m] = multipliers[:m] / y_sign
    polished[n + m :] = multipliers[m : m + k]
    return polished
