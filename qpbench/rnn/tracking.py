"""Tracking (closed-loop) mode: the RNN state is carried from tick to tick while the robot moves.

Each tick the network of that tick's QP is integrated for one control period ``dt``, from the
state the last tick left: ``x`` (the joint-velocity command) is carried, and so are the
multipliers of every block that is still there with the same number of rows; rows that
appear (an obstacle or contact row) start at zero. This is how the book runs its networks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from importlib import metadata

import numpy as np
import qpsolvers

from qpbench.exceptions import QPBenchError
from qpbench.qp import QP
from qpbench.result import SolveResult, SolveStatus
from qpbench.solvers.base import ArraySolver, Solver
from qpbench.tolerances import Profile

from . import kernels
from .array_forms import ArrayForm
from .compiled import NOT_A_SADDLE, NOT_APPLICABLE, tracking_tick
from .integrators import integrate
from .network import MAX_STEP, SAFETY, identity, no_W, stable_step_of_rate
from .variants import VARIANTS

#: A state's blocks after ``x``: ``((kind, name), rows)`` in order.
Blocks = Sequence[tuple[tuple[str, str], int]]


class TrackingRNN(Solver):
    """A book network run online, one control period per :meth:`solve` call.

    Parameters
    ----------
    variant :
        Key of :data:`~qpbench.rnn.variants.VARIANTS`.
    eps :
        The network's time constant (s), e.g. 0.001 in Sect. 4.4.
    method :
        ``euler`` or ``rk4``; each tick takes the fewest equal steps of at most the stable step.
    max_steps_per_tick :
        Cap on those steps (stiff networks, e.g. chapter 6's, would need millions): past it the
        tick runs with a larger step than the stable one, and a divergence is reported as such.
    """

    def __init__(
        self, variant: str = "rnn-generic", eps: float = 1e-3, method: str = "euler", max_steps_per_tick: int = 10_000
    ) -> None:
        if not eps > 0:
            raise QPBenchError(f"eps must be > 0 (s), got {eps}")
        self.variant = VARIANTS[variant]
        self.eps, self.method, self.max_steps_per_tick = eps, method, max_steps_per_tick
        self.name = f"{variant}-tracking"
        self.version = metadata.version("qpbench")
        self.checked_against_reference = True
        self.dt: float | None = None
        self._carried: np.ndarray | None = None  # the last tick's state, laid out as _layout says
        self._layout: tuple[int, Blocks] = (0, ())
        self._blocks: Blocks = ()  # of the last QP solve() solved: the array path carries the state under them

    def start_episode(self, dt: float) -> None:
        """Reset the network state (zero) for a run with control period ``dt`` (s)."""
        self.dt = dt
        self._carried, self._layout, self._blocks = None, (0, ()), ()

    @property
    def state(self) -> dict[str | tuple[str, str], np.ndarray]:
        """The state the next tick starts from, by block: ``x`` and each block's multipliers under
        ``(kind, name)``, as views of it (empty before the first tick and after a divergence)."""
        if self._carried is None:
            return {}
        n, blocks = self._layout
        state: dict[str | tuple[str, str], np.ndarray] = {"x": self._carried[:n]}
        offset = n
        for key, rows in blocks:
            state[key] = self._carried[offset : offset + rows]
            offset += rows
        return state

    def _initial_state(self, n: int, blocks: Blocks, size: int) -> np.ndarray:
        """The last tick's state, carried block by block (a block that changed size starts at zero)."""
        carried = self._carried
        if carried is not None and carried.shape == (size,) and self._layout == (n, blocks):
            return carried.copy()  # every block carried: a closed loop's fast path, tick after tick
        xi = np.zeros(size)
        state = self.state
        if "x" in state and state["x"].shape == (n,):
            xi[:n] = state["x"]
        offset = n
        for key, rows in blocks:
            block = state.get(key)
            if block is not None and block.shape == (rows,):
                xi[offset : offset + rows] = block
            offset += rows
        return xi

    def _store(self, n: int, blocks: Blocks, xi: np.ndarray) -> None:
        """Carry ``xi`` to the next tick under ``x`` (``n`` entries) and ``blocks``; kept, not copied
        (neither caller changes it after)."""
        self._carried, self._layout = xi, (n, blocks)

    def _steps(self, rate: np.ndarray, n: int) -> tuple[float, int]:
        """``(tau, steps)`` of one control period: the fewest equal steps of at most the stable step
        (``n``: the primal size)."""
        assert self.dt is not None  # solve() and the array path check it first
        period_eps = self.dt / self.eps
        steps = min(max(1, math.ceil(period_eps / stable_step_of_rate(rate, n=n))), self.max_steps_per_tick)
        return period_eps / steps, steps

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Advance the network by one control period on ``qp``; the command is the state's ``x``."""
        if self.dt is None:
            raise QPBenchError(f"{self.name}: call start_episode(dt) before the first tick")
        start = time.perf_counter()
        result = SolveResult(qp, self.name, self.version, profile.name, SolveStatus.NOT_SOLVED)
        network, why = self.variant.try_build(qp)
        if network is None:
            result.status, result.reason = SolveStatus.UNSUPPORTED, why
            return result
        blocks = _blocks_of(qp)
        xi = self._initial_state(qp.n, blocks, network.size)
        tau, steps = self._steps(network.linear_rate(), qp.n)
        integration = integrate(network, xi, tau, steps, 0.0, self.method)
        result.wall_time = time.perf_counter() - start
        result.iterations = integration.steps
        result.extras = {"natural_residual": integration.residual, "time_eps": integration.time_eps}
        if integration.outcome == "diverged":
            result.status = SolveStatus.DIVERGED
            result.reason = "network state not finite or beyond 1e12"
            self._carried = None
            return result
        self._store(qp.n, blocks, xi)
        self._blocks = blocks
        result.status = SolveStatus.SOLVED
        result.x, result.y, result.z, result.z_box = network.split(xi.copy())
        return result

    def array_solver(self, profile: Profile) -> ArraySolver | None:
        """The tick of :meth:`solve` on a QP's arrays, for a network with an
        :class:`~qpbench.rnn.array_forms.ArrayForm` (chapter 4's as printed, the generic and LVI
        networks) integrated by Euler or RK4.

        The same network, step rule and compiled loop on the same carried state, so the same command,
        the state carried under the blocks of the last QP :meth:`solve` solved (a closed loop's
        first tick). None, and the state left as it was, where :meth:`solve` would not report the
        tick solved (a divergence) or the arrays are not laid out as that QP (other block sizes, or
        names the network does not take): the loop then runs the tick through :meth:`solve`.
        """
        form = self.compiled_form()
        if form is None:
            return None
        rk4, buffers = self.method == "rk4", {}

        def solve(problem: qpsolvers.Problem) -> np.ndarray | None:
            P, q, G, h, A, b, lb, ub = problem.unpack()
            if self.dt is None or A is None or b is None or G is None or h is None or lb is None or ub is None:
                return None
            n, m, k = q.shape[0], A.shape[0], G.shape[0]
            if not _laid_out_as(self._blocks, m, k, form.blocks):
                return None
            size = n + m + k
            if size not in buffers:  # K, W, then c and the projection box
                buffers[size] = (np.empty((size, size)), np.empty((size, size)), *(np.empty(size) for _ in range(3)))
            xi = self._initial_state(n, self._blocks, size)
            outcome = tracking_tick(form.form, form.has_W, P, q, A, b, G, h, lb, ub, xi, self.dt / self.eps,
                                    self.max_steps_per_tick, rk4, SAFETY, MAX_STEP)  # fmt: skip
            if outcome == NOT_APPLICABLE:
                return None
            if outcome == NOT_A_SADDLE:  # the step rule needs the rate's eigenvalues: LAPACK from Python
                outcome = self.tick_with_eigenvalues(form, buffers[size], (P, q, A, b, G, h, lb, ub), xi, rk4)
            if outcome == kernels.DIVERGED:
                return None
            self._store(n, self._blocks, xi)
            return xi[:n].copy()

        return solve

    def compiled_form(self) -> ArrayForm | None:
        """The network's :class:`~qpbench.rnn.array_forms.ArrayForm` where its ticks can run in compiled
        code (:func:`~qpbench.rnn.compiled.tracking_tick`): Euler or RK4, not equilibrated, and this
        class's own :meth:`solve` (a subclass's sees every tick). None otherwise."""
        form = self.variant.array_form
        if form is None or self.variant.equilibrated or self.method not in ("euler", "rk4"):
            return None
        return form if type(self).solve is TrackingRNN.solve else None

    def takes_arrays_of(self, qp: QP) -> bool:
        """Whether the ticks after a first one on ``qp`` can run on their arrays alone: a compiled
        form whose blocks ``qp`` has (one equality block, one inequality block, named as the form's)."""
        form = self.compiled_form()
        blocks = _blocks_of(qp)
        return form is not None and _laid_out_as(blocks, qp.n_eq, qp.n_ineq, form.blocks)

    def tick_with_eigenvalues(self, form, buffers: tuple, arrays: tuple, xi: np.ndarray, rk4: bool) -> int:
        """One control period as :func:`~qpbench.rnn.compiled.tracking_tick` runs it, for a rate that
        is no saddle: the step rule of :func:`~qpbench.rnn.network.stable_step_of_rate` (LAPACK).

        ``buffers`` are ``(K, W, c, lower, upper)`` of the state's size, written here; ``arrays``
        the QP's ``(P, q, A, b, G, h, lb, ub)``; ``xi`` is advanced in place. Returns the loop's outcome.
        """
        K, W, c, lower, upper = buffers
        form.fill(*arrays, K, c, lower, upper, W)
        rate = K - identity(K.shape[0])
        tau, steps = self._steps(W @ rate if form.has_W else rate, arrays[1].shape[0])
        (Kp, Ki, Kx), (Wp, Wi, Wx) = kernels.to_csr(K), kernels.to_csr(W) if form.has_W else no_W()
        outcome, _, _ = kernels.run_loop(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, form.has_W, xi, tau, steps, 0.0, rk4)
        return int(outcome)


def _blocks_of(qp: QP) -> Blocks:
    """``qp``'s blocks after ``x`` as a state carries them: ``((kind, name), rows)``, equalities first."""
    return [((block.kind, block.name), block.size) for block in qp.eq_blocks + qp.ineq_blocks]


def _laid_out_as(blocks: Blocks, m: int, k: int, names: tuple[str, ...] | None) -> bool:
    """Whether ``blocks`` are one equality block of ``m`` rows then one inequality block of ``k``,
    named ``names`` (any names for None)."""
    if len(blocks) != 2:
        return False
    ((eq_kind, eq_name), eq_rows), ((ineq_kind, ineq_name), ineq_rows) = blocks
    if (eq_kind, ineq_kind, eq_rows, ineq_rows) != ("eq", "ineq", m, k):
        return False
    return names is None or (eq_name, ineq_name) == names
