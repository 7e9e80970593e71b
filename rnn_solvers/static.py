"""Static (cold-start) RNN solves: integrate from a given or zero state until certified or out of budget.

A network's answer is ``solved`` only when it passes the profile's certificate; an equilibrium
reached after the last tightening round that still fails it is ``inaccurate``, with the
failing fields in the reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib import metadata

import numpy as np

from qpbench.certificate import compute_certificate, describe_violations
from qpbench.qp import QP
from qpbench.result import SolveResult, SolveStatus
from qpbench.solvers.base import Solver
from qpbench.tolerances import Profile

from .integrators import Integration, integrate
from .network import norm_step, stable_step
from .variants import VARIANTS

#: Natural-residual targets tried, as fractions of the profile's primal tolerance (starting at 0.1:
#: at 1.0 the certificate fails about 40 % of the time on ch. 4 and a second round costs more).
TIGHTENING = (1e-1, 1e-2, 1e-3)
#: Multiply-adds of one integration chunk (some 50 ms here, at about 1 ns each): between chunks the time limit is
#: looked at, so a network that is slow at its size stops at the limit with ``timeout``.
CHUNK_WORK = 5e7


@dataclass(frozen=True)
class Budget:
    """How much a cold solve may spend: Euler/RK4 steps, RNN time in units of eps, wall time.

    The wall-time budget is the profile's time limit.
    """

    max_steps: int = 100_000
    max_time_eps: float = 1e5


class RNNSolver(Solver):
    """A book network as a cold-start QP solver.

    Parameters
    ----------
    variant :
        Key of :data:`~qpbench.rnn.variants.VARIANTS` (``rnn-generic``, ``rnn-ch4-printed``, ...).
    method :
        ``euler`` (what the book's simulations amount to), ``rk4``, ``lsoda`` (SciPy reference), or
        ``anderson``: the Anderson-accelerated iteration of the Euler map, with the same fixed
        points, on affine networks, with the step :func:`~qpbench.rnn.network.norm_step`.
    backend :
        ``numba`` (compiled) or ``python`` (readable reference).
    budget :
        Steps and RNN-time budget.
    tau :
        Step in units of eps; ``None`` for :func:`~qpbench.rnn.network.stable_step`.
    history_every :
        If set, record ``(time in eps, natural residual, primal residual)`` every that many
        steps in ``result.extras["history"]`` and the primal state then in
        ``result.extras["history_x"]`` (for convergence plots).
    """

    def __init__(
        self,
        variant: str = "rnn-generic",
        method: str = "euler",
        backend: str = "numba",
        budget: Budget = Budget(),
        tau: float | None = None,
        history_every: int | None = None,
    ) -> None:
        self.variant = VARIANTS[variant]
        self.method, self.backend, self.budget, self.tau = method, backend, budget, tau
        self.history_every = history_every
        suffix = (
            "" if (method, backend) == ("euler", "numba") else f"-{method}" + ("-python" if backend == "python" else "")
        )
        self.name = variant + suffix
        self.version = metadata.version("qpbench")
        self.checked_against_reference = True

    def for_closed_loop(self, eps: float) -> Solver:
        """The same network in tracking mode with time constant ``eps`` (s); LSODA becomes Euler."""
        from .tracking import TrackingRNN

        return TrackingRNN(self.variant.name, eps=eps, method=self.method if self.method != "lsoda" else "euler")

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Integrate from the zero state until the certificate passes ``profile`` or the budget ends."""
        start = time.perf_counter()
        result = SolveResult(qp, self.name, self.version, profile.name, SolveStatus.NOT_SOLVED)
        network, why = self.variant.try_build(qp)
        if network is not None and self.method == "anderson" and network.nonlinear is not None:
            network, why = (
                None,
                f"{self.variant.name} has a nonlinear term: the Anderson iteration needs an affine network",
            )
        if network is None:
            result.status, result.reason = SolveStatus.UNSUPPORTED, why
            result.wall_time = time.perf_counter() - start
            return result
        if self.method == "lsoda":  # adaptive: its budget is RNN time alone, counted in units of eps
            tau, max_steps = 1.0, int(self.budget.max_time_eps)
        else:
            step_rule = norm_step if self.method == "anderson" else stable_step
            tau = self.tau if self.tau is not None else step_rule(network)
            max_steps = int(min(self.budget.max_steps, self.budget.max_time_eps / tau))
        xi = network.initial_state()
        steps, time_eps = 0, 0.0
        integration: Integration | None = None
        history: list[tuple[float, float, float]] = []
        states: list[np.ndarray] = []
        violations: list[tuple[str, float, float]] | None = None  # of the last state certified
        answer = None
        # Chunks of about CHUNK_WORK multiply-adds, so that the time limit is looked at in between;
        # the kernel tests convergence every step, so chunks change no step.
        per_chunk = max(100, int(CHUNK_WORK / network.step_work))
        timed_out = False
        for fraction in TIGHTENING:
            while True:
                left = max_steps - round(time_eps / tau)  # budget left, in steps of tau
                chunk = min(left, self.history_every or per_chunk)
                integration = integrate(network, xi, tau, chunk, fraction * profile.primal, self.method, self.backend)
                answer = None  # the state moved on
                steps, time_eps = steps + integration.steps, time_eps + integration.time_eps
                if self.history_every is not None:
                    x = network.split(xi)[0]
                    history.append((time_eps, integration.residual, compute_certificate(qp, x).primal_residual))
                    states.append(x.copy())
                timed_out = time.perf_counter() - start > profile.time_limit
                if integration.outcome != "budget" or round(time_eps / tau) >= max_steps or timed_out:
                    break
            if integration.outcome != "converged" or timed_out:
                break
            answer = network.split(xi.copy())  # the certified state is the answer if the loop ends here
            violations = compute_certificate(qp, *answer).violations(profile)
            if not violations:
                break
        assert integration is not None  # TIGHTENING is not empty: the loop ran
        result.wall_time = time.perf_counter() - start
        result.iterations = steps
        result.extras = {"tau": tau, "time_eps": time_eps, "natural_residual": integration.residual}
        if self.history_every is not None:
            result.extras["history"] = np.array(history)
            result.extras["history_x"] = np.array(states)
        if integration.outcome == "diverged":
            result.status = SolveStatus.DIVERGED
            result.reason = f"state not finite or beyond 1e12 after {steps} steps ({time_eps:.3g} eps)"
        elif timed_out and integration.outcome != "converged":
            result.status = SolveStatus.TIMEOUT
            result.reason = (
                f"stopped at the time limit of {profile.time_limit} s after {steps} steps ({time_eps:.3g} eps)"
            )
        elif integration.outcome == "budget":
            result.status = SolveStatus.MAX_ITER
            result.reason = (
                f"budget spent: {steps} steps, {time_eps:.3g} eps, natural residual {integration.residual:.3g}"
            )
        elif result.wall_time > profile.time_limit:
            result.status = SolveStatus.TIMEOUT
            result.reason = f"wall time {result.wall_time:.3g} s > limit {profile.time_limit} s"
        else:
            if answer is None:  # not certified at this state yet
                answer = network.split(xi.copy())
                violations = compute_certificate(qp, *answer).violations(profile)
            result.x, result.y, result.z, result.z_box = answer
            result.status = SolveStatus.INACCURATE if violations else SolveStatus.SOLVED
            result.reason = describe_violations(violations or [], profile)
        return result
