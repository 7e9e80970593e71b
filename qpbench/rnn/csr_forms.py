"""The networks without ``W`` built straight into compressed sparse rows, with their saddle test.

:func:`~qpbench.rnn.array_forms.fill_network` writes ``K`` dense, ``N x N`` for a state of
``N = n + m + k``; a tracking tick then formed the rate ``K - I``, tested it for a saddle
(:func:`~qpbench.rnn.saddle.saddle_squares`) and read ``K`` back into compressed sparse rows
(:func:`~qpbench.rnn.kernels.to_csr`): six passes over ``N^2`` entries for some
``N + 2 n (m + k)`` nonzeros. On UR5's chapter-4 loop (``N = 119``, 841 nonzeros) that was 88 us
of a 102 us tick. The networks without ``W`` (the generic network, chapter 2's and chapter 4's as
printed) all have

.. math::

    K = \\begin{bmatrix} T & U \\\\ V & I \\end{bmatrix}, \\quad
    U = [a A^T, -G^T], \\quad V = -U^T \\text{ but for rounding},

``T = I - P`` for the generic network and ``0`` for the printed ones, ``a = -1`` for chapter 2's
and ``1`` otherwise. :func:`csr_network` reads ``K``'s nonzeros off ``P, A, G``: the entries the
dense fill computes (the same expressions), in the order :func:`~qpbench.rnn.kernels.to_csr` gives
them, so a tick iterates on the same network bit for bit; the saddle test and ``B = U`` (of the
rate ``[[-I, B], [-B^T, 0]]``) come from the same entries.
"""

from __future__ import annotations

import numpy as np

from qpbench.kernel_cache import njit

from .array_forms import CH2_FORM, GENERIC_FORM, _is_mvn, fill_offsets
from .saddle import squares_of


@njit(cache=True)
def _coupling(form, A, G, i, j):  # pragma: no cover - compiled
    """``(U[j, i], V[i, j])``: ``K``'s entries at ``(j, n + i)`` and ``(n + i, j)`` for multiplier row ``i``
    (the ``m`` rows of ``A``, then the rows of ``G``) and joint ``j``, as the dense fills compute them."""
    m = A.shape[0]
    if i < m:
        v = A[i, j]
        if form == GENERIC_FORM:  # K = I - M, M[j, n + i] = -A[i, j], M[n + i, j] = A[i, j]
            return 0.0 - (-v), 0.0 - v
        return (-v, v) if form == CH2_FORM else (v, -v)
    v = G[i - m, j]
    if form == GENERIC_FORM:  # M[j, n + m + i] = G[i, j], M[n + m + i, j] = -G[i, j]
        return 0.0 - v, 0.0 - (-v)
    return -v, v


@njit(cache=True, inline="always")
def _push(Ki, Kx, nnz, col, v):  # pragma: no cover - compiled
    """Store the entry ``v`` of column ``col`` as the ``nnz``-th nonzero; returns the count after it."""
    Ki[nnz] = col
    Kx[nnz] = v
    return nnz + 1


@njit(cache=True)
def csr_network(form, P, q, A, b, G, h, lb, ub):  # pragma: no cover - compiled
    """``(applies, (Kp, Ki, Kx), c, lower, upper, squares)`` of the network numbered ``form``, one
    without ``W`` (:data:`~qpbench.rnn.array_forms.GENERIC_FORM`, ``CH2_FORM``, ``CH4_FORM``,
    ``CH4_424_FORM``), on these arrays (``lb, ub`` empty: no box).

    ``K`` in compressed sparse rows, its entries those of
    :func:`~qpbench.rnn.kernels.to_csr` on :func:`~qpbench.rnn.array_forms.fill_network`'s dense
    ``K``; ``squares`` what :func:`~qpbench.rnn.saddle.saddle_squares` gives on its rate ``K - I``
    (the eigenvalues of ``B B^T``, empty where the rate is no saddle). Where the network does not
    apply (a chapter's network on another objective), ``applies`` is False and the rest empty.
    """
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    N, rows = n + m + k, m + k
    empty, no_index = np.empty(0), np.empty(0, dtype=np.int64)
    if form != GENERIC_FORM and not _is_mvn(P, q):
        return False, (np.zeros(1, dtype=np.int64), no_index, empty), empty, empty, empty, empty
    if lb.shape[0] == 0:  # the network's box is open where the QP has none
        lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
    c, lower, upper = np.empty(N), np.empty(N), np.empty(N)
    fill_offsets(form, q, b, h, lb, ub, m, 0 if form == CH2_FORM else k, c, lower, upper)
    coupled = m if form == CH2_FORM else rows  # chapter 2's network leaves G's multipliers out: zero rows
    saddle = n >= 1 and coupled == rows  # ... whose rate is -1 there: no saddle
    capacity = n * n + 2 * n * rows + rows
    Kp, Ki, Kx = np.zeros(N + 1, dtype=np.int64), np.empty(capacity, dtype=np.int64), np.empty(capacity)
    B = np.zeros((n, rows))  # the rate's [:n, n:]: K's entries minus zero
    nnz = 0
    for j in range(n):  # the primal rows: [T, U]
        if form == GENERIC_FORM:
            for col in range(n):
                eye = 1.0 if j == col else 0.0
                v = eye - P[j, col]
                saddle &= v - eye == -eye
                if v != 0.0:
                    nnz = _push(Ki, Kx, nnz, col, v)
        for i in range(coupled):
            u, _ = _coupling(form, A, G, i, j)
            B[j, i] = u
            if u != 0.0:
                nnz = _push(Ki, Kx, nnz, n + i, u)
        Kp[j + 1] = nnz
    for i in range(rows):  # the multipliers' rows: [V, I]
        if i < coupled:
            for j in range(n):
                _, v = _coupling(form, A, G, i, j)
                saddle &= v == -B[j, i]
                if v != 0.0:
                    nnz = _push(Ki, Kx, nnz, j, v)
            nnz = _push(Ki, Kx, nnz, n + i, 1.0)
        Kp[n + i + 1] = nnz
    squares = squares_of(B, n, N) if saddle else empty
    return True, (Kp, Ki[:nnz], Kx[:nnz]), c, lower, upper, squares
