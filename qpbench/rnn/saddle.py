"""The eigenvalues of a saddle-point linear rate, from a matrix of the primal size.

The networks of chapters 2 and 4 as printed, and the generic network on an MVN objective
(``P = I``), have the linear rate

.. math::

    W (K - I) = R = \\begin{bmatrix} -I_n & B \\\\ -B^T & 0 \\end{bmatrix}.

In the singular vectors of ``B`` the rate splits into 2 x 2 blocks ``[[-1, s], [-s, 0]]``, one per
singular value ``s``, whose eigenvalues solve ``mu^2 + mu + s^2 = 0``; the other eigenvalues are
``-1`` (primal directions ``B`` does not reach) and ``0`` (multiplier directions it does not).
So the step rule's eigenvalues follow from the ``n`` eigenvalues ``s^2`` of ``B B^T``, an
``n x n`` symmetric problem, where a general eigendecomposition of ``R`` takes 15-30 us on the
book's QPs. The two agree to rounding (tests compare them on every network of the suites); the
general one also sees a cluster of zero eigenvalues as a pair ``+-1e-9 i``, which this one
knows to be zero.
"""

from __future__ import annotations

import numpy as np

from qpbench.kernel_cache import njit


@njit(cache=True)
def saddle_squares(rate, n):  # pragma: no cover - compiled
    """The eigenvalues ``s^2`` of ``B B^T`` (ascending) where ``rate`` is exactly
    ``[[-I_n, B], [-B^T, 0]]``; an empty array where it is not of that form."""
    N = rate.shape[0]
    if n < 1 or n > N:
        return np.empty(0)
    for i in range(N):
        for j in range(N):
            v = rate[i, j]
            if i < n and j < n:
                expected = -1.0 if i == j else 0.0
            elif i >= n and j >= n:
                expected = 0.0
            elif i >= n:
                expected = -rate[j, i]
            else:
                continue
            if v != expected:
                return np.empty(0)
    return squares_of(np.ascontiguousarray(rate[:n, n:]), n, N)


@njit(cache=True)
def squares_of(B, n, N):  # pragma: no cover - compiled
    """The eigenvalues ``s^2`` of ``B B^T`` (ascending) for the ``(n, N - n)`` block ``B`` of a saddle
    rate of size ``N`` (``N = n``: ``n`` zeros)."""
    return np.linalg.eigvalsh(np.dot(B, B.T)) if N > n else np.zeros(n)


@njit(cache=True)
def saddle_bound(squares):  # pragma: no cover - compiled
    """The smallest Euler bound ``2 |Re mu| / |mu|^2`` over the eigenvalues ``mu`` of the saddle
    rate whose ``B B^T`` has the eigenvalues ``squares``.

    For ``s^2 > 1/4``: ``mu = -1/2 +- i sqrt(s^2 - 1/4)``, bound ``1 / s^2``. Else two real roots in
    ``[-1, 0]``; the larger in magnitude, ``(-1 - sqrt(1 - 4 s^2)) / 2``, binds (``-1`` for ``s = 0``,
    bound 2), and the zero root of ``s = 0`` bounds nothing.
    """
    bound = np.inf
    for s2 in squares:
        s2 = max(s2, 0.0)  # rounding can leave a zero slightly negative
        if s2 > 0.25:
            bound = min(bound, 1.0 / s2)
        else:
            bound = min(bound, 4.0 / (1.0 + np.sqrt(1.0 - 4.0 * s2)))
    return bound
