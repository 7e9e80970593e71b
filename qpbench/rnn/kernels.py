"""Compiled inner loops (numba, cached on disk): fixed-step Euler and RK4, single and batched.

Each loop advances ``eps xi' = W (P(K xi + c) - xi)`` by ``tau = h / eps`` per step and stops
when the natural residual ``|P(K xi + c) - xi|_inf`` reaches ``tol``, when the state stops
being finite or grows past :data:`GROWTH_LIMIT`, or after ``max_steps``. The pure-NumPy loop in
:mod:`~qpbench.rnn.integrators` is the readable reference; tests show both give the same
trajectory.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from qpbench.kernel_cache import njit

#: Outcome codes of a loop (``GO_ON``: not ended yet).
CONVERGED, BUDGET, DIVERGED, GO_ON = 0, 1, 2, -1
#: State magnitude taken as divergence.
GROWTH_LIMIT = 1e12


@njit(cache=True)
def to_csr(M):
    """``M``'s nonzeros in compressed sparse rows ``(indptr, indices, data)``, in row order."""
    rows, cols = M.shape
    indptr = np.zeros(rows + 1, dtype=np.int64)
    for i in range(rows):
        count = 0
        for j in range(cols):
            if M[i, j] != 0.0:
                count += 1
        indptr[i + 1] = indptr[i] + count
    indices, data = np.empty(indptr[rows], dtype=np.int64), np.empty(indptr[rows])
    for i in range(rows):
        k = indptr[i]
        for j in range(cols):
            if M[i, j] != 0.0:
                indices[k], data[k] = j, M[i, j]
                k += 1
    return indptr, indices, data


@njit(cache=True, inline="always")
def _direction(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, out, step):
    """``out = W (P(K xi + c) - xi)`` (``step`` is scratch); returns the natural residual ``|P(K xi + c) - xi|_inf``.

    ``K`` and ``W`` come in compressed sparse rows: a step costs their nonzeros, not ``N^2``
    (1,000 obstacle rows on 50 joints: 52,000 nonzeros in K against 1.1 M entries). The terms are summed
    in the dense order, so the trajectory is the dense product's. Inlined where it is called (a
    tenth of a step on the book's QPs).
    """
    N = xi.shape[0]
    residual = 0.0
    projected = step if has_W else out  # W = I: the step is the direction
    for i in range(N):
        v = c[i]
        for k in range(Kp[i], Kp[i + 1]):
            v += Kx[k] * xi[Ki[k]]
        if v < lower[i]:
            v = lower[i]
        elif v > upper[i]:
            v = upper[i]
        d = v - xi[i]
        projected[i] = d
        if abs(d) > residual or d != d:
            residual = abs(d) if d == d else np.inf
    if has_W:
        for i in range(N):
            v = 0.0
            for k in range(Wp[i], Wp[i + 1]):
                v += Wx[k] * step[Wi[k]]
            out[i] = v
    return residual


@njit(cache=True)
def _end(residual, tol, step, max_steps):
    """How a loop ends at ``step`` with this natural residual: ``DIVERGED`` (not finite),
    ``CONVERGED`` (``<= tol``), ``BUDGET`` (the last step), or ``GO_ON``."""
    if not residual < np.inf:
        return DIVERGED
    if residual <= tol:
        return CONVERGED
    return BUDGET if step == max_steps else GO_ON


@njit(cache=True)
def _grown(xi):
    """Whether an entry of the state is beyond :data:`GROWTH_LIMIT` (a divergence)."""
    for i in range(xi.shape[0]):
        if abs(xi[i]) > GROWTH_LIMIT:
            return True
    return False


@njit(cache=True)
def run_loop(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, rk4):
    """Advance ``xi`` in place; return ``(outcome, steps, natural residual)``."""
    N = xi.shape[0]
    k1, k2, k3, k4, tmp, scratch = np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    residual = np.inf
    for step in range(max_steps + 1):
        residual = _direction(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, k1, scratch)
        end = _end(residual, tol, step, max_steps)
        if end == BUDGET:
            break
        if end != GO_ON:
            return end, step, residual
        if rk4:
            for i in range(N):
                tmp[i] = xi[i] + 0.5 * tau * k1[i]
            _direction(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, tmp, k2, scratch)
            for i in range(N):
                tmp[i] = xi[i] + 0.5 * tau * k2[i]
            _direction(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, tmp, k3, scratch)
            for i in range(N):
                tmp[i] = xi[i] + tau * k3[i]
            _direction(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, tmp, k4, scratch)
            for i in range(N):
                xi[i] += tau * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
        else:
            for i in range(N):
                xi[i] += tau * k1[i]
        if _grown(xi):
            return DIVERGED, step + 1, residual
    return BUDGET, max_steps, residual


@njit(cache=True, parallel=True)
def run_batch(K, c, lower, upper, W, has_W, xi, tau, max_steps, tol, rk4, outcome, steps, residual):
    """:func:`run_loop` over a batch of same-shape networks (first axis), each to its own end,
    spread over the machine's cores (numba ``prange``)."""
    for b in prange(xi.shape[0]):
        Kp, Ki, Kx = to_csr(K[b])
        Wp, Wi, Wx = to_csr(W[b])  # (0, 0) without W
        o, s, r = run_loop(Kp, Ki, Kx, c[b], lower[b], upper[b], Wp, Wi, Wx, has_W, xi[b], tau[b], max_steps, tol, rk4)
        outcome[b], steps[b], residual[b] = o, s, r


@njit(cache=True)
def _solve_small(A, b, x, m):
    """``x[:m] = A[:m, :m]^-1 b[:m]`` by Cholesky (``A`` symmetric positive definite; overwritten)."""
    for j in range(m):
        for k in range(j):
            A[j, j] -= A[j, k] * A[j, k]
        A[j, j] = np.sqrt(max(A[j, j], 1e-300))
        for i in range(j + 1, m):
            for k in range(j):
                A[i, j] -= A[i, k] * A[j, k]
            A[i, j] /= A[j, j]
    for i in range(m):  # forward: L y = b
        v = b[i]
        for k in range(i):
            v -= A[i, k] * x[k]
        x[i] = v / A[i, i]
    for i in range(m - 1, -1, -1):  # back: L^T x = y
        v = x[i]
        for k in range(i + 1, m):
            v -= A[k, i] * x[k]
        x[i] = v / A[i, i]


#: Largest mixed step accepted, in plain steps (max-norm), and largest growth of the natural
#: residual over the least one so far (:func:`run_anderson`; measured there).
REACH, GROWTH = 1e6, 10.0


@njit(cache=True)
def run_anderson(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, memory):
    """Safeguarded Anderson-accelerated iteration of the Euler map ``G(xi) = xi + tau W (P(K xi + c) - xi)``.

    Same fixed points as the network (its equilibria), reached in far fewer iterations: each
    step mixes the last ``memory`` steps (type II, Walker and Ni 2011) by the least-squares
    combination of their residuals ``G(xi) - xi``. Two safeguards, after SCS 3's (O'Donoghue
    2021; Zhang, O'Donoghue and Boyd 2020), keep it from diverging where the network does not:

    - a mixed step longer than :data:`REACH` plain steps (an extrapolation along a recession
      direction of an infeasible problem) is not taken: the plain step is, and the history dropped;
    - a mixed step whose end has a natural residual above :data:`GROWTH` times the least one of
      the iteration so far (or not finite) is undone, and the plain step taken from its start
      instead (the history, made of steps taken, is kept).

    Each evaluation of the map counts one step. Stops as :func:`run_loop` does; returns
    ``(outcome, steps, natural residual, mixed steps refused or undone)``. On the default suite
    at mid, against the unguarded iteration: its 20 (generic) and 11 (LVI) ``diverged``, on the
    infeasible problems and chapter 6, end ``max_iter`` as the plain networks do; its 83
    certified problems stay certified, in the same steps but on ``ch4-random-11`` (2006 -> 85394
    generic, 502 -> 14457 LVI). A reach of 1000 cost the LVI network 20-39 thousand steps on
    chapter-4 problems it solved in 5 (Anderson steps legitimately reach far beyond a plain
    one); a growth bound relative to the step's start let the residual grow tenfold per step
    (Maros-Meszaros ``DPKLO1`` diverged).
    """
    N = xi.shape[0]
    f, scratch = np.empty(N), np.empty(N)
    dX, dR = np.zeros((N, memory)), np.zeros((N, memory))
    A, b, gamma = np.zeros((memory, memory)), np.zeros(memory), np.zeros(memory)
    previous_x, previous_r, r = np.empty(N), np.empty(N), np.empty(N)
    stored, newest, rejected = 0, 0, 0
    mixed, previous_residual, best = False, np.inf, np.inf  # xi ends a mixed step?; its start's residual; the least
    residual = np.inf
    for step in range(max_steps + 1):
        residual = _direction(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, f, scratch)
        end = _end(residual, tol, step, max_steps)
        if end == CONVERGED:
            return end, step, residual, rejected
        if end == BUDGET and mixed and not residual <= GROWTH * best:  # end where the mixed step began
            xi[:] = previous_x
            return BUDGET, max_steps, previous_residual, rejected + 1
        if end == BUDGET:
            break
        if mixed and not residual <= GROWTH * best:  # a NaN or a growth: undo the mixed step
            for i in range(N):
                xi[i] = previous_x[i] + previous_r[i]
            mixed, rejected = False, rejected + 1  # the history stays: its pairs are steps taken
            continue
        if end != GO_ON:
            return end, step, residual, rejected
        for i in range(N):
            r[i] = tau * f[i]
        if step > 0:
            for i in range(N):
                dX[i, newest] = xi[i] - previous_x[i]
                dR[i, newest] = r[i] - previous_r[i]
            newest = (newest + 1) % memory
            stored = min(stored + 1, memory)
        for i in range(N):
            previous_x[i], previous_r[i] = xi[i], r[i]
        previous_residual, best, mixed = residual, min(best, residual), stored > 0
        if not mixed:
            for i in range(N):
                xi[i] += r[i]
        else:
            for k in range(stored):  # normal equations of min |r - dR gamma|, Tikhonov-regularised
                b[k] = 0.0
                for i in range(N):
                    b[k] += dR[i, k] * r[i]
                for l in range(stored):
                    v = 0.0
                    for i in range(N):
                        v += dR[i, k] * dR[i, l]
                    A[k, l] = v
            scale = 0.0
            for k in range(stored):
                scale += A[k, k]
            for k in range(stored):
                A[k, k] += 1e-12 * scale + 1e-300
            _solve_small(A, b, gamma, stored)
            plain, far = 0.0, 0.0
            for i in range(N):
                mix = 0.0
                for k in range(stored):
                    mix += (dX[i, k] + dR[i, k]) * gamma[k]
                scratch[i] = r[i] - mix
                plain, far = max(plain, abs(r[i])), max(far, abs(scratch[i]))
            if far <= REACH * plain:
                for i in range(N):
                    xi[i] += scratch[i]
            else:  # an extrapolation far beyond the plain step (a recession direction): take the plain step
                for i in range(N):
                    xi[i] += r[i]
                stored, newest, mixed, rejected = 0, 0, False, rejected + 1
        if _grown(xi) and not mixed:
            return DIVERGED, step + 1, residual, rejected
    return BUDGET, max_steps, residual, rejected
