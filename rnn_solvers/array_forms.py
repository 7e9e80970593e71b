"""Networks built straight from a QP's arrays (compiled), for a tracking network's array path.

A closed loop's fast path (:mod:`~qpbench.problems.tick_engine`) writes each tick's QP into the
arrays of a :class:`qpsolvers.Problem`. A network whose :class:`ArrayForm` is registered builds
its ``K, c`` and projection box from those arrays in one compiled pass, with the entries the
Python builder of :mod:`~qpbench.rnn.variants` gives, bit for bit (tests check it), so
:meth:`~qpbench.rnn.tracking.TrackingRNN.array_solver` integrates the same network without a
:class:`~qpbench.qp.QP`, a network object or a result around it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(cache=True)
def _fill_box(lb, ub, m, k, lower, upper):  # pragma: no cover - compiled
    """The projection box ``[lb, ub] x R^m x [0, inf)^k``."""
    n = lb.shape[0]
    for j in range(n):
        lower[j], upper[j] = lb[j], ub[j]
    for i in range(n, n + m):
        lower[i], upper[i] = -np.inf, np.inf
    for i in range(n + m, n + m + k):
        lower[i], upper[i] = 0.0, np.inf


@njit(cache=True)
def fill_monotone_network(P, q, A, b, G, h, lb, ub, lvi, K, c, lower, upper, W):  # pragma: no cover - compiled
    """The generic network (SPEC 5) or, with ``lvi``, the LVI network, of the monotone map
    ``F(xi) = M xi + p``, ``M = [[P, -A^T, G^T], [A, 0, 0], [-G, 0, 0]]``, ``p = [q; -b; h]``:
    ``K = I - M``, ``c = -p``, ``W = I + M^T`` (LVI), with the entries computed as
    :func:`~qpbench.rnn.variants.build_generic` and :func:`~qpbench.rnn.variants.build_lvi` do."""
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    N = n + m + k
    M = np.zeros((N, N))
    M[:n, :n] = P
    for i in range(m):
        for j in range(n):
            M[j, n + i] = -A[i, j]
            M[n + i, j] = A[i, j]
    for i in range(k):
        for j in range(n):
            M[j, n + m + i] = G[i, j]
            M[n + m + i, j] = -G[i, j]
    for i in range(N):
        for j in range(N):
            eye = 1.0 if i == j else 0.0
            K[i, j] = eye - M[i, j]
            if lvi:
                W[i, j] = eye + M[j, i]
    for j in range(n):
        c[j] = -q[j]
    for i in range(m):
        c[n + i] = b[i]  # -p = -(-b)
    for i in range(k):
        c[n + m + i] = -h[i]
    _fill_box(lb, ub, m, k, lower, upper)
    return True


@njit(cache=True)
def fill_ch4_network(P, q, A, b, G, h, lb, ub, B_sign, K, c, lower, upper):  # pragma: no cover - compiled
    """(4.15a-c) / (4.24) on ``P = I``, ``q = 0``, the task rows ``A, b`` and obstacle rows ``G, h``:
    ``K = [[0, A^T, -G^T], [-A, I, 0], [G, 0, I]]``, ``c = [0; b; B_sign h]``, the box
    ``[lb, ub] x R^m x [0, inf)^k`` (written into ``K, c, lower, upper``, of ``N = n + m + k``).

    Returns False, writing nothing, when the objective is not ``P = I``, ``q = 0`` (the network's
    premise: the builder raises there).
    """
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    for i in range(n):
        if q[i] != 0.0:
            return False
        for j in range(n):
            if P[i, j] != (1.0 if i == j else 0.0):
                return False
    K[:, :] = 0.0
    for i in range(m):
        for j in range(n):
            K[j, n + i] = A[i, j]  # J^T lambda_1
            K[n + i, j] = -A[i, j]
        K[n + i, n + i] = 1.0
        c[n + i] = b[i]
    for i in range(k):
        for j in range(n):
            K[j, n + m + i] = -G[i, j]  # -J_o^T lambda_2
            K[n + m + i, j] = G[i, j]
        K[n + m + i, n + m + i] = 1.0
        c[n + m + i] = B_sign * h[i]
    for j in range(n):
        c[j] = 0.0
    _fill_box(lb, ub, m, k, lower, upper)
    return True


@dataclass(frozen=True)
class ArrayForm:
    """How a network is built from a QP's arrays: one equality block (the rows of ``A``) and one
    inequality block (of ``G``), the state ``[x; multipliers of A; multipliers of G]``.

    Attributes
    ----------
    blocks :
        The names the network's Python builder requires of those two blocks (chapter 4's ``task``
        and ``obstacle``), or None for any.
    has_W :
        Whether the network has an output scaling ``W`` (the LVI network's ``I + M^T``).
    fill :
        ``fill(P, q, A, b, G, h, lb, ub, K, c, lower, upper, W) -> bool``: writes the network
        (``W`` only with ``has_W``), False where it does not apply.
    """

    blocks: tuple[str, str] | None
    has_W: bool
    fill: Callable[..., bool]


def _ch4(B_sign: float) -> ArrayForm:
    def fill(P, q, A, b, G, h, lb, ub, K, c, lower, upper, W) -> bool:
        return bool(fill_ch4_network(P, q, A, b, G, h, lb, ub, B_sign, K, c, lower, upper))

    return ArrayForm(("task", "obstacle"), False, fill)


def _monotone(lvi: bool) -> ArrayForm:
    def fill(P, q, A, b, G, h, lb, ub, K, c, lower, upper, W) -> bool:
        return bool(fill_monotone_network(P, q, A, b, G, h, lb, ub, lvi, K, c, lower, upper, W))

    return ArrayForm(None, lvi, fill)


#: The array form of (4.15a-c) as printed (``c = [0; b; -h]``).
CH4_PRINTED = _ch4(-1.0)
#: The array form of (4.24) with ``F_3`` as printed (``c = [0; b; h]``).
CH4_424_PRINTED = _ch4(1.0)
#: The array forms of the generic network (SPEC 5) and of the LVI network.
GENERIC, LVI = _monotone(False), _monotone(True)
