""":func:`~qpbench.rnn.equilibration.equilibrate` on a QP's kernel arrays, in compiled code.

The equilibrated networks' compiled path (:class:`~qpbench.rnn.compiled_cold.CompiledNetwork`) builds
the network on these arrays and maps its state back to the original problem's answer with the
factors returned here, as the Python builders do with
:meth:`~qpbench.rnn.equilibration.Equilibration.dual_scales` and
:meth:`~qpbench.rnn.equilibration.Equilibration.dual_shift`. The formulas are the module's (the
Gram matrix's pseudo-inverse from its eigendecomposition, as NumPy's ``pinv(..., hermitian=True)``
computes it), so the arrays agree with NumPy's to rounding, not bit for bit: numba's LAPACK is not
NumPy's, and the 2-norms come from symmetric eigenvalues (``syevd``, some 1.5 us at the book's
sizes) where NumPy takes singular values (``gesdd``: 3-5 us, a tenth of a chapter-6 solve).
"""

from __future__ import annotations

import numpy as np

from qpbench.kernel_cache import njit

from .equilibration import AUGMENTATION, COST_ROUNDING, IN_SPAN


@njit(cache=True)
def _row_norms(M):  # pragma: no cover - compiled
    """Euclidean norm of each row, 1 for an all-zero row (it stays as it is)."""
    norms = np.empty(M.shape[0])
    for i in range(M.shape[0]):
        norm = np.sqrt(np.dot(M[i], M[i]))
        norms[i] = norm if norm > 0 else 1.0
    return norms


@njit(cache=True)
def _symmetric_pinv(M):  # pragma: no cover - compiled
    """``(np.linalg.pinv(M, hermitian=True), the largest eigenvalue magnitude of M)`` of a symmetric
    ``M``, as NumPy computes the pseudo-inverse: the eigendecomposition, eigenvalues by decreasing
    magnitude, those below ``1e-15`` of the largest counted as zero."""
    eigenvalues, V = np.linalg.eigh(M)
    magnitudes = np.abs(eigenvalues)
    order = np.argsort(magnitudes)[::-1]
    s = magnitudes[order]
    U = V[:, order]
    Vt = (U * np.sign(eigenvalues[order])).T
    largest = s[0] if s.shape[0] else 0.0
    inverse = np.zeros_like(s)
    for i in range(s.shape[0]):
        if s[i] > 1e-15 * largest:
            inverse[i] = 1.0 / s[i]
    return np.dot(Vt.T, inverse.reshape(-1, 1) * U.T), largest


@njit(cache=True)
def _augmented_weight(P, A):  # pragma: no cover - compiled
    """``(True, S, ||A||_2^2)`` with ``P = A^T S A`` to :data:`~qpbench.rnn.equilibration.IN_SPAN`, else
    ``(False, S, ||A||_2^2)``; the squared 2-norm is the Gram matrix's largest eigenvalue, from the
    eigendecomposition that inverts it."""
    gram, norm_squared = _symmetric_pinv(np.dot(A, A.T))
    S = np.dot(np.dot(np.dot(np.dot(gram, A), P), A.T), gram)
    rest = P - np.dot(np.dot(A.T, S), A)
    return np.sqrt(np.sum(rest * rest)) <= IN_SPAN * np.sqrt(np.sum(P * P)), S, norm_squared


@njit(cache=True)
def equilibrate_arrays(P, q, A, b, G, h):  # pragma: no cover - compiled
    """The equilibrated ``(P, q, A, b, G, h)`` and the map back: ``(scaled, y_scale, z_scale, T, t)``.

    The original's duals are ``y = y_scale * y' + T x - t`` and ``z = z_scale * z'`` (``T``, ``t``
    empty where the objective was scaled only; see :mod:`~qpbench.rnn.equilibration`).
    """
    n, m = q.shape[0], A.shape[0]
    r_A, r_G = _row_norms(A), _row_norms(G)
    As = A / r_A.reshape(-1, 1)
    bs = b / r_A
    Gs = G / r_G.reshape(-1, 1)
    hs = h / r_G
    augmented, S, norm_squared = False, np.zeros((m, m)), 0.0
    if m > 0 and np.any(As != 0):
        augmented, S, norm_squared = _augmented_weight(P, As)
    T, t = np.zeros((0, n)), np.zeros(0)
    if not augmented:
        s = max(1.0, np.max(np.abs(np.linalg.eigvalsh(P))))  # ||P||_2 of the symmetric P
        Ps, qs = P / s, q / s
    else:
        shift = np.dot(As.T, np.dot(S, bs))
        cost = q + shift  # the objective on the feasible set, up to a constant
        s = np.max(np.abs(cost))
        if s <= COST_ROUNDING * max(np.max(np.abs(q)), np.max(np.abs(shift))):
            cost, s = np.zeros_like(cost), 0.0  # rounding: every feasible point is optimal
        s = s if s != 0 else 1.0
        rho = AUGMENTATION / norm_squared  # 2 / ||As||_2^2
        Ps, qs = rho * np.dot(As.T, As), cost / s - rho * np.dot(As.T, bs)
        weight = (rho * s * np.eye(m) - S) / r_A.reshape(-1, 1)
        T, t = np.dot(weight, As), np.dot(weight, bs)
    return (Ps, qs, As, bs, Gs, hs), s / r_A, s / r_G, T, t
