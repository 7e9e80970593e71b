""":func:`~qpbench.rnn.equilibration.equilibrate` on a QP's kernel arrays, in compiled code.

The equilibrated networks' compiled path (:class:`~qpbench.rnn.compiled_cold.CompiledNetwork`) builds
the network on these arrays and maps its state back to the original problem's answer with the
factors returned here, as the Python builders do with
:meth:`~qpbench.rnn.equilibration.Equilibration.dual_scales` and
:meth:`~qpbench.rnn.equilibration.Equilibration.dual_shift`. The formulas are the module's (the
Gram matrix's pseudo-inverse from its eigendecomposition, as NumPy's ``pinv(..., hermitian=True)``
computes it), so the arrays agree with NumPy's to rounding, not bit for bit: numba's LAPACK is not
NumPy's, and the 2-norms come from symmetric eigenvalues (``syevd``, some 1.5 us at the book's
sizes) where NumPy takes singular values (``gesdd``: 3-5 us, a tenth of a chapter-6 solve). Matrix
products go to BLAS, associated as NumPy's; what NumPy would do in temporaries (scaled rows, maxima,
Frobenius sums, the weight ``rho s I - S``) is done in loops: 37 allocations on a chapter-6 QP instead
of 53, and 4.6 us instead of 6.0 in a compiled loop (issue 26).
"""

from __future__ import annotations

import numpy as np

from qpbench.kernel_cache import njit

from .equilibration import AUGMENTATION, COST_ROUNDING, IN_SPAN


@njit(cache=True)
def _unit_rows(M, v):  # pragma: no cover - compiled
    """``(M', v', r)``: each row of ``M`` and its entry of ``v`` divided by the row's Euclidean norm
    ``r`` (1 for an all-zero row: it stays as it is)."""
    rows, n = M.shape
    Ms, vs, r = np.empty((rows, n)), np.empty(rows), np.empty(rows)
    for i in range(rows):
        norm = np.sqrt(np.dot(M[i], M[i]))
        r[i] = norm if norm > 0 else 1.0
        for j in range(n):
            Ms[i, j] = M[i, j] / r[i]
        vs[i] = v[i] / r[i]
    return Ms, vs, r


@njit(cache=True)
def _symmetric_pinv(M):  # pragma: no cover - compiled
    """``(np.linalg.pinv(M, hermitian=True), the largest eigenvalue magnitude of M)`` of a symmetric
    ``M``, as NumPy computes the pseudo-inverse: the eigendecomposition, eigenvalues by decreasing
    magnitude, those below ``1e-15`` of the largest counted as zero. (The order matters: chapter 6's
    cost on the feasible set is a difference of terms some 1e6 times larger, which carries the
    rounding of ``S`` into it.)"""
    eigenvalues, V = np.linalg.eigh(M)
    magnitudes = np.abs(eigenvalues)
    order = np.argsort(magnitudes)[::-1]
    largest = magnitudes[order[0]] if order.shape[0] else 0.0
    U = np.empty((V.shape[0], order.shape[0]))  # column r: the r-th vector by magnitude, times its sign
    scaled_T = np.empty((order.shape[0], V.shape[0]))  # row r: the r-th vector over its magnitude
    for r in range(order.shape[0]):
        j = order[r]
        sign = np.sign(eigenvalues[j])
        inverse = 1.0 / magnitudes[j] if magnitudes[j] > 1e-15 * largest else 0.0
        for i in range(V.shape[0]):
            U[i, r] = V[i, j] * sign
            scaled_T[r, i] = inverse * V[i, j]
    return np.dot(U, scaled_T), largest


@njit(cache=True)
def _augmented_weight(P, A):  # pragma: no cover - compiled
    """``(True, S, ||A||_2^2)`` with ``P = A^T S A`` to :data:`~qpbench.rnn.equilibration.IN_SPAN`, else
    ``(False, S, ||A||_2^2)``; the squared 2-norm is the Gram matrix's largest eigenvalue, from the
    eigendecomposition that inverts it. The products are associated as NumPy's ``gram @ A @ P @ A.T
    @ gram`` of :func:`~qpbench.rnn.equilibration.compute_augmented_weight` (see :func:`_symmetric_pinv`)."""
    gram, norm_squared = _symmetric_pinv(np.dot(A, A.T))
    S = np.dot(np.dot(np.dot(np.dot(gram, A), P), A.T), gram)
    back = np.dot(np.dot(A.T, S), A)
    rest, total = 0.0, 0.0  # ||P - A^T S A||_F^2 and ||P||_F^2
    for i in range(P.shape[0]):
        for j in range(P.shape[1]):
            rest += (P[i, j] - back[i, j]) ** 2
            total += P[i, j] ** 2
    return np.sqrt(rest) <= IN_SPAN * np.sqrt(total), S, norm_squared


@njit(cache=True)
def _any_nonzero(M):  # pragma: no cover - compiled
    """Whether an entry of ``M`` is not zero."""
    for value in M.ravel():
        if value != 0:
            return True
    return False


@njit(cache=True)
def equilibrate_arrays(P, q, A, b, G, h):  # pragma: no cover - compiled
    """The equilibrated ``(P, q, A, b, G, h)`` and the map back: ``(scaled, y_scale, z_scale, T, t)``.

    The original's duals are ``y = y_scale * y' + T x - t`` and ``z = z_scale * z'`` (``T``, ``t``
    empty where the objective was scaled only; see :mod:`~qpbench.rnn.equilibration`).
    """
    n, m = q.shape[0], A.shape[0]
    As, bs, r_A = _unit_rows(A, b)
    Gs, hs, r_G = _unit_rows(G, h)
    augmented, S, norm_squared = False, np.zeros((0, 0)), 0.0
    if m > 0 and _any_nonzero(As):
        augmented, S, norm_squared = _augmented_weight(P, As)
    if not augmented:
        s = max(1.0, np.max(np.abs(np.linalg.eigvalsh(P))))  # ||P||_2 of the symmetric P
        return (P / s, q / s, As, bs, Gs, hs), s / r_A, s / r_G, np.zeros((0, n)), np.zeros(0)
    shift = np.dot(As.T, np.dot(S, bs))  # cost = q + shift: the objective on the feasible set, up to a constant
    s, q_size, shift_size = 0.0, 0.0, 0.0
    for j in range(n):
        s, q_size, shift_size = max(s, abs(q[j] + shift[j])), max(q_size, abs(q[j])), max(shift_size, abs(shift[j]))
    rounding = s <= COST_ROUNDING * max(q_size, shift_size)  # every feasible point is optimal: no cost
    s = 1.0 if rounding or s == 0 else s
    rho = AUGMENTATION / norm_squared  # 2 / ||As||_2^2
    Ps = np.dot(As.T, As)
    Ps *= rho
    pull = np.dot(As.T, bs)
    qs = np.empty(n)
    for j in range(n):
        qs[j] = (0.0 if rounding else (q[j] + shift[j]) / s) - rho * pull[j]
    weight = np.empty((m, m))  # (rho s I - S) / r_A, by row
    for i in range(m):
        for j in range(m):
            weight[i, j] = ((rho * s if i == j else 0.0) - S[i, j]) / r_A[i]
    T, t = np.dot(weight, As), np.dot(weight, bs)
    return (Ps, qs, As, bs, Gs, hs), s / r_A, s / r_G, T, t
