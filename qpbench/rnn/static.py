"""Static (cold-start) RNN solves: integrate from a given or zero state until certified or out of budget.

A network's answer is ``solved`` only when it passes the profile's certificate; an equilibrium
reached after the last tightening round that still fails it is ``inaccurate``, with the
failing fields in the reason.

Where the variant has an array form and the integration is compiled, the whole solve is one
compiled call (:class:`~qpbench.rnn.compiled_cold.CompiledNetwork`), else the rounds run here on
a network of the Python builders (:class:`IntegratedNetwork`). Both give the same answer, bit for
bit.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from importlib import metadata

import numpy as np

from qpbench.certificate import compute_certificate, describe_violations
from qpbench.qp import QP, Constraint
from qpbench.result import SolveResult, SolveStatus
from qpbench.solvers.base import Solver
from qpbench.tolerances import PROFILES, Profile

from .compiled import METHODS
from .compiled_cold import CompiledNetwork
from .integrators import ColdRun, Integration, integrate
from .network import AffineNetwork, identity, norm_step, stable_step
from .variants import VARIANTS

#: Natural-residual targets tried, as fractions of the profile's primal tolerance (starting at 0.1:
#: at 1.0 the certificate fails about 40 % of the time on ch. 4 and a second round costs more).
TIGHTENING = (1e-1, 1e-2, 1e-3)
#: :data:`TIGHTENING` as the compiled solve takes it (:mod:`~qpbench.rnn.compiled_cold`).
FRACTIONS = np.array(TIGHTENING)
#: Steps before a polishing network polishes its state the second time (the first is before any step;
#: then again after longer and longer stretches: :func:`~qpbench.rnn.compiled.advance_built`).
POLISH_FROM = 8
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
    polish :
        Polish the state before the first step and from :data:`POLISH_FROM` steps on
        (:mod:`~qpbench.rnn.polish`: the KKT point of the active set the state shows, certified on
        the QP), in the compiled path only: a network without one reports ``unsupported``.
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
        polish: bool = False,
    ) -> None:
        self.variant = VARIANTS[variant]
        self.method, self.backend, self.budget, self.tau = method, backend, budget, tau
        self.history_every, self.polish = history_every, polish
        self._networks: dict[Profile, CompiledNetwork | None] = {}  # of _compiled, by profile
        suffix = (
            "" if (method, backend) == ("euler", "numba") else f"-{method}" + ("-python" if backend == "python" else "")
        )
        self.name = variant + suffix + ("-polish" if polish else "")
        self.version = metadata.version("qpbench")
        self.checked_against_reference = True

    def for_closed_loop(self, eps: float) -> Solver:
        """The same network in tracking mode with time constant ``eps`` (s); LSODA becomes Euler, and
        polishing (a cold solve's) is left out."""
        from .tracking import TrackingRNN

        return TrackingRNN(self.variant.name, eps=eps, method=self.method if self.method != "lsoda" else "euler")

    def _compiled(self, qp: QP, profile: Profile) -> CompiledNetwork | None:
        """The network compiled end to end at ``profile``, where the variant has an array form that
        applies to ``qp``'s blocks and this solver integrates it in compiled code without recording
        a history (else None): one per profile, made at its first solve."""
        try:
            network = self._networks[profile]
        except KeyError:
            network = self._networks[profile] = self._compiled_network(profile)
        return network if network is not None and network.applies_to(qp) else None

    def _compiled_network(self, profile: Profile) -> CompiledNetwork | None:
        """:meth:`_compiled`'s network at ``profile``, before it looks at a QP's blocks (None: none)."""
        form, compiled = self.variant.array_form, self.method in METHODS
        if form is None or not compiled or self.backend != "numba" or self.history_every is not None:
            return None
        polish_from = POLISH_FROM if self.polish else 0
        return CompiledNetwork(form, self.method, profile, self.variant.equilibrated, polish_from)

    def prepare(self) -> None:
        """Compile the kernels of the numba backend (:func:`compile_kernels`; about two minutes on a cold cache)."""
        if self.backend == "numba":
            compile_kernels()

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Integrate from the zero state until the certificate passes ``profile`` or the budget ends."""
        if self.backend == "numba":
            compile_kernels()  # before the clock: compiling is not solving
        start = time.perf_counter()
        result = SolveResult(qp, self.name, self.version, profile.name, SolveStatus.NOT_SOLVED)
        compiled = self._compiled(qp, profile)
        run = None
        if compiled is not None:
            budget = (self.budget.max_steps, self.budget.max_time_eps)
            run = compiled.solve(qp, self.tau, *budget, FRACTIONS, CHUNK_WORK, start)
        if run is None and self.polish:
            result.status = SolveStatus.UNSUPPORTED
            result.reason = f"{self.name}: polishing runs in the compiled path, which this network has not here"
        elif run is None:
            built, why = self.variant.try_build(qp)
            if built is not None and self.method == "anderson" and built.nonlinear is not None:
                built, why = (
                    None,
                    f"{self.variant.name} has a nonlinear term: the Anderson iteration needs an affine network",
                )
            if built is None:
                result.status, result.reason = SolveStatus.UNSUPPORTED, why
            else:
                run = self._integrate(IntegratedNetwork(built, self.method, self.backend, profile), profile, start)
        result.wall_time = time.perf_counter() - start
        if run is not None:
            self._conclude(result, run, profile)
        return result

    def _integrate(self, network: IntegratedNetwork, profile: Profile, start: float) -> ColdRun:
        """The cold solve of a network of the Python builders: the tightening rounds, in chunks
        between which the time limit (counted from ``start``) is looked at.
        :func:`~qpbench.rnn.compiled_cold.cold_solve` runs the same rounds in compiled code."""
        if self.method == "lsoda":  # adaptive: its budget is RNN time alone, counted in units of eps
            tau, max_steps = 1.0, int(self.budget.max_time_eps)
        else:
            if self.tau is not None:
                tau = self.tau
            else:
                tau = network.norm_step() if self.method == "anderson" else network.stable_step()
            max_steps = int(min(self.budget.max_steps, self.budget.max_time_eps / tau))
        xi = network.initial_state()
        steps, time_eps, rejected = 0, 0.0, 0
        integration: Integration | None = None
        history: list[tuple[float, float, float]] = []
        states: list[np.ndarray] = []
        violations: list[tuple[str, float, float]] | None = None  # of the last state certified
        answer = None
        # Chunks of about CHUNK_WORK multiply-adds, so that the time limit is looked at in between;
        # the kernel tests convergence every step, so chunks change no step.
        per_chunk = max(100, int(CHUNK_WORK / network.step_work))
        timed_out = False
        qp = network.network.qp
        for fraction in TIGHTENING:
            while True:
                left = max_steps - round(time_eps / tau)  # budget left, in steps of tau
                chunk = min(left, self.history_every or per_chunk)
                integration = network.advance(xi, tau, chunk, fraction * profile.primal)
                answer = None  # the state moved on
                steps, time_eps = steps + integration.steps, time_eps + integration.time_eps
                rejected += integration.rejected
                if self.history_every is not None:
                    x = xi[: qp.n]  # the answer's x (the state's first block)
                    history.append((time_eps, integration.residual, compute_certificate(qp, x).primal_residual))
                    states.append(x.copy())
                timed_out = time.perf_counter() - start > profile.time_limit
                if integration.outcome != "budget" or round(time_eps / tau) >= max_steps or timed_out:
                    break
            if integration.outcome != "converged" or timed_out:
                break
            answer, violations = network.certify(xi)  # the certified state is the answer if the loop ends here
            if not violations:
                break
        assert integration is not None  # TIGHTENING is not empty: the loop ran
        if integration.outcome == "converged" and answer is None:  # not certified at this state yet
            answer, violations = network.certify(xi)
        recorded = self.history_every is not None
        extras = {"history": np.array(history), "history_x": np.array(states)} if recorded else None
        return ColdRun(
            integration.outcome, steps, time_eps, tau, integration.residual, rejected, integration.polished,
            timed_out, answer, violations, extras,
        )  # fmt: skip

    def _conclude(self, result: SolveResult, run: ColdRun, profile: Profile) -> None:
        """``result``'s status, reason, answer and extras from how the solve ended."""
        steps, time_eps = run.steps, run.time_eps
        result.iterations = steps
        extras = result.extras = {"tau": run.tau, "time_eps": time_eps, "natural_residual": run.residual}
        if self.method == "anderson":
            extras["anderson_rejected"] = run.rejected  # mixed steps the safeguard undid
        if self.polish:
            extras["polished"] = run.polished  # the answer is the polished state's
        if run.extras:
            extras.update(run.extras)
        if run.outcome == "diverged":
            result.status = SolveStatus.DIVERGED
            result.reason = f"state not finite or beyond 1e12 after {steps} steps ({time_eps:.3g} eps)"
        elif run.timed_out and run.outcome != "converged":
            result.status = SolveStatus.TIMEOUT
            result.reason = (
                f"stopped at the time limit of {profile.time_limit} s after {steps} steps ({time_eps:.3g} eps)"
            )
        elif run.outcome == "budget":
            result.status = SolveStatus.MAX_ITER
            result.reason = f"budget spent: {steps} steps, {time_eps:.3g} eps, natural residual {run.residual:.3g}"
        elif result.wall_time > profile.time_limit:
            result.status = SolveStatus.TIMEOUT
            result.reason = f"wall time {result.wall_time:.3g} s > limit {profile.time_limit} s"
        else:
            assert run.answer is not None  # a converged run carries its answer
            result.x, result.y, result.z, result.z_box = run.answer
            if run.violations:
                result.status, result.reason = SolveStatus.INACCURATE, describe_violations(run.violations, profile)
            else:
                result.status = SolveStatus.SOLVED


class IntegratedNetwork:
    """A network of the Python builders, driven through :func:`~qpbench.rnn.integrators.integrate`
    (every method, either backend) and certified by :func:`~qpbench.certificate.compute_certificate`.

    :class:`~qpbench.rnn.compiled_cold.CompiledNetwork` runs the whole solve compiled instead.
    """

    def __init__(self, network: AffineNetwork, method: str, backend: str, profile: Profile) -> None:
        self.network, self.method, self.backend, self.profile = network, method, backend, profile
        self.size, self.step_work = network.size, network.step_work

    def initial_state(self) -> np.ndarray:
        """The zero state."""
        return self.network.initial_state()

    def stable_step(self) -> float:
        """:func:`~qpbench.rnn.network.stable_step` of the network."""
        return stable_step(self.network)

    def norm_step(self) -> float:
        """:func:`~qpbench.rnn.network.norm_step` of the network."""
        return norm_step(self.network)

    def advance(self, xi: np.ndarray, tau: float, max_steps: int, tol: float) -> Integration:
        """:func:`~qpbench.rnn.integrators.integrate` of the network, in place."""
        return integrate(self.network, xi, tau, max_steps, tol, self.method, self.backend)

    def certify(self, xi: np.ndarray) -> tuple[tuple, list[tuple[str, float, float]]]:
        """The answer of the state ``xi`` and the certificate's violations at the profile (none if it passes)."""
        answer = self.network.split(xi.copy())
        return answer, compute_certificate(self.network.qp, *answer).violations(self.profile)


@functools.cache
def compile_kernels() -> None:
    """Compile the cold solves' kernels, or load them from numba's disk cache: once per process.

    :meth:`RNNSolver.solve` calls it before its clock starts. Numba compiles a kernel at its first
    call, and in a fresh environment (no disk cache yet) that takes 100-130 s here: a first solve timed
    with it would report a timeout. The kernels are compiled for the array types every QP gives
    them, on a QP of two variables, with every compiled method, with and without ``W``.
    """
    qp = QP.from_blocks(
        identity(2),
        np.zeros(2),
        equalities=[Constraint("task", np.array([[1.0, 1.0]]), np.array([0.5]))],
        inequalities=[Constraint("obstacle", np.array([[1.0, -1.0]]), np.array([1.0]))],
        lb=-np.ones(2),
        ub=np.ones(2),
    )
    profile = PROFILES["mid"]
    for variant in ("rnn-generic", "rnn-lvi", "rnn-generic-equilibrated", "rnn-lvi-equilibrated"):
        for method in ("euler", "rk4", "anderson"):
            form, equilibrated = VARIANTS[variant].array_form, VARIANTS[variant].equilibrated
            assert form is not None  # the generic and LVI networks have an array form
            network = CompiledNetwork(form, method, profile, equilibrated, polish_from=1)
            network.solve(qp, None, 2, 1e5, np.zeros(1), CHUNK_WORK, time.perf_counter())  # tol 0: not converged
            integrate(VARIANTS[variant].build(qp), np.zeros(qp.n + 2), 0.1, 2, 0.0, method)  # [x; l; mu]
