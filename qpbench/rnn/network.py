"""Affine projection networks: the common form of every RNN of the book.

Each network is an ODE on ``xi = [x; multipliers]``

.. math::

    \\varepsilon \\dot\\xi = W \\left( P_{\\bar\\Omega}(K \\xi + c) - \\xi \\right)

with ``P`` the projection onto the box ``[lower, upper]`` (``x`` on the QP's box, equality
multipliers free, inequality multipliers on ``[0, inf)``). ``W = I`` gives the projection
network of SPEC Sect. 5 and the book's (2.12), (4.15), (4.24); ``W = I + M^T`` the LVI-based
primal-dual network. A linear map turns the state into qpsolvers' duals ``(y, z)``; ``z_box``
is recovered in the normal cone of the box (see :meth:`AffineNetwork.split`), so the
certificate applies unchanged.

A network as printed may add a nonlinear term inside the projection,
``P(K xi + c + g(xi))`` (chapter 5's ``-theta_dot / ||theta_dot||^2``, (5.15a)); such a network
runs on the NumPy integrators only (the compiled kernels take ``K, c``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

from qpbench.qp import QP

from . import kernels
from .saddle import saddle_bound, saddle_squares


@dataclass(frozen=True)
class AffineNetwork:
    """One RNN instance for one QP.

    Attributes
    ----------
    K : (N, N)
        Linear part inside the projection.
    c : (N,)
        Constant part inside the projection.
    lower, upper : (N,)
        Projection box of the whole state.
    W : (N, N) or None
        Output scaling (``None`` for the identity).
    n, n_eq, n_ineq :
        Sizes of the blocks of ``xi = [x; l; mu]``.
    y_sign, z_sign :
        qpsolvers duals are ``y = y_sign * l`` and ``z = z_sign * mu`` (per row for an
        equilibrated network, see :mod:`~qpbench.rnn.equilibration`).
    qp :
        The QP the network solves.
    nonlinear :
        ``g(xi)`` added inside the projection, or ``None`` (affine network).
    y_shift :
        ``(T, t)``: qpsolvers' ``y`` is ``y_sign * l + T x - t`` (an equilibrated network whose
        objective was an augmented term, see :mod:`~qpbench.rnn.equilibration`), or ``None``.
    """

    K: np.ndarray
    c: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    W: np.ndarray | None
    n: int
    n_eq: int
    n_ineq: int
    y_sign: float | np.ndarray
    z_sign: float | np.ndarray
    qp: QP
    nonlinear: Callable[[np.ndarray], np.ndarray] | None = None
    y_shift: tuple[np.ndarray, np.ndarray] | None = None

    @cached_property
    def sparse(self) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``K`` and ``W`` in compressed sparse rows ``(indptr, indices, data)``, as the compiled
        kernels take them (``W`` empty when it is the identity)."""
        W = kernels.to_csr(np.ascontiguousarray(self.W)) if self.W is not None else no_W()
        return kernels.to_csr(np.ascontiguousarray(self.K)), W

    @property
    def step_work(self) -> int:
        """Multiply-adds of one step of the compiled kernels: the nonzeros of ``K`` and ``W``, and ``N``."""
        (_, K_indices, _), (_, W_indices, _) = self.sparse
        return len(K_indices) + len(W_indices) + self.size

    @property
    def size(self) -> int:
        """Number of neurons ``N = n + m_e + m_i``."""
        return self.K.shape[0]

    def _step(self, xi: np.ndarray) -> np.ndarray:
        """``P(K xi + c [+ g(xi)]) - xi``."""
        inside = self.K @ xi + self.c
        if self.nonlinear is not None:
            inside = inside + self.nonlinear(xi)
        return np.clip(inside, self.lower, self.upper) - xi

    def rhs(self, xi: np.ndarray) -> np.ndarray:
        """``eps * d(xi)/dt`` (the time derivative in units of eps)."""
        step = self._step(xi)
        return step if self.W is None else self.W @ step

    def natural_residual(self, xi: np.ndarray) -> float:
        """``|P(K xi + c) - xi|_inf``: zero exactly at an equilibrium (the KKT point)."""
        return float(np.max(np.abs(self._step(xi))))

    def linear_rate(self) -> np.ndarray:
        """``W (K - I)``: the dynamics' matrix where no component is clipped."""
        rate = self.K - identity(self.size)
        return rate if self.W is None else self.W @ rate

    def split(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """qpsolvers' ``(x, y, z, z_box)`` of the state ``xi``.

        With ``g = P x + q + A^T y + G^T z`` the box multipliers are those of the projected
        gradient step of length ``1/L``, ``L = max(1, ||P||_2)``:
        ``z_box = L ((x - g/L) - clip(x - g/L, lb, ub))``, which is ``-g`` on a bound that the
        step presses against (the normal cone of the box at ``x``) and zero elsewhere. A
        gradient left on a free coordinate then shows in the dual residual instead of being
        absorbed by a multiplier on a bound far away; ``L`` keeps the test in the units of
        ``x`` when ``P`` is large (chapter 6: ``||P|| ~ 1e11``).
        """
        qp, n, m = self.qp, self.n, self.n_eq
        x = xi[:n]
        y = self.y_sign * xi[n : n + m]
        if self.y_shift is not None:
            T, t = self.y_shift
            y = y + T @ x - t
        z = self.z_sign * xi[n + m :]
        z_box = None
        if (bounds := qp.bounds) is not None:
            A, _, G, _, _, _ = qp_blocks(qp)
            gradient = qp.P @ x + qp.q + A.T @ y + G.T @ z
            L = qp.P_norm
            step = x - gradient / L
            z_box = L * (step - np.clip(step, *bounds))
        return x, y, z, z_box

    def initial_state(self, x0: np.ndarray | None = None) -> np.ndarray:
        """Zero state (or ``x0`` for ``x``, multipliers zero)."""
        xi = np.zeros(self.size)
        if x0 is not None:
            xi[: self.n] = x0
        return xi


@functools.cache
def no_W() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The empty rows :attr:`AffineNetwork.sparse` gives for ``W = I`` (built once)."""
    return kernels.to_csr(np.zeros((0, 0)))


@functools.lru_cache(maxsize=64)
def identity(size: int) -> np.ndarray:
    """The identity of ``size`` (read-only, built once: a closed loop builds a network every tick)."""
    eye = np.eye(size)
    eye.flags.writeable = False
    return eye


def qp_blocks(qp: QP) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, b, G, h, lb, ub)`` with empty arrays for absent parts and infinite absent bounds."""
    n = qp.n
    A = qp.A if qp.A is not None else np.zeros((0, n))
    b = qp.b if qp.b is not None else np.zeros(0)
    G = qp.G if qp.G is not None else np.zeros((0, n))
    h = qp.h if qp.h is not None else np.zeros(0)
    lb = qp.lb if qp.lb is not None else np.full(n, -np.inf)
    ub = qp.ub if qp.ub is not None else np.full(n, np.inf)
    return A, b, G, h, lb, ub


#: Largest step (units of eps) the rule takes, whatever the eigenvalues allow.
MAX_STEP = 1.9
#: The fraction of the stable bound the rule takes.
SAFETY = 0.9


def stable_step(network: AffineNetwork, safety: float = SAFETY, cap: float = MAX_STEP) -> float:
    """Explicit-Euler step in units of eps, ``tau = h / eps``, from the linearised dynamics.

    For each eigenvalue ``mu`` of ``W (K - I)`` with ``Re mu < 0`` Euler is stable when
    ``tau < 2 |Re mu| / |mu|^2``; the rule takes ``safety`` times the smallest such bound,
    capped at ``cap`` (``tau = 1`` is the plain fixed-point iteration ``xi <- P(K xi + c)``;
    up to :data:`MAX_STEP` the over-relaxed iteration needs about half the steps on the chapter
    2 and 4 suites: median 722 -> 398 to a natural residual of 1e-7, none failing).
    Eigenvalues on the imaginary axis (merely monotone, skew part only) admit no stable
    Euler step: the rule then falls back to ``safety / ||W (K - I)||_2^2`` and the solve will
    report whether it converged.
    """
    return stable_step_of_rate(network.linear_rate(), safety, cap, n=network.n)


def stable_step_of_rate(rate: np.ndarray, safety: float = SAFETY, cap: float = MAX_STEP, n: int | None = None) -> float:
    """:func:`stable_step` of a network whose linear rate ``W (K - I)`` is ``rate``.

    With the primal size ``n``, a rate of the saddle form ``[[-I_n, B], [-B^T, 0]]`` gets its
    eigenvalues from ``B B^T`` (:mod:`~qpbench.rnn.saddle`), without an eigendecomposition of the rate.
    """
    if n is not None and (squares := saddle_squares(rate, n)).shape[0]:
        return float(min(cap, safety * saddle_bound(squares)))
    # LAPACK's eigenvalue routine itself, in real and imaginary parts: NumPy's eigvals adds 8 us
    # of checks and complex arithmetic to the 14 us it takes at the book's sizes (a closed-loop tick).
    real, imaginary, _, _, info = lapack.dgeev(rate, compute_vl=0, compute_vr=0)
    if info != 0:  # as np.linalg.eigvals would
        raise np.linalg.LinAlgError(f"eigenvalues of the network's linear rate did not converge (LAPACK info {info})")
    bound: float = np.inf
    oscillating = False
    for re, im in zip(real.tolist(), imaginary.tolist()):  # a few dozen values: plain Python is quickest
        if re < -1e-12:
            bound = min(bound, 2.0 * -re / (re * re + im * im))
        elif re * re + im * im > 1e-24:
            oscillating = True
    if oscillating:
        bound = min(bound, 1.0 / spectral_norm(rate) ** 2)
    return float(min(cap, safety * bound))


def spectral_norm(M: np.ndarray) -> float:
    """``||M||_2``, the largest singular value, from LAPACK's ``dgesdd`` itself: the value of
    ``np.linalg.norm(M, 2)``, bit for bit, without its 10 us of checks (a tick of a network in the loop)."""
    _, singular_values, _, info = lapack.dgesdd(M, compute_uv=0)
    if info != 0:  # as np.linalg.norm would
        raise np.linalg.LinAlgError(
            f"singular values of the network's linear rate did not converge (LAPACK info {info})"
        )
    return float(singular_values[0])


def norm_step(network: AffineNetwork, cap: float = MAX_STEP) -> float:
    """A step without an eigendecomposition, ``tau = 1 / ||W (K - I)||_F`` (capped): the Frobenius
    norm bounds every eigenvalue's modulus, so no mode is stepped past its own time scale. Smaller
    than :func:`stable_step`'s; the Anderson-accelerated iteration barely notices the difference."""
    return float(min(cap, 1.0 / max(float(np.linalg.norm(network.linear_rate())), 1e-300)))
