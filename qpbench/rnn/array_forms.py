"""Networks built straight from a QP's arrays (compiled): a closed loop's fast path and compiled cold solves.

A network whose :class:`ArrayForm` is registered builds its ``K, c``, projection box and ``W``
from a QP's arrays in one compiled pass, with the entries the Python builder of
:mod:`~qpbench.rnn.variants` gives, bit for bit (tests check it). Two paths use it:

- a closed loop's fast path (:mod:`~qpbench.problems.loop.tick_engine`) writes each tick's QP into the
  arrays of a :class:`qpsolvers.Problem`, and
  :meth:`~qpbench.rnn.tracking.TrackingRNN.array_solver` integrates the same network without a
  :class:`~qpbench.qp.QP`, a network object or a result around it;
- a cold solve (:mod:`~qpbench.rnn.compiled`) builds, integrates and certifies in compiled code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.kernel_cache import njit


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


#: The network each array form builds (:func:`fill_network`'s ``form``).
GENERIC_FORM, LVI_FORM, CH4_FORM, CH4_424_FORM, CH2_FORM = range(5)


@njit(cache=True)
def fill_offsets(form, q, b, h, lb, ub, m, k, c, lower, upper):  # pragma: no cover - compiled
    """The offset ``c`` of the network numbered ``form`` and its projection box over the ``m`` equality
    and ``k`` inequality multipliers: ``c = [-q; b; -h]`` (the generic and LVI networks, ``-p``),
    ``[0; b; -h]`` (4.15a-c), ``[0; b; h]`` (4.24) and ``[0; -b]`` (2.12a-b)."""
    n = q.shape[0]
    chapter = form == CH2_FORM or form == CH4_FORM or form == CH4_424_FORM
    for j in range(n):
        c[j] = 0.0 if chapter else -q[j]
    for i in range(m):
        c[n + i] = -b[i] if form == CH2_FORM else b[i]  # the generic network's -p = -(-b)
    for i in range(k):
        c[n + m + i] = h[i] if form == CH4_424_FORM else -h[i]
    _fill_box(lb, ub, m, k, lower, upper)


@njit(cache=True)
def _is_mvn(P, q):  # pragma: no cover - compiled
    """Whether the objective is the minimum velocity norm's, ``P = I``, ``q = 0``."""
    n = q.shape[0]
    for i in range(n):
        if q[i] != 0.0:
            return False
        for j in range(n):
            if P[i, j] != (1.0 if i == j else 0.0):
                return False
    return True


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
    fill_offsets(GENERIC_FORM, q, b, h, lb, ub, m, k, c, lower, upper)
    return True


@njit(cache=True)
def fill_ch4_network(form, P, q, A, b, G, h, lb, ub, K, c, lower, upper):  # pragma: no cover - compiled
    """(4.15a-c) (``form``: :data:`CH4_FORM`) or (4.24) (:data:`CH4_424_FORM`) on ``P = I``, ``q = 0``,
    the task rows ``A, b`` and obstacle rows ``G, h``: ``K = [[0, A^T, -G^T], [-A, I, 0], [G, 0, I]]``,
    ``c = [0; b; -h]`` or ``[0; b; h]``, the box
    ``[lb, ub] x R^m x [0, inf)^k`` (written into ``K, c, lower, upper``, of ``N = n + m + k``).

    Returns False, writing nothing, when the objective is not ``P = I``, ``q = 0`` (the network's
    premise: the builder raises there).
    """
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    if not _is_mvn(P, q):
        return False
    K[:, :] = 0.0
    for i in range(m):
        for j in range(n):
            K[j, n + i] = A[i, j]  # J^T lambda_1
            K[n + i, j] = -A[i, j]
        K[n + i, n + i] = 1.0
    for i in range(k):
        for j in range(n):
            K[j, n + m + i] = -G[i, j]  # -J_o^T lambda_2
            K[n + m + i, j] = G[i, j]
        K[n + m + i, n + m + i] = 1.0
    fill_offsets(form, q, b, h, lb, ub, m, k, c, lower, upper)
    return True


@njit(cache=True)
def fill_ch2_network(P, q, A, b, h, lb, ub, K, c, lower, upper):  # pragma: no cover - compiled
    """(2.12a-b) as printed on ``P = I``, ``q = 0`` and the task rows ``A, b``:
    ``K = [[0, -A^T], [A, I]]``, ``c = [0; -b]``, the box ``[lb, ub] x R^m``.

    Returns False, writing nothing, when the objective is not ``P = I``, ``q = 0`` (``h`` is not read).
    """
    n, m = q.shape[0], A.shape[0]
    if not _is_mvn(P, q):
        return False
    K[:, :] = 0.0
    for i in range(m):
        for j in range(n):
            K[j, n + i] = -A[i, j]  # -J^T lambda
            K[n + i, j] = A[i, j]
        K[n + i, n + i] = 1.0
    fill_offsets(CH2_FORM, q, b, h, lb, ub, m, 0, c, lower, upper)
    return True


@njit(cache=True)
def fill_network(form, P, q, A, b, G, h, lb, ub, K, c, lower, upper, W):  # pragma: no cover - compiled
    """The network numbered ``form`` written into ``K, c, lower, upper`` (and ``W``, the LVI
    network's); False where it does not apply (a chapter's network on another objective)."""
    if form == GENERIC_FORM or form == LVI_FORM:
        return fill_monotone_network(P, q, A, b, G, h, lb, ub, form == LVI_FORM, K, c, lower, upper, W)
    if form == CH2_FORM:
        return fill_ch2_network(P, q, A, b, h, lb, ub, K, c, lower, upper)
    return fill_ch4_network(form, P, q, A, b, G, h, lb, ub, K, c, lower, upper)


@dataclass(frozen=True)
class ArrayForm:
    """How a network is built from a QP's arrays: the equality rows ``A`` and the inequality
    rows ``G`` (each the QP's blocks stacked), the state ``[x; multipliers of A; multipliers of G]``.

    Attributes
    ----------
    form :
        The network's number for :func:`fill_network`.
    blocks :
        The names the network's Python builder requires of the QP's blocks, in order (chapter
        4's ``task`` and ``obstacle``), or None for any.
    has_W :
        Whether the network has an output scaling ``W`` (the LVI network's ``I + M^T``).
    y_sign :
        qpsolvers' equality duals are ``y = y_sign * l`` (``z = mu`` for every form).
    """

    form: int
    blocks: tuple[str, ...] | None
    has_W: bool
    y_sign: float = -1.0

    def fill(self, P, q, A, b, G, h, lb, ub, K, c, lower, upper, W) -> bool:
        """Write the network into ``K, c, lower, upper`` (``W`` only with ``has_W``); False where it
        does not apply."""
        return bool(fill_network(self.form, P, q, A, b, G, h, lb, ub, K, c, lower, upper, W))


#: The array form of (4.15a-c) as printed (``c = [0; b; -h]``).
CH4_PRINTED = ArrayForm(CH4_FORM, ("task", "obstacle"), False)
#: The array form of (4.24) with ``F_3`` as printed (``c = [0; b; h]``).
CH4_424_PRINTED = ArrayForm(CH4_424_FORM, ("task", "obstacle"), False)
#: The array form of (2.12a-b) as printed (its ``lambda`` is qpsolvers' ``y`` itself).
CH2_PRINTED = ArrayForm(CH2_FORM, ("task",), False, y_sign=1.0)
#: The array forms of the generic network (SPEC 5) and of the LVI network.
GENERIC, LVI = ArrayForm(GENERIC_FORM, None, False), ArrayForm(LVI_FORM, None, True)
