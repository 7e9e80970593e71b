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
        lower[n + i], upper[n + i] = -np.inf, np.inf
    for i in range(k):
        for j in range(n):
            K[j, n + m + i] = -G[i, j]  # -J_o^T lambda_2
            K[n + m + i, j] = G[i, j]
        K[n + m + i, n + m + i] = 1.0
        c[n + m + i] = B_sign * h[i]
        lower[n + m + i], upper[n + m + i] = 0.0, np.inf
    for j in range(n):
        c[j] = 0.0
        lower[j], upper[j] = lb[j], ub[j]
    return True


@dataclass(frozen=True)
class ArrayForm:
    """How a network is built from a QP's arrays.

    Attributes
    ----------
    eq_block, ineq_block :
        The names of the QP's one equality block (the rows of ``A``) and one inequality block (of
        ``G``), as the network's Python builder requires them, e.g. ``task`` and ``obstacle``.
    fill :
        ``fill(P, q, A, b, G, h, lb, ub, K, c, lower, upper) -> bool``: writes the network, False
        where it does not apply.
    """

    eq_block: str
    ineq_block: str
    fill: Callable[..., bool]


def _ch4(B_sign: float) -> ArrayForm:
    def fill(P, q, A, b, G, h, lb, ub, K, c, lower, upper) -> bool:
        return bool(fill_ch4_network(P, q, A, b, G, h, lb, ub, B_sign, K, c, lower, upper))

    return ArrayForm("task", "obstacle", fill)


#: The array form of (4.15a-c) as printed (``c = [0; b; -h]``).
CH4_PRINTED = _ch4(-1.0)
#: The array form of (4.24) with ``F_3`` as printed (``c = [0; b; h]``).
CH4_424_PRINTED = _ch4(1.0)
