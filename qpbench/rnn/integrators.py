"""Integrating a network: fixed-step Euler and RK4 (compiled or pure NumPy), SciPy's LSODA.

``integrate(network, xi, tau, max_steps, tol, method, backend)`` advances the state by
``tau = h / eps`` per step (see :func:`~qpbench.rnn.network.stable_step` for the step rule)
and returns an :class:`Integration` saying how it ended.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from qpbench.exceptions import QPBenchError

from . import kernels
from .network import AffineNetwork

METHODS = ("euler", "rk4", "lsoda", "anderson")
#: Steps mixed by the Anderson-accelerated iteration (``method="anderson"``).
ANDERSON_MEMORY = 5
BACKENDS = ("numba", "python")


@dataclass(frozen=True)
class Integration:
    """End of an integration: outcome (``converged``, ``budget``, ``diverged``), steps (evaluations of
    the map), RNN time (eps), natural residual, the mixed steps the Anderson safeguard undid, and
    whether the state was polished (:mod:`~qpbench.rnn.polish`: then ``converged`` means certified)."""

    outcome: str
    steps: int
    time_eps: float
    residual: float
    rejected: int = 0
    polished: bool = False


@dataclass(slots=True)  # not frozen: one is made per solve, and a frozen one costs 1.5 us to make
class ColdRun:
    """End of a cold solve (:meth:`~qpbench.rnn.static.RNNSolver.solve`): the last integration's
    outcome and natural residual, the totals of all of them (steps, RNN time in eps, mixed steps the
    Anderson safeguard undid), the step ``tau`` (eps), whether the answer is a polished state's and
    whether the time limit was passed; the answer ``(x, y, z, z_box)`` where the last integration
    converged, with the certificate's violations at the profile (none: certified), and the extras
    the solve recorded (a convergence history)."""

    outcome: str
    steps: int
    time_eps: float
    tau: float
    residual: float
    rejected: int = 0
    polished: bool = False
    timed_out: bool = False
    answer: tuple | None = None
    violations: list[tuple[str, float, float]] | None = None
    extras: dict | None = None


OUTCOMES = {kernels.CONVERGED: "converged", kernels.BUDGET: "budget", kernels.DIVERGED: "diverged"}


def integrate(
    network: AffineNetwork,
    xi: np.ndarray,
    tau: float,
    max_steps: int,
    tol: float,
    method: str = "euler",
    backend: str = "numba",
) -> Integration:
    """Advance ``xi`` in place until the natural residual is ``<= tol`` or ``max_steps`` are spent.

    A network with a nonlinear term runs on the ``python`` backend whatever ``backend`` says.
    """
    if method not in METHODS or backend not in BACKENDS:
        raise QPBenchError(f"unknown integrator {method!r}/{backend!r}: expected {METHODS} / {BACKENDS}")
    if method == "lsoda":
        return _integrate_lsoda(network, xi, tau * max_steps, tol)
    if method == "anderson" and network.nonlinear is not None:
        raise QPBenchError("the Anderson-accelerated iteration needs an affine network (no nonlinear term)")
    if backend == "numba" and network.nonlinear is None or method == "anderson":
        (Kp, Ki, Kx), (Wp, Wi, Wx) = network.sparse
        c, lower, upper, has_W = network.c, network.lower, network.upper, network.W is not None
        if method == "anderson":
            outcome, steps, residual, rejected = kernels.run_anderson(
                Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, ANDERSON_MEMORY
            )
            return Integration(OUTCOMES[int(outcome)], int(steps), steps * tau, float(residual), int(rejected))
        else:
            outcome, steps, residual = kernels.run_loop(
                Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, method == "rk4"
            )
    else:
        outcome, steps, residual = _run_python(network, xi, tau, max_steps, tol, method == "rk4")
    return Integration(OUTCOMES[int(outcome)], int(steps), steps * tau, float(residual))


def _run_python(network: AffineNetwork, xi: np.ndarray, tau: float, max_steps: int, tol: float, rk4: bool):
    """The readable reference of :func:`kernels.run_loop`, step for step."""
    residual = np.inf
    for step in range(max_steps + 1):
        residual = network.natural_residual(xi)
        if not np.isfinite(residual):
            return kernels.DIVERGED, step, residual
        if residual <= tol:
            return kernels.CONVERGED, step, residual
        if step == max_steps:
            break
        k1 = network.rhs(xi)
        if rk4:
            k2 = network.rhs(xi + 0.5 * tau * k1)
            k3 = network.rhs(xi + 0.5 * tau * k2)
            k4 = network.rhs(xi + tau * k3)
            xi += tau * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
        else:
            xi += tau * k1
        if np.max(np.abs(xi)) > kernels.GROWTH_LIMIT:
            return kernels.DIVERGED, step + 1, residual
    return kernels.BUDGET, max_steps, residual


def _integrate_lsoda(network: AffineNetwork, xi: np.ndarray, time_eps: float, tol: float) -> Integration:
    """SciPy's LSODA (stiffness-switching, adaptive) in time units of eps.

    Integrates over chunks of doubling length (1, 2, 4, ... eps) and checks the natural
    residual after each: the residual is not smooth (projection), so no event root-finding.
    """
    elapsed, chunk, evaluations = 0.0, 1.0, 0
    residual = network.natural_residual(xi)
    while residual > tol and elapsed < time_eps:
        span = min(chunk, time_eps - elapsed)
        solution = solve_ivp(
            lambda _t, state: network.rhs(state), (0.0, span), xi, method="LSODA", rtol=1e-10, atol=1e-12
        )
        evaluations += int(solution.nfev)
        xi[:] = solution.y[:, -1]
        elapsed += float(solution.t[-1])
        residual = network.natural_residual(xi)
        if not np.all(np.isfinite(xi)) or np.max(np.abs(xi)) > kernels.GROWTH_LIMIT:
            return Integration("diverged", evaluations, elapsed, residual)
        if solution.status < 0:  # the integrator gave up (step size underflow)
            break
        chunk *= 2.0
    return Integration("converged" if residual <= tol else "budget", evaluations, elapsed, float(residual))
